//! The graph-interpreting evaluator of `pkmc eval` agrees with the generated code.

mod common;

use common::{Rng, assert_close, robot_source, uniform_in};
use nalgebra::{DMatrix, SMatrix, SVector};
use pkm::ParallelRobot;
use pkm::robots::h4;
use pkmc::eval::{EvalError, Evaluator};

const TOL: f64 = 1e-12;

fn evaluator(name: &str) -> Evaluator {
    Evaluator::from_source(&robot_source(name), name).expect("model compiles")
}

fn same<const R: usize, const C: usize>(what: &str, d: &DMatrix<f64>, s: &SMatrix<f64, R, C>) {
    assert_eq!(d.shape(), (R, C), "{what}: shape");
    // Both column-major.
    assert_close(what, d.as_slice(), s.as_slice(), TOL);
}

/// Uniform in the H4 test workspace (docs/h4.md 3.1), widened a little.
fn h4_pose(rng: &mut Rng) -> [f64; 4] {
    let t = 35f64.to_radians();
    [
        rng.uniform(-0.12, 0.12),
        rng.uniform(-0.12, 0.12),
        rng.uniform(-0.5, -0.3),
        rng.uniform(-t, t),
    ]
}

#[test]
fn h4_agrees_with_generated_code_at_1000_random_poses() {
    let ev = evaluator("h4");
    let p = ev.nominal();
    let gp = h4::Params::<f64>::nominal();
    assert_eq!(p, gp.to_array().to_vec(), "nominal parameters");
    let mut rng = Rng::new(2002);
    for _ in 0..1000 {
        let x = h4_pose(&mut rng);
        let pose = h4::Pose::new(x[0], x[1], x[2], x[3]);
        let q = ev.ikm(&p, &x).expect("reachable");
        let gq = h4::ikm(&gp, &pose).expect("reachable");
        assert_close("q", &q, gq.to_vector().as_slice(), TOL);
        let jac = ev.jacobians(&p, &x, &q).expect("regular");
        let gjac = h4::jacobians(&gp, &pose, &gq).expect("regular");
        same("jx", &jac.jx, &gjac.jx);
        same("jq", &jac.jq, &gjac.jq);
        same("j", &jac.j, &gjac.j);
        let r = ev.readings(&p, &x, &q);
        assert_close(
            "readings",
            &r,
            h4::rkm(&gp, &pose, &gq).to_vector().as_slice(),
            TOL,
        );
        let t = ev.tej(&p, &x, &q).expect("tej");
        same("tej", &t, &h4::tej(&gp, &pose, &gq).expect("tej"));
        // The whole evaluation is the same pipeline.
        let e = ev.evaluate(&p, &x).expect("evaluates");
        assert_eq!((e.q, e.tej), (q, t));
    }
}

#[test]
fn h4_errors_match_generated_code() {
    let ev = evaluator("h4");
    let p = ev.nominal();
    let gp = h4::Params::<f64>::nominal();
    let mut rng = Rng::new(7);
    let (mut unreachable, mut out_of_range) = (0, 0);
    for _ in 0..300 {
        let x = [
            rng.uniform(-0.6, 0.6),
            rng.uniform(-0.6, 0.6),
            rng.uniform(-1.2, 0.0),
            rng.uniform(-1.0, 1.0),
        ];
        let ours = ev.ikm(&p, &x);
        let generated = h4::ikm(&gp, &h4::Pose::new(x[0], x[1], x[2], x[3]));
        match (ours, generated) {
            (Ok(q), Ok(gq)) => assert_close("q", &q, gq.to_vector().as_slice(), TOL),
            (
                Err(EvalError::Unreachable {
                    chain,
                    discriminant,
                }),
                Err(pkm::Error::Unreachable {
                    chain: gc,
                    discriminant: gd,
                }),
            ) => {
                unreachable += 1;
                assert_eq!(chain, gc);
                assert_close("discriminant", &[discriminant], &[gd], TOL);
            }
            (Err(a @ EvalError::OutOfRange { .. }), Err(b)) if a == b => out_of_range += 1,
            (a, b) => panic!("at {x:?}: evaluator {a:?}, generated {b:?}"),
        }
    }
    assert!(unreachable > 30, "the sample reaches outside the workspace");
    assert!(
        out_of_range > 30,
        "the sample leaves the declared pose ranges"
    );
    assert_eq!(
        ev.ikm(&p, &[f64::NAN, 0.0, -0.4, 0.0]),
        Err(EvalError::NonFinite { what: "pose" })
    );
}

/// Agreement through the `ParallelRobot` trait for another robot.
fn agree<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    name: &str,
    sample: impl Fn(&mut Rng) -> [f64; N],
) {
    let ev = evaluator(name);
    let p = ev.nominal();
    let gp = Rb::nominal();
    let mut rng = Rng::new(11);
    let mut checked = 0;
    for _ in 0..200 {
        let x = sample(&mut rng);
        let xv = SVector::<f64, N>::from(x);
        let Ok(gq) = Rb::ikm(&gp, &xv) else {
            assert!(
                ev.ikm(&p, &x).is_err(),
                "{name} at {x:?}: generated refuses"
            );
            continue;
        };
        let q = ev.ikm(&p, &x).expect("reachable");
        assert_close("q", &q, gq.as_slice(), TOL);
        let (Ok(gj), Ok(jac)) = (Rb::jacobians(&gp, &xv, &gq), ev.jacobians(&p, &x, &q)) else {
            continue;
        };
        same("j", &jac.j, &gj.j);
        assert_close(
            "readings",
            &ev.readings(&p, &x, &q),
            Rb::rkm(&gp, &xv, &gq).as_slice(),
            TOL,
        );
        let t = ev.tej(&p, &x, &q).expect("tej");
        let gt = Rb::tej(&gp, &xv, &gq).expect("tej");
        same("tej motor", &t.columns(0, N).into_owned(), &gt.motor);
        same("tej sensor", &t.columns(N, R).into_owned(), &gt.sensor);
        checked += 1;
    }
    assert!(checked > 100, "{name}: only {checked} poses checked");
}

