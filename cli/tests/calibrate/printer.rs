//! `pkmc calibrate` on the data printer owners have: probe heights and caliper distances with
//! the model's tolerances as priors (the shipped example of `examples/printer-calibration`),
//! the held-out check's refusal, and the data mistakes it names (a distance naming a missing
//! observation, `;` separators, a file in millimetres). A module of `calibrate.rs` (one test
//! binary fewer to link).

use std::path::{Path, PathBuf};

use super::common::{Rng, pkmc, repo, robot_path};
use pkm::calibration::data::{Columns, write_observations};
use pkm::calibration::{CalibrationModel, Measured, Observation};
use pkm::params_file::parse_slots;
use pkmc::calibrate::InterpretedModel;
use pkmc::eval::Evaluator;

const PRINTER: &str = "examples/printer-calibration/robot/delta_printer.robot";
const PROBES: &str = "examples/printer-calibration/data/probes.csv";
const DISTANCES: &str = "examples/printer-calibration/data/distances.csv";
const TRUTH: &str = "examples/printer-calibration/data/truth.toml";

fn scratch(name: &str) -> PathBuf {
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_file(&path);
    path
}

fn scratch_file(name: &str, text: &str) -> String {
    let path = scratch(name);
    std::fs::write(&path, text).expect("scratch");
    path.to_string_lossy().into_owned()
}

/// `pkmc calibrate` on the printer model with `args`.
fn calibrate_printer(args: &[&str]) -> std::process::Output {
    let model = repo(PRINTER);
    let mut all = vec!["calibrate", model.as_str()];
    all.extend_from_slice(args);
    pkmc(&all)
}

fn printer() -> InterpretedModel {
    let source = std::fs::read_to_string(repo(PRINTER)).expect("model");
    InterpretedModel::new(Evaluator::from_source(&source, "delta_printer").expect("model"))
}

/// Exit code 2, stderr containing every `expected`, nothing printed, `out` not written.
fn assert_refused(o: &std::process::Output, out: &Path, expected: &[&str]) -> String {
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "stderr: {stderr}");
    for e in expected {
        assert!(stderr.contains(e), "expected `{e}` in\n{stderr}");
    }
    assert!(o.stdout.is_empty(), "printed a report");
    assert!(!out.exists(), "wrote {}", out.display());
    stderr
}

