//! Interval evaluation of expression graphs, with outward rounding.
//!
//! An [`Interval`](crate::graph::interval::Interval) encloses a set of reals; every operation of the table ([`Op`](pkm_dsl::op::Op)) gives an
//! interval that contains the exact real result at every real point of its operands, and also
//! the `f64` result [`Op::eval`](pkm_dsl::op::Op::eval) gives at every `f64` point of them (the endpoints are rounded
//! outward: one ulp for the correctly rounded `+ - * /` and `sqrt`, [`LIBM_ULPS`](crate::graph::interval::LIBM_ULPS) for the
//! library functions). What cannot be enclosed by finite bounds (a square root reaching below
//! 0, a division by an interval holding 0, a pole of `tan`, the branch cut of `atan2`, a NaN
//! or infinite input or result) is [`Interval::UNDEFINED`](crate::graph::interval::Interval::UNDEFINED), which every later operation
//! propagates: it means "nothing proven".
//!
//! [`IntervalProgram`](crate::graph::interval::IntervalProgram) is the evaluator compiled once for repeated runs; [`eval_interval`](crate::graph::interval::eval_interval) is
//! the one-shot form, with the interface of [`crate::graph::eval::eval`].

use crate::graph::expr::{Graph, Node, NodeId, Var};
use pkm_dsl::op::{Arithmetic, Op};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Ulps the endpoints of a library function (`sin`, ..., `atan2`) are widened by: the
/// platform's functions are not correctly rounded (their error is below 1 or 2 ulps), and
/// one more covers an endpoint on a binade boundary, where the ulp below is half the one above.
pub const LIBM_ULPS: u32 = 3;

/// Beyond this magnitude the trigonometric functions give their whole range (`sin`, `cos`) or
/// [`Interval::UNDEFINED`] (`tan`): the critical points are no longer located reliably.
const TRIG_MAX: f64 = 1e9;

/// Relative distance (to `1 + |x|`) within which an interval is taken to contain a critical
/// point of `sin`, `cos` or `tan`: those points are not representable, and computing
/// `phase + k period` in `f64` is off by a few ulps of the result.
const CRITICAL_TOL: f64 = 8.0 * f64::EPSILON;

/// A closed interval `[lo, hi]` of reals with finite `f64` bounds, or [`Interval::UNDEFINED`].
///
/// The derived equality compares the bounds, so `UNDEFINED != UNDEFINED` (NaN bounds): use
/// [`Interval::is_undefined`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

impl Default for Interval {
    /// [`Interval::UNDEFINED`]: nothing is known of a value not computed yet.
    fn default() -> Self {
        Interval::UNDEFINED
    }
}

/// `v` moved `n` representable numbers towards negative infinity.
fn down(v: f64, n: u32) -> f64 {
    (0..n).fold(v, |v, _| v.next_down())
}

/// `v` moved `n` representable numbers towards positive infinity.
fn up(v: f64, n: u32) -> f64 {
    (0..n).fold(v, |v, _| v.next_up())
}

/// The smallest and the largest of four numbers (NaN if any is).
fn min_max(v: [f64; 4]) -> (f64, f64) {
    if v.iter().any(|x| x.is_nan()) {
        return (f64::NAN, f64::NAN);
    }
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        })
}

/// Whether `[lo, hi]` may contain `phase + k period` for some integer `k` (conservative: a
/// point within [`CRITICAL_TOL`] of the interval counts). The interval is narrower than a
/// period, so only the few `k` around the first candidate are tried.
fn may_contain(lo: f64, hi: f64, phase: f64, period: f64) -> bool {
    let eps = CRITICAL_TOL * (1.0 + lo.abs().max(hi.abs()));
    let k0 = ((lo - phase) / period).floor();
    (-1..=2).any(|d| {
        let t = phase + (k0 + f64::from(d)) * period;
        t >= lo - eps && t <= hi + eps
    })
}

impl Interval {
    /// The interval of nothing proven: NaN bounds, propagated by every operation.
    pub const UNDEFINED: Interval = Interval {
        lo: f64::NAN,
        hi: f64::NAN,
    };

    /// `[v, v]`; [`Interval::UNDEFINED`] if `v` is NaN or infinite.
    pub fn point(v: f64) -> Interval {
        Interval::new(v, v)
    }

