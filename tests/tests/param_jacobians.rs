//! Issue 11, item 1: the generated parameter Jacobians `df/dp` and `dh/dp` of every robot
//! against central differences over the parameter slots (relative 1e-7) and forward-mode
//! dual numbers through the generated generic code (relative 1e-12), 200 poses each; their
//! typed-error contract; and a model without parameters.

use nalgebra::{DMatrix, SVector};
use num_dual::Dual64;
use pkm::ParallelRobot;
use pkm_tests::Rng;

const POSES: usize = 200;

pkm::parallel_robot!(
    /// One dof and no parameter slot (P = 0).
    mod bare = inline "robot bare;
pose { z: length; }
chain 1 {
    actuator q prismatic;
    closure distance([0 m, 0 m, z], [0 m, 0.3 m, q]) = 0.5 m;
    branch max;
}"
);

/// A zero `N x P` and a zero `R x P` matrix (P = the robot's parameter slots): a pair of
/// parameter Jacobians to fill.
fn zeroed<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>() -> ParamJacobians {
    let slots = Rb::PARAM_NAMES.len();
    (DMatrix::zeros(N, slots), DMatrix::zeros(R, slots))
}

/// Central-difference step of a slot with value `v`: relative, at least 1e-6 absolute.
fn fd_step(v: f64) -> f64 {
    1e-6 * v.abs().max(1.0)
}

/// A configuration `(x, q)` of a robot with parameters `p`, where the Jacobians are compared.
struct At<'a, P, const N: usize> {
    p: &'a P,
    x: &'a SVector<f64, N>,
    q: &'a SVector<f64, N>,
}

/// `(df/dp, dh/dp)`: an `N x P` and an `R x P` matrix.
type ParamJacobians = (DMatrix<f64>, DMatrix<f64>);

/// `(df/dp, dh/dp)` through the trait, as dynamic matrices.
fn symbolic<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    At { p, x, q }: At<'_, Rb::Params, N>,
) -> ParamJacobians {
    let (mut fp, mut hp) = zeroed::<Rb, N, R>();
    Rb::param_jacobians_into(p, x, q, fp.as_mut_slice(), hp.as_mut_slice()).unwrap();
    (fp, hp)
}

/// Central differences over each slot: `f` from `constraints`, `h` from `rkm / ratio`.
fn central<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    At { p, x, q }: At<'_, Rb::Params, N>,
) -> ParamJacobians {
    let (mut fp, mut hp) = zeroed::<Rb, N, R>();
    for s in 0..Rb::PARAM_NAMES.len() {
        let v = Rb::param(p, s).unwrap();
        let step = fd_step(v);
        let (mut up, mut down) = (p.clone(), p.clone());
        Rb::set_param(&mut up, s, v + step);
        Rb::set_param(&mut down, s, v - step);
        let df = (Rb::constraints(&up, x, q) - Rb::constraints(&down, x, q)) / (2.0 * step);
        let dr = (Rb::rkm(&up, x, q) - Rb::rkm(&down, x, q)) / (2.0 * step);
        fp.set_column(s, &df);
        for k in 0..R {
            hp[(k, s)] = dr[k] / Rb::SENSORS[k].ratio;
        }
    }
    (fp, hp)
}

/// Forward-mode dual numbers: slot `s` seeded, the rest constant.
fn dual<Rb, const N: usize, const R: usize>(
    At { p, x, q }: At<'_, <Rb as ParallelRobot<f64, N, R>>::Params, N>,
) -> ParamJacobians
where
    Rb: ParallelRobot<f64, N, R> + ParallelRobot<Dual64, N, R>,
{
    let slots = <Rb as ParallelRobot<f64, N, R>>::PARAM_NAMES.len();
    let (mut fp, mut hp) = zeroed::<Rb, N, R>();
    let xd = x.map(Dual64::from_re);
    let qd = q.map(Dual64::from_re);
    for s in 0..slots {
        let mut pd = <Rb as ParallelRobot<Dual64, N, R>>::nominal();
        for t in 0..slots {
            let v = <Rb as ParallelRobot<f64, N, R>>::param(p, t).unwrap();
            let d = Dual64::from_re(v);
            <Rb as ParallelRobot<Dual64, N, R>>::set_param(
                &mut pd,
                t,
                if t == s { d.derivative() } else { d },
            );
        }
        let f = <Rb as ParallelRobot<Dual64, N, R>>::constraints(&pd, &xd, &qd);
        let r = <Rb as ParallelRobot<Dual64, N, R>>::rkm(&pd, &xd, &qd);
        for i in 0..N {
            fp[(i, s)] = f[i].eps;
        }
        for k in 0..R {
            hp[(k, s)] = r[k].eps / <Rb as ParallelRobot<f64, N, R>>::SENSORS[k].ratio;
        }
    }
    (fp, hp)
}

