//! Smart constructors for IR expressions: local identities and exact constant folding, applied
//! while lowering so that structural constants (placement angles, axis directions) vanish and
//! rotations that cancel (a pivot turning by -theta on a bar turning by theta) leave no terms.

use crate::ir::{E, Expr};
use std::f64::consts::FRAC_PI_2;
use std::rc::Rc;

/// A constant expression.
pub fn num(v: f64) -> E {
    Rc::new(Expr::Num(if v == 0.0 { 0.0 } else { v }))
}

/// The value of a constant expression.
pub fn as_num(e: &E) -> Option<f64> {
    match **e {
        Expr::Num(v) => Some(v),
        _ => None,
    }
}

fn is(e: &E, v: f64) -> bool {
    as_num(e) == Some(v)
}

fn same(a: &E, b: &E) -> bool {
    Rc::ptr_eq(a, b) || a == b
}

fn finite_or(v: f64, otherwise: impl FnOnce() -> E) -> E {
    if v.is_finite() { num(v) } else { otherwise() }
}

/// `-a`
pub fn neg(a: &E) -> E {
    match &**a {
        Expr::Num(v) => num(-v),
        Expr::Neg(inner) => inner.clone(),
        _ => Rc::new(Expr::Neg(a.clone())),
    }
}

/// `a + b`
pub fn add(a: &E, b: &E) -> E {
    if let (Some(x), Some(y)) = (as_num(a), as_num(b)) {
        return finite_or(x + y, || Rc::new(Expr::Add(a.clone(), b.clone())));
    }
    if is(a, 0.0) {
        return b.clone();
    }
    if is(b, 0.0) {
        return a.clone();
    }
    if let Expr::Neg(c) = &**b {
        return sub(a, c);
    }
    if let Expr::Neg(c) = &**a {
        return sub(b, c);
    }
    Rc::new(Expr::Add(a.clone(), b.clone()))
}

/// `a - b`
pub fn sub(a: &E, b: &E) -> E {
    if let (Some(x), Some(y)) = (as_num(a), as_num(b)) {
        return finite_or(x - y, || Rc::new(Expr::Sub(a.clone(), b.clone())));
    }
    if is(b, 0.0) {
        return a.clone();
    }
    if is(a, 0.0) {
        return neg(b);
    }
    if same(a, b) {
        return num(0.0);
    }
    if let Expr::Neg(c) = &**b {
        return add(a, c);
    }
    Rc::new(Expr::Sub(a.clone(), b.clone()))
}

/// `a * b`
pub fn mul(a: &E, b: &E) -> E {
    if let (Some(x), Some(y)) = (as_num(a), as_num(b)) {
        return finite_or(x * y, || Rc::new(Expr::Mul(a.clone(), b.clone())));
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
pub fn div(a: &E, b: &E) -> E {
    if let (Some(x), Some(y)) = (as_num(a), as_num(b))
        && y != 0.0
    {
        return finite_or(x / y, || Rc::new(Expr::Div(a.clone(), b.clone())));
    }
    if is(b, 1.0) {
        return a.clone();
    }
    if is(b, -1.0) {
        return neg(a);
    }
    if is(a, 0.0) && as_num(b).is_none_or(|y| y != 0.0) {
        return num(0.0);
    }
    Rc::new(Expr::Div(a.clone(), b.clone()))
}

/// Quarter turns in `v`, if `v` is (within 1e-12) an integer multiple of pi/2.
fn quarter_turns(v: f64) -> Option<i64> {
    let k = v / FRAC_PI_2;
    let r = k.round();
    ((k - r).abs() < 1e-12 && r.abs() < 1e15).then_some(r as i64)
}

/// `sin(a)`, exact at multiples of pi/2.
pub fn sin(a: &E) -> E {
    match as_num(a) {
        Some(v) => num(match quarter_turns(v).map(|k| k.rem_euclid(4)) {
            Some(0) | Some(2) => 0.0,
            Some(1) => 1.0,
            Some(3) => -1.0,
            _ => v.sin(),
        }),
        None => Rc::new(Expr::Sin(a.clone())),
    }
}

/// `cos(a)`, exact at multiples of pi/2.
pub fn cos(a: &E) -> E {
    match as_num(a) {
        Some(v) => num(match quarter_turns(v).map(|k| k.rem_euclid(4)) {
            Some(0) => 1.0,
            Some(2) => -1.0,
            Some(1) | Some(3) => 0.0,
            _ => v.cos(),
        }),
        None => Rc::new(Expr::Cos(a.clone())),
    }
}

/// Apply a one-argument function, folding constants when the result is finite.
pub fn call1(f: fn(E) -> Expr, eval: fn(f64) -> f64, a: &E) -> E {
    match as_num(a) {
        Some(v) => finite_or(eval(v), || Rc::new(f(a.clone()))),
        None => Rc::new(f(a.clone())),
    }
}

/// `atan2(y, x)`
pub fn atan2(y: &E, x: &E) -> E {
    match (as_num(y), as_num(x)) {
        (Some(a), Some(b)) => num(a.atan2(b)),
        _ => Rc::new(Expr::Atan2(y.clone(), x.clone())),
    }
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
    fn cancelling_angles_vanish() {
        let t = Rc::new(Expr::Pose(3));
        assert_eq!(as_num(&add(&t, &neg(&t))), Some(0.0));
        assert_eq!(as_num(&mul(&t, &num(0.0))), Some(0.0));
    }
}