#[test]
fn other_robots_agree_with_generated_code() {
    use pkm::robots::{delta, gough_stewart, linear_delta};
    agree::<delta::Robot, 3, 1>("delta", |r| {
        uniform_in(r, [(-0.3, 0.3), (-0.3, 0.3), (-1.1, -0.8)])
    });
    agree::<linear_delta::Robot, 3, 1>("linear_delta", |r| {
        uniform_in(r, [(-0.06, 0.06), (-0.06, 0.06), (0.0, 0.2)])
    });
    let a = 10f64.to_radians();
    let angle = (-a, a);
    agree::<gough_stewart::Robot, 6, 2>("gough_stewart", |r| {
        uniform_in(
            r,
            [(-0.1, 0.1), (-0.1, 0.1), (0.6, 0.8), angle, angle, angle],
        )
    });
}

#[test]
fn robots_with_passive_joints_or_dependent_coordinates_agree_with_generated_code() {
    use pkm::robots::{three_prs, tricept};
    agree::<tricept::Robot, 3, 1>("tricept", |r| {
        uniform_in(r, [(-0.1, 0.1), (-0.1, 0.1), (0.7, 0.9)])
    });
    let t = 15f64.to_radians();
    agree::<three_prs::Robot, 3, 1>("three_prs", |r| {
        uniform_in(r, [(-0.06, 0.06), (-t, t), (-t, t)])
    });
}

/// Every error kind the runtime has is printed with its own `kind` and fields (none falls
/// through to `"other"`).
#[test]
fn every_error_kind_has_its_own_json() {
    use pkmc::eval::error_json;
    let cases = [
        (
            EvalError::Unreachable {
                chain: 2,
                discriminant: -0.5,
            },
            "unreachable",
        ),
        (
            EvalError::Singular {
                condition: f64::INFINITY,
            },
            "singular",
        ),
        (EvalError::NonFinite { what: "pose" }, "non_finite"),
        (
            EvalError::NotConverged {
                iterations: 9,
                residual: 1e-3,
            },
            "not_converged",
        ),
        (
            EvalError::OutOfRange {
                variable: "z",
                value: 2.0,
            },
            "out_of_range",
        ),
        (
            EvalError::OtherAssemblyMode {
                iterations: 4,
                outside: Some(("theta", 1.0)),
                joint_mismatch: f64::INFINITY,
            },
            "other_assembly_mode",
        ),
        (
            EvalError::Underflow {
                chain: 3,
                scale: 1e-310,
            },
            "underflow",
        ),
        (
            EvalError::Inconsistent {
                what: "chi2",
                value: 40.0,
                bound: 20.0,
            },
            "inconsistent",
        ),
        (EvalError::BranchCondition { chain: 1 }, "branch_condition"),
        (
            EvalError::Unrepresentable { residual: 0.1 },
            "unrepresentable",
        ),
        (
            EvalError::Length {
                what: "x",
                expected: 4,
                found: 3,
            },
            "length",
        ),
    ];
    for (error, kind) in cases {
        let v = error_json(&error);
        assert_eq!(v["error"]["kind"], kind, "{error:?}");
        assert_eq!(
            v["error"]["message"],
            error.to_string().replace(" (NaN or infinity)", "")
        );
    }
    let v = error_json(&EvalError::Underflow {
        chain: 3,
        scale: 1e-310,
    });
    assert_eq!(
        (v["error"]["chain"].as_u64(), v["error"]["scale"].as_f64()),
        (Some(3), Some(1e-310))
    );
    let v = error_json(&EvalError::OtherAssemblyMode {
        iterations: 4,
        outside: Some(("theta", 1.0)),
        joint_mismatch: f64::INFINITY,
    });
    assert_eq!(v["error"]["outside"]["variable"], "theta");
    assert_eq!(v["error"]["joint_mismatch"], "inf");
}

/// A failure after the IKM (J singular at the pose) prints the joints beside the error; a pose
/// the IKM refuses prints none.
#[test]
fn a_singular_jacobian_is_printed_with_the_joints() {
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("singular.robot");
    // J_x = 2 x vanishes at x = 0, where q = 0.5 m.
    std::fs::write(
        &path,
        "robot s;\npose { x: length; }\nchain 1 {\n    actuator q prismatic;\n    closure distance([x, 0 m, 0 m], [0 m, q, 0 m]) = 0.5 m;\n    branch max;\n}\n",
    )
    .expect("scratch");
    let model = path.to_string_lossy().into_owned();
    let run = |pose: &str| {
        let out = common::pkmc(&["eval", &model, &format!("--pose={pose}"), "--compact"]);
        assert_eq!(out.status.code(), Some(1), "{out:?}");
        serde_json::from_slice::<serde_json::Value>(&out.stdout).expect("JSON")
    };
    let v = run("0");
    assert_eq!(v["error"]["kind"], "singular", "{v}");
    assert_eq!(v["joint_names"], serde_json::json!(["q1"]), "{v}");
    assert_eq!(v["q"], serde_json::json!([0.5]), "{v}");
    let v = run("0.6");
    assert_eq!(v["error"]["kind"], "unreachable", "{v}");
    assert!(v.get("q").is_none(), "{v}");
}
