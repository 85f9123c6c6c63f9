//! Linear delta (robots/linear_delta.robot) numeric battery, against an independent
//! implementation of the 3D-printer kinematics (Klipper / Marlin): carriage height
//! q_i = z + sqrt(rod^2 - dx_i^2 - dy_i^2) for towers at 210, 330 and 90 deg on a delta radius
//! of 105 mm, rods of 215 mm, and a draw-wire sensor from (0, -150, -40) mm to the nozzle.
//!
//! Test workspace: the print cylinder x^2 + y^2 <= (90 mm)^2, z in [0, 250] mm. Every battery
//! prints its worst error (`cargo test -p pkm-tests --test linear_delta -- --nocapture`).

use nalgebra::{Matrix3, SVector, Vector3};
use pkm::robots::linear_delta;
use pkm::{Error, ParallelRobot};
use pkm_tests::{
    Rng, fd_ikm, fd_sensor_jacobian, fd_sensor_partials, max_abs_diff, pinv_extended, rel_err,
    tej_matrix,
};

type V3 = Vector3<f64>;
type Printer = linear_delta::Robot;
const N: usize = 3;
const R: usize = 1;

const TOWER_DEG: [f64; 3] = [210.0, 330.0, 90.0];
const DELTA_RADIUS: f64 = 0.105;
const ROD: f64 = 0.215;
const WIRE_ANCHOR: [f64; 3] = [0.0, -0.150, -0.040];

const POSES: usize = 2000;
/// Finite-difference step (m).
const STEP: f64 = 1e-6;

fn nominal() -> linear_delta::Params<f64> {
    linear_delta::Params::nominal()
}

fn sample(rng: &mut Rng) -> V3 {
    loop {
        let (x, y) = (rng.uniform(-0.09, 0.09), rng.uniform(-0.09, 0.09));
        if x * x + y * y <= 0.09 * 0.09 {
            return V3::new(x, y, rng.uniform(0.0, 0.25));
        }
    }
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
    let mut rng = Rng::new(11);
    let (mut worst_rod, mut worst_k, mut worst_f) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..POSES {
        let x = sample(&mut rng);
        let q = ikm(&x);
        for i in 0..3 {
            let carriage = tower(i) + V3::new(0.0, 0.0, q[i]);
            worst_rod = worst_rod.max(((carriage - x).norm() - ROD).abs());
            assert!(q[i] > x[2], "branch max: carriage above the nozzle");
        }
        worst_k = worst_k.max((q - klipper(&x)).amax());
        let f = <Printer as ParallelRobot<f64, N, R>>::constraints(&p, &x, &q);
        worst_f = worst_f.max(f.amax());
    }
    println!(
        "max |C_i N| - rod = {worst_rod:e} m, max |q - Klipper| = {worst_k:e} m, max f = {worst_f:e} m^2"
    );
    assert!(worst_rod < 1e-9);
    assert!(worst_k < 1e-12);
    assert!(worst_f < 1e-12);
    // Home (0, 0, 0): every carriage at sqrt(rod^2 - radius^2).
    let q = ikm(&V3::zeros());
    let home = (ROD * ROD - DELTA_RADIUS * DELTA_RADIUS).sqrt();
    assert!((q - V3::repeat(home)).amax() < 1e-15);
    let j = linear_delta::ikm(&p, &linear_delta::Pose::new(0.0, 0.0, 0.0)).unwrap();
    assert!((j.q1 - home).abs() < 1e-15 && (j.q3 - home).abs() < 1e-15);
}

#[test]
fn inverse_jacobian_matches_finite_differences() {
    let p = nominal();
    let mut rng = Rng::new(12);
    let mut worst = 0.0f64;
    for _ in 0..POSES {
        let x = sample(&mut rng);
        let q = ikm(&x);
        let jac = <Printer as ParallelRobot<f64, N, R>>::jacobians(&p, &x, &q).expect("regular");
        let jinv = jac.jq.try_inverse().expect("no serial singularity") * jac.jx;
        let fd = fd_ikm::<Printer, N, R>(&p, &x, STEP);
        worst = worst.max(rel_err(&jinv, &fd));
        assert!(max_abs_diff(&(jac.j * fd), &Matrix3::identity()) < 1e-6);
    }
    println!("max relative error of J^-1 = J_q^-1 J_x vs central FD (step {STEP}): {worst:e}");
    assert!(worst < 1e-6);
}