#[test]
fn the_printer_example_calibrates_from_probes_and_distances() {
    let out = scratch("printer.toml");
    let (probes, distances) = (repo(PROBES), repo(DISTANCES));
    let o = calibrate_printer(&[
        "--data",
        &probes,
        "--distances",
        &distances,
        "--out",
        &out.to_string_lossy(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    println!("{stdout}");
    for expected in [
        "44 observations",
        "15 distances",
        "priors (declared tolerances) on 10 slots",
        "no measurement sees a rotation of the whole frame about z (dangle[1] + dangle[2] + dangle[3])",
        "held-out check (10-fold cross-validation over 52 values)",
        "+-0.2000",
    ] {
        assert!(
            stdout.contains(expected),
            "expected `{expected}` in\n{stdout}"
        );
    }
    let robot = printer();
    let names = robot.param_names();
    let identified = parse_slots(
        &std::fs::read_to_string(&out).expect("written"),
        "delta_printer",
        &names,
    )
    .expect("a parameter file");
    let truth = parse_slots(
        &std::fs::read_to_string(repo(TRUTH)).expect("truth"),
        "delta_printer",
        &names,
    )
    .expect("the truth file");
    for (s, name) in names.iter().enumerate() {
        if name.starts_with("rod") {
            let off = identified[s] - truth[s];
            assert!(
                off.abs() <= 2e-4,
                "{name} off by {off} m, beyond its tolerance"
            );
        }
    }
}

#[test]
fn a_distance_naming_a_missing_observation_is_refused_with_its_line() {
    let out = scratch("missing.toml");
    let distances = scratch_file("missing.csv", "a,b,distance\n38,41,0.17\n39,99,0.17\n");
    let o = calibrate_printer(&[
        "--data",
        &repo(PROBES),
        "--distances",
        &distances,
        "--out",
        &out.to_string_lossy(),
    ]);
    assert_refused(
        &o,
        &out,
        &["missing.csv: line 3, column `b`: no observation has id `99`"],
    );
}

#[test]
fn a_file_separated_by_semicolons_is_named() {
    let out = scratch("semicolons.toml");
    let data = scratch_file("semicolons.csv", "q1;q2;q3;z\n0.18;0.18;0.18;0\n");
    let o = calibrate_printer(&["--data", &data, "--out", &out.to_string_lossy()]);
    assert_refused(
        &o,
        &out,
        &[
            "semicolons.csv: line 1: the header is one field with `;`",
            "separated by commas",
        ],
    );
}

#[test]
fn a_tracker_file_in_millimetres_gets_a_hint() {
    // The shipped H4 tracker file with its pose lengths written in mm.
    let text =
        std::fs::read_to_string(repo("examples/calibration/h4_tracker.csv")).expect("example");
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let mut mm = header.join(",") + "\n";
    for line in lines {
        let fields: Vec<String> = line
            .split(',')
            .zip(&header)
            .map(|(v, name)| match (*name, v.parse::<f64>()) {
                ("x" | "y" | "z" | "sigma_x" | "sigma_y" | "sigma_z", Ok(v)) => {
                    format!("{}", v * 1e3)
                }
                _ => v.to_owned(),
            })
            .collect();
        mm += &(fields.join(",") + "\n");
    }
    let out = scratch("mm.toml");
    let data = scratch_file("h4_tracker_mm.csv", &mm);
    let o = pkmc(&[
        "calibrate",
        &robot_path("h4"),
        "--data",
        &data,
        "--out",
        &out.to_string_lossy(),
    ]);
    let stderr = assert_refused(
        &o,
        &out,
        &[
            "hint: the data hold lengths up to",
            "if they are in millimetres, divide the lengths by 1000",
        ],
    );
    println!("{stderr}");
}

#[test]
fn a_fit_that_does_not_improve_the_held_out_residuals_is_refused() {
    // A printer exactly at its nominal geometry, probed at 37 points with 0.01 mm noise:
    // without priors, the fit can only follow the noise.
    let robot = printer();
    let nominal = robot.nominal();
    let mut rng = Rng::new(5);
    let mut observations = Vec::new();
    for ring in 0..4 {
        let count = if ring == 0 { 1 } else { 6 * ring };
        for k in 0..count {
            let a = std::f64::consts::TAU * f64::from(k) / f64::from(count);
            let r = 0.025 * f64::from(ring);
            let z = 1e-5 * rng.normal();
            let q = robot
                .ikm(&nominal, &[r * a.cos(), r * a.sin(), z])
                .expect("reachable");
            let mut o = Observation::motors(q, 3, 0);
            o.pose[2] = Some(Measured::with_sigma(0.0, 1e-5));
            observations.push(o);
        }
    }
    let data = scratch_file(
        "nominal.csv",
        &write_observations(&Columns::of(&robot), &observations, ""),
    );
    let out = scratch("nominal.toml");
    let o = calibrate_printer(&[
        "--data",
        &data,
        "--no-priors",
        "--out",
        &out.to_string_lossy(),
    ]);
    let stderr = assert_refused(
        &o,
        &out,
        &["the fit does not improve the held-out residuals"],
    );
    println!("{stderr}");
    // With the priors too: there is nothing to correct, and the check says so.
    let o = calibrate_printer(&["--data", &data, "--out", &out.to_string_lossy()]);
    assert_refused(
        &o,
        &out,
        &["the fit does not improve the held-out residuals"],
    );
    // Without the check the fit is written.
    let o = calibrate_printer(&["--data", &data, "--folds", "0"]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("held-out check: skipped (--folds 0)"),
        "{stdout}"
    );
}
