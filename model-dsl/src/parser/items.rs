//! Top-level items: robot, pose, param, const / let / body and sensor statements (a param's
//! `tolerance` clause: `tolerances`).

use super::{Parser, poisoned_let, poisoned_param};
use crate::ast::*;
use crate::lexer::Tok;

/// A malformed pose entry: the name is kept with kind `?`, declared but broken.
fn broken(name: Ident) -> PoseDecl {
    let kind = Ident {
        name: "?".into(),
        span: name.span,
    };
    PoseDecl {
        name,
        kind,
        range: None,
    }
}

impl Parser<'_, '_> {
    pub(super) fn robot(&mut self) -> StmtKind {
        let Some(name) = self.name_after_keyword("the robot's name") else {
            return StmtKind::Error;
        };
        let description = if let Tok::Str(s) = &self.peek().tok {
            let s = s.clone();
            self.bump();
            Some(s)
        } else {
            None
        };
        if self.end_stmt(true) {
            StmtKind::Robot { name, description }
        } else {
            StmtKind::Error
        }
    }

    pub(super) fn pose(&mut self) -> StmtKind {
        match self.pose_block("pose", "write `pose { x: length; theta: angle; }`") {
            Some(vars) => StmtKind::Pose { vars },
            None => StmtKind::Error,
        }
    }

    /// `depends { x: length; psi: angle in -5 deg .. 5 deg; }`: the dependent pose coordinates.
    pub(super) fn depends(&mut self) -> StmtKind {
        match self.pose_block(
            "depends",
            "write `depends { x: length; psi: angle; }`: coordinates the constraints determine",
        ) {
            Some(vars) => StmtKind::Depends { vars },
            None => StmtKind::Error,
        }
    }

    /// `passive NAME: KIND [in LO .. HI];`: a passive joint variable.
    pub(super) fn passive(&mut self) -> StmtKind {
        let Some(name) = self.name_after_keyword("the passive variable's name") else {
            return StmtKind::Error;
        };
        let hint = "a passive variable reads `passive a: angle in -60 deg .. 60 deg;` or `passive s: length;`";
        if !self.expect_punct(":", hint) {
            self.recover();
            return StmtKind::Error;
        }
        let Some(kind) = self.ident("`length` or `angle`") else {
            self.recover();
            return StmtKind::Error;
        };
        let Some(range) = self.range_after_in(hint) else {
            self.recover();
            return StmtKind::Error;
        };
        if self.end_stmt(true) {
            StmtKind::Passive { name, kind, range }
        } else {
            StmtKind::Error
        }
    }

    /// `constraint LHS = RHS;`: scalars or vectors (one equation per coordinate).
    pub(super) fn constraint(&mut self) -> StmtKind {
        self.bump();
        let lhs = self.expr(0);
        if lhs.kind == ExprKind::Error {
            self.recover();
            return StmtKind::Error;
        }
        if !self.expect_punct(
            "=",
            "a constraint reads `constraint dot(P - O, n) = 0 m;` or `constraint P = Q;`",
        ) {
            self.recover();
            return StmtKind::Error;
        }
        let rhs = self.expr(0);
        if self.end_stmt(rhs.kind != ExprKind::Error) {
            StmtKind::Constraint { lhs, rhs }
        } else {
            StmtKind::Error
        }
    }

    /// The `{ NAME: KIND [in LO .. HI]; ... }` list after `word` (`pose`, `depends`); `None`
    /// after a reported error that loses the block.
    fn pose_block(&mut self, word: &str, hint: &str) -> Option<Vec<PoseDecl>> {
        let open_span = self.bump().span;
        if !self.expect_punct("{", hint) {
            self.recover();
            return None;
        }
        let mut vars = Vec::new();
        while !self.is_punct("}") {
            if self.at_eof() {
                self.unclosed(open_span, word);
                return None;
            }
            let Some(name) = self.ident("a pose variable name") else {
                self.recover_in_block();
                continue;
            };
            if !self.expect_punct(
                ":",
                "give each pose variable a kind: `x: length;` or `theta: angle;`",
            ) {
                vars.push(broken(name));
                self.recover_in_block();
                continue;
            }
            let Some(kind) = self.ident("`length` or `angle`") else {
                vars.push(broken(name));
                self.recover_in_block();
                continue;
            };
            let Some(range) =
                self.range_after_in("a pose range reads `theta: angle in -45 deg .. 45 deg;`")
            else {
                vars.push(broken(name));
                self.recover_in_block();
                continue;
            };
            vars.push(PoseDecl { name, kind, range });
            if !(self.eat_punct(";") || self.eat_punct(",") || self.is_punct("}")) {
                self.error_here("`;`", "separate pose variables with `;`");
                self.recover_in_block();
            }
        }
        self.bump();
        self.eat_punct(";");
        Some(vars)
    }

