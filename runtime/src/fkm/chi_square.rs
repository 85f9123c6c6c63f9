//! Upper quantiles of the chi-square distribution, for the consistency gate of
//! [`fkm_redundant`](crate::fkm::fkm_redundant): `P(chi^2_k > x) = Q(k / 2, x / 2)`, the
//! regularised upper incomplete gamma function, by its series below `a + 1` and its continued
//! fraction above (the classic split, each convergent there to a few ulp), then bisection.

// Without std, `f64::ln` / `exp` come from libm through nalgebra's `ComplexField`.
#[cfg(not(feature = "std"))]
use nalgebra::ComplexField as _;

/// The `x` with `P(chi^2_dof > x) = tail` (`dof >= 1`, `tail` in `(0, 1)`): e.g. 37.32 for
/// one degree of freedom and `tail = 1e-9`, `-2 ln(tail)` for two. `f64::INFINITY` for
/// `dof = 0` or a `tail` outside `(0, 1)` (no bound).
pub fn chi_square_quantile(dof: usize, tail: f64) -> f64 {
    let ok_tail = tail > 0.0 && tail < 1.0;
    if dof == 0 || !ok_tail {
        return f64::INFINITY;
    }
    // Bracket: Q decreases in x; double the upper end until it is past the quantile.
    let mut hi = dof as f64 + 10.0;
    while upper_tail(dof, hi) > tail && hi < 1e300 {
        hi *= 2.0;
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if upper_tail(dof, mid) > tail {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-13 * hi {
            break;
        }
    }
    hi
}

/// `P(chi^2_dof > x) = Q(dof / 2, x / 2)`.
fn upper_tail(dof: usize, x: f64) -> f64 {
    let (a, y) = (dof as f64 / 2.0, x / 2.0);
    if y <= 0.0 {
        return 1.0;
    }
    // y^a e^-y / Gamma(a), the common factor of the series and the continued fraction.
    let front = (a * y.ln() - y - ln_gamma_half(dof)).exp();
    if y < a + 1.0 {
        // P(a, y) = front * sum_n y^n / (a (a + 1) ... (a + n)).
        let (mut term, mut sum, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..1000 {
            ap += 1.0;
            term *= y / ap;
            sum += term;
            if term <= sum * 1e-17 {
                break;
            }
        }
        1.0 - front * sum
    } else {
        front * continued_fraction(a, y)
    }
}

/// The continued fraction of `Q(a, y) e^y y^-a Gamma(a)` (modified Lentz), for `y >= a + 1`.
fn continued_fraction(a: f64, y: f64) -> f64 {
    let tiny = 1e-300;
    let mut b = y + 1.0 - a;
    let mut c = 1.0 / tiny;
    let mut d = 1.0 / b;
    let mut h = d;
    for i in 1..1000 {
        let i = f64::from(i);
        let an = -i * (i - a);
        b += 2.0;
        d = an * d + b;
        d = if d.abs() < tiny { tiny } else { d };
        c = b + an / c;
        c = if c.abs() < tiny { tiny } else { c };
        d = 1.0 / d;
        let delta = d * c;
        h *= delta;
        if (delta - 1.0).abs() <= 1e-16 {
            break;
        }
    }
    h
}

/// `ln Gamma(dof / 2)`, exactly from `Gamma(1) = 1`, `Gamma(1/2) = sqrt(pi)` and
/// `Gamma(a + 1) = a Gamma(a)`.
fn ln_gamma_half(dof: usize) -> f64 {
    let (mut a, mut ln) = if dof.is_multiple_of(2) {
        (1.0, 0.0)
    } else {
        (0.5, 0.5 * core::f64::consts::PI.ln())
    };
    let target = dof as f64 / 2.0;
    while a < target {
        ln += a.ln();
        a += 1.0;
    }
    ln
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_match_closed_forms() {
        for tail in [1e-3, 1e-9] {
            // Two degrees of freedom: Q = e^(-x/2).
            let two = chi_square_quantile(2, tail);
            assert!((two + 2.0 * f64::ln(tail)).abs() < 1e-10, "{two}");
            // Four: Q = e^(-y) (1 + y), y = x / 2.
            let y = chi_square_quantile(4, tail) / 2.0;
            assert!(((-y).exp() * (1.0 + y) / tail - 1.0).abs() < 1e-9, "{y}");
        }
        // One degree of freedom: the square of the two-sided normal quantile
        // (z = 6.109410204869 for 1e-9, 3.290526731492 for 1e-3).
        let z = 6.109_410_204_869f64;
        assert!((chi_square_quantile(1, 1e-9) / (z * z) - 1.0).abs() < 1e-9);
        let z = 3.290_526_731_492f64;
        assert!((chi_square_quantile(1, 1e-3) / (z * z) - 1.0).abs() < 1e-9);
        // Odd and even agree with the neighbours' ordering, and no bound without a tail.
        let q: Vec<f64> = (1..=8).map(|k| chi_square_quantile(k, 1e-9)).collect();
        assert!(q.windows(2).all(|w| w[0] < w[1]), "{q:?}");
        assert_eq!(chi_square_quantile(0, 1e-9), f64::INFINITY);
        assert_eq!(chi_square_quantile(3, 0.0), f64::INFINITY);
        assert_eq!(chi_square_quantile(3, f64::NAN), f64::INFINITY);
    }
}
