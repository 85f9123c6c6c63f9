//! Smart constructors for IR expressions: local identities and exact constant folding, applied
//! while lowering so that structural constants (placement angles, axis directions) vanish and
//! rotations that cancel (a pivot turning by -theta on a bar turning by theta) leave no terms.
//!
//! Constant operands are folded by the one operation table ([`crate::op`]), the same rule the
//! code generator's graph applies; the identities (`x + 0`, `x * 1`, ..) are the IR's own.

use crate::ir::{Expr, ExprRef};
use crate::op::Op;
use std::rc::Rc;

/// A constant expression.
pub fn num(v: f64) -> ExprRef {
    Rc::new(Expr::Num(if v == 0.0 { 0.0 } else { v }))
}

/// The value of a constant expression.
pub fn as_num(e: &ExprRef) -> Option<f64> {
    match **e {
        Expr::Num(v) => Some(v),
        _ => None,
    }
}

fn is(e: &ExprRef, v: f64) -> bool {
    as_num(e) == Some(v)
}

fn same(a: &ExprRef, b: &ExprRef) -> bool {
    Rc::ptr_eq(a, b) || a.same_as(b)
}

fn finite_or(v: f64, otherwise: impl FnOnce() -> ExprRef) -> ExprRef {
    if v.is_finite() { num(v) } else { otherwise() }
}

/// `-a`
pub fn neg(a: &ExprRef) -> ExprRef {
    if let Some(c) = constant(Op::Neg, a, a) {
        return c;
    }
    match &**a {
        Expr::Neg(inner) => inner.clone(),
        _ => Rc::new(Expr::Neg(a.clone())),
    }
}

/// `a + b`
pub fn add(a: &ExprRef, b: &ExprRef) -> ExprRef {
    if let Some(c) = constant(Op::Add, a, b) {
        return c;
    }
    match (&**a, &**b) {
        _ if is(a, 0.0) => b.clone(),
        _ if is(b, 0.0) => a.clone(),
        (_, Expr::Neg(c)) => sub(a, c),
        (Expr::Neg(c), _) => sub(b, c),
        _ => Rc::new(Expr::Add(a.clone(), b.clone())),
    }
}

/// `a - b`
pub fn sub(a: &ExprRef, b: &ExprRef) -> ExprRef {
    if let Some(c) = constant(Op::Sub, a, b) {
        return c;
    }
    match &**b {
        _ if is(b, 0.0) => a.clone(),
        _ if is(a, 0.0) => neg(b),
        _ if same(a, b) => num(0.0),
        Expr::Neg(c) => add(a, c),
        _ => Rc::new(Expr::Sub(a.clone(), b.clone())),
    }
}

/// `a * b`
pub fn mul(a: &ExprRef, b: &ExprRef) -> ExprRef {
    if let Some(c) = constant(Op::Mul, a, b) {
        return c;
    }
    for (k, other) in [(a, b), (b, a)] {
        if is(k, 0.0) {
            return num(0.0);
        }
        if is(k, 1.0) {
            return other.clone();
        }
        if is(k, -1.0) {
            return neg(other);
        }
    }
    match (&**a, &**b) {
        (Expr::Neg(x), Expr::Neg(y)) => mul(x, y),
        (Expr::Neg(x), _) => neg(&mul(x, b)),
        (_, Expr::Neg(y)) => neg(&mul(a, y)),
        _ => Rc::new(Expr::Mul(a.clone(), b.clone())),
    }
}

/// `a / b`
pub fn div(a: &ExprRef, b: &ExprRef) -> ExprRef {
    // A zero divisor is left to the identities below (`0 / 0` stays a division).
    if as_num(b).is_some_and(|y| y != 0.0)
        && let Some(c) = constant(Op::Div, a, b)
    {
        return c;
    }
    match as_num(b) {
        Some(1.0) => a.clone(),
        Some(-1.0) => neg(a),
        divisor if is(a, 0.0) && divisor.is_none_or(|y| y != 0.0) => num(0.0),
        _ => Rc::new(Expr::Div(a.clone(), b.clone())),
    }
}

/// `op` applied to constant operands, folded by the operation table ([`Op::fold`]); the
/// unfolded node when the result would not be finite (or is a tangent pole).
fn constant(op: Op, a: &ExprRef, b: &ExprRef) -> Option<ExprRef> {
    let x = as_num(a)?;
    let y = if op.arity() == 2 { as_num(b)? } else { 0.0 };
    Some(match op.fold(x, y) {
        Some(v) => num(v),
        None => Rc::new(Expr::apply(op, a.clone(), b.clone())),
    })
}

/// A unary operation, folding constants through the operation table.
fn unary(op: Op, a: &ExprRef) -> ExprRef {
    constant(op, a, a).unwrap_or_else(|| Rc::new(Expr::apply(op, a.clone(), a.clone())))
}

/// `sin(a)`, exact at multiples of pi/2.
pub fn sin(a: &ExprRef) -> ExprRef {
    unary(Op::Sin, a)
}

/// `cos(a)`, exact at multiples of pi/2.
pub fn cos(a: &ExprRef) -> ExprRef {
    unary(Op::Cos, a)
}

/// Apply a one-argument function (`f` builds its IR node), folding constants when the result
/// is finite. The folding rule is the operation table's, looked up from the node `f` builds;
/// `eval` is used only for a constructor that is not a unary operation.
pub fn call1(f: fn(ExprRef) -> Expr, eval: fn(f64) -> f64, a: &ExprRef) -> ExprRef {
    match f(a.clone()).operation() {
        Some((op, _)) if op.arity() == 1 => unary(op, a),
        _ => match as_num(a) {
            Some(v) => finite_or(eval(v), || Rc::new(f(a.clone()))),
            None => Rc::new(f(a.clone())),
        },
    }
}

/// `atan2(y, x)`
pub fn atan2(y: &ExprRef, x: &ExprRef) -> ExprRef {
    constant(Op::Atan2, y, x).unwrap_or_else(|| Rc::new(Expr::Atan2(y.clone(), x.clone())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_quarter_turns() {
        let pi = num(std::f64::consts::PI);
        assert_eq!(as_num(&sin(&pi)), Some(0.0));
        assert_eq!(as_num(&cos(&pi)), Some(-1.0));
        assert_eq!(as_num(&cos(&num(1.5 * std::f64::consts::PI))), Some(0.0));
    }

    #[test]
    fn every_op_round_trips_through_the_ir() {
        let leaf = Rc::new(Expr::Pose(0));
        for op in Op::ALL {
            let e = Expr::apply(op, leaf.clone(), leaf.clone());
            let (back, args) = e.operation().expect("an operation");
            assert_eq!(back, op);
            assert_eq!(args.iter().flatten().count(), op.arity(), "{}", op.name());
        }
    }

    #[test]
    fn cancelling_angles_vanish() {
        let t = Rc::new(Expr::Pose(3));
        assert_eq!(as_num(&add(&t, &neg(&t))), Some(0.0));
        assert_eq!(as_num(&mul(&t, &num(0.0))), Some(0.0));
    }
}
