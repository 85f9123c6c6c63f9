//! The closed-form FKM of the translational platforms (`pkm::fkm`, the intersection of three
//! spheres, taken whenever the compiler recognised the spheres) against Newton
//! (`pkm::fkm::fkm_newton`) at 10 000 poses each, for the rotary Delta, the linear Delta and
//! Tsai's 3-UPU (tests/models/three_upu.robot, whose joint is the leg length):
//!
//! - both roots close every loop (`|f|_inf <= 1e-12` m^2);
//! - the closed form from a fixed start gives back the drawn pose within 1e-12 m (the drawn
//!   poses are inside the declared ranges and in the IKM's working mode);
//! - where Newton from a start 10 mm away succeeds, the two agree within 1e-12 m;
//! - every pose Newton refuses from the fixed start is decided by the closed form.
//!
//! `cargo test -p pkm-tests --test closed_form_fkm -- --nocapture` prints the figures.

use nalgebra::{SVector, Vector3};
use pkm::ParallelRobot;
use pkm::fkm::{FkmConfig, fkm, fkm_newton, fkm_roots};
use pkm::robots::{delta, linear_delta};
use pkm_tests::Rng;
use pkm_tests::registry::{delta_pose, linear_delta_pose};

pkm::parallel_robot!(mod three_upu = "models/three_upu.robot");

/// Poses per robot.
const POSES: usize = 10_000;

fn three_upu_pose(rng: &mut Rng) -> Vector3<f64> {
    Vector3::new(
        rng.uniform(-0.15, 0.15),
        rng.uniform(-0.15, 0.15),
        rng.uniform(0.2, 0.8),
    )
}

/// The comparison on `POSES` drawn poses; `fixed` is the fixed Newton start.
fn compare<Rb: ParallelRobot<f64, 3, R>, const R: usize>(
    seed: u64,
    sample: fn(&mut Rng) -> Vector3<f64>,
    fixed: Vector3<f64>,
) {
    let (p, config) = (Rb::nominal(), FkmConfig::<f64>::default());
    let mut rng = Rng::new(seed);
    let (mut done, mut worst_pose, mut worst_newton, mut worst_residual) =
        (0, 0.0f64, 0.0f64, 0.0f64);
    let (mut newton_refused, mut newton_fixed_refused) = (0, 0);
    while done < POSES {
        let x = sample(&mut rng);
        let Ok(q) = Rb::ikm(&p, &x) else { continue };
        let roots = fkm_roots::<Rb, f64, 3, R>(&p, &q)
            .unwrap_or_else(|e| panic!("{}: no roots at {x:?}: {e}", Rb::NAME))
            .unwrap_or_else(|| panic!("{}: no closed form recognised", Rb::NAME));
        for r in roots {
            worst_residual = worst_residual.max(Rb::constraints(&p, &r, &q).amax());
        }
        let closed = fkm::<Rb, f64, 3, R>(&p, &q, &fixed, &config)
            .unwrap_or_else(|e| panic!("{}: closed form refused {x:?}: {e}", Rb::NAME));
        assert_eq!(closed.iterations, 0, "{}: not the closed form", Rb::NAME);
        worst_pose = worst_pose.max((closed.pose - x).amax());
        let near = x + rng.direction(&[true; 3], 0.010);
        match fkm_newton::<Rb, f64, 3, R>(&p, &q, &near, &config) {
            Ok(newton) => worst_newton = worst_newton.max((newton.pose - closed.pose).amax()),
            Err(_) => newton_refused += 1,
        }
        if fkm_newton::<Rb, f64, 3, R>(&p, &q, &fixed, &config).is_err() {
            newton_fixed_refused += 1;
        }
        done += 1;
    }
    println!(
        "{}: {POSES} poses: closed form vs drawn pose worst {worst_pose:.2e} m, vs Newton (10 mm \
         start) worst {worst_newton:.2e} m ({newton_refused} refused by Newton), roots' residual \
         worst {worst_residual:.2e} m^2; Newton from the fixed start {fixed:?} refused \
         {newton_fixed_refused}, all decided by the closed form",
        Rb::NAME
    );
    assert!(worst_residual <= 1e-12, "{}: {worst_residual:e}", Rb::NAME);
    assert!(worst_pose <= 1e-12, "{}: {worst_pose:e}", Rb::NAME);
    assert!(worst_newton <= 1e-12, "{}: {worst_newton:e}", Rb::NAME);
}

