//! The run-time solve of a block of implicit unknowns: the `m <= MAX_BLOCK` variables that a
//! model defines only through `g(u) = 0` (the passive joints of a passive leg, the parasitic
//! pose coordinates of a 3-PRS head), given `g` and its Jacobian by generated code.
//!
//! Damped Newton: each step solves `J du = -g` by Gaussian elimination with partial pivoting
//! and halves the step until the residual's max-norm decreases. Every decision is taken on
//! real parts (`to_f64`) while the arithmetic stays in `T`, so on dual numbers the solution
//! carries the implicit-function derivatives: once the real part has converged, one more full
//! Newton step in `T` sets the dual part to `-J^-1 dg/dp`, whatever it was before. No
//! allocation, no panic.

use nalgebra::RealField;

use crate::error::{Error, Result};
use crate::linalg::{all_finite_slice, to_f64};

/// Largest block of unknowns solved together (Cramer's rule in the compiler's derivatives).
pub const MAX_BLOCK: usize = 3;

/// Newton steps before `Error::NotConverged`.
pub const MAX_NEWTON_STEPS: usize = 60;

/// Step halvings per Newton step: `2^-30` of a Newton step is below any useful move.
const MAX_HALVINGS: usize = 30;

/// Ulps of the residual's scale below which it is round-off (`1.4e-14` relative for f64).
const ROUNDOFF_ULPS: f64 = 64.0;

/// Relative slack of a declared range: a root on its bound may round to just outside.
const RANGE_SLACK: f64 = 1e-9;

const WHAT: &str = "implicit unknowns";

/// The unknowns, residual and Jacobian (row-major, stride `m`) at one point.
#[derive(Clone, Copy)]
struct Point<T> {
    u: [T; MAX_BLOCK],
    g: [T; MAX_BLOCK],
    jac: [T; MAX_BLOCK * MAX_BLOCK],
    /// `max |g_i|`, real parts.
    norm: f64,
}

