//! Inertial data: `gravity`, `mass`, `link` and `friction` statements, and the products of
//! units a quantity may carry (`kg m^2`, `m/s^2`, `N m s/rad`).

use super::Parser;
use crate::ast::*;
use crate::diagnostic::Span;
use crate::lexer::Tok;
use crate::units;

/// The hint of a malformed `mass` statement.
const MASS_FORMS: &str = "write `mass at P: 0.1 kg;` (a point mass) or `mass BODY: 0.1 kg at [0 mm, 0 mm, 0 mm] inertia [Ixx, Iyy, Izz];` (a rigid body)";

impl Parser<'_, '_> {
    /// Whether the word is the identifier `w`.
    fn is_word(&self, w: &str) -> bool {
        matches!(&self.peek().tok, Tok::Ident(x) if x == w)
    }

    /// Consume the word `w`, or report it missing (with `hint`) and return `false`.
    fn expect_word(&mut self, w: &str, hint: &str) -> bool {
        if !self.is_word(w) {
            self.error_here(&format!("`{w}`"), hint);
            return false;
        }
        self.bump();
        true
    }

    /// An optional clause `FIRST a SECOND b` of a `link` statement (`mass m at C`, `rotor J
    /// gear n`): `Ok(None)` without `FIRST`; `Err(())` once a missing `SECOND` is reported and
    /// the statement skipped.
    fn optional_pair(
        &mut self,
        first: &str,
        second: &str,
        hint: &str,
    ) -> Result<Option<(Expr, Expr)>, ()> {
        if !self.is_word(first) {
            return Ok(None);
        }
        self.bump();
        let a = self.expr(0);
        if !self.expect_word(second, hint) {
            self.recover();
            return Err(());
        }
        Ok(Some((a, self.expr(0))))
    }

    /// The token `k` places ahead.
    fn ahead(&self, k: usize) -> &Tok {
        let last = self.tokens.len().saturating_sub(1);
        &self.tokens[(self.pos + k).min(last)].tok
    }

    /// After a quantity's first unit, the rest of a product of units: further unit names
    /// (`kg m`), divisions by one unit (`m/s`) and integer powers (`m^2`, `s^-2`). A name is
    /// taken only if it is a unit and is not called, indexed or a field base, so `100 mm / s[i]`
    /// still divides by `s[i]`. Returns the unit's text and its span.
    pub(super) fn unit_product(&mut self, first: String, mut span: Span) -> (String, Span) {
        let mut text = first;
        loop {
            let (word, divide) = match (self.ahead(0), self.ahead(1)) {
                (Tok::Punct("^"), _) => {
                    let Some(power) = self.unit_power() else {
                        break;
                    };
                    text.push_str(&format!("^{power}"));
                    span = span.to(Span::new(self.prev_end(), self.prev_end()));
                    continue;
                }
                (Tok::Punct("/"), Tok::Ident(w)) => (w.clone(), true),
                (Tok::Ident(w), _) => (w.clone(), false),
                _ => break,
            };
            let after = self.ahead(if divide { 2 } else { 1 });
            if units::lookup_simple(&word).is_none() || matches!(after, Tok::Punct("(" | "[" | "."))
            {
                break;
            }
            if divide {
                self.bump();
            }
            let s = self.bump().span;
            span = span.to(s);
            text.push_str(if divide { "/" } else { " " });
            text.push_str(&word);
        }
        (text, span)
    }

    /// `^2` or `^-2` after a unit; `None` (nothing consumed) if no integer follows.
    fn unit_power(&mut self) -> Option<i32> {
        let (negative, at) = match self.ahead(1) {
            Tok::Punct("-") => (true, 2),
            _ => (false, 1),
        };
        let Tok::Number(n) = *self.ahead(at) else {
            return None;
        };
        if n.fract() != 0.0 || n > 99.0 {
            return None;
        }
        for _ in 0..=at {
            self.bump();
        }
        // A whole number below 100, so the conversion is exact.
        let n = n as i32;
        Some(if negative { -n } else { n })
    }