#[test]
fn delta_closed_form_against_newton() {
    compare::<delta::Robot, 1>(0xde17a, delta_pose, Vector3::new(0.0, 0.0, 0.3));
}

#[test]
fn linear_delta_closed_form_against_newton() {
    compare::<linear_delta::Robot, 1>(0x11de1, linear_delta_pose, Vector3::new(0.0, 0.0, 0.3));
}

#[test]
fn three_upu_closed_form_against_newton() {
    compare::<three_upu::Robot, 0>(0x3a9a, three_upu_pose, Vector3::new(0.0, 0.0, -0.2));
}

/// The 3-UPU's IKM against an independent one (the leg length |x + rp u_i - b_i|), so the
/// model file is the robot it claims to be.
#[test]
fn three_upu_ikm_is_the_leg_length() {
    let p = three_upu::Robot::nominal();
    let mut rng = Rng::new(7);
    let angles = [90f64, 210.0, 330.0].map(f64::to_radians);
    let hb = [0.0, 0.010, -0.005];
    for _ in 0..1000 {
        let x = three_upu_pose(&mut rng);
        let q = <three_upu::Robot as ParallelRobot<f64, 3, 0>>::ikm(&p, &x).expect("reachable");
        for i in 0..3 {
            let u = Vector3::new(angles[i].cos(), angles[i].sin(), 0.0);
            let b = 0.300 * u + Vector3::new(0.0, 0.0, hb[i]);
            let leg = (x + 0.120 * u - b).norm();
            assert!((q[i] - leg).abs() <= 1e-14, "{} vs {leg}", q[i]);
        }
    }
}

/// Joints no pose has (a short leg inside the sphere of a long one: the spheres do not
/// meet): Unreachable, never a pose.
#[test]
fn joints_without_a_pose_are_unreachable() {
    let p = three_upu::Robot::nominal();
    let q = SVector::<f64, 3>::new(0.2, 1.1, 1.1);
    let start = Vector3::new(0.0, 0.0, 0.5);
    let e = fkm::<three_upu::Robot, f64, 3, 0>(&p, &q, &start, &FkmConfig::default());
    assert!(
        matches!(e, Err(pkm::Error::Unreachable { chain: 2, discriminant }) if discriminant < 0.0),
        "{e:?}"
    );
}

