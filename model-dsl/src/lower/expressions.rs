//! Expressions: literals, names, operators, lists, indexing and fields, with type and
//! dimension checks.

use super::Lowerer;
use super::builtins;
use super::suggest::closest;
use super::values::{Value, power};
use crate::ast::{self, BinOp, ExprKind};
use crate::diagnostic::{Diagnostic, Span};
use crate::fold;
use crate::ir::ExprRef;
use crate::limits::MAX_ERRORS;
use crate::units::{self, Dim};

/// An operator combining two operands, for the diagnostic when their types do not combine.
#[derive(Clone, Copy)]
enum Combination {
    Add,
    Subtract,
    Multiply,
    Divide,
}

impl Combination {
    /// The verb and joiner of "cannot {verb} {type} {joiner} {type}", the label and the hint.
    fn mismatch_text(self) -> [&'static str; 4] {
        match self {
            Combination::Add | Combination::Subtract => [
                if matches!(self, Combination::Add) {
                    "add"
                } else {
                    "subtract"
                },
                "and",
                "types differ",
                "add scalars to scalars and vectors to vectors; a frame's position is `f.origin`",
            ],
            Combination::Multiply => [
                "multiply",
                "by",
                "no such product",
                "products: scalar*scalar, scalar*vector, rotation*vector, rotation*rotation, body*point; use dot() or cross() for vectors",
            ],
            Combination::Divide => [
                "divide",
                "by",
                "no such quotient",
                "divide scalars or vectors by scalars",
            ],
        }
    }
}

