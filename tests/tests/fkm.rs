//! Forward kinematics (`pkm::fkm`) on every robot of `pkm::robots`.
//!
//! - Round trip `FKM(IKM(x)) = x` within 1e-9 m / 1e-9 rad at 2000 random poses per robot of
//!   the test registry (`pkm_tests::for_every_robot!`), Newton started 10 mm (translations)
//!   and 5 deg (rotations) away in a random direction, at most 10 iterations; iteration counts
//!   (median, max) printed.
//! - Redundant FKM on H4 with noisy motors: its theta estimate beats the plain FKM's (rms).
//! - Exact readings: the redundant FKM gives back the exact pose on every robot.
//! - Typed errors: NaN, iteration limit, singular Jacobian, other assembly mode.
//!
//! Workspaces: those of the registry (tests/src/registry.rs); H4 and h4_rich, the paper's
//! Table 2 box (x, y in [-0.1, 0.1] m, z in [-0.45, -0.35] m, theta in [-30, 30] deg).
//! `cargo test -p pkm-tests --test fkm -- --nocapture` prints the figures.

use nalgebra::{SVector, Vector4};
use pkm::fkm::{FkmConfig, RedundantFkmConfig, fkm, fkm_redundant};
use pkm::robots::h4;
use pkm::{Error, ParallelRobot};
use pkm_tests::Rng;

type H4 = h4::Robot;

/// Round trip on `count` poses drawn by `sample` (unreachable draws are redrawn): the FKM
/// from a start `10 mm` / `5 deg` away (random directions in the translation and rotation
/// coordinates, `Rb::POSE_IS_ANGLE`) must give back `x` within `1e-9` (m or rad).
/// Returns (median, max) iterations.
fn roundtrip<Rb, const N: usize, const R: usize>(
    seed: u64,
    count: usize,
    mut sample: impl FnMut(&mut Rng) -> SVector<f64, N>,
) -> (usize, usize)
where
    Rb: ParallelRobot<f64, N, R>,
{
    let angular = Rb::POSE_IS_ANGLE;
    let p = Rb::nominal();
    let mut rng = Rng::new(seed);
    let linear = angular.map(|a| !a);
    let config = FkmConfig::default();
    let mut iterations = Vec::with_capacity(count);
    let (mut worst_lin, mut worst_ang) = (0.0f64, 0.0f64);
    let mut redraws = 0;
    while iterations.len() < count {
        let x = sample(&mut rng);
        let Ok(q) = Rb::ikm(&p, &x) else {
            redraws += 1;
            assert!(redraws < count, "{}: too many unreachable draws", Rb::NAME);
            continue;
        };
        let start = x + rng.direction(&linear, 0.010) + rng.direction(&angular, 5f64.to_radians());
        let sol = fkm::<Rb, f64, N, R>(&p, &q, &start, &config)
            .unwrap_or_else(|e| panic!("{}: FKM failed at {x:?}: {e}", Rb::NAME));
        for i in 0..N {
            let err = (sol.pose[i] - x[i]).abs();
            if angular[i] {
                worst_ang = worst_ang.max(err);
            } else {
                worst_lin = worst_lin.max(err);
            }
        }
        assert!(
            (sol.pose - x).amax() <= 1e-9,
            "{}: FKM error {:e} at {x:?}",
            Rb::NAME,
            (sol.pose - x).amax()
        );
        assert!(sol.residual <= config.residual_tolerance);
        iterations.push(sol.iterations);
    }
    iterations.sort_unstable();
    let median = iterations[count / 2];
    let max = iterations[count - 1];
    println!(
        "{}: {count} poses ({redraws} unreachable draws redrawn), start 10 mm / 5 deg away: \
         iterations median {median}, max {max}; worst error {worst_lin:.2e} m, {worst_ang:.2e} rad",
        Rb::NAME
    );
    (median, max)
}