    pub(super) fn gravity(&mut self) -> StmtKind {
        self.bump();
        let value = self.expr(0);
        if self.end_stmt(value.kind != ExprKind::Error) {
            StmtKind::Gravity { value }
        } else {
            StmtKind::Error
        }
    }

    pub(super) fn mass(&mut self) -> StmtKind {
        self.bump();
        let body = if self.is_word("at") {
            self.bump();
            None
        } else {
            match self.ident("`at` or a body name") {
                Some(b) => Some(b),
                None => {
                    self.recover();
                    return StmtKind::Error;
                }
            }
        };
        let point = if body.is_none() {
            let p = self.expr(0);
            if p.kind == ExprKind::Error {
                self.recover();
                return StmtKind::Error;
            }
            Some(p)
        } else {
            None
        };
        if !self.expect_punct(":", MASS_FORMS) {
            self.recover();
            return StmtKind::Error;
        }
        let mass = self.expr(0);
        let at = match point {
            Some(p) => p,
            None => {
                if !self.expect_word("at", MASS_FORMS) {
                    self.recover();
                    return StmtKind::Error;
                }
                self.expr(0)
            }
        };
        let inertia = if body.is_some() && self.is_word("inertia") {
            self.bump();
            Some(self.expr(0))
        } else {
            None
        };
        let ok = all_parsed([&mass, &at].into_iter().chain(&inertia));
        let kind = StmtKind::Mass {
            body,
            mass,
            at,
            inertia,
        };
        self.end_with(ok, kind)
    }

    pub(super) fn link(&mut self) -> StmtKind {
        self.bump();
        let hint = "write `link inertia: 0.02 kg m^2;`, with `mass 0.3 kg at C` and `rotor 1e-5 kg m^2 gear 20` if any";
        if !(self.expect_word("inertia", hint) && self.expect_punct(":", hint)) {
            self.recover();
            return StmtKind::Error;
        }
        let inertia = self.expr(0);
        let Ok(weight) = self.optional_pair("mass", "at", hint) else {
            return StmtKind::Error;
        };
        let Ok(rotor) = self.optional_pair("rotor", "gear", hint) else {
            return StmtKind::Error;
        };
        let ok = all_parsed(
            std::iter::once(&inertia)
                .chain(weight.iter().flat_map(|(m, c)| [m, c]))
                .chain(rotor.iter().flat_map(|(j, n)| [j, n])),
        );
        let kind = StmtKind::Link {
            inertia,
            weight,
            rotor,
        };
        self.end_with(ok, kind)
    }

    pub(super) fn friction(&mut self) -> StmtKind {
        self.bump();
        let (mut viscous, mut coulomb) = (None, None);
        while let Tok::Ident(w) = self.peek().tok.clone() {
            let slot = match w.as_str() {
                "viscous" if viscous.is_none() => &mut viscous,
                "coulomb" if coulomb.is_none() => &mut coulomb,
                _ => break,
            };
            self.bump();
            *slot = Some(self.expr(0));
        }
        if viscous.is_none() && coulomb.is_none() {
            self.error_here(
                "`viscous` or `coulomb`",
                "write `friction viscous 0.01 N m s/rad coulomb 0.1 N m;`",
            );
            self.recover();
            return StmtKind::Error;
        }
        let ok = all_parsed(viscous.iter().chain(&coulomb));
        self.end_with(ok, StmtKind::Friction { viscous, coulomb })
    }

    /// At a statement's end: `kind` if it ends with `;` and its expressions parsed (`ok`),
    /// otherwise an error statement.
    fn end_with(&mut self, ok: bool, kind: StmtKind) -> StmtKind {
        if self.end_stmt(ok) {
            kind
        } else {
            StmtKind::Error
        }
    }
}

/// Whether none of `exprs` failed to parse.
fn all_parsed<'e>(exprs: impl IntoIterator<Item = &'e Expr>) -> bool {
    exprs.into_iter().all(|e| e.kind != ExprKind::Error)
}
