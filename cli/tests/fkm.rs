//! `pkmc fkm`: the pose comes back from the joints of every robot of `robots/`, the
//! interpreted solvers agree with the runtime's on the generated robots, the translational
//! platforms take the closed form, and bad input is a JSON error with exit code 1.

mod common;

use std::process::Output;

use common::{Rng, assert_close, pkmc, repo, robot_path, robot_source, uniform_in};
use pkm::fkm::{FkmConfig, RedundantFkmConfig, fkm, fkm_redundant};
use pkm::nalgebra::SVector;
use pkm::robots::{h4, h4_rich};
use pkm::{Error, ParallelRobot};
use pkm_dsl::ir::PoseKind;
use pkmc::eval::Evaluator;
use pkmc::fkm::{self as interpreted, Method, RedundantConfig, Verdict};
use serde_json::Value;

const TOL: f64 = 1e-9;

fn evaluator(name: &str) -> Evaluator {
    Evaluator::from_source(&robot_source(name), name).expect("model compiles")
}

/// A workspace box of each robot of `robots/` (inside its declared pose ranges).
fn boxes() -> Vec<(&'static str, Vec<(f64, f64)>)> {
    let t = 30f64.to_radians();
    let a = 10f64.to_radians();
    let h4 = vec![(-0.1, 0.1), (-0.1, 0.1), (-0.45, -0.35), (-t, t)];
    vec![
        ("h4", h4.clone()),
        ("h4_rich", h4),
        ("delta", vec![(-0.3, 0.3), (-0.3, 0.3), (-1.1, -0.8)]),
        (
            "linear_delta",
            vec![(-0.06, 0.06), (-0.06, 0.06), (0.02, 0.2)],
        ),
        (
            "gough_stewart",
            vec![
                (-0.1, 0.1),
                (-0.1, 0.1),
                (0.6, 0.8),
                (-a, a),
                (-a, a),
                (-a, a),
            ],
        ),
    ]
}

fn list(v: &[f64]) -> String {
    // `{:?}` prints the shortest text that reads back bit for bit.
    v.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(",")
}

fn json(o: &Output) -> Value {
    serde_json::from_slice(&o.stdout).expect("JSON on stdout")
}

/// `pkmc fkm robots/NAME.robot ARGS --compact`, which must succeed.
fn solved(name: &str, args: &[&str]) -> Value {
    solved_at(&robot_path(name), args)
}

/// `pkmc fkm MODEL ARGS --compact`, which must succeed.
fn solved_at(model: &str, args: &[&str]) -> Value {
    let mut all = vec!["fkm", model];
    all.extend(args);
    all.push("--compact");
    let o = pkmc(&all);
    assert_eq!(o.status.code(), Some(0), "{model}: {}", json(&o));
    json(&o)
}

/// `pkmc fkm MODEL ARGS --compact`, which must fail with exit code 1 and a JSON error object
/// of kind `kind`; the error object.
fn refused(model: &str, args: &[&str], kind: &str) -> Value {
    let mut all = vec!["fkm", model];
    all.extend(args);
    all.push("--compact");
    let o = pkmc(&all);
    assert_eq!(o.status.code(), Some(1), "{args:?}: exit code");
    let v = json(&o);
    assert_eq!(v["error"]["kind"], kind, "{args:?}: {v}");
    assert!(v["error"]["message"].is_string(), "{v}");
    v["error"].clone()
}

fn pose_of(v: &Value) -> Vec<f64> {
    numbers(&v["pose"])
}

/// A JSON array of numbers.
fn numbers(v: &Value) -> Vec<f64> {
    let a = v.as_array().expect("an array");
    a.iter().map(|x| x.as_f64().expect("number")).collect()
}

/// A start up to 5 mm / 0.01 rad from `x`.
fn perturbed(ev: &Evaluator, x: &[f64], rng: &mut Rng) -> Vec<f64> {
    let kinds = ev.model().pose.iter().map(|v| v.kind);
    x.iter()
        .zip(kinds)
        .map(|(x, kind)| match kind {
            PoseKind::Length => x + rng.uniform(-5e-3, 5e-3),
            PoseKind::Angle => x + rng.uniform(-1e-2, 1e-2),
        })
        .collect()
}

