//! Small dense linear algebra for the kinematic models: Jacobian solves with
//! a conditioning check, and the TEJ (the pseudo-inverse of the extended
//! Jacobian used for redundant sensing).
//!
//! Everything here is generic over `T: RealField + Copy` and works on
//! fixed-size `nalgebra` matrices only, so no function allocates. None of them
//! panics: bad input is reported through [`Error`].
//!
//! The LU factorisation is this module's own (partial pivoting on an
//! `SMatrix`): nalgebra's `LU` needs `Const<N>: DimMin<Const<N>>`, a typenum
//! bound that every generic caller (and the [`ParallelRobot`] trait) would
//! have to repeat.
//!
//! [`ParallelRobot`]: crate::ParallelRobot

use nalgebra::{Cholesky, RealField, SMatrix, SVector};
// Without std, `f64::sqrt` is the trait method (libm); with std the inherent one.
#[cfg(not(feature = "std"))]
use nalgebra::ComplexField as _;

use crate::error::{Error, Result};

pub(crate) mod bounded_lu;
pub(crate) mod cofactor;
#[cfg(feature = "std")]
mod dynamic;
#[cfg(feature = "std")]
pub use dynamic::solve_checked_dynamic;

/// Largest acceptable row-equilibrated condition number for scalar type `T`:
/// `1 / sqrt(eps_T)` (f64: about 6.7e7, f32: about 2.9e3).
///
/// Solving with a matrix of condition `κ` loses about `log10(κ)` significant
/// digits. Past `1/sqrt(eps)` more than half of the digits of `T` are gone, so
/// the answer (a Jacobian near a singular pose) is refused rather than returned
/// with mostly noise in it.
pub fn singularity_limit<T: RealField + Copy>() -> f64 {
    let eps = to_f64(T::default_epsilon());
    1.0 / eps.sqrt()
}

/// `Err(Singular { condition })` when `condition` is NaN or above
/// [`singularity_limit`] for `T`: the conditioning check of every solve.
#[inline(always)]
pub(crate) fn check_condition<T: RealField + Copy>(condition: f64) -> Result<()> {
    if condition.is_nan() || condition > singularity_limit::<T>() {
        return Err(Error::Singular { condition });
    }
    Ok(())
}

/// `||A_s||_1 ||A_s^-1||_1` from `norm = ||A_s||_1`, the row scales
/// `big = D_ii` (`n`) and the entries `inverse(i, j)` of `a^-1` (`n x n`):
/// `||A_s^-1||_1 = max_j D_jj sum_i |(a^-1)_ij|`, each column summed from the
/// last row up (the first row is known last). Infinite when an entry of the
/// inverse or its norm is not finite.
#[inline(always)]
pub(crate) fn condition_from_inverse<T: RealField + Copy>(
    norm: T,
    big: &[T],
    inverse: impl Fn(usize, usize) -> T,
) -> f64 {
    let mut finite = true;
    let mut inv_norm = T::zero();
    for (j, &d) in big.iter().enumerate() {
        let mut s = T::zero();
        for i in (0..big.len()).rev() {
            let v = inverse(i, j);
            finite &= v.is_finite();
            s += v.abs();
        }
        inv_norm = inv_norm.max(s * d);
    }
    if finite && inv_norm.is_finite() {
        to_f64(norm) * to_f64(inv_norm)
    } else {
        f64::INFINITY
    }
}