impl Lowerer<'_> {
    // ---- expressions ----

    /// The value of `e`, or `Value::Error` (reported) past the depth or size limit.
    pub(super) fn eval(&mut self, e: &ast::Expr) -> Value {
        let v = self.eval_node(e);
        if self.within_limits(e.span, &v) {
            v
        } else {
            Value::Error
        }
    }

    fn eval_node(&mut self, e: &ast::Expr) -> Value {
        match &e.kind {
            ExprKind::Number(n) => Value::Scalar(fold::num(*n), Dim::NONE),
            ExprKind::Quantity(n, unit) => match units::lookup(&unit.name) {
                Some((scale, dim)) => Value::Scalar(fold::num(n * scale), dim),
                None => Value::Error,
            },
            ExprKind::Name(id) => self.name(id),
            ExprKind::Neg(inner) => match self.eval(inner) {
                Value::Scalar(a, d) => Value::Scalar(fold::neg(&a), d),
                Value::Vector(c, d) => Value::Vector(c.map(|x| fold::neg(&x)), d),
                Value::Error => Value::Error,
                other => self.type_error(e.span, "negate", &other),
            },
            ExprKind::Binary(op, a, b) => {
                let va = self.eval(a);
                let vb = self.eval(b);
                self.binary(*op, va, vb, e.span, b.span)
            }
            ExprKind::Call(f, args) => self.call(f, args, e.span),
            ExprKind::List(items) => self.list(items, e.span),
            ExprKind::Index(base, idx) => self.index(base, idx),
            ExprKind::Field(base, field) => self.field(base, field),
            ExprKind::Error => Value::Error,
        }
    }

    pub(super) fn name(&mut self, id: &ast::Ident) -> Value {
        if let Some(b) = self.lookup(&id.name) {
            return b.value.clone();
        }
        let mut d =
            Diagnostic::new(format!("unknown name `{}`", id.name), id.span).label("not declared");
        // Past the error limit, skip the search over every name (quadratic when thousands of
        // names are unknown); the generic hint is given instead.
        let suggestion = if self.errors.len() < MAX_ERRORS {
            closest(&id.name, &self.all_names())
        } else {
            None
        };
        if let Some(s) = suggestion {
            d = d.hint(format!("did you mean `{s}`?"));
        } else if builtins::is_listed(&id.name) {
            d = d.hint(format!("`{}` is a function: call it with `(...)`", id.name));
        } else {
            d = d.hint("declare it with `param`, `const`, `let` or `body` before use");
        }
        self.err(d);
        Value::Error
    }

    pub(super) fn type_error(&mut self, span: Span, what: &str, v: &Value) -> Value {
        let t = v.type_name();
        self.err(
            Diagnostic::new(format!("cannot {what} {t}"), span)
                .label("wrong type")
                .hint("see docs/model-language.md for the operators of each type"),
        );
        Value::Error
    }

    /// Reports two operands of types the operator does not combine.
    fn no_such_operation(&mut self, op: Combination, x: &Value, y: &Value, span: Span) -> Value {
        let (tx, ty) = (x.type_name(), y.type_name());
        let [verb, joiner, label, hint] = op.mismatch_text();
        self.err(
            Diagnostic::new(format!("cannot {verb} {tx} {joiner} {ty}"), span)
                .label(label)
                .hint(hint),
        );
        Value::Error
    }

    pub(super) fn dim_mismatch(&mut self, span: Span, op: &str, a: Dim, b: Dim) -> Value {
        let hint = if (a == Dim::ANGLE && b == Dim::NONE) || (a == Dim::NONE && b == Dim::ANGLE) {
            "give the number a unit, e.g. `0.5 rad` or `30 deg`".to_string()
        } else {
            format!(
                "both sides of `{op}` must have the same dimension; convert with a unit (mm, m, deg, rad)"
            )
        };
        self.err(
            Diagnostic::new(
                format!(
                    "cannot {} {a} and {b}",
                    if op == "+" { "add" } else { "subtract" }
                ),
                span,
            )
            .label("dimensions differ")
            .hint(hint),
        );
        Value::Error
    }

    pub(super) fn binary(
        &mut self,
        op: BinOp,
        a: Value,
        b: Value,
        span: Span,
        rhs_span: Span,
    ) -> Value {
        use Value::*;
        if matches!(a, Error) || matches!(b, Error) {
            return Error;
        }
        match op {
            BinOp::Add | BinOp::Sub => {
                let sym = if op == BinOp::Add { "+" } else { "-" };
                let f = if op == BinOp::Add {
                    fold::add
                } else {
                    fold::sub
                };
                match (a, b) {
                    (Scalar(x, dx), Scalar(y, dy)) => {
                        if dx != dy {
                            return self.dim_mismatch(span, sym, dx, dy);
                        }
                        Scalar(f(&x, &y), dx)
                    }
                    (Vector(x, dx), Vector(y, dy)) => {
                        if dx != dy {
                            return self.dim_mismatch(span, sym, dx, dy);
                        }
                        Vector([f(&x[0], &y[0]), f(&x[1], &y[1]), f(&x[2], &y[2])], dx)
                    }
                    (x, y) => {
                        let combination = if op == BinOp::Add {
                            Combination::Add
                        } else {
                            Combination::Subtract
                        };
                        self.no_such_operation(combination, &x, &y, span)
                    }
                }
            }
            BinOp::Mul => match (a, b) {
                (Scalar(x, dx), Scalar(y, dy)) => Scalar(fold::mul(&x, &y), dx.times(dy)),
                (Scalar(s, ds), Vector(v, dv)) | (Vector(v, dv), Scalar(s, ds)) => {
                    Vector(v.map(|c| fold::mul(&s, &c)), ds.times(dv))
                }
                (Rotation(r), Vector(v, d)) => Vector(r.apply(&v), d),
                (Rotation(r), Rotation(s)) => Rotation(r.compose(&s)),
                (Frame { origin, rot, .. }, Vector(v, d)) => {
                    if d != Dim::LENGTH {
                        // A unitless vector is the usual slip (numbers written without `mm`).
                        let found = if d == Dim::NONE {
                            "a vector of plain numbers (no unit)".to_string()
                        } else {
                            format!("a vector of {d}")
                        };
                        self.err(
                            Diagnostic::new(format!("a body maps points (lengths), found {found}"), rhs_span)
                                .label("expected lengths")
                                .hint("give the point in the body with units, e.g. `side1 * [d, 0 mm, 0 mm]`"),
                        );
                        return Error;
                    }
                    let r = rot.apply(&v);
                    Vector(
                        [
                            fold::add(&origin[0], &r[0]),
                            fold::add(&origin[1], &r[1]),
                            fold::add(&origin[2], &r[2]),
                        ],
                        Dim::LENGTH,
                    )
                }
                (x, y) => self.no_such_operation(Combination::Multiply, &x, &y, span),
            },
            BinOp::Div => match (a, b) {
                (Scalar(x, dx), Scalar(y, dy)) => Scalar(fold::div(&x, &y), dx.per(dy)),
                (Vector(v, dv), Scalar(s, ds)) => Vector(v.map(|c| fold::div(&c, &s)), dv.per(ds)),
                (x, y) => self.no_such_operation(Combination::Divide, &x, &y, span),
            },
            BinOp::Pow => {
                let n = match &b {
                    Scalar(e, Dim::NONE) => {
                        fold::as_num(e).filter(|n| n.fract() == 0.0 && (-8.0..=8.0).contains(n))
                    }
                    _ => None,
                };
                let Some(n) = n else {
                    self.err(
                        Diagnostic::new("exponent must be a whole number from -8 to 8", rhs_span)
                            .label("not a small integer")
                            .hint("use sqrt() for square roots; powers are written `x^2`"),
                    );
                    return Error;
                };
                match a {
                    Scalar(x, d) => Scalar(power(&x, n as i32), d.pow(n as i8)),
                    other => self.type_error(span, "raise to a power", &other),
                }
            }
        }
    }

    pub(super) fn list(&mut self, items: &[ast::Expr], span: Span) -> Value {
        let vals: Vec<Value> = items.iter().map(|i| self.eval(i)).collect();
        if vals.iter().any(|v| matches!(v, Value::Error)) {
            return Value::Error;
        }
        if let [
            Value::Scalar(a, da),
            Value::Scalar(b, db),
            Value::Scalar(c, dc),
        ] = &vals[..]
        {
            if da == db && db == dc {
                return Value::Vector([a.clone(), b.clone(), c.clone()], *da);
            }
            self.err(
                Diagnostic::new(format!("vector components mix {da}, {db} and {dc}"), span)
                    .label("one dimension per vector")
                    .hint("write every component with a unit of the same kind, e.g. `[h, 0 mm, 0 mm]`"),
            );
            return Value::Error;
        }
        if vals.is_empty() {
            self.err(
                Diagnostic::new("empty list", span)
                    .label("no items")
                    .hint("lists hold at least one item"),
            );
            return Value::Error;
        }
        Value::Array(vals)
    }

    pub(super) fn index(&mut self, base: &ast::Expr, idx: &ast::Expr) -> Value {
        let b = self.eval(base);
        let i = self.eval(idx);
        if matches!(b, Value::Error) || matches!(i, Value::Error) {
            return Value::Error;
        }
        let k = match &i {
            Value::Scalar(e, Dim::NONE) => fold::as_num(e).filter(|k| k.fract() == 0.0),
            _ => None,
        };
        let Some(k) = k else {
            self.err(
                Diagnostic::new("index must be a whole constant number", idx.span)
                    .label("not a constant index")
                    .hint("index with the chain variable or a literal, e.g. `R[i]` or `R[2]`"),
            );
            return Value::Error;
        };
        let len = match &b {
            Value::Array(v) => v.len(),
            Value::Vector(..) => 3,
            other => {
                let t = other.type_name();
                self.err(
                    Diagnostic::new(format!("cannot index {t}"), base.span)
                        .label("not an array")
                        .hint("only arrays and vectors take `[i]`"),
                );
                return Value::Error;
            }
        };
        if k < 1.0 || k > len as f64 {
            self.err(
                Diagnostic::new(format!("index {k} is out of range 1..{len}"), idx.span)
                    .label("out of range")
                    .hint("indices start at 1, like chain numbers"),
            );
            return Value::Error;
        }
        let k = k as usize - 1;
        match b {
            Value::Array(mut v) => v.swap_remove(k),
            Value::Vector(c, d) => Value::Scalar(c[k].clone(), d),
            _ => Value::Error,
        }
    }

    pub(super) fn field(&mut self, base: &ast::Expr, field: &ast::Ident) -> Value {
        let b = self.eval(base);
        match (&b, field.name.as_str()) {
            (Value::Error, _) => Value::Error,
            (Value::Vector(c, d), "x") => Value::Scalar(c[0].clone(), *d),
            (Value::Vector(c, d), "y") => Value::Scalar(c[1].clone(), *d),
            (Value::Vector(c, d), "z") => Value::Scalar(c[2].clone(), *d),
            (Value::Frame { origin, .. }, "origin") => Value::Vector(origin.clone(), Dim::LENGTH),
            (Value::Frame { rot, .. }, "rotation") => Value::Rotation(rot.clone()),
            (Value::Frame { angle: Some(a), .. }, "angle") => Value::Scalar(a.clone(), Dim::ANGLE),
            _ => {
                let t = b.type_name();
                self.err(
                    Diagnostic::new(format!("{t} has no field `{}`", field.name), field.span)
                        .label("unknown field")
                        .hint(
                            "vectors have x, y, z; bodies have origin, rotation and (pivots) angle",
                        ),
                );
                Value::Error
            }
        }
    }

    pub(super) fn point(&mut self, e: &ast::Expr) -> Option<[ExprRef; 3]> {
        match self.eval(e) {
            Value::Vector(c, Dim::LENGTH) => Some(c),
            Value::Frame { origin, .. } => Some(origin),
            Value::Error => None,
            other => {
                let t = other.type_name();
                self.err(
                    Diagnostic::new(format!("expected a point, found {t}"), e.span)
                        .label("not a point")
                        .hint("points are vectors of lengths, e.g. `[x, y, z]` or `side1 * [d, 0 mm, 0 mm]`"),
                );
                None
            }
        }
    }
}
