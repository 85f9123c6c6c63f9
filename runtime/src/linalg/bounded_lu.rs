//! The row-equilibrated LU with partial pivoting and a certified upper bound of its
//! condition number: the fast path of the fused step (`crate::step`) and of Newton's FKM
//! (`crate::fkm`), which accept a solve only when the bound is within the singularity limit
//! and otherwise leave the decision to the exact path ([`super::solve_checked`]).

use nalgebra::{RealField, SMatrix, SVector};

use super::cofactor;
use super::unrolled;

/// `P A_s = L U` for the row-equilibrated `A_s = D^-1 a` (partial pivoting), with the upper
/// bound `||A_s||_1 ||M(U)^-1||_1 ||M(L)^-1||_1` of `κ_1(A_s)` (`M(.)` the comparison matrix:
/// `|t_ii|` on the diagonal, `-|t_ij|` off it).
pub(crate) struct BoundedLu<T, const N: usize> {
    /// `U` on and above the diagonal, the multipliers of `L` below it.
    lu: [[T; N]; N],
    /// `1 / U_kk`.
    inv_pivot: [T; N],
    /// Row `i` of `P A_s` is row `perm[i]` of `A_s`.
    perm: [usize; N],
    /// `1 / D_ii`, of the original rows.
    scale: [T; N],
    /// `||A_s||_1 ||M(U)^-1||_1 ||M(L)^-1||_1 >= κ_1(A_s)`.
    pub condition_bound: T,
}

impl<T: RealField + Copy, const N: usize> BoundedLu<T, N> {
    /// `None` for a zero row or a zero pivot. Expects finite input.
    // Indices are loop counters bounded by N, or entries of `perm` (a permutation of 0..N).
    #[allow(clippy::needless_range_loop, clippy::manual_swap)]
    #[inline(always)]
    pub fn new(a: &SMatrix<T, N, N>) -> Option<Self> {
        let (mut m, scale) = cofactor::equilibrated_rows(a)?;
        let mut perm: [usize; N] = core::array::from_fn(|i| i);
        let norm = cofactor::one_norm(&m);
        let mut inv_pivot = [T::zero(); N];
        // Row exchanges by comparing each candidate with the pivot row and moving elements,
        // so that every index is a constant once `unrolled!` writes the loop out.
        unrolled!(k in 0..N => {
            let mut p = k;
            let mut best = m[k][k].abs();
            for i in (k + 1)..N {
                let v = m[i][k].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            for i in (k + 1)..N {
                if i == p {
                    for c in 0..N {
                        let t = m[k][c];
                        m[k][c] = m[i][c];
                        m[i][c] = t;
                    }
                    let t = perm[k];
                    perm[k] = perm[i];
                    perm[i] = t;
                }
            }
            if m[k][k] == T::zero() {
                return None;
            }
            let r = T::one() / m[k][k];
            inv_pivot[k] = r;
            for i in (k + 1)..N {
                let l = m[i][k] * r;
                m[i][k] = l;
                for c in (k + 1)..N {
                    m[i][c] -= l * m[k][c];
                }
            }
        });
        // ||M(U)^-1||_1 = max of z, M(U)^T z = 1 (forward substitution).
        let mut z = [T::zero(); N];
        let mut u_norm = T::zero();
        for k in 0..N {
            let mut s = T::one();
            for i in 0..k {
                s += m[i][k].abs() * z[i];
            }
            z[k] = s * inv_pivot[k].abs();
            u_norm = u_norm.max(z[k]);
        }
        // ||M(L)^-1||_1 = max of z, M(L)^T z = 1 (back substitution, unit diagonal).
        let mut l_norm = T::zero();
        for t in 0..N {
            let k = N - 1 - t;
            let mut s = T::one();
            for i in (k + 1)..N {
                s += m[i][k].abs() * z[i];
            }
            z[k] = s;
            l_norm = l_norm.max(s);
        }
        Some(Self {
            lu: m,
            inv_pivot,
            perm,
            scale,
            condition_bound: norm * u_norm * l_norm,
        })
    }

    /// `y` with `a^T y = b`: `A_s^T z = b` by `U^T w = b`, `L^T v = w`, `z = P^T v`, then
    /// `y = D^-1 z`.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    pub fn solve_transposed(&self, b: &SVector<T, N>) -> SVector<T, N> {
        let m = &self.lu;
        let mut v = [T::zero(); N];
        for k in 0..N {
            let mut s = b[k];
            for i in 0..k {
                s -= m[i][k] * v[i];
            }
            v[k] = s * self.inv_pivot[k];
        }
        for t in 0..N {
            let k = N - 1 - t;
            let mut s = v[k];
            for i in (k + 1)..N {
                s -= m[i][k] * v[i];
            }
            v[k] = s;
        }
        // z = P^T v: z[perm[i]] = v[i], by comparisons so every index stays a constant.
        let mut y = SVector::<T, N>::zeros();
        for i in 0..N {
            for j in 0..N {
                if self.perm[i] == j {
                    y[j] = v[i] * self.scale[j];
                }
            }
        }
        y
    }

