//! An `Ok` never carries NaN, infinity or a false solution (issue 16, items 4, 6 and 8).
//!
//! - Item 4: the fused `ikm_with_constraint_jacobians` on a Delta scaled towards the float
//!   limits (all lengths of the nominal geometry and the pose times `s`): `Ok` only with finite
//!   Jacobians and the IKM's own joints (the joint angles do not depend on the scale).
//! - Item 8: at scales where the closure's terms underflow, an unreachable pose is an error,
//!   never `Ok(q = 0)`; a reachable one is an error or the right joints.
//! - Item 6: `fkm_redundant` refuses an estimate the readings do not support: outside the
//!   workspace (linear delta, default configuration), or far outside the chi-square gate (a
//!   1 rad error on the Delta's elbow or H4's gripper encoder); `CartesianPd` then falls back
//!   to joint control. With readings that follow the configured noise the gate stays quiet
//!   (2000 poses per robot of the registry).
//!
//! `cargo test -p pkm-tests --test ok_means_valid -- --nocapture` prints the figures.

use nalgebra::{RealField, SVector, Vector1, Vector3, Vector4};
use pkm::control::{CartesianPd, Fault, JointPd, Mode, PidGains};
use pkm::fkm::{DEFAULT_GATE_TAIL, RedundantFkmConfig, fkm_redundant};
use pkm::robots::{delta, h4, linear_delta};
use pkm::{Error, ParallelRobot};
use pkm_tests::Rng;

type Delta = delta::Robot;
type Printer = linear_delta::Robot;
type H4 = h4::Robot;

/// The nominal parameters of `Rb` with every length times `s` (the angles, named `angle[..]`,
/// are kept), so that the pose times `s` has the same joint angles.
fn scaled<Rb, T, const N: usize, const R: usize>(s: T) -> Rb::Params
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    let mut p = Rb::nominal();
    for (slot, name) in Rb::PARAM_NAMES.iter().enumerate() {
        if let (false, Some(v)) = (name.starts_with("angle"), Rb::param(&p, slot)) {
            assert!(Rb::set_param(&mut p, slot, v * s), "{name}");
        }
    }
    p
}

/// A reachable pose of the Delta and one beyond its reach (2 m off the axis).
const DELTA_IN: [f64; 3] = [0.1, -0.1, -1.0];
const DELTA_OUT: [f64; 3] = [2.0, 0.0, -1.0];

/// At scale `s`: the IKM and the fused function of the Delta at the reachable pose are both
/// errors, or both `Ok` with finite Jacobians, the same joints, within `tol` of the nominal
/// ones; the unreachable pose is an error. Returns whether the reachable pose was solved.
fn delta_at_scale<T: RealField + Copy>(s: T, tol: f64) -> bool
where
    Delta: ParallelRobot<T, 3, 1>,
{
    let f64_of = |v: T| nalgebra::try_convert::<T, f64>(v).unwrap_or(f64::NAN);
    let nominal = <Delta as ParallelRobot<f64, 3, 1>>::nominal();
    let q0 = <Delta as ParallelRobot<f64, 3, 1>>::ikm(&nominal, &Vector3::from(DELTA_IN)).unwrap();
    let p = scaled::<Delta, T, 3, 1>(s);
    let pose = |v: [f64; 3]| Vector3::<T>::from(v.map(nalgebra::convert::<f64, T>)) * s;
    let (x, far) = (pose(DELTA_IN), pose(DELTA_OUT));
    let plain = <Delta as ParallelRobot<T, 3, 1>>::ikm(&p, &x);
    let fused = <Delta as ParallelRobot<T, 3, 1>>::ikm_with_constraint_jacobians(&p, &x);
    let out = <Delta as ParallelRobot<T, 3, 1>>::ikm(&p, &far);
    let s64 = f64_of(s);
    assert!(out.is_err(), "scale {s64:e}: unreachable pose gave {out:?}");
    let out_fused = <Delta as ParallelRobot<T, 3, 1>>::ikm_with_constraint_jacobians(&p, &far);
    assert!(out_fused.is_err(), "scale {s64:e}: fused, unreachable pose");
    match (plain, fused) {
        (Ok(q), Ok((qf, jx, jq))) => {
            assert_eq!(q, qf, "scale {s64:e}: fused joints differ");
            let finite = jx.iter().chain(jq.iter()).all(|v| f64_of(*v).is_finite());
            assert!(finite, "scale {s64:e}: Ok with J_x {jx:?}, J_q {jq:?}");
            let err = (q.map(f64_of) - q0).amax();
            assert!(err <= tol, "scale {s64:e}: joints {err:e} off");
            true
        }
        (Err(_), Err(_)) => false,
        (a, b) => panic!("scale {s64:e}: IKM {a:?} but fused {b:?}"),
    }
}

