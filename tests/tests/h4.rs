//! H4 numeric acceptance battery: one test per acceptance item.
//!
//! Geometry and reference values: docs/h4.md §2 (equations), §3.2 (proposed dimensions) and
//! §3.3 (reference numbers, first computed with an independent numpy implementation).
//! Everything is SI (m, rad). Every random battery uses the seeded [`Rng`] and prints its
//! worst error so it can be quoted (`cargo test -p pkm-tests --test h4 -- --nocapture`).

use nalgebra::{DMatrix, Matrix4, SMatrix, SVector, Vector3, Vector4};
use num_dual::Dual64;
use pkm::robots::h4;
use pkm::{Error, ParallelRobot};
use pkm_tests::{
    FiniteDifferences, Rng, Worst, central_diff, max_abs_diff, pinv_extended, rel_err,
};

type V4 = Vector4<f64>;
type M4 = Matrix4<f64>;
type H4 = h4::Robot;

fn nominal() -> h4::Params<f64> {
    h4::Params::nominal()
}

fn pose(v: [f64; 4]) -> h4::Pose<f64> {
    h4::Pose::new(v[0], v[1], v[2], v[3])
}

fn ikm_v(p: &h4::Params<f64>, x: &V4) -> V4 {
    <H4 as ParallelRobot<f64, 4, 1>>::ikm(p, x).expect("pose in the workspace is reachable")
}

fn jac_v(p: &h4::Params<f64>, x: &V4, q: &V4) -> pkm::Jacobians<f64, 4> {
    <H4 as ParallelRobot<f64, 4, 1>>::jacobians(p, x, q).expect("regular pose")
}

// ---------------------------------------------------------------------------------------------
// Independent H4 geometry, written from docs/h4.md §2.1-2.3 and the §3.2 values (not from the
// generated code).

/// l, L, R_i, d, h of docs/h4.md §3.2 (m).
const L_ARM: f64 = 0.300;
const L_FOREARM: f64 = 0.550;
const R_MOTOR: [f64; 4] = [0.260, 0.260, 0.200, 0.200];
const D_ATTACH: f64 = 0.050;
const H_HALF: f64 = 0.060;
/// Axial motor offsets s_i (§2.2).
const S_AXIAL: [f64; 4] = [0.0, 0.0, 0.06, -0.06];

/// a_i = (cos alpha_i, sin alpha_i, 0), alpha = (0, pi, 3pi/2, 3pi/2) (§2.1).
fn a_dir(i: usize) -> Vector3<f64> {
    let alpha = [
        0.0,
        std::f64::consts::PI,
        1.5 * std::f64::consts::PI,
        1.5 * std::f64::consts::PI,
    ][i];
    Vector3::new(alpha.cos(), alpha.sin(), 0.0)
}

/// Motor axis u_i: +u_y, -u_y, +u_x, +u_x (§2.1 table).
fn u_axis(i: usize) -> Vector3<f64> {
    [Vector3::y(), -Vector3::y(), Vector3::x(), Vector3::x()][i]
}

/// Motor centre P_i = R_i a_i + s_i u_i.
fn motor(i: usize) -> Vector3<f64> {
    R_MOTOR[i] * a_dir(i) + S_AXIAL[i] * u_axis(i)
}

/// Elbow B_i = P_i + l (cos q a_i - sin q u_z).
fn elbow(i: usize, q: f64) -> Vector3<f64> {
    motor(i) + L_ARM * (q.cos() * a_dir(i) - q.sin() * Vector3::z())
}

/// Nacelle attachment A_i = D + n_k(i)(theta) + d a_i, chains 1, 3 on C1 and 2, 4 on C2.
fn attachment(i: usize, x: &[f64; 4]) -> Vector3<f64> {
    let n_c1 = H_HALF * Vector3::new(x[3].cos(), x[3].sin(), 0.0);
    let on_c1 = [true, false, true, false][i];
    let n = if on_c1 { n_c1 } else { -n_c1 };
    Vector3::new(x[0], x[1], x[2]) + n + D_ATTACH * a_dir(i)
}

// ---------------------------------------------------------------------------------------------

