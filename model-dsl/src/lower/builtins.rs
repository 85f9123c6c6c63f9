//! The built-in function table: each function's name, arity, signature (for hints) and
//! lowering. Adding a function is one entry in [`BUILTINS`] plus its lowering function.

use super::Lowerer;
use super::suggest::closest;
use super::values::{Rotation, Value, cross, dot, unit_axis};
use crate::ast;
use crate::diagnostic::{Diagnostic, Span};
use crate::fold;
use crate::ir;
use crate::op::Op;
use crate::units::Dim;

/// One built-in function.
pub(super) struct Builtin {
    pub(super) name: &'static str,
    pub(super) arity: usize,
    /// Shown as the hint when the function is misused.
    pub(super) signature: &'static str,
    /// Named in the "functions are ..." and "did you mean" hints (`distance` is not: it is
    /// documented with `closure`).
    pub(super) listed: bool,
    /// Lower a call whose arguments all evaluated without error.
    pub(super) lower: fn(&mut Lowerer<'_>, &Call<'_>) -> Value,
}

/// A call being lowered: the function, its argument expressions and their values.
pub(super) struct Call<'a> {
    function: &'static Builtin,
    args: &'a [ast::Expr],
    values: Vec<Value>,
}

/// Every built-in function, in the order the hints list them.
pub(super) static BUILTINS: &[Builtin] = &[
    listed("sin", 1, "sin(angle) -> number", lower_sin),
    listed("cos", 1, "cos(angle) -> number", lower_cos),
    listed("tan", 1, "tan(angle) -> number", lower_tan),
    listed("asin", 1, "asin(number) -> angle", lower_asin),
    listed("acos", 1, "acos(number) -> angle", lower_acos),
    listed("atan", 1, "atan(number) -> angle", lower_atan),
    listed(
        "atan2",
        2,
        "atan2(y, x) -> angle, with y and x of the same dimension",
        lower_atan2,
    ),
    listed("sqrt", 1, "sqrt(scalar) -> scalar", lower_sqrt),
    listed("dot", 2, "dot(vector, vector) -> scalar", lower_dot),
    listed("cross", 2, "cross(vector, vector) -> vector", lower_cross),
    listed("norm", 1, "norm(vector) -> scalar", lower_norm),
    listed("rot_x", 1, "rot_x(angle) -> rotation", lower_rot_x),
    listed("rot_y", 1, "rot_y(angle) -> rotation", lower_rot_y),
    listed("rot_z", 1, "rot_z(angle) -> rotation", lower_rot_z),
    listed(
        "frame",
        2,
        "frame(origin point, rotation) -> body",
        lower_frame,
    ),
    listed(
        "pivot",
        4,
        "pivot(parent body, point in parent, constant unit axis, angle) -> body",
        lower_pivot,
    ),
    Builtin {
        name: "distance",
        arity: 2,
        signature: "distance(point, point) -> length",
        listed: false,
        lower: lower_distance,
    },
];

/// A function listed in hints.
const fn listed(
    name: &'static str,
    arity: usize,
    signature: &'static str,
    lower: fn(&mut Lowerer<'_>, &Call<'_>) -> Value,
) -> Builtin {
    Builtin {
        name,
        arity,
        signature,
        listed: true,
        lower,
    }
}

/// The built-in function of this name.
pub(super) fn find(name: &str) -> Option<&'static Builtin> {
    BUILTINS.iter().find(|b| b.name == name)
}

/// Whether `name` is a function named in hints.
pub(super) fn is_listed(name: &str) -> bool {
    find(name).is_some_and(|b| b.listed)
}

