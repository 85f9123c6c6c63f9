//! Gough-Stewart platform (robots/gough_stewart.robot) numeric battery, against an independent
//! implementation: leg lengths |t + R p_i - b_i| with R = Rz(yaw) Ry(pitch) Rx(roll) written
//! out entry by entry here (and cross-checked against nalgebra's Euler angles), base joints at
//! 500 mm and 350, 10, 110, 130, 230, 250 deg, platform joints at 300 mm and 310, 50, 70, 170,
//! 190, 290 deg. Two redundant telemeters (R = 2), so the TEJ takes its general form.
//!
//! The model's 36 joint coordinates (`b[i]`, `p[i]`) and 6 leg offsets (`l0[i]`) are parameter
//! slots: the tests below check them against the circles above, against the model as it was
//! written before (joints computed from two radii), and calibrate them from tracker data.
//!
//! Test workspace: x, y in [-100, 100] mm, z in [600, 800] mm, roll, pitch, yaw in
//! [-10, 10] deg (`pkm_tests::registry::gough_stewart_pose`). The generic battery (Jacobians,
//! TEJ, f32) is tests/tests/battery.rs; the items here need the independent model and print
//! their worst error (`cargo test -p pkm-tests --test gough_stewart -- --nocapture`).

use nalgebra::{Matrix3, Rotation3, SVector, Vector3, Vector6};
use pkm::calibration::{
    Calibration, CalibrationConfig, CalibrationModel, Measured, Observation, RobotModel, identify,
};
use pkm::robots::gough_stewart::{self as gs, N, R};
use pkm::{Error, ParallelRobot};
use pkm_tests::registry::{GOUGH_STEWART, gough_stewart_pose, seed_offset};
use pkm_tests::{Bound, Rng, closure_residuals, draw, max_abs_diff, sensor_model_matches};

type V3 = Vector3<f64>;
type V6 = Vector6<f64>;
type Hexapod = gs::Robot;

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
    assert_eq!(gs::PARAM_SLOTS, 42);
    assert_eq!(
        gs::PARAM_NAMES[..4],
        ["b[1].x", "b[1].y", "b[1].z", "b[2].x"]
    );
    assert_eq!(gs::PARAM_NAMES[18..21], ["p[1].x", "p[1].y", "p[1].z"]);
    assert_eq!(
        gs::PARAM_NAMES[35..],
        [
            "p[6].z", "l0[1]", "l0[2]", "l0[3]", "l0[4]", "l0[5]", "l0[6]"
        ]
    );
    println!(
        "op counts [add, mul, div, call] (after CSE, before): {:?}",
        gs::OP_COUNTS
    );
}

pkm::parallel_robot!(
    /// The model as it was written before its joints became parameters: joints on circles of
    /// the radii `rb` and `rp`, computed in the chain.
    mod circles = inline r#"robot circles;
pose {
    x: length; y: length; z: length in 0 m .. 1.05 m;
    roll: angle in -45 deg .. 45 deg; pitch: angle in -45 deg .. 45 deg; yaw: angle in -45 deg .. 45 deg;
}
param rb = 500 mm;
param rp = 300 mm;
const base_angle = [350 deg, 10 deg, 110 deg, 130 deg, 230 deg, 250 deg];
const platform_angle = [310 deg, 50 deg, 70 deg, 170 deg, 190 deg, 290 deg];
body platform = frame([x, y, z], rot_z(yaw) * rot_y(pitch) * rot_x(roll));
chain i in 1..6 {
    let b = rb * [cos(base_angle[i]), sin(base_angle[i]), 0];
    let p = platform * (rp * [cos(platform_angle[i]), sin(platform_angle[i]), 0]);
    actuator leg prismatic in 550 mm .. 1050 mm;
    closure distance(p, b) = leg;
    branch max;
}
sensor leg7 { measures distance(platform * [0 mm, 100 mm, 0 mm], [0 mm, 0 mm, 0 mm]); resolution 1 um; }
sensor leg8 { measures distance(platform * [rp, 0 mm, 0 mm], [700 mm, 200 mm, 0 mm]); resolution 1 um; }
"#
);