/// Item 1: loop closure of the generated IKM, checked with the independent geometry.
#[test]
fn closure_residuals_below_1e9_m_on_2000_poses() {
    // The nominal parameters are those of docs/h4.md §3.2 (so the independent model applies).
    let p = nominal();
    assert_eq!(p.l, [L_ARM; 4]);
    assert_eq!(p.L, [L_FOREARM; 4]);
    assert_eq!(p.R, R_MOTOR);
    assert_eq!(p.d, [D_ATTACH; 4]);
    assert_eq!(p.h, H_HALF);

    let mut rng = Rng::new(1);
    let (mut worst, mut min_knee) = (0.0f64, f64::INFINITY);
    let n = 2000;
    for _ in 0..n {
        let x = rng.h4_pose();
        let q = h4::ikm(&p, &pose(x)).expect("reachable").to_vector();
        for i in 0..4 {
            let a = attachment(i, &x);
            let b = elbow(i, q[i]);
            let res = ((a - b).norm() - L_FOREARM).abs();
            worst = worst.max(res);
            assert!(
                res < 1e-9,
                "pose {x:?} chain {}: | |A-B| - L | = {res:e} m",
                i + 1
            );
            // Knee-out branch: (p_i x w_i) . u_i > 0 with p_i = B_i - P_i, w_i = A_i - P_i.
            let pm = motor(i);
            let knee = (b - pm).cross(&(a - pm)).dot(&u_axis(i));
            min_knee = min_knee.min(knee);
            assert!(
                knee > 0.0,
                "pose {x:?} chain {}: knee-in branch ({knee:e})",
                i + 1
            );
        }
    }
    println!(
        "closure: {n} poses, max | |A_i - B_i| - L | = {worst:.3e} m, \
         min (p x w).u = {min_knee:.4e} m^2"
    );
}

/// Item 2: the reference values of docs/h4.md §3.3.
#[test]
fn reference_values_of_h4_model_3_3() {
    let p = nominal();

    // Home (0, 0, -0.4, 0): q = 0.241461 rad on every chain.
    let home = [0.0, 0.0, -0.4, 0.0];
    let q = h4::ikm(&p, &pose(home)).unwrap().to_vector();
    for i in 0..4 {
        assert!(
            (q[i] - 0.241461).abs() < 1e-6,
            "home q{} = {:.9} rad, expected 0.241461",
            i + 1,
            q[i]
        );
    }
    let a1 = attachment(0, &home);
    let b1 = elbow(0, q[0]);
    assert!(
        (a1 - Vector3::new(0.110, 0.0, -0.400)).amax() < 1e-6,
        "A_1 = {a1:?}"
    );
    assert!(
        (b1 - Vector3::new(0.551297, 0.0, -0.071736)).amax() < 1e-6,
        "B_1 = {b1:?}"
    );

    // x_i = (0, 0, -0.5, 0): 27.7434 deg on every chain.
    let qi = h4::ikm(&p, &pose([0.0, 0.0, -0.5, 0.0]))
        .unwrap()
        .to_vector();
    for i in 0..4 {
        let deg = qi[i].to_degrees();
        assert!(
            (deg - 27.7434).abs() < 1e-4,
            "x_i q{} = {deg:.6} deg",
            i + 1
        );
    }

    // x_f = (0.1, -0.1, -0.4, 0.2).
    let xf = [0.1, -0.1, -0.4, 0.2];
    let qf = h4::ikm(&p, &pose(xf)).unwrap().to_vector();
    let want = [-2.7317, 36.8090, -0.4184, -4.3074];
    for i in 0..4 {
        let deg = qf[i].to_degrees();
        assert!(
            (deg - want[i]).abs() < 1e-4,
            "x_f q{} = {deg:.6} deg, expected {}",
            i + 1,
            want[i]
        );
    }

    println!(
        "reference: home q = {:.9?} rad, B_1 = {:.9?} m; x_i q = {:.6?} deg; x_f q = {:.6?} deg",
        q.as_slice(),
        b1.as_slice(),
        qi.map(f64::to_degrees).as_slice(),
        qf.map(f64::to_degrees).as_slice()
    );

    // Row 4 of J (d theta / d q), printed to 2 decimals: half a unit of the last digit.
    let row4 = |x: [f64; 4], q: &V4| {
        let j = jac_v(&p, &pose(x).to_vector(), q).j;
        [j[(3, 0)], j[(3, 1)], j[(3, 2)], j[(3, 3)]]
    };
    for (name, x, q, want) in [
        ("home", home, q, [0.0, 0.0, 2.40, -2.40]),
        ("x_f", xf, qf, [0.18, 0.20, 2.99, -3.08]),
    ] {
        let got = row4(x, &q);
        println!("row 4 of J at {name}: {got:.5?} (docs/h4.md: {want:?})");
        for k in 0..4 {
            assert!(
                (got[k] - want[k]).abs() <= 0.005,
                "{name}: J[4,{}] = {:.6}, expected {}",
                k + 1,
                got[k],
                want[k]
            );
        }
    }
}