#[test]
fn every_robot_gets_its_pose_back_from_its_joints() {
    let mut rng = Rng::new(25);
    for (name, bounds) in boxes() {
        let ev = evaluator(name);
        let p = ev.nominal();
        let mut checked = 0;
        while checked < 8 {
            let x: Vec<f64> = bounds.iter().map(|&(lo, hi)| rng.uniform(lo, hi)).collect();
            let Ok(q) = ev.ikm(&p, &x) else { continue };
            let start = perturbed(&ev, &x, &mut rng);
            let v = solved(name, &["--joints", &list(&q), "--start", &list(&start)]);
            assert_close(&format!("{name} pose"), &pose_of(&v), &x, TOL);
            // The translational platforms have a closed form; the others keep Newton.
            let closed = matches!(name, "delta" | "linear_delta");
            let method = if closed { "closed form" } else { "newton" };
            assert_eq!(v["method"], method, "{name}");
            assert_eq!(v["robot"], name);
            let mode = &v["assembly_mode"];
            assert!(
                mode["joint_mismatch"].as_f64().expect("number") <= 1e-6,
                "{v}"
            );
            assert!(v["residual"].as_f64().expect("number") <= 1e-14, "{v}");
            // The redundant estimate from readings that agree with the joints.
            let r = ev.readings(&p, &x, &q);
            let v = solved(
                name,
                &[
                    "--joints",
                    &list(&q),
                    "--readings",
                    &list(&r),
                    "--start",
                    &list(&start),
                ],
            );
            assert_close(&format!("{name} redundant pose"), &pose_of(&v), &x, TOL);
            assert_eq!(v["method"], "gauss-newton");
            // And from the default start.
            let v = solved(name, &["--joints", &list(&q)]);
            assert_close(
                &format!("{name} pose, default start"),
                &pose_of(&v),
                &x,
                TOL,
            );
            checked += 1;
        }
    }
}

#[test]
fn the_output_names_the_pose_and_its_units() {
    let ev = evaluator("gough_stewart");
    let x = [0.02, -0.01, 0.7, 0.05, -0.03, 0.1];
    let q = ev.ikm(&ev.nominal(), &x).expect("reachable");
    // The default start: the centre of the declared ranges, 0 for x and y (no `check ikm`).
    let start = interpreted::default_start(ev.model());
    assert_eq!(start, [0.0, 0.0, 0.525, 0.0, 0.0, 0.0]);
    let v = solved("gough_stewart", &["--joints", &list(&q)]);
    assert_eq!(
        v["pose_names"],
        serde_json::json!(["x", "y", "z", "roll", "pitch", "yaw"])
    );
    assert_eq!(
        v["pose_units"],
        serde_json::json!(["m", "m", "m", "rad", "rad", "rad"])
    );
    assert_close("pose", &pose_of(&v), &x, TOL);
    // H4: z and theta from their ranges, x and y from the first `check ikm` pose.
    assert_eq!(
        interpreted::default_start(evaluator("h4").model()),
        [0.0, 0.0, -0.5, 0.0]
    );
}

