//! Stage 2: tokens -> syntax tree. Recursive descent with recovery: a bad statement is reported
//! and skipped up to its `;` or closing `}`, so every syntax error of a file is reported at once.

use crate::ast::*;
use crate::diagnostic::{Diagnostic, Span};
use crate::lexer::{Tok, Token};

/// Statement keywords, for hints.
const STATEMENTS: &str =
    "robot, pose, param, const, let, body, chain, actuator, closure, branch, sensor";

/// Parse a token stream (ending with `Eof`).
pub fn parse(tokens: &[Token], errors: &mut Vec<Diagnostic>) -> File {
    let mut p = Parser {
        tokens,
        pos: 0,
        errors,
    };
    let mut stmts = Vec::new();
    loop {
        p.skip_trailing_docs();
        p.skip_stray_closers();
        if p.at_eof() {
            break;
        }
        stmts.push(p.stmt());
    }
    File { stmts }
}

struct Parser<'a, 'e> {
    tokens: &'a [Token],
    pos: usize,
    errors: &'e mut Vec<Diagnostic>,
}

/// Expression nesting beyond this is refused, so hostile input cannot overflow the stack.
const MAX_DEPTH: usize = 200;
/// Terms in one sum or product beyond this are refused, for the same reason.
const MAX_TERMS: usize = 1000;

impl Parser<'_, '_> {
    fn peek(&self) -> &Token {
        let last = self.tokens.len().saturating_sub(1);
        &self.tokens[self.pos.min(last)]
    }

    fn at_eof(&self) -> bool {
        matches!(self.peek().tok, Tok::Eof)
    }

    fn bump(&mut self) -> Token {
        let t = self.peek().clone();
        if !self.at_eof() {
            self.pos += 1;
        }
        t
    }

    fn prev_end(&self) -> usize {
        if self.pos == 0 {
            0
        } else {
            self.tokens[(self.pos - 1).min(self.tokens.len() - 1)]
                .span
                .end
        }
    }

    fn is_punct(&self, p: &str) -> bool {
        matches!(self.peek().tok, Tok::Punct(q) if q == p)
    }

    fn eat_punct(&mut self, p: &str) -> bool {
        if self.is_punct(p) {
            self.bump();
            true
        } else {
            false
        }
    }

    fn describe(tok: &Tok) -> String {
        match tok {
            Tok::Ident(s) => format!("`{s}`"),
            Tok::Number(n) => format!("number `{n}`"),
            Tok::Str(_) => "a string".into(),
            Tok::Doc(_) => "a doc comment".into(),
            Tok::Punct(p) => format!("`{p}`"),
            Tok::Eof => "end of file".into(),
        }
    }

    fn error_here(&mut self, expected: &str, hint: &str) {
        let t = self.peek().clone();
        let span = if matches!(t.tok, Tok::Eof) {
            Span::new(self.prev_end(), self.prev_end())
        } else {
            t.span
        };
        let mut d = Diagnostic::new(
            format!("expected {expected}, found {}", Self::describe(&t.tok)),
            span,
        )
        .label(format!("expected {expected}"));
        if !hint.is_empty() {
            d = d.hint(hint);
        }
        self.errors.push(d);
    }

    fn expect_punct(&mut self, p: &str, hint: &str) -> bool {
        if self.eat_punct(p) {
            return true;
        }
        self.error_here(&format!("`{p}`"), hint);
        false
    }

    fn ident(&mut self, what: &str) -> Option<Ident> {
        if let Tok::Ident(name) = &self.peek().tok {
            let name = name.clone();
            let span = self.bump().span;
            return Some(Ident { name, span });
        }
        self.error_here(what, "");
        None
    }

    /// Skip to the end of the current statement: past `;`, or up to an unmatched `}`.
    fn recover(&mut self) {
        let mut depth = 0usize;
        let mut moved = false;
        loop {
            let t = self.peek();
            if moved
                && depth == 0
                && t.line_start
                && matches!(&t.tok, Tok::Ident(w) if is_keyword(w))
            {
                return;
            }
            moved = true;
            match &self.peek().tok {
                Tok::Eof => return,
                Tok::Punct(";") if depth == 0 => {
                    self.bump();
                    return;
                }
                Tok::Punct("{") | Tok::Punct("(") | Tok::Punct("[") => depth += 1,
                Tok::Punct("}") if depth == 0 => return,
                Tok::Punct("}") | Tok::Punct(")") | Tok::Punct("]") => {
                    depth = depth.saturating_sub(1)
                }
                _ => {}
            }
            self.bump();
        }
    }

