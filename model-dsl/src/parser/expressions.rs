//! Expressions by precedence climbing: sums, products, unary minus and powers, postfix
//! indexing and fields, and primaries (numbers with units, names, calls, parentheses, lists).
//!
//! Each function returns the expression and its height. The descent is refused past
//! [`MAX_DEPTH`] nesting levels and a node is refused when its height would pass it, so the
//! syntax tree every later stage recurses over is at most [`MAX_DEPTH`] levels deep.

use super::Parser;
use crate::ast::*;
use crate::diagnostic::{Diagnostic, Span};
use crate::lexer::Tok;
use crate::limits::MAX_DEPTH;

/// An expression and the height of its tree (a leaf is 1).
pub(super) type Parsed = (Expr, usize);

impl Parser<'_, '_> {
    pub(super) fn err_expr(&self, span: Span) -> Expr {
        Expr {
            kind: ExprKind::Error,
            span,
        }
    }

    /// An expression, at nesting `depth` (0 for a statement's own expression).
    pub(super) fn expr(&mut self, depth: usize) -> Expr {
        self.expr_h(depth).0
    }

    fn expr_h(&mut self, depth: usize) -> Parsed {
        if depth > MAX_DEPTH {
            let span = self.peek().span;
            return (self.too_deep(span), 1);
        }
        self.left_assoc(depth, [("+", BinOp::Add), ("-", BinOp::Sub)], Self::product)
    }

    /// Report an expression nested past [`MAX_DEPTH`] and give up on the rest of the file:
    /// every enclosing level then returns at once, and nothing cascades.
    pub(super) fn too_deep(&mut self, span: Span) -> Expr {
        self.give_up(
            Diagnostic::new("expression nested too deeply", span)
                .label("nesting limit reached here")
                .hint(format!("split it with `let` (at most {MAX_DEPTH} levels)")),
        );
        self.err_expr(span)
    }

    /// Report `d` (once) and skip to the end of the file.
    pub(super) fn give_up(&mut self, d: Diagnostic) {
        if !self.abandoned {
            self.errors.push(d);
        }
        self.abandoned = true;
        self.pos = self.tokens.len().saturating_sub(1);
    }

    /// One precedence level of left-associative binary operators over `operand`; each term
    /// adds one level to the tree, so a sum or product has fewer than [`MAX_DEPTH`] terms.
    pub(super) fn left_assoc(
        &mut self,
        depth: usize,
        ops: [(&str, BinOp); 2],
        operand: fn(&mut Self, usize) -> Parsed,
    ) -> Parsed {
        let (mut lhs, mut height) = operand(self, depth);
        loop {
            let Some(&(_, op)) = ops.iter().find(|(p, _)| self.is_punct(p)) else {
                return (lhs, height);
            };
            self.bump();
            let (rhs, h) = operand(self, depth);
            height = height.max(h) + 1;
            lhs = binary(op, lhs, rhs);
            if height > MAX_DEPTH {
                return (self.too_long(lhs), 1);
            }
        }
    }

    pub(super) fn too_long(&mut self, lhs: Expr) -> Expr {
        self.errors.push(
            Diagnostic::new("expression too long", lhs.span)
                .label("too many terms")
                .hint(format!(
                    "split it with `let` (at most {MAX_DEPTH} levels; each term of a sum or product is one)"
                )),
        );
        self.recover();
        self.err_expr(lhs.span)
    }

    pub(super) fn product(&mut self, depth: usize) -> Parsed {
        self.left_assoc(depth, [("*", BinOp::Mul), ("/", BinOp::Div)], Self::unary)
    }

    /// Unary minus and `^` (right-associative): each nests one level, so their recursion is
    /// bounded by the depth check at the top.
    pub(super) fn unary(&mut self, depth: usize) -> Parsed {
        if depth > MAX_DEPTH {
            let span = self.peek().span;
            return (self.too_deep(span), 1);
        }
        if self.is_punct("-") {
            let start = self.bump().span;
            let (inner, h) = self.unary(depth + 1);
            let span = start.to(inner.span);
            if inner.kind == ExprKind::Error {
                return (self.err_expr(span), 1);
            }
            let neg = Expr {
                kind: ExprKind::Neg(Box::new(inner)),
                span,
            };
            return self.checked(neg, h + 1);
        }
        let (base, hb) = self.postfix(depth);
        if self.is_punct("^") {
            self.bump();
            let (exp, he) = self.unary(depth + 1);
            return self.checked(binary(BinOp::Pow, base, exp), hb.max(he) + 1);
        }
        (base, hb)
    }

    /// `e` of height `height`, or the depth error if that passes [`MAX_DEPTH`].
    fn checked(&mut self, e: Expr, height: usize) -> Parsed {
        if height > MAX_DEPTH && e.kind != ExprKind::Error {
            return (self.too_deep(e.span), 1);
        }
        (e, height)
    }

