//! `pkmc calibrate`: bad data files give a clear error with exit code 2 and write nothing; the
//! shipped example identifies the simulated robot; the interpreted model agrees with the
//! generated robots, so the command works for any model file.

mod common;
#[path = "calibrate/printer.rs"]
mod printer;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::{Rng, assert_close, pkmc, repo, robot_path, uniform_in};
use pkm::ParallelRobot;
use pkm::calibration::data::{Columns, write_observations};
use pkm::calibration::{
    CalibrationConfig, CalibrationModel, Measured, Observation, RobotModel, identify,
};
use pkm::params_file::{from_toml, parse_slots};
use pkm::robots::{
    delta, elbow_3rrr, gough_stewart, h4, helical_delta, linear_delta, three_prs, tricept,
};
use pkmc::calibrate::{InterpretedModel, Request, run};
use pkmc::eval::Evaluator;

fn bad_file(name: &str) -> String {
    format!("{}/tests/calibrate/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// The shipped example data set (H4, tracker x, y, z, theta and gripper).
const EXAMPLE: &str = "examples/calibration/h4_tracker.csv";

/// A scratch file `name` holding `text`; its path.
fn scratch_file(name: &str, text: &str) -> String {
    let path = scratch(name);
    std::fs::write(&path, text).expect("scratch");
    path.to_string_lossy().into_owned()
}

/// `pkmc calibrate robots/h4.robot --data DATA [--out OUT] [extra]`.
fn calibrate_h4(data: &str, out: Option<&Path>, extra: &[&str]) -> Output {
    let model = robot_path("h4");
    let out = out.map(|o| o.to_string_lossy().into_owned());
    let mut args = vec!["calibrate", &model, "--data", data];
    if let Some(out) = &out {
        args.extend(["--out", out]);
    }
    args.extend(extra);
    pkmc(&args)
}

/// The stdout of a run that must have succeeded (exit code 0; stderr shown otherwise).
fn succeeded(o: &Output) -> String {
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The interpreted model of `robots/NAME.robot`.
fn interpreted(name: &str) -> InterpretedModel {
    let source = std::fs::read_to_string(robot_path(name)).expect("model");
    InterpretedModel::new(Evaluator::from_source(&source, name).expect("model"))
}

/// The measured pose coordinates of `o`, 0 where unmeasured.
fn measured_pose(o: &Observation) -> Vec<f64> {
    o.pose.iter().map(|m| m.map_or(0.0, |m| m.value)).collect()
}

/// A pose uniform in the delta test box: x, y in [-0.3, 0.3] m, z in [-1.1, -0.8] m.
fn delta_pose(rng: &mut Rng) -> [f64; 3] {
    uniform_in(rng, [(-0.3, 0.3), (-0.3, 0.3), (-1.1, -0.8)])
}

/// A pose uniform in a box of the elbow-actuated 3-RRR's test workspace: x, y in [-20, 20] mm,
/// phi in [-8, 8] deg.
fn elbow_3rrr_pose(rng: &mut Rng) -> [f64; 3] {
    let phi = 8f64.to_radians();
    uniform_in(rng, [(-0.02, 0.02), (-0.02, 0.02), (-phi, phi)])
}

/// A pose uniform in a box of the helical Delta's test workspace (every chain solved
/// numerically): x, y in [-20, 20] mm, z in [-275, -245] mm.
fn helical_delta_pose(rng: &mut Rng) -> [f64; 3] {
    uniform_in(rng, [(-0.02, 0.02), (-0.02, 0.02), (-0.275, -0.245)])
}

/// A pose uniform in a box of the Tricept's test workspace (a passive centre leg): x, y in
/// [-100, 100] mm, z in [700, 900] mm.
fn tricept_pose(rng: &mut Rng) -> [f64; 3] {
    uniform_in(rng, [(-0.1, 0.1), (-0.1, 0.1), (0.7, 0.9)])
}

/// A pose uniform in a box of the 3-PRS head's test workspace (dependent coordinates): z in
/// [-60, 60] mm, both tilts in [-15, 15] deg.
fn three_prs_pose(rng: &mut Rng) -> [f64; 3] {
    let t = 15f64.to_radians();
    uniform_in(rng, [(-0.06, 0.06), (-t, t), (-t, t)])
}

/// A fresh output path in the test scratch directory (no file there).
fn scratch(name: &str) -> PathBuf {
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_file(&path);
    path
}

/// `pkmc calibrate robots/h4.robot --data DATA --out OUT [extra]` must fail with exit code 2,
/// one error line containing `expected`, no report, and no output file.
fn refused(data: &str, extra: &[&str], expected: &str) {
    let out = scratch(&format!("refused-{}.toml", expected.len()));
    let o = calibrate_h4(data, Some(&out), extra);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{data}: exit code; stderr: {stderr}"
    );
    assert!(
        stderr.starts_with("error: ") && stderr.contains(expected),
        "{data}: expected `{expected}` in\n{stderr}"
    );
    assert_eq!(stderr.lines().count(), 1, "{data}: one line\n{stderr}");
    assert!(o.stdout.is_empty(), "{data}: printed a report");
    assert!(!out.exists(), "{data}: wrote {}", out.display());
    let mut tmp = out.into_os_string();
    tmp.push(".tmp");
    assert!(!Path::new(&tmp).exists(), "{data}: left a temporary file");
}

#[test]
fn bad_data_files_exit_2_with_the_line_and_write_nothing() {
    let cases = [
        (
            "nan.csv",
            "line 5, column `q3`: non-finite value (NaN or infinity)",
        ),
        (
            "infinite.csv",
            "line 11, column `y`: non-finite value (NaN or infinity)",
        ),
        (
            "missing_joint_column.csv",
            "line 1, column `q3`: no column for this joint",
        ),
        (
            "missing_joint_value.csv",
            "line 13, column `q2`: empty joint value",
        ),
        (
            "duplicate_column.csv",
            "line 1, column `x`: column given twice (first as column 5)",
        ),
        (
            "wrong_field_count.csv",
            "line 8: 7 fields, the header has 8",
        ),
        (
            "unknown_name.csv",
            "line 1, column `yaw`: unknown column name (known: q1, q2, q3, q4, x, y, z, theta, gripper, sigma_x",
        ),
        (
            "not_a_number.csv",
            "line 4, column `x`: `0.1.2` is not a number",
        ),
        (
            "negative_sigma.csv",
            "line 5, column `sigma_x`: standard deviation must be positive",
        ),
        (
            "sigma_without_column.csv",
            "line 1, column `sigma_x`: a sigma column without the column it belongs to",
        ),
        ("empty.csv", "line 1: the file is empty"),
        ("no_data_rows.csv", "line 2: no data rows after the header"),
        (
            "two_observations.csv",
            "too few observations: 2 observations with 8 measured values cannot identify 17 parameters",
        ),
        (
            "unreachable_pose.csv",
            "line 33: the motors do not reach a pose of the working mode",
        ),
        (
            "rank_deficient.csv",
            "rank deficient: these data identify only 4 of 17 parameters",
        ),
    ];
    for (file, expected) in cases {
        // Too few and too alike poses are least squares' refusals: with the priors of the
        // tolerances the same data calibrate (and the held-out check judges the fit).
        let least_squares = ["two_observations.csv", "rank_deficient.csv"].contains(&file);
        let extra: &[&str] = if least_squares { &["--no-priors"] } else { &[] };
        refused(
            &bad_file(file),
            extra,
            &format!("{}: {expected}", bad_file(file)),
        );
    }
}

#[test]
fn bad_start_file_model_or_arguments_exit_2_and_write_nothing() {
    let data = repo(EXAMPLE);
    let start = scratch_file(
        "start-unknown.toml",
        "robot = \"h4\"\n[params]\n\"l[5]\" = 0.3\n",
    );
    refused(
        &data,
        &["--start", &start],
        "line 3: unknown parameter `l[5]`",
    );
    let start = scratch_file("start-delta.toml", "robot = \"delta\"\n[params]\n");
    refused(
        &data,
        &["--start", &start],
        "holds parameters of robot `delta`, not `h4`",
    );
    refused(
        &data,
        &["--fixed", "h,w"],
        "unknown parameter `w` in the fixed set",
    );
    refused(&bad_file("absent.csv"), &[], "cannot read data file");
    // An output directory that does not exist: the identification succeeds, the write fails.
    let missing_dir = scratch("no-such-dir").join("h4.toml");
    let o = calibrate_h4(&data, Some(&missing_dir), &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.is_empty() && String::from_utf8_lossy(&o.stderr).contains("cannot write"));
    // A model that does not compile.
    let model = scratch_file("broken.robot", "robot broken;\npose { x: length; }\n");
    let out = scratch("broken.toml");
    let o = pkmc(&[
        "calibrate",
        &model,
        "--data",
        &data,
        "--out",
        &out.to_string_lossy(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!out.exists());
    // Usage errors are exit code 2 too (clap), and write nothing.
    let o = pkmc(&[
        "calibrate",
        &robot_path("h4"),
        "--out",
        &out.to_string_lossy(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!out.exists());
}

#[test]
fn the_example_identifies_the_simulated_h4() {
    let out = scratch("h4-calibrated.toml");
    let data = repo(EXAMPLE);
    let stdout = succeeded(&calibrate_h4(&data, Some(&out), &[]));
    for part in [
        "robot `h4`: 50 observations",
        "numerical rank 17",
        "priors (declared tolerances) on 16 slots",
        "4 directions the data see no better than the priors",
        "no extra pose coordinate or distance at these observations would see it",
        "name         unit        nominal            tolerance     identified      sigma     change",
        "-3.0000 .. +10.0000",
        "residuals before (start parameters):",
        "residuals after (",
        "pose translation",
        "wrote ",
    ] {
        assert!(stdout.contains(part), "`{part}` missing from\n{stdout}");
    }
    let text = std::fs::read_to_string(&out).expect("written");
    let identified = from_toml::<h4::Robot, 4, 1>(&text).expect("a parameter file");
    let identified = RobotModel::<h4::Robot, 4, 1>::slots(&identified);
    let truth = std::fs::read_to_string(repo("examples/calibration/h4_tracker_true.toml"))
        .expect("shipped");
    let truth = parse_slots(&truth, "h4", h4::PARAM_NAMES.as_slice()).expect("truth file");
    // l, L, h are identified; R[i] and d[i] only through R[i] - d[i]. The bound is a few
    // sigma (sigma about 0.03 mm with 0.02 mm tracker noise at 50 poses).
    let slot = |name: &str| {
        h4::PARAM_NAMES
            .iter()
            .position(|n| *n == name)
            .expect("slot")
    };
    let mut checks: Vec<(String, f64)> = Vec::new();
    for i in 1..=4 {
        for name in [format!("l[{i}]"), format!("L[{i}]")] {
            let s = slot(&name);
            checks.push((name, identified[s] - truth[s]));
        }
        let (r, d) = (slot(&format!("R[{i}]")), slot(&format!("d[{i}]")));
        let combination = (identified[r] - identified[d]) - (truth[r] - truth[d]);
        checks.push((format!("R[{i}] - d[{i}]"), combination));
    }
    checks.push(("h".into(), identified[slot("h")] - truth[slot("h")]));
    for (name, error) in checks {
        assert!(error.abs() < 0.15e-3, "{name}: error {:.4} mm", error * 1e3);
    }
}

#[test]
fn a_tracker_without_orientation_is_enough() {
    // The example without its theta column: x, y, z only.
    let text = std::fs::read_to_string(repo(EXAMPLE)).expect("shipped");
    let xyz: String = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let fields: Vec<&str> = l.split(',').collect();
            format!("{}\n", fields[..7].join(","))
        })
        .collect();
    assert!(xyz.starts_with("q1,q2,q3,q4,x,y,z\n"));
    let data = scratch_file("xyz.csv", &xyz);
    let stdout = succeeded(&calibrate_h4(&data, None, &[]));
    assert!(stdout.contains("150 weighted residuals") && !stdout.contains("pose rotation"));
}

/// The interpreted model of `robots/NAME.robot` and the generated `Rb` give the same
/// linearisation (1e-12 relative) and FKM at reachable poses drawn by `sample`.
fn interpreted_agrees<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    name: &str,
    sample: impl Fn(&mut Rng) -> [f64; N],
) {
    let interpreted = interpreted(name);
    let generated = RobotModel::<Rb, N, R>::new();
    assert_eq!(interpreted.param_names(), generated.param_names());
    assert_eq!(interpreted.pose_is_angle(), generated.pose_is_angle());
    assert_eq!(interpreted.sensors(), generated.sensors());
    // Away from the nominal values, so every parameter matters.
    let mut rng = Rng::new(5);
    let p: Vec<f64> = generated
        .nominal()
        .iter()
        .map(|v| v + rng.uniform(-1e-3, 1e-3))
        .collect();
    let mut checked = 0;
    for _ in 0..100 {
        let x = sample(&mut rng);
        let Ok(q) = generated.ikm(&p, &x) else {
            continue;
        };
        assert_close("q", &interpreted.ikm(&p, &x).expect("reachable"), &q, 1e-12);
        let a = interpreted.linearise(&p, &x, &q).expect("interpreted");
        let b = generated.linearise(&p, &x, &q).expect("generated");
        for (what, u, v) in [
            ("f", a.f.as_slice(), b.f.as_slice()),
            ("jx", a.jx.as_slice(), b.jx.as_slice()),
            ("jq", a.jq.as_slice(), b.jq.as_slice()),
            ("fp", a.fp.as_slice(), b.fp.as_slice()),
            ("h", a.h.as_slice(), b.h.as_slice()),
            ("hx", a.hx.as_slice(), b.hx.as_slice()),
            ("hq", a.hq.as_slice(), b.hq.as_slice()),
            ("hp", a.hp.as_slice(), b.hp.as_slice()),
        ] {
            assert_close(&format!("{name} {what}"), u, v, 1e-12);
        }
        let start: Vec<f64> = x.iter().map(|v| v + 1e-3).collect();
        if let Ok(xg) = generated.fkm(&p, &q, &start) {
            let xi = interpreted.fkm(&p, &q, &start).expect("interpreted FKM");
            assert_close(&format!("{name} fkm"), &xi, &xg, 1e-12);
            checked += 1;
        }
    }
    assert!(checked > 50, "{name}: only {checked} poses checked");
}

#[test]
fn interpreted_model_agrees_with_the_generated_robots() {
    let t = 30f64.to_radians();
    let h4_box = [(-0.1, 0.1), (-0.1, 0.1), (-0.45, -0.35), (-t, t)];
    interpreted_agrees::<h4::Robot, 4, 1>("h4", |r| uniform_in(r, h4_box));
    interpreted_agrees::<delta::Robot, 3, 1>("delta", delta_pose);
    let linear_delta_box = [(-0.06, 0.06), (-0.06, 0.06), (0.0, 0.2)];
    interpreted_agrees::<linear_delta::Robot, 3, 1>("linear_delta", |r| {
        uniform_in(r, linear_delta_box)
    });
    let a = 10f64.to_radians();
    let gough_stewart_box = [
        (-0.1, 0.1),
        (-0.1, 0.1),
        (0.6, 0.8),
        (-a, a),
        (-a, a),
        (-a, a),
    ];
    interpreted_agrees::<gough_stewart::Robot, 6, 2>("gough_stewart", |r| {
        uniform_in(r, gough_stewart_box)
    });
    interpreted_agrees::<helical_delta::Robot, 3, 1>("helical_delta", helical_delta_pose);
    interpreted_agrees::<elbow_3rrr::Robot, 3, 1>("elbow_3rrr", elbow_3rrr_pose);
    interpreted_agrees::<tricept::Robot, 3, 1>("tricept", tricept_pose);
    interpreted_agrees::<three_prs::Robot, 3, 1>("three_prs", three_prs_pose);
}

#[test]
fn interpreted_identification_equals_the_generated_one_on_the_example() {
    let text = std::fs::read_to_string(repo(EXAMPLE)).expect("shipped");
    let generated = RobotModel::<h4::Robot, 4, 1>::new();
    let observations =
        pkm::calibration::data::read_for_model(&generated, &text).expect("valid data");
    let config = CalibrationConfig::default();
    let g = identify(&generated, &generated.nominal(), &observations, &config).expect("identifies");
    let interpreted = interpreted("h4");
    let i =
        identify(&interpreted, &interpreted.nominal(), &observations, &config).expect("identifies");
    assert_eq!(i.identifiability.held, g.identifiability.held);
    assert_close("params", &i.params, &g.params, 1e-9);
}

/// Noise-free simulated measurements (x, y, z) of `Rb` with geometric errors, at 40 poses
/// drawn by `sample`.
fn campaign<Rb: ParallelRobot<f64, 3, 1>>(
    rng: &mut Rng,
    sample: fn(&mut Rng) -> [f64; 3],
) -> Vec<Observation> {
    let model = RobotModel::<Rb, 3, 1>::new();
    let truth: Vec<f64> = model
        .nominal()
        .iter()
        .map(|v| v + rng.uniform(-1e-3, 1e-3))
        .collect();
    let mut observations = Vec::new();
    while observations.len() < 40 {
        let x = sample(rng);
        let Ok(q) = model.ikm(&truth, &x) else {
            continue;
        };
        let mut o = Observation::motors(q, 3, 1);
        for (m, v) in o.pose.iter_mut().zip(x) {
            *m = Some(Measured::new(v));
        }
        observations.push(o);
    }
    observations
}

/// `pkmc calibrate` on `campaign::<Rb>`: the report names the robot, the identified set
/// reproduces every measured pose (noise-free data: the fit is exact), `run` writes nothing.
fn calibrates_through_the_command<Rb: ParallelRobot<f64, 3, 1>>(
    name: &str,
    seed: u64,
    sample: fn(&mut Rng) -> [f64; 3],
) {
    let mut rng = Rng::new(seed);
    let observations = campaign::<Rb>(&mut rng, sample);
    let model = RobotModel::<Rb, 3, 1>::new();
    let data = scratch(&format!("{name}.csv"));
    std::fs::write(
        &data,
        write_observations(&Columns::of(&model), &observations, "noise-free"),
    )
    .expect("scratch");
    let out = scratch(&format!("{name}.toml"));
    let (report, output) = run(&Request {
        model: robot_path(name).into(),
        data: data.clone(),
        out: Some(out.clone()),
        start: None,
        fixed: Vec::new(),
        distances: None,
        folds: 10,
        // Noise-free data: without the declared tolerances as priors the fit is exact.
        no_priors: true,
    })
    .expect("calibrates");
    assert!(
        report.contains(&format!("robot `{name}`: 40 observations")),
        "{report}"
    );
    let (path, text) = output.expect("an output");
    assert_eq!(path, out);
    assert!(!out.exists(), "run() itself writes nothing");
    let identified = parse_slots(&text, name, &model.param_names()).expect("parameter file");
    for o in &observations {
        let x = model
            .fkm(&identified, &o.q, &measured_pose(o))
            .expect("fkm");
        assert_close("pose", &x, &measured_pose(o), 1e-9);
    }
}

#[test]
fn another_model_calibrates_through_the_command_too() {
    calibrates_through_the_command::<delta::Robot>("delta", 3, delta_pose);
}

#[test]
fn a_planar_model_with_a_law_of_cosines_closure_calibrates_through_the_command_too() {
    calibrates_through_the_command::<elbow_3rrr::Robot>("elbow_3rrr", 5, elbow_3rrr_pose);
}

#[test]
fn a_model_solved_numerically_calibrates_through_the_command_too() {
    calibrates_through_the_command::<helical_delta::Robot>("helical_delta", 4, helical_delta_pose);
}

#[test]
fn a_model_with_a_passive_leg_calibrates_through_the_command_too() {
    calibrates_through_the_command::<tricept::Robot>("tricept", 6, tricept_pose);
}

#[test]
fn a_model_with_dependent_coordinates_calibrates_through_the_command_too() {
    calibrates_through_the_command::<three_prs::Robot>("three_prs", 7, three_prs_pose);
}
