//! The statements that state what the model must satisfy: `branch where` (a sign condition
//! choosing the root of a chain's closure) and `check ikm` (a reference case of the IKM).

use super::Parser;
use crate::ast::*;
use crate::lexer::Tok;

/// The shape of a `check ikm` statement, for hints.
const CHECK_FORM: &str = "write `check ikm at [0 mm, 0 mm, -900 mm] = [-20.5 deg, -20.5 deg, -20.5 deg] within 0.05 deg;`";

impl Parser<'_, '_> {
    /// `branch where LHS > RHS;` (`branch` consumed, `where` next).
    pub(super) fn branch_where(&mut self) -> StmtKind {
        self.bump();
        let start = self.peek().span;
        let lhs = self.expr(0);
        if lhs.kind == ExprKind::Error {
            self.recover();
            return StmtKind::Error;
        }
        let comparison = match &self.peek().tok {
            Tok::Punct(">") => Comparison::Greater,
            Tok::Punct("<") => Comparison::Less,
            _ => {
                self.error_here(
                    "`>` or `<`",
                    "a branch condition is a sign condition: `branch where dot(cross(B - P, A - P), u) > 0;`",
                );
                self.recover();
                return StmtKind::Error;
            }
        };
        self.bump();
        let rhs = self.expr(0);
        let span = start.to(rhs.span);
        let ok = rhs.kind != ExprKind::Error;
        if self.end_stmt(ok) {
            StmtKind::BranchWhere {
                condition: Condition {
                    lhs,
                    comparison,
                    rhs,
                    span,
                },
            }
        } else {
            StmtKind::Error
        }
    }

    /// `check ikm at POSE = JOINTS within TOL;`
    pub(super) fn check(&mut self) -> StmtKind {
        self.bump();
        for word in ["ikm", "at"] {
            if !matches!(&self.peek().tok, Tok::Ident(w) if w == word) {
                self.error_here(&format!("`{word}`"), CHECK_FORM);
                self.recover();
                return StmtKind::Error;
            }
            self.bump();
        }
        let pose = self.expr(0);
        if pose.kind == ExprKind::Error || !self.expect_punct("=", CHECK_FORM) {
            self.recover();
            return StmtKind::Error;
        }
        let joints = self.expr(0);
        if joints.kind == ExprKind::Error {
            self.recover();
            return StmtKind::Error;
        }
        if !matches!(&self.peek().tok, Tok::Ident(w) if w == "within") {
            self.error_here("`within`", CHECK_FORM);
            self.recover();
            return StmtKind::Error;
        }
        self.bump();
        let tolerance = self.expr(0);
        let ok = tolerance.kind != ExprKind::Error;
        if self.end_stmt(ok) {
            StmtKind::CheckIkm {
                pose,
                joints,
                tolerance,
            }
        } else {
            StmtKind::Error
        }
    }
}
