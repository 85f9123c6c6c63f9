//! Bounds of the singular values of an interval matrix, valid for every point matrix in it.
//!
//! `A` is a row-major `n x n` slice of [`Interval`]s, every entry defined. With `M = mid(A)`,
//! `C` the `f64` inverse of `M` (nalgebra's `try_inverse`) and `beta >= ||I - C A||_F` (in
//! interval arithmetic, `C` as point intervals), `beta < 1` gives, for every `Ã` in `A`,
//! `sigma_min(Ã) >= (1 - beta) / ||C||_2` ([`sigma_min_lower`], [`Lower`]; the derivation is
//! in the [module docs of `certify`](super)); `sigma_max(Ã) <= ||Ã||_F <= sqrt(sum
//! mag(A_ij)^2)` ([`frobenius_upper`]), or `||M||_2 + ||R||_F` with `R = mag(A - M)`
//! ([`spectral_upper`]). The spectral norm of a point matrix is bounded by
//! `min(||C||_F, sqrt(||C||_1 ||C||_inf))` or, tighter, by repeated squaring
//! ([`Work::norm2_tight`]). Where the matrix is a function `A(x)` of a box with known partial
//! derivatives, [`Work::recentre`] bounds the residual by its centred form. Every bound is
//! rounded the safe way by [`Interval`]'s operations.

use super::{pt, sqrt_of_squares};
use crate::graph::interval::Interval;
use nalgebra::{DMatrix, SMatrix};

/// The squarings of `C^T C` in [`Work::norm2_tight`]: the bound exceeds `||C||_2` by a
/// factor of at most `n^(1 / 2^(SQUARINGS + 2))` (1.044 for `n = 4`), plus rounding.
const SQUARINGS: u32 = 3;

/// The reusable buffers of [`sigma_min_lower`]: `mid(A)` and its inverse, and the matrices of
/// [`Work::norm2_tight`].
#[derive(Clone, Debug, Default)]
pub struct Work {
    mid: Vec<f64>,
    inverse: Vec<f64>,
    scaled: Vec<Interval>,
    gram: Vec<Interval>,
    product: Vec<Interval>,
}

/// The parts of a lower bound of `sigma_min` over an interval matrix ([`sigma_min_parts`]):
/// `sigma_min(Ã) >= margin / c_norm`, `margin = 1 - beta`, `c_norm >= ||C||_2`. The inverse
/// `C` stays in the [`Work`] it was computed with, for [`Work::tighten`] and
/// [`Work::recentre`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lower {
    /// `1 - beta`, rounded down (at most 1; nothing is proven unless it is positive).
    pub margin: f64,
    /// An upper bound of `||C||_2`.
    pub c_norm: f64,
}

impl Lower {
    /// `margin / c_norm` rounded down (`>= 0`; `None` if `margin` is not positive or the
    /// bound not finite).
    pub fn bound(&self) -> Option<f64> {
        if self.margin.is_nan() || self.margin <= 0.0 {
            return None;
        }
        let bound = (pt(self.margin) / pt(self.c_norm)).lo;
        (bound.is_finite()).then_some(bound.max(0.0))
    }
}

/// An upper bound of `||Ã||_F` (hence of `sigma_max(Ã)`) over the point matrices `Ã` of `a`;
/// `None` if an entry is undefined.
pub fn frobenius_upper(a: &[Interval]) -> Option<f64> {
    let sum = a.iter().fold(pt(0.0), |s, e| s + e.sqr());
    let norm = sqrt_of_squares(sum);
    (!norm.is_undefined()).then_some(norm.hi)
}

