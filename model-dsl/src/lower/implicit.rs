//! Implicit unknowns and their equations: `depends { }` (dependent pose coordinates),
//! `passive` (passive joint variables) and `constraint` (scalar or vector equations). Each
//! unknown becomes an [`ir::Expr::Implicit`] leaf; which equations determine which unknowns
//! is checked on the whole model ([`crate::validate`]).

use super::Lowerer;
use super::scope::Origin;
use super::values::{Value, equatable};
use crate::ast;
use crate::diagnostic::{Diagnostic, Span};
use crate::fold;
use crate::ir::{self, Constraint, ImplicitVar, PoseKind};
use crate::units::Dim;
use std::rc::Rc;

impl Lowerer<'_> {
    /// `depends { ... }`: each entry an implicit unknown that is part of the full pose.
    pub(super) fn depends(&mut self, span: Span, vars: &[ast::PoseDecl]) {
        if !self.model.implicit.iter().all(|v| !v.dependent) {
            self.err(
                Diagnostic::new("a second `depends` block", span)
                    .label("declared again here")
                    .hint("list every dependent coordinate in one `depends { }` block"),
            );
            return;
        }
        for decl in vars {
            self.implicit_unknown(&decl.name, &decl.kind, decl.range.as_ref(), None, true);
        }
    }

    /// `passive NAME: KIND [in LO .. HI];`, at top level (`chain` is `None`) or in chain
    /// `chain` (1-based), whose copy is named `NAME<chain>`.
    pub(super) fn passive(
        &mut self,
        name: &ast::Ident,
        kind: &ast::Ident,
        range: Option<&(ast::Expr, ast::Expr)>,
        chain: Option<usize>,
    ) {
        self.implicit_unknown(name, kind, range, chain, false);
    }

    fn implicit_unknown(
        &mut self,
        name: &ast::Ident,
        kind: &ast::Ident,
        range: Option<&(ast::Expr, ast::Expr)>,
        chain: Option<usize>,
        dependent: bool,
    ) {
        let what = if dependent {
            "dependent coordinate"
        } else {
            "passive variable"
        };
        let (k, dim) = match kind.name.as_str() {
            "length" => (PoseKind::Length, Dim::LENGTH),
            "angle" => (PoseKind::Angle, Dim::ANGLE),
            "?" => {
                self.bind(name, Value::Error, Origin::Joint);
                return;
            }
            other => {
                self.err(
                    Diagnostic::new(format!("unknown {what} kind `{other}`"), kind.span)
                        .label("expected `length` or `angle`")
                        .hint(
                            "a slide or a translation is `length`, a pivot or a rotation `angle`",
                        ),
                );
                self.bind(name, Value::Error, Origin::Joint);
                return;
            }
        };
        if !self.check_field_name(name, what) {
            return;
        }
        let range = range.and_then(|(lo, hi)| {
            let example = match k {
                PoseKind::Length => "`in 300 mm .. 1200 mm`",
                PoseKind::Angle => "`in -60 deg .. 60 deg`",
            };
            let hint = format!("write the range with units of the variable, e.g. {example}");
            self.constant_range(what, dim, (lo, hi), &hint)
        });
        let index = self.model.implicit.len();
        let before = self.errors.len();
        let origin = if dependent {
            Origin::Pose
        } else {
            Origin::Joint
        };
        self.bind(
            name,
            Value::Scalar(Rc::new(ir::Expr::Implicit(index)), dim),
            origin,
        );
        if self.errors.len() == before {
            let name_text = match chain {
                Some(n) => format!("{}{n}", name.name),
                None => name.name.clone(),
            };
            self.model.implicit.push(ImplicitVar {
                name: name_text,
                kind: k,
                range,
                dependent,
                span: name.span,
            });
        }
    }

    /// `constraint LHS = RHS;`: one equation for scalars, three for vectors, of one dimension.
    pub(super) fn constraint(&mut self, stmt: &ast::Stmt, lhs: &ast::Expr, rhs: &ast::Expr) {
        let (a, b) = (self.eval(lhs), self.eval(rhs));
        let equations: Vec<(ExprPair, Option<usize>)> = match (&a, &b) {
            (Value::Error, _) | (_, Value::Error) => return,
            (Value::Scalar(x, dx), Value::Scalar(y, dy))
                if equatable(*dx, *dy, std::slice::from_ref(y)) =>
            {
                vec![((x.clone(), y.clone(), *dx), None)]
            }
            (Value::Vector(x, dx), Value::Vector(y, dy)) if equatable(*dx, *dy, y) => (0..3)
                .map(|c| ((x[c].clone(), y[c].clone(), *dx), Some(c)))
                .collect(),
            _ => {
                let (ta, tb) = (a.type_name(), b.type_name());
                self.err(
                    Diagnostic::new(
                        format!("a constraint between {ta} and {tb}"),
                        stmt.span,
                    )
                    .label("the two sides differ")
                    .hint("a constraint equates two scalars of one unit (`dot(P - O, n) = 0 m`, `distance(A, B) = L`) or two points (`P = Q`, three equations); frames through their `.origin` and axes (`dot(F.rotation * ez, G.rotation * ex) = 0`)"),
                );
                return;
            }
        };
        for ((x, y, dim), component) in equations {
            let residual = fold::sub(&x, &y);
            if residual.uses_any_joint() {
                self.err(
                    Diagnostic::new("a constraint mentions an actuated joint", stmt.span)
                        .label("depends on an `actuator` variable")
                        .hint("constraints determine passive variables and dependent coordinates from the pose alone; relate an actuator to the pose with its chain's `closure`"),
                );
                return;
            }
            if residual.implicit_unknowns().is_empty() {
                self.err(
                    Diagnostic::new("a constraint with no passive variable or dependent coordinate", stmt.span)
                        .label("relates the pose and constants only")
                        .hint("a constraint determines the `passive` variables or `depends { }` coordinates it mentions; a relation between the declared pose coordinates themselves would make them dependent: move one into `depends { }`"),
                );
                return;
            }
            self.model.constraints.push(Constraint {
                residual,
                dim,
                component,
                span: stmt.span,
            });
        }
    }
}

/// The two sides of one scalar equation and its dimension.
type ExprPair = (ir::ExprRef, ir::ExprRef, Dim);