/// The interpreted Newton and redundant estimate are the runtime's, on H4 and h4_rich (one
/// and four sensors), with noisy motors and readings so that the Gauss-Newton steps matter.
fn agrees_with_the_runtime<Rb: ParallelRobot<f64, 4, R>, const R: usize>(name: &str) {
    let ev = evaluator(name);
    let p = ev.nominal();
    let gp = Rb::nominal();
    let mut rng = Rng::new(4);
    let t = 30f64.to_radians();
    let mut redundant = 0;
    for _ in 0..50 {
        let x = uniform_in(
            &mut rng,
            [(-0.1, 0.1), (-0.1, 0.1), (-0.45, -0.35), (-t, t)],
        );
        let Ok(q) = ev.ikm(&p, &x) else { continue };
        let q: Vec<f64> = q.iter().map(|v| v + rng.uniform(-2e-4, 2e-4)).collect();
        let r: Vec<f64> = ev
            .readings(&p, &x, &q)
            .iter()
            .map(|v| v + rng.uniform(-1e-4, 1e-4))
            .collect();
        let start: Vec<f64> = x.iter().map(|v| v + 2e-3).collect();
        let (gq, gr, gs) = (
            SVector::<f64, 4>::from_column_slice(&q),
            SVector::<f64, R>::from_column_slice(&r),
            SVector::<f64, 4>::from_column_slice(&start),
        );
        let ours = interpreted::newton(&ev, &p, &q, &start, &FkmConfig::default());
        let theirs = fkm::<Rb, f64, 4, R>(&gp, &gq, &gs, &FkmConfig::default());
        let (ours, theirs) = (ours.expect("interpreted"), theirs.expect("runtime"));
        assert_close("newton pose", &ours.pose, theirs.pose.as_slice(), 1e-12);
        assert_eq!(ours.iterations, theirs.iterations);
        let config = RedundantConfig::quantisation(ev.model(), 1e-4).without_chi2_gate();
        let ours = interpreted::redundant(&ev, &p, &q, &r, &start, &config);
        let gconfig = RedundantFkmConfig::quantisation::<Rb>(1e-4).without_chi2_gate();
        let theirs = fkm_redundant::<Rb, f64, 4, R>(&gp, &gq, &gr, &gs, &gconfig);
        match (ours, theirs) {
            (Ok(a), Ok(b)) => {
                assert_close("redundant pose", &a.pose, b.pose.as_slice(), 1e-12);
                assert_close("chi", &[a.residual], &[b.residual], 1e-9);
                assert_eq!(
                    (a.method, a.iterations),
                    (Method::GaussNewton, b.iterations)
                );
                assert!(matches!(a.verdict, Verdict::Consistent { .. }));
                redundant += 1;
            }
            (a, b) => assert_eq!(a.map(|s| s.pose).err(), b.map(|s| s.pose).err()),
        }
    }
    assert!(
        redundant > 30,
        "{name}: only {redundant} estimates compared"
    );
}

/// The interpreted measured-theta closed form is the runtime's `fkm_measured` on the H4 and
/// h4_rich, with noisy motors and readings (the fourth chain then misses, the margins decide).
fn measured_agrees_with_the_runtime<Rb: ParallelRobot<f64, 4, R>, const R: usize>(name: &str) {
    let ev = evaluator(name);
    let (p, gp) = (ev.nominal(), Rb::nominal());
    let mut rng = Rng::new(5);
    let t = 30f64.to_radians();
    let mut compared = 0;
    for _ in 0..100 {
        let x = uniform_in(
            &mut rng,
            [(-0.1, 0.1), (-0.1, 0.1), (-0.45, -0.35), (-t, t)],
        );
        let Ok(q) = ev.ikm(&p, &x) else { continue };
        let q: Vec<f64> = q.iter().map(|v| v + rng.uniform(-2e-4, 2e-4)).collect();
        let r: Vec<f64> = ev
            .readings(&p, &x, &q)
            .iter()
            .map(|v| v + rng.uniform(-1e-4, 1e-4))
            .collect();
        let start: Vec<f64> = x.iter().map(|v| v + 2e-3).collect();
        let ours = interpreted::measured(&ev, &p, &q, &r, &start, &FkmConfig::default())
            .expect("the H4 has the measured closed form");
        let theirs = pkm::fkm::fkm_measured::<Rb, f64, 4, R>(
            &gp,
            &SVector::from_column_slice(&q),
            &SVector::from_column_slice(&r),
            &SVector::from_column_slice(&start),
            &FkmConfig::default(),
        );
        match (ours, theirs) {
            (Ok(a), Ok(b)) => {
                assert_close("measured pose", &a.pose, b.pose.as_slice(), 1e-12);
                assert_close("residual", &[a.residual], &[b.residual], 1e-12);
                assert_eq!((a.method, a.iterations), (Method::ClosedForm, 0));
                compared += 1;
            }
            (a, b) => assert_eq!(a.map(|s| s.pose).err(), b.map(|s| s.pose).err()),
        }
    }
    assert!(compared > 60, "{name}: only {compared} poses compared");
}

#[test]
fn the_interpreted_measured_closed_form_is_the_runtime_s() {
    measured_agrees_with_the_runtime::<h4::Robot, 1>("h4");
    measured_agrees_with_the_runtime::<h4_rich::Robot, 4>("h4_rich");
}

