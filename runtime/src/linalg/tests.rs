//! Tests of the linear algebra against dense references.
use super::*;
use approx::assert_abs_diff_eq;
use nalgebra::{DMatrix, Matrix2, Matrix3, Vector2};

/// Deterministic "random-ish" R x N sensitivity matrix.
fn h_of<const R: usize, const N: usize>(seed: f64) -> SMatrix<f64, R, N> {
    SMatrix::from_fn(|i, j| {
        (seed + 1.37 * i as f64 + 0.61 * j as f64 + 0.29 * (i * j) as f64).sin() * 1.3
    })
}

/// Dense M = [I_N; H] ((N+R) x N).
fn m_dense<const R: usize, const N: usize>(h: &SMatrix<f64, R, N>) -> DMatrix<f64> {
    DMatrix::from_fn(N + R, N, |i, j| {
        if i < N {
            if i == j { 1.0 } else { 0.0 }
        } else {
            h[(i - N, j)]
        }
    })
}

/// Splits a dense N x (N+R) M+ into its motor / sensor blocks and compares.
fn assert_blocks<const N: usize, const R: usize>(
    dense: &DMatrix<f64>,
    motor: &SMatrix<f64, N, N>,
    sensor: &SMatrix<f64, N, R>,
    tol: f64,
) {
    assert_eq!(dense.shape(), (N, N + R));
    for i in 0..N {
        for j in 0..N {
            assert!((dense[(i, j)] - motor[(i, j)]).abs() < tol, "motor {i},{j}");
        }
        for k in 0..R {
            assert!(
                (dense[(i, N + k)] - sensor[(i, k)]).abs() < tol,
                "sensor {i},{k}"
            );
        }
    }
}

fn check_against_pinv<const N: usize, const R: usize>(seed: f64) {
    let h = h_of::<R, N>(seed);
    let (motor, sensor) = tej(&h, &SVector::<f64, R>::repeat(1.0)).unwrap();
    let pinv = m_dense(&h).pseudo_inverse(1e-15).unwrap();
    assert_blocks(&pinv, &motor, &sensor, 1e-12);
}

#[test]
fn tej_matches_svd_pseudo_inverse_n4_r1() {
    check_against_pinv::<4, 1>(0.3);
}

#[test]
fn tej_matches_svd_pseudo_inverse_n6_r2() {
    check_against_pinv::<6, 2>(1.1);
}

#[test]
fn tej_matches_svd_pseudo_inverse_n3_r1() {
    check_against_pinv::<3, 1>(-0.7);
}

#[test]
fn tej_with_no_sensor_is_identity() {
    let h = SMatrix::<f64, 0, 3>::zeros();
    let (motor, sensor) = tej(&h, &SVector::<f64, 0>::zeros()).unwrap();
    assert_eq!(motor, Matrix3::identity());
    assert_eq!(sensor.shape(), (3, 0));
}

#[test]
fn tej_rank_one_matches_general_tej() {
    for (seed, w) in [(0.3, 1.0), (2.0, 0.25), (-1.4, 7.5)] {
        let h = h_of::<1, 4>(seed);
        let (m1, s1) = tej_rank_one(&h.transpose(), w).unwrap();
        let (m, s) = tej(&h, &SVector::<f64, 1>::new(w)).unwrap();
        assert_abs_diff_eq!(m1, m, epsilon = 1e-13);
        assert_abs_diff_eq!(s1, s.column(0).into_owned(), epsilon = 1e-13);
    }
}

#[test]
fn tej_rank_one_is_the_paper_formula() {
    // M+ = [I - j j^T/(1+|j|^2), j/(1+|j|^2)] written out by hand for j = (1, 2, 2).
    let j = SVector::<f64, 3>::new(1.0, 2.0, 2.0);
    let (motor, sensor) = tej_rank_one(&j, 1.0).unwrap();
    let d = 10.0; // 1 + |j|^2
    let expected = Matrix3::new(
        1.0 - 1.0 / d,
        -2.0 / d,
        -2.0 / d,
        -2.0 / d,
        1.0 - 4.0 / d,
        -4.0 / d,
        -2.0 / d,
        -4.0 / d,
        1.0 - 4.0 / d,
    );
    assert_abs_diff_eq!(motor, expected, epsilon = 1e-15);
    assert_abs_diff_eq!(sensor, j / d, epsilon = 1e-15);
    // M+ M = I: the TEJ is a left inverse of [I; j^T].
    let back = motor + sensor * j.transpose();
    assert_abs_diff_eq!(back, Matrix3::identity(), epsilon = 1e-15);
}

