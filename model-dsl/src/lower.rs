//! Stage 3: syntax tree -> IR. Resolves names, expands chain templates, checks types and
//! dimensions, converts to SI and splits vectors, rotations and frames into scalar expressions.
//! Errors are collected; a failed sub-expression becomes `Value::Error`, which is silent
//! downstream so one mistake gives one message.

use crate::ast::{self, BinOp, ExprKind, StmtKind};
use crate::diagnostic::{Diagnostic, Span};
use crate::fold;
use crate::ir::{self, ActuatorKind, Branch, Chain, E, Model, Param, PoseKind, PoseVar, Sensor};
use crate::units::{self, Dim};
use std::collections::BTreeMap;
use std::rc::Rc;

/// A rotation as a product of elementary rotations, kept factored so that rotations about the
/// same axis merge (and cancel) before anything is expanded.
#[derive(Clone, Debug)]
struct Rotation(Vec<([f64; 3], E)>);

#[derive(Clone, Debug)]
enum Value {
    Scalar(E, Dim),
    Vector([E; 3], Dim),
    Rotation(Rotation),
    Frame {
        origin: [E; 3],
        rot: Rotation,
        angle: Option<E>,
    },
    Array(Vec<Value>),
    Error,
}

impl Value {
    fn type_name(&self) -> String {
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

#[derive(Clone, Debug)]
enum Origin {
    Builtin,
    Pose,
    Param,
    Const,
    Let,
    ChainIndex,
    Joint,
}

#[derive(Clone, Debug)]
struct Binding {
    value: Value,
    origin: Origin,
    span: Span,
}

const FUNCTIONS: [&str; 15] = [
    "sin", "cos", "tan", "asin", "acos", "atan2", "sqrt", "dot", "cross", "norm", "rot_x", "rot_y",
    "rot_z", "frame", "pivot",
];

/// Lower a parsed file. Returns the model only when no error was found.
pub fn lower(file: &ast::File, errors: &mut Vec<Diagnostic>) -> Option<Model> {
    let before = errors.len();
    let mut cx = Lowerer {
        errors,
        globals: BTreeMap::new(),
        locals: None,
        model: empty_model(),
        decl: Decls::default(),
    };
    cx.builtins();
    for stmt in &file.stmts {
        cx.top_stmt(stmt);
    }
    cx.finish();
    let Lowerer {
        model,
        decl,
        errors,
        ..
    } = cx;
    // Whole-model rules only make sense on a model that parsed and lowered cleanly.
    if errors.is_empty() {
        crate::validate::validate(&model, &decl, errors);
    }
    (errors.len() == before).then_some(model)
}

/// Declarations seen while lowering, for the validation rules.
#[derive(Debug, Default)]
pub struct Decls {
    /// `robot` statement span.
    pub robot: Option<Span>,
    /// `pose` statement span.
    pub pose: Option<Span>,
    /// Chains that failed to lower completely (their numbers), so validation does not pile on.
    pub broken_chains: usize,
    /// Chain header spans by chain number.
    pub chain_spans: Vec<(usize, Span)>,
    /// Closure length expressions that must be positive: (nominal value, span).
    pub lengths: Vec<(f64, Span)>,
}

fn empty_model() -> Model {
    Model {
        name: String::new(),
        description: None,
        pose: Vec::new(),
        params: Vec::new(),
        param_slots: 0,
        chains: Vec::new(),
        sensors: Vec::new(),
    }
}

struct Lowerer<'e> {
    errors: &'e mut Vec<Diagnostic>,
    globals: BTreeMap<String, Binding>,
    locals: Option<BTreeMap<String, Binding>>,
    model: Model,
    decl: Decls,
}

/// What a chain body declared so far.
#[derive(Default)]
struct ChainParts {
    actuator: Option<(String, ActuatorKind, Span)>,
    limits: Option<(f64, f64)>,
    closure: Option<([E; 3], [E; 3], E, Span)>,
    branch: Option<(Branch, Span, ast::Ident)>,
    failed: bool,
}

impl Lowerer<'_> {
    fn err(&mut self, d: Diagnostic) {
        self.errors.push(d);
    }

    fn builtins(&mut self) {
        let z = fold::num(0.0);
        let o = fold::num(1.0);
        let mut put = |name: &str, value: Value| {
            self.globals.insert(
                name.into(),
                Binding {
                    value,
                    origin: Origin::Builtin,
                    span: Span::default(),
                },
            );
        };
        put(
            "pi",
            Value::Scalar(fold::num(std::f64::consts::PI), Dim::NONE),
        );
        put(
            "ex",
            Value::Vector([o.clone(), z.clone(), z.clone()], Dim::NONE),
        );
        put(
            "ey",
            Value::Vector([z.clone(), o.clone(), z.clone()], Dim::NONE),
        );
        put("ez", Value::Vector([z.clone(), z, o], Dim::NONE));
        put("identity", Value::Rotation(Rotation(Vec::new())));
    }

    fn lookup(&self, name: &str) -> Option<&Binding> {
        self.locals
            .as_ref()
            .and_then(|l| l.get(name))
            .or_else(|| self.globals.get(name))
    }

    fn all_names(&self) -> Vec<String> {
        let mut v: Vec<String> = self.globals.keys().cloned().collect();
        if let Some(l) = &self.locals {
            v.extend(l.keys().cloned());
        }
        v
    }

