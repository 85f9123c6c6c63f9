//! Chains: template expansion over the chain range, and each chain's actuator, joint range,
//! encoder resolution, closure and branch.

use super::Lowerer;
use super::once::OnceOnly;
use super::scope::Origin;
use super::values::{Value, equatable, mentions_a_variable};
use crate::ast::{self, ExprKind, StmtKind};
use crate::diagnostic::{Diagnostic, Span};
use crate::fold;
use crate::ir::{self, ActuatorKind, Branch, Chain, ExprRef};
use crate::units::Dim;
use std::collections::BTreeMap;
use std::rc::Rc;

/// A lowered `closure distance(a, b) = length;`, or a general `closure LHS = RHS;` (then
/// `residual` is `LHS - RHS` and the points and length are zero).
pub(super) struct Closure {
    a: [ExprRef; 3],
    b: [ExprRef; 3],
    length: ExprRef,
    residual: Option<ExprRef>,
    span: Span,
    length_span: Span,
}

/// What a chain body declared so far.
#[derive(Default)]
pub(super) struct ChainParts {
    actuator: Option<(String, ActuatorKind, Span)>,
    limits: Option<(f64, f64)>,
    /// One encoder count (SI), if declared.
    resolution: Option<f64>,
    closure: Option<Closure>,
    branch: Option<(Branch, Span, ast::Ident)>,
    /// `branch where ...`, with the statement's span.
    condition: Option<(ir::BranchCondition, Span)>,
    failed: bool,
}

