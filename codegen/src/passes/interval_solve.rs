//! The closed-form joint solves on intervals: for a box of poses, an interval that holds the
//! joint the generated IKM computes at every pose of the box, or a proof that it refuses every
//! one, or "undecided".
//!
//! [`IntervalBackend`](crate::passes::interval_solve::IntervalBackend) runs the closed forms of [`crate::passes::closed_form`] on
//! [`Interval`](crate::graph::interval::Interval)s, following the `f64` backend's decisions ([`F64`](crate::passes::closed_form::F64): the sign of
//! the discriminant, the half-angle form by the sign of `x`, the sign of `k2`) only where the
//! whole box takes the same one; [`ChainIntervalSolver`](crate::passes::interval_solve::ChainIntervalSolver) adds the coefficients' interval
//! evaluation and the run-time root selection of a `branch where` chain, as
//! [`crate::passes::numeric::solve_chain`] does in `f64`.

use crate::graph::expr::{Graph, Var};
use crate::graph::interval::{Interval, IntervalProgram};
use crate::passes::closed_form::{self, Backend};
use crate::passes::ikm::ChainSolution;
use pkm_dsl::ir::Branch;

/// Why an interval solve gives no joint interval.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IntervalSolveError {
    /// Proven: the discriminant is negative over the whole box.
    Unreachable,
    /// The box straddles a boundary (a zero discriminant, the underflow limit) or an interval
    /// is too wide to decide.
    Undecided,
}

/// The closed-form solves on intervals. A decision the `f64` backend takes by a sign is taken
/// only when the whole interval has that sign; otherwise the value is
/// [`Interval::UNDEFINED`] or the error [`IntervalSolveError::Undecided`].
#[derive(Clone, Copy, Debug, Default)]
pub struct IntervalBackend;

impl Backend for IntervalBackend {
    type Value = Interval;
    type Error = IntervalSolveError;
    fn lit(&mut self, v: f64) -> Interval {
        Interval::point(v)
    }
    fn neg(&mut self, a: Interval) -> Interval {
        -a
    }
    fn add(&mut self, a: Interval, b: Interval) -> Interval {
        a + b
    }
    fn sub(&mut self, a: Interval, b: Interval) -> Interval {
        a - b
    }
    fn mul(&mut self, a: Interval, b: Interval) -> Interval {
        a * b
    }
    fn div(&mut self, a: Interval, b: Interval) -> Interval {
        a / b
    }
    fn bind<const K: usize>(
        &mut self,
        _: [&str; K],
        values: [Interval; K],
        _: bool,
    ) -> [Interval; K] {
        values
    }
    /// `sqrt(plus - minus)` when the difference is positive and the terms are normal numbers
    /// over the whole box (so `f64` accepts every pose of it); `Unreachable` when the
    /// difference is negative over it (so `f64` refuses every pose, whatever the scale).
    fn sqrt_discriminant(
        &mut self,
        _: usize,
        plus: Interval,
        minus: Interval,
    ) -> Result<Interval, IntervalSolveError> {
        let d = plus - minus;
        if d.is_undefined() {
            return Err(IntervalSolveError::Undecided);
        }
        if d.hi < 0.0 {
            return Err(IntervalSolveError::Unreachable);
        }
        // The smallest scale `max(|plus|, |minus|)` over the box.
        let scale = plus.mig().max(minus.mig());
        if d.lo > 0.0 && scale >= f64::MIN_POSITIVE {
            Ok(d.sqrt())
        } else {
            Err(IntervalSolveError::Undecided)
        }
    }
    /// As [`closed_form::F64`]'s: the half-angle form by the sign of `x`.
    fn revolute_angle(&mut self, y: Interval, x: Interval, r: Interval) -> Interval {
        revolute_angle(y, x, r)
    }
    /// `1` if `v > 0` over the box, `-1` if `v <= 0` over it, else undefined.
    fn sign(&mut self, v: Interval) -> Interval {
        if v.lo > 0.0 {
            Interval::point(1.0)
        } else if v.hi <= 0.0 {
            Interval::point(-1.0)
        } else {
            Interval::UNDEFINED
        }
    }
}

/// `atan2(y, x)` with `r = sqrt(x^2 + y^2)`, as the generated code computes it: `2 atan(y /
/// (r + x))` where `x >= 0`, `2 atan((r - x) / y)` where `x < 0`. A box on both sides of
/// `x = 0` takes the hull of both forms, each on its part of `x` (the angle is continuous there
/// when `y` keeps its sign; where `y` reaches 0 the second form, hence the hull, is undefined).
/// Undefined unless `r > 0` over the box (the generated code calls `atan2` elsewhere).
pub fn revolute_angle(y: Interval, x: Interval, r: Interval) -> Interval {
    if r.is_undefined() || r.lo <= 0.0 {
        return Interval::UNDEFINED;
    }
    let two = Interval::point(2.0);
    let right = |x: Interval| two * (y / (r + x)).atan();
    let left = |x: Interval| two * ((r - x) / y).atan();
    if x.lo >= 0.0 {
        right(x)
    } else if x.hi < 0.0 {
        left(x)
    } else {
        let non_negative = x.intersect(Interval::new(0.0, f64::MAX));
        let negative = x.intersect(Interval::new(-f64::MAX, 0.0));
        right(non_negative).hull(left(negative))
    }
}

/// What the generated IKM of one chain does over a box of poses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ChainVerdict {
    /// Proven: at every pose of the box the generated IKM returns a joint, and it lies in this
    /// interval.
    Joint(Interval),
    /// Proven: the generated IKM refuses every pose of the box (no root, or neither root
    /// satisfies the chain's run-time branch condition).
    Unreachable,
    /// Nothing proven.
    Undecided,
}