/// With exact readings (no noise) the redundant FKM returns the exact pose, on every robot.
fn redundant_exact<Rb, const N: usize, const R: usize>(
    seed: u64,
    mut sample: impl FnMut(&mut Rng) -> SVector<f64, N>,
) where
    Rb: ParallelRobot<f64, N, R>,
{
    let angular = Rb::POSE_IS_ANGLE;
    let p = Rb::nominal();
    let mut rng = Rng::new(seed);
    let config = RedundantFkmConfig::<f64, N, R>::quantisation::<Rb>(1e-4);
    let linear = angular.map(|a| !a);
    let mut worst = 0.0f64;
    let mut done = 0;
    while done < 200 {
        let x = sample(&mut rng);
        let Ok(q) = Rb::ikm(&p, &x) else { continue };
        let r = Rb::rkm(&p, &x, &q);
        let start = x + rng.direction(&linear, 0.010) + rng.direction(&angular, 5f64.to_radians());
        let sol = fkm_redundant::<Rb, f64, N, R>(&p, &q, &r, &start, &config)
            .unwrap_or_else(|e| panic!("{}: redundant FKM failed at {x:?}: {e}", Rb::NAME));
        worst = worst.max((sol.pose - x).amax());
        done += 1;
    }
    println!(
        "{}: redundant FKM, exact readings, 200 poses: worst error {worst:.2e}",
        Rb::NAME
    );
    assert!(worst <= 1e-9, "{}: {worst:e}", Rb::NAME);
}

/// The round trip and the exact-readings redundant FKM, once per robot of the registry.
macro_rules! fkm_tests {
    ($name:ident, $module:path, $n:literal, $r:literal, $entry:expr) => {
        mod $name {
            use pkm_tests::registry::Entry;
            use $module as robot;

            const ENTRY: Entry<$n> = $entry;

            #[test]
            fn fkm_roundtrip_2000_poses() {
                let (median, max) =
                    super::roundtrip::<robot::Robot, $n, $r>(ENTRY.fkm_seed, 2000, ENTRY.sample);
                assert!(max <= 10, "Newton should converge quadratically: max {max}");
                assert!(median <= max);
            }

            #[test]
            fn redundant_fkm_exact_readings_give_exact_pose() {
                super::redundant_exact::<robot::Robot, $n, $r>(
                    ENTRY.redundant_fkm_seed,
                    ENTRY.redundant_fkm_sample,
                );
            }
        }
    };
}

/// One module per robot of the registry (beside `h4`, the model module imported above).
mod every_robot {
    use super::*;

    pkm_tests::for_every_robot!(fkm_tests);
}