/// An upper bound of `sigma_max(Ã) = ||Ã||_2` over the point matrices `Ã` of the `n x n`
/// row-major `a`: `||M||_2 + ||Ã - M||_2 <= ||M||_2 + ||R||_F` with `M = mid(a)` (any `f64`
/// matrix) and `R_ij >= |a_ij - M_ij|`, `||M||_2` bounded by [`Work::norm2_tight`]; the
/// smaller of that and [`frobenius_upper`]. `None` if an entry is undefined.
pub fn spectral_upper(a: &[Interval], n: usize, work: &mut Work) -> Option<f64> {
    let frobenius = frobenius_upper(a)?;
    if a.len() != n * n {
        return None;
    }
    work.mid.clear();
    work.mid.extend(a.iter().map(|e| e.mid()));
    let mid = std::mem::take(&mut work.mid);
    let spread = a
        .iter()
        .zip(&mid)
        .fold(pt(0.0), |s, (e, &m)| s + pt((*e - pt(m)).mag()).sqr());
    let tight = work.norm2_tight(&mid, n);
    work.mid = mid;
    let spread = sqrt_of_squares(spread);
    let bound = tight.map(|t| pt(t) + spread).filter(|b| !b.is_undefined());
    Some(bound.map_or(frobenius, |b| b.hi.min(frobenius)))
}

/// A lower bound (`>= 0`) of `sigma_min(Ã)` over the point matrices `Ã` of the `n x n`
/// row-major `a`; `None` when nothing is proven (an undefined entry, a singular or non-finite
/// `mid(a)` inverse, `||I - C a||_F` not below 1). `work` is reused: no allocation after the
/// first call for `n <= 6`.
pub fn sigma_min_lower(a: &[Interval], n: usize, work: &mut Work) -> Option<f64> {
    sigma_min_parts(a, n, work)?.bound()
}

/// The parts of [`sigma_min_lower`], with the cheap bound of `||C||_2`; `C` stays in `work`.
/// `None` for an undefined entry or a singular or non-finite `mid(a)` inverse; a margin that
/// is not positive (`beta >= 1`) proves nothing until [`Work::recentre`] raises it.
pub fn sigma_min_parts(a: &[Interval], n: usize, work: &mut Work) -> Option<Lower> {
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
    let margin = (pt(1.0) - pt(beta)).lo;
    let c_norm = norm2_upper(c, n)?;
    Some(Lower { margin, c_norm })
}

impl Work {
    /// Raises `lower.margin` (from the last [`sigma_min_parts`] on this `work`, of an interval
    /// matrix `A` whose every point matrix is `A(x)` at some `x` of a box `X`) by the centred
    /// residual: where `A(x) ∈ A(m) + sum_l G_l (X_l - m_l)` entrywise (the mean-value form of
    /// each entry, `G_l` the interval matrix of the entries' partial derivatives `dA/dx_l` over
    /// the box, `centre` an enclosure of `A(m)`), `I - C A(x) ∈ I - C A(m) - sum_l (C G_l)
    /// (X_l - m_l)`, each product in interval arithmetic: the cancellations within `C G_l`,
    /// lost when `C` multiplies the entrywise form, are kept. `gradients` is entry-major (`n`
    /// per entry, `dA_ij/dx_l` at `(i n + j) n + l`), `delta` holds `X_l - m_l`.
    pub fn recentre(
        &mut self,
        lower: &mut Lower,
        centre: &[Interval],
        gradients: &[Interval],
        delta: &[Interval],
        n: usize,
    ) {
        let c = self.inverse.as_slice();
        if c.len() != n * n || centre.len() != n * n || gradients.len() != n * n * n {
            return;
        }
        let mut sum = pt(0.0);
        for i in 0..n {
            for j in 0..n {
                let mut e = pt(if i == j { 1.0 } else { 0.0 });
                for (k, &cik) in c.iter().skip(i * n).take(n).enumerate() {
                    e = e - pt(cik) * at(centre, k * n + j);
                }
                for (l, &dl) in delta.iter().enumerate() {
                    let mut cg = pt(0.0);
                    for (k, &cik) in c.iter().skip(i * n).take(n).enumerate() {
                        cg = cg + pt(cik) * at(gradients, (k * n + j) * n + l);
                    }
                    e = e - cg * dl;
                }
                sum = sum + e.sqr();
            }
        }
        let beta = sqrt_of_squares(sum);
        if !beta.is_undefined() {
            lower.margin = lower.margin.max((pt(1.0) - pt(beta.hi)).lo);
        }
    }