impl Lowerer<'_> {
    pub(super) fn chains(
        &mut self,
        stmt: &ast::Stmt,
        var: Option<&ast::Ident>,
        range: (f64, f64),
        range_span: Span,
        body: &[ast::Stmt],
    ) {
        let (a, b) = range;
        if a.fract() != 0.0 || b.fract() != 0.0 || a < 1.0 || b < a || b > 64.0 {
            self.err(
                Diagnostic::new(
                    "chain numbers must be whole numbers from 1 to 64, in increasing order",
                    range_span,
                )
                .label("bad chain range")
                .hint("write `chain i in 1..4 { ... }`"),
            );
            return;
        }
        // A sensor restricted to chains outside the template would silently vanish.
        for st in body {
            if let StmtKind::Sensor {
                chains: Some(((lo, hi), span)),
                ..
            } = &st.kind
                && (*lo < a || *hi > b)
            {
                self.err(
                    Diagnostic::new(format!("sensor chains {lo}..{hi} are not all in this template's chains {a}..{b}"), *span)
                        .label("no such chain here")
                        .hint("name chains of this template"),
                );
            }
        }
        for number in (a as usize)..=(b as usize) {
            self.locals = Some(BTreeMap::new());
            if let Some(v) = var {
                self.bind(
                    v,
                    Value::Scalar(fold::num(number as f64), Dim::NONE),
                    Origin::ChainIndex,
                );
            }
            // Report template errors once, not once per expanded chain.
            let before = self.errors.len();
            self.chain(stmt, number, body);
            self.locals = None;
            if self.errors.len() > before {
                break;
            }
        }
    }

    pub(super) fn chain(&mut self, stmt: &ast::Stmt, number: usize, body: &[ast::Stmt]) {
        let mut parts = ChainParts::default();
        let index = self.model.chains.len();
        for s in body {
            self.chain_statement(&mut parts, s, index, number);
        }
        // The branch must name a root of this actuator's equation (checked here, whatever the
        // order of the statements, and even if another statement of the chain failed).
        if !self.branch_fits_actuator(&parts) || parts.failed {
            return;
        }
        self.push_chain(stmt, number, parts);
    }

    /// Lower one statement of chain `number` (0-based index `index`) into `parts`.
    pub(super) fn chain_statement(
        &mut self,
        parts: &mut ChainParts,
        s: &ast::Stmt,
        index: usize,
        number: usize,
    ) {
        match &s.kind {
            StmtKind::Let {
                name,
                value,
                is_body,
            } => self.binding(name, value, *is_body),
            StmtKind::Const { name, value } => self.constant(name, value),
            StmtKind::Actuator {
                name,
                kind,
                range,
                resolution,
            } => {
                self.actuator(parts, s, name, kind, index, number);
                if let Some((lo, hi)) = range {
                    parts.limits = self.joint_range(parts, lo, hi);
                }
                if let Some(e) = resolution {
                    parts.resolution = self.joint_resolution(parts, name, e);
                }
            }
            StmtKind::Closure { lhs, rhs } => self.closure(parts, s, lhs, rhs),
            StmtKind::Passive { name, kind, range } => {
                self.passive(name, kind, range.as_ref(), Some(number))
            }
            StmtKind::Constraint { lhs, rhs } => self.constraint(s, lhs, rhs),
            StmtKind::Branch { which } => self.branch(parts, s, which),
            StmtKind::BranchWhere { condition } => self.branch_where(parts, s, condition),
            StmtKind::Sensor {
                name,
                chains,
                fields,
            } => self.chain_sensor(s, name, chains, fields, number),
            StmtKind::Gravity { .. }
            | StmtKind::Mass { .. }
            | StmtKind::Link { .. }
            | StmtKind::Friction { .. } => {
                let kind = parts.actuator.as_ref().map(|(_, kind, _)| *kind);
                self.inertia_statement(s, Some((index, kind)));
            }
            StmtKind::Error => parts.failed = true,
            _ => {
                self.err(
                    Diagnostic::new("statement not allowed inside a chain", s.span)
                        .label("top-level only")
                        .hint("chains hold let, body, const, actuator, closure, branch, passive, constraint, sensor, mass, link and friction statements"),
                );
            }
        }
    }

    /// Whether the declared branch is a root of the declared actuator's equation (reported if not).
    pub(super) fn branch_fits_actuator(&mut self, parts: &ChainParts) -> bool {
        if let (Some((_, actuator, _)), Some((branch, _, which))) = (&parts.actuator, &parts.branch)
        {
            let fits = matches!(
                (actuator, branch),
                (ActuatorKind::Revolute, Branch::Plus | Branch::Minus)
                    | (ActuatorKind::Prismatic, Branch::Max | Branch::Min)
            );
            if !fits {
                let hint = match actuator {
                    ActuatorKind::Revolute => {
                        "a revolute actuator takes `branch +;` or `branch -;`"
                    }
                    ActuatorKind::Prismatic => {
                        "a prismatic actuator takes `branch max;` or `branch min;`"
                    }
                };
                self.err(
                    Diagnostic::new(
                        format!("branch `{}` does not fit the actuator", which.name),
                        which.span,
                    )
                    .label("wrong kind of branch")
                    .hint(hint),
                );
                return false;
            }
        }
        true
    }

    /// Check the chain declared all it needs and add it to the model.
    pub(super) fn push_chain(&mut self, stmt: &ast::Stmt, number: usize, parts: ChainParts) {
        let header = Span::new(stmt.span.start, stmt.span.start + 5);
        let Some((joint_name, actuator, actuator_span)) = parts.actuator else {
            self.err(
                Diagnostic::new(format!("chain {number} has no actuator"), header)
                    .label("no `actuator` statement")
                    .hint("declare the joint variable: `actuator q revolute;`"),
            );
            return;
        };
        let Some(closure) = parts.closure else {
            self.err(
                Diagnostic::new(format!("chain {number} has no closure"), header)
                    .label("no `closure` statement")
                    .hint("connect it to the platform: `closure distance(A, B) = L;`"),
            );
            return;
        };
        // `branch where`: the first root until the code generator decides (see `ir::Chain`).
        let first_root = match actuator {
            ActuatorKind::Revolute => Branch::Plus,
            ActuatorKind::Prismatic => Branch::Max,
        };
        let (condition, declared) = match parts.condition {
            Some((c, span)) => (Some(c), Some((first_root, span))),
            None => (None, parts.branch.map(|(b, span, _)| (b, span))),
        };
        let Some((branch, branch_span)) = declared else {
            let hint = match actuator {
                ActuatorKind::Revolute => {
                    "add `branch where CONDITION;` (e.g. `branch where dot(cross(B - P, A - P), u) > 0;`) or `branch +;` / `branch -;` (which root of a cos q + b sin q = c)"
                }
                ActuatorKind::Prismatic => {
                    "add `branch max;` or `branch min;` (which root of the quadratic)"
                }
            };
            self.err(
                Diagnostic::new(
                    format!("chain {number} declares no IKM branch"),
                    actuator_span,
                )
                .label("its closure has two roots")
                .hint(hint),
            );
            return;
        };
        self.model.chains.push(Chain {
            number,
            joint_name,
            actuator,
            actuator_span,
            limits: parts.limits,
            joint_resolution: parts.resolution,
            closure_a: closure.a,
            closure_b: closure.b,
            closure_length: closure.length,
            closure_residual: closure.residual,
            closure_span: closure.span,
            closure_length_span: closure.length_span,
            branch,
            branch_span,
            branch_condition: condition,
        });
    }

    pub(super) fn actuator(
        &mut self,
        parts: &mut ChainParts,
        s: &ast::Stmt,
        name: &ast::Ident,
        kind: &ast::Ident,
        index: usize,
        number: usize,
    ) {
        if self.repeated(parts.actuator.is_some(), OnceOnly::Actuator, s.span) {
            return;
        }
        if !self.check_field_name(name, "joint") {
            parts.failed = true;
            return;
        }
        let (k, dim) = match kind.name.as_str() {
            "revolute" => (ActuatorKind::Revolute, Dim::ANGLE),
            "prismatic" => (ActuatorKind::Prismatic, Dim::LENGTH),
            other => {
                self.err(
                    Diagnostic::new(format!("unknown actuator kind `{other}`"), kind.span)
                        .label("expected `revolute` or `prismatic`")
                        .hint("a motor turning an arm is `revolute`, a linear axis or a leg is `prismatic`"),
                );
                self.bind(name, Value::Error, Origin::Joint);
                parts.failed = true;
                return;
            }
        };
        self.bind(
            name,
            Value::Scalar(Rc::new(ir::Expr::Joint(index)), dim),
            Origin::Joint,
        );
        parts.actuator = Some((format!("{}{number}", name.name), k, s.span));
    }

    /// `in LO .. HI`: constants of the joint's dimension, LO < HI.
    pub(super) fn joint_range(
        &mut self,
        parts: &ChainParts,
        lo: &ast::Expr,
        hi: &ast::Expr,
    ) -> Option<(f64, f64)> {
        let (_, kind, _) = parts.actuator.as_ref()?;
        let dim = match kind {
            ActuatorKind::Revolute => Dim::ANGLE,
            ActuatorKind::Prismatic => Dim::LENGTH,
        };
        self.constant_range(
            "joint",
            dim,
            (lo, hi),
            "write the range with units of the joint, e.g. `in 600 mm .. 1000 mm` or `in -90 deg .. 90 deg`",
        )
    }

    /// `resolution E` of the actuator `name`: one encoder count in SI, a positive finite
    /// constant of the joint's dimension; `None` if it is wrong (reported).
    pub(super) fn joint_resolution(
        &mut self,
        parts: &ChainParts,
        name: &ast::Ident,
        e: &ast::Expr,
    ) -> Option<f64> {
        let (_, kind, _) = parts.actuator.as_ref()?;
        let (dim, is, example) = match kind {
            ActuatorKind::Revolute => (Dim::ANGLE, "an angle", "`resolution 360 deg / 4096`"),
            ActuatorKind::Prismatic => (Dim::LENGTH, "a length", "`resolution 0.01 mm`"),
        };
        let joint = format!("{} joint `{}` is {is}", kind_word(*kind), name.name);
        let problem = match self.eval(e) {
            Value::Error => return None,
            Value::Scalar(v, d) if d == dim => match fold::as_num(&v) {
                Some(x) if x.is_finite() && x > 0.0 => return Some(x),
                Some(x) if x.is_finite() => {
                    Diagnostic::new("actuator resolution must be positive", e.span)
                        .label(if x == 0.0 { "zero" } else { "negative" })
                        .hint(format!("give one count of the joint's encoder, e.g. {example}"))
                }
                // Numbers only, yet not folded: the product overflowed.
                Some(_) | None if !mentions_a_variable(&v) => {
                    Diagnostic::new("actuator resolution is not finite", e.span)
                        .label("not a finite number")
                        .hint(format!("give one count of the joint's encoder, e.g. {example}"))
                }
                _ => Diagnostic::new("actuator resolution must be a constant number", e.span)
                    .label("depends on the pose, a joint or a parameter")
                    .hint(format!(
                        "write a number with the joint's unit, e.g. {example} (constants may be used)"
                    )),
            },
            Value::Scalar(_, d) => Diagnostic::new(
                format!("actuator resolution is {d} but the {joint}"),
                e.span,
            )
            .label("unit does not match")
            .hint(if d == Dim::NONE {
                format!(
                    "write it with the joint's unit (a plain number is not taken as rad or m), e.g. {example}"
                )
            } else {
                format!("give one count of the joint's encoder in the joint's unit, e.g. {example}")
            }),
            other => Diagnostic::new(
                format!(
                    "actuator resolution is {}, expected a constant {dim}",
                    other.type_name()
                ),
                e.span,
            )
            .label("not a scalar")
            .hint(format!("give one count of the joint's encoder, e.g. {example}")),
        };
        self.err(problem);
        None
    }

    pub(super) fn closure(
        &mut self,
        parts: &mut ChainParts,
        s: &ast::Stmt,
        lhs: &ast::Expr,
        rhs: &ast::Expr,
    ) {
        if self.repeated(parts.closure.is_some(), OnceOnly::Closure, s.span) {
            return;
        }
        let args = match &lhs.kind {
            ExprKind::Call(f, args) if f.name == "distance" && args.len() == 2 => args,
            // Any other scalar equation: a point on a plane, a dot product, a revolute axis.
            _ => return self.general_closure(parts, s, lhs, rhs),
        };
        let a = self.point(&args[0]);
        let b = self.point(&args[1]);
        let len = self.eval(rhs);
        let len = match len {
            Value::Scalar(e, Dim::LENGTH) => Some(e),
            Value::Error => None,
            other => {
                let t = other.type_name();
                self.err(
                    Diagnostic::new(format!("closure length is {t}"), rhs.span)
                        .label("expected a length")
                        .hint(
                            "the distance between two points is a length, e.g. `L[i]` or `550 mm`",
                        ),
                );
                None
            }
        };
        let (Some(a), Some(b), Some(len)) = (a, b, len) else {
            parts.failed = true;
            return;
        };
        parts.closure = Some(Closure {
            a,
            b,
            length: len,
            residual: None,
            span: s.span,
            length_span: rhs.span,
        });
    }

    /// `closure LHS = RHS;` between two scalars of one unit (or a scalar and a bare zero).
    fn general_closure(
        &mut self,
        parts: &mut ChainParts,
        s: &ast::Stmt,
        lhs: &ast::Expr,
        rhs: &ast::Expr,
    ) {
        let (l, r) = (self.eval(lhs), self.eval(rhs));
        let residual = match (&l, &r) {
            (Value::Error, _) | (_, Value::Error) => None,
            (Value::Scalar(a, da), Value::Scalar(b, db))
                if equatable(*da, *db, std::slice::from_ref(b)) =>
            {
                Some(fold::sub(a, b))
            }
            _ => {
                let (ta, tb) = (l.type_name(), r.type_name());
                self.err(
                    Diagnostic::new(format!("a closure between {ta} and {tb}"), s.span)
                        .label("expected two scalars of one unit")
                        .hint("a closure is `distance(A, B) = L` or a scalar equation: `dot(P - O, n) = q` (a point on a moving plane), `dot(P - O, [-sin(q), cos(q), 0]) = 0 m` (on a turning line)"),
                );
                None
            }
        };
        let Some(residual) = residual else {
            parts.failed = true;
            return;
        };
        let zero = fold::num(0.0);
        let origin = [zero.clone(), zero.clone(), zero.clone()];
        parts.closure = Some(Closure {
            a: origin.clone(),
            b: origin,
            length: zero,
            residual: Some(residual),
            span: s.span,
            length_span: rhs.span,
        });
    }

    pub(super) fn branch(&mut self, parts: &mut ChainParts, s: &ast::Stmt, which: &ast::Ident) {
        let b = match which.name.as_str() {
            "+" => Branch::Plus,
            "-" => Branch::Minus,
            "max" => Branch::Max,
            "min" => Branch::Min,
            other => {
                self.err(
                    Diagnostic::new(format!("unknown branch `{other}`"), which.span)
                        .label("not a branch")
                        .hint("revolute: `+` or `-`; prismatic: `max` or `min`"),
                );
                parts.failed = true;
                return;
            }
        };
        let declared = parts.branch.is_some() || parts.condition.is_some();
        if self.repeated(declared, OnceOnly::Branch, s.span) {
            return;
        }
        parts.branch = Some((b, s.span, which.clone()));
    }

    /// `branch where CONDITION;`: the root is chosen by the condition (see `lower::checks`).
    pub(super) fn branch_where(
        &mut self,
        parts: &mut ChainParts,
        s: &ast::Stmt,
        condition: &ast::Condition,
    ) {
        let declared = parts.branch.is_some() || parts.condition.is_some();
        if self.repeated(declared, OnceOnly::Branch, s.span) {
            return;
        }
        match self.branch_condition(condition) {
            Some(c) => parts.condition = Some((c, s.span)),
            None => parts.failed = true,
        }
    }
}

/// `revolute` or `prismatic`, as written in a model file.
fn kind_word(kind: ActuatorKind) -> &'static str {
    match kind {
        ActuatorKind::Revolute => "revolute",
        ActuatorKind::Prismatic => "prismatic",
    }
}