    /// `[lo, hi]`; [`Interval::UNDEFINED`] unless `lo <= hi` and both are finite.
    pub fn new(lo: f64, hi: f64) -> Interval {
        if lo <= hi && lo.is_finite() && hi.is_finite() {
            Interval { lo, hi }
        } else {
            Interval::UNDEFINED
        }
    }

    /// Whether nothing is proven about the value (the bounds are not a finite interval).
    pub fn is_undefined(self) -> bool {
        !(self.lo <= self.hi && self.lo.is_finite() && self.hi.is_finite())
    }

    /// `hi - lo` (NaN for [`Interval::UNDEFINED`]).
    pub fn width(self) -> f64 {
        self.hi - self.lo
    }

    /// A point of the interval near its middle (NaN for [`Interval::UNDEFINED`]).
    pub fn mid(self) -> f64 {
        // Halves first: `lo + hi` may overflow. Not `clamp`, which panics on NaN bounds.
        (0.5 * self.lo + 0.5 * self.hi).max(self.lo).min(self.hi)
    }

    /// Whether `v` lies in the interval (never for [`Interval::UNDEFINED`]).
    pub fn contains(self, v: f64) -> bool {
        self.lo <= v && v <= self.hi
    }

    /// Whether `other` lies in the interval (never when either is [`Interval::UNDEFINED`]).
    pub fn encloses(self, other: Interval) -> bool {
        self.lo <= other.lo && other.hi <= self.hi
    }

    /// The smallest interval holding both ([`Interval::UNDEFINED`] if either is).
    pub fn hull(self, other: Interval) -> Interval {
        if self.is_undefined() || other.is_undefined() {
            return Interval::UNDEFINED;
        }
        Interval::new(self.lo.min(other.lo), self.hi.max(other.hi))
    }

    /// The common part; [`Interval::UNDEFINED`] if there is none (or either is undefined).
    pub fn intersect(self, other: Interval) -> Interval {
        Interval::new(self.lo.max(other.lo), self.hi.min(other.hi))
    }

    /// The smallest `|v|` over the interval (NaN for [`Interval::UNDEFINED`]).
    pub fn mig(self) -> f64 {
        if self.is_undefined() {
            f64::NAN
        } else if self.lo > 0.0 {
            self.lo
        } else if self.hi < 0.0 {
            -self.hi
        } else {
            0.0
        }
    }

    /// The largest `|v|` over the interval (NaN for [`Interval::UNDEFINED`]).
    pub fn mag(self) -> f64 {
        if self.is_undefined() {
            f64::NAN
        } else {
            self.lo.abs().max(self.hi.abs())
        }
    }

    /// The operation `op` (`b` ignored by unary operations), as [`Op::eval`] on intervals.
    pub fn apply(op: Op, a: Interval, b: Interval) -> Interval {
        op.apply(a, b)
    }

    /// `a * a` of one value (tighter than `a * a` of two: never negative).
    pub fn sqr(self) -> Interval {
        let (l, h) = (self.lo * self.lo, self.hi * self.hi);
        if self.lo >= 0.0 {
            Interval::new(down(l, 1).max(0.0), up(h, 1))
        } else if self.hi <= 0.0 {
            Interval::new(down(h, 1).max(0.0), up(l, 1))
        } else {
            Interval::new(0.0, up(l.max(h), 1))
        }
    }

    /// `sqrt(a)`; [`Interval::UNDEFINED`] if `a` reaches below 0.
    pub fn sqrt(self) -> Interval {
        if self.is_undefined() || self.lo < 0.0 {
            return Interval::UNDEFINED;
        }
        Interval::new(down(self.lo.sqrt(), 1).max(0.0), up(self.hi.sqrt(), 1))
    }

    /// The bounds of a function increasing on the interval, from its values at the ends.
    fn increasing(self, f: fn(f64) -> f64, ulps: u32) -> Interval {
        if self.is_undefined() {
            return Interval::UNDEFINED;
        }
        Interval::new(down(f(self.lo), ulps), up(f(self.hi), ulps))
    }