/// `|got - want|_F / |want|_F`, or `|got|_F` when `want` is exactly zero.
fn rel(got: &DMatrix<f64>, want: &DMatrix<f64>) -> f64 {
    let w = want.norm();
    if w == 0.0 {
        got.norm()
    } else {
        (got - want).norm() / w
    }
}

/// A reachable, regular pose near the robot's home pose: translations within 30 mm, angles
/// within 0.2 rad.
fn near_home<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    rng: &mut Rng,
    home: &SVector<f64, N>,
) -> (SVector<f64, N>, SVector<f64, N>) {
    let p = Rb::nominal();
    loop {
        let x = SVector::<f64, N>::from_fn(|j, _| {
            let half = if Rb::POSE_IS_ANGLE[j] { 0.2 } else { 0.03 };
            home[j] + rng.uniform(-half, half)
        });
        if let Ok(q) = Rb::ikm(&p, &x)
            && Rb::jacobians(&p, &x, &q).is_ok()
        {
            return (x, q);
        }
    }
}

/// Worst relative errors (FD on df/dp, FD on dh/dp, dual on df/dp, dual on dh/dp) over
/// `POSES` poses, at parameters perturbed off nominal by up to 1 mm / 1 mrad per slot so that
/// no symmetry of the nominal hides an error.
fn battery<Rb, const N: usize, const R: usize>(seed: u64) -> [f64; 4]
where
    Rb: ParallelRobot<f64, N, R> + ParallelRobot<Dual64, N, R>,
{
    let mut rng = Rng::new(seed);
    let home = pkm_tests::home::<Rb, N, R>();
    let mut p = <Rb as ParallelRobot<f64, N, R>>::nominal();
    for s in 0..<Rb as ParallelRobot<f64, N, R>>::PARAM_NAMES.len() {
        let v = <Rb as ParallelRobot<f64, N, R>>::param(&p, s).unwrap();
        <Rb as ParallelRobot<f64, N, R>>::set_param(&mut p, s, v + rng.uniform(-1e-3, 1e-3));
    }
    let mut worst = [0.0f64; 4];
    for _ in 0..POSES {
        let (x, q) = near_home::<Rb, N, R>(&mut rng, &home);
        let at = || At {
            p: &p,
            x: &x,
            q: &q,
        };
        let (fp, hp) = symbolic::<Rb, N, R>(at());
        let (fd_f, fd_h) = central::<Rb, N, R>(at());
        let (du_f, du_h) = dual::<Rb, N, R>(at());
        for (w, e) in worst.iter_mut().zip([
            rel(&fp, &fd_f),
            rel(&hp, &fd_h),
            rel(&fp, &du_f),
            rel(&hp, &du_h),
        ]) {
            *w = w.max(e);
        }
    }
    println!(
        "{}: P = {}, {POSES} poses, worst relative error df/dp vs FD {:.2e}, dh/dp vs FD {:.2e}, \
         df/dp vs dual {:.2e}, dh/dp vs dual {:.2e}",
        <Rb as ParallelRobot<f64, N, R>>::NAME,
        <Rb as ParallelRobot<f64, N, R>>::PARAM_NAMES.len(),
        worst[0],
        worst[1],
        worst[2],
        worst[3]
    );
    assert!(
        worst[0] < 1e-7 && worst[1] < 1e-7,
        "finite differences: {worst:?}"
    );
    assert!(
        worst[2] < 1e-12 && worst[3] < 1e-12,
        "dual numbers: {worst:?}"
    );
    worst
}

