//! Stage 3: syntax tree -> IR. Resolves names, expands chain templates, checks types and
//! dimensions, converts to SI and splits vectors, rotations and frames into scalar expressions.
//! Errors are collected; a failed sub-expression becomes `Value::Error`, which is silent
//! downstream so one mistake gives one message.
//!
//! One file per noun: `scope` (names and bindings), `values` (what an expression
//! evaluates to), `builtins` (the built-in function table), `expressions`, `declarations`
//! (robot, pose, param, const, let), `implicit` (depends, passive, constraint), `tolerances` (a param's tolerance clause), `chains`, `sensors`, `once` (statements allowed
//! once) and `pose_frames` (the bodies the pose describes, for the orientation). Whole-model rules are not run here but by the driver ([`crate::compile`]), on the IR
//! alone.

mod budget;
mod builtins;
mod chains;
mod checks;
mod declarations;
mod expressions;
mod implicit;
mod inertia;
mod once;
mod pose_frames;
mod scope;
mod sensors;
mod suggest;
mod tolerances;
mod values;

use crate::ast::{self, StmtKind};
use crate::diagnostic::{Diagnostic, Span};
use crate::heights::Heights;
use crate::ir::Model;
use scope::Binding;
use std::collections::BTreeMap;

/// Lower a parsed file. Returns the model only when no error was found.
pub fn lower(file: &ast::File, errors: &mut Vec<Diagnostic>) -> Option<Model> {
    // A file the parser gave up on is cut short: lowering it would report what is missing.
    if file.truncated {
        return None;
    }
    let before = errors.len();
    let mut cx = Lowerer {
        errors,
        globals: BTreeMap::new(),
        locals: None,
        model: empty_model(),
        robot_span: None,
        pose_span: None,
        heights: Heights::new(),
        over_budget: false,
    };
    cx.declare_builtin_constants();
    for stmt in &file.stmts {
        cx.top_stmt(stmt);
    }
    cx.finish();
    (cx.errors.len() == before).then_some(cx.model)
}

fn empty_model() -> Model {
    Model {
        name: String::new(),
        description: None,
        pose: Vec::new(),
        pose_span: Span::default(),
        pose_frames: Vec::new(),
        params: Vec::new(),
        param_slots: 0,
        chains: Vec::new(),
        sensors: Vec::new(),
        implicit: Vec::new(),
        constraints: Vec::new(),
        checks: Vec::new(),
        inertia: Default::default(),
    }
}

/// The lowering state: diagnostics, the names in scope and the model built so far.
struct Lowerer<'e> {
    errors: &'e mut Vec<Diagnostic>,
    globals: BTreeMap<String, Binding>,
    /// Names of the chain being expanded, if any.
    locals: Option<BTreeMap<String, Binding>>,
    model: Model,
    /// The `robot` statement, once seen.
    robot_span: Option<Span>,
    /// The `pose` statement, once seen.
    pose_span: Option<Span>,
    /// Heights of the IR lowered so far, for the limits.
    heights: Heights,
    /// Whether the IR passed [`crate::limits::MAX_IR_NODES`] (reported once).
    over_budget: bool,
}

impl Lowerer<'_> {
    fn err(&mut self, d: Diagnostic) {
        self.errors.push(d);
    }

    fn top_stmt(&mut self, stmt: &ast::Stmt) {
        match &stmt.kind {
            StmtKind::Robot { name, description } => self.robot(stmt, name, description),
            StmtKind::Pose { vars } => self.pose(stmt.span, vars),
            StmtKind::Depends { vars } => self.depends(stmt.span, vars),
            StmtKind::Passive { name, kind, range } => {
                self.passive(name, kind, range.as_ref(), None)
            }
            StmtKind::Constraint { lhs, rhs } => self.constraint(stmt, lhs, rhs),
            StmtKind::Param {
                name,
                len,
                value,
                tolerance,
            } => self.param(stmt, name, *len, value, tolerance.as_ref()),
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
            StmtKind::CheckIkm {
                pose,
                joints,
                tolerance,
            } => self.check_ikm(stmt, pose, joints, tolerance),
            StmtKind::Actuator { .. }
            | StmtKind::Closure { .. }
            | StmtKind::Branch { .. }
            | StmtKind::BranchWhere { .. } => {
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
            StmtKind::Gravity { .. }
            | StmtKind::Mass { .. }
            | StmtKind::Link { .. }
            | StmtKind::Friction { .. } => self.inertia_statement(stmt, None),
            StmtKind::Error => {}
        }
    }

    fn finish(&mut self) {
        self.finish_inertia();
        if self.robot_span.is_none() {
            self.err(
                Diagnostic::new("the model does not name its robot", Span::new(0, 0))
                    .label("no `robot` statement")
                    .hint("start the file with `robot NAME;`"),
            );
        }
        if self.pose_span.is_none() {
            self.err(
                Diagnostic::new("the model declares no pose", Span::new(0, 0))
                    .label("no `pose` block")
                    .hint("declare the platform pose: `pose { x: length; y: length; z: length; }`"),
            );
        }
    }
}