    /// `x` with `a x = b`: `A_s x = D^-1 b` by `L y = P D^-1 b`, `U x = y`.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    pub fn solve(&self, b: &SVector<T, N>) -> SVector<T, N> {
        let m = &self.lu;
        let mut y = [T::zero(); N];
        for i in 0..N {
            // Row i of P D^-1 b, by comparisons so every index stays a constant.
            let mut s = T::zero();
            for j in 0..N {
                if self.perm[i] == j {
                    s = b[j] * self.scale[j];
                }
            }
            for k in 0..i {
                s -= m[i][k] * y[k];
            }
            y[i] = s;
        }
        let mut x = SVector::<T, N>::zeros();
        for t in 0..N {
            let k = N - 1 - t;
            let mut s = y[k];
            for j in (k + 1)..N {
                s -= m[k][j] * x[j];
            }
            x[k] = s * self.inv_pivot[k];
        }
        x
    }
}

/// What a fast path's bound must not exceed: 63/64 of the singularity limit (the margin
/// keeps the matrices whose exact figure the exact path could round across the limit there).
#[inline(always)]
pub(crate) fn guard_limit<T: RealField + Copy>() -> T {
    nalgebra::convert(super::singularity_limit::<T>() * (63.0 / 64.0))
}

/// Whether `bound` passes the guard: finite and at most [`guard_limit`].
#[inline(always)]
pub(crate) fn within_limit<T: RealField + Copy>(bound: T) -> bool {
    bound <= guard_limit() && bound.is_finite()
}

/// `a^-1 b` when the LU's bound certifies `a` within 63/64 of the singularity limit (so the
/// exact condition of [`super::solve_checked`] is within the limit too), `None` otherwise
/// (non-finite input, a zero row or pivot, the bound, a non-finite result): then the exact
/// path decides. One factorisation, no inverse.
#[inline(always)]
pub(crate) fn certified_solve<T: RealField + Copy, const N: usize>(
    a: &SMatrix<T, N, N>,
    b: &SVector<T, N>,
) -> Option<SVector<T, N>> {
    if !(super::all_finite(a) & super::all_finite(b)) {
        return None;
    }
    let lu = BoundedLu::new(a)?;
    if !within_limit(lu.condition_bound) {
        return None;
    }
    let x = lu.solve(b);
    super::all_finite(&x).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg;
    use nalgebra::{Matrix4, Vector4};

    /// The bound is above the exact condition of `solve_jacobian`'s factorisation, and the
    /// solves solve.
    #[test]
    fn bound_holds_and_the_solves_solve() {
        let a = Matrix4::new(
            1e3, 2.0, -3.0, 0.5, 0.1, -4.0, 1.0, 2.0, 3.0, 1.0, 1e-2, -1.0, 2.0, 0.0, 5.0, 1e2,
        );
        let lu = BoundedLu::new(&a).unwrap();
        let exact = linalg::equilibrated_condition(&a);
        assert!(
            lu.condition_bound >= exact * (1.0 - 1e-12),
            "{} < {exact}",
            lu.condition_bound
        );
        let b = Vector4::new(1.0, -2.0, 0.5, 3.0);
        let y = lu.solve_transposed(&b);
        assert!((a.transpose() * y - b).norm() < 1e-12);
        let x = lu.solve(&b);
        assert!((a * x - b).norm() < 1e-12);
    }
}
