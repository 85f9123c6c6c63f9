//! The operation table: every scalar operation of the model language, declared once with its
//! name, arity, `f64` evaluation and constant folding.
//!
//! Both expression representations use it: the IR ([`crate::ir::Expr`], folded while lowering
//! by [`crate::fold`]) and the code generator's hash-consed graph (`pkm_codegen::graph::expr`). The
//! code generator keeps the per-operation rules that need its own types (derivative, emitted
//! tokens, cost) in one file indexed by [`Op`] (`pkm_codegen::graph::op_rules`).
//!
//! To add an operation: add the variant here and fill in every `match` of this file, add the
//! IR variant and its lines in `Expr::operation` / `Expr::apply` (`ir.rs`, which depends on this
//! table, not the reverse), then the codegen rules; the compiler points at each `match` that
//! misses it (see `docs/architecture.md`).

use std::f64::consts::FRAC_PI_2;

/// A scalar operation (leaves, i.e. constants and variables, are not operations).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Op {
    /// `-a`.
    Neg,
    /// `a + b`.
    Add,
    /// `a - b`.
    Sub,
    /// `a * b`.
    Mul,
    /// `a / b`.
    Div,
    /// `sqrt(a)`.
    Sqrt,
    /// `sin(a)`.
    Sin,
    /// `cos(a)`.
    Cos,
    /// `tan(a)`.
    Tan,
    /// `asin(a)`.
    Asin,
    /// `acos(a)`.
    Acos,
    /// `atan(a)`.
    Atan,
    /// `atan2(y, x)`.
    Atan2,
}

impl Op {
    /// Every operation, in declaration order.
    pub const ALL: [Op; 13] = [
        Op::Neg,
        Op::Add,
        Op::Sub,
        Op::Mul,
        Op::Div,
        Op::Sqrt,
        Op::Sin,
        Op::Cos,
        Op::Tan,
        Op::Asin,
        Op::Acos,
        Op::Atan,
        Op::Atan2,
    ];

    /// The name: the model language's function name for calls, a word for operators.
    pub fn name(self) -> &'static str {
        match self {
            Op::Neg => "neg",
            Op::Add => "add",
            Op::Sub => "sub",
            Op::Mul => "mul",
            Op::Div => "div",
            Op::Sqrt => "sqrt",
            Op::Sin => "sin",
            Op::Cos => "cos",
            Op::Tan => "tan",
            Op::Asin => "asin",
            Op::Acos => "acos",
            Op::Atan => "atan",
            Op::Atan2 => "atan2",
        }
    }

    /// Number of operands (1 or 2).
    pub fn arity(self) -> usize {
        match self {
            Op::Add | Op::Sub | Op::Mul | Op::Div | Op::Atan2 => 2,
            Op::Neg | Op::Sqrt | Op::Sin | Op::Cos | Op::Tan | Op::Asin | Op::Acos | Op::Atan => 1,
        }
    }

    /// Whether `op(a, b) = op(b, a)`: the graph stores such operands in a canonical order.
    pub fn is_commutative(self) -> bool {
        matches!(self, Op::Add | Op::Mul)
    }

    /// Whether it is a function call (`sqrt`, trigonometry) rather than an arithmetic operator.
    pub fn is_call(self) -> bool {
        !matches!(self, Op::Neg | Op::Add | Op::Sub | Op::Mul | Op::Div)
    }

    /// Plain IEEE `f64` evaluation (`b` is ignored by unary operations): domain errors give NaN
    /// or infinities, never a panic.
    pub fn eval(self, a: f64, b: f64) -> f64 {
        match self {
            Op::Neg => -a,
            Op::Add => a + b,
            Op::Sub => a - b,
            Op::Mul => a * b,
            Op::Div => a / b,
            Op::Sqrt => a.sqrt(),
            Op::Sin => a.sin(),
            Op::Cos => a.cos(),
            Op::Tan => a.tan(),
            Op::Asin => a.asin(),
            Op::Acos => a.acos(),
            Op::Atan => a.atan(),
            Op::Atan2 => a.atan2(b),
        }
    }

    /// The operation on another number type ([`Arithmetic`]: the code generator's intervals),
    /// dispatched here so that the table stays the one place naming every operation.
    pub fn apply<T: Arithmetic>(self, a: T, b: T) -> T {
        match self {
            Op::Neg => a.negate(),
            Op::Add => a.plus(b),
            Op::Sub => a.minus(b),
            Op::Mul => a.times(b),
            Op::Div => a.over(b),
            Op::Sqrt => a.square_root(),
            Op::Sin => a.sine(),
            Op::Cos => a.cosine(),
            Op::Tan => a.tangent(),
            Op::Asin => a.arcsine(),
            Op::Acos => a.arccosine(),
            Op::Atan => a.arctangent(),
            Op::Atan2 => a.arctangent2(b),
        }
    }

    /// Whether it is the product `a * b` (a product of a value with itself is a square).
    pub fn is_product(self) -> bool {
        self == Op::Mul
    }

    /// The constant result of the operation on constant operands, if it should fold: finite,
    /// and exact at multiples of pi/2 for sine, cosine and tangent (whose pole is not folded).
    pub fn fold(self, a: f64, b: f64) -> Option<f64> {
        let exact = match (self, quarter_turns(a)) {
            (Op::Sin, Some(q)) => Some([0.0, 1.0, 0.0, -1.0][usize::from(q)]),
            (Op::Cos, Some(q)) => Some([1.0, 0.0, -1.0, 0.0][usize::from(q)]),
            (Op::Tan, Some(q)) if q % 2 == 0 => Some(0.0),
            // The pole: the f64 result would be a huge finite number, not a value.
            (Op::Tan, Some(_)) => return None,
            _ => None,
        };
        let v = exact.unwrap_or_else(|| self.eval(a, b));
        v.is_finite().then_some(if v == 0.0 { 0.0 } else { v })
    }
}