/// The generated working-mode test (`fkm_in_working_mode`, the signs of `df_i/dq_i`) against
/// the IKM: true at `q = IKM(x)`, false once one chain's joint is its other root (found by a
/// sweep of the closure and bisection), where the IKM does not give back `q`.
fn working_mode_against_ikm<Rb: ParallelRobot<f64, 3, R>, const R: usize>(
    seed: u64,
    sample: fn(&mut Rng) -> Vector3<f64>,
    sweep: (f64, f64),
) {
    let p = Rb::nominal();
    let mut rng = Rng::new(seed);
    let (mut done, mut other_roots) = (0, 0);
    while done < 1000 {
        let x = sample(&mut rng);
        let Ok(q) = Rb::ikm(&p, &x) else { continue };
        assert!(
            pkm::fkm::working_mode_test::<Rb, f64, 3, R>(&p, &x, &q) == Some(true),
            "{}: {x:?}",
            Rb::NAME
        );
        for i in 0..3 {
            let f = |v: f64| {
                let mut qi = q;
                qi[i] = v;
                Rb::constraints(&p, &x, &qi)[i]
            };
            let steps = 4000;
            let at = |k: usize| sweep.0 + (sweep.1 - sweep.0) * k as f64 / steps as f64;
            for k in 0..steps {
                let (mut lo, mut hi) = (at(k), at(k + 1));
                if f(lo).signum() == f(hi).signum()
                    || (lo - q[i]).abs() < 1e-3
                    || (hi - q[i]).abs() < 1e-3
                {
                    continue;
                }
                for _ in 0..100 {
                    let mid = 0.5 * (lo + hi);
                    if f(mid).signum() == f(lo).signum() {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
                let mut other = q;
                other[i] = 0.5 * (lo + hi);
                let ikm_agrees = Rb::ikm(&p, &x).is_ok_and(|back| (back - other).amax() <= 1e-6);
                assert!(!ikm_agrees, "{}: a second root the IKM gives", Rb::NAME);
                assert!(
                    pkm::fkm::working_mode_test::<Rb, f64, 3, R>(&p, &x, &other) == Some(false),
                    "{}: {x:?} chain {i}",
                    Rb::NAME
                );
                other_roots += 1;
            }
        }
        done += 1;
    }
    println!(
        "{}: working-mode test: 1000 poses, {other_roots} other roots refused",
        Rb::NAME
    );
    assert!(
        other_roots >= 1000,
        "{}: only {other_roots} other roots found",
        Rb::NAME
    );
}

#[test]
fn working_mode_test_agrees_with_the_ikm() {
    let pi = std::f64::consts::PI;
    working_mode_against_ikm::<delta::Robot, 1>(11, delta_pose, (-pi, pi));
    working_mode_against_ikm::<linear_delta::Robot, 1>(12, linear_delta_pose, (-1.0, 1.0));
    working_mode_against_ikm::<three_upu::Robot, 0>(13, three_upu_pose, (-1.5, 1.5));
}

/// The nozzle on the bed (z = 0, the lower bound of the linear Delta's z range): the root is
/// computed a rounding error away from the bound, on either side, and put on it; the FKM must
/// find the pose there as anywhere else (it refused every such pose before the snap).
#[test]
fn the_nozzle_on_the_bed_is_found() {
    let p = linear_delta::Robot::nominal();
    let cfg = FkmConfig::<f64>::default();
    let mut rng = Rng::new(5);
    for _ in 0..1000 {
        let pose = Vector3::new(rng.uniform(-0.06, 0.06), rng.uniform(-0.06, 0.06), 0.0);
        let q =
            <linear_delta::Robot as ParallelRobot<f64, 3, 1>>::ikm(&p, &pose).expect("on the bed");
        let sol = fkm::<linear_delta::Robot, f64, 3, 1>(&p, &q, &Vector3::new(0.0, 0.0, 0.1), &cfg)
            .unwrap_or_else(|e| panic!("{pose:?}: {e}"));
        assert!(
            (sol.pose - pose).amax() <= 1e-12,
            "{:?} vs {pose:?}",
            sol.pose
        );
        assert!(sol.pose.z >= 0.0);
    }
}

/// The H4 with the gripper encoder's theta (`pkm::fkm::fkm_measured`): theta from the reading,
/// the translation from three of the four chains' spheres. From exact readings, the drawn pose
/// within 1e-12 at 10 000 poses (the registry's Table 2 box), from a fixed far start; against
/// Newton from 10 mm / 5 deg within 1e-12; the fourth chain's closure in the residual.
#[test]
fn h4_with_the_measured_theta() {
    use pkm::robots::h4;
    type H4 = h4::Robot;
    assert_eq!(<H4 as ParallelRobot<f64, 4, 1>>::FKM_MEASURED, &[(3, 0)]);
    assert_eq!(
        <H4 as ParallelRobot<f64, 4, 1>>::FKM_SPHERE_COORDINATES,
        Some([0, 1, 2])
    );
    let (p, cfg) = (H4::nominal(), FkmConfig::<f64>::default());
    let mut rng = Rng::new(0x4e4);
    let fixed = nalgebra::Vector4::new(0.0, 0.0, -0.9, 0.0);
    let (mut worst, mut worst_newton, mut worst_residual) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..POSES {
        let x = pkm_tests::registry::h4_pose(&mut rng);
        let Ok(q) = <H4 as ParallelRobot<f64, 4, 1>>::ikm(&p, &x) else {
            continue;
        };
        let r = <H4 as ParallelRobot<f64, 4, 1>>::rkm(&p, &x, &q);
        // The sign test accepts the IKM's joints without the IKM.
        assert_eq!(
            pkm::fkm::working_mode_test::<H4, f64, 4, 1>(&p, &x, &q),
            Some(true),
            "{x:?}"
        );
        let sol = pkm::fkm::fkm_measured::<H4, f64, 4, 1>(&p, &q, &r, &fixed, &cfg)
            .unwrap_or_else(|e| panic!("{x:?}: {e}"));
        assert_eq!(sol.iterations, 0, "the closed form");
        worst = worst.max((sol.pose - x).amax());
        worst_residual = worst_residual.max(sol.residual);
        let near = x
            + rng.direction(&[true, true, true, false], 0.010)
            + rng.direction(&[false, false, false, true], 5f64.to_radians());
        if let Ok(newton) = fkm_newton::<H4, f64, 4, 1>(&p, &q, &near, &cfg) {
            worst_newton = worst_newton.max((newton.pose - sol.pose).amax());
        }
    }
    println!(
        "h4: measured theta, {POSES} poses: vs drawn pose {worst:.2e}, vs Newton {worst_newton:.2e}, \
         residual (the fourth chain) {worst_residual:.2e} m^2"
    );
    assert!(worst <= 1e-12, "{worst:e}");
    assert!(worst_newton <= 1e-12, "{worst_newton:e}");
    assert!(worst_residual <= 1e-12, "{worst_residual:e}");
    // A wrong reading: the translation from three chains, the fourth's mismatch reported.
    let x = nalgebra::Vector4::new(0.02, -0.03, -0.42, 0.1);
    let q = <H4 as ParallelRobot<f64, 4, 1>>::ikm(&p, &x).expect("reachable");
    let r = <H4 as ParallelRobot<f64, 4, 1>>::rkm(&p, &x, &q) + SVector::<f64, 1>::new(4e-3);
    match pkm::fkm::fkm_measured::<H4, f64, 4, 1>(&p, &q, &r, &fixed, &cfg) {
        Ok(sol) => assert!(sol.residual > 1e-6, "{}", sol.residual),
        Err(e) => assert!(matches!(e, pkm::Error::OtherAssemblyMode { .. }), "{e:?}"),
    }
}

/// The redundant FKM (the Cartesian law's estimator) starts from the measured-theta closed
/// form: with exact readings from a start far away, one Gauss-Newton step (no Newton
/// iteration) gives the pose; a reading 1 rad off, which the closed form cannot take, still
/// starts from the joints and is refused by the chi-square gate.
#[test]
fn the_redundant_fkm_starts_from_the_measured_closed_form() {
    use pkm::fkm::{RedundantFkmConfig, fkm_redundant};
    use pkm::robots::h4;
    type H4 = h4::Robot;
    let p = H4::nominal();
    let gated = RedundantFkmConfig::quantisation::<H4>(1e-4);
    let far = nalgebra::Vector4::new(0.0, 0.0, -0.9, 0.0);
    let mut rng = Rng::new(0x5e4);
    let mut checked = 0;
    for _ in 0..200 {
        let x = pkm_tests::registry::h4_pose(&mut rng);
        let Ok(q) = <H4 as ParallelRobot<f64, 4, 1>>::ikm(&p, &x) else {
            continue;
        };
        let r = <H4 as ParallelRobot<f64, 4, 1>>::rkm(&p, &x, &q);
        let sol = fkm_redundant::<H4, f64, 4, 1>(&p, &q, &r, &far, &gated)
            .unwrap_or_else(|e| panic!("{x:?}: {e}"));
        assert_eq!(sol.iterations, 1, "{x:?}");
        assert!((sol.pose - x).amax() <= 1e-12, "{x:?}");
        let off = r + SVector::<f64, 1>::new(1.0);
        let got = fkm_redundant::<H4, f64, 4, 1>(&p, &q, &off, &far, &gated);
        assert!(
            matches!(got, Err(pkm::Error::Inconsistent { what: "chi2", .. })),
            "{x:?}: {got:?}"
        );
        checked += 1;
    }
    assert!(checked > 150, "{checked}");
}

/// Newton too finds the nozzle on the bed: it converges a rounding error from z = 0 on either
/// side, and a coordinate that close past a bound is put on it before the range check (half
/// of these poses were refused as outside the z range before).
#[test]
fn newton_finds_the_nozzle_on_the_bed() {
    let p = linear_delta::Robot::nominal();
    let cfg = FkmConfig::<f64>::default();
    let mut rng = Rng::new(5);
    for _ in 0..1000 {
        let pose = Vector3::new(rng.uniform(-0.06, 0.06), rng.uniform(-0.06, 0.06), 0.0);
        let q =
            <linear_delta::Robot as ParallelRobot<f64, 3, 1>>::ikm(&p, &pose).expect("on the bed");
        let start = pose + Vector3::new(0.001, 0.001, 0.01);
        let sol = fkm_newton::<linear_delta::Robot, f64, 3, 1>(&p, &q, &start, &cfg)
            .unwrap_or_else(|e| panic!("{pose:?}: {e}"));
        assert!(sol.iterations > 0);
        assert!((sol.pose - pose).amax() <= 1e-12, "{:?}", sol.pose);
        assert!(sol.pose.z >= 0.0);
    }
}