/// Item 4 (`ikm_with_constraint_jacobians` Ok with inf in J_x and NaN in J_q at 1e-80 in f64,
/// 1e-10 in f32) and item 8 (Ok(q = 0) at an unreachable pose at 1e-85 in f64, 1e-15 in f32),
/// and every scale around them.
#[test]
fn delta_scaled_towards_underflow_is_solved_or_refused() {
    // f64: joint angles as precise as at the nominal scale (a few ulp of 1 rad); f32: 1.6e-7
    // rad at the nominal scale.
    let solved: Vec<i32> = (60..=90)
        .filter(|&k| delta_at_scale::<f64>(10f64.powi(-k), 1e-13))
        .collect();
    let solved32: Vec<i32> = (0..=20)
        .filter(|&k| delta_at_scale::<f32>(10f32.powi(-k), 1e-5))
        .collect();
    println!(
        "delta: solved at 1e-60 ..= 1e-{:?} in f64, 1 ..= 1e-{:?} in f32",
        solved.last(),
        solved32.last()
    );
    assert!(
        solved.contains(&70) && solved32.contains(&8),
        "{solved:?} {solved32:?}"
    );
    // The reproducers themselves.
    for s in [1e-80, 1e-85] {
        delta_at_scale::<f64>(s, 1e-13);
    }
    for s in [1e-10f32, 1e-15] {
        delta_at_scale::<f32>(s, 1e-5);
    }
}

/// Item 8 on the linear delta (quadratic solve): at 1e-165 every term of the discriminant
/// underflows and an unreachable pose gave `Ok([1e-166; 3])`.
#[test]
fn linear_delta_scaled_towards_underflow_is_solved_or_refused() {
    let nominal = <Printer as ParallelRobot<f64, 3, 1>>::nominal();
    let x = Vector3::new(0.02, 0.01, 0.1);
    let far = Vector3::new(0.3, 0.0, 0.1);
    let q0 = <Printer as ParallelRobot<f64, 3, 1>>::ikm(&nominal, &x).unwrap();
    let mut last = 0;
    for k in 140..=170 {
        let s = 10f64.powi(-k);
        let p = scaled::<Printer, f64, 3, 1>(s);
        let out = <Printer as ParallelRobot<f64, 3, 1>>::ikm(&p, &(far * s));
        assert!(out.is_err(), "scale {s:e}: unreachable pose gave {out:?}");
        if let Ok(q) = <Printer as ParallelRobot<f64, 3, 1>>::ikm(&p, &(x * s)) {
            // Carriage heights scale with the geometry.
            let err = (q / s - q0).amax();
            assert!(err <= 1e-12, "scale {s:e}: {err:e} off");
            last = k;
        }
    }
    println!("linear delta f64: solved down to 1e-{last}");
    assert!(last >= 150, "{last}");
}

/// Item 6, the linear delta reproducer with the default configuration: x = (-0.04, -0.065,
/// 0.054), the wire reading 0.1 m long. The estimate was (-0.1245, -0.0625, 0.1362) at a
/// residual of 1.24e3, outside the workspace (`ikm` Unreachable { chain: 2 }).
#[test]
fn redundant_fkm_refuses_an_estimate_outside_the_workspace() {
    let p = <Printer as ParallelRobot<f64, 3, 1>>::nominal();
    let x = Vector3::new(-0.04, -0.065, 0.054);
    let q = <Printer as ParallelRobot<f64, 3, 1>>::ikm(&p, &x).unwrap();
    let r = <Printer as ParallelRobot<f64, 3, 1>>::rkm(&p, &x, &q) + Vector1::new(0.1);
    // The default configuration (gated) refuses it by its chi-square; without the gate, the
    // workspace check alone refuses it.
    let gated = RedundantFkmConfig::quantisation::<Printer>(1e-4);
    let got = fkm_redundant::<Printer, f64, 3, 1>(&p, &q, &r, &x, &gated);
    println!("linear delta, wire 0.1 m long, default: {got:?}");
    assert!(matches!(got, Err(Error::Inconsistent { what: "chi2", .. })));
    let got = fkm_redundant::<Printer, f64, 3, 1>(&p, &q, &r, &x, &gated.without_chi2_gate());
    if let Ok(s) = &got {
        let ikm = <Printer as ParallelRobot<f64, 3, 1>>::ikm(&p, &s.pose);
        panic!("Ok({s:?}), whose IKM is {ikm:?}");
    }
    println!("linear delta, wire 0.1 m long, no gate: {got:?}");
    assert!(matches!(
        got,
        Err(Error::Inconsistent { what: "motors", value, .. }) if value == f64::INFINITY
    ));
}