#[test]
fn tej_rank_one_refuses_non_positive_definite() {
    let j = SVector::<f64, 2>::new(1.0, 0.0);
    assert!(matches!(
        tej_rank_one(&j, -1.0),
        Err(Error::Singular { condition }) if condition.is_infinite()
    ));
    let h = SMatrix::<f64, 1, 2>::new(1.0, 0.0);
    assert!(matches!(
        tej(&h, &SVector::<f64, 1>::new(-1.0)),
        Err(Error::Singular { .. })
    ));
    assert_eq!(
        tej_rank_one(&j, f64::NAN),
        Err(Error::NonFinite { what: "weights" })
    );
}

#[test]
fn weighted_tej_matches_dense_formula() {
    let h = h_of::<2, 6>(0.9);
    let w = SVector::<f64, 2>::new(4.0, 0.3);
    let (motor, sensor) = tej(&h, &w).unwrap();
    let m = m_dense(&h);
    let wd = DMatrix::from_fn(8, 8, |i, j| match (i == j, i) {
        (false, _) => 0.0,
        (true, i) if i < 6 => 1.0,
        (true, i) => w[i - 6],
    });
    let mtw = m.transpose() * &wd;
    let dense = (&mtw * &m).try_inverse().unwrap() * mtw;
    assert_blocks(&dense, &motor, &sensor, 1e-12);
}

#[test]
fn tej_rejects_non_finite() {
    let mut h = h_of::<2, 3>(0.1);
    h[(1, 2)] = f64::INFINITY;
    assert_eq!(
        tej(&h, &SVector::<f64, 2>::repeat(1.0)),
        Err(Error::NonFinite {
            what: "sensor jacobian"
        })
    );
    let h = h_of::<2, 3>(0.1);
    assert_eq!(
        tej(&h, &SVector::<f64, 2>::new(1.0, f64::NAN)),
        Err(Error::NonFinite { what: "weights" })
    );
}

#[test]
fn apply_tej_is_block_product() {
    let motor = Matrix2::new(1.0, 2.0, 3.0, 4.0);
    let sensor = SMatrix::<f64, 2, 1>::new(10.0, 20.0);
    let e = apply_tej(
        &motor,
        &sensor,
        &Vector2::new(1.0, -1.0),
        &SVector::<f64, 1>::new(0.5),
    );
    assert_eq!(e, Vector2::new(1.0 - 2.0 + 5.0, 3.0 - 4.0 + 10.0));
}

#[test]
fn solve_jacobian_known_matrix() {
    let jx = Matrix3::new(2.0, 1.0, 0.0, 0.0, 3.0, 1.0, 1.0, 0.0, 4.0);
    let expected = Matrix3::new(1.0, -2.0, 0.5, 0.0, 1.0, 3.0, -1.0, 0.25, 2.0);
    let jq = jx * expected;
    let j = solve_jacobian(&jx, &jq).unwrap();
    assert_abs_diff_eq!(j, expected, epsilon = 1e-14);
}

#[test]
fn solve_jacobian_needs_pivoting() {
    // Zero leading entry: fails without row exchanges.
    let jx = Matrix2::new(0.0, 1.0, 1.0, 0.0);
    let jq = Matrix2::new(1.0, 2.0, 3.0, 4.0);
    let j = solve_jacobian(&jx, &jq).unwrap();
    assert_abs_diff_eq!(j, Matrix2::new(3.0, 4.0, 1.0, 2.0), epsilon = 1e-15);
}

#[test]
fn diagonal_jq_matches_the_general_solve() {
    // A 6 x 6 that needs row exchanges, badly scaled rows, and a zero in jq.
    let jx = SMatrix::<f64, 6, 6>::from_fn(|i, j| {
        let v = (0.7 * i as f64 + 1.3 * j as f64 + 0.1 * (i * j) as f64).sin();
        if i == j {
            0.05 * v
        } else {
            v * 10f64.powi(i as i32 - 2)
        }
    });
    let jq = SMatrix::<f64, 6, 6>::from_diagonal(&SVector::from([2.0, -0.5, 0.0, 1e3, 3.0, -1e-3]));
    let j = solve_jacobian(&jx, &jq).unwrap();
    let general = solve_checked(&jx, &jq).unwrap();
    assert_abs_diff_eq!(j, general, epsilon = 1e-10 * general.amax());
    assert_abs_diff_eq!(jx * j, jq, epsilon = 1e-9);
    for k in 0..6 {
        assert_eq!(j[(k, 2)], 0.0);
    }
}

#[test]
fn solve_jacobian_ignores_row_scale() {
    // One closure written in mm^2 and another in m^2: rows differ by 1e9, the
    // plain condition is ~1e9, the row-equilibrated one ~3.
    let jx = Matrix2::new(1.0e9, 0.5e9, 0.5, 1.0);
    assert!(equilibrated_condition(&jx) < 10.0);
    let jq = Matrix2::new(2.0e9, 0.0, 0.0, 1.0);
    let j = solve_jacobian(&jx, &jq).unwrap();
    assert_abs_diff_eq!(jx * j, jq, epsilon = 1e-6);
}