/// H4, 1000 poses of the Table 2 box. Noise: each motor encoder reads q + N(0, (1e-4 rad)^2);
/// the gripper encoder reads 4 theta quantised to its resolution (2 pi / 14400 rad, i.e.
/// 1.09e-4 rad of nacelle angle per count, sigma 3.15e-5 rad). The redundant FKM (motor sigma
/// 1e-4 rad, quantisation sigma for the gripper) must estimate theta better than the plain
/// FKM from the motors alone: rms error at most half of the plain one.
#[test]
fn redundant_fkm_beats_plain_fkm_on_theta_with_noise() {
    let p = h4::Params::<f64>::nominal();
    let mut rng = Rng::new(0x5e5);
    let sigma_q = 1e-4;
    let res = h4::SENSORS[0].resolution;
    let config = RedundantFkmConfig::<f64, 4, 1>::quantisation::<H4>(sigma_q);
    let plain_config = FkmConfig::default();
    let n = 1000;
    let (mut se_plain, mut se_red, mut sxyz_plain, mut sxyz_red) = (0.0, 0.0, 0.0, 0.0);
    let (mut it_max, mut better) = (0, 0);
    for _ in 0..n {
        let x = pkm_tests::registry::h4_pose(&mut rng);
        let q_true = <H4 as ParallelRobot<f64, 4, 1>>::ikm(&p, &x).expect("reachable");
        let r_true = <H4 as ParallelRobot<f64, 4, 1>>::rkm(&p, &x, &q_true);
        let q = q_true + Vector4::from_fn(|_, _| sigma_q * rng.normal());
        let r = r_true.map(|v| (v / res).round() * res);
        let start = x + Vector4::new(0.01, -0.01, 0.01, 0.05);
        let plain = fkm::<H4, f64, 4, 1>(&p, &q, &start, &plain_config).expect("plain FKM");
        let red = fkm_redundant::<H4, f64, 4, 1>(&p, &q, &r, &start, &config).expect("redundant");
        let (ep, er) = (plain.pose[3] - x[3], red.pose[3] - x[3]);
        se_plain += ep * ep;
        se_red += er * er;
        sxyz_plain += (plain.pose - x).fixed_rows::<3>(0).norm_squared();
        sxyz_red += (red.pose - x).fixed_rows::<3>(0).norm_squared();
        it_max = it_max.max(red.iterations);
        better += usize::from(er.abs() < ep.abs());
    }
    let nf = n as f64;
    let (rms_plain, rms_red) = ((se_plain / nf).sqrt(), (se_red / nf).sqrt());
    let (xyz_plain, xyz_red) = ((sxyz_plain / nf).sqrt(), (sxyz_red / nf).sqrt());
    println!(
        "H4 noisy FKM, {n} poses (motor noise 1e-4 rad, gripper reading quantised at {res:.3e} rad, \
         {:.3e} rad of theta): theta rms plain {rms_plain:.3e} rad, redundant {rms_red:.3e} rad (ratio {:.3}), \
         redundant closer at {better}/{n} poses; xyz rms plain {xyz_plain:.3e} m, redundant \
         {xyz_red:.3e} m; max iterations (Newton + Gauss-Newton) {it_max}",
        res / h4::SENSORS[0].ratio,
        rms_red / rms_plain
    );
    assert!(rms_red < 0.5 * rms_plain, "{rms_red:e} vs {rms_plain:e}");
    assert!(
        xyz_red <= xyz_plain * 1.05,
        "xyz got worse: {xyz_red:e} vs {xyz_plain:e}"
    );
}

#[test]
fn fkm_typed_errors() {
    let p = h4::Params::<f64>::nominal();
    let x = Vector4::new(0.05, 0.02, -0.4, 0.3);
    let q = <H4 as ParallelRobot<f64, 4, 1>>::ikm(&p, &x).unwrap();
    let cfg = FkmConfig::default();
    let fk = |p: &h4::Params<f64>, q: &Vector4<f64>, s: &Vector4<f64>, c: &FkmConfig<f64>| {
        fkm::<H4, f64, 4, 1>(p, q, s, c)
    };
    // Non-finite inputs.
    let mut bad = q;
    bad[2] = f64::NAN;
    assert_eq!(
        fk(&p, &bad, &x, &cfg),
        Err(Error::NonFinite { what: "joints" })
    );
    let mut bad = x;
    bad[0] = f64::INFINITY;
    assert_eq!(
        fk(&p, &q, &bad, &cfg),
        Err(Error::NonFinite { what: "pose" })
    );
    let mut bad_p = p;
    bad_p.h = f64::NAN;
    assert!(matches!(
        fk(&bad_p, &q, &x, &cfg),
        Err(Error::NonFinite { .. })
    ));
    // Iteration limit: one step from 10 mm away is not enough.
    let one = FkmConfig {
        max_iterations: 1,
        ..cfg
    };
    let far = x + Vector4::new(0.01, 0.0, 0.0, 0.0);
    match fk(&p, &q, &far, &one) {
        Err(Error::NotConverged {
            iterations,
            residual,
        }) => assert!(iterations == 1 && residual > 0.0 && residual.is_finite()),
        other => panic!("expected NotConverged, got {other:?}"),
    }
    // A zero nacelle half-length removes theta from the closure: J_x is singular.
    let mut flat = p;
    flat.h = 0.0;
    let qf = <H4 as ParallelRobot<f64, 4, 1>>::ikm(&flat, &x).unwrap();
    assert!(matches!(
        fk(&flat, &qf, &x, &cfg),
        Err(Error::Singular { .. })
    ));
    // Redundant FKM: NaN reading and bad sigma.
    let rc = RedundantFkmConfig::<f64, 4, 1>::quantisation::<H4>(1e-4);
    let nan_r = SVector::<f64, 1>::new(f64::NAN);
    assert_eq!(
        fkm_redundant::<H4, f64, 4, 1>(&p, &q, &nan_r, &x, &rc),
        Err(Error::NonFinite { what: "readings" })
    );
    let r = <H4 as ParallelRobot<f64, 4, 1>>::rkm(&p, &x, &q);
    let zero = RedundantFkmConfig {
        motor_sigma: Vector4::zeros(),
        ..rc
    };
    assert_eq!(
        fkm_redundant::<H4, f64, 4, 1>(&p, &q, &r, &x, &zero),
        Err(Error::NonFinite { what: "sigma" })
    );
}

