//! Rotary Delta (robots/delta.robot) numeric battery, against an independent implementation of
//! R. L. Williams II, "The Delta Parallel Robot: Kinematics Solutions" (2016 revision): his base
//! and platform points, his arm vectors and his closed-form IK (E_i cos + F_i sin + G_i = 0,
//! tangent half-angle), written here from the paper and not from the generated code.
//!
//! Test workspace: the cylinder x^2 + y^2 <= (0.4 m)^2, z in [-1.2, -0.8] m (inside the
//! IRB 360's 1130 mm working diameter; `pkm_tests::registry::delta_pose`). The generic battery
//! (Jacobians, TEJ, f32) is tests/tests/battery.rs; the items here need the independent model
//! and print their worst error (`cargo test -p pkm-tests --test delta -- --nocapture`).

use nalgebra::Vector3;
use pkm::robots::delta::{self, N, R};
use pkm::{Error, ParallelRobot};
use pkm_tests::registry::{DELTA, seed_offset};
use pkm_tests::{Bound, closure_residuals, sensor_model_matches};

type V3 = Vector3<f64>;
type Delta = delta::Robot;

/// ABB IRB 360 geometry of Williams' paper (m).
const SB: f64 = 0.567;
const SP: f64 = 0.076;
const L_ARM: f64 = 0.524;
const L_FOREARM: f64 = 1.244;

fn nominal() -> delta::Params<f64> {
    delta::Params::nominal()
}

fn ikm(x: &V3) -> V3 {
    <Delta as ParallelRobot<f64, N, R>>::ikm(&nominal(), x).expect("reachable")
}

// ---------------------------------------------------------------------------------------------
// Williams' model, from the paper.

fn w_b() -> f64 {
    SB / (2.0 * 3f64.sqrt())
}
fn u_p() -> f64 {
    SP / 3f64.sqrt()
}
fn w_p() -> f64 {
    SP / (2.0 * 3f64.sqrt())
}

/// Base revolute joints B_i.
fn base_joint(i: usize) -> V3 {
    let (wb, s3) = (w_b(), 3f64.sqrt() / 2.0);
    [
        V3::new(0.0, -wb, 0.0),
        V3::new(s3 * wb, 0.5 * wb, 0.0),
        V3::new(-s3 * wb, 0.5 * wb, 0.0),
    ][i]
}

/// Platform points P_i in the platform frame.
fn platform_point(i: usize) -> V3 {
    [
        V3::new(0.0, -u_p(), 0.0),
        V3::new(SP / 2.0, w_p(), 0.0),
        V3::new(-SP / 2.0, w_p(), 0.0),
    ][i]
}

/// Upper-arm vectors L_i(theta_i).
fn arm(i: usize, t: f64) -> V3 {
    let (c, s, s3) = (t.cos(), t.sin(), 3f64.sqrt() / 2.0);
    [
        V3::new(0.0, -L_ARM * c, -L_ARM * s),
        V3::new(s3 * L_ARM * c, 0.5 * L_ARM * c, -L_ARM * s),
        V3::new(-s3 * L_ARM * c, 0.5 * L_ARM * c, -L_ARM * s),
    ][i]
}

/// Elbow A_i = B_i + L_i.
fn elbow(i: usize, t: f64) -> V3 {
    base_joint(i) + arm(i, t)
}

/// Both roots of Williams' E_i cos + F_i sin + G_i = 0 (tangent half-angle), [+, -].
fn williams_roots(x: &V3) -> [[f64; 2]; 3] {
    let (px, py, pz) = (x[0], x[1], x[2]);
    let (wb, up, wp) = (w_b(), u_p(), w_p());
    let (l, ll, s3) = (L_ARM, L_FOREARM, 3f64.sqrt());
    let a = wb - up;
    let b = SP / 2.0 - s3 / 2.0 * wb;
    let c = wp - wb / 2.0;
    let r2 = px * px + py * py + pz * pz;
    let efg = [
        (
            2.0 * l * (py + a),
            2.0 * pz * l,
            r2 + a * a + l * l + 2.0 * py * a - ll * ll,
        ),
        (
            -l * (s3 * (px + b) + py + c),
            2.0 * pz * l,
            r2 + b * b + c * c + l * l + 2.0 * (px * b + py * c) - ll * ll,
        ),
        (
            l * (s3 * (px - b) - py - c),
            2.0 * pz * l,
            r2 + b * b + c * c + l * l + 2.0 * (-px * b + py * c) - ll * ll,
        ),
    ];
    efg.map(|(e, f, g)| {
        let d = (e * e + f * f - g * g).sqrt();
        [
            2.0 * ((-f + d) / (g - e)).atan(),
            2.0 * ((-f - d) / (g - e)).atan(),
        ]
    })
}

/// Williams' knee-out solution: of the two roots, the one whose elbow is farther out along
/// the arm's horizontal direction B_i / |B_i|.
fn williams_knee_out(x: &V3) -> V3 {
    let roots = williams_roots(x);
    V3::from_fn(|i, _| {
        let out = base_joint(i).normalize();
        let [r1, r2] = roots[i];
        if elbow(i, r1).dot(&out) >= elbow(i, r2).dot(&out) {
            r1
        } else {
            r2
        }
    })
}

