//! 3-PRS head (robots/three_prs.robot): pose `(z, alpha, beta)`, its parasitic `x, y, psi`
//! declared as dependent coordinates that the compiler solves from the revolute joints'
//! constraints `dot(C_i, t_i) = 0`. Against an independent model written here from the
//! tilt-and-torsion analysis of 3-PRS / 3-RPS heads (Bonev, "Geometric analysis of parallel
//! mechanisms", 2002): such a head has zero torsion, so with its normal
//! `n = Rx(alpha) Ry(beta) e_z` at azimuth `phi` and tilt `theta`, the rotation is
//! `R = Rz(phi) Ry(theta) Rz(-phi)`, `psi` follows from `Rx(alpha) Ry(beta) Rz(psi) = R`, and
//! the centre moves by `x = Rp (1 - cos theta) sin(2 phi) / 2`,
//! `y = Rp (1 - cos theta) cos(2 phi) / 2` (legs at 90, 210, 330 deg); the slides are then
//! `q_i = C_i,z + sqrt(l^2 - (Rb - |C_i,xy|)^2)`.
//!
//! Test workspace: z within 80 mm, both tilts within 20 deg
//! (`pkm_tests::registry::three_prs_pose`). The generic battery (Jacobians, TEJ, f32,
//! robustness, FKM, dynamics, no allocation) runs it through the registry; the parameter
//! Jacobians against dual numbers and finite differences are in tests/tests/param_jacobians.rs.

use nalgebra::{Rotation3, Vector3};
use num_dual::Dual64;
use pkm::robots::three_prs;
use pkm::{Error, ParallelRobot};
use pkm_tests::alloc_counter::{Counting, allocations_in};
use pkm_tests::registry::{THREE_PRS, seed_offset};
use pkm_tests::{Bound, closure_residuals};

#[global_allocator]
static GLOBAL: Counting = Counting;

type V3 = Vector3<f64>;
type Head = three_prs::Robot;
const N: usize = 3;
const R: usize = 1;

const THETA_DEG: [f64; 3] = [90.0, 210.0, 330.0];
const RB: f64 = 0.250;
const RP: f64 = 0.100;
const L: f64 = 0.300;

fn rot(axis: &nalgebra::Unit<V3>, angle: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(axis, angle)
}

/// `(x, y, psi)` and the rotation at pose `(z, alpha, beta)`, by the zero-torsion closed form.
fn parasitic(pose: &V3) -> (V3, Rotation3<f64>) {
    let (alpha, beta) = (pose[1], pose[2]);
    let tilts = rot(&V3::x_axis(), alpha) * rot(&V3::y_axis(), beta);
    let n = tilts * V3::z();
    let (theta, phi) = (n[2].acos(), n[1].atan2(n[0]));
    let r = rot(&V3::z_axis(), phi) * rot(&V3::y_axis(), theta) * rot(&V3::z_axis(), -phi);
    let m = tilts.transpose() * r;
    let psi = m[(1, 0)].atan2(m[(0, 0)]);
    let lift = RP * (1.0 - theta.cos()) / 2.0;
    (
        V3::new(lift * (2.0 * phi).sin(), lift * (2.0 * phi).cos(), psi),
        r,
    )
}

/// Slide `i` at pose `(z, alpha, beta)`.
fn independent_joint(i: usize, pose: &V3) -> f64 {
    let t = THETA_DEG[i].to_radians();
    let u = V3::new(t.cos(), t.sin(), 0.0);
    let (d, r) = parasitic(pose);
    let c = V3::new(d[0], d[1], pose[0]) + r * (RP * u);
    let horizontal = RB - c.xy().norm();
    c[2] + (L * L - horizontal * horizontal).sqrt()
}

fn nominal() -> three_prs::Params<f64> {
    three_prs::Params::nominal()
}

fn dependent(p: &three_prs::Params<f64>, x: &V3) -> Result<[f64; 3], Error> {
    three_prs::dependent_coordinates(p, &three_prs::Pose::from_vector(x))
}

#[test]
fn ikm_matches_the_zero_torsion_closed_form_at_1000_poses() {
    let p = nominal();
    let checks = [
        Bound::new("max |q - independent|", "m", 1e-10),
        Bound::new("max |(x, y, psi) - closed form|", "m or rad", 1e-12),
    ];
    let poses = THREE_PRS.battery_poses(seed_offset::CLOSURE).take(1000);
    closure_residuals::<Head, N, R, 2>(
        &p,
        poses,
        checks,
        |x, q| {
            let dq = (0..3)
                .map(|i| (q[i] - independent_joint(i, x)).abs())
                .fold(0.0, f64::max);
            let got = dependent(&p, x).expect("dependent coordinates");
            let (want, _) = parasitic(x);
            let dd = (0..3).map(|k| (got[k] - want[k]).abs()).fold(0.0, f64::max);
            [dq, dd]
        },
        1e-14,
    );
}

