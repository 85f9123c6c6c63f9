//! The `tolerance` clause of a parameter: its forms, their slots in SI, and what is refused.

use pkm_dsl::ir::Model;

/// A two-chain model whose parameters are declared by `params` (they must declare `L[2]`, `l`,
/// `b[2]` (points) and `c` (a point)).
fn model(params: &str) -> String {
    format!(
        "robot tiny;\npose {{ x: length; z: length; }}\n{params}\nchain i in 1..2 {{\n    let P = b[i] + c;\n    actuator q revolute;\n    let B = P + l * [cos(q), 0, -sin(q)];\n    closure distance([x, 0 mm, z], B) = L[i];\n    branch +;\n}}\n"
    )
}

fn compile(params: &str) -> Model {
    let src = model(params);
    pkm_dsl::compile(&src).unwrap_or_else(|d| panic!("{}", d.render("tiny.robot", &src)))
}

/// The rendered diagnostics of a model that must fail.
fn refused(params: &str) -> String {
    let src = model(params);
    match pkm_dsl::compile(&src) {
        Ok(_) => panic!("compiled:\n{src}"),
        Err(d) => d.render("tiny.robot", &src),
    }
}

const POINTS: &str =
    "param b[2] = [[-150 mm, 0 mm, 0 mm], [150 mm, 0 mm, 0 mm]];\nparam c = [0 mm, 0 mm, 10 mm];";

/// Every slot's tolerance, in slot (`PARAM_NAMES`) order.
fn slots(m: &Model) -> Vec<Option<(f64, f64)>> {
    m.params
        .iter()
        .flat_map(|p| p.tolerance.iter().copied())
        .collect()
}

fn close(a: Option<(f64, f64)>, b: (f64, f64)) -> bool {
    a.is_some_and(|(lo, hi)| (lo - b.0).abs() < 1e-15 && (hi - b.1).abs() < 1e-15)
}

#[test]
fn symmetric_and_range_tolerances_are_si_offsets_per_slot() {
    let m = compile(&format!(
        "param L[2] = 400 mm tolerance -3 mm .. 10 mm;\nparam l = 200 mm tolerance 0.2 mm;\n{POINTS}"
    ));
    let t = slots(&m);
    assert_eq!(t.len(), m.param_slots);
    assert_eq!(t[0], Some((-0.003, 0.01)));
    assert_eq!(t[1], Some((-0.003, 0.01)));
    assert!(close(t[2], (-0.0002, 0.0002)), "{:?}", t[2]);
    // No clause: no tolerance on any slot of b and c.
    assert!(t[3..].iter().all(Option::is_none), "{t:?}");
    for p in &m.params {
        assert_eq!(p.tolerance.len(), p.nominal.len(), "{}", p.name);
    }
}

#[test]
fn a_list_gives_one_tolerance_per_element_and_a_point_shares_it_with_its_coordinates() {
    let m = compile(
        "param L[2] = 400 mm tolerance [0.1 mm, -1 mm .. 2 mm];\nparam l = 200 mm;\nparam b[2] = [[-150 mm, 0 mm, 0 mm], [150 mm, 0 mm, 0 mm]] tolerance [1 mm, 2 mm];\nparam c = [0 mm, 0 mm, 10 mm] tolerance 0.5 mm .. 1 mm;",
    );
    let t = slots(&m);
    assert!(close(t[0], (-1e-4, 1e-4)), "{:?}", t[0]);
    assert!(close(t[1], (-1e-3, 2e-3)), "{:?}", t[1]);
    assert_eq!(t[2], None);
    // b[1].x, .y, .z, then b[2].x, .y, .z, then c.x, .y, .z: one range for all three
    // coordinates (which need not contain the nominal value).
    let expected = [(-1e-3, 1e-3), (-2e-3, 2e-3), (5e-4, 1e-3)];
    for (k, slot) in t.iter().enumerate().skip(3) {
        let want = expected[(k - 3) / 3];
        assert!(close(*slot, want), "slot {k}: {slot:?}");
    }
    assert_eq!(t.len(), 12);
}

#[test]
fn tolerances_are_constant_expressions_folded_like_nominal_values() {
    let m = compile(&format!(
        "const tol = 0.25 mm;\nconst each = [0.1 mm, 0.3 mm];\nparam L[2] = 400 mm tolerance each;\nparam l = 200 mm tolerance -2 * tol .. tol + 0.05 mm;\n{POINTS}"
    ));
    let t = slots(&m);
    assert!(close(t[0], (-1e-4, 1e-4)), "{:?}", t[0]);
    assert!(close(t[1], (-3e-4, 3e-4)), "{:?}", t[1]);
    assert!(close(t[2], (-5e-4, 3e-4)), "{:?}", t[2]);
}