/// One chain's interval solve, compiled once: the programs of its coefficients and of its
/// run-time branch condition.
#[derive(Clone, Debug)]
pub struct ChainIntervalSolver {
    /// 0-based chain index (its joint is `Var::Joint(k)`).
    k: usize,
    solution: ChainSolution,
    /// The coefficients, in [`ChainSolution::coefficients`] order (at most three).
    coefficients: IntervalProgram,
    /// The root tried first and the condition's program, for a root selected at run time.
    condition: Option<(Branch, IntervalProgram)>,
}

/// The leaf values of a chain's solve: parameters `p`, pose box `x`, joint `k` at `q`.
fn leaf(p: &[f64], x: &[Interval], joint: Option<(usize, Interval)>, v: Var) -> Interval {
    match v {
        Var::Pose(i) => x.get(usize::from(i)).copied(),
        Var::Param(i) => p.get(usize::from(i)).map(|&value| Interval::point(value)),
        Var::Joint(i) => joint.and_then(|(k, q)| (usize::from(i) == k).then_some(q)),
        // The IKM reads no velocity; implicit unknowns have no interval solve (such models
        // are not certified).
        Var::Rate(_) | Var::Implicit(_) => None,
    }
    .unwrap_or(Interval::UNDEFINED)
}

impl ChainIntervalSolver {
    /// The solver of chain `k` (0-based) of shape `solution`, whose nodes are in `g`.
    pub fn new(g: &Graph, k: usize, solution: &ChainSolution) -> ChainIntervalSolver {
        let condition = match solution.branch() {
            Some((first, Some(node))) => Some((first, IntervalProgram::new(g, &[node]))),
            _ => None,
        };
        ChainIntervalSolver {
            k,
            solution: *solution,
            coefficients: IntervalProgram::new(g, &solution.coefficients()),
            condition,
        }
    }

    /// The verdict over the pose box `x` at parameters `p`, following the generated IKM's
    /// root selection; `scratch` is reused across calls (no allocation after the first).
    pub fn solve(&self, p: &[f64], x: &[Interval], scratch: &mut Vec<Interval>) -> ChainVerdict {
        let mut c = [Interval::UNDEFINED; 3];
        self.coefficients
            .run_with(|v| leaf(p, x, None, v), scratch, &mut c);
        let first = self.root(&c, None);
        let Some((branch, condition)) = &self.condition else {
            return first;
        };
        // Both roots share the discriminant: the first one's refusal is the chain's, as in
        // `solve_chain`, which does not try the other root after a solve error.
        let ChainVerdict::Joint(q) = first else {
            return first;
        };
        match self.holds(condition, p, x, q, scratch) {
            Some(true) => return first,
            Some(false) => {}
            None => return ChainVerdict::Undecided,
        }
        let other = ChainSolution::other_root(*branch);
        match self.root(&c, Some(other)) {
            ChainVerdict::Joint(q) => match self.holds(condition, p, x, q, scratch) {
                Some(true) => ChainVerdict::Joint(q),
                Some(false) => ChainVerdict::Unreachable,
                None => ChainVerdict::Undecided,
            },
            refused => refused,
        }
    }

    /// The verdict of one root (`None`: the solution's own branch), from the coefficients.
    fn root(&self, coefficients: &[Interval; 3], root: Option<Branch>) -> ChainVerdict {
        // No closed form to enclose (the certification refuses such models up front).
        if self.solution.is_numeric() {
            return ChainVerdict::Undecided;
        }
        let solution = match root {
            Some(root) => self.solution.with_branch(root, None),
            None => self.solution,
        };
        let mut next = coefficients.iter().copied();
        let solved = closed_form::solve(
            &mut IntervalBackend,
            self.k + 1,
            &solution,
            || next.next().unwrap_or(Interval::UNDEFINED),
            "q",
        );
        match solved {
            Ok(s) if !s.q.is_undefined() => ChainVerdict::Joint(s.q),
            Ok(_) | Err(IntervalSolveError::Undecided) => ChainVerdict::Undecided,
            Err(IntervalSolveError::Unreachable) => ChainVerdict::Unreachable,
        }
    }

    /// Whether the condition is positive over the box at joint interval `q`: `Some(true)` if
    /// proven to hold (`> 0`), `Some(false)` if proven not to (`<= 0`), `None` if undecided.
    fn holds(
        &self,
        condition: &IntervalProgram,
        p: &[f64],
        x: &[Interval],
        q: Interval,
        scratch: &mut Vec<Interval>,
    ) -> Option<bool> {
        let mut value = [Interval::UNDEFINED];
        condition.run_with(|v| leaf(p, x, Some((self.k, q)), v), scratch, &mut value);
        let [value] = value;
        if value.lo > 0.0 {
            Some(true)
        } else if value.hi <= 0.0 {
            Some(false)
        } else {
            None
        }
    }
}

/// Chain `k`'s verdict over the pose box `x` at parameters `p`: the interval counterpart of
/// [`crate::passes::numeric::solve_chain`]. Compiles the chain's programs on each call: for
/// repeated solves build a [`ChainIntervalSolver`] once.
pub fn solve_chain_interval(
    g: &Graph,
    k: usize,
    solution: &ChainSolution,
    p: &[f64],
    x: &[Interval],
) -> ChainVerdict {
    ChainIntervalSolver::new(g, k, solution).solve(p, x, &mut Vec::new())
}
