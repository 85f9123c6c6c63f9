//! Top-level declarations: the robot, the pose, parameters, constants and `let` / `body` bindings
//! (a parameter's tolerance: `tolerances`).

use super::Lowerer;
use super::once::OnceOnly;
use super::scope::{Binding, Origin, is_rust_ident};
use super::tolerances::ParamShape;
use super::values::{Value, is_constant, mentions_a_variable};
use crate::ast;
use crate::diagnostic::{Diagnostic, Span};
use crate::fold;
use crate::ir::{self, ExprRef, Param, ParamElement, PoseKind, PoseVar};
use crate::units::Dim;
use std::rc::Rc;

impl Lowerer<'_> {
    /// `robot NAME "description";`, once per file.
    pub(super) fn robot(
        &mut self,
        stmt: &ast::Stmt,
        name: &ast::Ident,
        description: &Option<String>,
    ) {
        if self.repeated(self.robot_span.is_some(), OnceOnly::Robot, stmt.span) {
            return;
        }
        self.robot_span = Some(stmt.span);
        if !is_rust_ident(&name.name) {
            self.err(
                Diagnostic::new(
                    format!("robot name `{}` is not a valid module name", name.name),
                    name.span,
                )
                .label("not a Rust identifier")
                .hint("use lowercase letters, digits and `_`"),
            );
        }
        self.model.name = name.name.clone();
        self.model.description = description.clone();
    }

    /// `const NAME = VALUE;`: the value must not depend on the pose, joints or parameters.
    pub(super) fn constant(&mut self, name: &ast::Ident, value: &ast::Expr) {
        let v = self.eval(value);
        if !matches!(v, Value::Error) && !is_constant(&v) {
            self.err(
                Diagnostic::new(
                    format!("const `{}` is not a constant", name.name),
                    value.span,
                )
                .label("depends on the pose, a joint or a parameter")
                .hint("use `let` for expressions of the pose or of parameters"),
            );
        }
        self.bind(name, v, Origin::Const);
    }

    pub(super) fn pose(&mut self, span: Span, vars: &[ast::PoseDecl]) {
        if self.repeated(self.pose_span.is_some(), OnceOnly::Pose, span) {
            return;
        }
        self.pose_span = Some(span);
        self.model.pose_span = span;
        for ast::PoseDecl { name, kind, range } in vars {
            let (k, dim) = match kind.name.as_str() {
                "length" => (PoseKind::Length, Dim::LENGTH),
                "angle" => (PoseKind::Angle, Dim::ANGLE),
                // Already reported by the parser: declare the name, silently broken.
                "?" => {
                    self.bind(name, Value::Error, Origin::Pose);
                    continue;
                }
                other => {
                    self.err(
                        Diagnostic::new(format!("unknown pose kind `{other}`"), kind.span)
                            .label("expected `length` or `angle`")
                            .hint("translations are `length`, rotations `angle`"),
                    );
                    continue;
                }
            };
            if !self.check_field_name(name, "pose variable") {
                continue;
            }
            // A bad range is reported and dropped; the variable is still declared.
            let range = range.as_ref().and_then(|(lo, hi)| {
                let example = match k {
                    PoseKind::Length => "`z: length in -1 m .. -200 mm`",
                    PoseKind::Angle => "`theta: angle in -45 deg .. 45 deg`",
                };
                let hint = format!("write the range with units of the variable, e.g. {example}");
                self.constant_range("pose", dim, (lo, hi), &hint)
            });
            let index = self.model.pose.len();
            let before = self.errors.len();
            self.bind(
                name,
                Value::Scalar(Rc::new(ir::Expr::Pose(index)), dim),
                Origin::Pose,
            );
            if self.errors.len() == before {
                self.model.pose.push(PoseVar {
                    name: name.name.clone(),
                    kind: k,
                    range,
                    span: name.span,
                });
            }
        }
    }

    /// `in LO .. HI` of a `what` ("pose" variable or "joint"): finite constants of dimension
    /// `dim` with LO < HI, in SI; `None` if not (reported, with `hint` on a bad bound).
    pub(super) fn constant_range(
        &mut self,
        what: &str,
        dim: Dim,
        (lo, hi): (&ast::Expr, &ast::Expr),
        hint: &str,
    ) -> Option<(f64, f64)> {
        let mut bound = |e: &ast::Expr| -> Option<f64> {
            let problem = match self.eval(e) {
                Value::Error => return None,
                Value::Scalar(v, d) if d == dim => match fold::as_num(&v) {
                    Some(x) if x.is_finite() => return Some(x),
                    // Numbers only, yet not folded: the product overflowed.
                    _ if !mentions_a_variable(&v) => {
                        Diagnostic::new(format!("{what} range bound is not finite"), e.span)
                            .label("overflows to infinity")
                    }
                    _ => Diagnostic::new(format!("{what} range bound is not a constant"), e.span)
                        .label("depends on the pose, a joint or a parameter"),
                },
                other => {
                    let t = other.type_name();
                    Diagnostic::new(
                        format!("{what} range bound is {t}, expected a constant {dim}"),
                        e.span,
                    )
                    .label("bad bound")
                }
            };
            self.err(problem.hint(hint));
            None
        };
        let (l, h) = (bound(lo)?, bound(hi)?);
        if l >= h {
            self.err(
                Diagnostic::new(format!("empty {what} range"), lo.span.to(hi.span))
                    .label("the lower bound is not below the upper one")
                    .hint("write `in LOW .. HIGH` with LOW < HIGH"),
            );
            return None;
        }
        Some((l, h))
    }

    /// Declare a parameter; if that fails, its name is still declared (as an error value) so
    /// uses of it are not reported again.
    pub(super) fn param(
        &mut self,
        stmt: &ast::Stmt,
        name: &ast::Ident,
        len: Option<(f64, Span)>,
        value: &ast::Expr,
        tolerance: Option<&ast::Tolerance>,
    ) {
        let before = self.errors.len();
        self.param_inner(stmt, name, len, value, tolerance);
        if self.errors.len() > before && self.lookup(&name.name).is_none() {
            let b = Binding {
                value: Value::Error,
                origin: Origin::Param,
                span: name.span,
            };
            self.globals.insert(name.name.clone(), b);
        }
    }

    fn param_inner(
        &mut self,
        stmt: &ast::Stmt,
        name: &ast::Ident,
        len: Option<(f64, Span)>,
        value: &ast::Expr,
        tolerance: Option<&ast::Tolerance>,
    ) {
        if !self.check_field_name(name, "parameter") {
            return;
        }
        let v = self.eval(value);
        if matches!(v, Value::Error) {
            self.bind(name, Value::Error, Origin::Param);
            return;
        }
        let Some(len) = self.array_length(len) else {
            self.bind(name, Value::Error, Origin::Param);
            return;
        };
        let Some((element, scalars)) = self.param_slots(name, &v, len, value.span) else {
            return;
        };
        let Some((dim, nominal)) = self.param_nominals(name, &scalars, value.span) else {
            return;
        };
        let first_slot = self.model.param_slots;
        let bound = param_value(element, len, first_slot, dim);
        let before = self.errors.len();
        self.bind(name, bound, Origin::Param);
        if self.errors.len() == before {
            let shape = ParamShape {
                name,
                dim,
                len,
                element,
            };
            // A bad tolerance is reported (so the model fails) and dropped.
            let tolerance = tolerance
                .and_then(|t| self.param_tolerance(&shape, t))
                .unwrap_or_else(|| vec![None; nominal.len()]);
            self.model.param_slots += nominal.len();
            self.model.params.push(Param {
                name: name.name.clone(),
                doc: stmt.doc.clone(),
                dim,
                len,
                element,
                nominal,
                tolerance,
                first_slot,
                span: name.span,
            });
        }
    }

    /// The declared array length `[n]`, if any; `None` if it is not a whole number from 1 to
    /// 64 (reported).
    fn array_length(&mut self, len: Option<(f64, Span)>) -> Option<Option<usize>> {
        let Some((n, span)) = len else {
            return Some(None);
        };
        if n.fract() != 0.0 || !(1.0..=64.0).contains(&n) {
            self.err(
                Diagnostic::new(
                    format!("array length `{n}` is not a whole number from 1 to 64"),
                    span,
                )
                .label("bad length")
                .hint("give the number of chains, e.g. `param l[4] = 300 mm;`"),
            );
            return None;
        }
        Some(Some(n as usize))
    }

    /// What a parameter's elements are and the value of each slot: one scalar, one repeated
    /// for every element of an array, exactly `len` scalars, one point, or exactly `len`
    /// points (a point's coordinates are consecutive slots).
    fn param_slots(
        &mut self,
        name: &ast::Ident,
        v: &Value,
        len: Option<usize>,
        span: Span,
    ) -> Option<(ParamElement, Vec<(ExprRef, Dim)>)> {
        let problem = match (v, len) {
            (Value::Scalar(e, d), None) => {
                return Some((ParamElement::Scalar, vec![(e.clone(), *d)]));
            }
            (Value::Scalar(e, d), Some(n)) => {
                return Some((ParamElement::Scalar, vec![(e.clone(), *d); n]));
            }
            (Value::Vector(c, d), None) => return Some((ParamElement::Point, coordinates(c, *d))),
            // Three scalars in a list read as a vector: with `[3]` they are three values.
            (Value::Vector(c, d), Some(3)) => {
                return Some((ParamElement::Scalar, coordinates(c, *d)));
            }
            (Value::Array(items), Some(n)) if items.len() == n => {
                return self.param_elements(name, items, span);
            }
            (Value::Array(items), Some(n)) => wrong_value_count(name, items, n, span),
            (Value::Vector(..), Some(n)) => wrong_value_count(name, &[], n, span).hint(format!(
                "give one value (used for all) or exactly {n}; an array of points is written \
                     point by point, `[[x1, y1, z1], [x2, y2, z2], ...]`"
            )),
            (Value::Array(items), None)
                if items.iter().all(|it| matches!(it, Value::Vector(..))) =>
            {
                let k = items.len();
                Diagnostic::new(
                    format!(
                        "parameter `{}` is a list of {k} points but has no length",
                        name.name
                    ),
                    span,
                )
                .label("an array of points")
                .hint(format!(
                    "declare its length: `param {}[{k}] = [..];`",
                    name.name
                ))
            }
            (other, _) => {
                let t = other.type_name();
                Diagnostic::new(
                    format!(
                        "parameter `{}` must be a scalar or a point, found {t}",
                        name.name
                    ),
                    span,
                )
                .label("not a scalar or a point")
                .hint("a point is `[x, y, z]`; declare per-chain values as `param l[4] = [..];`")
            }
        };
        self.err(problem);
        None
    }

    /// The slots of an array parameter given element by element: all scalars or all points.
    fn param_elements(
        &mut self,
        name: &ast::Ident,
        items: &[Value],
        span: Span,
    ) -> Option<(ParamElement, Vec<(ExprRef, Dim)>)> {
        // A list among the items makes it an array of points (a short list: a ragged point).
        let element = if items
            .iter()
            .any(|it| matches!(it, Value::Vector(..) | Value::Array(_)))
        {
            ParamElement::Point
        } else {
            ParamElement::Scalar
        };
        let mut out = Vec::new();
        for (k, it) in items.iter().enumerate() {
            match (element, it) {
                (ParamElement::Scalar, Value::Scalar(e, d)) => out.push((e.clone(), *d)),
                (ParamElement::Point, Value::Vector(c, d)) => out.extend(coordinates(c, *d)),
                (ParamElement::Point, Value::Array(coords)) => {
                    let m = coords.len();
                    self.err(
                        Diagnostic::new(
                            format!(
                                "point {} of parameter `{}` has {m} coordinates, expected 3",
                                k + 1,
                                name.name
                            ),
                            span,
                        )
                        .label("every point has x, y and z")
                        .hint("write each point as `[x, y, z]`, three values of one unit kind"),
                    );
                    return None;
                }
                _ => {
                    let t = it.type_name();
                    let want = match element {
                        ParamElement::Scalar => "scalars",
                        ParamElement::Point => "points",
                    };
                    self.err(
                        Diagnostic::new(
                            format!("parameter `{}` holds {t} at item {}", name.name, k + 1),
                            span,
                        )
                        .label(format!(
                            "expected {want}: an array holds scalars or points, not both"
                        ))
                        .hint("parameters are scalars or points, or arrays of one of them"),
                    );
                    return None;
                }
            }
        }
        Some((element, out))
    }

    /// The common dimension and the nominal values of a parameter's scalars, which must be
    /// constants of one dimension.
    fn param_nominals(
        &mut self,
        name: &ast::Ident,
        scalars: &[(ExprRef, Dim)],
        span: Span,
    ) -> Option<(Dim, Vec<f64>)> {
        let dim = scalars[0].1;
        let mut nominal = Vec::new();
        for (e, d) in scalars {
            if *d != dim {
                self.err(
                    Diagnostic::new(format!("values of `{}` mix {dim} and {d}", name.name), span)
                        .label("one dimension per parameter")
                        .hint("give every value the same unit kind"),
                );
                return None;
            }
            let Some(x) = fold::as_num(e) else {
                self.err(
                    Diagnostic::new(
                        format!("nominal value of `{}` is not a constant", name.name),
                        span,
                    )
                    .label("depends on the pose or on other parameters")
                    .hint(
                        "nominal values are numbers with units; derive other quantities with `let`",
                    ),
                );
                return None;
            };
            nominal.push(x);
        }
        Some((dim, nominal))
    }

    pub(super) fn binding(&mut self, name: &ast::Ident, value: &ast::Expr, is_body: bool) {
        let v = self.eval(value);
        if is_body && !matches!(v, Value::Frame { .. } | Value::Error) {
            let t = v.type_name();
            self.err(
                Diagnostic::new(
                    format!("body `{}` is {t}, not a frame", name.name),
                    value.span,
                )
                .label("expected a frame")
                .hint("bodies are `frame(origin, rotation)` or `pivot(parent, at, axis, angle)`"),
            );
            self.bind(name, Value::Error, Origin::Let);
            return;
        }
        if is_body {
            self.record_pose_frame(name, value, &v);
        }
        self.bind(name, v, Origin::Let);
    }
}