#[test]
fn an_angle_parameter_takes_an_angle_tolerance() {
    let src = "robot r;\npose { z: length; }\nparam tilt = 0 deg tolerance 0.5 deg;\nparam k = 2 tolerance 0.1;\nchain 1 {\n    actuator q prismatic;\n    closure distance([0 m, 0 m, z], [k * 0.1 m * cos(tilt), 0.3 m, q]) = 0.5 m;\n    branch max;\n}\n";
    let m = pkm_dsl::compile(src).unwrap_or_else(|d| panic!("{}", d.render("r.robot", src)));
    let half = 0.5_f64.to_radians();
    assert!(close(m.params[0].tolerance[0], (-half, half)));
    // `2 tolerance`: the clause's word after a plain number is not read as a unit.
    assert!(close(m.params[1].tolerance[0], (-0.1, 0.1)));
}

#[test]
fn wrong_tolerances_are_reported_with_a_hint() {
    let cases = [
        (
            "param l = 200 mm tolerance 0 mm;",
            "a tolerance must be positive",
        ),
        (
            "param l = 200 mm tolerance -0.1 mm;",
            "a tolerance must be positive",
        ),
        (
            "param l = 200 mm tolerance 1 mm .. -1 mm;",
            "empty tolerance range",
        ),
        (
            "param l = 200 mm tolerance 1 mm .. 1 mm;",
            "empty tolerance range",
        ),
        (
            "param l = 200 mm tolerance 0.1 deg;",
            "tolerance of `l` is angle (rad), but `l` is length (m)",
        ),
        (
            "param l = 200 mm tolerance 1e308 m * 10;",
            "tolerance of `l` is not finite",
        ),
        (
            "param l = 200 mm tolerance [0.1 mm];",
            "parameter `l` is not an array",
        ),
        (
            "param l = 200 mm tolerance x;",
            "tolerance of `l` is not a constant",
        ),
        (
            "param l = 200 mm tolerance -1 mm .. +1 mm;",
            "offsets take no `+` sign",
        ),
    ];
    for (line, want) in cases {
        let rendered = refused(&format!("param L[2] = 400 mm;\n{line}\n{POINTS}"));
        assert!(rendered.contains(want), "{line}:\n{rendered}");
        assert!(rendered.contains("= hint:"), "{line}:\n{rendered}");
    }
    let rendered = refused(&format!(
        "param L[2] = 400 mm tolerance [1 mm, 1 mm, 1 mm];\nparam l = 200 mm;\n{POINTS}"
    ));
    assert!(
        rendered.contains("the tolerance of `L` lists 3 values, but `L` has 2 elements"),
        "{rendered}"
    );
}

#[test]
fn a_constant_has_no_tolerance() {
    let rendered = refused(&format!(
        "const base = 400 mm tolerance 1 mm;\nparam L[2] = base;\nparam l = 200 mm;\n{POINTS}"
    ));
    assert!(
        rendered.contains("a constant is not calibrated: it has no tolerance"),
        "{rendered}"
    );
    assert!(rendered.contains("declare it with `param`"), "{rendered}");
    // One mistake, one message: the constant stays declared.
    assert_eq!(rendered.matches("error:").count(), 1, "{rendered}");
}

/// Every tolerance of every robot of robots/ is finite with lo < hi, one per slot.
#[test]
fn the_robots_declare_the_papers_ranges() {
    let read = |name: &str| {
        let path = format!("{}/../robots/{name}.robot", env!("CARGO_MANIFEST_DIR"));
        let src = std::fs::read_to_string(path).expect("read robot");
        pkm_dsl::compile(&src).unwrap_or_else(|d| panic!("{}", d.render(name, &src)))
    };
    for name in ["h4", "h4_rich"] {
        let m = read(name);
        let by_name = |n: &str| {
            let p = m.params.iter().find(|p| p.name == n).expect("param");
            assert!(p.tolerance.iter().all(|t| *t == p.tolerance[0]), "{n}");
            p.tolerance[0]
        };
        assert_eq!(by_name("L"), Some((-3e-3, 10e-3)), "{name}");
        assert_eq!(by_name("l"), Some((-0.4e-3, 0.6e-3)), "{name}");
        assert_eq!(by_name("R"), Some((-0.5e-3, 0.5e-3)), "{name}");
        assert_eq!(by_name("d"), Some((-0.1e-3, 0.1e-3)), "{name}");
        assert_eq!(by_name("h"), None, "{name}");
    }
    let gs = read("gough_stewart");
    for p in &gs.params {
        assert!(
            p.tolerance.iter().all(|t| *t == Some((-1e-3, 1e-3))),
            "{}: {:?}",
            p.name,
            p.tolerance
        );
    }
}