#[test]
fn interpreted_solvers_agree_with_the_runtime() {
    agrees_with_the_runtime::<h4::Robot, 1>("h4");
    agrees_with_the_runtime::<h4_rich::Robot, 4>("h4_rich");
}

#[test]
fn the_gate_refuses_a_gross_reading() {
    let ev = evaluator("h4");
    let x = [0.05, -0.03, -0.42, 0.1];
    let q = ev.ikm(&ev.nominal(), &x).expect("reachable");
    let r = [ev.readings(&ev.nominal(), &x, &q)[0] + 1.0];
    let model = robot_path("h4");
    let args = ["--joints", &list(&q), "--readings", &list(&r)];
    let e = refused(&model, &args, "inconsistent");
    assert_eq!(e["what"], "chi2");
    // Without the gate the estimate is returned, the reading's error absorbed by theta.
    let v = solved("h4", &[&args[..], &["--no-gate"]].concat());
    assert!(v["assembly_mode"]["chi2_bound"].is_null(), "{v}");
}

#[test]
fn wrong_counts_and_non_finite_values_are_json_errors() {
    let h4 = robot_path("h4");
    let q = "0.2,0.2,0.2,0.2";
    for args in [
        vec!["--joints", "0.2,0.2,0.2"],
        vec!["--joints", q, "--readings", "0.1,0.2"],
        vec!["--joints", q, "--start", "0,0,-0.4"],
        vec!["--joints", "0.2,0.2,x,0.2"],
    ] {
        let e = refused(&h4, &args, "usage");
        let message = e["message"].as_str().expect("message");
        assert!(message.starts_with(args[args.len() - 2]), "{message}");
    }
    for (args, what) in [
        (vec!["--joints", "0.2,NaN,0.2,0.2"], "joints"),
        (vec!["--joints", "0.2,0.2,inf,0.2"], "joints"),
        (vec!["--joints", q, "--start", "0,-inf,-0.4,0"], "pose"),
        (vec!["--joints", q, "--start", "nan,0,-0.4,0"], "pose"),
        (vec!["--joints", q, "--readings", "NaN"], "readings"),
        (
            vec!["--joints", q, "--readings", "0", "--motor-sigma", "0"],
            "sigma",
        ),
    ] {
        let e = refused(&h4, &args, "non_finite");
        assert_eq!(e["what"], what, "{args:?}");
    }
}

#[test]
fn joints_no_pose_of_the_model_reaches_are_refused() {
    // Linear delta: one carriage 5 m from the other two, no closure holds; the closed form
    // finds that the spheres do not meet, Newton runs out of iterations.
    let linear = robot_path("linear_delta");
    let e = refused(&linear, &["--joints", "0,0,5"], "unreachable");
    assert_eq!(e["chain"], 3, "{e}");
    assert!(e["discriminant"].as_f64().expect("number") < 0.0, "{e}");
    let e = refused(&linear, &["--joints", "0,0,5", "--newton"], "not_converged");
    assert_eq!(e["iterations"], 50);
    // Delta arms turned 3 rad (172 deg): the closures hold at poses of another working mode,
    // whose IKM gives other angles; the closed form's refusal shows both.
    let delta = robot_path("delta");
    let e = refused(&delta, &["--joints", "3,3,3"], "other_assembly_mode");
    assert!(e["joint_mismatch"].as_f64().expect("number") > 1.0, "{e}");
    assert_eq!(e["iterations"], 0, "{e}");
    assert_eq!(e["roots"].as_array().map(Vec::len), Some(2), "{e}");
    let e = refused(
        &delta,
        &["--joints", "3,3,3", "--newton"],
        "other_assembly_mode",
    );
    assert!(e["joint_mismatch"].as_f64().expect("number") > 1.0, "{e}");
    assert!(e.get("roots").is_none(), "{e}");
    // The generated robot reports the same.
    let gp = <pkm::robots::delta::Robot as ParallelRobot<f64, 3, 1>>::nominal();
    let q = SVector::<f64, 3>::repeat(3.0);
    let start = SVector::<f64, 3>::from_column_slice(&[0.0, 0.0, -0.9]);
    let want = fkm::<pkm::robots::delta::Robot, f64, 3, 1>(&gp, &q, &start, &FkmConfig::default());
    assert!(
        matches!(want, Err(Error::OtherAssemblyMode { .. })),
        "{want:?}"
    );
}

