//! Linear delta (robots/linear_delta.robot) numeric battery, against an independent
//! implementation of the 3D-printer kinematics (Klipper / Marlin): carriage height
//! q_i = z + sqrt(rod^2 - dx_i^2 - dy_i^2) for towers at 210, 330 and 90 deg on a delta radius
//! of 105 mm, rods of 215 mm, and a draw-wire sensor from (0, -150, -40) mm to the nozzle.
//!
//! Test workspace: the print cylinder x^2 + y^2 <= (90 mm)^2, z in [0, 250] mm
//! (`pkm_tests::registry::linear_delta_pose`). The generic battery (Jacobians, TEJ, f32) is
//! tests/tests/battery.rs; the items here need the independent model and print their worst
//! error (`cargo test -p pkm-tests --test linear_delta -- --nocapture`).

use nalgebra::Vector3;
use pkm::robots::linear_delta;
use pkm::{Error, ParallelRobot};
use pkm_tests::registry::{LINEAR_DELTA, seed_offset};
use pkm_tests::{Bound, closure_residuals, sensor_model_matches};

type V3 = Vector3<f64>;
type Printer = linear_delta::Robot;
const N: usize = 3;
const R: usize = 1;

const TOWER_DEG: [f64; 3] = [210.0, 330.0, 90.0];
const DELTA_RADIUS: f64 = 0.105;
const ROD: f64 = 0.215;
const WIRE_ANCHOR: [f64; 3] = [0.0, -0.150, -0.040];

fn nominal() -> linear_delta::Params<f64> {
    linear_delta::Params::nominal()
}

fn ikm(x: &V3) -> V3 {
    <Printer as ParallelRobot<f64, N, R>>::ikm(&nominal(), x).expect("reachable")
}

fn tower(i: usize) -> V3 {
    let a = TOWER_DEG[i].to_radians();
    V3::new(DELTA_RADIUS * a.cos(), DELTA_RADIUS * a.sin(), 0.0)
}

/// Klipper's inverse kinematics: carriage heights.
fn klipper(x: &V3) -> V3 {
    V3::from_fn(|i, _| {
        let (dx, dy) = (tower(i)[0] - x[0], tower(i)[1] - x[1]);
        x[2] + (ROD * ROD - dx * dx - dy * dy).sqrt()
    })
}

#[test]
fn matches_klipper_and_closes_the_rods() {
    let p = nominal();
    let checks = [
        Bound::new("max |C_i N| - rod", "m", 1e-9),
        Bound::new("max |q - Klipper|", "m", 1e-12),
    ];
    closure_residuals::<Printer, N, R, 2>(
        &p,
        LINEAR_DELTA.battery_poses(seed_offset::CLOSURE),
        checks,
        |x, q| {
            let mut rod = 0.0f64;
            for i in 0..3 {
                let carriage = tower(i) + V3::new(0.0, 0.0, q[i]);
                rod = rod.max(((carriage - x).norm() - ROD).abs());
                assert!(q[i] > x[2], "branch max: carriage above the nozzle");
            }
            [rod, (q - klipper(x)).amax()]
        },
        1e-12,
    );
    // Home (0, 0, 0): every carriage at sqrt(rod^2 - radius^2).
    let q = ikm(&V3::zeros());
    let home = (ROD * ROD - DELTA_RADIUS * DELTA_RADIUS).sqrt();
    assert!((q - V3::repeat(home)).amax() < 1e-15);
    let j = linear_delta::ikm(&p, &linear_delta::Pose::new(0.0, 0.0, 0.0)).unwrap();
    assert!((j.q1 - home).abs() < 1e-15 && (j.q3 - home).abs() < 1e-15);
}

#[test]
fn sensor_matches_independent_model() {
    let p = nominal();
    let model = Bound::new("wire length vs independent", "m", 1e-12);
    let independent = |x: &V3, q: &V3| {
        let r = linear_delta::rkm(
            &p,
            &linear_delta::Pose::from_vector(x),
            &linear_delta::Joints::from_vector(q),
        );
        (r.wire - (x - V3::from(WIRE_ANCHOR)).norm()).abs()
    };
    let poses = LINEAR_DELTA.battery_poses(seed_offset::SENSORS);
    sensor_model_matches::<Printer, N, R>(&p, poses, model, independent);
}

#[test]
fn unreachable_poses_are_refused() {
    let p = nominal();
    for (x, chain) in [
        (V3::new(0.0, -0.2, 0.1), 3),  // 305 mm from tower C (at 90 deg)
        (V3::new(0.2, 0.1, 0.0), 1),   // 328 mm from tower A (at 210 deg), beyond its rod
        (V3::new(-0.2, -0.1, 0.0), 2), // 295 mm from tower B (at 330 deg)
    ] {
        let got = <Printer as ParallelRobot<f64, N, R>>::ikm(&p, &x);
        assert!(
            matches!(got, Err(Error::Unreachable { chain: c, discriminant }) if c == chain && discriminant < 0.0),
            "{x:?}: {got:?}"
        );
    }
}

#[test]
fn generated_api_names() {
    assert_eq!(linear_delta::JOINT_NAMES, ["q1", "q2", "q3"]);
    assert_eq!(linear_delta::SENSORS[0].name, "wire");
    assert_eq!(linear_delta::SENSORS[0].unit, "m");
    assert_eq!(linear_delta::PARAM_NAMES.len(), 9);
    println!(
        "op counts [add, mul, div, call] (after CSE, before): {:?}",
        linear_delta::OP_COUNTS
    );
}