    /// Doc comments with no statement after them (before `}` or the end) document nothing.
    fn skip_trailing_docs(&mut self) {
        let mut k = self.pos;
        while matches!(self.tokens.get(k).map(|t| &t.tok), Some(Tok::Doc(_))) {
            k += 1;
        }
        if matches!(
            self.tokens.get(k).map(|t| &t.tok),
            Some(Tok::Punct("}")) | Some(Tok::Eof) | None
        ) {
            self.pos = k.min(self.tokens.len().saturating_sub(1));
        }
    }

    fn skip_stray_closers(&mut self) {
        while self.is_punct("}") {
            let span = self.bump().span;
            self.errors.push(
                Diagnostic::new("unmatched `}`", span)
                    .label("no block to close")
                    .hint("remove it, or add the `{` it closes"),
            );
        }
    }

    /// Expect the closing `;`. A missing one is reported, but a statement that parsed is kept
    /// (so its name stays declared and later uses do not cascade).
    fn end_stmt(&mut self, ok: bool) -> bool {
        if !ok {
            self.recover();
            return false;
        }
        if self.eat_punct(";") {
            return true;
        }
        self.error_here("`;`", "end each statement with `;`");
        if !self.peek().line_start {
            self.recover();
        }
        true
    }

    fn stmt(&mut self) -> Stmt {
        let mut doc = Vec::new();
        while let Tok::Doc(text) = &self.peek().tok {
            doc.push(text.clone());
            self.bump();
        }
        let start = self.peek().span.start;
        let kind = self.stmt_kind();
        let end = self.prev_end().max(start);
        Stmt {
            doc,
            kind,
            span: Span::new(start, end),
        }
    }

    fn stmt_kind(&mut self) -> StmtKind {
        let word = match &self.peek().tok {
            Tok::Ident(w) => w.clone(),
            Tok::Eof => return StmtKind::Error,
            _ => {
                self.error_here(
                    "a statement",
                    &format!("statements start with one of: {STATEMENTS}"),
                );
                self.bump();
                self.recover();
                return StmtKind::Error;
            }
        };
        match word.as_str() {
            "robot" => self.robot(),
            "pose" => self.pose(),
            "param" => self.param(),
            "const" | "let" | "body" => self.binding(&word),
            "chain" => self.chain(),
            "actuator" => self.actuator(),
            "closure" => self.closure(),
            "branch" => self.branch(),
            "sensor" => self.sensor(),
            _ => {
                let span = self.bump().span;
                // `parameter l = ...`: treat `l` as declared, so its uses are not reported too.
                let declared = match (
                    &self.peek().tok,
                    self.tokens.get(self.pos + 1).map(|t| &t.tok),
                ) {
                    (Tok::Ident(n), Some(Tok::Punct("=" | "["))) => Some(Ident {
                        name: n.clone(),
                        span: self.peek().span,
                    }),
                    _ => None,
                };
                self.errors.push(
                    Diagnostic::new(format!("unknown statement `{word}`"), span)
                        .label("not a statement keyword")
                        .hint(format!("statements start with one of: {STATEMENTS}")),
                );
                self.recover();
                declared.map_or(StmtKind::Error, poisoned_let)
            }
        }
    }