    /// Names that become Rust fields or functions (pose, parameters, joints, sensors) must be
    /// Rust identifiers.
    fn check_field_name(&mut self, name: &ast::Ident, what: &str) -> bool {
        if is_rust_ident(&name.name) && !name.name.starts_with("__") {
            return true;
        }
        self.err(
            Diagnostic::new(
                format!("{what} name `{}` cannot be a Rust field name", name.name),
                name.span,
            )
            .label("reserved word or invalid identifier")
            .hint("it becomes a field of the generated Rust types; pick another name"),
        );
        false
    }

    /// Bind a name, refusing duplicates and shadowing of pose variables and builtins.
    fn bind(&mut self, name: &ast::Ident, value: Value, origin: Origin) {
        if let Some(prev) = self.lookup(&name.name) {
            let (what, hint) = match prev.origin {
                Origin::Pose => (
                    "shadows the pose variable",
                    "pose variables cannot be redefined; pick another name",
                ),
                Origin::Builtin => (
                    "shadows the built-in",
                    "built-in names (pi, ex, ey, ez, identity) are reserved",
                ),
                Origin::ChainIndex => ("shadows the chain index", "pick another name"),
                _ => (
                    "is already declared",
                    "each name is declared once; rename one of them",
                ),
            };
            let mut d = Diagnostic::new(format!("`{}` {what}", name.name), name.span)
                .label("declared again here");
            if prev.span != Span::default() {
                d = d.hint(format!(
                    "{hint} (first declared at byte {})",
                    prev.span.start
                ));
            } else {
                d = d.hint(hint);
            }
            self.err(d);
            return;
        }
        if FUNCTIONS.contains(&name.name.as_str()) || name.name == "distance" {
            self.err(
                Diagnostic::new(format!("`{}` is a built-in function", name.name), name.span)
                    .label("reserved name")
                    .hint("pick another name"),
            );
            return;
        }
        let b = Binding {
            value,
            origin,
            span: name.span,
        };
        match &mut self.locals {
            Some(l) => l.insert(name.name.clone(), b),
            None => self.globals.insert(name.name.clone(), b),
        };
    }