    /// `sin` or `cos` (`f`), whose maxima are at `peak + 2 k pi` and minima half a turn on.
    fn periodic(self, f: fn(f64) -> f64, peak: f64) -> Interval {
        if self.is_undefined() {
            return Interval::UNDEFINED;
        }
        let whole = Interval { lo: -1.0, hi: 1.0 };
        // A margin far above the rounding of `hi - lo` below a whole period.
        if self.mag() > TRIG_MAX || self.hi - self.lo >= 0.999 * TAU {
            return whole;
        }
        let (a, b) = (f(self.lo), f(self.hi));
        let mut lo = down(a.min(b), LIBM_ULPS).max(-1.0);
        let mut hi = up(a.max(b), LIBM_ULPS).min(1.0);
        if may_contain(self.lo, self.hi, peak, TAU) {
            hi = 1.0;
        }
        if may_contain(self.lo, self.hi, peak + PI, TAU) {
            lo = -1.0;
        }
        Interval::new(lo, hi)
    }

    /// `sin(a)`.
    pub fn sin(self) -> Interval {
        self.periodic(f64::sin, FRAC_PI_2)
    }

    /// `cos(a)`.
    pub fn cos(self) -> Interval {
        self.periodic(f64::cos, 0.0)
    }

    /// `tan(a)`; [`Interval::UNDEFINED`] if `a` may contain an odd multiple of pi/2.
    pub fn tan(self) -> Interval {
        if self.is_undefined()
            || self.mag() > TRIG_MAX
            || self.hi - self.lo >= 0.999 * PI
            || may_contain(self.lo, self.hi, FRAC_PI_2, PI)
        {
            return Interval::UNDEFINED;
        }
        self.increasing(f64::tan, LIBM_ULPS)
    }

    /// `asin(a)`; [`Interval::UNDEFINED`] if `a` leaves `[-1, 1]`.
    pub fn asin(self) -> Interval {
        if !(self.lo >= -1.0 && self.hi <= 1.0) {
            return Interval::UNDEFINED;
        }
        self.increasing(f64::asin, LIBM_ULPS)
    }

    /// `acos(a)`; [`Interval::UNDEFINED`] if `a` leaves `[-1, 1]`.
    pub fn acos(self) -> Interval {
        if !(self.lo >= -1.0 && self.hi <= 1.0) {
            return Interval::UNDEFINED;
        }
        // Decreasing.
        Interval::new(
            down(self.hi.acos(), LIBM_ULPS).max(0.0),
            up(self.lo.acos(), LIBM_ULPS),
        )
    }

    /// `atan(a)`.
    pub fn atan(self) -> Interval {
        self.increasing(f64::atan, LIBM_ULPS)
    }

    /// `atan2(self, x)` (`self` is `y`); [`Interval::UNDEFINED`] if the box may contain the
    /// origin or cross the branch cut (`x <= 0` with `y` reaching 0, where `f64` gives `+pi`
    /// or `-pi` by the sign of a zero).
    pub fn atan2(self, x: Interval) -> Interval {
        let y = self;
        if y.is_undefined() || x.is_undefined() {
            return Interval::UNDEFINED;
        }
        // On x > 0, or on a half plane y > 0 or y < 0, atan2 is monotone in each argument
        // with a sign that is constant once the other is fixed at a bound: the extremes are
        // at the corners.
        if !(x.lo > 0.0 || y.lo > 0.0 || y.hi < 0.0) {
            return Interval::UNDEFINED;
        }
        let corners = [
            y.lo.atan2(x.lo),
            y.lo.atan2(x.hi),
            y.hi.atan2(x.lo),
            y.hi.atan2(x.hi),
        ];
        let (lo, hi) = min_max(corners);
        Interval::new(down(lo, LIBM_ULPS), up(hi, LIBM_ULPS))
    }
}

impl std::ops::Neg for Interval {
    type Output = Interval;
    /// Exact: `[-hi, -lo]`.
    fn neg(self) -> Interval {
        Interval::new(-self.hi, -self.lo)
    }
}

impl std::ops::Add for Interval {
    type Output = Interval;
    fn add(self, b: Interval) -> Interval {
        Interval::new(down(self.lo + b.lo, 1), up(self.hi + b.hi, 1))
    }
}

impl std::ops::Sub for Interval {
    type Output = Interval;
    fn sub(self, b: Interval) -> Interval {
        Interval::new(down(self.lo - b.hi, 1), up(self.hi - b.lo, 1))
    }
}

