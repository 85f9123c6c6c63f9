//! Bounds of the singular values of an interval matrix, valid for every point matrix in it.
//!
//! `A` is a row-major `n x n` slice of [`Interval`]s, every entry defined. With `M = mid(A)`,
//! `C` the `f64` inverse of `M` (nalgebra's `try_inverse`) and `beta >= ||I - C A||_F` (in
//! interval arithmetic, `C` as point intervals), `beta < 1` gives, for every `Ã` in `A`,
//! `sigma_min(Ã) >= (1 - beta) / ||C||_2` ([`sigma_min_lower`]; the derivation is in the
//! [module docs of `certify`](super)); `sigma_max(Ã) <= ||Ã||_F <= sqrt(sum mag(A_ij)^2)`
//! ([`frobenius_upper`]). Every bound is rounded the safe way by [`Interval`]'s operations.

use super::{pt, sqrt_of_squares};
use crate::graph::interval::Interval;
use nalgebra::{DMatrix, SMatrix};

/// The reusable buffers of [`sigma_min_lower`]: `mid(A)` and its inverse.
#[derive(Clone, Debug, Default)]
pub struct Work {
    mid: Vec<f64>,
    inverse: Vec<f64>,
}

/// An upper bound of `||Ã||_F` (hence of `sigma_max(Ã)`) over the point matrices `Ã` of `a`;
/// `None` if an entry is undefined.
pub fn frobenius_upper(a: &[Interval]) -> Option<f64> {
    let sum = a.iter().fold(pt(0.0), |s, e| s + e.sqr());
    let norm = sqrt_of_squares(sum);
    (!norm.is_undefined()).then_some(norm.hi)
}

/// A lower bound (`>= 0`) of `sigma_min(Ã)` over the point matrices `Ã` of the `n x n`
/// row-major `a`; `None` when nothing is proven (an undefined entry, a singular or non-finite
/// `mid(a)` inverse, `||I - C a||_F` not below 1). `work` is reused: no allocation after the
/// first call for `n <= 6`.
pub fn sigma_min_lower(a: &[Interval], n: usize, work: &mut Work) -> Option<f64> {
    if n == 0 || a.len() != n * n || a.iter().any(|e| e.is_undefined()) {
        return None;
    }
    work.mid.clear();
    work.mid.extend(a.iter().map(|e| e.mid()));
    work.inverse.clear();
    work.inverse.resize(n * n, f64::NAN);
    if !invert(&work.mid, n, &mut work.inverse) {
        return None;
    }
    let c = work.inverse.as_slice();
    let beta = residual_upper(a, c, n)?;
    // `beta` is finite (`residual_upper` gives no undefined bound).
    if beta >= 1.0 {
        return None;
    }
    let margin = (pt(1.0) - pt(beta)).lo;
    let c_norm = norm2_upper(c, n)?;
    let bound = (pt(margin) / pt(c_norm)).lo;
    (bound.is_finite()).then_some(bound.max(0.0))
}

/// An upper bound of `||I - C a||_F` over the point matrices of `a`, `C` exact.
fn residual_upper(a: &[Interval], c: &[f64], n: usize) -> Option<f64> {
    let mut sum = pt(0.0);
    for i in 0..n {
        for j in 0..n {
            let mut e = pt(if i == j { 1.0 } else { 0.0 });
            for k in 0..n {
                e = e - pt(*c.get(i * n + k)?) * *a.get(k * n + j)?;
            }
            sum = sum + e.sqr();
        }
    }
    let norm = sqrt_of_squares(sum);
    (!norm.is_undefined()).then_some(norm.hi)
}

/// An upper bound of `||C||_2`: `min(||C||_F, sqrt(||C||_1 ||C||_inf))`, each rounded up.
fn norm2_upper(c: &[f64], n: usize) -> Option<f64> {
    let frobenius = sqrt_of_squares(c.iter().fold(pt(0.0), |s, &v| s + pt(v).sqr()));
    let abs_sum = |at: &dyn Fn(usize) -> usize| {
        (0..n).fold(pt(0.0), |s, m| {
            s + c.get(at(m)).map_or(Interval::UNDEFINED, |v| pt(v.abs()))
        })
    };
    let (mut one, mut inf) = (0.0f64, 0.0f64);
    for i in 0..n {
        let column = abs_sum(&|m| m * n + i);
        let row = abs_sum(&|m| i * n + m);
        if column.is_undefined() || row.is_undefined() {
            return None;
        }
        one = one.max(column.hi);
        inf = inf.max(row.hi);
    }
    let geometric = sqrt_of_squares(pt(one) * pt(inf));
    // `f64::min` would drop a NaN bound silently: keep the defined ones only.
    [frobenius, geometric]
        .into_iter()
        .filter(|b| !b.is_undefined())
        .map(|b| b.hi)
        .reduce(f64::min)
}