    fn top_stmt(&mut self, stmt: &ast::Stmt) {
        match &stmt.kind {
            StmtKind::Robot { name, description } => {
                if self.decl.robot.is_some() {
                    self.err(
                        Diagnostic::new("second `robot` statement", stmt.span)
                            .label("the robot is already named")
                            .hint("a model file declares one robot"),
                    );
                    return;
                }
                self.decl.robot = Some(stmt.span);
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
            StmtKind::Pose { vars } => self.pose(stmt.span, vars),
            StmtKind::Param { name, len, value } => self.param(stmt, name, *len, value),
            StmtKind::Const { name, value } => self.constant(name, value),
            StmtKind::Let {
                name,
                value,
                is_body,
            } => self.binding(name, value, *is_body),
            StmtKind::Chain {
                var,
                range,
                range_span,
                body,
            } => self.chains(stmt, var.as_ref(), *range, *range_span, body),
            StmtKind::Sensor {
                name,
                chains,
                fields,
            } => {
                if let Some((_, span)) = chains {
                    self.err(
                        Diagnostic::new("`in` chains on a sensor outside a chain", *span)
                            .label("only inside a chain template")
                            .hint("move the sensor into the chain template, or drop `in ...`"),
                    );
                }
                self.sensor(stmt, name, fields, None)
            }
            StmtKind::Actuator { .. } | StmtKind::Closure { .. } | StmtKind::Branch { .. } => {
                let word = match &stmt.kind {
                    StmtKind::Actuator { .. } => "actuator",
                    StmtKind::Closure { .. } => "closure",
                    _ => "branch",
                };
                self.err(
                    Diagnostic::new(format!("`{word}` outside a chain"), stmt.span)
                        .label("only allowed inside `chain { }`")
                        .hint("move it into the chain it belongs to"),
                );
            }
            StmtKind::Error => {}
        }
    }

    /// `const NAME = VALUE;`: the value must not depend on the pose, joints or parameters.
    fn constant(&mut self, name: &ast::Ident, value: &ast::Expr) {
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

    fn pose(&mut self, span: Span, vars: &[(ast::Ident, ast::Ident)]) {
        if self.decl.pose.is_some() {
            self.err(
                Diagnostic::new("second `pose` block", span)
                    .label("pose already declared")
                    .hint("declare every pose variable in one `pose { }`"),
            );
            return;
        }
        self.decl.pose = Some(span);
        for (name, kind) in vars {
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
                    span: name.span,
                });
            }
        }
    }

    /// Declare a parameter; if that fails, its name is still declared (as an error value) so
    /// uses of it are not reported again.
    fn param(
        &mut self,
        stmt: &ast::Stmt,
        name: &ast::Ident,
        len: Option<(f64, Span)>,
        value: &ast::Expr,
    ) {
        let before = self.errors.len();
        self.param_inner(stmt, name, len, value);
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
    ) {
        if !self.check_field_name(name, "parameter") {
            return;
        }
        let v = self.eval(value);
        if matches!(v, Value::Error) {
            self.bind(name, Value::Error, Origin::Param);
            return;
        }
        let len = match len {
            Some((n, span)) => {
                if n.fract() != 0.0 || !(1.0..=64.0).contains(&n) {
                    self.err(
                        Diagnostic::new(
                            format!("array length `{n}` is not a whole number from 1 to 64"),
                            span,
                        )
                        .label("bad length")
                        .hint("give the number of chains, e.g. `param l[4] = 300 mm;`"),
                    );
                    self.bind(name, Value::Error, Origin::Param);
                    return;
                }
                Some(n as usize)
            }
            None => None,
        };
        let scalars: Vec<(E, Dim)> = match (&v, len) {
            (Value::Scalar(e, d), None) => vec![(e.clone(), *d)],
            (Value::Scalar(e, d), Some(n)) => vec![(e.clone(), *d); n],
            (Value::Array(items), Some(n)) if items.len() == n => {
                let mut out = Vec::new();
                for it in items {
                    match it {
                        Value::Scalar(e, d) => out.push((e.clone(), *d)),
                        other => {
                            let t = other.type_name();
                            self.err(
                                Diagnostic::new(
                                    format!("parameter `{}` holds {t}", name.name),
                                    value.span,
                                )
                                .label("expected scalars")
                                .hint("parameters are scalars or arrays of scalars"),
                            );
                            return;
                        }
                    }
                }
                out
            }
            (Value::Vector(c, d), Some(3)) => c.iter().map(|e| (e.clone(), *d)).collect(),
            (Value::Array(items), Some(n)) => {
                self.err(
                    Diagnostic::new(
                        format!(
                            "parameter `{}` has {} values but is declared with {n}",
                            name.name,
                            items.len()
                        ),
                        value.span,
                    )
                    .label("wrong number of values")
                    .hint(format!("give one value (used for all) or exactly {n}")),
                );
                return;
            }
            (Value::Vector(..), Some(n)) => {
                self.err(
                    Diagnostic::new(
                        format!(
                            "parameter `{}` has 3 values but is declared with {n}",
                            name.name
                        ),
                        value.span,
                    )
                    .label("wrong number of values")
                    .hint(format!("give one value (used for all) or exactly {n}")),
                );
                return;
            }
            (other, _) => {
                let t = other.type_name();
                self.err(
                    Diagnostic::new(
                        format!("parameter `{}` must be a scalar, found {t}", name.name),
                        value.span,
                    )
                    .label("not a scalar")
                    .hint("declare per-chain values as `param l[4] = [..];`"),
                );
                return;
            }
        };
        let dim = scalars[0].1;
        let mut nominal = Vec::new();
        for (e, d) in &scalars {
            if *d != dim {
                self.err(
                    Diagnostic::new(
                        format!("values of `{}` mix {dim} and {d}", name.name),
                        value.span,
                    )
                    .label("one dimension per parameter")
                    .hint("give every value the same unit kind"),
                );
                return;
            }
            match fold::as_num(e) {
                Some(x) => nominal.push(x),
                None => {
                    self.err(
                        Diagnostic::new(format!("nominal value of `{}` is not a constant", name.name), value.span)
                            .label("depends on the pose or on other parameters")
                            .hint("nominal values are numbers with units; derive other quantities with `let`"),
                    );
                    return;
                }
            }
        }
        let first_slot = self.model.param_slots;
        let slots: Vec<Value> = (0..nominal.len())
            .map(|k| Value::Scalar(Rc::new(ir::Expr::Param(first_slot + k)), dim))
            .collect();
        let bound = if len.is_some() {
            Value::Array(slots)
        } else {
            slots.into_iter().next().unwrap_or(Value::Error)
        };
        let before = self.errors.len();
        self.bind(name, bound, Origin::Param);
        if self.errors.len() == before {
            self.model.param_slots += nominal.len();
            self.model.params.push(Param {
                name: name.name.clone(),
                doc: stmt.doc.clone(),
                dim,
                len,
                nominal,
                first_slot,
                span: name.span,
            });
        }
    }

    fn binding(&mut self, name: &ast::Ident, value: &ast::Expr, is_body: bool) {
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
        self.bind(name, v, Origin::Let);
    }

    fn chains(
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
            self.decl.broken_chains += 1;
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
            if self.errors.len() > before {
                self.locals = None;
                self.decl.broken_chains += 1;
                break;
            }
            self.locals = None;
        }
        self.decl.chain_spans.push((a as usize, stmt.span));
    }

    fn chain(&mut self, stmt: &ast::Stmt, number: usize, body: &[ast::Stmt]) {
        let mut parts = ChainParts::default();
        let index = self.model.chains.len();
        for s in body {
            match &s.kind {
                StmtKind::Let {
                    name,
                    value,
                    is_body,
                } => self.binding(name, value, *is_body),
                StmtKind::Const { name, value } => self.constant(name, value),
                StmtKind::Actuator { name, kind, range } => {
                    self.actuator(&mut parts, s, name, kind, index, number);
                    if let Some((lo, hi)) = range {
                        parts.limits = self.joint_range(&parts, lo, hi);
                    }
                }
                StmtKind::Closure { lhs, rhs } => self.closure(&mut parts, s, lhs, rhs),
                StmtKind::Branch { which } => self.branch(&mut parts, s, which),
                StmtKind::Sensor {
                    name,
                    chains,
                    fields,
                } => {
                    let on_this_chain = match chains {
                        Some(((a, b), span)) => {
                            if a.fract() != 0.0 || b.fract() != 0.0 || b < a {
                                self.err(
                                    Diagnostic::new(
                                        "sensor chains must be whole numbers in increasing order",
                                        *span,
                                    )
                                    .label("bad chain range")
                                    .hint("write `sensor s in 1 { ... }` or `in 1..2`"),
                                );
                                false
                            } else {
                                (*a..=*b).contains(&(number as f64))
                            }
                        }
                        None => true,
                    };
                    if on_this_chain {
                        self.sensor(s, name, fields, Some(number));
                    }
                }
                StmtKind::Error => parts.failed = true,
                _ => {
                    self.err(
                        Diagnostic::new("statement not allowed inside a chain", s.span)
                            .label("top-level only")
                            .hint("chains hold let, body, const, actuator, closure, branch and sensor statements"),
                    );
                }
            }
        }
        // The branch must name a root of this actuator's equation (checked here, whatever the
        // order of the statements, and even if another statement of the chain failed).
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
                return;
            }
        }
        if parts.failed {
            return;
        }
        let header = Span::new(stmt.span.start, stmt.span.start + 5);
        let Some((joint_name, actuator, actuator_span)) = parts.actuator else {
            self.err(
                Diagnostic::new(format!("chain {number} has no actuator"), header)
                    .label("no `actuator` statement")
                    .hint("declare the joint variable: `actuator q revolute;`"),
            );
            return;
        };
        let Some((closure_a, closure_b, closure_length, closure_span)) = parts.closure else {
            self.err(
                Diagnostic::new(format!("chain {number} has no closure"), header)
                    .label("no `closure` statement")
                    .hint("connect it to the platform: `closure distance(A, B) = L;`"),
            );
            return;
        };
        let Some((branch, branch_span, _)) = parts.branch else {
            let hint = match actuator {
                ActuatorKind::Revolute => {
                    "add `branch +;` or `branch -;` (which root of a cos q + b sin q = c)"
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
            closure_a,
            closure_b,
            closure_length,
            closure_span,
            branch,
            branch_span,
        });
    }

    fn actuator(
        &mut self,
        parts: &mut ChainParts,
        s: &ast::Stmt,
        name: &ast::Ident,
        kind: &ast::Ident,
        index: usize,
        number: usize,
    ) {
        if parts.actuator.is_some() {
            self.err(
                Diagnostic::new("second actuator in one chain", s.span)
                    .label("a chain has one actuated joint")
                    .hint("split it into two chains"),
            );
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
    fn joint_range(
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
        let mut bound = |e: &ast::Expr| -> Option<f64> {
            match self.eval(e) {
                Value::Scalar(v, d) if d == dim && fold::as_num(&v).is_some() => fold::as_num(&v),
                Value::Error => None,
                other => {
                    let t = other.type_name();
                    self.err(
                        Diagnostic::new(format!("joint range bound is {t}, expected a constant {dim}"), e.span)
                            .label("bad bound")
                            .hint("write the range with units of the joint, e.g. `in 600 mm .. 1000 mm` or `in -90 deg .. 90 deg`"),
                    );
                    None
                }
            }
        };
        let (l, h) = (bound(lo)?, bound(hi)?);
        if l >= h {
            self.err(
                Diagnostic::new("empty joint range", lo.span.to(hi.span))
                    .label("the lower bound is not below the upper one")
                    .hint("write `in LOW .. HIGH` with LOW < HIGH"),
            );
            return None;
        }
        Some((l, h))
    }

    fn closure(&mut self, parts: &mut ChainParts, s: &ast::Stmt, lhs: &ast::Expr, rhs: &ast::Expr) {
        if parts.closure.is_some() {
            self.err(
                Diagnostic::new("second closure in one chain", s.span)
                    .label("one closure equation per chain")
                    .hint("each chain closes with one distance constraint"),
            );
            return;
        }
        let ExprKind::Call(f, args) = &lhs.kind else {
            self.err(
                Diagnostic::new("a closure must be a distance", lhs.span)
                    .label("expected `distance(A, B)`")
                    .hint("write `closure distance(A, B) = L;`"),
            );
            parts.failed = true;
            return;
        };
        if f.name != "distance" || args.len() != 2 {
            self.err(
                Diagnostic::new("a closure must be a distance between two points", lhs.span)
                    .label("expected `distance(A, B)`")
                    .hint("write `closure distance(A, B) = L;`"),
            );
            parts.failed = true;
            return;
        }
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
        if let Some(v) = self.nominal_of(&len) {
            self.decl.lengths.push((v, rhs.span));
        }
        parts.closure = Some((a, b, len, s.span));
    }

    /// Nominal value of an expression of parameters only, if it has no pose or joint.
    fn nominal_of(&self, e: &E) -> Option<f64> {
        if e.uses_pose() || e.uses_any_joint() {
            return None;
        }
        let params = &self.model.params;
        eval_nominal(e, &|slot| {
            params
                .iter()
                .find(|p| slot >= p.first_slot && slot < p.first_slot + p.nominal.len())
                .map(|p| p.nominal[slot - p.first_slot])
        })
    }

    fn point(&mut self, e: &ast::Expr) -> Option<[E; 3]> {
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

    fn branch(&mut self, parts: &mut ChainParts, s: &ast::Stmt, which: &ast::Ident) {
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
        if parts.branch.is_some() {
            self.err(
                Diagnostic::new("second branch in one chain", s.span)
                    .label("already declared")
                    .hint("keep one `branch` statement"),
            );
            return;
        }
        parts.branch = Some((b, s.span, which.clone()));
    }

    fn sensor(
        &mut self,
        stmt: &ast::Stmt,
        name: &ast::Ident,
        fields: &[(ast::Ident, ast::Expr)],
        chain: Option<usize>,
    ) {
        if !self.check_field_name(name, "sensor") {
            return;
        }
        let full = match chain {
            Some(n) => format!("{}{n}", name.name),
            None => name.name.clone(),
        };
        if self.model.sensors.iter().any(|s| s.name == full) {
            self.err(
                Diagnostic::new(format!("sensor `{full}` is already declared"), name.span)
                    .label("duplicate sensor")
                    .hint("give each sensor its own name"),
            );
            return;
        }
        let mut measured: Option<(E, Dim)> = None;
        let mut ratio = 1.0;
        let mut resolution: Option<(f64, Dim, Span)> = None;
        let mut weight = 1.0;
        let mut ok = true;
        let mut seen: Vec<&str> = Vec::new();
        for (field, value) in fields {
            if seen.contains(&field.name.as_str()) {
                self.err(
                    Diagnostic::new(
                        format!("sensor field `{}` given twice", field.name),
                        field.span,
                    )
                    .label("duplicate field")
                    .hint("keep one"),
                );
                ok = false;
                continue;
            }
            seen.push(&field.name);
            let v = self.eval(value);
            if matches!(v, Value::Error) {
                ok = false;
                continue;
            }
            match field.name.as_str() {
                "measures" => match v {
                    Value::Scalar(e, d) => measured = Some((e, d)),
                    other => {
                        let t = other.type_name();
                        self.err(
                            Diagnostic::new(
                                format!("a sensor measures a scalar, found {t}"),
                                value.span,
                            )
                            .label("expected a scalar")
                            .hint("measure one component, e.g. `dot(D, ez)` or `norm(A - B)`"),
                        );
                        ok = false;
                    }
                },
                "ratio" | "resolution" | "weight" => {
                    let Some((x, d)) = self.constant_scalar(&v, value.span, &field.name) else {
                        ok = false;
                        continue;
                    };
                    match field.name.as_str() {
                        "ratio" => {
                            if d != Dim::NONE {
                                self.err(Diagnostic::new(format!("ratio has dimension {d}"), value.span).label("expected a plain number").hint("an amplification ratio is dimensionless, e.g. `ratio 4;`"));
                                ok = false;
                            } else if x == 0.0 {
                                self.err(Diagnostic::new("ratio is zero", value.span).label("the reading would not move").hint("give the amplification from the measured quantity to the reading, e.g. `ratio 4;`"));
                                ok = false;
                            }
                            ratio = x;
                        }
                        "resolution" => {
                            if x <= 0.0 {
                                self.err(Diagnostic::new("resolution must be positive", value.span).label("zero or negative").hint("give one count of the reading, e.g. `resolution 360 deg / 14400;`"));
                                ok = false;
                            }
                            resolution = Some((x, d, value.span));
                        }
                        _ => {
                            if d != Dim::NONE || x <= 0.0 {
                                self.err(
                                    Diagnostic::new("weight must be a positive number", value.span)
                                        .label("bad weight")
                                        .hint("weights are dimensionless and positive (default 1)"),
                                );
                                ok = false;
                            }
                            weight = x;
                        }
                    }
                }
                other => {
                    self.err(
                        Diagnostic::new(format!("unknown sensor field `{other}`"), field.span)
                            .label("not a sensor field")
                            .hint("sensor fields are measures, ratio, resolution and weight"),
                    );
                    ok = false;
                }
            }
        }
        if !ok {
            return;
        }
        let Some((measured, dim)) = measured else {
            self.err(
                Diagnostic::new(format!("sensor `{full}` measures nothing"), name.span)
                    .label("no `measures` field")
                    .hint("say what it reads: `measures theta;`"),
            );
            return;
        };
        let Some(resolution) = resolution else {
            self.err(
                Diagnostic::new(format!("sensor `{full}` has no resolution"), name.span)
                    .label("no `resolution` field")
                    .hint("give one count of the reading: `resolution 360 deg / 14400;`"),
            );
            return;
        };
        let (resolution, res_dim, res_span) = resolution;
        if res_dim != dim && res_dim != Dim::NONE {
            self.err(
                Diagnostic::new(
                    format!("resolution is {res_dim} but the sensor measures {dim}"),
                    res_span,
                )
                .label("unit does not match")
                .hint("the resolution is in the reading's unit"),
            );
            return;
        }
        if !measured.uses_pose() && !measured.uses_any_joint() {
            self.err(
                Diagnostic::new(format!("sensor `{full}` depends on nothing"), name.span)
                    .label("its reading is a constant")
                    .hint(
                        "a sensor measures an expression of the pose, the joints or passive joints",
                    ),
            );
            return;
        }
        self.model.sensors.push(Sensor {
            name: full,
            doc: stmt.doc.clone(),
            measured,
            dim,
            ratio,
            resolution,
            weight,
            span: name.span,
        });
    }

    fn constant_scalar(&mut self, v: &Value, span: Span, what: &str) -> Option<(f64, Dim)> {
        if let Value::Scalar(e, d) = v
            && let Some(x) = fold::as_num(e)
        {
            return Some((x, *d));
        }
        self.err(
            Diagnostic::new(format!("sensor {what} must be a constant number"), span)
                .label("not a constant")
                .hint("write a number with its unit, e.g. `0.025 deg`"),
        );
        None
    }

    fn finish(&mut self) {
        if self.decl.robot.is_none() {
            self.err(
                Diagnostic::new("the model does not name its robot", Span::new(0, 0))
                    .label("no `robot` statement")
                    .hint("start the file with `robot NAME;`"),
            );
        }
        if self.decl.pose.is_none() {
            self.err(
                Diagnostic::new("the model declares no pose", Span::new(0, 0))
                    .label("no `pose` block")
                    .hint("declare the platform pose: `pose { x: length; y: length; z: length; }`"),
            );
        }
    }

    // ---- expressions ----

    fn eval(&mut self, e: &ast::Expr) -> Value {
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

    fn name(&mut self, id: &ast::Ident) -> Value {
        if let Some(b) = self.lookup(&id.name) {
            return b.value.clone();
        }
        let mut d =
            Diagnostic::new(format!("unknown name `{}`", id.name), id.span).label("not declared");
        if let Some(s) = closest(&id.name, &self.all_names()) {
            d = d.hint(format!("did you mean `{s}`?"));
        } else if FUNCTIONS.contains(&id.name.as_str()) {
            d = d.hint(format!("`{}` is a function: call it with `(...)`", id.name));
        } else {
            d = d.hint("declare it with `param`, `const`, `let` or `body` before use");
        }
        self.err(d);
        Value::Error
    }

    fn type_error(&mut self, span: Span, what: &str, v: &Value) -> Value {
        let t = v.type_name();
        self.err(
            Diagnostic::new(format!("cannot {what} {t}"), span)
                .label("wrong type")
                .hint("see docs/model-language.md for the operators of each type"),
        );
        Value::Error
    }

    fn dim_mismatch(&mut self, span: Span, op: &str, a: Dim, b: Dim) -> Value {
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

    fn binary(&mut self, op: BinOp, a: Value, b: Value, span: Span, rhs_span: Span) -> Value {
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
                        let (tx, ty) = (x.type_name(), y.type_name());
                        self.err(
                            Diagnostic::new(format!("cannot {} {tx} and {ty}", if sym == "+" { "add" } else { "subtract" }), span)
                                .label("types differ")
                                .hint("add scalars to scalars and vectors to vectors; a frame's position is `f.origin`"),
                        );
                        Error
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
                        self.err(
                            Diagnostic::new(format!("a body maps points, found a vector of {d}"), rhs_span)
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
                (x, y) => {
                    let (tx, ty) = (x.type_name(), y.type_name());
                    self.err(
                        Diagnostic::new(format!("cannot multiply {tx} by {ty}"), span)
                            .label("no such product")
                            .hint("products: scalar*scalar, scalar*vector, rotation*vector, rotation*rotation, body*point; use dot() or cross() for vectors"),
                    );
                    Error
                }
            },
            BinOp::Div => match (a, b) {
                (Scalar(x, dx), Scalar(y, dy)) => Scalar(fold::div(&x, &y), dx.per(dy)),
                (Vector(v, dv), Scalar(s, ds)) => Vector(v.map(|c| fold::div(&c, &s)), dv.per(ds)),
                (x, y) => {
                    let (tx, ty) = (x.type_name(), y.type_name());
                    self.err(
                        Diagnostic::new(format!("cannot divide {tx} by {ty}"), span)
                            .label("no such quotient")
                            .hint("divide scalars or vectors by scalars"),
                    );
                    Error
                }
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

    fn list(&mut self, items: &[ast::Expr], span: Span) -> Value {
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

    fn index(&mut self, base: &ast::Expr, idx: &ast::Expr) -> Value {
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

    fn field(&mut self, base: &ast::Expr, field: &ast::Ident) -> Value {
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

    fn call(&mut self, f: &ast::Ident, args: &[ast::Expr], span: Span) -> Value {
        let arity = match f.name.as_str() {
            "sin" | "cos" | "tan" | "asin" | "acos" | "sqrt" | "norm" | "rot_x" | "rot_y"
            | "rot_z" => 1,
            "atan2" | "dot" | "cross" | "frame" | "distance" => 2,
            "pivot" => 4,
            name => {
                let mut d = Diagnostic::new(format!("unknown function `{name}`"), f.span)
                    .label("not a function");
                let names: Vec<String> = FUNCTIONS.iter().map(|s| s.to_string()).collect();
                d = match closest(name, &names) {
                    Some(s) => d.hint(format!("did you mean `{s}`?")),
                    None => d.hint(format!("functions are {}", FUNCTIONS.join(", "))),
                };
                self.err(d);
                return Value::Error;
            }
        };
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
                .hint(signature(&f.name)),
            );
            return Value::Error;
        }
        let vals: Vec<Value> = args.iter().map(|a| self.eval(a)).collect();
        if vals.iter().any(|v| matches!(v, Value::Error)) {
            return Value::Error;
        }
        let bad = |cx: &mut Self, k: usize, expected: &str| {
            let t = vals[k].type_name();
            cx.err(
                Diagnostic::new(
                    format!("`{}` expects {expected}, found {t}", f.name),
                    args[k].span,
                )
                .label(format!("expected {expected}"))
                .hint(signature(&f.name)),
            );
            Value::Error
        };
        match f.name.as_str() {
            "sin" | "cos" | "tan" => match &vals[0] {
                Value::Scalar(a, d) if *d == Dim::ANGLE || *d == Dim::NONE => {
                    let e = match f.name.as_str() {
                        "sin" => fold::sin(a),
                        "cos" => fold::cos(a),
                        _ => fold::call1(ir::Expr::Tan, f64::tan, a),
                    };
                    Value::Scalar(e, Dim::NONE)
                }
                _ => bad(self, 0, "an angle"),
            },
            "asin" | "acos" => match &vals[0] {
                Value::Scalar(a, Dim::NONE) => {
                    let e = if f.name == "asin" {
                        fold::call1(ir::Expr::Asin, f64::asin, a)
                    } else {
                        fold::call1(ir::Expr::Acos, f64::acos, a)
                    };
                    Value::Scalar(e, Dim::ANGLE)
                }
                _ => bad(self, 0, "a dimensionless scalar"),
            },
            "sqrt" => match &vals[0] {
                Value::Scalar(a, d) => match d.sqrt() {
                    Some(h) => Value::Scalar(fold::call1(ir::Expr::Sqrt, f64::sqrt, a), h),
                    None => bad(self, 0, "a scalar with even exponents (e.g. m^2)"),
                },
                _ => bad(self, 0, "a scalar"),
            },
            "atan2" => match (&vals[0], &vals[1]) {
                (Value::Scalar(y, dy), Value::Scalar(x, dx)) if dy == dx => {
                    Value::Scalar(fold::atan2(y, x), Dim::ANGLE)
                }
                (Value::Scalar(..), Value::Scalar(..)) => {
                    bad(self, 1, "a scalar of the same dimension as the first")
                }
                (Value::Scalar(..), _) => bad(self, 1, "a scalar"),
                _ => bad(self, 0, "a scalar"),
            },
            "dot" => match (&vals[0], &vals[1]) {
                (Value::Vector(a, da), Value::Vector(b, db)) => {
                    Value::Scalar(dot(a, b), da.times(*db))
                }
                (Value::Vector(..), _) => bad(self, 1, "a vector"),
                _ => bad(self, 0, "a vector"),
            },
            "cross" => match (&vals[0], &vals[1]) {
                (Value::Vector(a, da), Value::Vector(b, db)) => {
                    Value::Vector(cross(a, b), da.times(*db))
                }
                (Value::Vector(..), _) => bad(self, 1, "a vector"),
                _ => bad(self, 0, "a vector"),
            },
            "norm" => match &vals[0] {
                Value::Vector(a, d) => {
                    Value::Scalar(fold::call1(ir::Expr::Sqrt, f64::sqrt, &dot(a, a)), *d)
                }
                _ => bad(self, 0, "a vector"),
            },
            "distance" => {
                let pa = self.point(&args[0]);
                let pb = self.point(&args[1]);
                match (pa, pb) {
                    (Some(a), Some(b)) => {
                        let d = [
                            fold::sub(&a[0], &b[0]),
                            fold::sub(&a[1], &b[1]),
                            fold::sub(&a[2], &b[2]),
                        ];
                        Value::Scalar(
                            fold::call1(ir::Expr::Sqrt, f64::sqrt, &dot(&d, &d)),
                            Dim::LENGTH,
                        )
                    }
                    _ => Value::Error,
                }
            }
            "rot_x" | "rot_y" | "rot_z" => match &vals[0] {
                Value::Scalar(a, Dim::ANGLE) => {
                    let axis = match f.name.as_str() {
                        "rot_x" => [1.0, 0.0, 0.0],
                        "rot_y" => [0.0, 1.0, 0.0],
                        _ => [0.0, 0.0, 1.0],
                    };
                    Value::Rotation(Rotation(vec![(axis, a.clone())]).simplified())
                }
                _ => bad(self, 0, "an angle"),
            },
            "frame" => match (&vals[0], &vals[1]) {
                (Value::Vector(o, Dim::LENGTH), Value::Rotation(r)) => Value::Frame {
                    origin: o.clone(),
                    rot: r.clone(),
                    angle: None,
                },
                (Value::Vector(o, Dim::LENGTH), _) => {
                    let _ = o;
                    bad(self, 1, "a rotation")
                }
                _ => bad(self, 0, "a point (vector of lengths)"),
            },
            "pivot" => {
                let Value::Frame { origin, rot, .. } = &vals[0] else {
                    return bad(self, 0, "a parent body");
                };
                let Value::Vector(at, Dim::LENGTH) = &vals[1] else {
                    return bad(self, 1, "a point in the parent (vector of lengths)");
                };
                let Value::Vector(axis, Dim::NONE) = &vals[2] else {
                    return bad(self, 2, "a constant unit axis, e.g. ez");
                };
                let Some(axis) = unit_axis(axis) else {
                    return bad(self, 2, "a constant unit axis, e.g. ez");
                };
                let Value::Scalar(angle, Dim::ANGLE) = &vals[3] else {
                    return bad(self, 3, "an angle");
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
            _ => Value::Error,
        }
    }
}

fn signature(name: &str) -> String {
    match name {
        "sin" | "cos" | "tan" => format!("{name}(angle) -> number"),
        "asin" | "acos" => format!("{name}(number) -> angle"),
        "sqrt" => "sqrt(scalar) -> scalar".into(),
        "atan2" => "atan2(y, x) -> angle, with y and x of the same dimension".into(),
        "dot" => "dot(vector, vector) -> scalar".into(),
        "cross" => "cross(vector, vector) -> vector".into(),
        "norm" => "norm(vector) -> scalar".into(),
        "distance" => "distance(point, point) -> length".into(),
        "rot_x" | "rot_y" | "rot_z" => format!("{name}(angle) -> rotation"),
        "frame" => "frame(origin point, rotation) -> body".into(),
        "pivot" => "pivot(parent body, point in parent, constant unit axis, angle) -> body".into(),
        _ => String::new(),
    }
}

fn unit_axis(v: &[E; 3]) -> Option<[f64; 3]> {
    let a = [
        fold::as_num(&v[0])?,
        fold::as_num(&v[1])?,
        fold::as_num(&v[2])?,
    ];
    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    ((n - 1.0).abs() < 1e-9).then_some(a)
}

fn dot(a: &[E; 3], b: &[E; 3]) -> E {
    let xy = fold::add(&fold::mul(&a[0], &b[0]), &fold::mul(&a[1], &b[1]));
    fold::add(&xy, &fold::mul(&a[2], &b[2]))
}

fn cross(a: &[E; 3], b: &[E; 3]) -> [E; 3] {
    let c = |i: usize, j: usize| fold::sub(&fold::mul(&a[i], &b[j]), &fold::mul(&a[j], &b[i]));
    [c(1, 2), c(2, 0), c(0, 1)]
}

fn power(x: &E, n: i32) -> E {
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
    fn simplified(self) -> Rotation {
        let mut out: Vec<([f64; 3], E)> = Vec::new();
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

    fn compose(&self, other: &Rotation) -> Rotation {
        let mut v = self.0.clone();
        v.extend(other.0.iter().cloned());
        Rotation(v).simplified()
    }

    /// R v, applying the innermost (rightmost) factor first (Rodrigues' formula per factor).
    fn apply(&self, v: &[E; 3]) -> [E; 3] {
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

fn is_constant(v: &Value) -> bool {
    match v {
        Value::Scalar(e, _) => fold::as_num(e).is_some(),
        Value::Vector(c, _) => c.iter().all(|e| fold::as_num(e).is_some()),
        Value::Rotation(r) => r.0.iter().all(|(_, a)| fold::as_num(a).is_some()),
        Value::Frame { .. } => false,
        Value::Array(items) => items.iter().all(is_constant),
        Value::Error => true,
    }
}

/// Evaluate an expression of parameters at their nominal values.
pub fn eval_nominal(e: &ir::Expr, param: &dyn Fn(usize) -> Option<f64>) -> Option<f64> {
    use ir::Expr::*;
    Some(match e {
        Num(v) => *v,
        Param(k) => param(*k)?,
        Pose(_) | Joint(_) => return None,
        Neg(a) => -eval_nominal(a, param)?,
        Add(a, b) => eval_nominal(a, param)? + eval_nominal(b, param)?,
        Sub(a, b) => eval_nominal(a, param)? - eval_nominal(b, param)?,
        Mul(a, b) => eval_nominal(a, param)? * eval_nominal(b, param)?,
        Div(a, b) => eval_nominal(a, param)? / eval_nominal(b, param)?,
        Sqrt(a) => eval_nominal(a, param)?.sqrt(),
        Sin(a) => eval_nominal(a, param)?.sin(),
        Cos(a) => eval_nominal(a, param)?.cos(),
        Tan(a) => eval_nominal(a, param)?.tan(),
        Asin(a) => eval_nominal(a, param)?.asin(),
        Acos(a) => eval_nominal(a, param)?.acos(),
        Atan2(a, b) => eval_nominal(a, param)?.atan2(eval_nominal(b, param)?),
    })
}

fn is_rust_ident(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !matches!(
            s,
            "self"
                | "super"
                | "crate"
                | "fn"
                | "mod"
                | "type"
                | "struct"
                | "enum"
                | "impl"
                | "use"
                | "pub"
                | "let"
                | "const"
                | "static"
                | "match"
                | "if"
                | "else"
                | "loop"
                | "while"
                | "for"
                | "in"
                | "return"
                | "true"
                | "false"
                | "where"
                | "trait"
                | "ref"
                | "mut"
                | "move"
                | "as"
                | "break"
                | "continue"
                | "extern"
                | "unsafe"
                | "dyn"
                | "async"
                | "await"
        )
}

/// The most similar known name (edit distance <= 2), for "did you mean" hints.
fn closest(name: &str, candidates: &[String]) -> Option<String> {
    let mut best: Option<(usize, &String)> = None;
    for c in candidates {
        let d = edit_distance(name, c);
        if d <= 2
            && d < name.len().max(1)
            && best.is_none_or(|(bd, bc)| d < bd || (d == bd && c < bc))
        {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c.clone())
}

fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for i in 1..=a.len() {
        let mut cur = vec![i; b.len() + 1];
        for j in 1..=b.len() {
            let sub = prev[j - 1] + usize::from(a[i - 1] != b[j - 1]);
            cur[j] = sub.min(prev[j] + 1).min(cur[j - 1] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}
