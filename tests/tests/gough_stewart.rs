//! Gough-Stewart platform (robots/gough_stewart.robot) numeric battery, against an independent
//! implementation: leg lengths |t + R p_i - b_i| with R = Rz(yaw) Ry(pitch) Rx(roll) written
//! out entry by entry here (and cross-checked against nalgebra's Euler angles), base joints at
//! 500 mm and 350, 10, 110, 130, 230, 250 deg, platform joints at 300 mm and 310, 50, 70, 170,
//! 190, 290 deg. Two redundant telemeters (R = 2), so the TEJ takes its general form.
//!
//! Test workspace: x, y in [-100, 100] mm, z in [600, 800] mm, roll, pitch, yaw in
//! [-10, 10] deg (`pkm_tests::registry::gough_stewart_pose`). The generic battery (Jacobians,
//! TEJ, f32) is tests/tests/battery.rs; the items here need the independent model and print
//! their worst error (`cargo test -p pkm-tests --test gough_stewart -- --nocapture`).

use nalgebra::{Matrix3, Rotation3, SVector, Vector3, Vector6};
use pkm::robots::gough_stewart as gs;
use pkm::{Error, ParallelRobot};
use pkm_tests::registry::{GOUGH_STEWART, gough_stewart_pose, seed_offset};
use pkm_tests::{Bound, Rng, closure_residuals, draw, max_abs_diff, sensor_model_matches};

type V3 = Vector3<f64>;
type V6 = Vector6<f64>;
type Hexapod = gs::Robot;
const N: usize = 6;
const R: usize = 2;

const RB: f64 = 0.500;
const RP: f64 = 0.300;
const BASE_DEG: [f64; 6] = [350.0, 10.0, 110.0, 130.0, 230.0, 250.0];
const PLATFORM_DEG: [f64; 6] = [310.0, 50.0, 70.0, 170.0, 190.0, 290.0];

fn nominal() -> gs::Params<f64> {
    gs::Params::nominal()
}

