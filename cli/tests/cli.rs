//! The `pkmc` binary: exit codes, diagnostics and output.

mod common;

use std::process::Output;

use common::{assert_close, pkmc, robot_path};
use pkm::robots::h4;

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).expect("UTF-8")
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).expect("UTF-8")
}

/// A copy of h4.robot with `edit` applied, written to a scratch file.
fn broken(name: &str, from: &str, to: &str) -> (String, String) {
    let text = common::robot_source("h4");
    assert!(text.contains(from));
    let text = text.replacen(from, to, 1);
    let path = format!("{}/{name}.robot", env!("CARGO_TARGET_TMPDIR"));
    std::fs::write(&path, &text).expect("scratch file");
    (path, text)
}

fn macro_diagnostics(text: &str, display: &str) -> String {
    let vis: syn::Visibility = syn::parse_quote!(pub);
    let name: syn::Ident = syn::parse_quote!(broken);
    pkm_codegen::expand::compile_source(text, display, &vis, &name, None)
        .expect_err("the model is broken")
}

#[test]
fn check_reports_the_macro_diagnostics_and_exits_1() {
    for (name, from, to) in [
        (
            "unknown_name",
            "let P = R[i] * a + s[i] * u;",
            "let P = R[i] * a + s[i] * w;",
        ),
        ("bad_unit", "param h = 60 mm;", "param h = 60 deg;"),
        ("syntax", "u) > 0;", "u) > 0"),
    ] {
        let (path, text) = broken(name, from, to);
        let out = pkmc(&["check", &path]);
        assert_eq!(out.status.code(), Some(1), "{name}: exit code");
        let want = macro_diagnostics(&text, &path);
        // As rustc shows the macro's compile_error: "error: " + the same text.
        assert_eq!(
            stderr(&out),
            format!("error: {want}\n"),
            "{name}: diagnostics"
        );
        assert!(stdout(&out).is_empty());
    }
}

#[test]
fn check_notes_the_implicit_unknowns_and_eval_prints_them() {
    let out = pkmc(&["check", &robot_path("three_prs")]);
    assert_eq!(out.status.code(), Some(0));
    let s = stdout(&out);
    assert!(
        s.contains("3 dof (z, alpha, beta; dependent x, y, psi)"),
        "{s}"
    );
    assert!(
        s.contains("\nnote: `x`, `y`, `psi` are solved numerically from 3 constraint equations"),
        "{s}"
    );
    let out = pkmc(&["eval", &robot_path("tricept"), "--pose", "0.1,-0.05,0.85"]);
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).expect("json");
    // The passive leg points at the platform centre: s = |p|, a = atan2(-y, z).
    let s = v["passive"]["s"].as_f64().expect("s");
    let a = v["passive"]["a"].as_f64().expect("a");
    assert!(
        (s - (0.1f64 * 0.1 + 0.05 * 0.05 + 0.85 * 0.85).sqrt()).abs() < 1e-15,
        "{v}"
    );
    assert!((a - 0.05f64.atan2(0.85)).abs() < 1e-15, "{v}");
    assert!(v.get("dependent").is_none(), "{v}");
}

#[test]
fn check_summarises_a_good_model() {
    let out = pkmc(&["check", &robot_path("h4")]);
    assert_eq!(out.status.code(), Some(0));
    let s = stdout(&out);
    // The summary, then one line per joint and one per parameter.
    assert_eq!(s.lines().count(), 10, "{s}");
    assert!(s.contains("robot `h4`, 4 dof (x, y, z, theta)"), "{s}");
    assert!(
        s.contains(
            "\n  joint `q1`: revolute, range -, resolution 360 deg / 1048576 (1048576 counts/rev)\n"
        ),
        "{s}"
    );
    assert!(
        s.contains("\n  param `L[4]`: nominal 550 mm, tolerance -3 .. +10 mm\n"),
        "{s}"
    );
    assert!(
        s.ends_with("\n  param `h`: nominal 60 mm, tolerance -\n"),
        "{s}"
    );
}