    /// An optional range `in LO .. HI` (of a pose variable or a joint): `Some(None)` when there
    /// is no `in`, `None` after a reported syntax error (the caller recovers).
    pub(super) fn range_after_in(&mut self, hint: &str) -> Option<Option<(Expr, Expr)>> {
        if !matches!(&self.peek().tok, Tok::Ident(w) if w == "in") {
            return Some(None);
        }
        self.bump();
        let lo = self.expr(0);
        if lo.kind == ExprKind::Error || !self.expect_punct("..", hint) {
            return None;
        }
        let hi = self.expr(0);
        if hi.kind == ExprKind::Error {
            return None;
        }
        Some(Some((lo, hi)))
    }

    pub(super) fn param(&mut self) -> StmtKind {
        let Some(name) = self.name_after_keyword("a parameter name") else {
            return StmtKind::Error;
        };
        let mut len = None;
        if self.eat_punct("[") {
            let Some(n) = self.number_or_skip(
                "an array length",
                "write `param l[4] = 300 mm;` for one value per chain",
            ) else {
                return StmtKind::Error;
            };
            len = Some(n);
            if !self.expect_punct("]", "") {
                self.recover();
                return StmtKind::Error;
            }
        }
        if !self.expect_punct("=", "give the nominal value: `param l = 300 mm;`") {
            self.recover();
            return poisoned_param(name);
        }
        let value = self.expr(0);
        if value.kind == ExprKind::Error {
            self.recover();
            return poisoned_param(name);
        }
        let Some(tolerance) = self.tolerance_clause() else {
            self.recover();
            return poisoned_param(name);
        };
        // A missing `;` is reported, the parameter kept.
        self.end_stmt(true);
        StmtKind::Param {
            name,
            len,
            value,
            tolerance,
        }
    }

    pub(super) fn binding(&mut self, word: &str) -> StmtKind {
        let Some(name) = self.name_after_keyword("a name") else {
            return StmtKind::Error;
        };
        if !self.expect_punct("=", &format!("write `{word} {} = ...;`", name.name)) {
            self.recover();
            return poisoned_let(name);
        }
        let value = self.expr(0);
        // Reported, and the statement kept: only a param is calibrated.
        let clause_ok =
            value.kind == ExprKind::Error || !self.at_tolerance() || self.refuse_tolerance(word);
        if !self.end_stmt(value.kind != ExprKind::Error && clause_ok) {
            return poisoned_let(name);
        }
        if word == "const" {
            StmtKind::Const { name, value }
        } else {
            StmtKind::Let {
                name,
                value,
                is_body: word == "body",
            }
        }
    }

    pub(super) fn sensor(&mut self) -> StmtKind {
        let Some(name) = self.name_after_keyword("the sensor's name") else {
            return StmtKind::Error;
        };
        let mut chains = None;
        if matches!(&self.peek().tok, Tok::Ident(w) if w == "in") {
            self.bump();
            let Some((a, first_span)) = self.number_or_skip("a chain number", "put a sensor on some chains of a template with `sensor s in 1 { ... }` or `in 1..2`") else {
                return StmtKind::Error;
            };
            let mut range = ((a, a), first_span);
            if self.eat_punct("..") {
                let Some((b, last_span)) = self.number_or_skip("the last chain number", "") else {
                    return StmtKind::Error;
                };
                range = ((a, b), first_span.to(last_span));
            }
            chains = Some(range);
        }
        let open = self.peek().span;
        if !self.expect_punct(
            "{",
            "a sensor reads `sensor s { measures theta; ratio 4; resolution 0.025 deg; }`",
        ) {
            self.recover();
            return StmtKind::Error;
        }
        let mut fields = Vec::new();
        let mut ok = true;
        loop {
            if self.eat_punct("}") {
                break;
            }
            if self.at_eof() {
                self.unclosed(open, "sensor");
                return StmtKind::Error;
            }
            let Some(field) =
                self.ident("a sensor field (`measures`, `ratio`, `resolution`, `weight`)")
            else {
                ok = false;
                self.recover_in_block();
                continue;
            };
            let value = self.expr(0);
            if value.kind == ExprKind::Error {
                ok = false;
                self.recover_in_block();
                continue;
            }
            if !self.eat_punct(";") && !self.is_punct("}") {
                self.error_here("`;`", "end each sensor field with `;`");
                ok = false;
                self.recover_in_block();
                continue;
            }
            fields.push((field, value));
        }
        self.eat_punct(";");
        if ok {
            StmtKind::Sensor {
                name,
                chains,
                fields,
            }
        } else {
            StmtKind::Error
        }
    }
}
