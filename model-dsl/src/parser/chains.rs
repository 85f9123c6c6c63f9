//! Chain templates and the statements only a chain holds: actuator, closure and branch.

use super::Parser;
use crate::ast::*;
use crate::diagnostic::{Diagnostic, Span};
use crate::lexer::Tok;
use crate::limits::MAX_DEPTH;

/// The word of an actuator's encoder resolution clause (`actuator q revolute resolution E;`).
pub(super) const RESOLUTION: &str = "resolution";

impl Parser<'_, '_> {
    pub(super) fn chain(&mut self) -> StmtKind {
        self.bump();
        let var = if matches!(self.peek().tok, Tok::Ident(_)) {
            let v = self.ident("the chain index variable");
            if !matches!(&self.peek().tok, Tok::Ident(w) if w == "in") {
                self.error_here(
                    "`in`",
                    "write `chain i in 1..4 { ... }` or `chain 1 { ... }`",
                );
                self.recover();
                return StmtKind::Error;
            }
            self.bump();
            v
        } else {
            None
        };
        let Some((a, mut range_span)) = self.number_or_skip(
            "a chain number",
            "write `chain i in 1..4 { ... }` or `chain 1 { ... }`",
        ) else {
            return StmtKind::Error;
        };
        let mut range = (a, a);
        if var.is_some() {
            if !self.expect_punct("..", "a chain template takes an inclusive range: `1..4`") {
                self.recover();
                return StmtKind::Error;
            }
            let Some((b, last_span)) = self.number_or_skip("the last chain number", "") else {
                return StmtKind::Error;
            };
            range = (a, b);
            range_span = range_span.to(last_span);
        }
        let open = self.peek().span;
        if !self.expect_punct("{", "the chain's statements go in `{ }`") {
            self.recover();
            return StmtKind::Error;
        }
        if self.blocks >= MAX_DEPTH {
            self.give_up(
                Diagnostic::new("blocks nested too deeply", open)
                    .label("nesting limit reached here")
                    .hint(format!(
                        "chains do not nest: close each `chain {{ }}` before the next (at most {MAX_DEPTH} levels are read)"
                    )),
            );
            return StmtKind::Error;
        }
        self.blocks += 1;
        let body = self.chain_body(open);
        self.blocks -= 1;
        StmtKind::Chain {
            var,
            range,
            range_span,
            body,
        }
    }

    /// The statements of a chain block, up to its `}`.
    fn chain_body(&mut self, open: Span) -> Vec<Stmt> {
        let mut body = Vec::new();
        loop {
            self.skip_trailing_docs();
            if self.is_punct("}") {
                self.bump();
                self.eat_punct(";");
                break;
            }
            if self.at_eof() {
                self.unclosed(open, "chain");
                break;
            }
            body.push(self.stmt());
        }
        body
    }

    pub(super) fn actuator(&mut self) -> StmtKind {
        let Some(name) = self.name_after_keyword("the joint variable name") else {
            return StmtKind::Error;
        };
        let Some(kind) = self.ident("`revolute` or `prismatic`") else {
            self.recover();
            return StmtKind::Error;
        };
        let Some(range) = self.range_after_in("a joint range reads `in 600 mm .. 1000 mm`") else {
            self.recover();
            return StmtKind::Error;
        };
        let (resolution, mut ok) = self.actuator_resolution();
        if ok && resolution.is_some() && matches!(&self.peek().tok, Tok::Ident(w) if w == "in") {
            self.error_here(
                "`;`",
                "the range comes before the resolution: `actuator q revolute in -90 deg .. 90 deg resolution 0.01 deg;`",
            );
            ok = false;
        }
        let actuator = StmtKind::Actuator {
            name,
            kind,
            range,
            resolution,
        };
        if !ok {
            // Reported; the statement is kept, so its joint stays declared and the chain's
            // uses of it do not cascade.
            self.recover();
            return actuator;
        }
        if self.end_stmt(true) {
            actuator
        } else {
            StmtKind::Error
        }
    }

    /// The optional `resolution E` clause of an actuator: the first one given, and `false`
    /// after a reported syntax error in it. A second clause is reported and dropped.
    fn actuator_resolution(&mut self) -> (Option<Expr>, bool) {
        let mut first: Option<Expr> = None;
        while matches!(&self.peek().tok, Tok::Ident(w) if w == RESOLUTION) {
            let word = self.bump().span;
            if self.is_punct(";") || self.at_eof() {
                self.error_here(
                    "an encoder resolution",
                    "give one count of the joint's encoder: `resolution 360 deg / 4096` or `resolution 0.01 mm`",
                );
                return (first, false);
            }
            let e = self.expr(0);
            if e.kind == ExprKind::Error {
                return (first, false);
            }
            if first.is_some() {
                self.errors.push(
                    Diagnostic::new("actuator resolution given twice", word.to(e.span))
                        .label("second `resolution`")
                        .hint("keep one: an actuator has one encoder"),
                );
            } else {
                first = Some(e);
            }
        }
        (first, true)
    }

    pub(super) fn closure(&mut self) -> StmtKind {
        self.bump();
        let lhs = self.expr(0);
        if lhs.kind == ExprKind::Error {
            self.recover();
            return StmtKind::Error;
        }
        if !self.expect_punct("=", "a closure reads `closure distance(A, B) = L;`") {
            self.recover();
            return StmtKind::Error;
        }
        let rhs = self.expr(0);
        if self.end_stmt(rhs.kind != ExprKind::Error) {
            StmtKind::Closure { lhs, rhs }
        } else {
            StmtKind::Error
        }
    }

    pub(super) fn branch(&mut self) -> StmtKind {
        self.bump();
        if matches!(&self.peek().tok, Tok::Ident(w) if w == "where") {
            return self.branch_where();
        }
        let t = self.peek().clone();
        let which = match &t.tok {
            Tok::Punct(p @ ("+" | "-")) => Ident {
                name: (*p).to_string(),
                span: t.span,
            },
            Tok::Ident(w) => Ident {
                name: w.clone(),
                span: t.span,
            },
            _ => {
                self.error_here("a branch", "revolute actuators take `branch +;` or `branch -;`, prismatic ones `branch max;` or `branch min;`, any `branch where CONDITION;`");
                self.recover();
                return StmtKind::Error;
            }
        };
        self.bump();
        if self.end_stmt(true) {
            StmtKind::Branch { which }
        } else {
            StmtKind::Error
        }
    }
}
