//! The fused redundant-sensor step (`ParallelRobot::control_step`, `ParallelRobot::tej_error`,
//! generated per robot) against the separate calls it replaces, on every robot of the test
//! registry (`pkm_tests::for_every_robot!`):
//!
//! - `control_step` = `ikm_kinematics`, `rkm`, `Tej::apply` and `tej_error` =
//!   `tej(..)?.apply(..)` to 1e-12 (relative, absolute below 1) at 10 000 poses of the test
//!   workspace, with motor and reading errors;
//! - near-singular configurations: each parameter slot scaled towards 0 at a few poses until
//!   the separate calls refuse (`Singular`), the crossing bisected, and the configurations just
//!   before (accepted) and just after it (refused): the same `Ok` / `Err` (the same error, with
//!   the same condition figure) and the same values;
//! - the controller: `RedundantPd` against the same controller with the separate calls' law,
//!   over those poses and with faulty readings: the same commands (to 1e-12) and statuses.
//!
//! `cargo test -p pkm-tests --test control_step -- --nocapture` prints the figures.

use nalgebra::SVector;
use pkm::control::{Law, LawInput, Mode};
use pkm::{ParallelRobot, PidController, PidGains};
use pkm_tests::Rng;

/// Poses per robot for the agreement test.
const POSES: usize = 10_000;
/// Agreement bound: relative, absolute below 1.
const TOLERANCE: f64 = 1e-12;

/// `max |a - b| / max(1, |b|)` over the entries.
fn diff<const K: usize>(a: &SVector<f64, K>, b: &SVector<f64, K>) -> f64 {
    a.iter()
        .zip(b.iter())
        .map(|(x, y)| (x - y).abs() / y.abs().max(1.0))
        .fold(0.0, f64::max)
}

/// The separate calls that `control_step` fuses.
fn separate_step<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    p: &Rb::Params,
    x: &SVector<f64, N>,
    q_meas: &SVector<f64, N>,
    r_meas: &SVector<f64, R>,
) -> pkm::Result<(SVector<f64, N>, SVector<f64, R>, SVector<f64, N>)> {
    let (q, _, tej) = Rb::ikm_kinematics(p, x)?;
    let r = Rb::rkm(p, x, &q);
    let ratio = SVector::<f64, R>::from_fn(|k, _| Rb::SENSORS[k].ratio);
    let e = tej.apply(&(q - q_meas), &(r - r_meas).component_div(&ratio));
    Ok((q, r, e))
}

/// Motor and reading errors of a step: a few mrad / mm, and a few reading increments.
fn errors<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    rng: &mut Rng,
) -> (SVector<f64, N>, SVector<f64, R>) {
    let eq = SVector::<f64, N>::from_fn(|_, _| rng.uniform(-3e-3, 3e-3));
    let er = SVector::<f64, R>::from_fn(|k, _| {
        let s = Rb::SENSORS[k];
        rng.uniform(-5.0, 5.0) * s.resolution / s.ratio
    });
    (eq, er)
}

/// Both calls at `x`: the same `Ok` / `Err`, and the same values to [`TOLERANCE`]. Returns the
/// worst difference (0 for two equal errors) and whether the step was accepted.
fn compare<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    p: &Rb::Params,
    x: &SVector<f64, N>,
    rng: &mut Rng,
) -> (f64, bool) {
    let (eq, er) = errors::<Rb, N, R>(rng);
    let q0 = Rb::ikm(p, x).unwrap_or_else(|_| SVector::zeros());
    let r0 = Rb::rkm(p, x, &q0);
    let ratio = SVector::<f64, R>::from_fn(|k, _| Rb::SENSORS[k].ratio);
    let (q_meas, r_meas) = (q0 - eq, r0 - er.component_mul(&ratio));
    let fused = Rb::control_step(p, x, &q_meas, &r_meas);
    let separate = separate_step::<Rb, N, R>(p, x, &q_meas, &r_meas);
    let mut worst = 0.0f64;
    match (&fused, &separate) {
        (Ok(f), Ok((q, r, e))) => {
            worst = worst
                .max(diff(&f.q, q))
                .max(diff(&f.r, r))
                .max(diff(&f.e, e));
            assert!(
                f.e.iter().all(|v| v.is_finite()),
                "{}: NaN at {x:?}",
                Rb::NAME
            );
        }
        (Err(a), Err(b)) => assert_eq!(a, b, "{}: different errors at {x:?}", Rb::NAME),
        _ => panic!(
            "{}: fused {fused:?} but separate {separate:?} at {x:?}",
            Rb::NAME
        ),
    }
    let tej_fused = Rb::tej_error(p, x, &q0, &eq, &er);
    let tej_separate = Rb::tej(p, x, &q0).map(|t| t.apply(&eq, &er));
    match (&tej_fused, &tej_separate) {
        (Ok(a), Ok(b)) => worst = worst.max(diff(a, b)),
        (Err(a), Err(b)) => assert_eq!(a, b, "{}: different tej errors at {x:?}", Rb::NAME),
        _ => panic!(
            "{}: tej_error {tej_fused:?} but tej {tej_separate:?} at {x:?}",
            Rb::NAME
        ),
    }
    (worst, separate.is_ok())
}