/// Row-equilibrated 1-norm condition number of the `N x N` matrix `a`.
///
/// With `D = diag(max_j |a_ij|)` (each row scaled to unit max-abs) and
/// `A_s = D^-1 a`, returns `κ_1(A_s) = ||A_s||_1 ||A_s^-1||_1`, the inverse
/// coming from an LU factorisation with partial pivoting.
///
/// Rows are scaled because each row of `J_x` is one closure equation, whose
/// scale is arbitrary (`|A - B|^2 - L^2` or `|A - B| - L` give the same
/// kinematics). Columns stay in SI (m for translations, rad for rotations):
/// a parallel singularity is a pose direction the constraints stop holding,
/// i.e. a column (or combination of columns) going to zero, and scaling the
/// columns would hide exactly that.
///
/// Returns `f64::INFINITY` when a row is exactly zero, a pivot is exactly
/// zero, or the inverse overflows; `f64::NAN` when `a` holds a NaN.
pub fn equilibrated_condition<T: RealField + Copy, const N: usize>(a: &SMatrix<T, N, N>) -> f64 {
    if !all_finite(a) {
        return f64::NAN;
    }
    match Equilibrated::<0, T, N>::new(a, None) {
        Some(eq) => eq.condition,
        None => f64::INFINITY,
    }
}

/// Velocity Jacobian `J = jx^-1 jq` (`N x N`), so that `xdot = J qdot` when the
/// closure gives `jx xdot = jq qdot`.
///
/// Solved with an LU factorisation of `jx` with row-equilibrated partial
/// pivoting, whose explicit inverse gives the exact condition number (see
/// [`equilibrated_condition`]). When `jq` is diagonal (every generated robot:
/// each closure equation involves its own chain's joint only), `J` is that
/// inverse with its columns scaled, `J = jx^-1 diag(jq)`, so the elimination
/// carries no right-hand side besides the identity; otherwise `jq` is
/// eliminated alongside the identity.
///
/// # Errors
/// - [`Error::NonFinite`] `{ what: "jacobian" }` if `jx` or `jq` holds a NaN or
///   infinity;
/// - [`Error::Singular`] if the equilibrated condition of `jx` exceeds
///   [`singularity_limit`] (a parallel singularity), with that condition;
/// - [`Error::NonFinite`] `{ what: "result" }` if `J` overflows.
pub fn solve_jacobian<T: RealField + Copy, const N: usize>(
    jx: &SMatrix<T, N, N>,
    jq: &SMatrix<T, N, N>,
) -> Result<SMatrix<T, N, N>> {
    if !is_diagonal(jq) {
        return solve_checked(jx, jq);
    }
    solve_diagonal(jx, jq)
}

/// [`solve_jacobian`] for a diagonal `jq`. Not inlined: the unrolled
/// factorisation is large, and inlined into a caller that keeps other values
/// live (the control step) it spills more and was measured slower there.
#[inline(never)]
fn solve_diagonal<T: RealField + Copy, const N: usize>(
    jx: &SMatrix<T, N, N>,
    jq: &SMatrix<T, N, N>,
) -> Result<SMatrix<T, N, N>> {
    if !both_finite(jx, jq) {
        return Err(Error::NonFinite { what: "jacobian" });
    }
    let eq = checked_inverse(jx)?;
    // jx^-1 jq with jq diagonal: column j of jx^-1 times jq_jj.
    let j = SMatrix::from_fn(|i, j| eq.inverse[i][j] * jq[(j, j)]);
    if !finite_matrix(&j) {
        return Err(Error::NonFinite { what: "result" });
    }
    Ok(j)
}

/// [`all_finite`] of `a` and of `b`, not inlined (see [`finite_matrix`]).
#[inline(never)]
fn both_finite<T: RealField + Copy, const N: usize>(
    a: &SMatrix<T, N, N>,
    b: &SMatrix<T, N, N>,
) -> bool {
    all_finite(a) & all_finite(b)
}

/// [`all_finite`], not inlined: the checks of the inputs and of the result
/// of [`solve_jacobian`], inlined, lengthen the live ranges around the
/// factorisation, which then spills more (measured for `N = 4`: ~73 ns per
/// solve with the calls, ~88 ns without).
#[inline(never)]
fn finite_matrix<T: RealField + Copy, const N: usize>(m: &SMatrix<T, N, N>) -> bool {
    all_finite(m)
}