#[test]
fn a_broken_model_prints_the_check_diagnostics() {
    let text = robot_source("h4").replacen("param h = 60 mm;", "param h = 60 deg;", 1);
    let path = format!("{}/fkm_broken.robot", env!("CARGO_TARGET_TMPDIR"));
    std::fs::write(&path, &text).expect("scratch file");
    let e = refused(&path, &["--joints", "0.2,0.2,0.2,0.2"], "model");
    let check = pkmc(&["check", &path]);
    assert_eq!(check.status.code(), Some(1));
    let diagnostics = String::from_utf8_lossy(&check.stderr);
    // The message is the text `check` prints.
    let message = e["message"].as_str().expect("message");
    assert!(message.contains("one dimension per vector"), "{message}");
    assert_eq!(format!("{message}\n"), diagnostics);
    refused("no/such/model.robot", &["--joints", "0"], "io");
}

#[test]
fn params_from_a_file_or_overrides() {
    let ev = evaluator("h4");
    let mut p = ev.nominal();
    // l[1] is the first slot.
    p[0] += 1e-3;
    let x = [0.05, -0.03, -0.42, 0.1];
    let q = ev.ikm(&p, &x).expect("reachable");
    let names = pkmc::params::slot_names(ev.model());
    let file = pkm::params_file::format_slots("h4", &names, &p, "test").expect("file");
    let path = format!("{}/fkm_params.toml", env!("CARGO_TARGET_TMPDIR"));
    std::fs::write(&path, file).expect("scratch file");
    let joints = list(&q);
    for params in [path.as_str(), "nominal,l[1]=0.301"] {
        let v = solved("h4", &["--joints", &joints, "--params", params]);
        assert_close(params, &pose_of(&v), &x, TOL);
    }
    let e = refused(
        &robot_path("delta"),
        &["--joints", "0,0,0", "--params", &path],
        "usage",
    );
    assert!(
        e["message"].as_str().expect("message").contains("h4"),
        "{e}"
    );
}

#[test]
fn a_start_at_a_parallel_singularity_is_singular_with_its_condition() {
    // Delta, arms horizontal (q = 0) and Newton started with the platform in their plane:
    // the three forearms are coplanar, so J_x has rank 2 at the start.
    let delta = robot_path("delta");
    let e = refused(
        &delta,
        &["--joints", "0,0,0", "--start", "0,0,0", "--newton"],
        "singular",
    );
    assert_eq!(e["condition"], "inf");
    // 1 nm out of the plane: a finite condition, past the limit 1 / sqrt(eps).
    let e = refused(
        &delta,
        &["--joints", "0,0,0", "--start", "0,0,1e-9", "--newton"],
        "singular",
    );
    let condition = e["condition"].as_f64().expect("number");
    assert!(condition > pkm::linalg::singularity_limit::<f64>(), "{e}");
    assert!(condition.is_finite());
    // The closed form starts nowhere: the same joints and start give the pose.
    let v = solved("delta", &["--joints", "0,0,0", "--start", "0,0,0"]);
    assert_eq!(v["method"], "closed form", "{v}");
    assert!(pose_of(&v)[2] < -1.0, "{v}");
}

/// A box of the translational platforms' poses (x, y, z).
type PoseBox = [(f64, f64); 3];

const DELTA_BOX: PoseBox = [(-0.3, 0.3), (-0.3, 0.3), (-1.1, -0.8)];
const LINEAR_DELTA_BOX: PoseBox = [(-0.06, 0.06), (-0.06, 0.06), (0.02, 0.2)];