/// The elbow encoder of arm 1: angle about u_1 = ez x a_1 = +x from the upper arm L_1 to the
/// forearm P_1 - A_1.
fn elbow_angle(x: &V3, q: &V3) -> f64 {
    let arm1 = arm(0, q[0]);
    let fore = x + platform_point(0) - elbow(0, q[0]);
    let u = V3::new(1.0, 0.0, 0.0);
    arm1.cross(&fore).dot(&u).atan2(arm1.dot(&fore))
}

// ---------------------------------------------------------------------------------------------

#[test]
fn williams_published_examples() {
    // (0, 0, -900) mm -> -20.5 deg on every arm.
    let q = ikm(&V3::new(0.0, 0.0, -0.9)).map(f64::to_degrees);
    println!("(0, 0, -900) mm -> {:.4} {:.4} {:.4} deg", q[0], q[1], q[2]);
    for k in 0..3 {
        assert!((q[k] + 20.5).abs() < 0.05, "arm {}: {}", k + 1, q[k]);
    }
    // (300, 500, -1100) mm -> (47.5, -11.6, 21.4) deg, in Williams' arm numbering (arm 1 on
    // -y, arm 2 at +30 deg, arm 3 at +150 deg) = the model's chains 1, 2, 3.
    let q = ikm(&V3::new(0.3, 0.5, -1.1)).map(f64::to_degrees);
    println!(
        "(300, 500, -1100) mm -> {:.4} {:.4} {:.4} deg",
        q[0], q[1], q[2]
    );
    for (k, want) in [47.5, -11.6, 21.4].into_iter().enumerate() {
        assert!(
            (q[k] - want).abs() < 0.05,
            "arm {}: {} vs {want}",
            k + 1,
            q[k]
        );
    }
    // The generated Joints are named after Williams' theta_i.
    let j = delta::ikm(&nominal(), &delta::Pose::new(0.3, 0.5, -1.1)).unwrap();
    assert!((j.theta1.to_degrees() - 47.5).abs() < 0.05);
    assert!((j.theta2.to_degrees() + 11.6).abs() < 0.05);
    assert!((j.theta3.to_degrees() - 21.4).abs() < 0.05);
}

#[test]
fn closure_residuals_and_knee_out_branch() {
    let checks = [
        Bound::new("max |A_i P_i| - l", "m", 1e-9),
        Bound::new("max |q - Williams knee out|", "rad", 1e-9),
    ];
    closure_residuals::<Delta, N, R, 2>(
        &nominal(),
        DELTA.battery_poses(seed_offset::CLOSURE),
        checks,
        |x, q| {
            let rod = (0..3)
                .map(|i| ((elbow(i, q[i]) - (x + platform_point(i))).norm() - L_FOREARM).abs())
                .fold(0.0, f64::max);
            [rod, (q - williams_knee_out(x)).amax()]
        },
        1e-9,
    );
}

#[test]
fn sensor_matches_independent_model() {
    let p = nominal();
    let model = Bound::new("elbow angle vs independent", "rad", 1e-12);
    let independent = |x: &V3, q: &V3| {
        let r = <Delta as ParallelRobot<f64, N, R>>::rkm(&p, x, q);
        (r[0] - elbow_angle(x, q)).abs()
    };
    let poses = DELTA.battery_poses(seed_offset::SENSORS);
    sensor_model_matches::<Delta, N, R>(&p, poses, model, independent);
}

#[test]
fn unreachable_poses_are_refused() {
    let p = nominal();
    for x in [
        V3::new(0.0, 0.0, -1.79), // below the reach of every arm, inside the declared range
        V3::new(0.0, 0.0, 0.0),   // in the base plane
        V3::new(1.2, 1.2, -1.79), // far outside, at a corner of the declared ranges
        V3::new(0.0, -1.19, -1.6), // beyond arm 1, in the declared ranges
    ] {
        let got = <Delta as ParallelRobot<f64, N, R>>::ikm(&p, &x);
        assert!(
            matches!(got, Err(Error::Unreachable { discriminant, .. }) if discriminant < 0.0),
            "{x:?}: {got:?}"
        );
    }
    assert_eq!(
        <Delta as ParallelRobot<f64, N, R>>::ikm(&p, &V3::new(f64::NAN, 0.0, -1.0)),
        Err(Error::NonFinite { what: "pose" })
    );
    // Beyond the declared range of x (-1.2 m .. 1.2 m): refused before any solve.
    assert_eq!(
        <Delta as ParallelRobot<f64, N, R>>::ikm(&p, &V3::new(1.6, 0.0, -0.9)),
        Err(Error::OutOfRange {
            variable: "x",
            value: 1.6
        })
    );
    // Below the declared range (z in -1.8 m .. 0 m): refused before any solve.
    assert_eq!(
        <Delta as ParallelRobot<f64, N, R>>::ikm(&p, &V3::new(0.0, 0.0, -2.0)),
        Err(Error::OutOfRange {
            variable: "z",
            value: -2.0
        })
    );
}

#[test]
fn generated_api_names() {
    assert_eq!(delta::POSE_NAMES, ["x", "y", "z"]);
    assert_eq!(delta::JOINT_NAMES, ["theta1", "theta2", "theta3"]);
    assert_eq!(delta::SENSORS[0].name, "elbow1");
    assert_eq!(delta::SENSORS[0].unit, "rad");
    assert_eq!(
        delta::PARAM_NAMES,
        ["sB", "sP", "L[1]", "L[2]", "L[3]", "l[1]", "l[2]", "l[3]"]
    );
    println!(
        "op counts [add, mul, div, call] (after CSE, before): {:?}",
        delta::OP_COUNTS
    );
}
