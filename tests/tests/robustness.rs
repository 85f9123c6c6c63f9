//! Run-time robustness of the generated code, for every robot in `pkm::robots`: random inputs
//! (including NaN, infinities and extreme magnitudes) give a typed error or a finite result,
//! never a panic or a NaN; the workspace boundary gives `Unreachable` with the chain named (or
//! `OutOfRange` at a declared pose range); an approaching singularity gives `Singular` before
//! the Jacobian degrades.

use nalgebra::SVector;
use pkm::robots::h4;
use pkm::{Error, ParallelRobot};
use pkm_tests::{Rng, home};

fn extreme(rng: &mut Rng, typical: f64) -> f64 {
    match rng.next_u64() % 12 {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => f64::NEG_INFINITY,
        3 => 1e300,
        4 => -1e300,
        5 => 1e-300,
        6 => -0.0,
        7 => f64::MAX,
        8 => f64::MIN_POSITIVE,
        _ => typical,
    }
}

fn all_finite<const A: usize, const B: usize>(m: &nalgebra::SMatrix<f64, A, B>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// Every checked function returns a typed error or finite values, at `cases` random inputs
/// around home (every fourth one with extreme coordinates). Returns (solved, typed errors).
fn random_inputs_give_errors_or_finite<
    Rb: ParallelRobot<f64, N, R>,
    const N: usize,
    const R: usize,
>(
    cases: usize,
) -> (usize, usize) {
    let mut rng = Rng::new(0xbad_1dea);
    let x0 = home::<Rb, N, R>();
    let p = Rb::nominal();
    let (mut ok, mut err) = (0, 0);
    for k in 0..cases {
        let wild = k % 4 == 0;
        let x = SVector::<f64, N>::from_fn(|i, _| {
            let typical = x0[i] + rng.uniform(-0.5, 0.5);
            if wild {
                extreme(&mut rng, typical)
            } else {
                typical
            }
        });
        let q_rand = SVector::<f64, N>::from_fn(|_, _| {
            let typical = rng.uniform(-3.0, 3.0);
            if wild {
                extreme(&mut rng, typical)
            } else {
                typical
            }
        });
        match Rb::ikm(&p, &x) {
            Ok(q) => {
                ok += 1;
                assert!(
                    all_finite(&q),
                    "{}: ikm returned non-finite {q:?} at {x:?}",
                    Rb::NAME
                );
                check_derived::<Rb, N, R>(&p, &x, &q);
            }
            Err(e) => {
                err += 1;
                assert!(is_pose_refusal(&e), "{}: ikm gave {e:?}", Rb::NAME);
            }
        }
        check_derived::<Rb, N, R>(&p, &x, &q_rand);
    }
    (ok, err)
}

/// The errors with which the IKM refuses a pose: outside the workspace or a declared range,
/// or not finite.
fn is_pose_refusal(e: &Error) -> bool {
    matches!(
        e,
        Error::Unreachable { .. } | Error::OutOfRange { .. } | Error::NonFinite { .. }
    )
}

/// The errors with which the FKM refuses a start: no convergence, another assembly mode, a
/// singular step, or an iterate outside the workspace.
fn is_fkm_refusal(e: &Error) -> bool {
    matches!(
        e,
        Error::NotConverged { .. }
            | Error::OtherAssemblyMode { .. }
            | Error::Singular { .. }
            | Error::Unreachable { .. }
            | Error::NonFinite { .. }
    )
}

/// The random-input test of one robot: prints the outcome counts and requires both outcomes.
fn random_and_extreme_inputs<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>() {
    let cases = 5000;
    let (ok, err) = random_inputs_give_errors_or_finite::<Rb, N, R>(cases);
    let name = Rb::NAME;
    println!("{name}: {cases} random inputs, {ok} solved, {err} typed errors, 0 NaN outputs");
    assert!(
        ok > 0 && err > 0,
        "{name}: the sample must exercise both outcomes"
    );
}

/// `got` is finite (`finite`) when `Ok`, and `Singular` or `NonFinite` when `Err`.
fn finite_or_singular<V>(
    got: pkm::Result<V>,
    finite: impl FnOnce(&V) -> bool,
    what: std::fmt::Arguments<'_>,
) {
    match got {
        Ok(v) => assert!(finite(&v), "{what}: non-finite result"),
        Err(e) => assert!(
            matches!(e, Error::Singular { .. } | Error::NonFinite { .. }),
            "{what}: gave {e:?}"
        ),
    }
}

fn check_derived<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    p: &Rb::Params,
    x: &SVector<f64, N>,
    q: &SVector<f64, N>,
) {
    let name = Rb::NAME;
    finite_or_singular(
        Rb::jacobians(p, x, q),
        |j| all_finite(&j.j) && all_finite(&j.jx) && all_finite(&j.jq),
        format_args!("{name}: jacobians at {x:?}, {q:?}"),
    );
    finite_or_singular(
        Rb::sensor_jacobian(p, x, q),
        all_finite,
        format_args!("{name}: sensor_jacobian at {x:?}, {q:?}"),
    );
    finite_or_singular(
        Rb::tej(p, x, q),
        |t| all_finite(&t.motor) && all_finite(&t.sensor),
        format_args!("{name}: tej at {x:?}, {q:?}"),
    );
}