    /// Tightens `lower.c_norm` (from the last [`sigma_min_parts`] on this `work`) by
    /// [`Work::norm2_tight`] of the stored inverse.
    pub fn tighten(&mut self, lower: &mut Lower, n: usize) {
        let c = std::mem::take(&mut self.inverse);
        if let Some(t) = self.norm2_tight(&c, n) {
            lower.c_norm = lower.c_norm.min(t);
        }
        self.inverse = c;
    }

    /// An upper bound of `||C||_2` for the `n x n` row-major point matrix `c`, by repeated
    /// squaring: with `s > 0` and `G = (C / s)^T (C / s)` (symmetric, positive semidefinite),
    /// `||C||_2^2 / s^2 = ||G||_2` and, for `K = 2^SQUARINGS`,
    /// `||G||_2^K = ||G^K||_2 <= ||G^K||_inf` (for a symmetric matrix `||.||_2 <=
    /// sqrt(||.||_1 ||.||_inf) = ||.||_inf`), so `||C||_2 <= s ||G^K||_inf^(1 / 2K)`, the
    /// products in interval arithmetic (`G^K` holds the exact power, its row sums of `mag`
    /// bound `||G^K||_inf`). As `||G^K||_inf <= sqrt(n) ||G^K||_2`, the bound is within a
    /// factor `n^(1 / 4K)` of `||C||_2`. `s` is the largest `|c_ij|`, which keeps the powers in
    /// range. `None` for a non-finite entry or a wrong length.
    pub fn norm2_tight(&mut self, c: &[f64], n: usize) -> Option<f64> {
        if c.len() != n * n || c.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let big = c.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if big == 0.0 {
            return Some(0.0);
        }
        let inverse_scale = pt(1.0) / pt(big);
        self.scaled.clear();
        self.scaled.extend(c.iter().map(|&v| pt(v) * inverse_scale));
        // G = S^T S, S = C / s.
        self.gram.clear();
        for i in 0..n {
            for j in 0..n {
                let column = |m: usize| at(&self.scaled, m * n + i) * at(&self.scaled, m * n + j);
                self.gram.push((0..n).fold(pt(0.0), |s, m| s + column(m)));
            }
        }
        for _ in 0..SQUARINGS {
            self.product.clear();
            for i in 0..n {
                for j in 0..n {
                    let term = |m: usize| at(&self.gram, i * n + m) * at(&self.gram, m * n + j);
                    self.product.push((0..n).fold(pt(0.0), |s, m| s + term(m)));
                }
            }
            std::mem::swap(&mut self.gram, &mut self.product);
        }
        let mut row_max = 0.0f64;
        for row in self.gram.chunks(n.max(1)) {
            let sum = row.iter().fold(pt(0.0), |s, e| s + pt(e.mag()));
            if sum.is_undefined() {
                return None;
            }
            row_max = row_max.max(sum.hi);
        }
        // The 2K-th root: SQUARINGS + 1 square roots, each rounded up.
        let mut root = Interval::new(0.0, row_max);
        for _ in 0..=SQUARINGS {
            root = root.sqrt();
        }
        let bound = root * pt(big);
        (!bound.is_undefined()).then_some(bound.hi)
    }
}

