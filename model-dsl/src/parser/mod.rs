//! Stage 2: tokens -> syntax tree. Recursive descent with recovery: a bad statement is reported
//! and skipped up to its `;` or closing `}`, so every syntax error of a file is reported at once.

use crate::ast::*;
use crate::diagnostic::{Capped, Diagnostic, Span};
use crate::lexer::{Tok, Token};

mod chains;
mod checks;
mod expressions;
mod inertia;
mod items;
mod tolerances;

/// Statement keywords, for hints.
const STATEMENTS: &str = "robot, pose, depends, param, const, let, body, passive, constraint, chain, actuator, closure, branch, sensor, check, gravity, mass, link, friction";

/// Parse a token stream (ending with `Eof`).
pub fn parse(tokens: &[Token], errors: &mut Vec<Diagnostic>) -> File {
    let mut p = Parser {
        tokens,
        pos: 0,
        errors: Capped::new(errors),
        blocks: 0,
        abandoned: false,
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
    p.errors.finish();
    File {
        stmts,
        truncated: p.abandoned,
    }
}

struct Parser<'a, 'e> {
    tokens: &'a [Token],
    pos: usize,
    errors: Capped<'e>,
    /// Blocks (`chain { }`) open around the current statement.
    blocks: usize,
    /// Set once nesting passed [`crate::limits::MAX_DEPTH`]: the rest of the file is skipped,
    /// and the blocks left open are not reported again.
    abandoned: bool,
}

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

    /// Past the statement keyword, the name it declares; without one the statement is skipped.
    fn name_after_keyword(&mut self, what: &str) -> Option<Ident> {
        self.bump();
        let name = self.ident(what);
        if name.is_none() {
            self.recover();
        }
        name
    }

    /// A number literal and its span; without one it is reported and the statement skipped.
    fn number_or_skip(&mut self, what: &str, hint: &str) -> Option<(f64, Span)> {
        if let Tok::Number(n) = self.peek().tok {
            return Some((n, self.bump().span));
        }
        self.error_here(what, hint);
        self.recover();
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
            "depends" => self.depends(),
            "passive" => self.passive(),
            "constraint" => self.constraint(),
            "param" => self.param(),
            "const" | "let" | "body" => self.binding(&word),
            "chain" => self.chain(),
            "actuator" => self.actuator(),
            "closure" => self.closure(),
            "branch" => self.branch(),
            "sensor" => self.sensor(),
            "check" => self.check(),
            "gravity" => self.gravity(),
            "mass" => self.mass(),
            "link" => self.link(),
            "friction" => self.friction(),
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
        if self.abandoned {
            return;
        }
        self.errors.push(
            Diagnostic::new(format!("unclosed `{{` of {what}"), open)
                .label("this block is never closed")
                .hint("add the matching `}`"),
        );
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
        tolerance: None,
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
            | "check"
            | "gravity"
            | "mass"
            | "link"
            | "friction"
    )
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
