//! Smart constructors for IR expressions: local identities and exact constant folding, applied
//! while lowering so that structural constants (placement angles, axis directions) vanish and
//! rotations that cancel (a pivot turning by -theta on a bar turning by theta) leave no terms.
//!
//! Constant operands are folded and the identities (`x + 0`, `x * 1`, ..) applied by the one
//! operation table ([`crate::op::Terms`]), the same rules the code generator's graph applies
//! (which also merges constant factors; the IR keeps products as written).

use crate::ir::{Expr, ExprRef};
use crate::op::{Op, Terms};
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

/// The IR's trees as a [`Terms`] representation: terms are `Rc` trees, kept as written.
struct Trees;

impl Terms for Trees {
    type Id = ExprRef;
    const MERGES_CONSTANT_FACTORS: bool = false;

    fn value(&self, id: &ExprRef) -> Option<f64> {
        as_num(id)
    }

    fn operation(&self, id: &ExprRef) -> Option<(Op, [ExprRef; 2])> {
        let (op, [a, b]) = id.operation()?;
        let a = a?.clone();
        Some((op, [a.clone(), b.cloned().unwrap_or(a)]))
    }

    fn same(&self, a: &ExprRef, b: &ExprRef) -> bool {
        Rc::ptr_eq(a, b) || a.same_as(b)
    }

    fn number(&mut self, v: f64) -> ExprRef {
        num(v)
    }

    fn make(&mut self, op: Op, a: ExprRef, b: ExprRef) -> ExprRef {
        Rc::new(Expr::apply(op, a, b))
    }
}

/// The folding constructors, one per operation, on borrowed operands.
macro_rules! constructors {
    ($($(#[$doc:meta])* $name:ident($($arg:ident),+);)*) => {$(
        $(#[$doc])*
        pub fn $name($($arg: &ExprRef),+) -> ExprRef {
            Trees.$name($($arg.clone()),+)
        }
    )*};
}

constructors! {
    /// `-a`
    neg(a);
    /// `a + b`
    add(a, b);
    /// `a - b`
    sub(a, b);
    /// `a * b`
    mul(a, b);
    /// `a / b`
    div(a, b);
    /// `sqrt(a)`
    sqrt(a);
    /// `sin(a)`, exact at multiples of pi/2.
    sin(a);
    /// `cos(a)`, exact at multiples of pi/2.
    cos(a);
    /// `tan(a)`, exact at multiples of pi, not folded at its poles.
    tan(a);
    /// `asin(a)`
    asin(a);
    /// `acos(a)`
    acos(a);
    /// `atan2(y, x)`
    atan2(y, x);
}

/// `op(a, b)` (`b` ignored by unary operations), folded and simplified.
pub fn apply(op: Op, a: &ExprRef, b: &ExprRef) -> ExprRef {
    Trees.apply(op, a.clone(), b.clone())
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
        let leaf: ExprRef = Rc::new(Expr::Pose(0));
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
