//! The tail of the fused control step that generated robots emit
//! (`ParallelRobot::control_step`, `ParallelRobot::tej_error`): from `J_x`, the diagonal of
//! `J_q`, `dh/dx` and `dh/dq` at one configuration, the mapped joint error
//! `e = M+ [e_q; e_r]`, without forming `J`, `H` or `M+`.
//!
//! - One LU factorisation of the row-equilibrated `A_s = D^-1 J_x` with partial pivoting, and
//!   one transposed solve per sensor: `H^T = J_q^T J_x^-T dh/dx^T + dh/dq^T` (`N x R`).
//! - `e = A^-1 b`, `A = I + H^T W H`, `b = e_q + H^T W e_r`: for one sensor the rank-one closed
//!   form `e = e_q + j w (e_r - j . e_q) / (1 + w |j|^2)` (`j = H^T`), otherwise
//!   `e = b - G^T (I + G G^T)^-1 G b` with `G = W^1/2 H` (an `R x R` Cholesky solve).
//! - The singularity guard is an upper bound of the condition number that
//!   [`crate::linalg::solve_jacobian`] refuses: `κ_1(A_s) <= ||A_s||_1 ||M(U)^-1||_1
//!   ||M(L)^-1||_1` for `P A_s = L U`, `M(.)` the comparison matrix (`|t_ii|` on the diagonal,
//!   `-|t_ij|` off it; `|T^-1| <= M(T)^-1` for a triangular `T`, Higham, *Accuracy and
//!   Stability of Numerical Algorithms*, 2nd ed., Thm 8.12), each norm one `O(N^2)` triangular
//!   solve with a vector of ones. When the bound is within
//!   [`crate::linalg::singularity_limit`], so is the exact figure and the pose is accepted, as
//!   today; otherwise (and for any non-finite value, zero pivot or non-positive weight) the
//!   step is decided by the exact path (`solve_jacobian`, `H`, the TEJ: the separate calls'
//!   code), so a refusal, its error and its condition figure are exactly those of the
//!   separate calls.

use nalgebra::{Cholesky, RealField, SMatrix, SVector};

use crate::error::Result;
use crate::linalg::all_finite;
use crate::linalg::bounded_lu::{BoundedLu, guard_limit, within_limit};
use crate::linalg::cofactor::{self, CofactorInverse};
use crate::robot::{ParallelRobot, exact_tej_error, sensor_weights};

/// The constraint and sensor Jacobians of one configuration, as the fused step computes them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepJacobians<T, const N: usize, const R: usize> {
    /// `J_x = df/dx` (`N x N`).
    pub jx: SMatrix<T, N, N>,
    /// The diagonal of `J_q = -df/dq` (each chain's closure involves its own joint only).
    pub jq: SVector<T, N>,
    /// `dh/dx` (`R x N`).
    pub hx: SMatrix<T, R, N>,
    /// `dh/dq` (`R x N`).
    pub hq: SMatrix<T, R, N>,
}

/// `e = M+ [eq; er]` (`N`) at the configuration of `jac`, `M+` the TEJ of
/// [`ParallelRobot::tej`] with `Rb`'s sensor weights: the same value (to rounding) and the same
/// errors as `Rb::tej(..)?.apply(eq, er)` with the Jacobians of `jac`.
///
/// # Errors
/// Those of [`ParallelRobot::tej`]: `Singular` past the singularity limit, `NonFinite`.
// Not inlined into the generated step: inlined there (as LLVM chose once the runtime became
// its own crate), the H4 fused step took 12-17 % longer, alternating with the binary of before.
#[inline(never)]
pub fn tej_error<Rb, T, const N: usize, const R: usize>(
    jac: &StepJacobians<T, N, R>,
    eq: &SVector<T, N>,
    er: &SVector<T, R>,
) -> Result<SVector<T, N>>
where
    Rb: ParallelRobot<T, N, R> + ?Sized,
    T: RealField + Copy,
{
    weighted_tej_error(jac, &sensor_weights::<Rb, T, N, R>(), eq, er)
}