/// Item 3: every generated Jacobian against central differences, step 1e-6 (m or rad).
#[test]
fn jacobians_against_central_differences() {
    const STEP: f64 = 1e-6;
    const POSES: usize = 200;
    let p = nominal();
    let mut rng = Rng::new(3);
    let mut worst = Worst::default();
    assert_eq!(h4::SENSORS[0].ratio, 4.0);
    for _ in 0..POSES {
        let x = pose(rng.h4_pose()).to_vector();
        let q = ikm_v(&p, &x);
        let jac = jac_v(&p, &x, &q);

        // Central differences: d(ikm)/dx, df/dx, df/dq and d(h(x, ikm(x)))/dx (h = r / 4).
        let fd = FiniteDifferences::<H4, 4, 1> { p: &p, step: STEP };
        let dq_dx = fd.ikm(&x);
        let f = |x: &V4, q: &V4| <H4 as ParallelRobot<f64, 4, 1>>::constraints(&p, x, q);
        let (df_dx, df_dq) = (
            central_diff(&x, STEP, |x| f(x, &q)),
            central_diff(&q, STEP, |q| f(&x, q)),
        );
        let dh_dx = fd.sensor_along_closure(&x);

        // (a) J^-1, both as the inverse of j and as J_q^-1 J_x.
        let jinv = jac.j.try_inverse().expect("J invertible");
        let jqjx = jac.jq.try_inverse().expect("J_q invertible") * jac.jx;
        worst.record("J^-1", rel_err(&jinv, &dq_dx));
        worst.record("J_q^-1 J_x", rel_err(&jqjx, &dq_dx));
        // (b) J_x = df/dx, J_q = -df/dq.
        worst.record("J_x", rel_err(&jac.jx, &df_dx));
        worst.record("J_q", rel_err(&jac.jq, &(-df_dq)));
        // (c) H J^-1 = d/dx h(x, ikm(x)).
        let hs = <H4 as ParallelRobot<f64, 4, 1>>::sensor_jacobian(&p, &x, &q).unwrap();
        worst.record("H J^-1", rel_err(&(hs * jinv), &dh_dx));
    }
    let title =
        format!("central differences (h = {STEP:e}, {POSES} poses), max relative Frobenius error");
    worst.report_below(&title, 1e-6);
}