/// The written-out joint coordinates are the f64 values of the circle geometry, bit for bit,
/// and the leg offsets are zero.
#[test]
fn joint_coordinates_are_the_circle_geometry_to_the_bit() {
    let p = nominal();
    for i in 0..6 {
        let (b, q) = (on_circle(RB, BASE_DEG[i]), on_circle(RP, PLATFORM_DEG[i]));
        for c in 0..3 {
            assert_eq!(
                p.b[i][c].to_bits(),
                b[c].to_bits(),
                "b[{}] coordinate {c}",
                i + 1
            );
            assert_eq!(
                p.p[i][c].to_bits(),
                q[c].to_bits(),
                "p[{}] coordinate {c}",
                i + 1
            );
        }
    }
    assert_eq!(p.l0, [0.0; 6]);
}

/// The IKM, the readings and the Jacobians of the point-parameter model agree with the model
/// written from the two radii, at 2000 poses of the test workspace.
#[test]
fn ikm_agrees_with_the_circle_model_to_1e_12() {
    type Old = circles::Robot;
    let (p, old) = (nominal(), circles::Params::<f64>::nominal());
    let (mut dq, mut dr, mut dj) = (0.0f64, 0.0f64, 0.0f64);
    for x in draw(0x6565, 2000, gough_stewart_pose) {
        let q = <Hexapod as ParallelRobot<f64, N, R>>::ikm(&p, &x).unwrap();
        let q_old = <Old as ParallelRobot<f64, N, R>>::ikm(&old, &x).unwrap();
        dq = dq.max((q - q_old).amax());
        let r = <Hexapod as ParallelRobot<f64, N, R>>::rkm(&p, &x, &q);
        dr = dr.max((r - <Old as ParallelRobot<f64, N, R>>::rkm(&old, &x, &q)).amax());
        let j = <Hexapod as ParallelRobot<f64, N, R>>::jacobians(&p, &x, &q).unwrap();
        let j_old = <Old as ParallelRobot<f64, N, R>>::jacobians(&old, &x, &q).unwrap();
        dj = dj.max((j.j - j_old.j).amax());
    }
    println!("max |q - q_circles| {dq:e} m, readings {dr:e} m, J {dj:e}");
    assert!(
        dq <= 1e-12 && dr <= 1e-12 && dj <= 1e-12,
        "{dq:e} {dr:e} {dj:e}"
    );
}

type Model = RobotModel<Hexapod, N, R>;

/// A robot whose 36 joint coordinates and 6 leg offsets are each off by a uniform error of
/// up to 1 mm.
fn perturbed_truth(seed: u64) -> Vec<f64> {
    let mut rng = Rng::new(seed);
    let mut truth = Model::new().nominal();
    for v in &mut truth {
        *v += rng.uniform(-1e-3, 1e-3);
    }
    truth
}

/// A tracker measuring the first `measured` pose coordinates (6: the whole platform pose;
/// noise `sigma` m and rad, 0: exact) at `poses` of the robot `truth`, the motors exact.
fn tracker_campaign(
    truth: &[f64],
    poses: &[V6],
    (measured, sigma): (usize, f64),
    rng: &mut Rng,
) -> Vec<Observation> {
    let model = Model::new();
    poses
        .iter()
        .map(|x| {
            let q = model.ikm(truth, x.as_slice()).unwrap();
            let mut o = Observation::motors(q, N, R);
            for (j, m) in o.pose.iter_mut().enumerate().take(measured) {
                *m = Some(Measured::new(x[j] + sigma * rng.normal()));
            }
            o
        })
        .collect()
}

