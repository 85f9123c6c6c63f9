//! The explicit inverse of a row-equilibrated 3 x 3 or 4 x 4 matrix by cofactors, with a
//! certified upper bound of its 1-norm condition number: what the fused control step
//! ([`crate::step`]) solves with instead of an LU factorisation when `N` is 3 or 4.
//!
//! Every cofactor is a short sum of products of 2 x 2 minors, so the whole inverse is a wide,
//! shallow, branch-free program (one division per row scale, none in the elimination),
//! where partial pivoting is a chain of four dependent reciprocals and row exchanges.
//!
//! The bound is rigorous in the standard model of floating-point arithmetic (unit roundoff
//! `u = eps / 2`, `γ_k = k u / (1 - k u)`). For `A_s = D^-1 a` (each row scaled to unit
//! max-abs) with row sums `r_k = sum_j |a_s,kj| >= 1 - 2u` and `P = prod_k r_k`:
//!
//! - each cofactor is evaluated by a fixed expression of depth at most `2N - 3`, so its
//!   computed value is within `γ_(2N-3)` times the same expression on absolute values, which
//!   is the permanent of the absolute minor, at most `P / r_j` for a cofactor of row `j`;
//! - the determinant (a row times its cofactors, depth at most `2N`) is within `γ_(2N) P`;
//! - hence `||A_s^-1||_1 = max_j sum_i |C_ji| / |det|` is at most
//!   `(max_j sum_i |Ĉ_ji| + N γ_c P) / (|det^| - γ_d P)` when `|det^| > γ_d P`, with
//!   `γ_c`, `γ_d` taken one step deeper than the depths above and doubled, which covers the
//!   rounding of `P` and of the bound's own evaluation, and the underflow of products of
//!   entries at most 1 (absolute errors far below `u`);
//! - `A_s` itself is computed (`a_ij` times the rounded `1 / D_ii`): the exact `A_s` differs
//!   entrywise by at most `γ_2`, so `κ_1(A_s) <= K (1 + γ_2) / (1 - γ_2 K)` for the bound `K`
//!   of the computed one (Neumann series), bounded by `K (1 + γ_2) (1 + 2 γ_2 K)` for
//!   `γ_2 K <= 1/2`, which is the figure reported.

use nalgebra::{RealField, SMatrix};

/// Whether [`CofactorInverse`] handles `N x N` matrices.
pub(crate) const fn supported(n: usize) -> bool {
    n == 3 || n == 4
}

/// The cofactors and determinant of the row-equilibrated `A_s = D^-1 a`, the row scales, and
/// the terms of the certified bound of `κ_1(A_s)`.
pub(crate) struct CofactorInverse<T, const N: usize> {
    /// The cofactor matrix `C` of `A_s` (`A_s^-1 = C^T / det`).
    pub cofactors: [[T; N]; N],
    /// `det A_s`.
    pub det: T,
    /// `1 / D_ii`.
    pub scale: [T; N],
    /// `||A_s||_1` times the bound of `|det| ||A_s^-1||_1` (see the module documentation).
    numerator: T,
    /// The lower bound `|det^| - γ_d P` of `|det A_s|`.
    det_low: T,
}

/// `m[i][j]`, or zero outside the matrix (never, for the sizes [`supported`] dispatches).
#[inline(always)]
fn entry<T: RealField + Copy, const N: usize>(m: &[[T; N]; N], i: usize, j: usize) -> T {
    m.get(i)
        .and_then(|row| row.get(j))
        .copied()
        .unwrap_or_else(T::zero)
}

/// `m` resized to `K x K` (entries outside `m` are zero).
#[inline(always)]
fn resized<T: RealField + Copy, const N: usize, const K: usize>(m: &[[T; N]; N]) -> [[T; K]; K] {
    core::array::from_fn(|i| core::array::from_fn(|j| entry(m, i, j)))
}

/// The 2 x 2 minor of rows `r0, r1` and columns `c0, c1`. A function rather than a closure:
/// closures carry no inline attribute, and LLVM left them as calls once the step's tail was
/// inlined into the fused step across the crate boundary (16 % of the H4 step).
#[inline(always)]
fn minor<T: RealField + Copy, const K: usize>(
    a: &[[T; K]; K],
    [r0, r1]: [usize; 2],
    [c0, c1]: [usize; 2],
) -> T {
    a[r0][c0] * a[r1][c1] - a[r1][c0] * a[r0][c1]
}