/// Item 4: forward-mode automatic differentiation (num-dual `Dual64`) through the generated
/// generic code, against the f64 Jacobians.
#[test]
fn dual_number_oracle_agrees_to_1e_12() {
    const POSES: usize = 100;
    let p = nominal();
    let pd = h4::Params::<Dual64>::from_array(&p.to_array().map(Dual64::from_re));
    let seed = |v: &V4, j: Option<usize>| {
        SVector::<Dual64, 4>::from_fn(|i, _| {
            let d = Dual64::from_re(v[i]);
            if Some(i) == j { d.derivative() } else { d }
        })
    };
    let eps = |v: &SVector<Dual64, 4>| V4::from_fn(|i, _| v[i].eps);
    let col_err = |got: &V4, want: &V4| (got - want).norm() / want.norm();
    let mut rng = Rng::new(4);
    let mut worst = Worst::default();
    for _ in 0..POSES {
        let x = pose(rng.h4_pose()).to_vector();
        let q = ikm_v(&p, &x);
        let jac = jac_v(&p, &x, &q);
        let jqjx = jac.jq.try_inverse().unwrap() * jac.jx;
        let jinv = jac.j.try_inverse().unwrap();
        let (hx, hq) = <H4 as ParallelRobot<f64, 4, 1>>::sensor_jacobians(&p, &x, &q);
        for j in 0..4 {
            let xd = seed(&x, Some(j));
            let qd = seed(&q, Some(j));
            let (xr, qr) = (seed(&x, None), seed(&q, None));

            // d ikm / d x_j against column j of J^-1.
            let dq = <H4 as ParallelRobot<Dual64, 4, 1>>::ikm(&pd, &xd).unwrap();
            let re = V4::from_fn(|i, _| dq[i].re);
            assert!((re - q).amax() < 1e-15, "real part of dual IKM differs");
            worst.record(
                "dikm/dx vs J_q^-1 J_x",
                col_err(&eps(&dq), &jqjx.column(j).into_owned()),
            );
            worst.record(
                "dikm/dx vs inv(J)",
                col_err(&eps(&dq), &jinv.column(j).into_owned()),
            );

            // df/dx_j = column j of J_x, -df/dq_j = column j of J_q.
            let fx = <H4 as ParallelRobot<Dual64, 4, 1>>::constraints(&pd, &xd, &qr);
            worst.record("J_x", col_err(&eps(&fx), &jac.jx.column(j).into_owned()));
            let fq = <H4 as ParallelRobot<Dual64, 4, 1>>::constraints(&pd, &xr, &qd);
            worst.record("J_q", col_err(&(-eps(&fq)), &jac.jq.column(j).into_owned()));

            // rkm / ratio against dh/dx (theta: e_4) and dh/dq (zero).
            let rx = <H4 as ParallelRobot<Dual64, 4, 1>>::rkm(&pd, &xd, &qr)[0].eps / 4.0;
            let rq = <H4 as ParallelRobot<Dual64, 4, 1>>::rkm(&pd, &xr, &qd)[0].eps / 4.0;
            let rel = |got: f64, want: f64| {
                if want == 0.0 {
                    got.abs()
                } else {
                    (got - want).abs() / want.abs()
                }
            };
            worst.record("dh/dx", rel(rx, hx[j]));
            worst.record("dh/dq", rel(rq, hq[j]));
        }
    }
    let title = format!("Dual64 oracle ({POSES} poses x 4 seeds), max relative column error");
    worst.report_below(&title, 1e-12);
}

/// Item 5: the TEJ against an SVD pseudo-inverse and the closed form of docs/h4.md §2.6.
#[test]
fn tej_equals_svd_pseudo_inverse_and_closed_form() {
    const POSES: usize = 200;
    let p = nominal();
    assert_eq!(
        h4::SENSORS[0].weight,
        1.0,
        "the closed form below assumes weight 1"
    );
    let mut rng = Rng::new(5);
    let (mut e_svd, mut e_closed, mut e_row) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..POSES {
        let xp = pose(rng.h4_pose());
        let qj = h4::ikm(&p, &xp).unwrap();
        let tej = h4::tej(&p, &xp, &qj).unwrap();
        let hs = h4::sensor_jacobian(&p, &xp, &qj).unwrap();
        let jm = h4::jacobians(&p, &xp, &qj).unwrap().j;
        e_row = e_row.max(max_abs_diff(&hs, &jm.row(3).into_owned()));

        // The SVD pseudo-inverse of M = [I_4; j^T] (5 x 4).
        let tej_dyn = DMatrix::from_column_slice(4, 5, tej.as_slice());
        e_svd = e_svd.max((tej_dyn - pinv_extended(&hs)).amax());

        // M+ = [I - j j^T / (1 + |j|^2), j / (1 + |j|^2)].
        let j = hs.transpose();
        let den = 1.0 + j.norm_squared();
        let mut closed = SMatrix::<f64, 4, 5>::zeros();
        closed
            .fixed_view_mut::<4, 4>(0, 0)
            .copy_from(&(M4::identity() - j * j.transpose() / den));
        closed.set_column(4, &(j / den));
        e_closed = e_closed.max(max_abs_diff(&tej, &closed));
    }
    println!(
        "TEJ ({POSES} poses), max abs entry difference: vs SVD pinv {e_svd:.3e}, \
         vs closed form {e_closed:.3e}; sensor_jacobian vs row 4 of J {e_row:.3e}"
    );
    assert!(e_svd < 1e-12, "TEJ vs SVD pseudo-inverse: {e_svd:e}");
    assert!(e_closed < 1e-12, "TEJ vs closed form: {e_closed:e}");
    assert!(e_row < 1e-12, "sensor_jacobian vs row 4 of J: {e_row:e}");
}

