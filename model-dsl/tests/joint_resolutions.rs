//! The `resolution` clause of an actuator: one encoder count per joint, in SI, copied to every
//! chain of a template; the robots' declared figures. (Its mistakes are golden diagnostics:
//! `tests/diagnostics/actuator_resolution/`.)

use pkm_dsl::ir::Model;
use std::f64::consts::TAU;

fn compile(src: &str) -> Model {
    pkm_dsl::compile(src).unwrap_or_else(|d| panic!("{}", d.render("t.robot", src)))
}

/// A three-chain linear delta whose actuator statement is `actuator`.
fn linear_delta(actuator: &str) -> String {
    format!(
        "robot t;\npose {{ x: length; y: length; z: length; }}\nconst alpha = [90 deg, 210 deg, 330 deg];\nchain i in 1..3 {{\n    let t = 200 mm * [cos(alpha[i]), sin(alpha[i]), 0];\n    {actuator}\n    closure distance(t + q * ez, [x, y, z]) = 250 mm;\n    branch max;\n}}\n"
    )
}

fn resolutions(m: &Model) -> Vec<Option<f64>> {
    m.chains.iter().map(|c| c.joint_resolution).collect()
}

#[test]
fn a_template_gives_every_chain_the_resolution_in_si() {
    let m = compile(&linear_delta(
        "actuator q prismatic in 0 mm .. 500 mm resolution 0.0125 mm;",
    ));
    assert_eq!(resolutions(&m), [Some(1.25e-5); 3]);
    assert_eq!(m.chains[0].limits, Some((0.0, 0.5)));
    // Without the clause: none.
    let m = compile(&linear_delta("actuator q prismatic;"));
    assert_eq!(resolutions(&m), [None; 3]);
}

#[test]
fn a_revolute_resolution_is_an_angle_folded_from_constants() {
    // `2 resolution`: the clause's word after a bare number is not read as its unit.
    let src = "robot t;\npose { x: length; z: length; }\nconst counts = 1048576;\nconst k = 1 rad;\nchain i in 1..2 {\n    let P = [(2 * i - 3) * 150 mm, 0 mm, 0 mm];\n    actuator q revolute in -k * 2 .. k * 2 resolution 360 deg / counts;\n    let B = P + 200 mm * [cos(q), 0, -sin(q)];\n    closure distance([x, 0 mm, z], B) = 400 mm;\n    branch +;\n}\n";
    let m = compile(src);
    assert_eq!(resolutions(&m), [Some(TAU / 1048576.0); 2]);
    assert_eq!(m.chains[1].limits, Some((-2.0, 2.0)));
}

/// The figures each robot declares for its motor encoders (their sources are commented in
/// the model files).
#[test]
fn the_robots_declare_their_encoders() {
    let read = |path: &str| {
        let path = format!("{}/../{path}", env!("CARGO_MANIFEST_DIR"));
        let src = std::fs::read_to_string(&path).expect("read robot");
        pkm_dsl::compile(&src).unwrap_or_else(|d| panic!("{}", d.render(&path, &src)))
    };
    let turn_in_2_20 = TAU / 1048576.0;
    for (path, chains, resolution) in [
        ("robots/h4.robot", 4, turn_in_2_20),
        ("robots/h4_rich.robot", 4, turn_in_2_20),
        ("robots/delta.robot", 3, turn_in_2_20),
        ("robots/linear_delta.robot", 3, 1.25e-5),
        ("robots/gough_stewart.robot", 6, 1e-6),
        (
            "examples/printer-calibration/robot/delta_printer.robot",
            3,
            1.25e-5,
        ),
    ] {
        let m = read(path);
        assert_eq!(resolutions(&m), vec![Some(resolution); chains], "{path}");
    }
}