#[test]
fn the_dependent_coordinates_derivatives_are_the_closed_forms() {
    // Dual numbers through the generated Newton solve give d(x, y, psi)/d(pose) by implicit
    // differentiation; against central differences of the closed form.
    let p = <Head as ParallelRobot<Dual64, N, R>>::nominal();
    let mut worst = 0.0f64;
    for x in THREE_PRS.battery_poses(seed_offset::SENSORS).take(200) {
        for j in 0..3 {
            let xd = x.map(Dual64::from_re);
            let mut xd = xd;
            xd[j] = Dual64::new(x[j], 1.0);
            let got = three_prs::dependent_coordinates(&p, &three_prs::Pose::from_vector(&xd))
                .expect("dependent coordinates");
            let h = 1e-6;
            let (mut plus, mut minus) = (x, x);
            plus[j] += h;
            minus[j] -= h;
            let want = (parasitic(&plus).0 - parasitic(&minus).0) / (2.0 * h);
            for k in 0..3 {
                worst = worst.max((got[k].eps - want[k]).abs());
            }
        }
    }
    println!(
        "d(x, y, psi)/d(z, alpha, beta): worst |dual - closed form's differences| = {worst:e}"
    );
    assert!(worst < 1e-8, "{worst:e}");
}

#[test]
fn the_knee_encoder_reads_leg_1s_link_angle() {
    let p = nominal();
    let mut worst = 0.0f64;
    for x in THREE_PRS.battery_poses(seed_offset::SENSORS).take(1000) {
        let q = <Head as ParallelRobot<f64, N, R>>::ikm(&p, &x).expect("reachable");
        let reading = <Head as ParallelRobot<f64, N, R>>::rkm(&p, &x, &q)[0];
        let (d, r) = parasitic(&x);
        let u = V3::y();
        let c = V3::new(d[0], d[1], x[0]) + r * (RP * u);
        let a = RB * u + q[0] * V3::z();
        let link = a - c;
        worst = worst.max((reading - link.dot(&u).atan2(link[2])).abs());
    }
    println!("knee encoder: worst |reading - link angle| = {worst:e} rad");
    assert!(worst < 1e-12, "{worst:e}");
}

#[test]
fn names_and_typed_errors() {
    assert_eq!(
        <Head as ParallelRobot<f64, N, R>>::DEPENDENT_NAMES,
        ["x", "y", "psi"]
    );
    assert_eq!(three_prs::DEPENDENT_NAMES, ["x", "y", "psi"]);
    let p = nominal();
    let x = V3::new(0.01, 0.1, -0.05);
    let mut out = [0.0; 3];
    <Head as ParallelRobot<f64, N, R>>::dependent_coordinates_into(&p, &x, &mut out)
        .expect("in the workspace");
    assert_eq!(out, dependent(&p, &x).expect("same"));
    let allocations = allocations_in(|| {
        let d = dependent(&p, &x);
        assert!(d.is_ok());
    });
    assert_eq!(allocations, 0, "dependent_coordinates allocated");
    let mut short = [0.0; 2];
    assert!(matches!(
        <Head as ParallelRobot<f64, N, R>>::dependent_coordinates_into(&p, &x, &mut short),
        Err(Error::Length {
            expected: 3,
            found: 2,
            ..
        })
    ));
    assert!(matches!(
        dependent(&p, &V3::new(0.0, f64::NAN, 0.0)),
        Err(Error::NonFinite { .. })
    ));
}

#[test]
fn the_inverse_jacobian_is_the_ikms_derivative_by_dual_numbers() {
    // Dual numbers through the IKM's solve of the implicit unknowns, then its chains, against
    // J^-1 from the implicitly differentiated constraint Jacobians.
    let poses = THREE_PRS
        .battery_poses(seed_offset::INVERSE_JACOBIAN)
        .take(500);
    let worst = pkm_tests::ikm_dual_derivative_vs_inverse_jacobian::<Head, N, R>(poses);
    println!("max |dq/dx (dual) - J^-1| / max |J^-1| = {worst:e}");
    assert!(worst < 1e-12, "{worst:e}");
}
