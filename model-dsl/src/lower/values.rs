//! What a model expression evaluates to while lowering (scalars, vectors, rotations, frames,
//! arrays), and the vector and rotation algebra over IR expressions.

use crate::fold;
use crate::ir::ExprRef;
use crate::units::Dim;

/// A rotation as a product of elementary rotations, kept factored so that rotations about the
/// same axis merge (and cancel) before anything is expanded.
#[derive(Clone, Debug)]
pub(super) struct Rotation(pub(super) Vec<([f64; 3], ExprRef)>);

#[derive(Clone, Debug)]
pub(super) enum Value {
    Scalar(ExprRef, Dim),
    Vector([ExprRef; 3], Dim),
    Rotation(Rotation),
    Frame {
        origin: [ExprRef; 3],
        rot: Rotation,
        angle: Option<ExprRef>,
    },
    Array(Vec<Value>),
    Error,
}

impl Value {
    pub(super) fn type_name(&self) -> String {
        match self {
            Value::Scalar(_, d) => format!("a scalar ({d})"),
            Value::Vector(_, d) => format!("a vector ({d})"),
            Value::Rotation(_) => "a rotation".into(),
            Value::Frame { .. } => "a body frame".into(),
            Value::Array(v) => format!("an array of {}", v.len()),
            Value::Error => "an error".into(),
        }
    }
}

pub(super) fn unit_axis(v: &[ExprRef; 3]) -> Option<[f64; 3]> {
    let a = [
        fold::as_num(&v[0])?,
        fold::as_num(&v[1])?,
        fold::as_num(&v[2])?,
    ];
    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    ((n - 1.0).abs() < 1e-9).then_some(a)
}

pub(super) fn dot(a: &[ExprRef; 3], b: &[ExprRef; 3]) -> ExprRef {
    let xy = fold::add(&fold::mul(&a[0], &b[0]), &fold::mul(&a[1], &b[1]));
    fold::add(&xy, &fold::mul(&a[2], &b[2]))
}

pub(super) fn cross(a: &[ExprRef; 3], b: &[ExprRef; 3]) -> [ExprRef; 3] {
    let c = |i: usize, j: usize| fold::sub(&fold::mul(&a[i], &b[j]), &fold::mul(&a[j], &b[i]));
    [c(1, 2), c(2, 0), c(0, 1)]
}

pub(super) fn power(x: &ExprRef, n: i32) -> ExprRef {
    if n == 0 {
        return fold::num(1.0);
    }
    let mut acc = x.clone();
    for _ in 1..n.unsigned_abs() {
        acc = fold::mul(&acc, x);
    }
    if n < 0 {
        fold::div(&fold::num(1.0), &acc)
    } else {
        acc
    }
}

impl Rotation {
    /// Merge neighbouring factors about the same axis and drop zero angles.
    pub(super) fn simplified(self) -> Rotation {
        let mut out: Vec<([f64; 3], ExprRef)> = Vec::new();
        for (axis, angle) in self.0 {
            if let Some((last_axis, last_angle)) = out.last_mut()
                && *last_axis == axis
            {
                {
                    *last_angle = fold::add(last_angle, &angle);
                    if fold::as_num(last_angle) == Some(0.0) {
                        out.pop();
                    }
                    continue;
                }
            }
            if fold::as_num(&angle) != Some(0.0) {
                out.push((axis, angle));
            }
        }
        Rotation(out)
    }

    pub(super) fn compose(&self, other: &Rotation) -> Rotation {
        let mut v = self.0.clone();
        v.extend(other.0.iter().cloned());
        Rotation(v).simplified()
    }

    /// R v, applying the innermost (rightmost) factor first (Rodrigues' formula per factor).
    pub(super) fn apply(&self, v: &[ExprRef; 3]) -> [ExprRef; 3] {
        let mut out = v.clone();
        for (axis, angle) in self.0.iter().rev() {
            let c = fold::cos(angle);
            let s = fold::sin(angle);
            let u = axis.map(fold::num);
            let uxv = cross(&u, &out);
            let udv = dot(&u, &out);
            let one_minus_c = fold::sub(&fold::num(1.0), &c);
            let k = fold::mul(&udv, &one_minus_c);
            out = [0, 1, 2].map(|i| {
                fold::add(
                    &fold::add(&fold::mul(&out[i], &c), &fold::mul(&uxv[i], &s)),
                    &fold::mul(&u[i], &k),
                )
            });
        }
        out
    }
}

/// Whether `e` mentions a pose variable, a joint or a parameter.
pub(super) fn mentions_a_variable(e: &crate::ir::Expr) -> bool {
    let mut found = false;
    e.for_each_leaf(&mut |leaf| found |= !matches!(leaf, crate::ir::Expr::Num(_)));
    found
}

pub(super) fn is_constant(v: &Value) -> bool {
    match v {
        Value::Scalar(e, _) => fold::as_num(e).is_some(),
        Value::Vector(c, _) => c.iter().all(|e| fold::as_num(e).is_some()),
        Value::Rotation(r) => r.0.iter().all(|(_, a)| fold::as_num(a).is_some()),
        Value::Frame { .. } => false,
        Value::Array(items) => items.iter().all(is_constant),
        Value::Error => true,
    }
}

/// Whether sides of dimensions `a` and `b` may be equated (a constraint, a general closure):
/// the same dimension, or a right side of bare zeros (`= 0`, `= [0, 0, 0]`).
pub(super) fn equatable(a: Dim, b: Dim, rhs: &[ExprRef]) -> bool {
    a == b || (b == Dim::NONE && rhs.iter().all(|e| fold::as_num(e) == Some(0.0)))
}