/// Whether every off-diagonal entry of `m` is zero.
fn is_diagonal<T: RealField + Copy, const N: usize>(m: &SMatrix<T, N, N>) -> bool {
    let mut diagonal = true;
    for j in 0..N {
        for i in 0..N {
            diagonal &= i == j || m[(i, j)] == T::zero();
        }
    }
    diagonal
}

/// The equilibrated inverse of a finite `a`, with the `Singular` checks of
/// [`solve_jacobian`].
#[inline(always)]
fn checked_inverse<T: RealField + Copy, const N: usize>(
    a: &SMatrix<T, N, N>,
) -> Result<Equilibrated<0, T, N>> {
    let eq = Equilibrated::<0, T, N>::new(a, None).ok_or(Error::Singular {
        condition: f64::INFINITY,
    })?;
    check_condition::<T>(eq.condition)?;
    Ok(eq)
}

/// `a^-1 b` for an `N x C` right-hand side `b`, with the checks and errors
/// of [`solve_jacobian`] (which is this with `C = N`); FKM uses it with
/// `C = 1` for its Newton steps. [`solve_checked_dynamic`] is the same
/// solve for run-time sizes.
///
/// # Errors
/// [`Error::NonFinite`] `{ what: "jacobian" }` for a non-finite `jx` or `b`,
/// [`Error::Singular`] past [`singularity_limit`], [`Error::NonFinite`]
/// `{ what: "result" }` if the solution overflows.
pub fn solve_checked<T: RealField + Copy, const N: usize, const C: usize>(
    jx: &SMatrix<T, N, N>,
    b: &SMatrix<T, N, C>,
) -> Result<SMatrix<T, N, C>> {
    check_finite("jacobian", jx)?;
    check_finite("jacobian", b)?;
    let eq = Equilibrated::new(jx, Some(b)).ok_or(Error::Singular {
        condition: f64::INFINITY,
    })?;
    check_condition::<T>(eq.condition)?;
    let x = SMatrix::from_fn(|i, j| eq.solution[i][j]);
    check_finite("result", &x)?;
    Ok(x)
}

/// The TEJ `M+ = (M^T W M)^-1 M^T W` (`N x (N+R)`) of the extended Jacobian
/// `M = [I_N; H]` (`(N+R) x N`) with weights `W = diag(1, .., 1, w)`.
///
/// `h` is the `R x N` sensitivity of the redundant measured quantities to the
/// motors and `w` their `R` weights (motors weigh 1). `M+` is returned as its
/// two column blocks, the motor block (`N x N`) and the sensor block
/// (`N x R`), because `N + R` cannot be written as a const generic on stable
/// Rust. With `A = I + H^T diag(w) H` (symmetric positive definite when
/// `w > 0`):
///
/// `motor = A^-1`, `sensor = A^-1 H^T diag(w)`.
///
/// With `R = 0` this is the identity.
///
/// # Errors
/// - [`Error::NonFinite`] `{ what: "sensor jacobian" }` / `{ what: "weights" }`
///   for non-finite `h` / `w`;
/// - [`Error::Singular`] `{ condition: INFINITY }` if `A` is not positive
///   definite (the Cholesky factorisation fails; only non-positive weights
///   can cause it);
/// - [`Error::NonFinite`] `{ what: "result" }` if the blocks overflow.
pub fn tej<T: RealField + Copy, const N: usize, const R: usize>(
    h: &SMatrix<T, R, N>,
    w: &SVector<T, R>,
) -> Result<(SMatrix<T, N, N>, SMatrix<T, N, R>)> {
    check_finite("sensor jacobian", h)?;
    check_finite("weights", w)?;
    // H^T diag(w): column k of H^T scaled by w_k.
    let mut htw = h.transpose();
    for (mut col, &wk) in htw.column_iter_mut().zip(w.iter()) {
        col *= wk;
    }
    let a = SMatrix::<T, N, N>::identity() + htw * h;
    let chol = Cholesky::new(a).ok_or(Error::Singular {
        condition: f64::INFINITY,
    })?;
    let motor = chol.inverse();
    let sensor = chol.solve(&htw);
    check_finite("result", &motor)?;
    check_finite("result", &sensor)?;
    Ok((motor, sensor))
}