/// Item 6: the f32 instantiation against the f64 one.
#[test]
fn f32_agrees_with_f64() {
    const POSES: usize = 200;
    let p64 = nominal();
    let p32 = h4::Params::<f32>::nominal();
    let mut rng = Rng::new(6);
    let (mut e_q, mut e_j, mut e_t) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..POSES {
        let x = rng.h4_pose().map(|v| v as f32);
        // f64 reference at the same (f32-rounded) pose.
        let x64 = pose(x.map(f64::from));
        let x32 = h4::Pose::new(x[0], x[1], x[2], x[3]);
        let q64 = h4::ikm(&p64, &x64).unwrap();
        let q32 = h4::ikm(&p32, &x32).expect("f32 IKM");
        let up = |m: SMatrix<f32, 4, 4>| m.map(f64::from);
        e_q = e_q.max(rel_err(&q32.to_vector().map(f64::from), &q64.to_vector()));
        let j64 = h4::jacobians(&p64, &x64, &q64).unwrap().j;
        let j32 = h4::jacobians(&p32, &x32, &q32).expect("f32 jacobians").j;
        e_j = e_j.max(rel_err(&up(j32), &j64));
        let t64 = h4::tej(&p64, &x64, &q64).unwrap();
        let t32 = h4::tej(&p32, &x32, &q32).expect("f32 TEJ");
        e_t = e_t.max(rel_err(&t32.map(f64::from), &t64));
    }
    println!(
        "f32 vs f64 ({POSES} poses), max relative norm error: ikm {e_q:.3e}, J {e_j:.3e}, \
         TEJ {e_t:.3e}"
    );
    assert!(e_q < 1e-4, "ikm: {e_q:e}");
    assert!(e_j < 1e-4, "J: {e_j:e}");
    assert!(e_t < 1e-4, "TEJ: {e_t:e}");
}

/// Item 7: poses outside the workspace, and the reach limit along z.
#[test]
fn unreachable_poses_give_unreachable() {
    let p = nominal();
    let at = |z: f64| h4::ikm(&p, &pose([0.0, 0.0, z, 0.0]));
    // Inside the declared range z in -1 m .. 0 m: beyond it the IKM says `OutOfRange`.
    for z in [-0.1, -0.95] {
        match at(z) {
            Err(Error::Unreachable {
                chain,
                discriminant,
            }) => {
                assert!((1..=4).contains(&chain), "z = {z}: chain {chain}");
                assert!(discriminant < 0.0, "z = {z}: discriminant {discriminant}");
            }
            other => panic!("z = {z} m: expected Unreachable, got {other:?}"),
        }
    }

    // Bisection downward from z = -0.5 m (reachable) to z = -0.95 m (unreachable).
    let (mut inside, mut outside) = (-0.5, -0.95);
    assert!(at(inside).is_ok());
    for _ in 0..200 {
        let mid = 0.5 * (inside + outside);
        if mid == inside || mid == outside {
            break;
        }
        if at(mid).is_ok() {
            inside = mid;
        } else {
            outside = mid;
        }
    }
    // Just inside: reachable, with finite joints and all arms stretched (q of a full
    // extension); just outside: Unreachable.
    let q = at(inside).expect("just inside the reach limit");
    assert!(q.to_vector().iter().all(|v| v.is_finite()));
    assert!(
        matches!(at(outside), Err(Error::Unreachable { chain, .. }) if (1..=4).contains(&chain)),
        "just outside: {:?}",
        at(outside)
    );
    // Independent check of where the limit is: at x = y = theta = 0 every chain has a
    // horizontal motor-to-attachment offset of R - d = 0.15 m, and the limit is
    // |P_i A_i| = l + L = 0.85 m, so z* = -sqrt(0.85^2 - 0.15^2) = -sqrt(0.7).
    let z_star = -(0.7f64).sqrt();
    println!(
        "reach limit along z: inside {inside:.15} m, outside {outside:.15} m, \
         analytic {z_star:.15} m"
    );
    assert!(
        (inside - z_star).abs() < 1e-9,
        "reach limit {inside} vs analytic {z_star}"
    );
}

