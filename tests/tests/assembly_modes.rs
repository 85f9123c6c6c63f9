//! Assembly modes: the declared pose ranges (`pose { theta: angle in -45 deg .. 45 deg; }`,
//! `ParallelRobot::POSE_RANGES`) and the IKM's working mode decide which of the poses that
//! close the loops the FKM may return.
//!
//! - Far starts, every robot of the registry: 4000 true poses from its test workspace, Newton
//!   started up to 1 m (translations) and pi rad (rotations) away. No `Ok` outside a declared
//!   range, none whose IKM does not give back `q`; the counts of `Ok`, `OtherAssemblyMode`,
//!   `NotConverged` and other errors are printed.
//! - The reproducers of the adversarial test: Gough-Stewart started 0.7 m below its base,
//!   H4 far starts converging to a turned nacelle: `OtherAssemblyMode` naming the variable,
//!   with a message that says the solver converged.
//! - The IKM refuses a pose outside a range with `OutOfRange`.
//!
//! `cargo test -p pkm-tests --test assembly_modes -- --nocapture` prints the figures.

use nalgebra::SVector;
use pkm::fkm::{FkmConfig, fkm};
use pkm::robots::{gough_stewart, h4};
use pkm::{Error, ParallelRobot};
use pkm_tests::Rng;

/// Far starts per robot.
const FAR_STARTS: usize = 4000;

/// Outcome counts of the far-start FKM.
#[derive(Debug, Default)]
struct Outcomes {
    ok: usize,
    ok_elsewhere: usize,
    /// `OtherAssemblyMode` with a pose variable outside its range, per variable name.
    outside: Vec<(&'static str, usize)>,
    /// `OtherAssemblyMode` within the ranges: `IKM(pose)` does not give back `q`.
    mismatch: usize,
    not_converged: usize,
    other_error: usize,
}

/// Whether `x` lies within every declared range of `Rb`.
fn in_ranges<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    x: &SVector<f64, N>,
) -> bool {
    Rb::POSE_RANGES
        .iter()
        .zip(x.iter())
        .all(|(r, v)| r.is_none_or(|(lo, hi)| (lo..=hi).contains(v)))
}

/// The far-start experiment on one robot: every `Ok` is checked, every outcome counted.
fn far_starts<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    seed: u64,
    sample: fn(&mut Rng) -> SVector<f64, N>,
) -> Outcomes {
    let p = Rb::nominal();
    let cfg = FkmConfig::default();
    let mut rng = Rng::new(seed);
    let mut out = Outcomes::default();
    for _ in 0..FAR_STARTS {
        let x = sample(&mut rng);
        let Ok(q) = Rb::ikm(&p, &x) else {
            continue;
        };
        let start = SVector::<f64, N>::from_fn(|i, _| {
            let span = if Rb::POSE_IS_ANGLE[i] {
                core::f64::consts::PI
            } else {
                1.0
            };
            x[i] + rng.uniform(-span, span)
        });
        match fkm::<Rb, f64, N, R>(&p, &q, &start, &cfg) {
            Ok(sol) => {
                out.ok += 1;
                assert!(
                    in_ranges::<Rb, N, R>(&sol.pose),
                    "{}: Ok outside the declared ranges: {:?}",
                    Rb::NAME,
                    sol.pose
                );
                let back = Rb::ikm(&p, &sol.pose).expect("an Ok pose is reachable");
                assert!(
                    (back - q).amax() <= cfg.branch_tolerance,
                    "{}: Ok whose IKM does not give back q: {:?}",
                    Rb::NAME,
                    sol.pose
                );
                if (sol.pose - x).amax() > 1e-6 {
                    out.ok_elsewhere += 1;
                }
            }
            Err(Error::OtherAssemblyMode {
                iterations,
                outside,
                joint_mismatch,
            }) => {
                assert!(iterations <= cfg.max_iterations);
                match outside {
                    Some((name, v)) => {
                        let k = Rb::POSE_NAMES.iter().position(|n| *n == name);
                        let range = k.and_then(|k| Rb::POSE_RANGES[k]);
                        assert!(
                            range.is_some_and(|(lo, hi)| !(lo..=hi).contains(&v)),
                            "{}: {name} = {v} is not outside {range:?}",
                            Rb::NAME
                        );
                        match out.outside.iter_mut().find(|(n, _)| *n == name) {
                            Some((_, count)) => *count += 1,
                            None => out.outside.push((name, 1)),
                        }
                    }
                    None => {
                        assert!(joint_mismatch > cfg.branch_tolerance, "{}", Rb::NAME);
                        out.mismatch += 1;
                    }
                }
            }
            Err(Error::NotConverged { iterations, .. }) => {
                out.not_converged += 1;
                assert_eq!(iterations, cfg.max_iterations, "{}", Rb::NAME);
            }
            Err(_) => out.other_error += 1,
        }
    }
    out
}

