//! The emitted C against the Rust robots, for every robot of `robots/` and the custom-robot
//! example: 10 000 random poses of each robot's test workspace, every output of every
//! function; the statuses of the bad inputs (unreachable, out of range, singular,
//! non-finite, subnormal, huge); and the `float` C against the Rust `f32`.
//!
//! Errors are normwise relative: `max_i |c_i - rust_i| / max_i |rust_i|` per output array, so
//! an entry that cancels to ~0 in both is judged at the scale of its matrix.

use c_backend_tests::ffi::{CMeasuredFkm, CRobot, Failure, status_of};
use nalgebra::{SMatrix, SVector};
use pkm::ParallelRobot;
use pkm::fkm::{FkmConfig, fkm, fkm_measured};
use pkm_tests::Rng;

/// Poses per robot.
const POSES: usize = 10_000;

/// Normwise relative error of `c` (row-major `rows x cols`) against the nalgebra matrix `m`.
fn rel<T: Into<f64> + Copy, const A: usize, const B: usize>(c: &[T], m: &SMatrix<T, A, B>) -> f64 {
    let mut diff = 0.0f64;
    let mut scale = 0.0f64;
    for i in 0..A {
        for j in 0..B {
            let (a, b): (f64, f64) = (c[i * B + j].into(), m[(i, j)].into());
            diff = diff.max((a - b).abs());
            scale = scale.max(b.abs());
        }
    }
    if diff == 0.0 {
        0.0
    } else {
        diff / scale.max(f64::MIN_POSITIVE)
    }
}

thread_local! {
    /// The statuses the Rust side returned on this thread (bit k: status k), so a test of
    /// bad inputs can show which error cases it reached.
    static SEEN: core::cell::Cell<u32> = const { core::cell::Cell::new(0) };
}

