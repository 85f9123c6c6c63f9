//! Closures the IKM solver cannot handle are reported at the closure, with a hint.

fn compile(src: &str) -> Result<String, String> {
    let vis: syn::Visibility = syn::parse_quote!(pub);
    let name: syn::Ident = syn::parse_quote!(robot);
    pkm_codegen::expand::compile_source(src, "shape.robot", &vis, &name, None)
        .map(|t| t.to_string())
}

fn one_chain(arm: &str, kind: &str, branch: &str) -> String {
    format!(
        "robot r;\npose {{ z: length; }}\nchain 1 {{\n    actuator q {kind};\n    let B = {arm};\n    closure distance([0 m, 0 m, z], B) = 0.5 m;\n    branch {branch};\n}}\n"
    )
}

#[test]
fn joint_inside_sqrt_is_refused() {
    let e = compile(&one_chain(
        "[0.1 m * sqrt(q / 1 rad), 0 m, 0 m]",
        "revolute",
        "+",
    ))
    .expect_err("refused");
    assert!(
        e.contains(
            "the IKM solver cannot handle the closure of chain 1: `q1` appears inside a square root"
        ),
        "{e}"
    );
    assert!(
        e.contains("--> shape.robot:6:5") && e.contains("= hint:"),
        "{e}"
    );
}

/// The error of a one-chain model with arm end `arm`, which must contain `expected`.
fn assert_refused(arm: &str, kind: &str, branch: &str, expected: &str) {
    let e = compile(&one_chain(arm, kind, branch)).expect_err("refused");
    assert!(e.contains(expected), "{e}");
}

#[test]
fn degree_above_two_is_refused() {
    assert_refused(
        "[0.1 m * cos(q) * cos(q) * cos(q), 0 m, 0 m]",
        "revolute",
        "+",
        "degree above 2",
    );
}

#[test]
fn ellipse_is_not_a_circle() {
    // cos^2 and sin^2 have different coefficients: not a cos q + b sin q = c.
    assert_refused(
        "[0.1 m * cos(q), 0.2 m * sin(q), 0 m]",
        "revolute",
        "+",
        "is not of the form a cos q + b sin q = c",
    );
}

#[test]
fn prismatic_joint_inside_sin_is_refused() {
    assert_refused(
        "[0.1 m * sin(q / 1 m * 1 rad), 0 m, 0 m]",
        "prismatic",
        "max",
        "appears inside a trigonometric function",
    );
}

#[test]
fn shifted_argument_is_accepted() {
    compile(&one_chain(
        "[0.3 m * cos(q + 0.2 rad), 0 m, 0.3 m * sin(q - 0.1 rad) - 0.3 m]",
        "revolute",
        "+",
    ))
    .expect_err("different phases: an ellipse");
    compile(&one_chain(
        "[0.3 m * cos(q + 0.2 rad), 0 m, 0.3 m * sin(q + 0.2 rad)]",
        "revolute",
        "+",
    ))
    .expect("circle with a phase");
}

/// A template line that fails in every copy is reported once, naming the other chains.
#[test]
fn a_template_line_is_reported_once() {
    let src = "robot r;\npose { x: length; y: length; z: length; }\nchain i in 1..3 {\n    actuator q revolute;\n    let B = [0.1 m * sqrt(q / 1 rad), 0 m, 0 m];\n    closure distance([x, y, z], B) = 0.5 m;\n    branch +;\n}\n";
    let e = compile(src).expect_err("refused");
    assert_eq!(e.matches("the IKM solver cannot handle").count(), 1, "{e}");
    assert!(
        e.contains(
            "chain 1: `q1` appears inside a square root (the same in chains 2 and 3: copies of one template line)"
        ),
        "{e}"
    );
    // Chains written one by one keep one diagnostic each (their lines differ).
    let apart: String = (1..=3)
        .map(|k| {
            format!("chain {k} {{\n    actuator q revolute;\n    let B = [0.1 m * sqrt(q / 1 rad), 0 m, 0 m];\n    closure distance([x, y, z], B) = 0.5 m;\n    branch +;\n}}\n")
        })
        .collect();
    let e = compile(&format!(
        "robot r;\npose {{ x: length; y: length; z: length; }}\n{apart}"
    ))
    .expect_err("refused");
    assert_eq!(e.matches("the IKM solver cannot handle").count(), 3, "{e}");
    assert!(!e.contains("copies of one template line"), "{e}");
}

/// A one-chain model whose closure has no closed form (a crank on a lead screw), the joint's
/// range `range` and branch `branch`.
fn screw(range: &str, branch: &str) -> String {
    format!(
        "robot r;\npose {{ z: length; }}\nchain 1 {{\n    actuator q revolute{range};\n    let B = [0.1 m * cos(q), 0.1 m * sin(q), 0.02 m * q / (360 deg)];\n    closure distance([0.05 m, 0 m, z], B) = 0.3 m;\n    branch {branch};\n}}\n"
    )
}

#[test]
fn without_a_closed_form_a_declared_range_gives_the_numeric_solve() {
    let code = compile(&screw(" in -170 deg .. 170 deg", "+")).expect("numeric solve");
    assert!(code.contains("solve_in_range"), "{code}");
    assert!(code.contains("RootSide :: Highest"), "{code}");
    let lowest = compile(&screw(" in -170 deg .. 170 deg", "-")).expect("numeric solve");
    assert!(lowest.contains("RootSide :: Lowest"), "{lowest}");
    // Without the range: the shape's error, whose hint says how to get the numeric solve.
    let e = compile(&screw("", "+")).expect_err("no range to search");
    assert!(
        e.contains("appears inside a polynomial term")
            && e.contains("solves the chain numerically"),
        "{e}"
    );
}

#[test]
fn closed_forms_are_kept_where_they_exist() {
    // A declared range does not turn a recognised shape into a numeric solve.
    let code = compile(&one_chain(
        "[0.3 m * cos(q), 0 m, 0.3 m * sin(q)]",
        "revolute in -90 deg .. 90 deg",
        "+",
    ))
    .expect("closed form");
    assert!(!code.contains("solve_in_range"), "{code}");
}