#[test]
fn missing_file_is_an_error() {
    let out = pkmc(&["check", "no/such/model.robot"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("cannot read model file `no/such/model.robot`"));
}

/// The entries row by row (the JSON's order; nalgebra stores columns).
fn row_major<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> Vec<f64> {
    (0..R)
        .flat_map(|i| (0..C).map(move |j| m[(i, j)]))
        .collect()
}

#[test]
fn eval_prints_json_that_agrees_with_the_generated_code() {
    let out = pkmc(&["eval", &robot_path("h4"), "--pose", "0.1,-0.1,-0.4,0.2"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).expect("JSON");
    let nums = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .expect("array")
            .iter()
            .flat_map(|e| match e.as_array() {
                Some(row) => row.iter().map(|x| x.as_f64().expect("number")).collect(),
                None => vec![e.as_f64().expect("number")],
            })
            .collect()
    };
    let p = h4::Params::<f64>::nominal();
    let x = h4::Pose::new(0.1, -0.1, -0.4, 0.2);
    let q = h4::ikm(&p, &x).expect("reachable");
    let jac = h4::jacobians(&p, &x, &q).expect("regular");
    let tej = h4::tej(&p, &x, &q).expect("tej");
    assert_close("q", &nums(&v["q"]), q.to_vector().as_slice(), 1e-12);
    assert_close("j", &nums(&v["j"]), &row_major(&jac.j), 1e-12);
    assert_close("tej", &nums(&v["tej"]), &row_major(&tej), 1e-12);
    assert_close("readings", &nums(&v["readings"]), &[0.8], 1e-12);
    assert_eq!(
        v["joint_names"],
        serde_json::json!(["q1", "q2", "q3", "q4"])
    );
}

/// The JSON `pkmc eval robots/h4.robot --pose POSE` prints, which must exit with status 1.
fn h4_eval_failure(pose: &str) -> serde_json::Value {
    let out = pkmc(&["eval", &robot_path("h4"), "--pose", pose, "--compact"]);
    assert_eq!(out.status.code(), Some(1));
    serde_json::from_str(&stdout(&out)).expect("JSON")
}

/// A pose outside a declared range (h4: theta in -45 deg .. 45 deg) is refused as the generated
/// IKM refuses it.
#[test]
fn eval_outside_a_pose_range_is_out_of_range() {
    let v = h4_eval_failure("0,0,-0.4,1.0");
    assert_eq!(v["error"]["kind"], "out_of_range");
    assert_eq!(v["error"]["variable"], "theta");
    assert_eq!(v["error"]["value"], 1.0);
    let want = h4::ikm(&h4::Params::nominal(), &h4::Pose::new(0.0, 0.0, -0.4, 1.0));
    assert_eq!(
        want,
        Err(pkm::Error::OutOfRange {
            variable: "theta",
            value: 1.0
        })
    );
}

#[test]
fn eval_unreachable_is_a_json_error_with_exit_1() {
    // z = -0.95 m: inside the declared range (-1 m .. 0 m), beyond the 850 mm of arm + forearm.
    let v = h4_eval_failure("0,0,-0.95,0");
    assert_eq!(v["error"]["kind"], "unreachable");
    let want = h4::ikm(&h4::Params::nominal(), &h4::Pose::new(0.0, 0.0, -0.95, 0.0));
    let Err(pkm::Error::Unreachable { chain, .. }) = want else {
        panic!("generated code reaches z = -0.95 m: {want:?}");
    };
    assert_eq!(v["error"]["chain"], chain);
    // Usage errors are JSON too.
    let out = pkmc(&["eval", &robot_path("h4"), "--pose", "0,0,-0.4"]);
    assert_eq!(out.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).expect("JSON");
    assert_eq!(v["error"]["kind"], "usage");
}

/// A reading that is not a number (here the square root of a negative quantity) is an error,
/// never a `null` in the JSON.
#[test]
fn eval_non_finite_reading_is_a_json_error_with_exit_1() {
    let (path, _) = broken(
        "nan_reading",
        "    measures theta;\n    ratio 4;\n    resolution 360 deg / 14400;",
        "    measures sqrt(z * z - 1 m * 1 m);\n    ratio 4;\n    resolution 1 um;",
    );
    let out = pkmc(&["eval", &path, "--pose", "0.1,-0.1,-0.4,0.2", "--compact"]);
    assert_eq!(out.status.code(), Some(1), "{}", stdout(&out));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).expect("JSON");
    assert_eq!(v["error"]["kind"], "non_finite");
    assert_eq!(v["error"]["what"], "readings");
}