/// Item 6, gross encoder errors (1 rad) under the chi-square gate: the Delta's elbow (the
/// estimate was 10 cm away, chi = 8.1e3) and H4's gripper (theta 0.25 rad away, chi = 653).
#[test]
fn redundant_fkm_gate_refuses_a_gross_reading_error() {
    fn check<Rb: ParallelRobot<f64, N, 1>, const N: usize>(x: SVector<f64, N>) {
        let p = Rb::nominal();
        let q = Rb::ikm(&p, &x).unwrap();
        let r = Rb::rkm(&p, &x, &q);
        // The default configuration is gated at DEFAULT_GATE_TAIL.
        let gated = RedundantFkmConfig::quantisation::<Rb>(1e-4);
        assert_eq!(gated, gated.with_chi2_gate(DEFAULT_GATE_TAIL));
        let bound = gated.chi2_bound.unwrap();
        assert!((bound - 37.32).abs() < 0.01, "{bound}");
        // The exact readings pass, the readings 1 rad off do not.
        let exact = fkm_redundant::<Rb, f64, N, 1>(&p, &q, &r, &x, &gated).unwrap();
        assert!((exact.pose - x).amax() < 1e-9);
        let off = r + Vector1::new(1.0);
        let got = fkm_redundant::<Rb, f64, N, 1>(&p, &q, &off, &x, &gated);
        println!("{}: reading 1 rad off: {got:?}", Rb::NAME);
        match got {
            Err(Error::Inconsistent {
                what: "chi2",
                value,
                bound: b,
            }) => assert!(value > 1e5 && b == bound, "{value}"),
            other => panic!("{}: {other:?}", Rb::NAME),
        }
    }
    check::<Delta, 3>(Vector3::from(DELTA_IN));
    check::<H4, 4>(Vector4::new(0.05, -0.05, -0.4, 0.2));
}

/// Readings that follow the configured noise (motors: Gaussian, sigma 1e-4 in joint units, the
/// `quantisation` configuration's motor sigma; redundant sensors: rounded to their resolution,
/// the configuration's quantisation sigma) at 2000 poses per robot: how often the gated and
/// the default estimator refuse them. Returns (gated refusals, default refusals, worst chi^2).
fn false_alarms<Rb, const N: usize, const R: usize>(
    seed: u64,
    mut sample: impl FnMut(&mut Rng) -> SVector<f64, N>,
) -> (usize, usize, f64)
where
    Rb: ParallelRobot<f64, N, R>,
{
    let p = Rb::nominal();
    let mut rng = Rng::new(seed);
    let sigma = 1e-4;
    let gated = RedundantFkmConfig::<f64, N, R>::quantisation::<Rb>(sigma);
    let plain = gated.without_chi2_gate();
    let (angular, mut done) = (Rb::POSE_IS_ANGLE, 0);
    let linear = angular.map(|a| !a);
    let (mut refused_gated, mut refused_plain, mut worst) = (0, 0, 0.0f64);
    while done < 2000 {
        let x = sample(&mut rng);
        let Ok(q_true) = Rb::ikm(&p, &x) else {
            continue;
        };
        let r_true = Rb::rkm(&p, &x, &q_true);
        let q = q_true + SVector::<f64, N>::from_fn(|_, _| sigma * rng.normal());
        let r = SVector::<f64, R>::from_fn(|k, _| {
            let res = Rb::SENSORS[k].resolution;
            (r_true[k] / res).round() * res
        });
        let start = x + rng.direction(&linear, 0.010) + rng.direction(&angular, 5f64.to_radians());
        match fkm_redundant::<Rb, f64, N, R>(&p, &q, &r, &start, &gated) {
            Ok(s) => worst = worst.max(s.residual * s.residual),
            Err(e) => {
                println!("{}: refused at {x:?}: {e}", Rb::NAME);
                refused_gated += 1;
            }
        }
        refused_plain +=
            usize::from(fkm_redundant::<Rb, f64, N, R>(&p, &q, &r, &start, &plain).is_err());
        done += 1;
    }
    println!(
        "{}: consistent noisy readings, 2000 poses: refused {refused_gated} with the gate \
         (bound {:.2}), {refused_plain} without; worst chi^2 {worst:.2}",
        Rb::NAME,
        gated.chi2_bound.unwrap_or(f64::INFINITY)
    );
    (refused_gated, refused_plain, worst)
}