/// The translational platforms (their closures are spheres in the pose): the model file
/// and a pose box inside the declared ranges.
fn translational() -> [(String, &'static str, PoseBox); 3] {
    [
        (robot_path("delta"), "delta", DELTA_BOX),
        (robot_path("linear_delta"), "linear_delta", LINEAR_DELTA_BOX),
        (
            repo("tests/models/three_upu.robot"),
            "three_upu",
            [(-0.15, 0.15), (-0.15, 0.15), (0.2, 0.8)],
        ),
    ]
}

/// `pkmc fkm MODEL --joints q --start START`, which must give `x` by the closed form with
/// both roots, each a zero of the closures; the pose.
fn closed_form_from(model: &str, ev: &Evaluator, q: &[f64], x: &[f64], start: &[f64]) -> Vec<f64> {
    let name = &ev.model().name;
    let v = solved_at(model, &["--joints", &list(q), "--start", &list(start)]);
    assert_eq!(v["method"], "closed form", "{name}: {v}");
    assert_eq!(v["iterations"], 0, "{v}");
    let pose = pose_of(&v);
    assert_close(&format!("{name} closed form"), &pose, x, 1e-12);
    assert!(v["residual"].as_f64().expect("number") <= 1e-12, "{v}");
    let roots: Vec<Vec<f64>> = v["roots"]
        .as_array()
        .expect("roots")
        .iter()
        .map(numbers)
        .collect();
    assert_eq!(roots.len(), 2, "{v}");
    assert!(roots.contains(&pose), "{name}: the pose is a root: {v}");
    for r in &roots {
        let f = ev.constraints(&ev.nominal(), r, q);
        assert!(
            f.iter().all(|f| f.abs() <= 1e-12),
            "{name}: root {r:?}: {f:?}"
        );
    }
    pose
}

#[test]
fn the_translational_platforms_take_the_closed_form() {
    let mut rng = Rng::new(36);
    for (model, name, bounds) in translational() {
        let text = std::fs::read_to_string(&model).expect("model file readable");
        let ev = Evaluator::from_source(&text, name).expect("model compiles");
        let p = ev.nominal();
        let mut checked = 0;
        while checked < 8 {
            let x: Vec<f64> = bounds.iter().map(|&(lo, hi)| rng.uniform(lo, hi)).collect();
            let Ok(q) = ev.ikm(&p, &x) else { continue };
            // Far starts: the pose mirrored through the base plane, and the other root itself
            // (the root kept is the model's, not the one nearer the start).
            let roots = interpreted::roots(&ev, &p, &q)
                .expect("spheres")
                .expect("roots");
            let [a, b] = roots;
            let distance = |r: &[f64]| {
                r.iter()
                    .zip(&x)
                    .fold(0.0, |m: f64, (u, v)| m.max((u - v).abs()))
            };
            let other = if distance(&a) <= distance(&b) { b } else { a };
            assert!(distance(&other) > 0.1, "{name}: the roots are apart");
            closed_form_from(&model, &ev, &q, &x, &[x[0], x[1], -x[2]]);
            let pose = closed_form_from(&model, &ev, &q, &x, &other);
            // Newton from a near start finds the same pose.
            let near = perturbed(&ev, &x, &mut rng);
            let args = ["--joints", &list(&q), "--start", &list(&near), "--newton"];
            let n = solved_at(&model, &args);
            assert_eq!(n["method"], "newton", "{n}");
            assert!(n.get("roots").is_none(), "{n}");
            assert_close(&format!("{name} newton"), &pose_of(&n), &pose, 1e-12);
            checked += 1;
        }
    }
}

/// The interpreted closed form is the generated one (`pkm::fkm`, which takes it for these
/// robots): the same roots and the same choice, from starts anywhere in twice the box.
fn closed_form_agrees_with_the_runtime<Rb: ParallelRobot<f64, 3, R>, const R: usize>(
    name: &str,
    bounds: PoseBox,
) {
    let ev = evaluator(name);
    let (p, gp) = (ev.nominal(), Rb::nominal());
    let config = FkmConfig::default();
    let mut rng = Rng::new(9);
    let mut compared = 0;
    while compared < 100 {
        let x = uniform_in(&mut rng, bounds);
        let Ok(q) = ev.ikm(&p, &x) else { continue };
        let start = uniform_in(&mut rng, bounds.map(|(lo, hi)| (2.0 * lo, 2.0 * hi)));
        let (gq, gs) = (SVector::from(q_array(&q)), SVector::from(start));
        let ours = interpreted::closed_form(&ev, &p, &q, &start, &config).expect("spheres");
        let theirs = fkm::<Rb, f64, 3, R>(&gp, &gq, &gs, &config);
        let (ours, theirs) = (ours.expect("interpreted"), theirs.expect("runtime"));
        assert_close("closed form", &ours.pose, theirs.pose.as_slice(), 1e-12);
        assert_eq!((ours.method, ours.iterations), (Method::ClosedForm, 0));
        assert_eq!(theirs.iterations, 0, "{name}: the runtime's closed form");
        let roots = ours.roots.expect("both roots");
        let want = pkm::fkm::fkm_roots::<Rb, f64, 3, R>(&gp, &gq)
            .expect("runtime roots")
            .expect("runtime closed form");
        for (a, b) in roots.iter().zip(&want) {
            assert_close("root", a, b.as_slice(), 1e-12);
        }
        compared += 1;
    }
}

fn q_array(q: &[f64]) -> [f64; 3] {
    [q[0], q[1], q[2]]
}

#[test]
fn the_interpreted_closed_form_is_the_runtimes() {
    closed_form_agrees_with_the_runtime::<pkm::robots::delta::Robot, 1>("delta", DELTA_BOX);
    closed_form_agrees_with_the_runtime::<pkm::robots::linear_delta::Robot, 1>(
        "linear_delta",
        LINEAR_DELTA_BOX,
    );
}

#[test]
fn joints_whose_spheres_do_not_meet_or_have_collinear_centres_are_refused() {
    // 3-UPU: leg 1 (0.2 m) far shorter than legs 2 and 3 (1.1 m), whose spheres it lies in.
    let upu = repo("tests/models/three_upu.robot");
    let e = refused(&upu, &["--joints", "0.2,1.1,1.1"], "unreachable");
    assert_eq!(e["chain"], 2, "{e}");
    assert!(e["discriminant"].as_f64().expect("number") < 0.0, "{e}");
    // Delta: the sphere centres are c_i = (d + L cos theta_i) a_i - L sin theta_i e_z with
    // d = wB - uP. Arms 2 and 3 at t, arm 1 at pi - t: all three centres at one height, and
    // on one line when d - L cos t = (d + L cos t) / 2 (a_2, a_3 at 30 and 150 deg, a_1 at
    // -90), i.e. cos t = 3 d / L.
    let d = 0.567 / (2.0 * 3f64.sqrt()) - 0.076 / 3f64.sqrt();
    let t = (3.0 * d / 0.524).acos();
    let joints = list(&[std::f64::consts::PI - t, t, t]);
    let e = refused(&robot_path("delta"), &["--joints", &joints], "singular");
    let limit = pkm::linalg::singularity_limit::<f64>();
    let beyond = e["condition"] == "inf" || e["condition"].as_f64().is_some_and(|c| c > limit);
    assert!(beyond, "{e}");
}

#[test]
fn newton_is_an_option_documented_and_not_with_readings() {
    let help = pkmc(&["fkm", "--help"]);
    assert_eq!(help.status.code(), Some(0));
    let text = String::from_utf8_lossy(&help.stdout);
    assert!(text.contains("--newton"), "{text}");
    assert!(text.contains("closed form"), "{text}");
    let delta = robot_path("delta");
    let both = [
        "fkm",
        &delta,
        "--joints",
        "0,0,0",
        "--readings",
        "0",
        "--newton",
    ];
    assert_eq!(pkmc(&both).status.code(), Some(2));
}

/// The interpreted Newton finds the nozzle on the bed as the runtime's does (a coordinate a
/// rounding error past a bound put on it): the linear Delta at z = 0, every pose.
#[test]
fn the_interpreted_newton_finds_the_nozzle_on_the_bed() {
    let ev = evaluator("linear_delta");
    let p = ev.nominal();
    let mut rng = Rng::new(5);
    for _ in 0..200 {
        let x = [rng.uniform(-0.06, 0.06), rng.uniform(-0.06, 0.06), 0.0];
        let q = ev.ikm(&p, &x).expect("on the bed");
        let start = [x[0] + 0.001, x[1] + 0.001, 0.01];
        let sol = interpreted::newton(&ev, &p, &q, &start, &FkmConfig::default())
            .unwrap_or_else(|e| panic!("{x:?}: {e}"));
        assert_close("pose", &sol.pose, &x, 1e-12);
        assert!(sol.pose[2] >= 0.0, "{:?}", sol.pose);
    }
}