/// Closed-form TEJ for one redundant sensor (`R = 1`) of sensitivity `j`
/// (`N`, the single row of `H` as a column) and weight `w`, by
/// Sherman-Morrison:
///
/// `motor = I - w j j^T / (1 + w |j|^2)` (`N x N`),
/// `sensor = w j / (1 + w |j|^2)` (`N`).
///
/// For `w = 1` this is the formula of the H4 paper:
/// `M+ = [I - j j^T / (1 + |j|^2), j / (1 + |j|^2)]`.
/// Gives the same blocks as [`tej`] with `H = j^T`, without a factorisation.
///
/// # Errors
/// - [`Error::NonFinite`] for non-finite `j` (`"sensor jacobian"`) or `w`
///   (`"weights"`), or an overflowing result (`"result"`);
/// - [`Error::Singular`] `{ condition: INFINITY }` if `1 + w |j|^2 <= 0`, the
///   case where `A = I + w j j^T` is not positive definite and [`tej`] fails
///   too.
pub fn tej_rank_one<T: RealField + Copy, const N: usize>(
    j: &SVector<T, N>,
    w: T,
) -> Result<(SMatrix<T, N, N>, SVector<T, N>)> {
    check_finite("sensor jacobian", j)?;
    if !w.is_finite() {
        return Err(Error::NonFinite { what: "weights" });
    }
    let d = T::one() + w * j.norm_squared();
    if d <= T::zero() {
        return Err(Error::Singular {
            condition: f64::INFINITY,
        });
    }
    let sensor = j * (w / d);
    let motor = SMatrix::<T, N, N>::identity() - sensor * j.transpose();
    check_finite("result", &motor)?;
    check_finite("result", &sensor)?;
    Ok((motor, sensor))
}

/// Modified joint error `e = motor e_q + sensor e_r` (`N`), i.e. `M+ [e_q; e_r]`
/// with `e_q` the `N` motor errors and `e_r` the `R` sensor errors (measured
/// quantity units, reading / ratio).
pub fn apply_tej<T: RealField + Copy, const N: usize, const R: usize>(
    motor: &SMatrix<T, N, N>,
    sensor: &SMatrix<T, N, R>,
    eq: &SVector<T, N>,
    er: &SVector<T, R>,
) -> SVector<T, N> {
    motor * eq + sensor * er
}

/// `Err(NonFinite { what })` unless every entry of the `R x C` matrix `m` is
/// finite; generated functions call it on their inputs and results.
///
/// # Errors
/// [`Error::NonFinite`] `{ what }` for a NaN or an infinity in `m`.
#[inline]
pub fn check_finite<T: RealField + Copy, const R: usize, const C: usize>(
    what: &'static str,
    m: &SMatrix<T, R, C>,
) -> Result<()> {
    if all_finite(m) {
        Ok(())
    } else {
        Err(Error::NonFinite { what })
    }
}

/// `true` when every entry of the `R x C` matrix `m` is finite (no NaN, no
/// infinity).
pub fn all_finite<T: RealField + Copy, const R: usize, const C: usize>(
    m: &SMatrix<T, R, C>,
) -> bool {
    all_finite_slice(m.as_slice())
}

/// `true` when every value of `values` is finite (no NaN, no infinity).
#[inline(always)]
#[allow(clippy::eq_op)] // v - v is the test
pub fn all_finite_slice<T: RealField + Copy>(values: &[T]) -> bool {
    // No early exit and no branch: v - v is 0 for a finite v and NaN for an
    // infinity or a NaN, and a NaN survives any sum. One subtraction and one
    // addition per entry (two running sums halve the chain of additions),
    // where testing each entry's exponent takes about five integer operations.
    let mut acc = [T::zero(); 2];
    for (k, v) in values.iter().enumerate() {
        acc[k % 2] += *v - *v;
    }
    acc[0] + acc[1] == T::zero()
}