/// The extended error `[e_q; e_r]` and the sensor weights `w` it is mapped with.
#[derive(Clone, Copy)]
struct Extended<'a, T, const N: usize, const R: usize> {
    w: &'a SVector<T, R>,
    eq: &'a SVector<T, N>,
    er: &'a SVector<T, R>,
}

/// [`tej_error`] with the sensor weights `w`.
#[inline(always)]
fn weighted_tej_error<T: RealField + Copy, const N: usize, const R: usize>(
    jac: &StepJacobians<T, N, R>,
    w: &SVector<T, R>,
    eq: &SVector<T, N>,
    er: &SVector<T, R>,
) -> Result<SVector<T, N>> {
    let e = Extended { w, eq, er };
    match fast_tej_error(jac, e) {
        Some(mapped) => Ok(mapped),
        None => exact(jac, e),
    }
}

/// The separate calls' path (not inlined: only refusals and near-singular poses take it).
#[inline(never)]
fn exact<T: RealField + Copy, const N: usize, const R: usize>(
    jac: &StepJacobians<T, N, R>,
    e: Extended<'_, T, N, R>,
) -> Result<SVector<T, N>> {
    let jq = SMatrix::<T, N, N>::from_diagonal(&jac.jq);
    exact_tej_error(&jac.jx, &jq, (&jac.hx, &jac.hq), e.w, e.eq, e.er)
}

/// The fast path, `None` whenever the exact path must decide.
#[inline(always)]
fn fast_tej_error<T: RealField + Copy, const N: usize, const R: usize>(
    jac: &StepJacobians<T, N, R>,
    ext: Extended<'_, T, N, R>,
) -> Option<SVector<T, N>> {
    let Extended { w, eq, er } = ext;
    // g = den H^T: column k is J_q^T y + den dh/dq^T with J_x^T y = dh/dx^T (row k), y a
    // numerator over den.
    let (g, den) = if cofactor::supported(N) {
        // No finiteness test of the Jacobians here: a NaN or an infinity in J_x reaches every
        // cofactor (through the products or a zero row scale times infinity) and fails the
        // bound, and one in J_q, dh/dx or dh/dq makes g, the rank-one denominator or the
        // Cholesky spread non-finite; either way the exact path decides.
        scaled_sensitivity(&CofactorInverse::new(&jac.jx)?, jac)?
    } else {
        let finite = all_finite(&jac.jx) & all_finite(&jac.jq) & all_finite(&jac.hx);
        if !(finite & all_finite(&jac.hq)) {
            return None;
        }
        lu_sensitivity(jac)?
    };
    let e = if R == 1 {
        // The rank-one closed form with j = g / den: e = eq + j w (er - j . eq) / (1 + w |j|^2),
        // multiplied through by den^2 (one division).
        let (g, w0) = (g.column(0), w[0]);
        let d = den * den + w0 * g.norm_squared();
        if d <= T::zero() || !d.is_finite() {
            return None;
        }
        eq + g * (w0 * (er[0] * den - g.dot(eq)) / d)
    } else {
        weighted_solve(&(g / den), ext)?
    };
    all_finite(&e).then_some(e)
}

/// `(den H^T, den)` from the cofactors of `A_s = D^-1 J_x`: `J_x^-T = D^-1 C / det`, so
/// `y = D^-1 C b` over `den = det`.
#[inline(always)]
fn scaled_sensitivity<T: RealField + Copy, const N: usize, const R: usize>(
    inv: &CofactorInverse<T, N>,
    jac: &StepJacobians<T, N, R>,
) -> Option<(SMatrix<T, N, R>, T)> {
    if !inv.certifies(guard_limit()) {
        return None;
    }
    let den = inv.det;
    let g = SMatrix::<T, N, R>::from_fn(|i, k| {
        let mut s = T::zero();
        for (j, c) in inv.cofactors[i].iter().enumerate() {
            s += *c * jac.hx[(k, j)];
        }
        jac.jq[i] * inv.scale[i] * s + den * jac.hq[(k, i)]
    });
    Some((g, den))
}