/// Mean translation error (m) and rms rotation error (rad) over `poses` when the controller
/// uses the slots `used` on the robot `truth`: q = IKM(used, x_d), actual = FKM(truth, q).
fn pose_error(used: &[f64], truth: &[f64], poses: &[V6]) -> (f64, f64) {
    let model = Model::new();
    let (mut xyz, mut rot2) = (0.0, 0.0);
    for x in poses {
        let q = model.ikm(used, x.as_slice()).unwrap();
        let actual = model.fkm(truth, &q, x.as_slice()).unwrap();
        let e: Vec<f64> = actual.iter().zip(x.iter()).map(|(a, b)| a - b).collect();
        xyz += (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
        rot2 += (e[3] * e[3] + e[4] * e[4] + e[5] * e[5]) / 3.0;
    }
    let n = poses.len() as f64;
    (xyz / n, (rot2 / n).sqrt())
}

fn calibrate(truth: &[f64], tracker: (usize, f64)) -> Calibration {
    let poses: Vec<V6> = draw(0xca1, 60, gough_stewart_pose).collect();
    let observations = tracker_campaign(truth, &poses, tracker, &mut Rng::new(0x5e));
    // Without the tolerances' priors: what the tracker alone identifies (exact data give the
    // truth to rounding only without a prior pulling towards the nominal geometry).
    let config = CalibrationConfig {
        start_pose: vec![0.0, 0.0, 0.7, 0.0, 0.0, 0.0],
        priors: false,
        ..CalibrationConfig::default()
    };
    let model = Model::new();
    identify(&model, &model.nominal(), &observations, &config).unwrap()
}

/// A tracker measuring the platform pose reaches every joint coordinate and leg offset: all
/// 42 slots are identified, and on a robot with perturbed joints the calibrated model brings
/// the pose error down by a large factor (exact data: to rounding; tracker noise: to the
/// noise's level).
#[test]
fn calibration_reaches_the_joint_coordinates() {
    let check: Vec<V6> = draw(0xacc, 200, gough_stewart_pose).collect();
    let nominal = Model::new().nominal();
    for (seed, sigma, factor) in [(1, 0.0, 1e6), (2, 0.0, 1e6), (3, 2e-5, 10.0)] {
        let truth = perturbed_truth(seed);
        let cal = calibrate(&truth, (6, sigma));
        let report = &cal.identifiability;
        if seed == 1 {
            println!("{report}");
        }
        for name in gs::PARAM_NAMES {
            assert!(
                report.identified.iter().any(|n| n == name),
                "{name} is not identified: {report}"
            );
        }
        let before = pose_error(&nominal, &truth, &check);
        let after = pose_error(&cal.params, &truth, &check);
        let slot_errors = nalgebra::DVector::from_iterator(
            truth.len(),
            cal.params.iter().zip(&truth).map(|(a, b)| a - b),
        );
        let worst_slot = slot_errors.amax();
        println!(
            "seed {seed}, tracker noise {sigma:e}: rank {}, condition {:.3e}, {} iterations; mean translation error {:.3e} m -> {:.3e} m, rotation rms {:.3e} -> {:.3e} rad; largest slot error {worst_slot:.3e} m",
            report.rank, report.condition, cal.iterations, before.0, after.0, before.1, after.1
        );
        assert!(
            before.0 > 1e-4,
            "the perturbation moves the platform: {before:?}"
        );
        assert!(
            after.0 * factor < before.0 && after.1 * factor < before.1,
            "seed {seed}: {before:?} -> {after:?}"
        );
    }
}

/// A tracker measuring the platform centre alone (x, y, z) leaves three directions unseen:
/// turning every platform joint about the platform centre by one small rotation (the FKM then
/// finds the platform turned back, its centre unmoved). The other 39 slots are identified.
#[test]
fn position_only_tracker_leaves_the_platform_frame_rotation_unseen() {
    let cal = calibrate(&perturbed_truth(4), (3, 0.0));
    let report = &cal.identifiability;
    println!("{report}");
    assert_eq!((report.rank, report.held.len()), (39, 3), "{report}");
    assert!(report.held.iter().all(|n| n.starts_with("p[")), "{report}");
    assert!(
        report
            .identified
            .iter()
            .filter(|n| n.starts_with("b["))
            .count()
            == 18
    );
}