/// The cofactor matrix of a 3 x 3 matrix: each entry a signed 2 x 2 minor.
#[inline(always)]
fn cofactors3<T: RealField + Copy>(a: &[[T; 3]; 3]) -> [[T; 3]; 3] {
    let (r12, r02, r01) = ([1, 2], [0, 2], [0, 1]);
    [
        [
            minor(a, r12, [1, 2]),
            -minor(a, r12, [0, 2]),
            minor(a, r12, [0, 1]),
        ],
        [
            -minor(a, r02, [1, 2]),
            minor(a, r02, [0, 2]),
            -minor(a, r02, [0, 1]),
        ],
        [
            minor(a, r01, [1, 2]),
            -minor(a, r01, [0, 2]),
            minor(a, r01, [0, 1]),
        ],
    ]
}

/// The minors of rows `r0, r1` of a 4 x 4 matrix on the column pairs 01 02 03 12 13 23.
#[inline(always)]
fn pair_minors<T: RealField + Copy>(a: &[[T; 4]; 4], rows: [usize; 2]) -> [T; 6] {
    [
        minor(a, rows, [0, 1]),
        minor(a, rows, [0, 2]),
        minor(a, rows, [0, 3]),
        minor(a, rows, [1, 2]),
        minor(a, rows, [1, 3]),
        minor(a, rows, [2, 3]),
    ]
}

/// Row `x` expanded against the six minors `k` of the other pair of rows: entry `j` is
/// `(-1)^j` times the 3 x 3 minor of `x`'s pair without column `j`.
#[inline(always)]
fn expanded<T: RealField + Copy>(x: &[T; 4], k: &[T; 6]) -> [T; 4] {
    [
        x[1] * k[5] - x[2] * k[4] + x[3] * k[3],
        -(x[0] * k[5] - x[2] * k[2] + x[3] * k[1]),
        x[0] * k[4] - x[1] * k[2] + x[3] * k[0],
        -(x[0] * k[3] - x[1] * k[1] + x[2] * k[0]),
    ]
}

/// The cofactor matrix of a 4 x 4 matrix from the twelve 2 x 2 minors of rows {0, 1} and
/// rows {2, 3} (Laplace expansion along those pairs).
#[inline(always)]
fn cofactors4<T: RealField + Copy>(a: &[[T; 4]; 4]) -> [[T; 4]; 4] {
    // Minors of rows 0, 1 (s) and of rows 2, 3 (c).
    let (s, c) = (pair_minors(a, [0, 1]), pair_minors(a, [2, 3]));
    // C_ij is the cofactor of entry (i, j): rows 0, 1 expand against the c minors of the
    // other three columns, rows 2, 3 against the s minors; expanded(row i of the pair) is
    // (-1)^j times the minor of the other row, hence the signs (-1)^(i + j).
    let (e0, e2) = (expanded(&a[0], &c), expanded(&a[2], &s));
    [
        expanded(&a[1], &c),
        [-e0[0], -e0[1], -e0[2], -e0[3]],
        expanded(&a[3], &s),
        [-e2[0], -e2[1], -e2[2], -e2[3]],
    ]
}

/// `(A_s, 1 / D_ii)`: the rows of `a` scaled to unit max-abs (row-major), `None` for a zero
/// row.
// Indices are loop counters bounded by N.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
pub(crate) fn equilibrated_rows<T: RealField + Copy, const N: usize>(
    a: &SMatrix<T, N, N>,
) -> Option<([[T; N]; N], [T; N])> {
    let mut m = [[T::zero(); N]; N];
    let mut scale = [T::zero(); N];
    for i in 0..N {
        let mut d = T::zero();
        for j in 0..N {
            d = d.max(a[(i, j)].abs());
        }
        if d == T::zero() {
            return None;
        }
        scale[i] = T::one() / d;
        for j in 0..N {
            m[i][j] = a[(i, j)] * scale[i];
        }
    }
    Some((m, scale))
}