impl Lowerer<'_> {
    pub(super) fn call(&mut self, f: &ast::Ident, args: &[ast::Expr], span: Span) -> Value {
        let Some(function) = find(&f.name) else {
            self.unknown_function(f);
            return Value::Error;
        };
        let arity = function.arity;
        if args.len() != arity {
            self.err(
                Diagnostic::new(
                    format!(
                        "`{}` takes {arity} argument{}, found {}",
                        f.name,
                        if arity == 1 { "" } else { "s" },
                        args.len()
                    ),
                    span,
                )
                .label("wrong number of arguments")
                .hint(function.signature),
            );
            return Value::Error;
        }
        let values: Vec<Value> = args.iter().map(|a| self.eval(a)).collect();
        if values.iter().any(|v| matches!(v, Value::Error)) {
            return Value::Error;
        }
        let call = Call {
            function,
            args,
            values,
        };
        (function.lower)(self, &call)
    }

    fn unknown_function(&mut self, f: &ast::Ident) {
        let listed: Vec<&str> = BUILTINS
            .iter()
            .filter(|b| b.listed)
            .map(|b| b.name)
            .collect();
        let names: Vec<String> = listed.iter().map(|s| s.to_string()).collect();
        let d = Diagnostic::new(format!("unknown function `{}`", f.name), f.span)
            .label("not a function");
        let d = match closest(&f.name, &names) {
            Some(s) => d.hint(format!("did you mean `{s}`?")),
            None => d.hint(format!("functions are {}", listed.join(", "))),
        };
        self.err(d);
    }

    /// Report argument `k` of `call` as not what the function expects.
    fn wrong_argument(&mut self, call: &Call<'_>, k: usize, expected: &str) -> Value {
        let t = call.values[k].type_name();
        self.err(
            Diagnostic::new(
                format!("`{}` expects {expected}, found {t}", call.function.name),
                call.args[k].span,
            )
            .label(format!("expected {expected}"))
            .hint(call.function.signature),
        );
        Value::Error
    }
}

/// `sin`, `cos`, `tan`: an angle (or a plain number, taken as radians) to a number.
fn trigonometric(
    cx: &mut Lowerer<'_>,
    call: &Call<'_>,
    op: fn(&ir::ExprRef) -> ir::ExprRef,
) -> Value {
    match &call.values[0] {
        Value::Scalar(a, d) if *d == Dim::ANGLE || *d == Dim::NONE => {
            Value::Scalar(op(a), Dim::NONE)
        }
        _ => cx.wrong_argument(call, 0, "an angle"),
    }
}

fn lower_sin(cx: &mut Lowerer<'_>, call: &Call<'_>) -> Value {
    trigonometric(cx, call, fold::sin)
}

fn lower_cos(cx: &mut Lowerer<'_>, call: &Call<'_>) -> Value {
    trigonometric(cx, call, fold::cos)
}

fn lower_tan(cx: &mut Lowerer<'_>, call: &Call<'_>) -> Value {
    trigonometric(cx, call, fold::tan)
}

/// `asin`, `acos`, `atan`: a dimensionless number to an angle.
fn inverse_trigonometric(
    cx: &mut Lowerer<'_>,
    call: &Call<'_>,
    op: fn(&ir::ExprRef) -> ir::ExprRef,
) -> Value {
    match &call.values[0] {
        Value::Scalar(a, Dim::NONE) => Value::Scalar(op(a), Dim::ANGLE),
        _ => cx.wrong_argument(call, 0, "a dimensionless scalar"),
    }
}

fn lower_asin(cx: &mut Lowerer<'_>, call: &Call<'_>) -> Value {
    inverse_trigonometric(cx, call, fold::asin)
}

fn lower_acos(cx: &mut Lowerer<'_>, call: &Call<'_>) -> Value {
    inverse_trigonometric(cx, call, fold::acos)
}

fn lower_atan(cx: &mut Lowerer<'_>, call: &Call<'_>) -> Value {
    inverse_trigonometric(cx, call, |a| fold::apply(Op::Atan, a, a))
}

fn lower_sqrt(cx: &mut Lowerer<'_>, call: &Call<'_>) -> Value {
    match &call.values[0] {
        Value::Scalar(a, d) => match d.sqrt() {
            Some(h) => Value::Scalar(fold::sqrt(a), h),
            None => cx.wrong_argument(call, 0, "a scalar with even exponents (e.g. m^2)"),
        },
        _ => cx.wrong_argument(call, 0, "a scalar"),
    }
}

fn lower_atan2(cx: &mut Lowerer<'_>, call: &Call<'_>) -> Value {
    match (&call.values[0], &call.values[1]) {
        (Value::Scalar(y, dy), Value::Scalar(x, dx)) if dy == dx => {
            Value::Scalar(fold::atan2(y, x), Dim::ANGLE)
        }
        (Value::Scalar(..), Value::Scalar(..)) => {
            cx.wrong_argument(call, 1, "a scalar of the same dimension as the first")
        }
        (Value::Scalar(..), _) => cx.wrong_argument(call, 1, "a scalar"),
        _ => cx.wrong_argument(call, 0, "a scalar"),
    }
}