/// `v` as an `f64`, for error reports; NaN if `T` cannot be represented.
pub fn to_f64<T: RealField + Copy>(v: T) -> f64 {
    nalgebra::try_convert::<T, f64>(v).unwrap_or(f64::NAN)
}

/// Runs `$body` for `$k = 0, 1, .., $n - 1` (`$n` a constant), written out as
/// eight straight-line copies (each guarded by `$k < $n`, which folds) and a
/// loop for `$k >= 8`.
///
/// With `N` a const generic, LLVM does not fully unroll the nested loops of a
/// factorisation on its own (the outer loop's body is too large), so the
/// matrices stay in memory and every inner loop keeps its own counter. Written
/// out like this, each copy of the body has constant bounds, its inner loops
/// unroll, and the arrays are split into scalars.
macro_rules! unrolled {
    ($k:ident in 0..$n:expr => $body:block) => {{
        unrolled!(@one $k, $n, 0, $body);
        unrolled!(@one $k, $n, 1, $body);
        unrolled!(@one $k, $n, 2, $body);
        unrolled!(@one $k, $n, 3, $body);
        unrolled!(@one $k, $n, 4, $body);
        unrolled!(@one $k, $n, 5, $body);
        unrolled!(@one $k, $n, 6, $body);
        unrolled!(@one $k, $n, 7, $body);
        for $k in 8..$n $body
    }};
    (@one $k:ident, $n:expr, $v:literal, $body:block) => {{
        let $k: usize = $v;
        if $k < $n $body
    }};
}
// The fused step's factorisation (`crate::step`) is written out the same way.
pub(crate) use unrolled;

/// Gaussian elimination with row-equilibrated partial pivoting on the
/// augmented matrix `[a | I | b]`: the condition number of the
/// row-equilibrated `A_s = D^-1 a` (from its explicit inverse), the inverse
/// `a^-1` and, alongside, the solution of `a x = b` (`C = 0`: none).
struct Equilibrated<const C: usize, T, const N: usize> {
    /// `κ_1(A_s)`.
    condition: f64,
    /// `a^-1` (row-major); `A_s^-1 = a^-1 D`.
    inverse: [[T; N]; N],
    /// `a^-1 b` (`N x C`, row-major).
    solution: [[T; C]; N],
}