impl<T: RealField + Copy, const N: usize> CofactorInverse<T, N> {
    /// `None` when `N` is not [`supported`] or a row is zero. Expects finite input.
    // Indices are loop counters bounded by N.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    pub fn new(a: &SMatrix<T, N, N>) -> Option<Self> {
        if !supported(N) {
            return None;
        }
        let (m, scale) = equilibrated_rows(a)?;
        let cofactors: [[T; N]; N] = if N == 3 {
            resized(&cofactors3(&resized::<T, N, 3>(&m)))
        } else {
            resized(&cofactors4(&resized::<T, N, 4>(&m)))
        };
        // Along row 0: det = sum_j a_0j C_0j.
        let mut det = T::zero();
        for j in 0..N {
            det += m[0][j] * cofactors[0][j];
        }
        let (numerator, det_low) = bound_terms(&m, &cofactors, det);
        Some(Self {
            cofactors,
            det,
            scale,
            numerator,
            det_low,
        })
    }

    /// Whether `κ_1(A_s) <= limit` is certified: `K (1 + γ_2) (1 + 2 γ_2 K) <= limit` for
    /// `K = numerator / det_low`, tested without a division as `numerator <= L det_low`
    /// with `L = limit / ((1 + γ_2) (1 + 2 γ_2 limit))` (then also `γ_2 K <= 1/2`, as
    /// `γ_2 limit` is: `limit` is `1 / sqrt(eps)`). False for a non-finite value.
    #[inline(always)]
    pub fn certifies(&self, limit: T) -> bool {
        let g2 = gamma::<T>(2);
        let two = T::one() + T::one();
        let l = limit / ((T::one() + g2) * (T::one() + two * g2 * limit));
        let ok = self.det_low > T::zero() && self.numerator <= l * self.det_low;
        ok && (g2 * limit <= T::one() / two) && self.numerator.is_finite()
    }

    /// The certified bound itself (infinite when the determinant is within its error bound).
    #[cfg(test)]
    pub fn condition_bound(&self) -> T {
        if self.det_low <= T::zero() {
            return T::max_value().unwrap_or_else(T::one);
        }
        let k = self.numerator / self.det_low;
        let g2 = gamma::<T>(2);
        k * (T::one() + g2) * (T::one() + (T::one() + T::one()) * g2 * k)
    }
}

/// `max_j sum_i |f(j, i)|` over `0..N` (the line `j` with the largest absolute sum).
#[inline(always)]
fn max_abs_sum<T: RealField + Copy, const N: usize>(f: impl Fn(usize, usize) -> T) -> T {
    let mut norm = T::zero();
    for j in 0..N {
        let mut s = T::zero();
        for i in 0..N {
            s += f(j, i).abs();
        }
        norm = norm.max(s);
    }
    norm
}

/// `||m||_1`, the largest column sum of `|m_ij|` (`m` row-major).
#[inline(always)]
pub(crate) fn one_norm<T: RealField + Copy, const N: usize>(m: &[[T; N]; N]) -> T {
    max_abs_sum::<T, N>(|j, i| m[i][j])
}

/// `γ_k = k u / (1 - k u)` of `T`.
#[inline(always)]
fn gamma<T: RealField + Copy>(k: usize) -> T {
    let u = T::default_epsilon() / (T::one() + T::one());
    let ku = u * nalgebra::convert::<f64, T>(k as f64);
    ku / (T::one() - ku)
}