/// One expression representation built through the operation table: the IR's trees
/// ([`crate::fold`]) and the code generator's hash-consed graph (`pkm_codegen::graph`).
///
/// A representation says how to read a term and how to store one as it is ([`Terms::make`]);
/// the provided constructors ([`Terms::apply`], [`Terms::add`], ...) fold constants by
/// [`Op::fold`] and apply the local identities below, so both forms simplify alike.
pub trait Terms: Sized {
    /// A reference to a term (an `Rc` tree, a node id).
    type Id: Clone;
    /// Whether `c * (d * x)` becomes `(c d) * x` and `c * (-x)` becomes `(-c) * x`: the
    /// graph's canonical products; the IR keeps products as the model wrote them.
    const MERGES_CONSTANT_FACTORS: bool;

    /// The value of a constant term.
    fn value(&self, id: &Self::Id) -> Option<f64>;
    /// The operation at the root of a term and its operands (the second one a copy of the
    /// first for unary operations); `None` for leaves.
    fn operation(&self, id: &Self::Id) -> Option<(Op, [Self::Id; 2])>;
    /// Whether two terms are structurally equal.
    fn same(&self, a: &Self::Id, b: &Self::Id) -> bool;
    /// The constant `v` (finite).
    fn number(&mut self, v: f64) -> Self::Id;
    /// `op(a, b)` stored as it is (`b` ignored by unary operations): no folding, no identity.
    fn make(&mut self, op: Op, a: Self::Id, b: Self::Id) -> Self::Id;

    /// `op(a, b)`, folded and simplified (`b` ignored by unary operations).
    fn apply(&mut self, op: Op, a: Self::Id, b: Self::Id) -> Self::Id {
        simplified(self, op, a, b)
    }
    /// `-a`.
    fn neg(&mut self, a: Self::Id) -> Self::Id {
        self.apply(Op::Neg, a.clone(), a)
    }
    /// `a + b`.
    fn add(&mut self, a: Self::Id, b: Self::Id) -> Self::Id {
        self.apply(Op::Add, a, b)
    }
    /// `a - b`.
    fn sub(&mut self, a: Self::Id, b: Self::Id) -> Self::Id {
        self.apply(Op::Sub, a, b)
    }
    /// `a * b`.
    fn mul(&mut self, a: Self::Id, b: Self::Id) -> Self::Id {
        self.apply(Op::Mul, a, b)
    }
    /// `a / b`. Never folds `x / x`: `x` may be zero or infinite at run time.
    fn div(&mut self, a: Self::Id, b: Self::Id) -> Self::Id {
        self.apply(Op::Div, a, b)
    }
    /// `sqrt(a)`.
    fn sqrt(&mut self, a: Self::Id) -> Self::Id {
        self.apply(Op::Sqrt, a.clone(), a)
    }
    /// `sin(a)`, exact at multiples of pi/2.
    fn sin(&mut self, a: Self::Id) -> Self::Id {
        self.apply(Op::Sin, a.clone(), a)
    }
    /// `cos(a)`, exact at multiples of pi/2.
    fn cos(&mut self, a: Self::Id) -> Self::Id {
        self.apply(Op::Cos, a.clone(), a)
    }
    /// `tan(a)`: exactly 0 at multiples of pi, not folded at odd multiples of pi/2.
    fn tan(&mut self, a: Self::Id) -> Self::Id {
        self.apply(Op::Tan, a.clone(), a)
    }
    /// `asin(a)`.
    fn asin(&mut self, a: Self::Id) -> Self::Id {
        self.apply(Op::Asin, a.clone(), a)
    }
    /// `acos(a)`.
    fn acos(&mut self, a: Self::Id) -> Self::Id {
        self.apply(Op::Acos, a.clone(), a)
    }
    /// `atan2(y, x)`, the four-quadrant arc tangent of `y / x`.
    fn atan2(&mut self, y: Self::Id, x: Self::Id) -> Self::Id {
        self.apply(Op::Atan2, y, x)
    }
}