/// One `#[test]` running [`battery`] per robot of the table: name, robot, N, R and seed.
macro_rules! batteries {
    ($($test:ident: $robot:ty, $n:literal, $r:literal, seed $seed:literal;)*) => {$(
        #[test]
        fn $test() {
            battery::<$robot, $n, $r>($seed);
        }
    )*};
}

batteries! {
    h4_matches_finite_differences_and_dual_numbers: pkm::robots::h4::Robot, 4, 1, seed 11;
    h4_rich_matches_finite_differences_and_dual_numbers: pkm::robots::h4_rich::Robot, 4, 4, seed 12;
    delta_matches_finite_differences_and_dual_numbers: pkm::robots::delta::Robot, 3, 1, seed 13;
    linear_delta_matches_finite_differences_and_dual_numbers:
        pkm::robots::linear_delta::Robot, 3, 1, seed 14;
    gough_stewart_matches_finite_differences_and_dual_numbers:
        pkm::robots::gough_stewart::Robot, 6, 2, seed 15;
    helical_delta_matches_finite_differences_and_dual_numbers:
        pkm::robots::helical_delta::Robot, 3, 1, seed 16;
    elbow_3rrr_matches_finite_differences_and_dual_numbers:
        pkm::robots::elbow_3rrr::Robot, 3, 1, seed 17;
    tricept_matches_finite_differences_and_dual_numbers:
        pkm::robots::tricept::Robot, 3, 1, seed 18;
    three_prs_matches_finite_differences_and_dual_numbers:
        pkm::robots::three_prs::Robot, 3, 1, seed 19;
}

#[test]
fn h4_parameters_enter_chain_i_only_through_r_minus_d() {
    // The structure the calibration report relies on: dR[i] and dd[i] columns are opposite.
    use pkm::robots::h4;
    let p = h4::Params::<f64>::nominal();
    let mut rng = Rng::new(16);
    let x = pkm_tests::home::<h4::Robot, 4, 1>();
    let (x, q) = near_home::<h4::Robot, 4, 1>(&mut rng, &x);
    let (fp, _) = symbolic::<h4::Robot, 4, 1>(At {
        p: &p,
        x: &x,
        q: &q,
    });
    let slot = |name: String| h4::PARAM_NAMES.iter().position(|n| *n == name).unwrap();
    for i in 1..=4 {
        let (r, d) = (slot(format!("R[{i}]")), slot(format!("d[{i}]")));
        assert!(fp.column(r).norm() > 0.0);
        assert!((fp.column(r) + fp.column(d)).norm() <= 1e-15 * fp.column(r).norm());
    }
}

#[test]
fn typed_form_equals_trait_form_and_wrong_lengths_are_typed_errors() {
    use pkm::robots::h4;
    let p = h4::Params::<f64>::nominal();
    let x = pkm_tests::home::<h4::Robot, 4, 1>();
    let q = <h4::Robot as ParallelRobot<f64, 4, 1>>::ikm(&p, &x).unwrap();
    let (fp, hp) =
        h4::param_jacobians(&p, &h4::Pose::from_vector(&x), &h4::Joints::from_vector(&q));
    let (dfp, dhp) = symbolic::<h4::Robot, 4, 1>(At {
        p: &p,
        x: &x,
        q: &q,
    });
    assert_eq!(fp.as_slice(), dfp.as_slice());
    assert_eq!(hp.as_slice(), dhp.as_slice());
    let slots = h4::PARAM_SLOTS;
    let (mut short, mut ok) = (vec![0.0; 4 * slots - 1], vec![0.0; slots]);
    assert_eq!(
        <h4::Robot as ParallelRobot<f64, 4, 1>>::param_jacobians_into(
            &p, &x, &q, &mut short, &mut ok
        ),
        Err(pkm::Error::Length {
            what: "df_dp",
            expected: 4 * slots,
            found: 4 * slots - 1
        })
    );
    let mut f = vec![0.0; 4 * slots];
    let mut long = vec![0.0; slots + 1];
    assert!(matches!(
        <h4::Robot as ParallelRobot<f64, 4, 1>>::param_jacobians_into(
            &p, &x, &q, &mut f, &mut long
        ),
        Err(pkm::Error::Length { what: "dh_dp", .. })
    ));
    let nan = SVector::<f64, 4>::repeat(f64::NAN);
    assert_eq!(
        <h4::Robot as ParallelRobot<f64, 4, 1>>::param_jacobians_into(
            &p, &nan, &q, &mut f, &mut ok
        ),
        Err(pkm::Error::NonFinite { what: "pose" })
    );
    // The op counts are published.
    assert!(
        h4::OP_COUNTS
            .iter()
            .any(|(name, after, _)| *name == "param_jacobians" && after[1] > 0)
    );
}