/// Configurations on both sides of the singularity threshold: for each parameter slot, at
/// each of `poses`, the slot is scaled by `λ = 10^-k` (`k = 0..16`, then 0) until the separate
/// calls refuse (`Singular`) where the IKM still solves; the crossing is bisected in `λ` and
/// the parameters just before and just after it (`λ +- k 1e-9 λ`, `k = 0..3`) are returned
/// with the pose. Slots whose scaling makes the pose unreachable first give nothing.
fn near_singular<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    poses: impl Iterator<Item = SVector<f64, N>>,
) -> Vec<(Rb::Params, SVector<f64, N>)> {
    let nominal = Rb::nominal();
    let scaled = |s: usize, v: f64, l: f64| {
        let mut p = nominal.clone();
        Rb::set_param(&mut p, s, v * l);
        p
    };
    // Some(true): refused as singular; Some(false): accepted; None: unreachable or other.
    let singular = |p: &Rb::Params, x: &SVector<f64, N>| match Rb::ikm(p, x) {
        Ok(q) => match Rb::jacobians(p, x, &q) {
            Ok(_) => Some(false),
            Err(pkm::Error::Singular { .. }) => Some(true),
            Err(_) => None,
        },
        Err(_) => None,
    };
    let mut out = Vec::new();
    for x in poses {
        for s in 0..Rb::PARAM_NAMES.len() {
            let Some(v) = Rb::param(&nominal, s) else {
                continue;
            };
            let mut lambdas: Vec<f64> = (0..17).map(|k| 10f64.powi(-k)).collect();
            lambdas.push(0.0);
            let mut last_ok = None;
            for &l in &lambdas {
                match singular(&scaled(s, v, l), &x) {
                    Some(false) => last_ok = Some(l),
                    Some(true) => {
                        let Some(mut lo) = last_ok else { break };
                        let mut hi = l;
                        // lo accepted, hi refused.
                        for _ in 0..80 {
                            let mid = 0.5 * (lo + hi);
                            if singular(&scaled(s, v, mid), &x) == Some(true) {
                                hi = mid;
                            } else {
                                lo = mid;
                            }
                        }
                        for k in 0..3 {
                            let d = k as f64 * 1e-9;
                            out.push((scaled(s, v, lo * (1.0 + d)), x));
                            out.push((scaled(s, v, hi * (1.0 - d)), x));
                        }
                        break;
                    }
                    None => break,
                }
            }
        }
    }
    out
}

/// The redundant-sensor law written with the separate calls (`tej(..)?.apply(..)`), as it was
/// before the fused `tej_error`.
#[derive(Clone, Copy, Debug, Default)]
struct SeparateLaw;

impl<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize> Law<Rb, f64, N, R>
    for SeparateLaw
{
    const MODE: Mode = Mode::Redundant;
    const READS_SENSORS: bool = true;
    type Memory = ();

    fn error(
        &self,
        params: &Rb::Params,
        _memory: &(),
        input: &LawInput<'_, f64, N, R>,
    ) -> pkm::Result<(SVector<f64, N>, ())> {
        let readings = input.readings()?;
        let tej = Rb::tej(params, input.x_d, input.q_d)?;
        let eq = input.q_d - input.q;
        let er = (readings.r_d - readings.r).component_div(readings.ratio);
        Ok((tej.apply(&eq, &er), ()))
    }
}