/// The worst error of each output, by name.
#[derive(Default)]
struct Worst(Vec<(&'static str, f64)>);

impl Worst {
    fn record(&mut self, name: &'static str, e: f64) {
        match self.0.iter_mut().find(|(n, _)| *n == name) {
            Some((_, w)) => *w = w.max(e),
            None => self.0.push((name, e)),
        }
    }
    fn assert_below(&self, robot: &str, bound: f64) {
        println!("{robot}: {:?}", self.0);
        for (name, e) in &self.0 {
            assert!(
                *e <= bound,
                "{robot}: {name} differs by {e:e} (relative), bound {bound:e}"
            );
        }
    }
}

/// The C status agrees with the Rust result, and a failure left the outputs untouched.
fn same_status<V>(
    robot: &str,
    what: &str,
    rust: &Result<V, pkm::Error>,
    c: &Result<impl Sized, Failure>,
) {
    match (rust, c) {
        (Ok(_), Ok(_)) => {}
        (Err(e), Err(f)) => {
            SEEN.with(|s| s.set(s.get() | 1 << f.error.status.clamp(0, 31)));
            assert_eq!(
                status_of(e),
                Some(f.error.status),
                "{robot} {what}: Rust {e:?}, C {:?}",
                f.error
            );
            assert!(f.untouched, "{robot} {what}: outputs written on failure");
        }
        (Ok(_), Err(f)) => panic!("{robot} {what}: Rust Ok, C {:?}", f.error),
        (Err(e), Ok(_)) => panic!("{robot} {what}: Rust {e:?}, C Ok"),
    }
}

macro_rules! agreement {
    ($name:ident, $rust:path, $n:literal, $r:literal, $sample:expr, $cd:path, $cf:path) => {
        mod $name {
            use super::*;
            type Rb = $rust;
            type Cd = $cd;
            type Cf = $cf;
            const N: usize = $n;
            const R: usize = $r;
            const NAME: &str = stringify!($name);

            fn slots<T: nalgebra::RealField + Copy>(
                p: &<Rb as ParallelRobot<T, N, R>>::Params,
            ) -> Vec<T>
            where
                Rb: ParallelRobot<T, N, R>,
            {
                (0..<Rb as ParallelRobot<T, N, R>>::PARAM_NAMES.len())
                    .map(|k| <Rb as ParallelRobot<T, N, R>>::param(p, k).unwrap_or_else(T::zero))
                    .collect()
            }

            fn sample(rng: &mut Rng) -> SVector<f64, N> {
                ($sample)(rng)
            }

            /// Every output at one configuration, double against f64.
            fn compare(
                p: &<Rb as ParallelRobot<f64, N, R>>::Params,
                ps: &[f64],
                x: &SVector<f64, N>,
                rng: &mut Rng,
                worst: &mut Worst,
            ) {
                let xs = x.as_slice();
                let q = Rb::ikm(p, x);
                let cq = Cd::ikm(ps, xs);
                same_status(NAME, "ikm", &q, &cq);
                let (Ok(q), Ok(cq)) = (q, cq) else { return };
                worst.record("q", rel(&cq[0], &q));
                let qs = q.as_slice();
                worst.record(
                    "f",
                    rel(&Cd::constraints(ps, xs, qs)[0], &Rb::constraints(p, x, &q)),
                );
                let (jx, jq) = Rb::constraint_jacobians(p, x, &q);
                let cj = Cd::constraint_jacobians(ps, xs, qs);
                worst.record("J_x", rel(&cj[0], &jx));
                worst.record("J_q", rel(&cj[1], &jq));
                let jac = Rb::jacobians(p, x, &q);
                let cjac = Cd::jacobians(ps, xs, qs);
                same_status(NAME, "jacobians", &jac, &cjac);
                if let (Ok(jac), Ok(cjac)) = (&jac, &cjac) {
                    worst.record("J", rel(&cjac[2], &jac.j));
                }
                let jinv = pkm::linalg::solve_jacobian(&jq, &jx);
                let cjinv = Cd::inverse_jacobian(ps, xs, qs);
                same_status(NAME, "inverse_jacobian", &jinv, &cjinv);
                if let (Ok(jinv), Ok(c)) = (&jinv, &cjinv) {
                    worst.record("J^-1", rel(&c[0], jinv));
                }
                let fused = Rb::ikm_with_constraint_jacobians(p, x);
                let cfused = Cd::ikm_constraint_jacobians(ps, xs);
                same_status(NAME, "ikm_constraint_jacobians", &fused, &cfused);
                if let (Ok((fq, fjx, fjq)), Ok(c)) = (&fused, &cfused) {
                    worst.record("fused q", rel(&c[0], fq));
                    worst.record("fused J_x", rel(&c[1], fjx));
                    worst.record("fused J_q", rel(&c[2], fjq));
                }
                let r = Rb::rkm(p, x, &q);
                worst.record("r", rel(&Cd::rkm(ps, xs, qs)[0], &r));
                let (hx, hq) = Rb::sensor_jacobians(p, x, &q);
                let ch = Cd::sensor_jacobians(ps, xs, qs);
                worst.record("dh/dx", rel(&ch[0], &hx));
                worst.record("dh/dq", rel(&ch[1], &hq));
                let slots_n = ps.len();
                let mut df = vec![0.0; N * slots_n];
                let mut dh = vec![0.0; R * slots_n];
                let pj = Rb::param_jacobians_into(p, x, &q, &mut df, &mut dh);
                let cpj = Cd::param_jacobians(ps, xs, qs);
                same_status(NAME, "param_jacobians", &pj, &cpj);
                if let (Ok(()), Ok(c)) = (&pj, &cpj) {
                    let df = nalgebra::DMatrix::from_column_slice(N, slots_n, &df);
                    let dh = nalgebra::DMatrix::from_column_slice(R, slots_n, &dh);
                    let d = |c: &[f64], m: &nalgebra::DMatrix<f64>| {
                        let mut diff = 0.0f64;
                        let mut scale = 0.0f64;
                        for i in 0..m.nrows() {
                            for j in 0..m.ncols() {
                                diff = diff.max((c[i * m.ncols() + j] - m[(i, j)]).abs());
                                scale = scale.max(m[(i, j)].abs());
                            }
                        }
                        if diff == 0.0 { 0.0 } else { diff / scale }
                    };
                    worst.record("df/dp", d(&c[0], &df));
                    worst.record("dh/dp", d(&c[1], &dh));
                }
                let tej = Rb::tej(p, x, &q);
                let ctej = Cd::tej(ps, xs, qs);
                same_status(NAME, "tej", &tej, &ctej);
                if let (Ok(t), Ok(c)) = (&tej, &ctej) {
                    worst.record("TEJ motor", rel(&c[0], &t.motor));
                    worst.record("TEJ sensor", rel(&c[1], &t.sensor));
                }
                let eq = SVector::<f64, N>::from_fn(|_, _| 1e-3 * rng.normal());
                let er = SVector::<f64, R>::from_fn(|_, _| 1e-3 * rng.normal());
                let e = Rb::tej_error(p, x, &q, &eq, &er);
                let ce = Cd::tej_error(ps, xs, qs, eq.as_slice(), er.as_slice());
                same_status(NAME, "tej_error", &e, &ce);
                if let (Ok(e), Ok(c)) = (&e, &ce) {
                    worst.record("tej_error", rel(&c[0], e));
                }
                let q_meas = q + eq;
                let r_meas = r + er;
                let step = Rb::control_step(p, x, &q_meas, &r_meas);
                let cstep = Cd::control_step(ps, xs, q_meas.as_slice(), r_meas.as_slice());
                same_status(NAME, "control_step", &step, &cstep);
                if let (Ok(s), Ok(c)) = (&step, &cstep) {
                    worst.record("step q", rel(&c[0], &s.q));
                    worst.record("step r", rel(&c[1], &s.r));
                    worst.record("step e", rel(&c[2], &s.e));
                }
                let start = x + SVector::<f64, N>::from_fn(|_, _| 0.01 * rng.uniform(-1.0, 1.0));
                let sol = fkm::<Rb, f64, N, R>(p, &q, &start, &FkmConfig::default());
                let csol = Cd::fkm(ps, qs, start.as_slice());
                same_status(NAME, "fkm", &sol, &csol);
                if let (Ok(s), Ok((cx, it, res))) = (&sol, &csol) {
                    assert_eq!(s.iterations, *it, "{NAME}: FKM iterations");
                    worst.record("fkm x", rel(cx, &s.pose));
                    // The residual is |f|_inf at a converged pose (~1e-16): absolute.
                    worst.record("fkm residual (abs)", (s.residual - res).abs());
                }
            }

            #[test]
            fn double_agrees_with_f64_at_10000_poses() {
                let p = <Rb as ParallelRobot<f64, N, R>>::nominal();
                let ps = slots::<f64>(&p);
                let mut rng = Rng::new(0xc0de);
                let mut worst = Worst::default();
                for _ in 0..POSES {
                    let x = sample(&mut rng);
                    compare(&p, &ps, &x, &mut rng, &mut worst);
                }
                worst.assert_below(NAME, 1e-12);
            }

            #[test]
            fn double_gives_the_rust_statuses_on_bad_inputs() {
                let p = <Rb as ParallelRobot<f64, N, R>>::nominal();
                let ps = slots::<f64>(&p);
                let mut rng = Rng::new(0xbad);
                let mut worst = Worst::default();
                let extremes = [
                    f64::NAN,
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                    1e300,
                    -1e300,
                    1e-310,
                    f64::MIN_POSITIVE,
                    0.0,
                    10.0,
                    -10.0,
                ];
                for _ in 0..20 {
                    let x0 = sample(&mut rng);
                    for k in 0..N {
                        for v in extremes {
                            let mut x = x0;
                            x[k] = v;
                            compare(&p, &ps, &x, &mut rng, &mut worst);
                            // Inconsistent (x, q) with extreme joints: jacobians, TEJ, FKM.
                            let mut q = x0;
                            q[k] = v;
                            let jac = Rb::jacobians(&p, &x0, &q);
                            same_status(
                                NAME,
                                "jacobians(x, bad q)",
                                &jac,
                                &Cd::jacobians(&ps, x0.as_slice(), q.as_slice()),
                            );
                            let tej = Rb::tej(&p, &x0, &q);
                            same_status(
                                NAME,
                                "tej(x, bad q)",
                                &tej,
                                &Cd::tej(&ps, x0.as_slice(), q.as_slice()),
                            );
                            let sol = fkm::<Rb, f64, N, R>(&p, &q, &x0, &FkmConfig::default());
                            same_status(
                                NAME,
                                "fkm(bad q)",
                                &sol,
                                &Cd::fkm(&ps, q.as_slice(), x0.as_slice()),
                            );
                        }
                    }
                    // Each parameter slot zero, tiny, huge or NaN: singular Jacobians, unreachable
                    // poses, non-finite parameters.
                    for k in 0..ps.len() {
                        for v in [0.0, 1e-9, 1e300, f64::NAN] {
                            let mut pk = p.clone();
                            <Rb as ParallelRobot<f64, N, R>>::set_param(&mut pk, k, v);
                            let pks = slots::<f64>(&pk);
                            compare(&pk, &pks, &x0, &mut rng, &mut worst);
                        }
                        // Ten times nominal: a leg pushed past its joint range (the IKM's status
                        // only; such geometries are too ill-conditioned to compare values).
                        let mut pk = p.clone();
                        <Rb as ParallelRobot<f64, N, R>>::set_param(&mut pk, k, 10.0 * ps[k]);
                        let pks = slots::<f64>(&pk);
                        same_status(
                            NAME,
                            "ikm(10 p)",
                            &Rb::ikm(&pk, &x0),
                            &Cd::ikm(&pks, x0.as_slice()),
                        );
                    }
                    // Every slot zero, and each slot doubled or halved, at the nominal joints of x0:
                    // degenerate and inconsistent Jacobians (Singular where J_x loses rank).
                    if let Ok(q0) = Rb::ikm(&p, &x0) {
                        let mut variants = vec![p.clone()];
                        for k in 0..ps.len() {
                            variants[0] = {
                                let mut z = variants[0].clone();
                                <Rb as ParallelRobot<f64, N, R>>::set_param(&mut z, k, 0.0);
                                z
                            };
                        }
                        for k in 0..ps.len() {
                            for f in [0.5, 2.0] {
                                let mut v = p.clone();
                                <Rb as ParallelRobot<f64, N, R>>::set_param(&mut v, k, f * ps[k]);
                                variants.push(v);
                            }
                        }
                        for v in &variants {
                            let vs = slots::<f64>(v);
                            let (xs, qs) = (x0.as_slice(), q0.as_slice());
                            same_status(
                                NAME,
                                "jacobians(degenerate)",
                                &Rb::jacobians(v, &x0, &q0),
                                &Cd::jacobians(&vs, xs, qs),
                            );
                            same_status(
                                NAME,
                                "tej(degenerate)",
                                &Rb::tej(v, &x0, &q0),
                                &Cd::tej(&vs, xs, qs),
                            );
                            let eq = SVector::<f64, N>::zeros();
                            let er = SVector::<f64, R>::zeros();
                            same_status(
                                NAME,
                                "tej_error(degenerate)",
                                &Rb::tej_error(v, &x0, &q0, &eq, &er),
                                &Cd::tej_error(&vs, xs, qs, eq.as_slice(), er.as_slice()),
                            );
                        }
                    }
                    // Far starts of the FKM (other assembly modes, no convergence, singular steps).
                    if let Ok(q) = Rb::ikm(&p, &x0) {
                        for _ in 0..5 {
                            let start =
                                x0 + SVector::<f64, N>::from_fn(|_, _| rng.uniform(-0.5, 0.5));
                            let sol = fkm::<Rb, f64, N, R>(&p, &q, &start, &FkmConfig::default());
                            let csol = Cd::fkm(&ps, q.as_slice(), start.as_slice());
                            same_status(NAME, "fkm(far start)", &sol, &csol);
                            if let (Ok(s), Ok((_, it, _))) = (&sol, &csol) {
                                assert_eq!(s.iterations, *it);
                            }
                        }
                    }
                }
                // Where both succeed on these inputs, they agree as well.
                worst.assert_below(NAME, 1e-12);
                let seen = SEEN.with(|s| s.get());
                println!("{NAME}: statuses reached (bit k = status k): {seen:#b}");
                // Unreachable, singular and non-finite cases were all exercised.
                for status in [1, 2, 3] {
                    assert!(
                        seen & 1 << status != 0,
                        "{NAME}: status {status} never reached"
                    );
                }
            }

            /// `float` against the Rust `f32`. The IKM, closures, Jacobians, readings and
            /// parameter Jacobians are the same f32 operations in the same order on both sides
            /// (the same programs, no contraction, the same libm float functions), so they
            /// agree to a few ulp of f32 (bound 8 eps = 1e-6, covering a libm that rounds its
            /// sinf/cosf/atanf differently from the one Rust calls; measured: 0, bit-identical).
            /// What follows a linear solve (J, TEJ, the step's e) is computed by the Rust f32 fast path (cofactor
            /// or bounded LU) and by the C separate-calls path: two backward-stable
            /// eliminations, whose results differ by at most about kappa(J_x) eps_f32 relative;
            /// at the workspace's kappa (<= ~1e2 here) that is about 1e-5 (measured: at most 8e-6
            /// over the six robots), bound 1e-3.
            #[test]
            fn float_agrees_with_f32() {
                let p32 = <Rb as ParallelRobot<f32, N, R>>::nominal();
                let ps = slots::<f32>(&p32);
                let mut rng = Rng::new(0xf32);
                let mut exact = Worst::default();
                let mut solved = Worst::default();
                for _ in 0..POSES / 10 {
                    let x: SVector<f32, N> = sample(&mut rng).cast();
                    let xs = x.as_slice();
                    let q = <Rb as ParallelRobot<f32, N, R>>::ikm(&p32, &x);
                    let cq = Cf::ikm(&ps, xs);
                    same_status(NAME, "f32 ikm", &q, &cq);
                    let (Ok(q), Ok(cq)) = (q, cq) else { continue };
                    let qs = q.as_slice();
                    exact.record("q", rel(&cq[0], &q));
                    let (jx, jq) =
                        <Rb as ParallelRobot<f32, N, R>>::constraint_jacobians(&p32, &x, &q);
                    let cj = Cf::constraint_jacobians(&ps, xs, qs);
                    exact.record("J_x", rel(&cj[0], &jx));
                    exact.record("J_q", rel(&cj[1], &jq));
                    exact.record(
                        "r",
                        rel(
                            &Cf::rkm(&ps, xs, qs)[0],
                            &<Rb as ParallelRobot<f32, N, R>>::rkm(&p32, &x, &q),
                        ),
                    );
                    let (hx, hq) = <Rb as ParallelRobot<f32, N, R>>::sensor_jacobians(&p32, &x, &q);
                    let ch = Cf::sensor_jacobians(&ps, xs, qs);
                    exact.record("dh/dx", rel(&ch[0], &hx));
                    exact.record("dh/dq", rel(&ch[1], &hq));
                    if let (Ok(j), Ok(c)) = (
                        <Rb as ParallelRobot<f32, N, R>>::jacobians(&p32, &x, &q),
                        Cf::jacobians(&ps, xs, qs),
                    ) {
                        solved.record("J", rel(&c[2], &j.j));
                    }
                    if let (Ok(t), Ok(c)) = (
                        <Rb as ParallelRobot<f32, N, R>>::tej(&p32, &x, &q),
                        Cf::tej(&ps, xs, qs),
                    ) {
                        solved.record("TEJ motor", rel(&c[0], &t.motor));
                        solved.record("TEJ sensor", rel(&c[1], &t.sensor));
                    }
                    let eq = SVector::<f32, N>::from_fn(|_, _| (1e-3 * rng.normal()) as f32);
                    let er = SVector::<f32, R>::from_fn(|_, _| (1e-3 * rng.normal()) as f32);
                    let r = <Rb as ParallelRobot<f32, N, R>>::rkm(&p32, &x, &q);
                    let (qm, rm) = (q + eq, r + er);
                    if let (Ok(s), Ok(c)) = (
                        <Rb as ParallelRobot<f32, N, R>>::control_step(&p32, &x, &qm, &rm),
                        Cf::control_step(&ps, xs, qm.as_slice(), rm.as_slice()),
                    ) {
                        exact.record("step q", rel(&c[0], &s.q));
                        exact.record("step r", rel(&c[1], &s.r));
                        solved.record("step e", rel(&c[2], &s.e));
                    }
                }
                exact.assert_below(NAME, 1e-6);
                solved.assert_below(NAME, 1e-3);
            }
        }
    };
}

fn five_bar_pose(rng: &mut Rng) -> SVector<f64, 2> {
    SVector::<f64, 2>::new(rng.uniform(-0.05, 0.05), rng.uniform(0.12, 0.2))
}

agreement!(
    h4,
    pkm::robots::h4::Robot,
    4,
    1,
    pkm_tests::registry::H4.sample,
    c_backend_tests::robots::h4_d::Robot,
    c_backend_tests::robots::h4_f::Robot
);
agreement!(
    h4_rich,
    pkm::robots::h4_rich::Robot,
    4,
    4,
    pkm_tests::registry::H4_RICH.sample,
    c_backend_tests::robots::h4_rich_d::Robot,
    c_backend_tests::robots::h4_rich_f::Robot
);
agreement!(
    delta,
    pkm::robots::delta::Robot,
    3,
    1,
    pkm_tests::registry::DELTA.sample,
    c_backend_tests::robots::delta_d::Robot,
    c_backend_tests::robots::delta_f::Robot
);
agreement!(
    linear_delta,
    pkm::robots::linear_delta::Robot,
    3,
    1,
    pkm_tests::registry::LINEAR_DELTA.sample,
    c_backend_tests::robots::linear_delta_d::Robot,
    c_backend_tests::robots::linear_delta_f::Robot
);
agreement!(
    gough_stewart,
    pkm::robots::gough_stewart::Robot,
    6,
    2,
    pkm_tests::registry::GOUGH_STEWART.sample,
    c_backend_tests::robots::gough_stewart_d::Robot,
    c_backend_tests::robots::gough_stewart_f::Robot
);
agreement!(
    helical_delta,
    pkm::robots::helical_delta::Robot,
    3,
    1,
    pkm_tests::registry::HELICAL_DELTA.sample,
    c_backend_tests::robots::helical_delta_d::Robot,
    c_backend_tests::robots::helical_delta_f::Robot
);
agreement!(
    elbow_3rrr,
    pkm::robots::elbow_3rrr::Robot,
    3,
    1,
    pkm_tests::registry::ELBOW_3RRR.sample,
    c_backend_tests::robots::elbow_3rrr_d::Robot,
    c_backend_tests::robots::elbow_3rrr_f::Robot
);
agreement!(
    tricept,
    pkm::robots::tricept::Robot,
    3,
    1,
    pkm_tests::registry::TRICEPT.sample,
    c_backend_tests::robots::tricept_d::Robot,
    c_backend_tests::robots::tricept_f::Robot
);
agreement!(
    three_prs,
    pkm::robots::three_prs::Robot,
    3,
    1,
    pkm_tests::registry::THREE_PRS.sample,
    c_backend_tests::robots::three_prs_d::Robot,
    c_backend_tests::robots::three_prs_f::Robot
);
agreement!(
    five_bar,
    custom_robot::my_robot::Robot,
    2,
    1,
    five_bar_pose,
    c_backend_tests::robots::five_bar_d::Robot,
    c_backend_tests::robots::five_bar_f::Robot
);

/// The dynamics (mass matrix, inverse dynamics) of the robots with inertial data, at 10 000
/// configurations with random joint rates and accelerations, and their statuses at extreme
/// rates and accelerations.
macro_rules! dynamics_agreement {
    ($name:ident, $rust:path, $n:literal, $r:literal, $sample:expr, $cd:path) => {
        mod $name {
            use super::*;
            use c_backend_tests::ffi::CDynamics;
            use pkm::RobotDynamics;
            type Rb = $rust;
            type Cd = $cd;
            const N: usize = $n;
            const R: usize = $r;
            const NAME: &str = concat!(stringify!($name), " dynamics");

            #[test]
            fn double_dynamics_agree_with_f64_at_10000_poses() {
                let p = <Rb as ParallelRobot<f64, N, R>>::nominal();
                let ps: Vec<f64> = (0..<Rb as ParallelRobot<f64, N, R>>::PARAM_NAMES.len())
                    .map(|k| <Rb as ParallelRobot<f64, N, R>>::param(&p, k).unwrap_or_default())
                    .collect();
                let mut rng = Rng::new(0xd1a);
                let mut worst = Worst::default();
                let extremes = [f64::NAN, f64::INFINITY, 1e300, 1e-310];
                for k in 0..POSES {
                    let x: SVector<f64, N> = ($sample)(&mut rng);
                    let Ok(q) = Rb::ikm(&p, &x) else { continue };
                    let mut qd = SVector::<f64, N>::from_fn(|_, _| 0.5 * rng.normal());
                    let mut qdd = SVector::<f64, N>::from_fn(|_, _| 2.0 * rng.normal());
                    if k % 100 == 0 {
                        // Now and then an extreme rate or acceleration: the statuses.
                        let v = extremes[(k / 100) % extremes.len()];
                        if k % 200 == 0 { qd[0] = v } else { qdd[0] = v }
                    }
                    let (xs, qs) = (x.as_slice(), q.as_slice());
                    let m = <Rb as RobotDynamics<f64, N, R>>::mass_matrix(&p, &x, &q);
                    let cm = Cd::mass_matrix(&ps, xs, qs);
                    same_status(NAME, "mass_matrix", &m, &cm);
                    if let (Ok(m), Ok(c)) = (&m, &cm) {
                        worst.record("M", rel(&c[0], m));
                    }
                    let tau =
                        <Rb as RobotDynamics<f64, N, R>>::inverse_dynamics(&p, &x, &q, &qd, &qdd);
                    let ctau = Cd::inverse_dynamics(&ps, xs, qs, qd.as_slice(), qdd.as_slice());
                    same_status(NAME, "inverse_dynamics", &tau, &ctau);
                    if let (Ok(t), Ok(c)) = (&tau, &ctau) {
                        worst.record("tau", rel(&c[0], t));
                    }
                }
                worst.assert_below(NAME, 1e-12);
            }
        }
    };
}

mod dynamics {
    use super::*;
    dynamics_agreement!(
        h4,
        pkm::robots::h4::Robot,
        4,
        1,
        pkm_tests::registry::H4.sample,
        c_backend_tests::robots::h4_d::Robot
    );
    dynamics_agreement!(
        delta,
        pkm::robots::delta::Robot,
        3,
        1,
        pkm_tests::registry::DELTA.sample,
        c_backend_tests::robots::delta_d::Robot
    );
    dynamics_agreement!(
        gough_stewart,
        pkm::robots::gough_stewart::Robot,
        6,
        2,
        pkm_tests::registry::GOUGH_STEWART.sample,
        c_backend_tests::robots::gough_stewart_d::Robot
    );
}

/// `NAME_fkm_measured` (theta from the gripper reading, the translation from three chains)
/// against `pkm::fkm::fkm_measured`, double against f64 at 10 000 poses of `Rb`, with noisy
/// motors and readings so that the fourth chain misses and the margins decide; then a NaN
/// reading and joints no pose has, with the Rust statuses.
fn measured_agrees<Rb, Cd, const R: usize>(name: &str)
where
    Rb: ParallelRobot<f64, 4, R>,
    Cd: CMeasuredFkm<Real = f64>,
{
    let p = Rb::nominal();
    let ps: Vec<f64> = (0..Rb::PARAM_NAMES.len())
        .map(|k| Rb::param(&p, k).unwrap_or(0.0))
        .collect();
    let cfg = FkmConfig::default();
    let mut rng = Rng::new(0x3ea5);
    let (mut worst_x, mut worst_residual, mut compared) = (0.0f64, 0.0f64, 0);
    for _ in 0..POSES {
        let x = pkm_tests::registry::h4_pose(&mut rng);
        let Ok(q) = Rb::ikm(&p, &x) else { continue };
        let q = q + SVector::<f64, 4>::from_fn(|_, _| rng.uniform(-2e-4, 2e-4));
        let r = Rb::rkm(&p, &x, &q) + SVector::<f64, R>::from_fn(|_, _| rng.uniform(-1e-4, 1e-4));
        let start = x + SVector::<f64, 4>::from_fn(|_, _| 0.01 * rng.uniform(-1.0, 1.0));
        let sol = fkm_measured::<Rb, f64, 4, R>(&p, &q, &r, &start, &cfg);
        let c = Cd::fkm_measured(&ps, q.as_slice(), r.as_slice(), start.as_slice());
        same_status(name, "fkm_measured", &sol, &c);
        if let (Ok(s), Ok((cx, iterations, residual))) = (&sol, &c) {
            assert_eq!(*iterations, 0, "{name}: the closed form");
            worst_x = worst_x.max(rel(cx, &s.pose));
            worst_residual = worst_residual.max((s.residual - residual).abs());
            compared += 1;
        }
    }
    println!(
        "{name} fkm_measured: {compared} poses, pose {worst_x:.2e} (relative), residual {worst_residual:.2e} (abs)"
    );
    assert!(compared > POSES / 2, "{name}: {compared} poses compared");
    assert!(worst_x <= 1e-12, "{name}: pose {worst_x:e}");
    assert!(
        worst_residual <= 1e-12,
        "{name}: residual {worst_residual:e}"
    );
    let x = nalgebra::Vector4::new(0.02, -0.03, -0.42, 0.1);
    let q = Rb::ikm(&p, &x).expect("reachable");
    let r = Rb::rkm(&p, &x, &q);
    let mut nan = r;
    nan[0] = f64::NAN;
    let far = q.map(|v| v + 3.0);
    for (what, q, r) in [("NaN reading", q, nan), ("joints no pose has", far, r)] {
        let sol = fkm_measured::<Rb, f64, 4, R>(&p, &q, &r, &x, &cfg);
        let c = Cd::fkm_measured(&ps, q.as_slice(), r.as_slice(), x.as_slice());
        assert!(sol.is_err(), "{name} {what}: {sol:?}");
        same_status(name, what, &sol, &c);
    }
}

#[test]
fn h4_measured_theta_agrees_with_the_rust() {
    measured_agrees::<pkm::robots::h4::Robot, c_backend_tests::robots::h4_d::Robot, 1>("h4");
    measured_agrees::<pkm::robots::h4_rich::Robot, c_backend_tests::robots::h4_rich_d::Robot, 4>(
        "h4_rich",
    );
}

/// Newton at poses on a declared bound (the H4's theta at +-45 deg): it converges a rounding
/// error off the bound on either side, and both the Rust and the C put such a coordinate on
/// the bound before the range check, so every pose is found, the same in both.
#[test]
fn h4_newton_on_a_bound_agrees_with_the_rust() {
    type Rb = pkm::robots::h4::Robot;
    type Cd = c_backend_tests::robots::h4_d::Robot;
    let p = <Rb as ParallelRobot<f64, 4, 1>>::nominal();
    let ps: Vec<f64> = (0..<Rb as ParallelRobot<f64, 4, 1>>::PARAM_NAMES.len())
        .map(|k| <Rb as ParallelRobot<f64, 4, 1>>::param(&p, k).unwrap_or(0.0))
        .collect();
    let mut rng = Rng::new(0xb0d);
    let bound = 45f64.to_radians();
    let mut found = 0;
    for k in 0..500 {
        let theta = if k % 2 == 0 { bound } else { -bound };
        let x = nalgebra::Vector4::new(
            rng.uniform(-0.05, 0.05),
            rng.uniform(-0.05, 0.05),
            rng.uniform(-0.45, -0.35),
            theta,
        );
        let Ok(q) = <Rb as ParallelRobot<f64, 4, 1>>::ikm(&p, &x) else {
            continue;
        };
        let start = x + SVector::<f64, 4>::from_fn(|_, _| 0.005 * rng.uniform(-1.0, 1.0));
        let sol = fkm::<Rb, f64, 4, 1>(&p, &q, &start, &FkmConfig::default())
            .unwrap_or_else(|e| panic!("{x:?}: {e}"));
        assert!((sol.pose - x).amax() <= 1e-12 && sol.pose[3].abs() <= bound);
        let (cx, iterations, _) =
            Cd::fkm(&ps, q.as_slice(), start.as_slice()).unwrap_or_else(|f| panic!("{x:?}: {f:?}"));
        assert_eq!(iterations, sol.iterations);
        assert!(rel(&cx, &sol.pose) <= 1e-12);
        found += 1;
    }
    assert!(found > 400, "{found}");
}

/// The float C `NAME_fkm_measured` against the Rust f32 at 1 000 exact H4 poses: the same
/// statuses, the pose within 1e-6 (relative), the bound of the other float programs.
#[test]
fn h4_float_measured_theta_agrees_with_f32() {
    type Rb = pkm::robots::h4::Robot;
    type Cf = c_backend_tests::robots::h4_f::Robot;
    let p = <Rb as ParallelRobot<f32, 4, 1>>::nominal();
    let ps: Vec<f32> = (0..<Rb as ParallelRobot<f32, 4, 1>>::PARAM_NAMES.len())
        .map(|k| <Rb as ParallelRobot<f32, 4, 1>>::param(&p, k).unwrap_or(0.0))
        .collect();
    let cfg = FkmConfig::<f32>::default();
    let mut rng = Rng::new(0xf4);
    let (mut worst, mut compared) = (0.0f64, 0);
    for _ in 0..POSES / 10 {
        let x: SVector<f32, 4> = pkm_tests::registry::h4_pose(&mut rng).cast();
        let Ok(q) = <Rb as ParallelRobot<f32, 4, 1>>::ikm(&p, &x) else {
            continue;
        };
        let r = <Rb as ParallelRobot<f32, 4, 1>>::rkm(&p, &x, &q);
        let sol = fkm_measured::<Rb, f32, 4, 1>(&p, &q, &r, &x, &cfg);
        let c = Cf::fkm_measured(&ps, q.as_slice(), r.as_slice(), x.as_slice());
        same_status("h4 f32", "fkm_measured", &sol, &c);
        if let (Ok(s), Ok((cx, _, _))) = (&sol, &c) {
            worst = worst.max(rel(cx, &s.pose));
            compared += 1;
        }
    }
    println!("h4 f32 fkm_measured: {compared} poses, pose {worst:.2e} (relative)");
    assert!(compared > POSES / 20, "{compared}");
    assert!(worst <= 1e-6, "{worst:e}");
}

/// The 3-PRS head's dependent coordinates (x, y, psi) in C (double) against the Rust module's,
/// at the agreement's poses and at poses whose solve fails (an unknown outside its declared
/// range): the same statuses, the values within 1e-12 (absolute, m and rad).
#[test]
fn three_prs_dependent_coordinates_agree() {
    use c_backend_tests::robots::three_prs_d_dependent::dependent_coordinates;
    use pkm::robots::three_prs;
    type Rb = three_prs::Robot;
    let p = <Rb as ParallelRobot<f64, 3, 1>>::nominal();
    let mut ps = [0.0; 9];
    for (k, v) in ps.iter_mut().enumerate() {
        *v = <Rb as ParallelRobot<f64, 3, 1>>::param(&p, k).unwrap_or(0.0);
    }
    let mut rng = Rng::new(0xd3);
    let (mut worst, mut solved, mut refused) = (0.0f64, 0, 0);
    for k in 0..POSES {
        // One pose in ten tilted past the workspace: psi leaves its +-20 deg.
        let mut x = (pkm_tests::registry::THREE_PRS.sample)(&mut rng);
        if k % 10 == 0 {
            x[1] = rng.uniform(1.2, 1.5);
            x[2] = rng.uniform(1.2, 1.5);
        }
        let rust = three_prs::dependent_coordinates(&p, &three_prs::Pose::from_vector(&x));
        let (status, c, _) = dependent_coordinates(&ps, &[x[0], x[1], x[2]]);
        let want = rust.as_ref().map_err(status_of);
        match (want, status) {
            (Ok(d), 0) => {
                worst = (0..3).map(|i| (c[i] - d[i]).abs()).fold(worst, f64::max);
                solved += 1;
            }
            (Err(Some(s)), c_status) if s == c_status => refused += 1,
            (want, c_status) => panic!("pose {x}: Rust {want:?}, C status {c_status}"),
        }
    }
    println!(
        "three_prs dependent coordinates: {solved} solved, {refused} refused alike, worst {worst:.2e}"
    );
    assert!(solved > POSES / 2 && refused > 0, "{solved} {refused}");
    assert!(worst <= 1e-12, "{worst:e}");
}