#[test]
fn a_model_without_parameters_has_empty_parameter_jacobians() {
    let p = bare::Params::<f64>::nominal();
    let x = bare::Pose::new(-0.2);
    let q = bare::ikm(&p, &x).unwrap();
    let (fp, hp) = bare::param_jacobians(&p, &x, &q);
    assert_eq!(
        (fp.nrows(), fp.ncols(), hp.nrows(), hp.ncols()),
        (1, 0, 0, 0)
    );
    let (mut f, mut h): ([f64; 0], [f64; 0]) = ([], []);
    assert_eq!(
        <bare::Robot as ParallelRobot<f64, 1, 0>>::param_jacobians_into(
            &p,
            &x.to_vector(),
            &q.to_vector(),
            &mut f,
            &mut h
        ),
        Ok(())
    );
}

/// `dx/dp` and the total `dh/dp` at fixed motors against central differences of the FKM and
/// of `h(FKM(q; p), q; p)` over each slot.
fn sensitivities_match_fd<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    seed: u64,
) -> f64 {
    let p = Rb::nominal();
    let home = pkm_tests::home::<Rb, N, R>();
    let mut rng = Rng::new(seed);
    let slots = Rb::PARAM_NAMES.len();
    let config = pkm::fkm::FkmConfig::default();
    let mut worst = 0.0f64;
    for _ in 0..50 {
        let (x, q) = near_home::<Rb, N, R>(&mut rng, &home);
        let (mut dx, mut dh) = zeroed::<Rb, N, R>();
        Rb::param_sensitivities_into(&p, &x, &q, dx.as_mut_slice(), dh.as_mut_slice()).unwrap();
        let (mut fd_x, mut fd_h) = zeroed::<Rb, N, R>();
        for s in 0..slots {
            let v = Rb::param(&p, s).unwrap();
            let step = fd_step(v);
            let at = |value: f64| {
                let mut moved = p.clone();
                Rb::set_param(&mut moved, s, value);
                let pose = pkm::fkm::fkm::<Rb, f64, N, R>(&moved, &q, &x, &config)
                    .unwrap()
                    .pose;
                let r = Rb::rkm(&moved, &pose, &q);
                let h = SVector::<f64, R>::from_fn(|k, _| r[k] / Rb::SENSORS[k].ratio);
                (pose, h)
            };
            let ((xu, hu), (xd, hd)) = (at(v + step), at(v - step));
            fd_x.set_column(s, &((xu - xd) / (2.0 * step)));
            fd_h.set_column(s, &((hu - hd) / (2.0 * step)));
        }
        worst = worst.max(rel(&dx, &fd_x)).max(rel(&dh, &fd_h));
    }
    println!(
        "{}: dx/dp and total dh/dp vs FD of the FKM, worst relative error {worst:.2e}",
        Rb::NAME
    );
    worst
}

#[test]
fn pose_and_reading_sensitivities_match_finite_differences_of_the_fkm() {
    use pkm::robots::*;
    let worst = [
        sensitivities_match_fd::<h4::Robot, 4, 1>(21),
        sensitivities_match_fd::<h4_rich::Robot, 4, 4>(22),
        sensitivities_match_fd::<delta::Robot, 3, 1>(23),
        sensitivities_match_fd::<linear_delta::Robot, 3, 1>(24),
        sensitivities_match_fd::<gough_stewart::Robot, 6, 2>(25),
        sensitivities_match_fd::<helical_delta::Robot, 3, 1>(26),
        sensitivities_match_fd::<elbow_3rrr::Robot, 3, 1>(27),
        sensitivities_match_fd::<tricept::Robot, 3, 1>(28),
        sensitivities_match_fd::<three_prs::Robot, 3, 1>(29),
    ];
    assert!(worst.iter().all(|w| *w < 1e-7), "{worst:?}");
}