/// `param l[n] = [...]` with a wrong number of `items` (a three-scalar list: `[]`).
fn wrong_value_count(name: &ast::Ident, items: &[Value], n: usize, span: Span) -> Diagnostic {
    let (given, what) = match items.first() {
        None => (3, "values"),
        Some(Value::Vector(..)) => (items.len(), "points"),
        Some(_) => (items.len(), "values"),
    };
    Diagnostic::new(
        format!(
            "parameter `{}` has {given} {what} but is declared with {n}",
            name.name
        ),
        span,
    )
    .label(format!("wrong number of {what}"))
    .hint(if what == "points" {
        format!("give exactly {n} points, `[[x1, y1, z1], [x2, y2, z2], ...]`")
    } else {
        format!("give one value (used for all) or exactly {n}")
    })
}

/// The scalars of a vector of dimension `d`, in x, y, z order.
fn coordinates(c: &[ExprRef; 3], d: Dim) -> Vec<(ExprRef, Dim)> {
    c.iter().map(|e| (e.clone(), d)).collect()
}

/// What a parameter's name is bound to: its slots from `first_slot` on, as a scalar, a point
/// (vector) or an array of either.
fn param_value(element: ParamElement, len: Option<usize>, first_slot: usize, dim: Dim) -> Value {
    let slot = |k: usize| Rc::new(ir::Expr::Param(first_slot + k));
    let one = |e: usize| match element {
        ParamElement::Scalar => Value::Scalar(slot(e), dim),
        ParamElement::Point => Value::Vector([0, 1, 2].map(|c| slot(3 * e + c)), dim),
    };
    match len {
        Some(n) => Value::Array((0..n).map(one).collect()),
        None => one(0),
    }
}