/// `out = m^-1` (both row-major `n x n`), by nalgebra; `false` if `m` is singular or the
/// inverse is not finite. Fixed sizes up to 6 (the robots' degrees of freedom) run on the
/// stack; larger ones allocate.
fn invert(m: &[f64], n: usize, out: &mut [f64]) -> bool {
    match n {
        1 => invert_fixed::<1>(m, out),
        2 => invert_fixed::<2>(m, out),
        3 => invert_fixed::<3>(m, out),
        4 => invert_fixed::<4>(m, out),
        5 => invert_fixed::<5>(m, out),
        6 => invert_fixed::<6>(m, out),
        _ => {
            let at = |i: usize, j: usize| m.get(i * n + j).copied().unwrap_or(f64::NAN);
            let inverse = DMatrix::from_fn(n, n, at).try_inverse();
            inverse.is_some_and(|c| store(n, |i, j| c.get((i, j)).copied(), out))
        }
    }
}

/// [`invert`] at a size known at compile time.
fn invert_fixed<const N: usize>(m: &[f64], out: &mut [f64]) -> bool {
    let at = |i: usize, j: usize| m.get(i * N + j).copied().unwrap_or(f64::NAN);
    let inverse = SMatrix::<f64, N, N>::from_fn(at).try_inverse();
    inverse.is_some_and(|c| store(N, |i, j| c.get((i, j)).copied(), out))
}

/// Writes `value(i, j)` row-major into `out`; `false` if a value is missing or not finite.
fn store(n: usize, value: impl Fn(usize, usize) -> Option<f64>, out: &mut [f64]) -> bool {
    for i in 0..n {
        for j in 0..n {
            match (value(i, j), out.get_mut(i * n + j)) {
                (Some(v), Some(o)) if v.is_finite() => *o = v,
                _ => return false,
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use pkm_rng::Rng;

    /// The singular values of a point matrix (row-major), by SVD.
    fn singular(m: &[f64], n: usize) -> (f64, f64) {
        let sv = DMatrix::from_row_slice(n, n, m).singular_values();
        (sv.min(), sv.max())
    }

    /// On random interval matrices, the bounds hold at random point matrices inside.
    #[test]
    fn bounds_hold_at_points_of_the_matrix() {
        let mut rng = Rng::new(11);
        let mut proven = 0;
        let mut work = Work::default();
        for trial in 0..600 {
            let n = 1 + trial % 6;
            let half = 10f64.powf(rng.uniform(-8.0, -0.5));
            let a: Vec<Interval> = (0..n * n)
                .map(|_| {
                    let v = rng.uniform(-1.0, 1.0);
                    let w = half * rng.uniform(0.0, 1.0);
                    Interval::new(v - w, v + w)
                })
                .collect();
            let upper = frobenius_upper(&a).unwrap();
            let lower = sigma_min_lower(&a, n, &mut work);
            proven += usize::from(lower.is_some());
            for _ in 0..20 {
                let m: Vec<f64> = a.iter().map(|e| rng.uniform(e.lo, e.hi)).collect();
                let (lo, hi) = singular(&m, n);
                assert!(hi <= upper, "{n}: {hi} > {upper}");
                if let Some(l) = lower {
                    assert!(lo >= l * (1.0 - 1e-12), "{n}: {lo} < {l}, half {half}");
                }
            }
        }
        assert!(proven > 300, "{proven}");
    }

    #[test]
    fn exact_cases() {
        let mut work = Work::default();
        let identity: Vec<Interval> = (0..9)
            .map(|i| pt(if i % 4 == 0 { 1.0 } else { 0.0 }))
            .collect();
        let lower = sigma_min_lower(&identity, 3, &mut work).unwrap();
        assert!(lower <= 1.0 && lower > 1.0 - 1e-12, "{lower}");
        assert!(frobenius_upper(&identity).unwrap() >= 3f64.sqrt());
        // A matrix that holds a singular one.
        let straddles = [Interval::new(-0.1, 0.1), pt(0.0), pt(0.0), pt(1.0)];
        assert_eq!(sigma_min_lower(&straddles, 2, &mut work), None);
        // Undefined entries, wrong lengths.
        let undefined = [Interval::UNDEFINED, pt(0.0), pt(0.0), pt(1.0)];
        assert_eq!(sigma_min_lower(&undefined, 2, &mut work), None);
        assert_eq!(frobenius_upper(&undefined), None);
        assert_eq!(sigma_min_lower(&identity, 2, &mut work), None);
        // Beyond the fixed sizes: 7 x 7.
        let seven: Vec<Interval> = (0..49)
            .map(|i| pt(if i % 8 == 0 { 2.0 } else { 0.0 }))
            .collect();
        let lower = sigma_min_lower(&seven, 7, &mut work).unwrap();
        assert!(lower <= 2.0 && lower > 2.0 - 1e-12, "{lower}");
    }
}