/// `RedundantPd` and the separate-calls controller stepped side by side over `poses`, every
/// fifth step with a reading far off (a monitor fault): the same commands and statuses.
/// Returns the worst torque difference and the number of fallback steps.
fn controllers_agree<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    p: &Rb::Params,
    poses: &[SVector<f64, N>],
    rng: &mut Rng,
) -> (f64, usize) {
    let gains = PidGains::uniform(50.0, 5.0, 1.0);
    let mut fused = pkm::RedundantPd::<Rb, f64, N, R>::new(p.clone(), gains);
    let mut separate = PidController::<Rb, f64, N, R, SeparateLaw>::new(p.clone(), gains);
    let (mut worst, mut fallbacks) = (0.0f64, 0);
    for (k, x) in poses.iter().enumerate() {
        let (eq, er) = errors::<Rb, N, R>(rng);
        let q0 = Rb::ikm(p, x).unwrap_or_else(|_| SVector::zeros());
        let mut r = Rb::rkm(p, x, &q0) - er;
        if k % 5 == 4 {
            r.iter_mut().for_each(|v| *v += 1.0);
        }
        let (q, v) = (q0 - eq, SVector::<f64, N>::zeros());
        let a = fused.step(x, &v, &q, Some(&r), 1e-3);
        let b = separate.step(x, &v, &q, Some(&r), 1e-3);
        match (&a, &b) {
            (Ok(a), Ok(b)) => {
                assert_eq!(a.status, b.status, "{}: status at {x:?}", Rb::NAME);
                assert!(a.torque.iter().all(|v| v.is_finite()));
                worst = worst.max(diff(&a.torque, &b.torque));
                fallbacks += usize::from(a.status.is_fallback());
            }
            (Err(a), Err(b)) => assert_eq!(a, b, "{}: controller errors at {x:?}", Rb::NAME),
            _ => panic!("{}: fused {a:?} but separate {b:?} at {x:?}", Rb::NAME),
        }
    }
    (worst, fallbacks)
}

macro_rules! control_step_tests {
    ($name:ident, $module:path, $n:literal, $r:literal, $entry:expr) => {
        mod $name {
            use super::*;
            use $module as robot;
            type Rb = robot::Robot;
            const ENTRY: pkm_tests::registry::Entry<$n> = $entry;

            #[test]
            fn fused_step_agrees_with_the_separate_calls() {
                let p = robot::Params::<f64>::nominal();
                let mut rng = Rng::new(ENTRY.battery_seed + 70);
                let (mut worst, mut accepted) = (0.0f64, 0);
                for x in pkm_tests::draw(ENTRY.battery_seed + 71, POSES, ENTRY.sample) {
                    let (d, ok) = compare::<Rb, $n, $r>(&p, &x, &mut rng);
                    worst = worst.max(d);
                    accepted += usize::from(ok);
                }
                println!("{}: fused step vs separate calls at {POSES} poses ({accepted} accepted): worst {worst:.2e}", Rb::NAME);
                assert!(accepted > POSES / 2);
                assert!(worst <= TOLERANCE, "{}: {worst:e}", Rb::NAME);
            }

            #[test]
            fn fused_step_agrees_near_singular_poses_and_in_the_controller() {
                let mut rng = Rng::new(ENTRY.battery_seed + 72);
                let starts = pkm_tests::draw(ENTRY.battery_seed + 73, 4, ENTRY.sample);
                let cases = near_singular::<Rb, $n, $r>(starts);
                let (mut worst, mut accepted) = (0.0f64, 0);
                for (p, x) in &cases {
                    let (d, ok) = compare::<Rb, $n, $r>(p, x, &mut rng);
                    worst = worst.max(d);
                    accepted += usize::from(ok);
                }
                let (mut torque, mut fallbacks) = (0.0f64, 0);
                for (p, x) in &cases {
                    let (t, f) = controllers_agree::<Rb, $n, $r>(p, &[*x; 5], &mut rng);
                    torque = torque.max(t);
                    fallbacks += f;
                }
                println!(
                    "{}: {} near-singular configurations ({accepted} accepted): worst {worst:.2e}; controller: worst torque {torque:.2e}, {fallbacks} fallback steps",
                    Rb::NAME,
                    cases.len()
                );
                // The search finds no crossing for the deltas (every scaled slot makes the
                // poses unreachable first); linalg's and step.rs's own tests cover the guard.
                if !cases.is_empty() {
                    assert!(accepted > 0 && accepted < cases.len(), "{}: no crossing", Rb::NAME);
                }
                assert!(worst <= TOLERANCE, "{}: {worst:e}", Rb::NAME);
                assert!(torque <= TOLERANCE, "{}: torque {torque:e}", Rb::NAME);
            }
        }
    };
}

pkm_tests::for_every_robot!(control_step_tests);