#[test]
fn extreme_parameters_give_errors_or_finite() {
    let mut rng = Rng::new(7);
    let x = h4::Pose::new(0.0, 0.0, -0.4, 0.0);
    for k in 0..4000 {
        let mut a = h4::Params::<f64>::nominal().to_array();
        let slot = (rng.next_u64() % a.len() as u64) as usize;
        let typical = a[slot] * rng.uniform(-3.0, 3.0);
        a[slot] = extreme(&mut rng, typical);
        let p = h4::Params::from_array(&a);
        match h4::ikm(&p, &x) {
            Ok(q) => {
                assert!(
                    q.to_vector().iter().all(|v| v.is_finite()),
                    "case {k}: {q:?}"
                );
                if let Ok(t) = h4::tej(&p, &x, &q) {
                    assert!(t.iter().all(|v| v.is_finite()), "case {k}");
                }
            }
            Err(e) => assert!(
                matches!(e, Error::Unreachable { .. } | Error::NonFinite { .. }),
                "{e:?}"
            ),
        }
    }
}

/// Bisect along z (down and up) from home to the reach limit: inside solves, just outside is
/// `Unreachable` naming a chain.
fn boundary_is_unreachable<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>() {
    let p = Rb::nominal();
    let x0 = home::<Rb, N, R>();
    for dir in [-1.0, 1.0] {
        let (mut inside, mut outside) = (0.0, 0.0);
        let mut step = 0.05;
        loop {
            let mut x = x0;
            x[2] += dir * (outside + step);
            if Rb::ikm(&p, &x).is_err() {
                outside += step;
                break;
            }
            outside += step;
            inside = outside;
            step *= 1.5;
            if outside > 100.0 {
                break;
            }
        }
        if outside > 100.0 {
            continue; // no limit in this direction (e.g. a prismatic rail)
        }
        for _ in 0..60 {
            let mid = 0.5 * (inside + outside);
            let mut x = x0;
            x[2] += dir * mid;
            if Rb::ikm(&p, &x).is_ok() {
                inside = mid
            } else {
                outside = mid
            }
        }
        let mut xi = x0;
        xi[2] += dir * inside;
        let mut xo = x0;
        xo[2] += dir * (outside + 1e-9);
        assert!(
            Rb::ikm(&p, &xi).is_ok(),
            "{}: just inside the boundary must solve",
            Rb::NAME
        );
        match Rb::ikm(&p, &xo) {
            Err(Error::Unreachable {
                chain,
                discriminant,
            }) => {
                assert!(
                    (1..=N).contains(&chain) && discriminant < 0.0,
                    "{}: chain {chain}, discriminant {discriminant}",
                    Rb::NAME
                )
            }
            // The boundary is a declared pose range of z: refused at its bound.
            Err(Error::OutOfRange { variable, value }) => {
                let bound = Rb::POSE_RANGES[2].map(|(lo, hi)| if dir < 0.0 { lo } else { hi });
                assert!(
                    variable == Rb::POSE_NAMES[2]
                        && bound.is_some_and(|b| (value - b).abs() < 1e-6),
                    "{}: {variable} = {value} refused, declared range {:?}",
                    Rb::NAME,
                    Rb::POSE_RANGES[2]
                )
            }
            other => panic!("{}: 1 nm beyond the boundary gave {other:?}", Rb::NAME),
        }
        println!(
            "{}: reach limit at z = {:.9} m (direction {dir})",
            Rb::NAME,
            xi[2]
        );
    }
}

