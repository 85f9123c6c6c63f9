//! [`solve_checked`](super::solve_checked) for matrices whose size is known
//! at run time only (the `pkmc` interpreter, the simulation's generic code):
//! the same elimination, pivot rule, condition number and checks, on
//! `DMatrix` (which allocates; the fixed-size solve does not).

use nalgebra::{DMatrix, RealField};

use super::{all_finite_slice, check_condition, condition_from_inverse};
use crate::error::{Error, Result};

/// `a^-1 b` for a square `a` (`n x n`) and `b` (`n x c`), with the checks and
/// errors of [`solve_checked`](super::solve_checked): Gaussian elimination of
/// `[a | I | b]` with row-equilibrated (scaled) partial pivoting, the exact
/// row-equilibrated 1-norm condition from the inverse, refused past
/// [`singularity_limit`](super::singularity_limit).
///
/// # Errors
/// - [`Error::NonFinite`] `{ what: "jacobian" }` for a non-finite `a` or `b`;
/// - [`Error::Singular`] `{ condition: INFINITY }` when `a` is not square,
///   `b` has another number of rows, or a row or pivot is exactly zero;
///   `{ condition }` past the limit;
/// - [`Error::NonFinite`] `{ what: "result" }` if the solution overflows.
pub fn solve_checked_dynamic<T: RealField + Copy>(
    a: &DMatrix<T>,
    b: &DMatrix<T>,
) -> Result<DMatrix<T>> {
    let n = a.nrows();
    let singular = Error::Singular {
        condition: f64::INFINITY,
    };
    if a.ncols() != n || b.nrows() != n {
        return Err(singular);
    }
    if !all_finite_slice(a.as_slice()) || !all_finite_slice(b.as_slice()) {
        return Err(Error::NonFinite { what: "jacobian" });
    }
    let eq = Elimination::new(a, b).ok_or(singular)?;
    check_condition::<T>(eq.condition)?;
    if !all_finite_slice(eq.solution.as_slice()) {
        return Err(Error::NonFinite { what: "result" });
    }
    Ok(eq.solution)
}

/// The condition of the row-equilibrated `a` and the solution of `a x = b`.
struct Elimination<T: RealField + Copy> {
    condition: f64,
    solution: DMatrix<T>,
}

impl<T: RealField + Copy> Elimination<T> {
    /// `None` when a row or a pivot is exactly zero; expects finite input.
    /// Step for step the fixed-size `Equilibrated::new` of the parent module
    /// (see there for why the rows are not scaled, only the pivot choice).
    fn new(a: &DMatrix<T>, b: &DMatrix<T>) -> Option<Self> {
        let n = a.nrows();
        let mut m = a.clone();
        let mut inv = DMatrix::<T>::identity(n, n);
        let mut x = b.clone();
        let big: Vec<T> = a
            .row_iter()
            .map(|row| row.iter().fold(T::zero(), |d, v| d.max(v.abs())))
            .collect();
        if big.contains(&T::zero()) {
            return None;
        }
        let mut scale: Vec<T> = big.iter().map(|d| T::one() / *d).collect();
        let mut norm = T::zero();
        for j in 0..n {
            let mut s = T::zero();
            for i in 0..n {
                s += m[(i, j)].abs() * scale[i];
            }
            norm = norm.max(s);
        }
        // Forward elimination; the diagonal of m ends up holding 1 / U_kk.
        for k in 0..n {
            let mut p = k;
            let mut best = m[(k, k)].abs() * scale[k];
            for i in (k + 1)..n {
                let v = m[(i, k)].abs() * scale[i];
                if v > best {
                    best = v;
                    p = i;
                }
            }
            if p != k {
                m.swap_rows(k, p);
                scale.swap(k, p);
                inv.swap_rows(k, p);
                x.swap_rows(k, p);
            }
            if m[(k, k)] == T::zero() {
                return None;
            }
            let r = T::one() / m[(k, k)];
            m[(k, k)] = r;
            for i in (k + 1)..n {
                let l = m[(i, k)] * r;
                for col in (k + 1)..n {
                    let v = m[(k, col)];
                    m[(i, col)] -= l * v;
                }
                subtract_row(&mut inv, i, k, l);
                subtract_row(&mut x, i, k, l);
            }
        }
        // Back substitution, last row first; latest known rows subtracted first.
        for i in (0..n).rev() {
            for k in ((i + 1)..n).rev() {
                let f = m[(i, k)];
                subtract_row(&mut inv, i, k, f);
                subtract_row(&mut x, i, k, f);
            }
            let r = m[(i, i)];
            inv.row_mut(i).scale_mut(r);
            x.row_mut(i).scale_mut(r);
        }
        // ||A_s^-1||_1 = max_j D_jj sum_i |(a^-1)_ij|.
        let condition = condition_from_inverse(norm, &big, |i, j| inv[(i, j)]);
        Some(Self {
            condition,
            solution: x,
        })
    }
}

/// Row `target` of `m` minus `factor` times row `source`, entry by entry.
fn subtract_row<T: RealField + Copy>(m: &mut DMatrix<T>, target: usize, source: usize, factor: T) {
    for col in 0..m.ncols() {
        let v = m[(source, col)];
        m[(target, col)] -= factor * v;
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{DMatrix, SMatrix};

    use super::solve_checked_dynamic;
    use crate::error::Error;
    use crate::linalg::solve_checked;

    #[test]
    fn same_bits_as_the_fixed_size_solve() {
        let a = SMatrix::<f64, 4, 4>::from_fn(|i, j| {
            (0.7 + 1.3 * i as f64 + 0.4 * j as f64 + 0.2 * (i * j) as f64).sin() * (1.0 + i as f64)
        });
        let b = SMatrix::<f64, 4, 2>::from_fn(|i, j| (i as f64 - j as f64).cos());
        let fixed = solve_checked(&a, &b).expect("regular");
        let da = DMatrix::from_fn(4, 4, |i, j| a[(i, j)]);
        let db = DMatrix::from_fn(4, 2, |i, j| b[(i, j)]);
        let dynamic = solve_checked_dynamic(&da, &db).expect("regular");
        assert_eq!(dynamic.as_slice(), fixed.as_slice());
    }

    #[test]
    fn refuses_what_the_fixed_size_solve_refuses() {
        let rank_one = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 4.0]);
        let b = DMatrix::from_element(2, 1, 1.0);
        assert!(matches!(
            solve_checked_dynamic(&rank_one, &b),
            Err(Error::Singular { .. })
        ));
        let near = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0 + 1e-9]);
        let fixed = solve_checked(
            &SMatrix::<f64, 2, 2>::new(1.0, 1.0, 1.0, 1.0 + 1e-9),
            &SMatrix::<f64, 2, 1>::new(1.0, 1.0),
        );
        assert_eq!(
            solve_checked_dynamic(&near, &b).map(|_| ()),
            fixed.map(|_| ())
        );
        let nan = DMatrix::from_row_slice(1, 1, &[f64::NAN]);
        assert_eq!(
            solve_checked_dynamic(&nan, &DMatrix::from_element(1, 1, 1.0)),
            Err(Error::NonFinite { what: "jacobian" })
        );
        let tall = DMatrix::from_element(3, 2, 1.0);
        assert!(matches!(
            solve_checked_dynamic(&tall, &b),
            Err(Error::Singular { .. })
        ));
    }
}