/// Entry `i` of `v`, undefined beyond it.
fn at(v: &[Interval], i: usize) -> Interval {
    v.get(i).copied().unwrap_or(Interval::UNDEFINED)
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

    /// The squaring bound of `||C||_2` holds and is within `n^(1/32)` of it (to rounding); the
    /// spectral bound of an interval matrix holds at its points.
    #[test]
    fn spectral_bounds_hold_and_are_tight() {
        let mut rng = Rng::new(12);
        let mut work = Work::default();
        for trial in 0..300 {
            let n = 1 + trial % 6;
            let scale = 10f64.powf(rng.uniform(-3.0, 3.0));
            let c: Vec<f64> = (0..n * n).map(|_| scale * rng.uniform(-1.0, 1.0)).collect();
            let (_, top) = singular(&c, n);
            let bound = work.norm2_tight(&c, n).unwrap();
            let factor = (n as f64).powf(1.0 / 32.0);
            assert!(bound >= top * (1.0 - 1e-12), "{n}: {bound} < {top}");
            assert!(
                bound <= top * factor * (1.0 + 1e-9),
                "{n}: {bound} vs {top}"
            );
            let half = scale * 10f64.powf(rng.uniform(-6.0, -1.0));
            let a: Vec<Interval> = (c.iter())
                .map(|&v| Interval::new(v - half * rng.uniform(0.0, 1.0), v + half))
                .collect();
            let upper = spectral_upper(&a, n, &mut work).unwrap();
            assert!(upper <= frobenius_upper(&a).unwrap());
            for _ in 0..20 {
                let m: Vec<f64> = a.iter().map(|e| rng.uniform(e.lo, e.hi)).collect();
                let (_, hi) = singular(&m, n);
                assert!(hi <= upper, "{n}: {hi} > {upper}");
            }
        }
        assert_eq!(work.norm2_tight(&[0.0; 4], 2), Some(0.0));
        assert_eq!(work.norm2_tight(&[f64::NAN; 4], 2), None);
        assert_eq!(work.norm2_tight(&[1.0; 3], 2), None);
    }

    /// On linear families `A(x) = A0 + sum_l G_l (x_l - m_l)`, the centred residual's bound
    /// holds at their points, and proves more than the entrywise enclosure alone.
    #[test]
    fn the_centred_residual_holds_on_linear_families() {
        let mut rng = Rng::new(13);
        let mut work = Work::default();
        let (mut raised, mut proven) = (0, 0);
        for trial in 0..300 {
            let n = 2 + trial % 5;
            let a0: Vec<f64> = (0..n * n)
                .map(|e| if e % (n + 1) == 0 { 2.0 } else { 0.0 } + rng.uniform(-1.0, 1.0))
                .collect();
            // gradients[(i n + j) n + l] = G_l[i][j]
            let g: Vec<f64> = (0..n * n * n).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let h = 10f64.powf(rng.uniform(-3.0, -0.5));
            let delta = vec![Interval::new(-h, h); n];
            let entry = |e: usize| (0..n).fold(pt(a0[e]), |s, l| s + pt(g[e * n + l]) * delta[l]);
            let a: Vec<Interval> = (0..n * n).map(entry).collect();
            let Some(mut lower) = sigma_min_parts(&a, n, &mut work) else {
                continue;
            };
            let plain = lower.margin;
            let centre: Vec<Interval> = a0.iter().map(|&v| pt(v)).collect();
            let gradients: Vec<Interval> = g.iter().map(|&v| pt(v)).collect();
            work.recentre(&mut lower, &centre, &gradients, &delta, n);
            assert!(lower.margin >= plain);
            raised += usize::from(lower.margin > plain);
            let Some(bound) = lower.bound() else {
                continue;
            };
            proven += 1;
            for _ in 0..20 {
                let x: Vec<f64> = (0..n).map(|_| rng.uniform(-h, h)).collect();
                let m: Vec<f64> = (0..n * n)
                    .map(|e| a0[e] + (0..n).map(|l| g[e * n + l] * x[l]).sum::<f64>())
                    .collect();
                let (lo, _) = singular(&m, n);
                assert!(lo >= bound * (1.0 - 1e-12), "{n}: {lo} < {bound}, h {h}");
            }
        }
        assert!(raised > 100 && proven > 100, "{raised} {proven}");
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