fn lower_dot(cx: &mut Lowerer<'_>, call: &Call<'_>) -> Value {
    match (&call.values[0], &call.values[1]) {
        (Value::Vector(a, da), Value::Vector(b, db)) => Value::Scalar(dot(a, b), da.times(*db)),
        (Value::Vector(..), _) => cx.wrong_argument(call, 1, "a vector"),
        _ => cx.wrong_argument(call, 0, "a vector"),
    }
}

fn lower_cross(cx: &mut Lowerer<'_>, call: &Call<'_>) -> Value {
    match (&call.values[0], &call.values[1]) {
        (Value::Vector(a, da), Value::Vector(b, db)) => Value::Vector(cross(a, b), da.times(*db)),
        (Value::Vector(..), _) => cx.wrong_argument(call, 1, "a vector"),
        _ => cx.wrong_argument(call, 0, "a vector"),
    }
}

fn lower_norm(cx: &mut Lowerer<'_>, call: &Call<'_>) -> Value {
    match &call.values[0] {
        Value::Vector(a, d) => Value::Scalar(fold::sqrt(&dot(a, a)), *d),
        _ => cx.wrong_argument(call, 0, "a vector"),
    }
}

fn lower_distance(cx: &mut Lowerer<'_>, call: &Call<'_>) -> Value {
    let pa = cx.point(&call.args[0]);
    let pb = cx.point(&call.args[1]);
    match (pa, pb) {
        (Some(a), Some(b)) => {
            let d = [
                fold::sub(&a[0], &b[0]),
                fold::sub(&a[1], &b[1]),
                fold::sub(&a[2], &b[2]),
            ];
            Value::Scalar(fold::sqrt(&dot(&d, &d)), Dim::LENGTH)
        }
        _ => Value::Error,
    }
}

/// `rot_x`, `rot_y`, `rot_z`: an angle to an elementary rotation about `axis`.
fn elementary_rotation(cx: &mut Lowerer<'_>, call: &Call<'_>, axis: [f64; 3]) -> Value {
    match &call.values[0] {
        Value::Scalar(a, Dim::ANGLE) => {
            Value::Rotation(Rotation(vec![(axis, a.clone())]).simplified())
        }
        _ => cx.wrong_argument(call, 0, "an angle"),
    }
}

fn lower_rot_x(cx: &mut Lowerer<'_>, call: &Call<'_>) -> Value {
    elementary_rotation(cx, call, [1.0, 0.0, 0.0])
}

fn lower_rot_y(cx: &mut Lowerer<'_>, call: &Call<'_>) -> Value {
    elementary_rotation(cx, call, [0.0, 1.0, 0.0])
}

fn lower_rot_z(cx: &mut Lowerer<'_>, call: &Call<'_>) -> Value {
    elementary_rotation(cx, call, [0.0, 0.0, 1.0])
}

fn lower_frame(cx: &mut Lowerer<'_>, call: &Call<'_>) -> Value {
    match (&call.values[0], &call.values[1]) {
        (Value::Vector(o, Dim::LENGTH), Value::Rotation(r)) => Value::Frame {
            origin: o.clone(),
            rot: r.clone(),
            angle: None,
        },
        (Value::Vector(_, Dim::LENGTH), _) => cx.wrong_argument(call, 1, "a rotation"),
        _ => cx.wrong_argument(call, 0, "a point (vector of lengths)"),
    }
}

fn lower_pivot(cx: &mut Lowerer<'_>, call: &Call<'_>) -> Value {
    let Value::Frame { origin, rot, .. } = &call.values[0] else {
        return cx.wrong_argument(call, 0, "a parent body");
    };
    let Value::Vector(at, Dim::LENGTH) = &call.values[1] else {
        return cx.wrong_argument(call, 1, "a point in the parent (vector of lengths)");
    };
    let Value::Vector(axis, Dim::NONE) = &call.values[2] else {
        return cx.wrong_argument(call, 2, "a constant unit axis, e.g. ez");
    };
    let Some(axis) = unit_axis(axis) else {
        return cx.wrong_argument(call, 2, "a constant unit axis, e.g. ez");
    };
    let Value::Scalar(angle, Dim::ANGLE) = &call.values[3] else {
        return cx.wrong_argument(call, 3, "an angle");
    };
    let p = rot.apply(at);
    let origin = [
        fold::add(&origin[0], &p[0]),
        fold::add(&origin[1], &p[1]),
        fold::add(&origin[2], &p[2]),
    ];
    let rot = rot.compose(&Rotation(vec![(axis, angle.clone())]));
    Value::Frame {
        origin,
        rot,
        angle: Some(angle.clone()),
    }
}