/// The far-start test of one robot: the outcome counts printed, at least one `Ok`.
fn far_starts_report<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    name: &str,
    entry: &pkm_tests::registry::Entry<N>,
) {
    let o = far_starts::<Rb, N, R>(entry.fkm_seed ^ 0xa55e, entry.sample);
    let outside: usize = o.outside.iter().map(|(_, c)| c).sum();
    println!(
        "{name}: {FAR_STARTS} far starts: {} Ok ({} of them not the drawn pose), {} \
         OtherAssemblyMode ({outside} outside a range {:?}, {} IKM mismatch), {} NotConverged, \
         {} other errors",
        o.ok,
        o.ok_elsewhere,
        outside + o.mismatch,
        o.outside,
        o.mismatch,
        o.not_converged,
        o.other_error
    );
    assert!(
        o.ok > 0,
        "{name}: no far start converged: the test would be vacuous"
    );
}

macro_rules! assembly_mode_tests {
    ($name:ident, $module:path, $n:literal, $r:literal, $entry:expr) => {
        mod $name {
            #[test]
            fn far_starts_never_return_another_assembly_mode() {
                use $module as robot;
                crate::far_starts_report::<robot::Robot, $n, $r>(stringify!($name), &$entry);
            }
        }
    };
}

/// The far-start test once per robot of the registry, in a module named after it.
mod every_robot {
    pkm_tests::for_every_robot!(assembly_mode_tests);
}

/// The adversarial reproducer: Gough-Stewart at home, Newton started 0.7 m below the base,
/// converged to the platform mirrored below the base. Refused, naming `z`.
#[test]
fn gough_stewart_mirrored_below_the_base_is_refused() {
    type Gs = gough_stewart::Robot;
    let p = gough_stewart::Params::<f64>::nominal();
    let x = SVector::<f64, 6>::from([0.0, 0.0, 0.7, 0.0, 0.0, 0.0]);
    let q = <Gs as ParallelRobot<f64, 6, 2>>::ikm(&p, &x).unwrap();
    let mut start = x;
    start[2] = -0.7;
    let got = fkm::<Gs, f64, 6, 2>(&p, &q, &start, &FkmConfig::default());
    match got {
        Err(
            e @ Error::OtherAssemblyMode {
                outside: Some(("z", z)),
                ..
            },
        ) => {
            assert!(z < 0.0, "{z}");
            let msg = e.to_string();
            println!("gough_stewart from z = -0.7 m: {msg}");
            assert!(
                msg.contains("converged") && !msg.contains("did not converge"),
                "{msg}"
            );
        }
        other => panic!("expected OtherAssemblyMode naming z, got {other:?}"),
    }
}

/// The adversarial finding on H4: from far starts Newton converges to nacelle angles such as
/// theta = 2.97 rad where the IKM gives back q exactly. These are now refused as another
/// assembly mode naming theta (and the far-start test above finds no `Ok` outside +-45 deg).
#[test]
fn h4_far_starts_to_a_turned_nacelle_are_refused() {
    let o = far_starts::<h4::Robot, 4, 1>(
        pkm_tests::registry::H4.fkm_seed ^ 0xa55e,
        pkm_tests::registry::H4.sample,
    );
    let theta = o
        .outside
        .iter()
        .find(|(n, _)| *n == "theta")
        .map_or(0, |(_, c)| *c);
    println!("h4: {theta} far starts refused for theta outside +-45 deg");
    assert!(theta > 0);
}

/// The IKM refuses a pose outside a declared range with `OutOfRange`, naming the variable.
#[test]
fn ikm_refuses_a_pose_outside_its_range() {
    let p = h4::Params::<f64>::nominal();
    let x = h4::Pose::new(0.0, 0.0, -0.4, 50f64.to_radians());
    assert_eq!(
        h4::ikm(&p, &x),
        Err(Error::OutOfRange {
            variable: "theta",
            value: 50f64.to_radians()
        })
    );
    assert_eq!(
        h4::POSE_RANGES[3],
        Some((-45f64.to_radians(), 45f64.to_radians()))
    );
    let inside = h4::Pose::new(0.0, 0.0, -0.4, 44f64.to_radians());
    assert!(h4::ikm(&p, &inside).is_ok());
}
