//! The `tolerance` clause of a parameter: `tolerance 0.2 mm`, `tolerance -3 mm .. 10 mm` or
//! `tolerance [0.1 mm, -1 mm .. 2 mm, ...]` (one per array element), after the nominal value.

use super::Parser;
use crate::ast::*;
use crate::diagnostic::{Diagnostic, Span};
use crate::lexer::Tok;

/// The word that starts the clause.
pub(super) const TOLERANCE: &str = "tolerance";

/// The forms of the clause, for hints.
const FORMS: &str =
    "write `tolerance 0.2 mm`, `tolerance -3 mm .. 10 mm` or `tolerance [0.1 mm, 0.2 mm, ...]`";

impl Parser<'_, '_> {
    /// Whether the next token is the word `tolerance`.
    pub(super) fn at_tolerance(&self) -> bool {
        matches!(&self.peek().tok, Tok::Ident(w) if w == TOLERANCE)
    }

    /// An optional `tolerance` clause: `Some(None)` when there is none, `None` after a
    /// reported syntax error (the caller recovers).
    pub(super) fn tolerance_clause(&mut self) -> Option<Option<Tolerance>> {
        if !self.at_tolerance() {
            return Some(None);
        }
        let start = self.bump().span;
        let kind = if self.is_punct("[") {
            ToleranceKind::PerElement(self.tolerance_list()?)
        } else {
            ToleranceKind::Each(self.tolerance_bound()?)
        };
        let end = self.prev_end();
        Some(Some(Tolerance {
            kind,
            span: start.to(Span::new(end, end)),
        }))
    }

    /// `[T, LO .. HI, ...]`, the `[` next.
    fn tolerance_list(&mut self) -> Option<Vec<ToleranceBound>> {
        let open = self.bump().span;
        let mut items = Vec::new();
        loop {
            if self.eat_punct("]") {
                return Some(items);
            }
            if self.at_eof() {
                self.errors.push(
                    Diagnostic::new("unclosed `[` of a tolerance list", open)
                        .label("this list is never closed")
                        .hint("add the matching `]`"),
                );
                return None;
            }
            items.push(self.tolerance_bound()?);
            if !self.eat_punct(",") && !self.is_punct("]") {
                self.error_here(
                    "`,` or `]`",
                    "separate the elements' tolerances with `,`: `tolerance [0.1 mm, -1 mm .. 2 mm]`",
                );
                return None;
            }
        }
    }

    /// `T` or `LO .. HI`.
    fn tolerance_bound(&mut self) -> Option<ToleranceBound> {
        let lo = self.tolerance_value()?;
        if !self.eat_punct("..") {
            return Some(ToleranceBound::Symmetric(lo));
        }
        let hi = self.tolerance_value()?;
        Some(ToleranceBound::Range(lo, hi))
    }

    /// One value of the clause. The language has no unary `+`, so `+10 mm` gets its own hint.
    fn tolerance_value(&mut self) -> Option<Expr> {
        if self.is_punct("+") {
            self.error_here(
                "a tolerance value",
                "offsets take no `+` sign: write `tolerance -3 mm .. 10 mm`",
            );
            return None;
        }
        if self.is_punct(";") || self.at_eof() {
            self.error_here("a tolerance value", FORMS);
            return None;
        }
        let e = self.expr(0);
        (e.kind != ExprKind::Error).then_some(e)
    }

    /// A `tolerance` clause after a `const`, `let` or `body` value: parsed (so the statement is
    /// kept and its name stays declared) and reported. `false` after a syntax error in it.
    pub(super) fn refuse_tolerance(&mut self, word: &str) -> bool {
        let Some(Some(clause)) = self.tolerance_clause() else {
            return false;
        };
        let (message, hint) = if word == "const" {
            (
                "a constant is not calibrated: it has no tolerance",
                "declare it with `param` to calibrate it: `param NAME = VALUE tolerance T;`",
            )
        } else {
            (
                "a `let` or `body` value is not calibrated: it has no tolerance",
                "give the tolerance to the `param` it is computed from",
            )
        };
        self.errors.push(
            Diagnostic::new(message, clause.span)
                .label(format!("a tolerance on `{word}`"))
                .hint(hint),
        );
        true
    }
}
