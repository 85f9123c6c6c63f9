//! The two dense kernels of the per-pose figures, on column-major slices the caller owns (a
//! map reuses them for every pose, so nothing allocates): the singular values by one-sided
//! Jacobi, and a solve by LU with partial pivoting.
//!
//! nalgebra's SVD takes about 1.4 us on a 4 x 4 matrix (bidiagonalisation, then implicit QR);
//! one-sided Jacobi takes about half of that at that size, and its singular values carry a
//! small *relative* error even when they are tiny (Demmel and Veselic, "Jacobi's method is
//! more accurate than QR", SIAM J. Matrix Anal. Appl. 13(4), 1992), which the conditioning near
//! a singularity needs.

/// A rotation is skipped when the two columns' cosine is below this (they are orthogonal to
/// working precision).
const ORTHOGONAL_BELOW: f64 = 4.0 * f64::EPSILON;

/// A column's running squared norm is recomputed when an update shrinks it below this share.
const RECOMPUTE_BELOW: f64 = 0.1;

/// Sweeps before giving up; cyclic Jacobi converges quadratically, a handful suffice.
const MAX_SWEEPS: usize = 40;

/// The singular values of the `rows x cols` column-major matrix `a` (`rows >= cols`) into
/// `sigma` (`cols`, unsorted); `a` is overwritten by `A V`. Non-finite entries give NaN values.
pub(super) fn singular_values(a: &mut [f64], rows: usize, cols: usize, sigma: &mut [f64]) {
    let column_norm2 =
        |a: &[f64], j: usize| -> f64 { a[j * rows..(j + 1) * rows].iter().map(|v| v * v).sum() };
    for (j, s) in sigma.iter_mut().enumerate().take(cols) {
        *s = column_norm2(a, j);
    }
    for _ in 0..MAX_SWEEPS {
        let mut rotated = false;
        for p in 0..cols {
            for q in p + 1..cols {
                let gamma: f64 = (0..rows).map(|i| a[p * rows + i] * a[q * rows + i]).sum();
                let (alpha, beta) = (sigma[p], sigma[q]);
                // NaN and orthogonal pairs alike are left alone (so NaN cannot loop).
                let threshold = ORTHOGONAL_BELOW * (alpha * beta).sqrt();
                if gamma.is_nan() || threshold.is_nan() || gamma.abs() <= threshold {
                    continue;
                }
                rotated = true;
                // The rotation that zeroes the pair's inner product (Golub and Van Loan, 8.6.3).
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for i in 0..rows {
                    let (x, y) = (a[p * rows + i], a[q * rows + i]);
                    a[p * rows + i] = c * x - s * y;
                    a[q * rows + i] = s * x + c * y;
                }
                // The updated norms, unless cancellation ate their digits (then from the column,
                // as LAPACK's dgesvj does): a column shrinking to a tiny singular value.
                let (np, nq) = (alpha - t * gamma, beta + t * gamma);
                sigma[p] = if np > RECOMPUTE_BELOW * alpha {
                    np
                } else {
                    column_norm2(a, p)
                };
                sigma[q] = if nq > RECOMPUTE_BELOW * beta {
                    nq
                } else {
                    column_norm2(a, q)
                };
            }
        }
        if !rotated {
            break;
        }
    }
    // From the columns themselves: the running norms drift by rounding.
    for (j, s) in sigma.iter_mut().enumerate().take(cols) {
        *s = column_norm2(a, j).sqrt();
    }
}

