//! The numeric IKM of one chain whose closure has no recognised closed form: the root of
//! `f(q) = 0` inside the joint's declared range, given `f` and `df/dq` (generated).
//!
//! The range is scanned at [`SCAN_POINTS`] evenly spaced joints from the end the chain's
//! branch names (the highest root for `branch +` / `max`, the lowest for `-` / `min`); the
//! first sign change brackets the root, which a safeguarded Newton iteration refines: a
//! Newton step is taken when it stays inside the bracket and shrinks at least as fast as
//! bisection would, else the bracket is halved, so the iteration converges whatever the
//! slope. A root that touches zero without a sign change (a double root, a tangency) is not
//! bracketed and the pose is reported unreachable: it is the boundary of the chain's workspace.
//! No allocation, no panic; the same arithmetic in the C runtime (`emit/c/runtime.c`).

use nalgebra::RealField;

use crate::error::{Error, Result};
use crate::linalg::to_f64;

/// Joints evaluated on the scan, ends included: two roots closer than a 128th of the range
/// can hide each other.
pub const SCAN_POINTS: usize = 129;

/// Refinement steps before [`Error::NotConverged`]; bisection alone halves a bracket of a
/// 128th of the range to one ulp in about 60.
pub const MAX_REFINE_STEPS: usize = 100;

/// Which root of the range the scan returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RootSide {
    /// The lowest root (`branch -` / `min`).
    Lowest,
    /// The highest root (`branch +` / `max`).
    Highest,
}

/// The root of `residual` (returning `(f, df/dq)` at `q`) in `[lo, hi]` for chain `chain`
/// (1-based), on the side `side`: [`RootSearch`] driven to its end.
///
/// # Errors
/// As [`RootSearch::new`] and [`RootSearch::step`].
pub fn solve_in_range<T: RealField + Copy>(
    chain: usize,
    range: (T, T),
    side: RootSide,
    mut residual: impl FnMut(T) -> (T, T),
) -> Result<T> {
    let mut search = RootSearch::new(chain, range, side)?;
    // Ends: the scan takes at most SCAN_POINTS steps, the refinement MAX_REFINE_STEPS.
    loop {
        let (f, slope) = residual(search.point());
        if let Some(done) = search.step(f, slope) {
            return done;
        }
    }
}

/// Where the search is.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    /// Evaluating scan point `k`.
    Scan(usize),
    /// Refining, after `n` steps.
    Refine(usize),
}

/// The search as a state machine driven by its caller (reverse communication): evaluate the
/// residual at [`point`](Self::point), pass it to [`step`](Self::step), until `step` returns
/// the result. The generated C drives the same machine with its residual printed inline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RootSearch<T> {
    chain: usize,
    lo: T,
    hi: T,
    side: RootSide,
    phase: Phase,
    /// The joint to evaluate next.
    q: T,
    /// The last finite scan point and its residual.
    a: T,
    fa: T,
    /// `min |f|` over the scan (the unreachable pose's margin).
    smallest: T,
    /// The bracket: `low` where f has the sign of `fa`, `high` where it has the other.
    low: T,
    high: T,
    low_negative: bool,
    /// The last step's length (the safeguard's reference).
    last_width: T,
}

impl<T: RealField + Copy> RootSearch<T> {
    /// A search of `[lo, hi]` for chain `chain` (1-based).
    ///
    /// # Errors
    /// [`Error::NonFinite`] `{ what: "joint range" }` unless `lo < hi`, both finite.
    pub fn new(chain: usize, (lo, hi): (T, T), side: RootSide) -> Result<Self> {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(Error::NonFinite {
                what: "joint range",
            });
        }
        let mut search = RootSearch {
            chain,
            lo,
            hi,
            side,
            phase: Phase::Scan(0),
            q: lo,
            a: lo,
            fa: T::zero(),
            smallest: T::zero(),
            low: lo,
            high: hi,
            low_negative: false,
            last_width: hi - lo,
        };
        search.q = search.scan_point(0);
        Ok(search)
    }

    /// The joint at which to evaluate the residual next.
    pub fn point(&self) -> T {
        self.q
    }

    /// Scan point `k` of `SCAN_POINTS`, from the side's end.
    fn scan_point(&self, k: usize) -> T {
        let t: T = nalgebra::convert(k as f64);
        let steps: T = nalgebra::convert((SCAN_POINTS - 1) as f64);
        match self.side {
            RootSide::Lowest => self.lo + (self.hi - self.lo) * (t / steps),
            RootSide::Highest => self.hi - (self.hi - self.lo) * (t / steps),
        }
    }

    /// Takes the residual `f` and its slope at [`point`](Self::point); `None` to go on.
    ///
    /// # Errors
    /// [`Error::Unreachable`] `{ chain, discriminant: -min |f| }` when the scan finds no sign
    /// change; [`Error::NotConverged`] when the refinement does not close the bracket (a
    /// residual that is not finite inside it).
    pub fn step(&mut self, f: T, slope: T) -> Option<Result<T>> {
        match self.phase {
            Phase::Scan(k) => self.scan(k, f),
            Phase::Refine(n) => self.refine(n, f, slope),
        }
    }

    fn scan(&mut self, k: usize, f: T) -> Option<Result<T>> {
        let q = self.q;
        if f == T::zero() {
            return Some(Ok(q));
        }
        if k == 0 || f.abs() < self.smallest || !self.smallest.is_finite() {
            self.smallest = f.abs();
        }
        // A non-finite residual is a gap in the scan: the bracket spans it.
        if f.is_finite() {
            if k > 0 && self.fa.is_finite() && (self.fa < T::zero()) != (f < T::zero()) {
                let two: T = nalgebra::convert(2.0);
                (self.low, self.high) = (self.a, q);
                self.low_negative = self.fa < T::zero();
                self.last_width = (self.high - self.low).abs();
                self.q = (self.low + self.high) / two;
                self.phase = Phase::Refine(0);
                return None;
            }
            (self.a, self.fa) = (q, f);
        } else if k == 0 {
            self.fa = f;
        }
        if k + 1 == SCAN_POINTS {
            return Some(Err(Error::Unreachable {
                chain: self.chain,
                discriminant: -to_f64(self.smallest),
            }));
        }
        self.q = self.scan_point(k + 1);
        self.phase = Phase::Scan(k + 1);
        None
    }

    fn refine(&mut self, n: usize, f: T, slope: T) -> Option<Result<T>> {
        let (q, two) = (self.q, nalgebra::convert::<f64, T>(2.0));
        if f == T::zero() {
            return Some(Ok(q));
        }
        if !f.is_finite() || n + 1 >= MAX_REFINE_STEPS {
            return Some(Err(Error::NotConverged {
                iterations: n + 1,
                residual: to_f64(f.abs()),
            }));
        }
        if (f < T::zero()) == self.low_negative {
            self.low = q;
        } else {
            self.high = q;
        }
        let (left, right) = if self.low < self.high {
            (self.low, self.high)
        } else {
            (self.high, self.low)
        };
        let newton = q - f / slope;
        // Converged: the Newton correction is below the joint's rounding (checked before the
        // bracket test: at the root, q is one of the bracket's ends), or the bracket is.
        let tolerance = T::default_epsilon() * two * (q.abs() + T::one());
        if newton.is_finite() && (newton - q).abs() <= tolerance {
            return Some(Ok(newton));
        }
        if right - left <= tolerance {
            return Some(Ok((left + right) / two));
        }
        // Newton inside the bracket and at least halving the step, else bisection.
        let next = if newton.is_finite()
            && newton > left
            && newton < right
            && (newton - q).abs() * two <= self.last_width
        {
            newton
        } else {
            (left + right) / two
        };
        self.last_width = (next - q).abs();
        self.q = next;
        self.phase = Phase::Refine(n + 1);
        None
    }
}