/// `op(a, b)` with constants folded and the local identities applied: `x + 0 = x`,
/// `x + (-y) = x - y`, `x - x = 0`, `0 * x = 0`, `1 * x = x`, `(-x)(-y) = x y`, `x / 1 = x`,
/// `--x = x`, ... Operand order is kept (the representation's `make` may reorder).
fn simplified<T: Terms>(t: &mut T, op: Op, a: T::Id, b: T::Id) -> T::Id {
    let is = |t: &T, id: &T::Id, c: f64| t.value(id) == Some(c);
    let y = if op.arity() == 2 {
        t.value(&b)
    } else {
        Some(0.0)
    };
    if let (Some(x), Some(y)) = (t.value(&a), y)
        && let Some(v) = op.fold(x, y)
    {
        return t.number(v);
    }
    match op {
        Op::Neg => negated(t, &a).unwrap_or_else(|| t.make(op, a.clone(), a)),
        Op::Add if is(t, &a, 0.0) => b,
        Op::Add if is(t, &b, 0.0) => a,
        Op::Add => match (negated(t, &a), negated(t, &b)) {
            (_, Some(y)) => t.sub(a, y),
            (Some(x), None) => t.sub(b, x),
            (None, None) => t.make(op, a, b),
        },
        Op::Sub if is(t, &b, 0.0) => a,
        Op::Sub if is(t, &a, 0.0) => t.neg(b),
        Op::Sub if t.same(&a, &b) => t.number(0.0),
        Op::Sub => match negated(t, &b) {
            Some(y) => t.add(a, y),
            None => t.make(op, a, b),
        },
        Op::Mul => product(t, a, b),
        Op::Div if is(t, &b, 1.0) => a,
        Op::Div if is(t, &b, -1.0) => t.neg(a),
        Op::Div if is(t, &a, 0.0) && !is(t, &b, 0.0) => t.number(0.0),
        _ => t.make(op, a, b),
    }
}

/// `x` if `id` is `-x`.
fn negated<T: Terms>(t: &T, id: &T::Id) -> Option<T::Id> {
    match t.operation(id) {
        Some((Op::Neg, [x, _])) => Some(x),
        _ => None,
    }
}

/// `a * b` once constants are folded: a factor 0, 1 or -1, the graph's constant merging, then
/// the signs of negated factors.
fn product<T: Terms>(t: &mut T, a: T::Id, b: T::Id) -> T::Id {
    for (k, other) in [(&a, &b), (&b, &a)] {
        match t.value(k) {
            Some(0.0) => return t.number(0.0),
            Some(1.0) => return other.clone(),
            Some(-1.0) => return t.neg(other.clone()),
            _ => {}
        }
    }
    let constant = [(&a, &b), (&b, &a)]
        .into_iter()
        .find_map(|(k, other)| Some((t.value(k)?, other.clone())));
    if T::MERGES_CONSTANT_FACTORS
        && let Some((c, other)) = constant
    {
        match t.operation(&other) {
            // c * (d * x) = (c * d) * x, when c * d is finite.
            Some((Op::Mul, [d, x])) => {
                if let Some(cd) = t.value(&d).map(|d| c * d).filter(|cd| cd.is_finite()) {
                    let cd = t.number(cd);
                    return t.mul(cd, x);
                }
            }
            // c * (-x) = (-c) * x: the sign goes into the constant for free.
            Some((Op::Neg, [x, _])) => {
                let nc = t.number(-c);
                return t.mul(nc, x);
            }
            _ => {}
        }
    }
    match (negated(t, &a), negated(t, &b)) {
        (Some(x), Some(y)) => t.mul(x, y),
        (Some(x), None) => {
            let m = t.mul(x, b);
            t.neg(m)
        }
        (None, Some(y)) => {
            let m = t.mul(a, y);
            t.neg(m)
        }
        (None, None) => t.make(Op::Mul, a, b),
    }
}