/// `(H^T, 1)` by the pivoted LU of `A_s` (any `N`).
#[inline(always)]
fn lu_sensitivity<T: RealField + Copy, const N: usize, const R: usize>(
    jac: &StepJacobians<T, N, R>,
) -> Option<(SMatrix<T, N, R>, T)> {
    let lu = BoundedLu::new(&jac.jx)?;
    if !within_limit(lu.condition_bound) {
        return None;
    }
    let mut ht = SMatrix::<T, N, R>::zeros();
    for k in 0..R {
        let y = lu.solve_transposed(&SVector::<T, N>::from_fn(|i, _| jac.hx[(k, i)]));
        for i in 0..N {
            ht[(i, k)] = jac.jq[i] * y[i] + jac.hq[(k, i)];
        }
    }
    Some((ht, T::one()))
}

/// `A^-1 b` for `R != 1` by the push-through identity: `G = W^1/2 H`,
/// `e = b - G^T (I_R + G G^T)^-1 G b`, `b = e_q + G^T W^1/2 e_r`.
fn weighted_solve<T: RealField + Copy, const N: usize, const R: usize>(
    ht: &SMatrix<T, N, R>,
    Extended { w, eq, er }: Extended<'_, T, N, R>,
) -> Option<SVector<T, N>> {
    if w.iter().any(|&wk| wk < T::zero() || !wk.is_finite()) {
        return None;
    }
    let root = w.map(|wk| wk.sqrt());
    // G^T: column k of H^T scaled by sqrt(w_k).
    let mut gt = *ht;
    for (mut col, &rk) in gt.column_iter_mut().zip(root.iter()) {
        col *= rk;
    }
    // The separate calls factor A = I_N + G^T G (Cholesky), which succeeds when
    // 20 N^(3/2) κ_2(A) u <= 1 (Higham, Thm 10.7), and κ_2(A) <= 1 + ||G||_F^2 since
    // λ_min(A) >= 1. Past 1/64 of that the exact path decides, as it may fail there.
    let n: T = nalgebra::convert(N as f64);
    let u = T::default_epsilon() / (T::one() + T::one());
    let spread = T::one() + gt.norm_squared();
    let sixty_four: T = nalgebra::convert(64.0);
    let twenty: T = nalgebra::convert(20.0);
    // NaN-safe: a NaN spread fails the test.
    let within = sixty_four * twenty * n * n.sqrt() * spread * u <= T::one();
    if !within {
        return None;
    }
    let b = eq + gt * er.component_mul(&root);
    let s = SMatrix::<T, R, R>::identity() + gt.transpose() * gt;
    let z = Cholesky::new(s)?.solve(&(gt.transpose() * b));
    Some(b - gt * z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg;
    use crate::rng::Rng;
    use nalgebra::{Matrix4, Vector4};

    /// A random 4 x 4 `J_x` whose last column is `eps` away from a combination of the others,
    /// with random row scales over two decades, and the rest of a step with `R` sensors (the
    /// scales and weights kept moderate so that `A = I + H^T W H` stays well conditioned: the
    /// test is about `J_x`).
    fn near_singular_case<const R: usize>(
        rng: &mut Rng,
        eps: f64,
    ) -> (
        StepJacobians<f64, 4, R>,
        SVector<f64, R>,
        Vector4<f64>,
        SVector<f64, R>,
    ) {
        let mut u = || rng.uniform(-1.0, 1.0);
        let mut jx = Matrix4::from_fn(|_, _| u());
        let (a, b) = (u(), u());
        for i in 0..4 {
            jx[(i, 3)] = a * jx[(i, 0)] + b * jx[(i, 1)] + eps * u();
        }
        for i in 0..4 {
            let s = 10f64.powf(u());
            for j in 0..4 {
                jx[(i, j)] *= s;
            }
        }
        let jac = StepJacobians {
            jx,
            jq: Vector4::from_fn(|_, _| 0.5 + u().abs()),
            hx: SMatrix::from_fn(|_, _| u()),
            hq: SMatrix::from_fn(|_, _| u()),
        };
        let w = SVector::from_fn(|_, _| 0.5 + u().abs() * 2.0);
        (
            jac,
            w,
            Vector4::from_fn(|_, _| 1e-3 * u()),
            SVector::from_fn(|_, _| 1e-3 * u()),
        )
    }

    /// The guard decides as the exact condition does: across conditions from 1 to past
    /// 1e12, the fused tail and the separate calls' path give the same `Ok` / `Err` (the same
    /// error and condition figure) and, when `Ok`, the same values to `1e-14 κ cond(A)`.
    fn guard_agrees<const R: usize>() -> (usize, usize) {
        let mut rng = Rng::new(0x57e9 + R as u64);
        let (mut accepted, mut refused) = (0, 0);
        for k in 0..4000 {
            let eps = 10f64.powf(-14.0 * (k as f64 / 4000.0));
            let (jac, w, eq, er) = near_singular_case::<R>(&mut rng, eps);
            let jq = SMatrix::<f64, 4, 4>::from_diagonal(&jac.jq);
            let want = exact_tej_error(&jac.jx, &jq, (&jac.hx, &jac.hq), &w, &eq, &er);
            let got = weighted_tej_error(&jac, &w, &eq, &er);
            match (&got, &want) {
                (Ok(a), Ok(b)) => {
                    // Both paths lose digits to J_x and to A = I + H^T W H (condition at
                    // most 1 + max w |H|^2).
                    let kappa = linalg::equilibrated_condition(&jac.jx);
                    let j = linalg::solve_jacobian(&jac.jx, &jq).unwrap();
                    let h = jac.hx * j + jac.hq;
                    let cond_a = 1.0 + w.amax() * h.norm_squared();
                    let tol = 1e-14 * kappa.max(1.0) * cond_a * b.amax().max(1e-3);
                    assert!((a - b).amax() <= tol, "{a} vs {b}, condition {kappa:e}");
                    accepted += 1;
                }
                (Err(a), Err(b)) => {
                    assert_eq!(a, b);
                    refused += 1;
                }
                _ => panic!("fused {got:?}, exact {want:?} at eps {eps:e}"),
            }
        }
        (accepted, refused)
    }

    #[test]
    fn guard_decides_as_the_exact_condition_one_sensor() {
        let (accepted, refused) = guard_agrees::<1>();
        assert!(accepted > 1000 && refused > 500, "{accepted} / {refused}");
    }

    #[test]
    fn guard_decides_as_the_exact_condition_two_sensors() {
        let (accepted, refused) = guard_agrees::<2>();
        assert!(accepted > 1000 && refused > 500, "{accepted} / {refused}");
    }

    /// A NaN or an infinity in any entry of any Jacobian, or in the errors, gives what the
    /// separate calls give (the fast path has no finiteness test of its own for N = 3, 4).
    #[test]
    fn non_finite_inputs_take_the_exact_path() {
        let mut rng = Rng::new(0x7a11);
        let (jac, w, eq, er) = near_singular_case::<1>(&mut rng, 0.3);
        let run = |jac: &StepJacobians<f64, 4, 1>, eq: &Vector4<f64>, er: &SVector<f64, 1>| {
            let jq = SMatrix::<f64, 4, 4>::from_diagonal(&jac.jq);
            let want = exact_tej_error(&jac.jx, &jq, (&jac.hx, &jac.hq), &w, eq, er);
            let got = weighted_tej_error(jac, &w, eq, er);
            match (&got, &want) {
                (Ok(a), Ok(b)) => assert!(
                    a.iter()
                        .zip(b.iter())
                        .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
                ),
                _ => assert_eq!(got, want),
            }
        };
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for k in 0..16 {
                let mut j = jac;
                j.jx[k] = bad;
                run(&j, &eq, &er);
            }
            for k in 0..4 {
                let mut j = jac;
                j.jq[k] = bad;
                run(&j, &eq, &er);
                let mut j = jac;
                j.hx[k] = bad;
                run(&j, &eq, &er);
                let mut j = jac;
                j.hq[k] = bad;
                run(&j, &eq, &er);
                let mut e = eq;
                e[k] = bad;
                run(&jac, &e, &er);
            }
            run(&jac, &eq, &SVector::<f64, 1>::new(bad));
        }
    }
}