/// Solves `A X = B` in place: `a` (`n x n`) becomes its LU factors, `b` (`n x k`) becomes `X`.
/// `false` when a pivot is zero or not finite (then `b` is meaningless).
pub(super) fn lu_solve(a: &mut [f64], n: usize, b: &mut [f64], k: usize) -> bool {
    for c in 0..n {
        let mut pivot = c;
        for r in c + 1..n {
            if a[c * n + r].abs() > a[c * n + pivot].abs() {
                pivot = r;
            }
        }
        let d = a[c * n + pivot];
        if d == 0.0 || !d.is_finite() {
            return false;
        }
        if pivot != c {
            for col in 0..n {
                a.swap(col * n + c, col * n + pivot);
            }
            for col in 0..k {
                b.swap(col * n + c, col * n + pivot);
            }
        }
        for r in c + 1..n {
            let f = a[c * n + r] / d;
            for col in c + 1..n {
                a[col * n + r] -= f * a[col * n + c];
            }
            for col in 0..k {
                b[col * n + r] -= f * b[col * n + c];
            }
        }
    }
    for col in 0..k {
        for r in (0..n).rev() {
            let mut s = b[col * n + r];
            for t in r + 1..n {
                s -= a[t * n + r] * b[col * n + t];
            }
            b[col * n + r] = s / a[r * n + r];
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use nalgebra::DMatrix;

    use super::{lu_solve, singular_values};

    /// Deterministic matrices of every size to 6, some nearly singular.
    fn matrices() -> Vec<DMatrix<f64>> {
        let mut out = Vec::new();
        for n in 1..=6 {
            for k in 0..20 {
                let mut m = DMatrix::from_fn(n, n, |i, j| {
                    ((i * 7 + j * 3 + k * 11) as f64 * 0.37).sin() + if i == j { 0.5 } else { 0.0 }
                });
                if k % 5 == 0 && n > 1 {
                    // Row 0 nearly a copy of row 1: sigma_min about 1e-9 of sigma_max.
                    let row = m.row(1).clone_owned();
                    m.set_row(0, &(row * (1.0 + 1e-9)));
                    m[(0, 0)] += 1e-9;
                }
                out.push(m);
            }
        }
        out
    }

    fn sorted(v: impl Iterator<Item = f64>) -> Vec<f64> {
        let mut v: Vec<f64> = v.collect();
        v.sort_by(f64::total_cmp);
        v
    }

    #[test]
    fn singular_values_agree_with_nalgebra() {
        for m in matrices() {
            let n = m.nrows();
            let mut a = m.as_slice().to_vec();
            let mut sigma = vec![0.0; n];
            singular_values(&mut a, n, n, &mut sigma);
            let ours = sorted(sigma.into_iter());
            let reference = sorted(m.singular_values().iter().copied());
            let largest = reference.last().copied().unwrap_or(0.0);
            for (x, y) in ours.iter().zip(&reference) {
                // nalgebra's small values are accurate to eps * sigma_max only.
                assert!(
                    (x - y).abs() <= 1e-13 * largest,
                    "{ours:?} vs {reference:?}"
                );
            }
        }
    }

    #[test]
    fn tiny_singular_values_keep_their_relative_accuracy() {
        // diag(1, 1e-12) rotated by 30 degrees on both sides: sigma = (1, 1e-12) exactly.
        let (c, s) = (3f64.sqrt() / 2.0, 0.5);
        let u = DMatrix::from_row_slice(2, 2, &[c, -s, s, c]);
        let d = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1e-12]);
        let m = &u * d * u.transpose();
        let mut a = m.as_slice().to_vec();
        let mut sigma = vec![0.0; 2];
        singular_values(&mut a, 2, 2, &mut sigma);
        let v = sorted(sigma.into_iter());
        assert!((v[0] / 1e-12 - 1.0).abs() < 1e-3, "{v:?}");
        assert!((v[1] - 1.0).abs() < 1e-15, "{v:?}");
    }

    #[test]
    fn non_finite_entries_give_nan_and_stop() {
        let mut a = vec![1.0, f64::NAN, 0.5, 2.0];
        let mut sigma = vec![0.0; 2];
        singular_values(&mut a, 2, 2, &mut sigma);
        assert!(sigma.iter().any(|s| s.is_nan()), "{sigma:?}");
    }

    #[test]
    fn lu_solve_agrees_with_nalgebra_and_refuses_singular() {
        for m in matrices() {
            let n = m.nrows();
            let rhs = DMatrix::from_fn(n, 2, |i, j| (i + 3 * j) as f64 - 1.5);
            let Some(reference) = m.clone().lu().solve(&rhs) else {
                continue;
            };
            let (mut a, mut b) = (m.as_slice().to_vec(), rhs.as_slice().to_vec());
            assert!(lu_solve(&mut a, n, &mut b, 2));
            let x = DMatrix::from_column_slice(n, 2, &b);
            // Backward stable: the residual is a few eps of |A| |X|.
            let residual = (&m * &x - &rhs).norm();
            assert!(residual <= 1e-13 * m.norm() * x.norm(), "{residual}");
            let scale = reference.norm().max(1.0);
            // Ill-conditioned cases differ by their condition number times eps.
            assert!((x - reference).norm() <= 1e-5 * scale);
        }
        let mut a = vec![1.0, 2.0, 2.0, 4.0];
        let mut b = vec![1.0, 1.0];
        assert!(!lu_solve(&mut a, 2, &mut b, 1));
    }
}