impl<T: RealField + Copy, const N: usize, const C: usize> Equilibrated<C, T, N> {
    /// `None` when a row or a pivot is exactly zero. Expects finite input.
    ///
    /// The condition is exact (not an estimate): `||A_s||_1 ||A_s^-1||_1`
    /// with `D = diag(max_j |a_ij|)`, `||A_s||_1 = max_j sum_i |a_ij| / D_ii`
    /// and `A_s^-1 = a^-1 D` (column `j` of `a^-1` times `D_jj`), `a^-1` from
    /// the same factorisation that solves for `b` (the identity and `b` are
    /// eliminated as one augmented right-hand side: a single factorisation
    /// and a single pass of substitutions).
    ///
    /// The rows are not scaled; the pivot of column `k` is the row with the
    /// largest `|m_ik| / D_ii` (scaled partial pivoting), which is the pivot
    /// that partial pivoting on `A_s` would choose, so the factorisation is
    /// that of `A_s` with its rows multiplied back by `D` (the same in exact
    /// arithmetic, and as stable). This keeps the divisions by `D_ii` off the
    /// chain of dependent operations: only the pivot comparisons use them.
    /// The back substitution subtracts the last rows first, so each row waits
    /// for the one below it by a single multiply-subtract.
    ///
    /// Everything lives in row-major `[[T; _]; N]` arrays indexed by loop
    /// counters only: the row exchanges of partial pivoting are done by
    /// comparing the pivot row with each candidate, and the loops over the
    /// pivot column and the substituted row are written out (`unrolled!`),
    /// so with `N` known at compile time every index is a constant and the
    /// matrices stay in registers.
    // All indices below are loop counters bounded by N or C, never data.
    // Row exchanges by element moves rather than `slice::swap` (pointer
    // swaps), to keep every access a constant index.
    #[allow(clippy::needless_range_loop, clippy::manual_swap)]
    #[inline(always)]
    fn new(a: &SMatrix<T, N, N>, b: Option<&SMatrix<T, N, C>>) -> Option<Self> {
        let mut m = [[T::zero(); N]; N];
        let mut inv = [[T::zero(); N]; N];
        let mut x = [[T::zero(); C]; N];
        // D_ii (of the original rows) and 1 / D_ii (permuted with the rows).
        let mut big = [T::zero(); N];
        let mut scale = [T::zero(); N];
        for i in 0..N {
            let mut d = T::zero();
            for j in 0..N {
                m[i][j] = a[(i, j)];
                d = d.max(a[(i, j)].abs());
            }
            if d == T::zero() {
                return None;
            }
            big[i] = d;
            scale[i] = T::one() / d;
            inv[i][i] = T::one();
            if let Some(b) = b {
                for j in 0..C {
                    x[i][j] = b[(i, j)];
                }
            }
        }
        // ||A_s||_1: the largest column sum of |a_ij| / D_ii.
        let mut norm = T::zero();
        for j in 0..N {
            let mut s = T::zero();
            for i in 0..N {
                s += m[i][j].abs() * scale[i];
            }
            norm = norm.max(s);
        }
        // Forward elimination (the L of P a = L U applied to [a | I | b]); the
        // diagonal of m ends up holding 1 / U_kk.
        unrolled!(k in 0..N => {
            let mut p = k;
            let mut best = m[k][k].abs() * scale[k];
            for i in (k + 1)..N {
                let v = m[i][k].abs() * scale[i];
                if v > best {
                    best = v;
                    p = i;
                }
            }
            for i in (k + 1)..N {
                if i == p {
                    // Columns before k of m are no longer read.
                    for c in k..N {
                        let t = m[k][c];
                        m[k][c] = m[i][c];
                        m[i][c] = t;
                    }
                    let t = scale[k];
                    scale[k] = scale[i];
                    scale[i] = t;
                    let t = inv[k];
                    inv[k] = inv[i];
                    inv[i] = t;
                    let t = x[k];
                    x[k] = x[i];
                    x[i] = t;
                }
            }
            if m[k][k] == T::zero() {
                return None;
            }
            let r = T::one() / m[k][k];
            m[k][k] = r;
            for i in (k + 1)..N {
                let l = m[i][k] * r;
                for c in (k + 1)..N {
                    m[i][c] -= l * m[k][c];
                }
                for c in 0..N {
                    inv[i][c] -= l * inv[k][c];
                }
                for c in 0..C {
                    x[i][c] -= l * x[k][c];
                }
            }
        });
        // Back substitution with U, last row first; within a row the last
        // (latest known) rows are subtracted first.
        unrolled!(t in 0..N => {
            let i = N - 1 - t;
            unrolled!(u in 0..t => {
                let k = N - 1 - u;
                let f = m[i][k];
                for c in 0..N {
                    inv[i][c] -= f * inv[k][c];
                }
                for c in 0..C {
                    x[i][c] -= f * x[k][c];
                }
            });
            let r = m[i][i];
            for c in 0..N {
                inv[i][c] *= r;
            }
            for c in 0..C {
                x[i][c] *= r;
            }
        });
        let condition = condition_from_inverse(norm, &big, |i, j| inv[i][j]);
        Some(Self {
            condition,
            inverse: inv,
            solution: x,
        })
    }
}

#[cfg(test)]
mod tests;