/// Shrink the H4 nacelle half-length h towards 0 (where the theta column of J_x vanishes):
/// every Jacobian returned is still accurate against finite differences of the IKM, and
/// `Singular` with its condition figure comes before it degrades.
#[test]
fn approaching_singularity_reports_singular_before_degrading() {
    let x = h4::Pose::new(0.02, -0.01, -0.4, 0.1);
    let mut seen_singular = None;
    for k in 0..16 {
        let mut p = h4::Params::<f64>::nominal();
        p.h = 0.06 * 10f64.powi(-k);
        let q = h4::ikm(&p, &x).expect("reachable for every h");
        match h4::jacobians(&p, &x, &q) {
            Ok(jac) => {
                let cond = pkm::linalg::equilibrated_condition(&jac.jx);
                // Central differences of the IKM, step 1e-7 (m or rad).
                let step = 1e-7;
                let mut fd = nalgebra::SMatrix::<f64, 4, 4>::zeros();
                for j in 0..4 {
                    let mut a = x.to_vector();
                    let mut b = x.to_vector();
                    a[j] += step;
                    b[j] -= step;
                    let qa = h4::ikm(&p, &h4::Pose::from_vector(&a))
                        .expect("reachable")
                        .to_vector();
                    let qb = h4::ikm(&p, &h4::Pose::from_vector(&b))
                        .expect("reachable")
                        .to_vector();
                    fd.set_column(j, &((qa - qb) / (2.0 * step)));
                }
                let jinv = jac.j.try_inverse().expect("invertible");
                let err = (jinv - fd).norm() / fd.norm();
                println!(
                    "h = {:.1e} m: condition {cond:.3e}, |J^-1 - FD| / |FD| = {err:.2e}",
                    p.h
                );
                assert!(
                    err < 1e-5,
                    "h = {}: Jacobian degraded (error {err:.2e}) without Singular",
                    p.h
                );
                assert!(seen_singular.is_none(), "Ok after Singular");
            }
            Err(Error::Singular { condition }) => {
                println!("h = {:.1e} m: Singular, condition {condition:.3e}", p.h);
                assert!(condition > pkm::linalg::singularity_limit::<f64>());
                seen_singular.get_or_insert(p.h);
            }
            Err(e) => panic!("unexpected {e:?}"),
        }
    }
    assert!(seen_singular.is_some(), "h -> 0 never reported Singular");
}

/// Newton's FKM (`fkm_newton`, for every robot: the closed form of the translational platforms
/// does not depend on the start) from starts far from the answer (up to 3 m and 3 rad away): either the true pose or a
/// typed error (`NotConverged`, `Singular`, ...), never a wrong pose.
fn far_start_fkm_is_clean<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>()
-> (usize, usize) {
    let p = Rb::nominal();
    let x0 = home::<Rb, N, R>();
    let q = Rb::ikm(&p, &x0).expect("home is reachable");
    let mut rng = Rng::new(0xfa4);
    let (mut solved, mut refused) = (0, 0);
    for _ in 0..300 {
        let start = SVector::<f64, N>::from_fn(|i, _| x0[i] + rng.uniform(-3.0, 3.0));
        match pkm::fkm::fkm_newton::<Rb, f64, N, R>(&p, &q, &start, &pkm::fkm::FkmConfig::default())
        {
            Ok(sol) => {
                solved += 1;
                let back = Rb::ikm(&p, &sol.pose).expect("a converged pose is reachable");
                assert!(
                    (back - q).amax() < 1e-6,
                    "{}: FKM returned a pose whose IKM differs: {:?}",
                    Rb::NAME,
                    sol.pose
                );
            }
            Err(e) => {
                refused += 1;
                assert!(is_fkm_refusal(&e), "{}: {e:?}", Rb::NAME);
            }
        }
    }
    (solved, refused)
}

/// The far-start FKM test of one robot: prints the outcome counts and requires refusals.
fn fkm_from_far_starts<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>() {
    let (ok, err) = far_start_fkm_is_clean::<Rb, N, R>();
    let name = Rb::NAME;
    println!("{name}: 300 far starts: {ok} converged to a consistent pose, {err} typed errors");
    assert!(
        err > 0,
        "{name}: some far starts must be refused (the test would be vacuous)"
    );
}

/// The generic robustness tests, once per robot of the registry.
macro_rules! robustness {
    ($name:ident, $module:path, $n:literal, $r:literal, $entry:expr) => {
        mod $name {
            use $module as robot;

            #[test]
            fn random_and_extreme_inputs_never_give_nan_or_panic() {
                super::random_and_extreme_inputs::<robot::Robot, $n, $r>();
            }

            #[test]
            fn workspace_boundary_gives_unreachable_with_the_chain() {
                super::boundary_is_unreachable::<robot::Robot, $n, $r>();
            }

            #[test]
            fn fkm_from_far_starts_is_the_pose_or_a_typed_error() {
                super::fkm_from_far_starts::<robot::Robot, $n, $r>();
            }
        }
    };
}

/// One module per robot of the registry (beside `h4`, the model module imported above).
mod every_robot {
    use super::*;

    pkm_tests::for_every_robot!(robustness);
}