#[test]
fn sensor_matches_independent_model_and_finite_differences() {
    let p = nominal();
    let mut rng = Rng::new(13);
    let (mut worst_h, mut worst_part, mut worst_tot) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..POSES {
        let x = sample(&mut rng);
        let q = ikm(&x);
        let r = linear_delta::rkm(
            &p,
            &linear_delta::Pose::from_vector(&x),
            &linear_delta::Joints::from_vector(&q),
        );
        worst_h = worst_h.max((r.wire - (x - V3::from(WIRE_ANCHOR)).norm()).abs());
        let (hx, hq) = <Printer as ParallelRobot<f64, N, R>>::sensor_jacobians(&p, &x, &q);
        let (fx, fq) = fd_sensor_partials::<Printer, N, R>(&p, &x, &q, STEP);
        worst_part = worst_part.max(rel_err(&hx, &fx));
        assert_eq!(hq, fq, "the wire does not depend on the carriages directly");
        let h = <Printer as ParallelRobot<f64, N, R>>::sensor_jacobian(&p, &x, &q).unwrap();
        let fd = fd_sensor_jacobian::<Printer, N, R>(&p, &x, STEP);
        worst_tot = worst_tot.max(rel_err(&h, &fd));
    }
    println!(
        "wire length vs independent: {worst_h:e} m; dh/dx vs FD: {worst_part:e}; H vs FD: {worst_tot:e}"
    );
    assert!(worst_h < 1e-12);
    assert!(worst_part < 1e-6);
    assert!(worst_tot < 1e-6);
}

#[test]
fn tej_is_the_pseudo_inverse_of_the_extended_jacobian() {
    let p = nominal();
    let mut rng = Rng::new(14);
    let mut worst = 0.0f64;
    for _ in 0..POSES {
        let x = sample(&mut rng);
        let q = ikm(&x);
        let h = <Printer as ParallelRobot<f64, N, R>>::sensor_jacobian(&p, &x, &q).unwrap();
        let t = <Printer as ParallelRobot<f64, N, R>>::tej(&p, &x, &q).unwrap();
        worst = worst.max((tej_matrix(&t) - pinv_extended(&h)).amax());
    }
    println!("max |TEJ - pinv([I; H])| = {worst:e}");
    assert!(worst < 1e-12);
}

#[test]
fn f32_agrees_with_f64() {
    let p64 = nominal();
    let p32 = linear_delta::Params::<f32>::nominal();
    let mut rng = Rng::new(15);
    let (mut wq, mut wj, mut wt) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..POSES {
        let x = sample(&mut rng);
        let x32: SVector<f32, 3> = x.cast();
        let q = ikm(&x);
        let q32 = <Printer as ParallelRobot<f32, N, R>>::ikm(&p32, &x32).unwrap();
        wq = wq.max((q32.cast::<f64>() - q).amax());
        let j = <Printer as ParallelRobot<f64, N, R>>::jacobians(&p64, &x, &q).unwrap();
        let j32 = <Printer as ParallelRobot<f32, N, R>>::jacobians(&p32, &x32, &q32).unwrap();
        wj = wj.max(rel_err(&j32.j.cast::<f64>(), &j.j));
        let t = <Printer as ParallelRobot<f64, N, R>>::tej(&p64, &x, &q).unwrap();
        let t32 = <Printer as ParallelRobot<f32, N, R>>::tej(&p32, &x32, &q32).unwrap();
        wt = wt
            .max((t32.motor.cast::<f64>() - t.motor).amax())
            .max((t32.sensor.cast::<f64>() - t.sensor).amax());
    }
    println!("f32 vs f64: q {wq:e} m, J (relative) {wj:e}, TEJ {wt:e}");
    assert!(wq < 1e-4);
    assert!(wj < 1e-4);
    assert!(wt < 1e-4);
}

#[test]
fn unreachable_poses_are_refused() {
    let p = nominal();
    for (x, chain) in [
        (V3::new(0.0, -0.2, 0.1), 3),   // 305 mm from tower C (at 90 deg)
        (V3::new(0.25, 0.1, 0.0), 1),   // beyond the rod of tower A (at 210 deg)
        (V3::new(-0.25, -0.1, 0.0), 2), // beyond the rod of tower B (at 330 deg)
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