impl std::ops::Mul for Interval {
    type Output = Interval;
    fn mul(self, b: Interval) -> Interval {
        let (a, b) = (self, b);
        let (lo, hi) = min_max([a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi]);
        Interval::new(down(lo, 1), up(hi, 1))
    }
}

impl std::ops::Div for Interval {
    type Output = Interval;
    /// [`Interval::UNDEFINED`] if the divisor may be 0.
    fn div(self, b: Interval) -> Interval {
        let a = self;
        if !(b.lo > 0.0 || b.hi < 0.0) {
            return Interval::UNDEFINED;
        }
        let (lo, hi) = min_max([a.lo / b.lo, a.lo / b.hi, a.hi / b.lo, a.hi / b.hi]);
        Interval::new(down(lo, 1), up(hi, 1))
    }
}

/// One instruction of an [`IntervalProgram`]; operands are slots of earlier instructions.
#[derive(Clone, Copy, Debug)]
enum Instr {
    Const(Interval),
    Var(Var),
    Unary(Op, u32),
    Binary(Op, u32, u32),
    /// `a * a` of one node: [`Interval::sqr`], which knows both factors are the same value.
    Sqr(u32),
}

/// The values of the leaf variables: the parameters as numbers, the pose and the joints as
/// intervals. A slot beyond a slice, and every rate, is [`Interval::UNDEFINED`].
#[derive(Clone, Copy, Debug)]
pub struct Inputs<'a> {
    /// Parameter slots (`Var::Param`).
    pub params: &'a [f64],
    /// Pose slots (`Var::Pose`).
    pub pose: &'a [Interval],
    /// Joint slots (`Var::Joint`).
    pub joints: &'a [Interval],
}

impl Inputs<'_> {
    /// The interval of one leaf variable.
    pub fn get(&self, v: Var) -> Interval {
        let at = |s: &[Interval], i: u16| s.get(usize::from(i)).copied();
        match v {
            Var::Param(i) => self.params.get(usize::from(i)).map(|&p| Interval::point(p)),
            Var::Pose(i) => at(self.pose, i),
            Var::Joint(i) => at(self.joints, i),
            // Implicit unknowns have no interval extension: such models are not certified.
            Var::Rate(_) | Var::Implicit(_) => None,
        }
        .unwrap_or(Interval::UNDEFINED)
    }
}

/// The interval evaluator of some outputs of a graph, compiled once: the nodes they reach, in
/// increasing id order (children first), as instructions on compact slots.
#[derive(Clone, Debug)]
pub struct IntervalProgram {
    instrs: Vec<Instr>,
    /// The slot of each output; `None` for an id that is not in the graph.
    outputs: Vec<Option<u32>>,
}

impl IntervalProgram {
    /// The program of `outputs` (an id that is not in `g` evaluates to
    /// [`Interval::UNDEFINED`]).
    pub fn new(g: &Graph, outputs: &[NodeId]) -> IntervalProgram {
        let seen = g.reachable(outputs);
        let mut slot_of = vec![None; seen.len()];
        let mut instrs = Vec::new();
        let slot = |slot_of: &[Option<u32>], id: NodeId| slot_of.get(id.index()).copied().flatten();
        for (i, _) in seen.iter().enumerate().filter(|&(_, &s)| s) {
            // `seen` is no longer than the graph, so `i` is a node of it.
            let node = g.node(NodeId(i as u32));
            let instr = match node {
                Node::Const(bits) => Some(Instr::Const(Interval::point(f64::from_bits(bits)))),
                Node::Var(v) => Some(Instr::Var(v)),
                Node::Unary(op, a) => slot(&slot_of, a).map(|a| Instr::Unary(op, a)),
                Node::Binary(op, a, b) if a == b && op.is_product() => {
                    slot(&slot_of, a).map(Instr::Sqr)
                }
                Node::Binary(op, a, b) => slot(&slot_of, a)
                    .zip(slot(&slot_of, b))
                    .map(|(a, b)| Instr::Binary(op, a, b)),
            };
            // Children are reachable and older, so they always have a slot.
            if let (Some(instr), Some(s)) = (instr, slot_of.get_mut(i)) {
                *s = Some(instrs.len() as u32);
                instrs.push(instr);
            }
        }
        let outputs = outputs.iter().map(|&o| slot(&slot_of, o)).collect();
        IntervalProgram { instrs, outputs }
    }