/// R = Rz(yaw) Ry(pitch) Rx(roll), entry by entry.
fn rotation(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (cr, sr) = (roll.cos(), roll.sin());
    let (cp, sp) = (pitch.cos(), pitch.sin());
    let (cy, sy) = (yaw.cos(), yaw.sin());
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

fn on_circle(r: f64, deg: f64) -> V3 {
    let a = deg.to_radians();
    V3::new(r * a.cos(), r * a.sin(), 0.0)
}

/// Platform point t + R p in the base frame.
fn world(x: &V6, p: &V3) -> V3 {
    V3::new(x[0], x[1], x[2]) + rotation(x[3], x[4], x[5]) * p
}

/// Independent leg lengths |t + R p_i - b_i|.
fn leg_lengths(x: &V6) -> V6 {
    V6::from_fn(|i, _| {
        (world(x, &on_circle(RP, PLATFORM_DEG[i])) - on_circle(RB, BASE_DEG[i])).norm()
    })
}

/// Independent telemeters: base centre -> platform (0, 100 mm, 0); (700, 200, 0) mm ->
/// platform rim (rp, 0, 0).
fn telemeters(x: &V6) -> SVector<f64, 2> {
    SVector::<f64, 2>::new(
        world(x, &V3::new(0.0, 0.1, 0.0)).norm(),
        (world(x, &V3::new(RP, 0.0, 0.0)) - V3::new(0.7, 0.2, 0.0)).norm(),
    )
}

#[test]
fn own_rotation_matches_nalgebra_euler_angles() {
    let mut rng = Rng::new(20);
    for _ in 0..100 {
        let (r, p, y) = (
            rng.uniform(-3.0, 3.0),
            rng.uniform(-1.5, 1.5),
            rng.uniform(-3.0, 3.0),
        );
        let m = Rotation3::from_euler_angles(r, p, y).into_inner();
        assert!(max_abs_diff(&rotation(r, p, y), &m) < 1e-15);
    }
}

#[test]
fn leg_lengths_match_the_independent_model() {
    let p = nominal();
    let checks = [Bound::new("max |q_i - |t + R p_i - b_i||", "m", 1e-9)];
    closure_residuals::<Hexapod, N, R, 1>(
        &p,
        GOUGH_STEWART.battery_poses(seed_offset::CLOSURE),
        checks,
        |x, q| [(q - leg_lengths(x)).amax()],
        1e-12,
    );
    // Home: every leg equal by symmetry, about 775 mm.
    let q = gs::ikm(&p, &gs::Pose::new(0.0, 0.0, 0.7, 0.0, 0.0, 0.0)).unwrap();
    let legs = [q.leg1, q.leg2, q.leg3, q.leg4, q.leg5, q.leg6];
    println!("home legs: {legs:?}");
    assert!(
        legs.iter()
            .all(|l| (l - legs[0]).abs() < 1e-12 && (l - 0.775).abs() < 0.005)
    );
}

#[test]
fn sensors_match_independent_model() {
    let p = nominal();
    let model = Bound::new("telemeters vs independent", "m", 1e-12);
    let independent = |x: &V6, q: &V6| {
        let r = gs::rkm(&p, &gs::Pose::from_vector(x), &gs::Joints::from_vector(q));
        let want = telemeters(x);
        (r.leg7 - want[0]).abs().max((r.leg8 - want[1]).abs())
    };
    let poses = GOUGH_STEWART.battery_poses(seed_offset::SENSORS);
    sensor_model_matches::<Hexapod, N, R>(&p, poses, model, independent);
}

/// A leg length always exists (the discriminant of |A - b|^2 - q^2 = 0 is 4 |A - b|^2 >= 0), so
/// unreachability comes from the legs' declared stroke (550 mm .. 1050 mm): a pose needing a leg
/// outside it is `Unreachable` with that leg named. Non-finite input is `NonFinite`.
#[test]
fn poses_beyond_the_stroke_are_unreachable_and_non_finite_input_is_refused() {
    let p = nominal();
    assert_eq!(gs::JOINT_LIMITS, [Some((0.55, 1.05)); 6]);
    for (x, why) in [
        (V6::new(5.0, -3.0, 0.7, 0.5, -0.4, 0.6), "far away"),
        (
            V6::new(0.0, 0.0, 0.3, 0.0, 0.0, 0.0),
            "too low: legs shorter than 550 mm",
        ),
        (
            V6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0),
            "too high: legs longer than 1050 mm (inside the declared z range)",
        ),
    ] {
        let legs = leg_lengths(&x);
        match <Hexapod as ParallelRobot<f64, N, R>>::ikm(&p, &x) {
            Err(Error::Unreachable {
                chain,
                discriminant,
            }) => {
                let l = legs[chain - 1];
                assert!(
                    !(0.55..=1.05).contains(&l),
                    "{why}: leg {chain} = {l} is inside the stroke"
                );
                assert!(discriminant < 0.0);
            }
            other => panic!("{why}: {other:?}"),
        }
    }
    // Outside the declared z range (0 m .. 1.05 m): refused before any solve, the platform
    // mirrored below the base included (its legs have the same lengths).
    for z in [1.2, -0.7] {
        let x = V6::new(0.0, 0.0, z, 0.0, 0.0, 0.0);
        assert_eq!(
            <Hexapod as ParallelRobot<f64, N, R>>::ikm(&p, &x),
            Err(Error::OutOfRange {
                variable: "z",
                value: z
            })
        );
    }
    // Every pose of the test workspace is inside the stroke.
    for x in draw(99, 2000, gough_stewart_pose) {
        assert!(<Hexapod as ParallelRobot<f64, N, R>>::ikm(&p, &x).is_ok());
    }
    for k in 0..6 {
        let mut x = V6::new(0.0, 0.0, 0.7, 0.0, 0.0, 0.0);
        x[k] = f64::NAN;
        assert_eq!(
            <Hexapod as ParallelRobot<f64, N, R>>::ikm(&p, &x),
            Err(Error::NonFinite { what: "pose" })
        );
    }
}

#[test]
fn generated_api_names() {
    assert_eq!(gs::POSE_NAMES, ["x", "y", "z", "roll", "pitch", "yaw"]);
    assert_eq!(
        gs::JOINT_NAMES,
        ["leg1", "leg2", "leg3", "leg4", "leg5", "leg6"]
    );
    assert_eq!(gs::SENSORS.map(|s| s.name), ["leg7", "leg8"]);
    assert_eq!(gs::PARAM_NAMES, ["rb", "rp"]);
    println!(
        "op counts [add, mul, div, call] (after CSE, before): {:?}",
        gs::OP_COUNTS
    );
}