#[test]
fn solve_jacobian_vanishing_column_is_singular() {
    // A pose direction the constraints barely see (a parallel singularity).
    let jx = Matrix2::new(1.0, 1.0e-9, 0.5, 0.5e-9 + 1.0e-10);
    let c = equilibrated_condition(&jx);
    assert!(c > singularity_limit::<f64>(), "{c}");
    assert!(matches!(
        solve_jacobian(&jx, &Matrix2::identity()),
        Err(Error::Singular { .. })
    ));
}

#[test]
fn solve_jacobian_zero_column_is_singular() {
    let jx = Matrix3::new(1.0, 0.0, 2.0, 3.0, 0.0, 4.0, 5.0, 0.0, 6.0);
    assert_eq!(
        solve_jacobian(&jx, &Matrix3::identity()),
        Err(Error::Singular {
            condition: f64::INFINITY
        })
    );
    assert_eq!(equilibrated_condition(&jx), f64::INFINITY);
}

#[test]
fn solve_jacobian_exactly_singular_is_infinite() {
    let jx = Matrix2::new(1.0, 2.0, 2.0, 4.0);
    assert_eq!(
        solve_jacobian(&jx, &Matrix2::identity()),
        Err(Error::Singular {
            condition: f64::INFINITY
        })
    );
}

#[test]
fn solve_jacobian_near_singular_reports_condition() {
    let jx = Matrix2::new(1.0, 1.0, 1.0, 1.0 + 1e-10);
    match solve_jacobian(&jx, &Matrix2::identity()) {
        Err(Error::Singular { condition }) => {
            // κ_1 = ||A||_1 ||A^-1||_1 ≈ 2 * 2e10.
            assert!(condition.is_finite(), "{condition}");
            assert!((condition / 4.0e10 - 1.0).abs() < 1e-3, "{condition}");
            assert!(condition > singularity_limit::<f64>());
        }
        other => panic!("expected Singular, got {other:?}"),
    }
}

#[test]
fn solve_jacobian_rejects_nan() {
    let mut jx = Matrix2::<f64>::identity();
    jx[(0, 1)] = f64::NAN;
    assert_eq!(
        solve_jacobian(&jx, &Matrix2::identity()),
        Err(Error::NonFinite { what: "jacobian" })
    );
    let jq = Matrix2::new(f64::NEG_INFINITY, 0.0, 0.0, 1.0);
    assert_eq!(
        solve_jacobian(&Matrix2::identity(), &jq),
        Err(Error::NonFinite { what: "jacobian" })
    );
    assert!(equilibrated_condition(&jx).is_nan());
}

#[test]
fn condition_of_identity_is_one() {
    assert_eq!(equilibrated_condition(&Matrix3::<f64>::identity()), 1.0);
    assert_eq!(equilibrated_condition(&SMatrix::<f64, 0, 0>::zeros()), 0.0);
}

#[test]
fn singularity_limits() {
    let l64 = singularity_limit::<f64>();
    let l32 = singularity_limit::<f32>();
    assert!((l64 / 6.7108864e7 - 1.0).abs() < 1e-6, "{l64}");
    assert!((l32 / 2896.3 - 1.0).abs() < 1e-4, "{l32}");
}

#[test]
fn f32_works() {
    let h = SMatrix::<f32, 1, 3>::new(0.5, -1.25, 2.0);
    let (m1, s1) = tej_rank_one(&h.transpose(), 1.0f32).unwrap();
    let (m, s) = tej(&h, &SVector::<f32, 1>::new(1.0)).unwrap();
    assert_abs_diff_eq!(m1, m, epsilon = 1e-5);
    assert_abs_diff_eq!(s1, s.column(0).into_owned(), epsilon = 1e-5);
    // M+ [I; H] = I.
    assert_abs_diff_eq!(m + s * h, Matrix3::<f32>::identity(), epsilon = 1e-5);

    let jx = Matrix2::<f32>::new(2.0, 1.0, 1.0, 3.0);
    let jq = Matrix2::<f32>::new(1.0, 0.0, 0.0, 1.0);
    let j = solve_jacobian(&jx, &jq).unwrap();
    let expected = Matrix2::<f32>::new(0.6, -0.2, -0.2, 0.4);
    assert_abs_diff_eq!(j, expected, epsilon = 1e-5);
    // 1e-4 relative gap: fine for f64, past the f32 limit of ~2.9e3.
    let near = Matrix2::<f32>::new(1.0, 1.0, 1.0, 1.0001);
    assert!(matches!(
        solve_jacobian(&near, &jq),
        Err(Error::Singular { .. })
    ));
}