    /// Number of outputs.
    pub fn outputs_len(&self) -> usize {
        self.outputs.len()
    }

    /// Number of instructions (the nodes the outputs reach).
    pub fn len(&self) -> usize {
        self.instrs.len()
    }

    /// Whether the program has no instruction.
    pub fn is_empty(&self) -> bool {
        self.instrs.is_empty()
    }

    /// Runs the program with the leaf values of `env`, writing the outputs into `out` (as
    /// many as both have). `scratch` holds the node values; reused, a run does not allocate.
    pub fn run_with(
        &self,
        env: impl Fn(Var) -> Interval,
        scratch: &mut Vec<Interval>,
        out: &mut [Interval],
    ) {
        scratch.clear();
        scratch.reserve(self.instrs.len());
        for instr in &self.instrs {
            let v = |s: u32| {
                scratch
                    .get(s as usize)
                    .copied()
                    .unwrap_or(Interval::UNDEFINED)
            };
            let value = match *instr {
                Instr::Const(c) => c,
                Instr::Var(x) => env(x),
                Instr::Unary(op, a) => Interval::apply(op, v(a), v(a)),
                Instr::Binary(op, a, b) => Interval::apply(op, v(a), v(b)),
                Instr::Sqr(a) => v(a).sqr(),
            };
            scratch.push(value);
        }
        for (o, slot) in out.iter_mut().zip(&self.outputs) {
            *o = slot
                .and_then(|s| scratch.get(s as usize).copied())
                .unwrap_or(Interval::UNDEFINED);
        }
    }

    /// [`IntervalProgram::run_with`] through a trait object, as [`eval_interval`] takes it.
    pub fn run(
        &self,
        env: &dyn Fn(Var) -> Interval,
        scratch: &mut Vec<Interval>,
        out: &mut [Interval],
    ) {
        self.run_with(env, scratch, out);
    }

    /// [`IntervalProgram::run_with`] at parameters, a pose box and joint intervals: for the
    /// outputs that depend on the joints (Jacobians, branch conditions) once these are known.
    pub fn run_inputs(
        &self,
        inputs: &Inputs<'_>,
        scratch: &mut Vec<Interval>,
        out: &mut [Interval],
    ) {
        self.run_with(|v| inputs.get(v), scratch, out);
    }

    /// The outputs' intervals, allocating (for one-off evaluations).
    pub fn eval(&self, env: &dyn Fn(Var) -> Interval) -> Vec<Interval> {
        let mut out = vec![Interval::UNDEFINED; self.outputs.len()];
        self.run_with(env, &mut Vec::new(), &mut out);
        out
    }
}

/// Evaluate the graph on intervals, as [`crate::graph::eval::eval`] does on numbers: `env`
/// gives each variable's interval; an output id that is not in the graph is
/// [`Interval::UNDEFINED`]. For repeated evaluations compile an [`IntervalProgram`] once.
pub fn eval_interval(
    g: &Graph,
    outputs: &[NodeId],
    env: &dyn Fn(Var) -> Interval,
) -> Vec<Interval> {
    IntervalProgram::new(g, outputs).eval(env)
}

impl Arithmetic for Interval {
    fn negate(self) -> Self {
        -self
    }
    fn plus(self, b: Self) -> Self {
        self + b
    }
    fn minus(self, b: Self) -> Self {
        self - b
    }
    fn times(self, b: Self) -> Self {
        self * b
    }
    fn over(self, b: Self) -> Self {
        self / b
    }
    fn square_root(self) -> Self {
        self.sqrt()
    }
    fn sine(self) -> Self {
        self.sin()
    }
    fn cosine(self) -> Self {
        self.cos()
    }
    fn tangent(self) -> Self {
        self.tan()
    }
    fn arcsine(self) -> Self {
        self.asin()
    }
    fn arccosine(self) -> Self {
        self.acos()
    }
    fn arctangent(self) -> Self {
        self.atan()
    }
    fn arctangent2(self, b: Self) -> Self {
        self.atan2(b)
    }
}

#[cfg(test)]
mod tests;
