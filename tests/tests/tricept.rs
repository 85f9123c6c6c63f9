//! Tricept-like robot (robots/tricept.robot): three UPS legs and a passive centre leg whose
//! unknowns (universal joint angles a, b, slide s) the compiler solves from the constraint
//! `rot_x(a) rot_y(b) [0, 0, s] = [x, y, z]`. Against an independent model written here: the
//! passive leg in closed form, `a = atan2(-y, z)`, `b = atan2(x, sqrt(y^2 + z^2))`,
//! `s = |p|` (the leg points at the platform centre), the platform turned by
//! `R = Rx(a) Ry(b)`, the legs `q_i = |A_i - (p + R b_i)|`, and the centre leg's scale `s`.
//!
//! Test workspace: the cylinder of 150 mm radius, z from 650 to 950 mm
//! (`pkm_tests::registry::tricept_pose`). The generic battery (Jacobians, TEJ, f32,
//! robustness, FKM, dynamics, no allocation) runs it through the registry; the parameter
//! Jacobians against dual numbers and finite differences are in tests/tests/param_jacobians.rs.

use nalgebra::{Matrix3, Rotation3, Vector3};
use pkm::robots::tricept;
use pkm::{Error, ParallelRobot, RobotFrame};
use pkm_tests::registry::{TRICEPT, seed_offset};
use pkm_tests::{Bound, closure_residuals};

type V3 = Vector3<f64>;
type Tricept = tricept::Robot;
const N: usize = 3;
const R: usize = 1;

const BETA_DEG: [f64; 3] = [90.0, 210.0, 330.0];
const RB: f64 = 0.400;
const RP: f64 = 0.150;

/// The passive leg in closed form: `(a, b, s)` and the platform's rotation.
fn passive_leg(p: &V3) -> (f64, f64, f64, Matrix3<f64>) {
    let a = (-p[1]).atan2(p[2]);
    let b = p[0].atan2(p[1].hypot(p[2]));
    let r =
        Rotation3::from_axis_angle(&V3::x_axis(), a) * Rotation3::from_axis_angle(&V3::y_axis(), b);
    (a, b, p.norm(), *r.matrix())
}

/// Leg `i`'s length at platform centre `p`.
fn independent_joint(i: usize, p: &V3) -> f64 {
    let beta = BETA_DEG[i].to_radians();
    let u = V3::new(beta.cos(), beta.sin(), 0.0);
    let (_, _, _, r) = passive_leg(p);
    (RB * u - (p + r * (RP * u))).norm()
}

fn nominal() -> tricept::Params<f64> {
    tricept::Params::nominal()
}

#[test]
fn ikm_matches_the_closed_form_passive_leg_at_1000_poses() {
    let p = nominal();
    let checks = [
        Bound::new("max |q - independent|", "m", 1e-10),
        Bound::new("max |centre scale - |p||", "m", 1e-12),
    ];
    let poses = TRICEPT.battery_poses(seed_offset::CLOSURE).take(1000);
    closure_residuals::<Tricept, N, R, 2>(
        &p,
        poses,
        checks,
        |x, q| {
            let dq = (0..3)
                .map(|i| (q[i] - independent_joint(i, x)).abs())
                .fold(0.0, f64::max);
            let s = <Tricept as ParallelRobot<f64, N, R>>::rkm(&p, x, q)[0];
            [dq, (s - x.norm()).abs()]
        },
        1e-14,
    );
}

#[test]
fn the_platform_turns_with_the_passive_leg() {
    let p = nominal();
    let mut worst = 0.0f64;
    for x in TRICEPT.battery_poses(seed_offset::SENSORS).take(1000) {
        let got = <Tricept as RobotFrame<f64, N, R>>::rotation_matrix(&p, &x);
        let (_, _, _, want) = passive_leg(&x);
        worst = worst.max((got - want).amax());
    }
    println!("platform rotation vs Rx(a) Ry(b): worst entry {worst:e}");
    assert!(worst < 1e-14, "{worst:e}");
    assert_eq!(<Tricept as RobotFrame<f64, N, R>>::BODY, "platform");
}