/// Item 8: NaN and infinities are reported, never propagated.
#[test]
fn non_finite_inputs_give_non_finite() {
    let p = nominal();
    let home = [0.0, 0.0, -0.4, 0.0];
    for k in 0..4 {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut x = home;
            x[k] = bad;
            assert_eq!(
                h4::ikm(&p, &pose(x)),
                Err(Error::NonFinite { what: "pose" }),
                "pose component {k} = {bad}"
            );
        }
    }
    for slot in 0..h4::PARAM_SLOTS {
        let mut a = p.to_array();
        a[slot] = f64::NAN;
        let bad = h4::Params::from_array(&a);
        assert_eq!(
            h4::ikm(&bad, &pose(home)),
            Err(Error::NonFinite { what: "params" }),
            "NaN in {}",
            h4::PARAM_NAMES[slot]
        );
    }
    let x = pose(home);
    let q = h4::ikm(&p, &x).unwrap();
    for k in 0..4 {
        for bad in [f64::NAN, f64::INFINITY] {
            let mut qv = q.to_vector();
            qv[k] = bad;
            let qb = h4::Joints::from_vector(&qv);
            let want = Error::NonFinite { what: "joints" };
            assert_eq!(
                h4::jacobians(&p, &x, &qb),
                Err(want),
                "jacobians, q{} = {bad}",
                k + 1
            );
            assert_eq!(
                h4::sensor_jacobian(&p, &x, &qb),
                Err(want),
                "sensor_jacobian"
            );
            assert_eq!(h4::tej(&p, &x, &qb), Err(want), "tej");
        }
    }
}

/// Item 9: a zero nacelle half-length removes the rotation from J_x.
#[test]
fn zero_half_length_is_singular() {
    let mut p = nominal();
    p.h = 0.0;
    let mut rng = Rng::new(9);
    let mut poses = vec![[0.0, 0.0, -0.4, 0.0]];
    poses.extend((0..20).map(|_| rng.h4_pose()));
    for x in poses {
        let xp = pose(x);
        let q = h4::ikm(&p, &xp).expect("IKM still solves with h = 0");
        match h4::jacobians(&p, &xp, &q) {
            Err(Error::Singular { condition }) => {
                assert!(
                    condition > pkm::linalg::singularity_limit::<f64>(),
                    "{x:?}: condition {condition:e}"
                );
            }
            other => panic!("{x:?}: expected Singular, got {other:?}"),
        }
        assert!(
            h4::tej(&p, &xp, &q).is_err(),
            "{x:?}: TEJ with h = 0 returned {:?}",
            h4::tej(&p, &xp, &q)
        );
        assert!(h4::sensor_jacobian(&p, &xp, &q).is_err());
    }
}

