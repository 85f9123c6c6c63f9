//! What a model states it must satisfy: the sign condition of `branch where` and the reference
//! cases of `check ikm`. Arity and units against the pose and the chains are whole-model rules
//! (`validate`), since a check may come before the chains it names.

use super::Lowerer;
use super::values::Value;
use crate::ast::{self, Comparison, ExprKind};
use crate::diagnostic::Diagnostic;
use crate::fold;
use crate::ir::{BranchCondition, IkmCheck, Quantity};
use crate::units::{self, Dim};

impl Lowerer<'_> {
    /// `LHS > RHS` (or `<`) as `value > 0`: two scalars of one dimension.
    pub(super) fn branch_condition(&mut self, c: &ast::Condition) -> Option<BranchCondition> {
        let lhs = self.eval(&c.lhs);
        let rhs = self.eval(&c.rhs);
        let (l, ld) = self.condition_side(lhs, &c.lhs)?;
        let (r, rd) = self.condition_side(rhs, &c.rhs)?;
        if let (Some(ld), Some(rd)) = (ld, rd)
            && ld != rd
        {
            self.err(
                Diagnostic::new(
                    format!("the sides of the branch condition differ in dimension: {ld} and {rd}"),
                    c.span,
                )
                .label(format!("{ld} compared with {rd}"))
                .hint("compare quantities of one dimension, e.g. `dot(cross(B - P, A - P), u) > 0 mm^2`, or a plain `> 0`"),
            );
            return None;
        }
        let value = match c.comparison {
            Comparison::Greater => fold::sub(&l, &r),
            Comparison::Less => fold::sub(&r, &l),
        };
        Some(BranchCondition {
            value,
            span: c.span,
        })
    }

    /// One side of a condition: a scalar. A plain `0` takes the other side's dimension, so
    /// `dot(...) > 0` needs no unit.
    fn condition_side(
        &mut self,
        v: Value,
        e: &ast::Expr,
    ) -> Option<(crate::ir::ExprRef, Option<Dim>)> {
        match v {
            Value::Error => None,
            Value::Scalar(x, d) => {
                let zero = fold::as_num(&x) == Some(0.0) && d == Dim::NONE;
                Some((x, (!zero).then_some(d)))
            }
            other => {
                let t = other.type_name();
                self.err(
                    Diagnostic::new(
                        format!("a branch condition compares scalars, found {t}"),
                        e.span,
                    )
                    .label("not a scalar")
                    .hint("reduce vectors to a scalar first, e.g. `dot(cross(B - P, A - P), u)`"),
                );
                None
            }
        }
    }

    /// `check ikm at POSE = JOINTS within TOL;`
    pub(super) fn check_ikm(
        &mut self,
        stmt: &ast::Stmt,
        pose: &ast::Expr,
        joints: &ast::Expr,
        tolerance: &ast::Expr,
    ) {
        let pose_values = self.constant_list(pose, "pose");
        let joint_values = self.constant_list(joints, "joint");
        let tol = self.constant_quantity(tolerance, "tolerance");
        let (Some(pose_values), Some(joint_values), Some(tol)) = (pose_values, joint_values, tol)
        else {
            return;
        };
        if tol.value.is_nan() || tol.value <= 0.0 {
            self.err(
                Diagnostic::new("the tolerance of a check must be positive", tolerance.span)
                    .label("not above zero")
                    .hint("give the accepted difference per joint, e.g. `within 0.001 deg`"),
            );
            return;
        }
        self.model.checks.push(IkmCheck {
            pose: pose_values,
            pose_span: pose.span,
            joints: joint_values,
            joints_span: joints.span,
            tolerance: tol,
            span: stmt.span,
        });
    }

    /// `[a, b, ...]` of constants.
    fn constant_list(&mut self, e: &ast::Expr, what: &str) -> Option<Vec<Quantity>> {
        let ExprKind::List(items) = &e.kind else {
            self.err(
                Diagnostic::new(format!("the {what} of a check is a list"), e.span)
                    .label("expected `[...]`")
                    .hint(format!(
                        "write the {what} values in order, with units: `[0 mm, 0 mm, -900 mm]`"
                    )),
            );
            return None;
        };
        let values: Vec<Option<Quantity>> = items
            .iter()
            .map(|item| self.constant_quantity(item, what))
            .collect();
        values.into_iter().collect()
    }

    /// A constant scalar, in SI, with the unit it was written in.
    fn constant_quantity(&mut self, e: &ast::Expr, what: &str) -> Option<Quantity> {
        let problem = match self.eval(e) {
            Value::Error => return None,
            Value::Scalar(x, dim) => match fold::as_num(&x) {
                Some(value) if value.is_finite() => {
                    let (unit, scale) = written_unit(e).unwrap_or((dim.si_unit(), 1.0));
                    return Some(Quantity {
                        value,
                        dim,
                        unit,
                        scale,
                        span: e.span,
                    });
                }
                Some(_) => "not finite".to_string(),
                None => "not a constant".to_string(),
            },
            other => other.type_name(),
        };
        self.err(
            Diagnostic::new(
                format!("a {what} value of a check must be a constant number with its unit"),
                e.span,
            )
            .label(problem)
            .hint(
                "write numbers with units, e.g. `-900 mm` or `-20.5 deg` (constants may be used)",
            ),
        );
        None
    }
}

/// The unit of `-900 mm` or `900 mm`: its name and scale to SI.
fn written_unit(e: &ast::Expr) -> Option<(String, f64)> {
    match &e.kind {
        ExprKind::Quantity(_, unit) => {
            units::lookup(&unit.name).map(|(scale, _)| (unit.name.clone(), scale))
        }
        ExprKind::Neg(inner) => written_unit(inner),
        _ => None,
    }
}