/// Solves `g(u) = 0` for the `m = u.len()` unknowns `u` (in: the start, out: the solution),
/// `residual(u, g, jac)` writing `g` (`m` values) and `jac` (`m * m`, row-major
/// `dg_i/du_j`). `names` and `ranges` (SI, `None` unbounded) describe each unknown.
///
/// Converged when the Newton step is within 4 ulps of every unknown, when the residual is
/// exactly zero, or when two successive residuals are at round-off (64 ulps of the larger of
/// the start's residual and `max |J_ij u_j|`); at round-off any finite step is accepted.
///
/// # Errors
/// [`Error::Length`] `{ what: "implicit unknowns" }` unless `1 <= m <= MAX_BLOCK` and
/// `names`, `ranges` have `m` entries; [`Error::NonFinite`] `{ what: "implicit unknowns" }`
/// for a non-finite start or a non-finite `g` or `jac` there; [`Error::Singular`] for a
/// (numerically) zero pivot; [`Error::NotConverged`] after [`MAX_NEWTON_STEPS`] or when no
/// halving of a step decreases the residual; [`Error::OutOfRange`] for a solution outside
/// an unknown's declared range. `u` is only written on success.
pub fn solve_block<T: RealField + Copy>(
    u: &mut [T],
    names: &[&'static str],
    ranges: &[Option<(f64, f64)>],
    mut residual: impl FnMut(&[T], &mut [T], &mut [T]),
) -> Result<()> {
    let m = u.len();
    check_lengths(m, names.len(), ranges.len())?;
    let mut start = [T::zero(); MAX_BLOCK];
    for (s, v) in start.iter_mut().zip(u.iter()) {
        *s = *v;
    }
    let eps = to_f64(T::default_epsilon());
    // 1e-14 for f64, the same number of ulps for another T.
    let tiny = 1e-14 * (eps / f64::EPSILON);
    let mut here = evaluate(m, start, &mut residual).ok_or(Error::NonFinite { what: WHAT })?;
    let start_norm = here.norm;
    let mut was_roundoff = false;
    for step in 1..=MAX_NEWTON_STEPS {
        let du = newton_step(m, &here, tiny)?;
        let roundoff = here.norm <= ROUNDOFF_ULPS * eps * start_norm.max(term_scale(m, &here));
        // Converged: the step is at the unknowns' rounding, the residual vanishes, or a
        // Newton step from round-off stayed at round-off (an ill-conditioned J whose step
        // never gets below a few ulps). The last full step then gives the dual parts.
        let small =
            (0..m).all(|i| to_f64(du[i]).abs() <= 4.0 * eps * (1.0 + to_f64(here.u[i]).abs()));
        if small || here.norm == 0.0 || (roundoff && was_roundoff) {
            let mut x = here.u;
            for (x, d) in x.iter_mut().zip(du.iter()) {
                *x += *d;
            }
            return finish(u, &x, names, ranges);
        }
        was_roundoff = roundoff;
        let stuck = Error::NotConverged {
            iterations: step,
            residual: here.norm,
        };
        here = backtrack(m, &here, &du, roundoff, &mut residual).ok_or(stuck)?;
    }
    Err(Error::NotConverged {
        iterations: MAX_NEWTON_STEPS,
        residual: here.norm,
    })
}

/// `Ok` for `1 <= m <= MAX_BLOCK` names and ranges.
fn check_lengths(m: usize, names: usize, ranges: usize) -> Result<()> {
    let length = |expected, found| {
        Err(Error::Length {
            what: WHAT,
            expected,
            found,
        })
    };
    if m == 0 {
        length(1, 0)
    } else if m > MAX_BLOCK {
        length(MAX_BLOCK, m)
    } else if names != m {
        length(m, names)
    } else if ranges != m {
        length(m, ranges)
    } else {
        Ok(())
    }
}

/// The system at `u`; `None` when `g` or `jac` is not finite.
fn evaluate<T: RealField + Copy>(
    m: usize,
    u: [T; MAX_BLOCK],
    residual: &mut impl FnMut(&[T], &mut [T], &mut [T]),
) -> Option<Point<T>> {
    let mut point = Point {
        u,
        g: [T::zero(); MAX_BLOCK],
        jac: [T::zero(); MAX_BLOCK * MAX_BLOCK],
        norm: 0.0,
    };
    // m <= MAX_BLOCK is checked, so these slices are in bounds.
    let (u, g, jac) = (&point.u[..m], &mut point.g[..m], &mut point.jac[..m * m]);
    if !all_finite_slice(u) {
        return None;
    }
    residual(u, g, jac);
    if !(all_finite_slice(g) && all_finite_slice(jac)) {
        return None;
    }
    point.norm = max_abs(&point.g[..m]);
    Some(point)
}

/// `max |v_i|` of the real parts.
fn max_abs<T: RealField + Copy>(v: &[T]) -> f64 {
    v.iter().fold(0.0, |acc, x| acc.max(to_f64(*x).abs()))
}

/// `max |J_ij u_j|`: the size of the residual's terms, whose rounding is the residual's floor.
fn term_scale<T: RealField + Copy>(m: usize, p: &Point<T>) -> f64 {
    let mut scale = 0.0f64;
    for row in p.jac.chunks_exact(m).take(m) {
        for (j, u) in row.iter().zip(p.u.iter()) {
            scale = scale.max((to_f64(*j) * to_f64(*u)).abs());
        }
    }
    scale
}

/// The Newton step `du = -J^-1 g` at `p`, by Gaussian elimination with partial pivoting on
/// the real parts.
///
/// # Errors
/// [`Error::Singular`] `{ condition: INFINITY }` when a pivot is at most `tiny` times the
/// largest entry of `J` (or zero).
fn newton_step<T: RealField + Copy>(m: usize, p: &Point<T>, tiny: f64) -> Result<[T; MAX_BLOCK]> {
    let (mut a, mut b) = (p.jac, p.g);
    for v in b.iter_mut() {
        *v = -*v;
    }
    let big = max_abs(&a[..m * m]);
    for k in 0..m {
        let mut pivot = k;
        for i in k + 1..m {
            if to_f64(a[i * m + k]).abs() > to_f64(a[pivot * m + k]).abs() {
                pivot = i;
            }
        }
        // J is finite (`evaluate`), so no NaN gets past `<=`.
        if to_f64(a[pivot * m + k]).abs() <= tiny * big {
            return Err(Error::Singular {
                condition: f64::INFINITY,
            });
        }
        if pivot != k {
            for j in 0..m {
                a.swap(k * m + j, pivot * m + j);
            }
            b.swap(k, pivot);
        }
        for i in k + 1..m {
            let f = a[i * m + k] / a[k * m + k];
            for j in k + 1..m {
                let akj = a[k * m + j];
                a[i * m + j] -= f * akj;
            }
            let bk = b[k];
            b[i] -= f * bk;
        }
    }
    for i in (0..m).rev() {
        let mut s = b[i];
        for j in i + 1..m {
            s -= a[i * m + j] * b[j];
        }
        b[i] = s / a[i * m + i];
    }
    Ok(b)
}

/// The first of `p.u + du`, `p.u + du / 2`, ... whose system is finite and whose residual is
/// below `p`'s (any finite one when `p` is at round-off); `None` after `MAX_HALVINGS`.
fn backtrack<T: RealField + Copy>(
    m: usize,
    p: &Point<T>,
    du: &[T; MAX_BLOCK],
    roundoff: bool,
    residual: &mut impl FnMut(&[T], &mut [T], &mut [T]),
) -> Option<Point<T>> {
    let half: T = nalgebra::convert(0.5);
    let mut s = T::one();
    for _ in 0..=MAX_HALVINGS {
        let mut trial = p.u;
        for (x, d) in trial.iter_mut().zip(du.iter()) {
            *x += s * *d;
        }
        // A point where the system is not finite (outside its domain) is a failed trial.
        if let Some(next) = evaluate(m, trial, residual)
            && (roundoff || next.norm < p.norm)
        {
            return Some(next);
        }
        s *= half;
    }
    None
}

/// Writes the solution `x` to `u` after checking it is finite and in its declared ranges.
fn finish<T: RealField + Copy>(
    u: &mut [T],
    x: &[T; MAX_BLOCK],
    names: &[&'static str],
    ranges: &[Option<(f64, f64)>],
) -> Result<()> {
    if !all_finite_slice(&x[..u.len()]) {
        return Err(Error::NonFinite { what: WHAT });
    }
    for ((v, name), range) in x.iter().zip(names).zip(ranges) {
        let value = to_f64(*v);
        if let Some((lo, hi)) = *range {
            let inside = value >= lo - RANGE_SLACK * (1.0 + lo.abs())
                && value <= hi + RANGE_SLACK * (1.0 + hi.abs());
            if !inside {
                return Err(Error::OutOfRange {
                    variable: name,
                    value,
                });
            }
        }
    }
    for (out, v) in u.iter_mut().zip(x.iter()) {
        *out = *v;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use num_dual::Dual64;

    use super::*;

    const LEG: [&str; 3] = ["a", "b", "s"];
    const FREE: [Option<(f64, f64)>; 3] = [None; 3];

    /// A passive leg `[s sin b, -s sin a cos b, s cos a cos b] = p` in `(a, b, s)`.
    fn leg<T: RealField + Copy>(p: [T; 3]) -> impl FnMut(&[T], &mut [T], &mut [T]) {
        move |u, g, jac| {
            let (a, b, s) = (u[0], u[1], u[2]);
            let (sa, ca, sb, cb) = (a.sin(), a.cos(), b.sin(), b.cos());
            g.copy_from_slice(&[s * sb - p[0], -s * sa * cb - p[1], s * ca * cb - p[2]]);
            jac[..3].copy_from_slice(&[T::zero(), s * cb, sb]);
            jac[3..6].copy_from_slice(&[-s * ca * cb, s * sa * sb, -sa * cb]);
            jac[6..].copy_from_slice(&[-s * sa * cb, -s * ca * sb, ca * cb]);
        }
    }

    fn closed_form<T: RealField + Copy>(p: [T; 3]) -> [T; 3] {
        let (x, y, z) = (p[0], p[1], p[2]);
        let rho = (y * y + z * z).sqrt();
        [(-y).atan2(z), x.atan2(rho), (x * x + rho * rho).sqrt()]
    }

    fn cube<T: RealField + Copy>(u: &[T], g: &mut [T], jac: &mut [T]) {
        g[0] = u[0] * u[0] * u[0] - nalgebra::convert(2.0);
        jac[0] = u[0] * u[0] * nalgebra::convert(3.0);
    }

    #[test]
    fn implicit_solve_cube_root() {
        let mut u = [1.0];
        solve_block(&mut u, &["q"], &[None], cube).unwrap();
        assert!((u[0] - 2f64.cbrt()).abs() < 1e-15, "{}", u[0]);
        let mut v = [1.0f32];
        solve_block(&mut v, &["q"], &[None], cube).unwrap();
        assert!((v[0] - 2f32.cbrt()).abs() < 1e-6, "{}", v[0]);
    }

    #[test]
    fn implicit_solve_passive_leg() {
        let p = [0.1, -0.2, 0.8];
        let mut u = [0.0f64, 0.0, 0.75];
        solve_block(&mut u, &LEG, &FREE, leg(p)).unwrap();
        for (got, want) in u.iter().zip(closed_form(p)) {
            assert!((got - want).abs() < 1e-13, "{u:?}");
        }
    }

    #[test]
    fn implicit_solve_damping_rescues_a_diverging_newton() {
        // Undamped Newton on atan(u) diverges from |u| > 1.39.
        let f = |u: &[f64], g: &mut [f64], j: &mut [f64]| {
            g[0] = u[0].atan();
            j[0] = 1.0 / (1.0 + u[0] * u[0]);
        };
        let mut u = [3.0];
        solve_block(&mut u, &["q"], &[None], f).unwrap();
        assert!(u[0].abs() < 1e-15, "{}", u[0]);
    }

    #[test]
    fn implicit_solve_ill_conditioned_stops_at_round_off() {
        // cond(J) ~ 4e8: the steps at round-off stay far above 4 ulps of u.
        let e = 1e-8;
        let f = move |u: &[f64], g: &mut [f64], j: &mut [f64]| {
            g[0] = u[0] + u[1] - 2.0;
            g[1] = u[0] + (1.0 + e) * u[1] - 2.0 - e;
            j.copy_from_slice(&[1.0, 1.0, 1.0, 1.0 + e]);
        };
        let mut u = [0.3, 0.4];
        solve_block(&mut u, &["x", "y"], &[None; 2], f).unwrap();
        assert!(u.iter().all(|v| (v - 1.0).abs() < 1e-6), "{u:?}");
    }

    #[test]
    fn implicit_solve_dual_parts_are_the_implicit_derivatives() {
        let (p0, dir) = ([0.1, -0.2, 0.8], [0.3, 0.5, -0.7]);
        let t = Dual64::from_re(0.0).derivative();
        let p = [0, 1, 2].map(|i| Dual64::from_re(p0[i]) + t * dir[i]);
        // A start carrying a wrong dual part: the last Newton step replaces it.
        let mut u = [0.0, 0.0, 0.75].map(|v| Dual64::new(v, 5.0));
        solve_block(&mut u, &LEG, &FREE, leg(p)).unwrap();
        let want = closed_form(p);
        // And by central differences of the closed form in f64.
        let h = 1e-6;
        let at = |t: f64| closed_form([0, 1, 2].map(|i| p0[i] + t * dir[i]));
        let (plus, minus) = (at(h), at(-h));
        for i in 0..3 {
            assert!((u[i].re - want[i].re).abs() < 1e-13, "{u:?}");
            let rel = (u[i].eps - want[i].eps).abs() / want[i].eps.abs();
            assert!(rel < 1e-12, "unknown {i}: {} vs {}", u[i].eps, want[i].eps);
            let fd = (plus[i] - minus[i]) / (2.0 * h);
            assert!((u[i].eps - fd).abs() / fd.abs() < 1e-8, "{i}: {fd}");
        }
    }

    #[test]
    fn implicit_solve_typed_errors() {
        let plus_one = |u: &[f64], g: &mut [f64], j: &mut [f64]| {
            g[0] = u[0] * u[0] + 1.0;
            j[0] = 2.0 * u[0];
        };
        let singular = Err(Error::Singular {
            condition: f64::INFINITY,
        });
        assert_eq!(solve_block(&mut [0.0], &["q"], &[None], plus_one), singular);
        for start in [1.0, 0.5, -3.0, 1e3] {
            match solve_block(&mut [start], &["q"], &[None], plus_one) {
                Err(Error::NotConverged { .. } | Error::Singular { .. }) => {}
                other => panic!("{start}: {other:?}"),
            }
        }
        let nan = |_: &[f64], g: &mut [f64], j: &mut [f64]| {
            g[0] = f64::NAN;
            j[0] = 1.0;
        };
        let non_finite = Err(Error::NonFinite { what: WHAT });
        assert_eq!(solve_block(&mut [1.0], &["q"], &[None], nan), non_finite);
        assert_eq!(
            solve_block(&mut [f64::INFINITY], &["q"], &[None], cube),
            non_finite
        );
        let mut u = [1.0, 1.0];
        let ranges = [Some((-1.0, 1.0)), Some((0.0, 1.0))];
        let two = |u: &[f64], g: &mut [f64], j: &mut [f64]| {
            g.copy_from_slice(&[u[0] - 0.5, u[1] * u[1] * u[1] - 2.0]);
            j.copy_from_slice(&[1.0, 0.0, 0.0, 3.0 * u[1] * u[1]]);
        };
        match solve_block(&mut u, &["x", "y"], &ranges, two) {
            Err(Error::OutOfRange {
                variable: "y",
                value,
            }) => {
                assert!((value - 2f64.cbrt()).abs() < 1e-15);
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(u, [1.0, 1.0], "u is only written on success");
        // A root on its bound, rounded outside, is accepted.
        let bound = [Some((-1.0, 1.0)), Some((0.0, 2f64.cbrt() - 1e-12))];
        assert_eq!(solve_block(&mut u, &["x", "y"], &bound, two), Ok(()));
        // (m, names, ranges) -> (expected, found).
        for (m, n, r, (expected, found)) in [
            (0, 0, 0, (1, 0)),
            (4, 4, 4, (3, 4)),
            (2, 1, 2, (2, 1)),
            (2, 2, 3, (2, 3)),
        ] {
            let got = solve_block(&mut [1.0; 4][..m], &["q"; 4][..n], &[None; 4][..r], cube);
            let what = WHAT;
            assert_eq!(
                got,
                Err(Error::Length {
                    what,
                    expected,
                    found
                })
            );
        }
    }

    #[test]
    fn implicit_solve_random_starts_never_panic() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = |lo: f64, hi: f64| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            lo + (hi - lo) * ((state >> 11) as f64 / (1u64 << 53) as f64)
        };
        let mut solved = 0;
        for _ in 0..2000 {
            let p = [0; 3].map(|_| uniform(-2.0, 2.0));
            let mut u = [uniform(-4.0, 4.0), uniform(-4.0, 4.0), uniform(-3.0, 3.0)];
            match solve_block(&mut u, &LEG, &FREE, leg(p)) {
                Ok(()) => {
                    // Any branch (s < 0, a + pi, ...), but a root.
                    let (mut g, mut j) = ([0.0; 3], [0.0; 9]);
                    leg(p)(&u, &mut g, &mut j);
                    assert!(max_abs(&g) < 1e-12, "{p:?} {u:?} {g:?}");
                    solved += 1;
                }
                Err(Error::NotConverged { .. } | Error::Singular { .. }) => {}
                Err(other) => panic!("{other:?}"),
            }
        }
        assert!(solved > 1500, "{solved}");
    }
}