/// Angles within this distance (in units of pi/2) of a quarter turn fold exactly.
const QUARTER_TURN_TOL: f64 = 1e-12;

/// Beyond this many quarter turns the rounding of `c / (pi/2)` (about `|c| * 1e-16`) is no
/// longer far below the tolerance above, so a value that merely rounds to a multiple would fold
/// to an exact 0 or 1 while its sine is not; fold those with the library functions instead.
const QUARTER_TURN_MAX: f64 = 1024.0;

/// The number of quarter turns (mod 4) if `c` is (almost) a multiple of pi/2.
pub fn quarter_turns(c: f64) -> Option<u8> {
    let k = c / FRAC_PI_2;
    let r = k.round();
    if r.abs() <= QUARTER_TURN_MAX && (k - r).abs() <= QUARTER_TURN_TOL {
        // r is an integer of magnitude <= 1024, so the cast is exact.
        Some(r.rem_euclid(4.0) as u8)
    } else {
        None
    }
}

/// A number type the operations of [`Op`] apply to ([`Op::apply`]), for evaluators other than
/// `f64`'s [`Op::eval`]: the code generator's outward-rounded intervals.
pub trait Arithmetic: Copy {
    /// `-a`.
    fn negate(self) -> Self;
    /// `a + b`.
    fn plus(self, b: Self) -> Self;
    /// `a - b`.
    fn minus(self, b: Self) -> Self;
    /// `a * b`.
    fn times(self, b: Self) -> Self;
    /// `a / b`.
    fn over(self, b: Self) -> Self;
    /// `sqrt(a)`.
    fn square_root(self) -> Self;
    /// `sin(a)`.
    fn sine(self) -> Self;
    /// `cos(a)`.
    fn cosine(self) -> Self;
    /// `tan(a)`.
    fn tangent(self) -> Self;
    /// `asin(a)`.
    fn arcsine(self) -> Self;
    /// `acos(a)`.
    fn arccosine(self) -> Self;
    /// `atan(a)`.
    fn arctangent(self) -> Self;
    /// `atan2(a, b)`: `a` the ordinate.
    fn arctangent2(self, b: Self) -> Self;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quarter_turns_detects_multiples() {
        use std::f64::consts::PI;
        assert_eq!(quarter_turns(0.0), Some(0));
        assert_eq!(quarter_turns(PI), Some(2));
        assert_eq!(quarter_turns(-PI / 2.0), Some(3));
        assert_eq!(quarter_turns(3.0 * PI / 2.0), Some(3));
        assert_eq!(quarter_turns(1.0), None);
        assert_eq!(quarter_turns(1e20), None);
        // Past the cap the library value is used.
        assert_eq!(quarter_turns(4096.0 * FRAC_PI_2), None);
    }

    #[test]
    fn folding_is_exact_finite_and_skips_poles() {
        use std::f64::consts::PI;
        assert_eq!(Op::Sin.fold(PI, 0.0), Some(0.0));
        assert_eq!(Op::Cos.fold(PI, 0.0), Some(-1.0));
        assert_eq!(Op::Tan.fold(PI, 0.0), Some(0.0));
        assert_eq!(Op::Tan.fold(PI / 2.0, 0.0), None);
        assert_eq!(Op::Div.fold(1.0, 0.0), None);
        assert_eq!(Op::Sqrt.fold(-1.0, 0.0), None);
        assert_eq!(
            Op::Neg.fold(0.0, 0.0).map(f64::to_bits),
            Some(0.0f64.to_bits())
        );
        assert_eq!(Op::Atan2.fold(1.0, 1.0), Some(PI / 4.0));
    }
}