/// Item 10: the `ParallelRobot` trait and the typed module functions are the same model.
#[test]
fn trait_and_struct_api_agree() -> pkm::Result<()> {
    let p = nominal();
    assert_eq!(<H4 as ParallelRobot<f64, 4, 1>>::nominal(), p);
    assert_eq!(<H4 as ParallelRobot<f64, 4, 1>>::NAME, "h4");
    let mut rng = Rng::new(10);
    for _ in 0..50 {
        let x = pose(rng.h4_pose());
        assert_eq!(h4::Pose::from_vector(&x.to_vector()), x);
        let q = h4::ikm(&p, &x)?;
        assert_eq!(
            <H4 as ParallelRobot<f64, 4, 1>>::ikm(&p, &x.to_vector())?,
            q.to_vector()
        );
        assert_eq!(h4::Joints::from_vector(&q.to_vector()), q);
        let (xv, qv) = (x.to_vector(), q.to_vector());
        assert_eq!(
            <H4 as ParallelRobot<f64, 4, 1>>::constraints(&p, &xv, &qv),
            h4::constraints(&p, &x, &q)
        );
        assert_eq!(
            <H4 as ParallelRobot<f64, 4, 1>>::jacobians(&p, &xv, &qv)?,
            h4::jacobians(&p, &x, &q)?
        );
        assert_eq!(
            <H4 as ParallelRobot<f64, 4, 1>>::rkm(&p, &xv, &qv),
            h4::rkm(&p, &x, &q).to_vector()
        );
        let t = <H4 as ParallelRobot<f64, 4, 1>>::tej(&p, &xv, &qv)?;
        let tm = h4::tej(&p, &x, &q)?;
        assert_eq!(tm.fixed_view::<4, 4>(0, 0), t.motor);
        assert_eq!(tm.fixed_view::<4, 1>(0, 4), t.sensor);
    }

    // Params round trip through a non-nominal array.
    assert_eq!(h4::PARAM_SLOTS, 17);
    assert_eq!(h4::PARAM_NAMES.len(), 17);
    let mut names = h4::PARAM_NAMES.to_vec();
    names.sort_unstable();
    names.dedup();
    assert_eq!(
        names.len(),
        17,
        "parameter names are unique: {:?}",
        h4::PARAM_NAMES
    );
    assert_eq!(h4::PARAM_NAMES[0], "l[1]");
    assert_eq!(h4::PARAM_NAMES[16], "h");
    let a: [f64; 17] = std::array::from_fn(|k| 0.01 * (k as f64 + 1.0) + rng.uniform(0.0, 1e-3));
    let back = h4::Params::from_array(&a);
    assert_eq!(back.to_array(), a);
    assert_eq!(back.l[2], a[2]);
    assert_eq!(back.L[0], a[4]);
    assert_eq!(back.R[3], a[11]);
    assert_eq!(back.d[1], a[13]);
    assert_eq!(back.h, a[16]);
    assert_eq!(h4::Params::from_array(&p.to_array()), p);
    Ok(())
}

/// Robot items are callable without the trait's generic parameters: the inherent constants
/// and `nominal()`, and the trait's functions with only `use ParallelRobot` in scope.
#[test]
fn robot_items_without_generic_parameters() {
    let p = h4::Robot::nominal();
    let x = SVector::<f64, 4>::new(0.05, -0.05, -0.4, 0.2);
    let q = h4::Robot::ikm(&p, &x).expect("reachable");
    let r = h4::Robot::rkm(&p, &x, &q);
    assert_eq!(h4::Robot::NAME, "h4");
    assert_eq!(h4::Robot::POSE_NAMES, ["x", "y", "z", "theta"]);
    assert_eq!(h4::Robot::SENSORS[0].name, "gripper");
    assert_eq!(h4::Robot::PARAM_NAMES.len(), 17);
    assert!((r[0] - 4.0 * x[3]).abs() < 1e-12);
    assert_eq!(
        q,
        <h4::Robot as ParallelRobot<f64, 4, 1>>::ikm(&p, &x).expect("reachable")
    );
}

/// The model's tolerances are the paper's simulation ranges (section 4) for L, l, R and d,
/// none for h: in SI, one per slot in `PARAM_NAMES` order, the same through the trait.
#[test]
fn param_tolerances_are_the_papers_ranges() {
    assert_eq!(h4::PARAM_TOLERANCES.len(), h4::PARAM_SLOTS);
    for (name, tolerance) in h4::PARAM_NAMES.iter().zip(h4::PARAM_TOLERANCES) {
        let want = match name.split('[').next() {
            Some("L") => Some((-3e-3, 10e-3)),
            Some("l") => Some((-0.4e-3, 0.6e-3)),
            Some("R") => Some((-0.5e-3, 0.5e-3)),
            Some("d") => Some((-0.1e-3, 0.1e-3)),
            _ => None,
        };
        assert_eq!(tolerance, want, "{name}");
    }
    assert_eq!(h4::PARAM_TOLERANCES[16], None, "h");
    assert_eq!(
        <H4 as ParallelRobot<f64, 4, 1>>::PARAM_TOLERANCES,
        &h4::PARAM_TOLERANCES[..]
    );
    assert_eq!(h4::Robot::PARAM_TOLERANCES, &h4::PARAM_TOLERANCES[..]);
    // A robot that declares none has a `None` per slot.
    assert_eq!(
        pkm::robots::delta::PARAM_TOLERANCES,
        [None; pkm::robots::delta::PARAM_SLOTS]
    );
}