    pub(super) fn postfix(&mut self, depth: usize) -> Parsed {
        let (mut e, mut height) = self.primary(depth);
        loop {
            if e.kind == ExprKind::Error {
                return (e, height);
            }
            if height + 1 > MAX_DEPTH && (self.is_punct("[") || self.is_punct(".")) {
                let span = self.peek().span;
                return (self.too_deep(span), 1);
            }
            if self.is_punct("[") {
                self.bump();
                let (idx, hi) = self.expr_h(depth + 1);
                let end = self.peek().span;
                if !self.expect_punct("]", "") || idx.kind == ExprKind::Error {
                    return (self.err_expr(e.span.to(end)), 1);
                }
                let span = e.span.to(end);
                height = height.max(hi) + 1;
                e = Expr {
                    kind: ExprKind::Index(Box::new(e), Box::new(idx)),
                    span,
                };
            } else if self.is_punct(".") {
                self.bump();
                let Some(field) = self.ident("a field name") else {
                    return (self.err_expr(e.span), 1);
                };
                let span = e.span.to(field.span);
                height += 1;
                e = Expr {
                    kind: ExprKind::Field(Box::new(e), field),
                    span,
                };
            } else {
                return self.checked(e, height);
            }
        }
    }

    pub(super) fn primary(&mut self, depth: usize) -> Parsed {
        let t = self.peek().clone();
        let e = match t.tok {
            Tok::Number(n) => {
                self.bump();
                // `2 tolerance 0.1`, `.. 2 resolution 0.1`: the clause's word, not a unit.
                if let Tok::Ident(u) = &self.peek().tok
                    && u != super::tolerances::TOLERANCE
                    && u != super::chains::RESOLUTION
                {
                    let u = u.clone();
                    let us = self.bump().span;
                    if crate::units::lookup_simple(&u).is_none() {
                        self.errors.push(
                            Diagnostic::new(format!("unknown unit `{u}`"), us)
                                .label("not a unit")
                                .hint(format!(
                                    "units are {}; to multiply write `{n} * {u}`",
                                    crate::units::names()
                                )),
                        );
                        return (self.err_expr(t.span.to(us)), 1);
                    }
                    let (name, us) = self.unit_product(u, us);
                    let unit = Ident { name, span: us };
                    let e = Expr {
                        kind: ExprKind::Quantity(n, unit),
                        span: t.span.to(us),
                    };
                    return (e, 1);
                }
                Expr {
                    kind: ExprKind::Number(n),
                    span: t.span,
                }
            }
            Tok::Ident(name) => {
                self.bump();
                let id = Ident { name, span: t.span };
                if self.is_punct("(") {
                    self.bump();
                    return self.list_expr(t.span, ")", depth, |args| ExprKind::Call(id, args));
                }
                Expr {
                    kind: ExprKind::Name(id),
                    span: t.span,
                }
            }
            Tok::Punct("(") => {
                self.bump();
                let (inner, h) = self.expr_h(depth + 1);
                if inner.kind == ExprKind::Error {
                    return (inner, 1);
                }
                let end = self.peek().span;
                if !self.expect_punct(")", "close the parenthesis") {
                    return (self.err_expr(t.span.to(end)), 1);
                }
                let e = Expr {
                    kind: inner.kind,
                    span: t.span.to(end),
                };
                return (e, h);
            }
            Tok::Punct("[") => {
                self.bump();
                return self.list_expr(t.span, "]", depth, ExprKind::List);
            }
            _ => {
                self.error_here("an expression", "");
                self.err_expr(t.span)
            }
        };
        (e, 1)
    }

    /// A call's arguments or a list literal's items, from the open bracket at `open` to
    /// `close`, as the expression `kind` makes of them (checked); an error over what was
    /// read if the items are malformed.
    fn list_expr(
        &mut self,
        open: Span,
        close: &str,
        depth: usize,
        kind: impl FnOnce(Vec<Expr>) -> ExprKind,
    ) -> Parsed {
        let (items, end, ok, h) = self.list(close, depth);
        let span = open.to(end);
        if !ok {
            return (self.err_expr(span), 1);
        }
        let e = Expr {
            kind: kind(items),
            span,
        };
        self.checked(e, h + 1)
    }

    /// Comma-separated expressions up to `close` (consumed). Returns (items, close span, ok,
    /// the greatest item height).
    pub(super) fn list(&mut self, close: &str, depth: usize) -> (Vec<Expr>, Span, bool, usize) {
        let mut items = Vec::new();
        let mut height = 0;
        if self.is_punct(close) {
            return (items, self.bump().span, true, height);
        }
        loop {
            let (e, h) = self.expr_h(depth + 1);
            if e.kind == ExprKind::Error {
                return (items, e.span, false, height);
            }
            height = height.max(h);
            items.push(e);
            if self.eat_punct(",") {
                if self.is_punct(close) {
                    return (items, self.bump().span, true, height);
                }
                continue;
            }
            let end = self.peek().span;
            let ok = self.expect_punct(close, "separate items with `,`");
            return (items, end, ok, height);
        }
    }
}

fn binary(op: BinOp, lhs: Expr, rhs: Expr) -> Expr {
    let span = lhs.span.to(rhs.span);
    if lhs.kind == ExprKind::Error || rhs.kind == ExprKind::Error {
        return Expr {
            kind: ExprKind::Error,
            span,
        };
    }
    Expr {
        kind: ExprKind::Binary(op, Box::new(lhs), Box::new(rhs)),
        span,
    }
}
