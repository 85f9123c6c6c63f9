//! Elbow-actuated planar 3-RRR (robots/elbow_3rrr.robot), written directly with the law of
//! cosines as its closure length, against an independent model of the legs written here: base
//! pivot `A_i = Rb (cos beta_i, sin beta_i)`, platform pivot
//! `C_i = (x, y) + Rp (cos(beta_i + 60 deg + phi), sin(...))`, links `l1`, `l2`, the elbow angle
//! `q_i = acos((|A_i C_i|^2 - l1^2 - l2^2) / (2 l1 l2))` (the positive root), and the base
//! encoder's link angle checked by building the elbow from it.
//!
//! Test workspace: the platform centre within 30 mm of the axis, phi within 10 deg
//! (`pkm_tests::registry::elbow_3rrr_pose`). The generic battery (Jacobians, TEJ, f32,
//! robustness, FKM, dynamics) runs it through the registry.

use nalgebra::{Vector2, Vector3};
use pkm::robots::elbow_3rrr;
use pkm::{ParallelRobot, RobotFrame};
use pkm_tests::registry::{ELBOW_3RRR, seed_offset};
use pkm_tests::{Bound, closure_residuals};

type V2 = Vector2<f64>;
type V3 = Vector3<f64>;
type Planar = elbow_3rrr::Robot;
const N: usize = 3;
const R: usize = 1;

const BETA_DEG: [f64; 3] = [90.0, 210.0, 330.0];
const GAMMA_DEG: f64 = 60.0;
const RB: f64 = 0.300;
const RP: f64 = 0.100;
const L1: f64 = 0.180;
const L2: f64 = 0.220;

fn unit(angle: f64) -> V2 {
    V2::new(angle.cos(), angle.sin())
}

/// The pivots of leg `i` at pose `x = (x, y, phi)`.
fn pivots(i: usize, x: &V3) -> (V2, V2) {
    let beta = BETA_DEG[i].to_radians();
    let a = RB * unit(beta);
    let c = V2::new(x[0], x[1]) + RP * unit(beta + GAMMA_DEG.to_radians() + x[2]);
    (a, c)
}

/// The elbow angle of leg `i` by the law of cosines (the positive root).
fn independent_joint(i: usize, x: &V3) -> f64 {
    let (a, c) = pivots(i, x);
    let d2 = (c - a).norm_squared();
    ((d2 - L1 * L1 - L2 * L2) / (2.0 * L1 * L2)).acos()
}

fn nominal() -> elbow_3rrr::Params<f64> {
    elbow_3rrr::Params::nominal()
}

#[test]
fn ikm_matches_the_law_of_cosines_at_1000_poses() {
    let p = nominal();
    let checks = [
        Bound::new("max |q - law of cosines|", "rad", 1e-10),
        Bound::new("max ||A_i C_i| - sqrt(...)|", "m", 1e-12),
    ];
    let poses = ELBOW_3RRR.battery_poses(seed_offset::CLOSURE).take(1000);
    closure_residuals::<Planar, N, R, 2>(
        &p,
        poses,
        checks,
        |x, q| {
            let (mut dq, mut dd) = (0.0f64, 0.0f64);
            for i in 0..3 {
                dq = dq.max((q[i] - independent_joint(i, x)).abs());
                let (a, c) = pivots(i, x);
                let expected = (L1 * L1 + L2 * L2 + 2.0 * L1 * L2 * q[i].cos()).sqrt();
                dd = dd.max(((c - a).norm() - expected).abs());
            }
            [dq, dd]
        },
        1e-14,
    );
}

#[test]
fn the_base_encoder_reads_link_1_whose_elbow_closes_the_leg() {
    let p = nominal();
    let mut worst = 0.0f64;
    for x in ELBOW_3RRR.battery_poses(seed_offset::SENSORS).take(1000) {
        let q = <Planar as ParallelRobot<f64, N, R>>::ikm(&p, &x).expect("reachable");
        let theta = <Planar as ParallelRobot<f64, N, R>>::rkm(&p, &x, &q)[0];
        // The elbow from the reading, then link 2 must reach C_1 at the elbow angle q_1.
        let (a, c) = pivots(0, &x);
        let elbow = a + L1 * unit(theta);
        let link2 = c - elbow;
        let turn = (unit(theta).perp(&link2)).atan2(unit(theta).dot(&link2));
        worst = worst
            .max((link2.norm() - L2).abs())
            .max((turn - q[0]).abs());
    }
    println!("base encoder: worst |link 2 - l2| or |elbow turn - q1| = {worst:e}");
    assert!(worst < 1e-12, "{worst:e}");
}

#[test]
fn the_centre_pose_is_symmetric() {
    let p = nominal();
    let q = <Planar as ParallelRobot<f64, N, R>>::ikm(&p, &V3::zeros()).expect("reachable");
    // |A C|^2 = Rb^2 + Rp^2 - 2 Rb Rp cos 60 deg = 0.07 m^2, so
    // cos q = (0.07 - l1^2 - l2^2) / (2 l1 l2) = -0.0108 / 0.0792.
    for qi in q.iter() {
        assert!((qi - (-0.0108f64 / 0.0792).acos()).abs() < 1e-14, "{q}");
    }
}

#[test]
fn the_platform_frame_turns_about_z_only() {
    assert_eq!(<Planar as RobotFrame<f64, N, R>>::BODY, "platform");
    // In the plane: vx, vy and the turn about z; no vz, wx, wy.
    assert_eq!(
        <Planar as RobotFrame<f64, N, R>>::TWIST_ROWS,
        [true, true, false, false, false, true]
    );
    let p = nominal();
    let r = <Planar as RobotFrame<f64, N, R>>::rotation_matrix(&p, &V3::new(0.01, -0.02, 0.3));
    assert!((r[(0, 0)] - 0.3f64.cos()).abs() < 1e-15 && (r[(1, 0)] - 0.3f64.sin()).abs() < 1e-15);
}