#[cfg(test)]
mod tests {
    use super::{Error, RootSide, solve_in_range};

    #[test]
    fn the_branch_chooses_the_lowest_or_the_highest_root() {
        // (q - 0.3)(q - 1.7)(q + 2.2): three roots in [-3, 3].
        let f = |q: f64| {
            let (a, b, c) = (q - 0.3, q - 1.7, q + 2.2);
            (a * b * c, b * c + a * c + a * b)
        };
        let low = solve_in_range(1, (-3.0, 3.0), RootSide::Lowest, f).unwrap();
        let high = solve_in_range(1, (-3.0, 3.0), RootSide::Highest, f).unwrap();
        assert!((low + 2.2).abs() < 1e-15, "{low}");
        assert!((high - 1.7).abs() < 1e-15, "{high}");
    }

    #[test]
    fn a_transcendental_root_to_full_precision() {
        // q + 0.2 q^3 = cos(2 q) + 0.5 sin(q): the shape of a helical chain.
        let f = |q: f64| {
            (
                q + 0.2 * q.powi(3) - (2.0 * q).cos() - 0.5 * q.sin(),
                1.0 + 0.6 * q * q + 2.0 * (2.0 * q).sin() - 0.5 * q.cos(),
            )
        };
        let q = solve_in_range(2, (-1.0, 2.0), RootSide::Highest, f).unwrap();
        // The root to 40 digits (mpmath): 0.60055432590200862466...
        assert!(
            (q - 0.600_554_325_902_008_6).abs() <= 2.0 * f64::EPSILON,
            "{q}"
        );
    }

    #[test]
    fn a_wrong_slope_still_converges_by_bisection() {
        let f = |q: f64| (q * q * q - 0.125, -1e3);
        let q = solve_in_range(1, (0.0, 1.0), RootSide::Lowest, f).unwrap();
        assert!((q - 0.5).abs() < 1e-15, "{q}");
    }

    #[test]
    fn no_sign_change_is_unreachable_and_bad_ranges_are_refused() {
        let f = |q: f64| (q * q + 0.01, 2.0 * q);
        match solve_in_range(3, (-1.0, 1.0), RootSide::Lowest, f) {
            Err(Error::Unreachable {
                chain: 3,
                discriminant,
            }) => assert!((-0.0101..0.0).contains(&discriminant), "{discriminant}"),
            other => panic!("{other:?}"),
        }
        for range in [
            (1.0, 1.0),
            (1.0, -1.0),
            (f64::NAN, 1.0),
            (0.0, f64::INFINITY),
        ] {
            assert_eq!(
                solve_in_range(1, range, RootSide::Lowest, f),
                Err(Error::NonFinite {
                    what: "joint range"
                })
            );
        }
        // NaN inside the bracket: reported, not looped on.
        let g = |q: f64| {
            if q > 0.2 && q < 0.8 {
                (f64::NAN, 1.0)
            } else {
                (q - 0.5, 1.0)
            }
        };
        assert!(matches!(
            solve_in_range(1, (0.0, 1.0), RootSide::Lowest, g),
            Err(Error::NotConverged { .. })
        ));
    }

    #[test]
    fn f32_works_too() {
        let f = |q: f32| (q.sin() - 0.5, q.cos());
        let q = solve_in_range(1, (0.0f32, 1.5), RootSide::Lowest, f).unwrap();
        assert!((q - core::f32::consts::FRAC_PI_6).abs() < 1e-6, "{q}");
    }
}