#[test]
fn eval_params_overrides() {
    let args = |params: &str| {
        let o = pkmc(&[
            "eval",
            &robot_path("h4"),
            "--pose",
            "0,0,-0.4,0",
            "--params",
            params,
            "--compact",
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
        serde_json::from_str::<serde_json::Value>(&stdout(&o)).expect("JSON")
    };
    let mut p = h4::Params::<f64>::nominal();
    p.l[1] = 0.31;
    p.h = 0.07;
    let q = h4::ikm(&p, &h4::Pose::new(0.0, 0.0, -0.4, 0.0)).expect("reachable");
    let v = args("nominal,l[2]=0.31,h=0.07");
    assert_eq!(v["params"]["l[2]"], 0.31);
    let got: Vec<f64> = v["q"]
        .as_array()
        .expect("q")
        .iter()
        .map(|x| x.as_f64().expect("f64"))
        .collect();
    assert_close("q", &got, q.to_vector().as_slice(), 1e-12);
    // The same parameters from a parameter file give the same output.
    let path = format!("{}/eval_params.toml", env!("CARGO_TARGET_TMPDIR"));
    pkm::params_file::save::<h4::Robot, 4, 1>(&p, std::path::Path::new(&path), "test")
        .expect("written");
    assert_eq!(args(&path), v);
}

#[test]
fn expand_prints_formatted_rust_and_ops_prints_counts() {
    let out = pkmc(&["expand", &robot_path("h4")]);
    assert_eq!(out.status.code(), Some(0));
    let code = stdout(&out);
    syn::parse_file(&code).expect("valid Rust");
    assert!(code.contains("pub mod h4 {"));
    assert!(code.contains("pub fn ikm<T: RealField + Copy>("));
    let file = format!("{}/h4_expanded.rs", env!("CARGO_TARGET_TMPDIR"));
    let out = pkmc(&["expand", &robot_path("h4"), "-o", &file, "--name", "my_h4"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(
        std::fs::read_to_string(&file)
            .expect("written")
            .contains("pub mod my_h4 {")
    );

    let out = pkmc(&["ops", &robot_path("h4")]);
    assert_eq!(out.status.code(), Some(0));
    let table = stdout(&out);
    let line = table
        .lines()
        .find(|l| l.starts_with("constraint_jacobians"))
        .expect("row");
    let cols: Vec<&str> = line.split_whitespace().collect();
    assert_eq!((cols[5], cols[10]), ("108", "457"), "{line}");
}

/// A reader that closes the pipe early (`pkmc expand ... | head`) ends pkmc quietly: exit code
/// 0, nothing on standard error (`print!` panicked with "failed printing to stdout").
#[test]
fn a_closed_pipe_is_not_a_panic() {
    use std::io::Read;
    use std::process::{Command, Stdio};
    for args in [
        vec!["expand".to_owned(), robot_path("gough_stewart")],
        vec!["ops".to_owned(), robot_path("h4")],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_pkmc"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("pkmc runs");
        // Close the reading end before pkmc writes.
        drop(child.stdout.take());
        let mut stderr = String::new();
        if let Some(mut e) = child.stderr.take() {
            e.read_to_string(&mut stderr).expect("stderr readable");
        }
        let status = child.wait().expect("pkmc ends");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(stderr.is_empty(), "{args:?}: {stderr}");
        assert_eq!(status.code(), Some(0), "{args:?}");
    }
}
