//! Unit tests of the code generator through its public API (`pkm_codegen::expand` and
//! `pkm_codegen::expand::compile_source`), on the H4 model of `robots/h4.robot`.

use proc_macro2::{Literal, TokenStream, TokenTree};

/// `tests/`, so that `../robots/h4.robot` resolves as it does for `pkm`.
const MANIFEST_DIR: &str = env!("CARGO_MANIFEST_DIR");
const H4_SOURCE: &str = include_str!("../../robots/h4.robot");

/// `<head> "<lit>"` as tokens, the string literal built by proc-macro2 (so any model text
/// is escaped correctly).
fn input(head: &str, lit: &str) -> TokenStream {
    let mut t: TokenStream = head.parse().expect("valid tokens");
    t.extend([TokenTree::Literal(Literal::string(lit))]);
    t
}

fn expand_file(rel: &str) -> String {
    pkm_codegen::expand(input("pub mod h4 =", rel), Some(MANIFEST_DIR)).to_string()
}

fn expand_inline(source: &str) -> String {
    pkm_codegen::expand(input("pub mod h4 = inline", source), Some(MANIFEST_DIR)).to_string()
}

/// The string literal that follows the first `include_bytes` in `tokens`, unescaped (paths
/// here hold no escapes), if any.
fn include_path(tokens: &str) -> Option<String> {
    let at = tokens.find("include_bytes")?;
    let rest = &tokens[at..];
    let open = rest.find('"')? + 1;
    let close = open + rest[open..].find('"')?;
    Some(rest[open..close].to_owned())
}

#[test]
fn expanding_twice_gives_identical_tokens() {
    let a = expand_file("../robots/h4.robot");
    let b = expand_file("../robots/h4.robot");
    assert!(
        !a.contains("compile_error"),
        "h4.robot must compile: {a:.2000}"
    );
    assert!(a.contains("fn ikm"), "no ikm in the expansion");
    assert_eq!(a, b, "expansion is not deterministic");
    // Same for the inline form.
    assert_eq!(expand_inline(H4_SOURCE), expand_inline(H4_SOURCE));
    println!("expansion of h4.robot: {} characters of tokens", a.len());
}

#[test]
fn include_anchor_is_emitted() {
    let tokens = expand_file("../robots/h4.robot");
    let path = include_path(&tokens).expect("an include_bytes! anchor in the file expansion");
    let anchor = std::path::Path::new(&path);
    assert!(anchor.is_absolute(), "anchor path `{path}` is not absolute");
    let want = std::path::Path::new(MANIFEST_DIR)
        .join("../robots/h4.robot")
        .canonicalize()
        .unwrap();
    assert_eq!(
        anchor
            .canonicalize()
            .expect("anchor names an existing file"),
        want,
        "anchor `{path}` is not robots/h4.robot"
    );
    println!("anchor: include_bytes!({path:?})");

    let inline = expand_inline(H4_SOURCE);
    assert!(!inline.contains("compile_error"));
    assert!(
        !inline.contains("include_bytes"),
        "the inline form must not emit a file anchor"
    );
}

#[test]
fn model_error_gives_compile_error_and_stub() {
    // Mistake: an unknown name in the closure of the chain.
    let good = "closure distance(A, B) = L[i];";
    assert!(H4_SOURCE.contains(good));
    let bad_src = H4_SOURCE.replace(good, "closure distance(A, B) = Lx[i];");
    let offset = bad_src.find("Lx[i]").unwrap();
    let line = bad_src[..offset].matches('\n').count() + 1;
    let col = offset - bad_src[..offset].rfind('\n').map_or(0, |k| k + 1) + 1;
    let location = format!("<inline h4>:{line}:{col}");

    // The rendered diagnostic, from the library entry point.
    let vis: syn::Visibility = syn::parse_str("pub").unwrap();
    let ident: syn::Ident = syn::parse_str("h4").unwrap();
    let message =
        match pkm_codegen::expand::compile_source(&bad_src, "<inline h4>", &vis, &ident, None) {
            Ok(_) => panic!("a model with an unknown name compiled"),
            Err(m) => m,
        };
    println!("diagnostic:\n{message}");
    assert!(
        message.contains(&location),
        "no `{location}` in:\n{message}"
    );
    assert!(
        message.contains("Lx"),
        "the diagnostic does not name `Lx`:\n{message}"
    );

    // The macro expansion: compile_error! with that message, then a stub module.
    let tokens = expand_inline(&bad_src);
    assert!(
        tokens.contains("compile_error"),
        "no compile_error in {tokens}"
    );
    let literal = Literal::string(&message).to_string();
    assert!(
        tokens.contains(&literal),
        "the compile_error does not carry the rendered diagnostic:\n{tokens}"
    );
    assert!(tokens.contains("mod h4"), "no stub module: {tokens}");
    assert!(tokens.contains("fn ikm"), "the stub has no ikm: {tokens}");
    assert_eq!(tokens.matches("compile_error").count(), 1, "one error only");
}

#[test]
fn absolute_path_and_missing_file_are_refused() {
    let abs = std::path::Path::new(MANIFEST_DIR)
        .join("../robots/h4.robot")
        .to_string_lossy()
        .into_owned();
    let tokens = expand_file(&abs);
    assert!(
        tokens.contains("compile_error"),
        "absolute path accepted: {tokens:.500}"
    );
    assert!(
        tokens.contains("absolute"),
        "message does not say `absolute`: {tokens:.1000}"
    );
    assert!(!tokens.contains("include_bytes"));
    assert!(tokens.contains("fn ikm"), "no stub after the error");

    let tokens = expand_file("../robots/no-such-robot.robot");
    assert!(tokens.contains("compile_error"), "missing file accepted");
    assert!(
        tokens.contains("cannot read"),
        "message does not say `cannot read`: {tokens:.1000}"
    );
    assert!(tokens.contains("no-such-robot.robot"));
    assert!(tokens.contains("fn ikm"), "no stub after the error");
}

#[test]
fn cse_shares_repeated_subterms() {
    use pkm::robots::h4::OP_COUNTS;
    println!("h4 operation counts [adds, muls, divs, calls]: after CSE / before CSE");
    for (name, after, before) in OP_COUNTS {
        println!(
            "  {name:<22} {after:?} (total {}) / {before:?} (total {})",
            after.iter().sum::<u64>(),
            before.iter().sum::<u64>()
        );
    }
    let (_, after, before) = OP_COUNTS
        .iter()
        .find(|(n, _, _)| *n == "constraint_jacobians")
        .expect("constraint_jacobians in OP_COUNTS");
    let (a, b): (u64, u64) = (after.iter().sum(), before.iter().sum());
    assert!(a > 0, "no operations counted");
    assert!(a < b, "CSE did not shrink constraint_jacobians: {a} >= {b}");
    for k in 0..4 {
        assert!(
            after[k] <= before[k],
            "count {k} grew with CSE: {after:?} vs {before:?}"
        );
    }
}