#[test]
fn a_pose_the_passive_leg_cannot_take_is_refused_with_its_name() {
    let p = nominal();
    // In the pose box, but the leg would tilt by 17 deg about x: `a` outside its joint's
    // declared +-15 deg.
    let tilted = V3::new(0.0, -0.19, 0.62);
    match <Tricept as ParallelRobot<f64, N, R>>::ikm(&p, &tilted) {
        Err(Error::OutOfRange { variable, value }) => {
            assert_eq!(variable, "a");
            assert!((value - 0.19f64.atan2(0.62)).abs() < 1e-12, "{value}");
        }
        other => panic!("{other:?}"),
    }
    let nan = V3::new(f64::NAN, 0.0, 0.8);
    assert!(matches!(
        <Tricept as ParallelRobot<f64, N, R>>::ikm(&p, &nan),
        Err(Error::NonFinite { .. })
    ));
}

#[test]
fn the_model_has_no_dependent_coordinates() {
    // Passive joints are internal: the pose is the platform centre alone.
    assert!(<Tricept as ParallelRobot<f64, N, R>>::DEPENDENT_NAMES.is_empty());
    let mut none: [f64; 0] = [];
    let p = nominal();
    let x = V3::new(0.0, 0.0, 0.8);
    assert!(
        <Tricept as ParallelRobot<f64, N, R>>::dependent_coordinates_into(&p, &x, &mut none)
            .is_ok()
    );
}

#[test]
fn the_inverse_jacobian_is_the_ikms_derivative_by_dual_numbers() {
    // Dual numbers through the IKM's solve of the implicit unknowns, then its chains, against
    // J^-1 from the implicitly differentiated constraint Jacobians.
    let poses = TRICEPT
        .battery_poses(seed_offset::INVERSE_JACOBIAN)
        .take(500);
    let worst = pkm_tests::ikm_dual_derivative_vs_inverse_jacobian::<Tricept, N, R>(poses);
    println!("max |dq/dx (dual) - J^-1| / max |J^-1| = {worst:e}");
    assert!(worst < 1e-12, "{worst:e}");
}

pkm::parallel_robot!(mod tricept_by_hand = "models/tricept_by_hand.robot");

#[test]
fn the_solved_leg_agrees_with_the_leg_derived_by_hand_at_1000_poses() {
    // The same robot with a, b written in closed form into the model (no passive variable):
    // the IKM, J and the readings of the two generated modules.
    type ByHand = tricept_by_hand::Robot;
    let (p, ph) = (nominal(), <ByHand as ParallelRobot<f64, N, R>>::nominal());
    let mut worst = 0.0f64;
    for x in TRICEPT.battery_poses(seed_offset::TEJ).take(1000) {
        let q = <Tricept as ParallelRobot<f64, N, R>>::ikm(&p, &x).expect("reachable");
        let qh = <ByHand as ParallelRobot<f64, N, R>>::ikm(&ph, &x).expect("reachable");
        let j = <Tricept as ParallelRobot<f64, N, R>>::jacobians(&p, &x, &q).expect("regular");
        let jh = <ByHand as ParallelRobot<f64, N, R>>::jacobians(&ph, &x, &q).expect("regular");
        let r = <Tricept as ParallelRobot<f64, N, R>>::rkm(&p, &x, &q);
        let rh = <ByHand as ParallelRobot<f64, N, R>>::rkm(&ph, &x, &q);
        worst = worst
            .max((q - qh).amax())
            .max((j.j - jh.j).amax() / jh.j.amax())
            .max((r - rh).amax());
    }
    println!("solved leg vs leg by hand: worst |q|, |J| (relative), |r| difference {worst:e}");
    assert!(worst < 1e-13, "{worst:e}");
}