    fn robot(&mut self) -> StmtKind {
        self.bump();
        let Some(name) = self.ident("the robot's name") else {
            self.recover();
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

    fn pose(&mut self) -> StmtKind {
        let open_span = self.bump().span;
        if !self.expect_punct("{", "write `pose { x: length; theta: angle; }`") {
            self.recover();
            return StmtKind::Error;
        }
        let mut vars = Vec::new();
        while !self.is_punct("}") {
            if self.at_eof() {
                self.unclosed(open_span, "pose");
                return StmtKind::Error;
            }
            let Some(name) = self.ident("a pose variable name") else {
                self.recover_in_block();
                continue;
            };
            // On a malformed entry the name is kept with kind `?`, declared but broken.
            let unknown = Ident {
                name: "?".into(),
                span: name.span,
            };
            if !self.expect_punct(
                ":",
                "give each pose variable a kind: `x: length;` or `theta: angle;`",
            ) {
                vars.push((name, unknown));
                self.recover_in_block();
                continue;
            }
            let Some(kind) = self.ident("`length` or `angle`") else {
                vars.push((name, unknown));
                self.recover_in_block();
                continue;
            };
            vars.push((name, kind));
            if !(self.eat_punct(";") || self.eat_punct(",") || self.is_punct("}")) {
                self.error_here("`;`", "separate pose variables with `;`");
                self.recover_in_block();
            }
        }
        self.bump();
        self.eat_punct(";");
        StmtKind::Pose { vars }
    }

    /// Inside `{ }` lists: skip to the next `;` or the closing `}` (not consumed).
    fn recover_in_block(&mut self) {
        while !self.at_eof() && !self.is_punct("}") {
            if self.eat_punct(";") {
                return;
            }
            self.bump();
        }
    }

    fn unclosed(&mut self, open: Span, what: &str) {
        self.errors.push(
            Diagnostic::new(format!("unclosed `{{` of {what}"), open)
                .label("this block is never closed")
                .hint("add the matching `}`"),
        );
    }

    fn param(&mut self) -> StmtKind {
        self.bump();
        let Some(name) = self.ident("a parameter name") else {
            self.recover();
            return StmtKind::Error;
        };
        let mut len = None;
        if self.eat_punct("[") {
            let t = self.bump();
            match t.tok {
                Tok::Number(n) => len = Some((n, t.span)),
                _ => {
                    self.pos -= usize::from(!matches!(t.tok, Tok::Eof));
                    self.error_here(
                        "an array length",
                        "write `param l[4] = 300 mm;` for one value per chain",
                    );
                    self.recover();
                    return StmtKind::Error;
                }
            }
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
        if self.end_stmt(value.kind != ExprKind::Error) {
            StmtKind::Param { name, len, value }
        } else {
            poisoned_param(name)
        }
    }

    fn binding(&mut self, word: &str) -> StmtKind {
        self.bump();
        let Some(name) = self.ident("a name") else {
            self.recover();
            return StmtKind::Error;
        };
        if !self.expect_punct("=", &format!("write `{word} {} = ...;`", name.name)) {
            self.recover();
            return poisoned_let(name);
        }
        let value = self.expr(0);
        if !self.end_stmt(value.kind != ExprKind::Error) {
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

    fn chain(&mut self) -> StmtKind {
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
        let first = self.bump();
        let Tok::Number(a) = first.tok else {
            self.pos -= usize::from(!matches!(first.tok, Tok::Eof));
            self.error_here(
                "a chain number",
                "write `chain i in 1..4 { ... }` or `chain 1 { ... }`",
            );
            self.recover();
            return StmtKind::Error;
        };
        let mut range = (a, a);
        let mut range_span = first.span;
        if var.is_some() {
            if !self.expect_punct("..", "a chain template takes an inclusive range: `1..4`") {
                self.recover();
                return StmtKind::Error;
            }
            let last = self.bump();
            let Tok::Number(b) = last.tok else {
                self.pos -= usize::from(!matches!(last.tok, Tok::Eof));
                self.error_here("the last chain number", "");
                self.recover();
                return StmtKind::Error;
            };
            range = (a, b);
            range_span = range_span.to(last.span);
        }
        let open = self.peek().span;
        if !self.expect_punct("{", "the chain's statements go in `{ }`") {
            self.recover();
            return StmtKind::Error;
        }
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
        StmtKind::Chain {
            var,
            range,
            range_span,
            body,
        }
    }

    fn actuator(&mut self) -> StmtKind {
        self.bump();
        let Some(name) = self.ident("the joint variable name") else {
            self.recover();
            return StmtKind::Error;
        };
        let Some(kind) = self.ident("`revolute` or `prismatic`") else {
            self.recover();
            return StmtKind::Error;
        };
        let mut range = None;
        if matches!(&self.peek().tok, Tok::Ident(w) if w == "in") {
            self.bump();
            let lo = self.expr(0);
            if lo.kind == ExprKind::Error
                || !self.expect_punct("..", "a joint range reads `in 600 mm .. 1000 mm`")
            {
                self.recover();
                return StmtKind::Error;
            }
            let hi = self.expr(0);
            if hi.kind == ExprKind::Error {
                self.recover();
                return StmtKind::Error;
            }
            range = Some((lo, hi));
        }
        if self.end_stmt(true) {
            StmtKind::Actuator { name, kind, range }
        } else {
            StmtKind::Error
        }
    }

    fn closure(&mut self) -> StmtKind {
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

    fn branch(&mut self) -> StmtKind {
        self.bump();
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
                self.error_here("a branch", "revolute actuators take `branch +;` or `branch -;`, prismatic ones `branch max;` or `branch min;`");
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

    fn sensor(&mut self) -> StmtKind {
        self.bump();
        let Some(name) = self.ident("the sensor's name") else {
            self.recover();
            return StmtKind::Error;
        };
        let mut chains = None;
        if matches!(&self.peek().tok, Tok::Ident(w) if w == "in") {
            self.bump();
            let first = self.bump();
            let Tok::Number(a) = first.tok else {
                self.pos -= usize::from(!matches!(first.tok, Tok::Eof));
                self.error_here("a chain number", "put a sensor on some chains of a template with `sensor s in 1 { ... }` or `in 1..2`");
                self.recover();
                return StmtKind::Error;
            };
            let mut range = ((a, a), first.span);
            if self.eat_punct("..") {
                let last = self.bump();
                let Tok::Number(b) = last.tok else {
                    self.pos -= usize::from(!matches!(last.tok, Tok::Eof));
                    self.error_here("the last chain number", "");
                    self.recover();
                    return StmtKind::Error;
                };
                range = ((a, b), first.span.to(last.span));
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

    fn err_expr(&self, span: Span) -> Expr {
        Expr {
            kind: ExprKind::Error,
            span,
        }
    }

    fn expr(&mut self, depth: usize) -> Expr {
        if depth > MAX_DEPTH {
            let span = self.peek().span;
            self.errors.push(
                Diagnostic::new("expression nested too deeply", span)
                    .label("nesting limit reached here")
                    .hint(format!("split it with `let` (at most {MAX_DEPTH} levels)")),
            );
            self.pos = self.tokens.len().saturating_sub(1);
            return self.err_expr(span);
        }
        self.left_assoc(depth, [("+", BinOp::Add), ("-", BinOp::Sub)], Self::product)
    }

    /// One precedence level of left-associative binary operators over `operand`, with at most
    /// [`MAX_TERMS`] operands.
    fn left_assoc(
        &mut self,
        depth: usize,
        ops: [(&str, BinOp); 2],
        operand: fn(&mut Self, usize) -> Expr,
    ) -> Expr {
        let mut lhs = operand(self, depth);
        let mut terms = 0usize;
        loop {
            terms += 1;
            if terms > MAX_TERMS {
                return self.too_long(lhs);
            }
            let Some(&(_, op)) = ops.iter().find(|(p, _)| self.is_punct(p)) else {
                return lhs;
            };
            self.bump();
            let rhs = operand(self, depth);
            lhs = binary(op, lhs, rhs);
        }
    }

    fn too_long(&mut self, lhs: Expr) -> Expr {
        self.errors.push(
            Diagnostic::new("expression too long", lhs.span)
                .label("too many terms")
                .hint(format!(
                    "split it with `let` (at most {MAX_TERMS} terms per sum or product)"
                )),
        );
        self.recover();
        self.err_expr(lhs.span)
    }

    fn product(&mut self, depth: usize) -> Expr {
        self.left_assoc(depth, [("*", BinOp::Mul), ("/", BinOp::Div)], Self::unary)
    }

    fn unary(&mut self, depth: usize) -> Expr {
        if self.is_punct("-") {
            let start = self.bump().span;
            if depth > MAX_DEPTH {
                return self.expr(depth + 1);
            }
            let inner = self.unary(depth + 1);
            let span = start.to(inner.span);
            if inner.kind == ExprKind::Error {
                return self.err_expr(span);
            }
            return Expr {
                kind: ExprKind::Neg(Box::new(inner)),
                span,
            };
        }
        let base = self.postfix(depth);
        if self.is_punct("^") {
            self.bump();
            let exp = self.unary(depth + 1);
            return binary(BinOp::Pow, base, exp);
        }
        base
    }

    fn postfix(&mut self, depth: usize) -> Expr {
        let mut e = self.primary(depth);
        loop {
            if e.kind == ExprKind::Error {
                return e;
            }
            if self.is_punct("[") {
                self.bump();
                let idx = self.expr(depth + 1);
                let end = self.peek().span;
                if !self.expect_punct("]", "") || idx.kind == ExprKind::Error {
                    return self.err_expr(e.span.to(end));
                }
                let span = e.span.to(end);
                e = Expr {
                    kind: ExprKind::Index(Box::new(e), Box::new(idx)),
                    span,
                };
            } else if self.is_punct(".") {
                self.bump();
                let Some(field) = self.ident("a field name") else {
                    return self.err_expr(e.span);
                };
                let span = e.span.to(field.span);
                e = Expr {
                    kind: ExprKind::Field(Box::new(e), field),
                    span,
                };
            } else {
                return e;
            }
        }
    }

    fn primary(&mut self, depth: usize) -> Expr {
        let t = self.peek().clone();
        match t.tok {
            Tok::Number(n) => {
                self.bump();
                if let Tok::Ident(u) = &self.peek().tok {
                    let u = u.clone();
                    let us = self.bump().span;
                    let unit = Ident {
                        name: u.clone(),
                        span: us,
                    };
                    if crate::units::lookup(&u).is_none() {
                        self.errors.push(
                            Diagnostic::new(format!("unknown unit `{u}`"), us)
                                .label("not a unit")
                                .hint(format!(
                                    "units are {}; to multiply write `{n} * {u}`",
                                    crate::units::names()
                                )),
                        );
                        return self.err_expr(t.span.to(us));
                    }
                    return Expr {
                        kind: ExprKind::Quantity(n, unit),
                        span: t.span.to(us),
                    };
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
                    let (args, end, ok) = self.list(")", depth);
                    let span = t.span.to(end);
                    if !ok {
                        return self.err_expr(span);
                    }
                    return Expr {
                        kind: ExprKind::Call(id, args),
                        span,
                    };
                }
                Expr {
                    kind: ExprKind::Name(id),
                    span: t.span,
                }
            }
            Tok::Punct("(") => {
                self.bump();
                let inner = self.expr(depth + 1);
                if inner.kind == ExprKind::Error {
                    return inner;
                }
                let end = self.peek().span;
                if !self.expect_punct(")", "close the parenthesis") {
                    return self.err_expr(t.span.to(end));
                }
                Expr {
                    kind: inner.kind,
                    span: t.span.to(end),
                }
            }
            Tok::Punct("[") => {
                self.bump();
                let (items, end, ok) = self.list("]", depth);
                let span = t.span.to(end);
                if !ok {
                    return self.err_expr(span);
                }
                Expr {
                    kind: ExprKind::List(items),
                    span,
                }
            }
            _ => {
                self.error_here("an expression", "");
                self.err_expr(t.span)
            }
        }
    }

    /// Comma-separated expressions up to `close` (consumed). Returns (items, close span, ok).
    fn list(&mut self, close: &str, depth: usize) -> (Vec<Expr>, Span, bool) {
        let mut items = Vec::new();
        if self.is_punct(close) {
            return (items, self.bump().span, true);
        }
        loop {
            let e = self.expr(depth + 1);
            if e.kind == ExprKind::Error {
                return (items, e.span, false);
            }
            items.push(e);
            if self.eat_punct(",") {
                if self.is_punct(close) {
                    return (items, self.bump().span, true);
                }
                continue;
            }
            let end = self.peek().span;
            if self.expect_punct(close, "separate items with `,`") {
                return (items, end, true);
            }
            return (items, end, false);
        }
    }
}

/// A declaration whose value failed to parse: the name stays declared (as an error value) so
/// its uses are not reported again.
fn poisoned_param(name: Ident) -> StmtKind {
    let span = name.span;
    StmtKind::Param {
        name,
        len: None,
        value: Expr {
            kind: ExprKind::Error,
            span,
        },
    }
}

fn poisoned_let(name: Ident) -> StmtKind {
    let span = name.span;
    StmtKind::Let {
        name,
        value: Expr {
            kind: ExprKind::Error,
            span,
        },
        is_body: false,
    }
}

fn is_keyword(w: &str) -> bool {
    matches!(
        w,
        "robot"
            | "pose"
            | "param"
            | "const"
            | "let"
            | "body"
            | "chain"
            | "actuator"
            | "closure"
            | "branch"
            | "sensor"
    )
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lexer::lex;

    fn parse_src(src: &str) -> (File, Vec<Diagnostic>) {
        let mut errors = Vec::new();
        let toks = lex(src, &mut errors);
        let file = parse(&toks, &mut errors);
        (file, errors)
    }

    #[test]
    fn precedence() {
        let (f, e) = parse_src("let a = 1 + 2 * 3 ^ 2;");
        assert!(e.is_empty(), "{e:?}");
        let StmtKind::Let { value, .. } = &f.stmts[0].kind else {
            panic!("not a let")
        };
        let ExprKind::Binary(BinOp::Add, _, rhs) = &value.kind else {
            panic!("{value:?}")
        };
        assert!(matches!(rhs.kind, ExprKind::Binary(BinOp::Mul, _, _)));
    }

    #[test]
    fn recovers_and_reports_each_error() {
        let (f, e) = parse_src("param = 3;\nlet b = (1 + ;\nfoo bar;\nlet ok = 2;");
        assert_eq!(e.len(), 3, "{e:?}");
        assert!(matches!(
            f.stmts.last().map(|s| &s.kind),
            Some(StmtKind::Let { .. })
        ));
    }

    #[test]
    fn deep_nesting_is_refused() {
        let src = format!("let a = {}1{};", "(".repeat(5000), ")".repeat(5000));
        let (_, e) = parse_src(&src);
        assert!(!e.is_empty());
    }
}