/// A start near the mirror assembly mode (nacelle above the arms) converges to a pose that
/// closes the loops but is not in the IKM's working mode: refused, not returned.
/// A reading far outside the model's range with a huge sigma overflows the weighted residual:
/// a typed error, never `Ok` with an infinite or NaN residual (the adversarial reproducer:
/// h4 nominal, x = (0.05, -0.05, -0.4, 0.2), q = IKM(x), r = [1e300], sigma 1e150 or 1e300).
#[test]
fn redundant_fkm_never_returns_a_non_finite_residual() {
    let p = h4::Params::<f64>::nominal();
    let x = Vector4::new(0.05, -0.05, -0.4, 0.2);
    let q = <H4 as ParallelRobot<f64, 4, 1>>::ikm(&p, &x).unwrap();
    for sigma in [1e150, 1e300] {
        let mut cfg = RedundantFkmConfig::quantisation::<H4>(1e-4);
        cfg.sensor_sigma = SVector::<f64, 1>::repeat(sigma);
        let got = fkm_redundant::<H4, f64, 4, 1>(&p, &q, &SVector::repeat(1e300), &x, &cfg);
        match got {
            Ok(s) => assert!(
                s.residual.is_finite() && s.pose.iter().all(|v| v.is_finite()),
                "sigma {sigma:e}: Ok with {s:?}"
            ),
            Err(e) => println!("sigma {sigma:e}: {e}"),
        }
    }
}

#[test]
fn fkm_refuses_other_assembly_mode() {
    let p = h4::Params::<f64>::nominal();
    let x = Vector4::new(0.0, 0.0, -0.4, 0.0);
    let q = <H4 as ParallelRobot<f64, 4, 1>>::ikm(&p, &x).unwrap();
    let mut refused = 0;
    let mut wrong = 0;
    for z in [0.2, 0.3, 0.4, 0.5] {
        let start = Vector4::new(0.0, 0.0, z, 0.0);
        match fkm::<H4, f64, 4, 1>(&p, &q, &start, &FkmConfig::default()) {
            Ok(sol) => {
                // Any accepted pose must be the true one.
                if (sol.pose - x).amax() > 1e-9 {
                    wrong += 1;
                }
            }
            Err(
                Error::NotConverged { .. }
                | Error::OtherAssemblyMode { .. }
                | Error::Singular { .. },
            ) => refused += 1,
            Err(e) => panic!("unexpected {e}"),
        }
    }
    println!("starts above the base: {refused} refused, {wrong} wrong poses accepted");
    assert_eq!(wrong, 0);
}

/// The f32 instantiation converges too (looser tolerances of `FkmConfig::default`).
#[test]
fn fkm_f32() {
    let p = h4::Params::<f32>::nominal();
    let x = nalgebra::Vector4::<f32>::new(0.05, -0.05, -0.4, 0.2);
    let q = <H4 as ParallelRobot<f32, 4, 1>>::ikm(&p, &x).unwrap();
    let start = nalgebra::Vector4::<f32>::new(0.0, 0.0, -0.4, 0.0);
    let sol = fkm::<H4, f32, 4, 1>(&p, &q, &start, &FkmConfig::default()).unwrap();
    assert!((sol.pose - x).amax() < 1e-4, "{:?}", sol.pose - x);
}