/// One test per robot of the registry, named after it: no false alarm at the configured noise.
macro_rules! false_alarm_tests {
    ($name:ident, $module:path, $n:literal, $r:literal, $entry:expr) => {
        #[test]
        fn $name() {
            use $module as robot;
            let entry: pkm_tests::registry::Entry<$n> = $entry;
            let seed = entry.redundant_fkm_seed + 0x9a7e;
            let refused = false_alarms::<robot::Robot, $n, $r>(seed, entry.redundant_fkm_sample);
            assert_eq!((refused.0, refused.1), (0, 0));
        }
    };
}

/// `no_false_alarm::h4`, `no_false_alarm::delta`, ...
mod no_false_alarm {
    use super::*;

    pkm_tests::for_every_robot!(false_alarm_tests);
}

fn gains<const N: usize>() -> PidGains<f64, N> {
    PidGains::uniform(100.0, 10.0, 5.0)
}

/// `CartesianPd` on an inconsistent estimate falls back as on a sensor fault: the joint law's
/// command (the same torque as `JointPd`), `Mode::Joint` with `Fault::Estimator`, no
/// estimate kept; the next consistent step is Cartesian again.
fn check_fallback<Rb: ParallelRobot<f64, N, 1>, const N: usize>(
    estimator: RedundantFkmConfig<f64, N, 1>,
    x: SVector<f64, N>,
    reading_error: f64,
    what: &str,
) where
    Rb::Params: Clone,
{
    let p = Rb::nominal();
    let q = Rb::ikm(&p, &x).unwrap();
    let r = Rb::rkm(&p, &x, &q);
    let bad = r + Vector1::new(reading_error);
    let still = SVector::<f64, N>::zeros();
    let dt = 1e-3;
    let mut cart = CartesianPd::<Rb, f64, N, 1>::new(p.clone(), gains(), estimator);
    let mut joint = JointPd::<Rb, f64, N, 1>::new(p, gains());
    // The set-point 1 mm from the measured pose, so the joint error is not zero.
    let x_d = x + SVector::<f64, N>::from_fn(|i, _| if i == 0 { 1e-3 } else { 0.0 });
    let cmd = cart.step(&x_d, &still, &q, Some(&bad), dt).unwrap();
    let reference = joint.step(&x_d, &still, &q, Some(&bad), dt).unwrap();
    println!(
        "{}: reading {reading_error} off: {:?}",
        Rb::NAME,
        cmd.status
    );
    assert_eq!(cmd.status.mode, Mode::Joint);
    assert!(
        matches!(cmd.status.fault, Some(Fault::Estimator(Error::Inconsistent { what: w, .. })) if w == what),
        "{:?}",
        cmd.status
    );
    assert!(cmd.torque.iter().all(|v| v.is_finite()));
    assert_eq!(cmd.torque, reference.torque);
    assert_eq!(cart.estimate(), None);
    assert!(reference.torque.amax() > 0.0);
    let cmd = cart.step(&x_d, &still, &q, Some(&r), dt).unwrap();
    assert_eq!((cmd.status.mode, cmd.status.fault), (Mode::Cartesian, None));
}

/// The linear delta reproducer (estimator without the gate) and H4's gripper 0.5 rad off
/// (default, gated estimator; 0.125 rad of theta passes the sensor monitor's 0.2 rad innovation limit).
#[test]
fn cartesian_pd_falls_back_on_an_inconsistent_estimate() {
    let x = Vector3::new(-0.04, -0.065, 0.054);
    check_fallback::<Printer, 3>(
        RedundantFkmConfig::quantisation::<Printer>(1e-4).without_chi2_gate(),
        x,
        0.1,
        "motors",
    );
    let gated = RedundantFkmConfig::quantisation::<H4>(1e-4);
    check_fallback::<H4, 4>(gated, Vector4::new(0.05, -0.05, -0.4, 0.2), 0.5, "chi2");
}

/// The new errors of the IKM at underflow name the chain.
#[test]
fn underflow_is_a_typed_error() {
    let p = scaled::<Delta, f64, 3, 1>(1e-85);
    let x = Vector3::from(DELTA_OUT) * 1e-85;
    let got = <Delta as ParallelRobot<f64, 3, 1>>::ikm(&p, &x);
    assert!(
        matches!(got, Err(Error::Underflow { chain: 1, .. })),
        "{got:?}"
    );
}
