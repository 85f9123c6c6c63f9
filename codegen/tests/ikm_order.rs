//! The order of the generated IKM: every chain's solve (square root and reachability check, in
//! chain order) first, then the revolute angles, so that their `atan` calls overlap
//! (docs/performance.md, "The angles after the solves").

fn expansion(robot: &str) -> String {
    let path = format!("{}/../robots/{robot}.robot", env!("CARGO_MANIFEST_DIR"));
    let source = std::fs::read_to_string(&path).expect("model text");
    let vis: syn::Visibility = syn::parse_quote!(pub);
    let name: syn::Ident = syn::parse_quote!(robot);
    pkm_codegen::expand::compile_source(&source, &path, &vis, &name, None)
        .expect("compiles")
        .to_string()
}

/// The body of the generated function `name`, up to the next `fn`.
fn body<'a>(module: &'a str, name: &str) -> &'a str {
    let start = module.find(&format!("fn {name} <")).expect("the function");
    let rest = &module[start + 3..];
    &rest[..rest.find(" fn ").unwrap_or(rest.len())]
}

#[test]
fn revolute_angles_follow_every_solve() {
    for (robot, chains) in [("h4", 4), ("delta", 3), ("h4_rich", 4)] {
        let module = expansion(robot);
        for function in [
            "ikm_vector",
            "ikm_constraint_jacobians_vector",
            "control_step_vector",
        ] {
            let f = body(&module, function);
            let roots: Vec<usize> = f
                .match_indices("sqrt_discriminant (")
                .map(|m| m.0)
                .collect();
            let angles: Vec<usize> = (1..=chains)
                .filter_map(|k| f.find(&format!("let q_{k} =")))
                .filter(|&at| {
                    f[at..]
                        .split(';')
                        .next()
                        .is_some_and(|s| s.contains("revolute_angle"))
                })
                .collect();
            assert_eq!(
                (roots.len(), angles.len()),
                (chains, chains),
                "{robot} {function}"
            );
            assert!(roots.last() < angles.iter().min(), "{robot} {function}");
            // The roots are checked in chain order.
            for (k, at) in roots.iter().enumerate() {
                let call = &f[*at..*at + 40];
                assert!(
                    call.contains(&format!("({}usize", k + 1)),
                    "{robot} {function}: {call}"
                );
            }
        }
    }
}