/// `(||A_s||_1 (max_j sum_i |Ĉ_ji| + N γ_c P), |det^| - γ_d P)` from the computed `A_s`
/// (`m`), its cofactors and determinant: `κ_1` of the computed `A_s` is at most their
/// quotient when the second is positive (module documentation).
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn bound_terms<T: RealField + Copy, const N: usize>(
    m: &[[T; N]; N],
    cofactors: &[[T; N]; N],
    det: T,
) -> (T, T) {
    let n: T = nalgebra::convert(N as f64);
    let two = T::one() + T::one();
    let (gamma_c, gamma_d) = (two * gamma::<T>(2 * N - 2), two * gamma::<T>(2 * N + 1));
    let mut p = T::one();
    for row in m {
        let mut r = T::zero();
        for v in row {
            r += v.abs();
        }
        p *= r;
    }
    // Column j of A_s^-1 is row j of C over det; its error term N γ_c P / r_j is at most
    // N γ_c P (1 + 3u) since r_j >= 1 - 2u, within the doubling of γ_c.
    let inv_norm = max_abs_sum::<T, N>(|j, i| cofactors[j][i]);
    let norm = one_norm(m);
    (norm * (inv_norm + n * gamma_c * p), det.abs() - gamma_d * p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg;
    use crate::rng::Rng;
    use nalgebra::{Matrix3, Matrix4};

    /// `C^T / det` is the inverse of `A_s`, and the bound is above the exact condition of
    /// [`linalg::equilibrated_condition`], on random and near-singular 3 x 3 and 4 x 4 matrices
    /// with rows scaled over four decades.
    fn inverse_and_bound<const N: usize>(seed: u64) {
        let mut rng = Rng::new(seed);
        for k in 0..2000 {
            let eps = 10f64.powf(-12.0 * (k as f64 / 2000.0));
            let mut a = SMatrix::<f64, N, N>::from_fn(|_, _| rng.uniform(-1.0, 1.0));
            let (c0, c1) = (rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
            for i in 0..N {
                a[(i, N - 1)] = c0 * a[(i, 0)] + c1 * a[(i, 1)] + eps * rng.uniform(-1.0, 1.0);
                let s = 10f64.powf(rng.uniform(-2.0, 2.0));
                for j in 0..N {
                    a[(i, j)] *= s;
                }
            }
            let exact = linalg::equilibrated_condition(&a);
            let inv = CofactorInverse::new(&a).unwrap();
            let bound = inv.condition_bound();
            assert!(bound >= exact, "{bound} < {exact}");
            assert_eq!(
                inv.certifies(1e8),
                bound <= 1e8 / (1.0 + 2.0 * gamma::<f64>(2) * 1e8)
            );
            if exact < 1e6 {
                // The bound is tight away from a singularity.
                assert!(bound <= exact * (1.0 + 1e-6), "{bound} at {exact}");
                let s = SMatrix::<f64, N, N>::from_fn(|i, j| a[(i, j)] * inv.scale[i]);
                let x = SMatrix::<f64, N, N>::from_fn(|i, j| inv.cofactors[j][i] / inv.det);
                let residual = (x * s - SMatrix::<f64, N, N>::identity()).amax();
                assert!(
                    residual < 1e-14 * exact,
                    "residual {residual:e} at {exact:e}"
                );
            }
        }
    }

    #[test]
    fn inverse_and_bound_3x3() {
        inverse_and_bound::<3>(0xc0f3);
    }

    #[test]
    fn inverse_and_bound_4x4() {
        inverse_and_bound::<4>(0xc0f4);
    }

    #[test]
    fn cofactors_of_known_matrices() {
        let a = Matrix4::new(
            2.0, -1.0, 0.5, 3.0, 1.0, 4.0, -2.0, 0.0, 0.0, 1.5, 3.0, -1.0, -2.0, 0.0, 1.0, 5.0,
        );
        let rows: [[f64; 4]; 4] = core::array::from_fn(|i| core::array::from_fn(|j| a[(i, j)]));
        let c = cofactors4(&rows);
        let det = (0..4).map(|j| rows[0][j] * c[0][j]).sum::<f64>();
        let inv = a.try_inverse().unwrap();
        assert!((det - a.determinant()).abs() < 1e-12);
        for i in 0..4 {
            for j in 0..4 {
                assert!((c[j][i] / det - inv[(i, j)]).abs() < 1e-14, "({i}, {j})");
            }
        }
        let b = Matrix3::new(1.0, 2.0, -1.0, 0.5, -3.0, 2.0, 4.0, 1.0, 1.0);
        let rows: [[f64; 3]; 3] = core::array::from_fn(|i| core::array::from_fn(|j| b[(i, j)]));
        let c = cofactors3(&rows);
        let det = (0..3).map(|j| rows[0][j] * c[0][j]).sum::<f64>();
        let inv = b.try_inverse().unwrap();
        for i in 0..3 {
            for j in 0..3 {
                assert!((c[j][i] / det - inv[(i, j)]).abs() < 1e-14, "({i}, {j})");
            }
        }
        assert!(CofactorInverse::<f64, 4>::new(&Matrix4::zeros()).is_none());
    }
}
