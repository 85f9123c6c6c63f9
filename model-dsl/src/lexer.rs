//! Stage 1: model text -> tokens with spans. Never fails: bad characters become error tokens
//! so the parser can report them all and keep going.

use crate::diagnostic::{Capped, Diagnostic, Span};

/// Token kinds of the model language.
#[derive(Clone, Debug, PartialEq)]
pub enum Tok {
    /// A name: letters, digits and `_`, not starting with a digit.
    Ident(String),
    /// A number literal (no sign, no unit).
    Number(f64),
    /// A `"..."` string.
    Str(String),
    /// A `/// ...` doc comment line (text after the slashes, trimmed).
    Doc(String),
    /// One of `{ } ( ) [ ] , ; : = + - * / ^ .` or `..`.
    Punct(&'static str),
    /// End of input.
    Eof,
}

/// A token and where it stands.
#[derive(Clone, Debug, PartialEq)]
pub struct Token {
    /// What it is.
    pub tok: Tok,
    /// Where.
    pub span: Span,
    /// Whether it is the first token on its line (error recovery resynchronises there).
    pub line_start: bool,
}

const PUNCTS: [&str; 18] = [
    "..", "{", "}", "(", ")", "[", "]", ",", ";", ":", "=", "+", "-", "*", "/", "^", ">", "<",
];

/// Split `source` into tokens. Lexical errors are pushed to `errors`; the token stream always
/// ends with `Eof`.
pub fn lex(source: &str, errors: &mut Vec<Diagnostic>) -> Vec<Token> {
    let mut errors = Capped::new(errors);
    let bytes = source.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        if source[i..].starts_with("///") {
            let end = source[i..].find('\n').map_or(source.len(), |n| i + n);
            let text = source[i + 3..end].trim().to_string();
            out.push(Token {
                tok: Tok::Doc(text),
                span: Span::new(i, end),
                line_start: false,
            });
            i = end;
            continue;
        }
        if source[i..].starts_with("//") {
            i = source[i..].find('\n').map_or(source.len(), |n| i + n);
            continue;
        }
        if c.is_ascii_alphabetic() || c == b'_' {
            let start = i;
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            out.push(Token {
                tok: Tok::Ident(source[start..i].to_string()),
                span: Span::new(start, i),
                line_start: false,
            });
            continue;
        }
        if c.is_ascii_digit() || (c == b'.' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit)) {
            let (token, next) = lex_number(source, i, &mut errors);
            out.push(token);
            i = next;
            continue;
        }
        if c == b'"' {
            let start = i;
            i += 1;
            while i < bytes.len() && bytes[i] != b'"' && bytes[i] != b'\n' {
                i += 1;
            }
            if i < bytes.len() && bytes[i] == b'"' {
                out.push(Token {
                    tok: Tok::Str(source[start + 1..i].to_string()),
                    span: Span::new(start, i + 1),
                    line_start: false,
                });
                i += 1;
            } else {
                errors.push(
                    Diagnostic::new("unterminated string", Span::new(start, i))
                        .label("string starts here")
                        .hint("close the string with `\"` on the same line"),
                );
                // Keep the text as a string so parsing goes on normally.
                out.push(Token {
                    tok: Tok::Str(source[start + 1..i].to_string()),
                    span: Span::new(start, i),
                    line_start: false,
                });
            }
            continue;
        }
        if let Some(p) = PUNCTS.iter().find(|p| source[i..].starts_with(**p)) {
            out.push(Token {
                tok: Tok::Punct(p),
                span: Span::new(i, i + p.len()),
                line_start: false,
            });
            i += p.len();
            continue;
        }
        if c == b'.' {
            out.push(Token {
                tok: Tok::Punct("."),
                span: Span::new(i, i + 1),
                line_start: false,
            });
            i += 1;
            continue;
        }
        // Anything else: one (possibly multi-byte) character the language does not use.
        let ch = source[i..].chars().next().unwrap_or('?');
        let len = ch.len_utf8();
        errors.push(
            Diagnostic::new(
                format!("unexpected character `{}`", ch.escape_default()),
                Span::new(i, i + len),
            )
            .label("not part of the model language")
            .hint("names use ASCII letters, digits and `_`; operators are + - * / ^"),
        );
        i += len;
    }
    out.push(Token {
        tok: Tok::Eof,
        span: Span::new(source.len(), source.len()),
        line_start: false,
    });
    mark_line_starts(source, &mut out);
    errors.finish();
    out
}

/// Mark tokens that start a line.
fn mark_line_starts(source: &str, tokens: &mut [Token]) {
    let mut prev_end = 0;
    for t in tokens.iter_mut() {
        let gap = source
            .get(prev_end.min(t.span.start)..t.span.start)
            .unwrap_or("");
        t.line_start = prev_end == 0 || gap.contains('\n');
        prev_end = t.span.end;
    }
}

fn lex_number(source: &str, start: usize, errors: &mut Capped<'_>) -> (Token, usize) {
    let bytes = source.as_bytes();
    let mut i = start;
    while i < bytes.len() && bytes[i].is_ascii_digit() {
        i += 1;
    }
    // A fraction, but not the range operator `1..4`.
    if i < bytes.len() && bytes[i] == b'.' && bytes.get(i + 1) != Some(&b'.') {
        i += 1;
        while i < bytes.len() && bytes[i].is_ascii_digit() {
            i += 1;
        }
    }
    if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
        let mut j = i + 1;
        if j < bytes.len() && (bytes[j] == b'+' || bytes[j] == b'-') {
            j += 1;
        }
        if j < bytes.len() && bytes[j].is_ascii_digit() {
            while j < bytes.len() && bytes[j].is_ascii_digit() {
                j += 1;
            }
            i = j;
        }
    }
    // Letters glued to digits (`12abc`, `1.2.3`) make a malformed number.
    let mut end = i;
    while end < bytes.len()
        && (bytes[end].is_ascii_alphanumeric()
            || bytes[end] == b'_'
            || (bytes[end] == b'.' && bytes.get(end + 1) != Some(&b'.')))
    {
        end += 1;
    }
    let span = Span::new(start, end);
    if end > i && !is_glued_unit(&source[i..end]) {
        errors.push(
            Diagnostic::new(format!("malformed number `{}`", &source[start..end]), span)
                .label("not a number")
                .hint(
                    "write numbers like 12, 0.5 or 1.5e-3, and put a space before a unit: `300 mm`",
                ),
        );
        return (
            Token {
                tok: Tok::Number(0.0),
                span,
                line_start: false,
            },
            end,
        );
    }
    let value: f64 = source[start..i].parse().unwrap_or(f64::NAN);
    if !value.is_finite() {
        errors.push(
            Diagnostic::new(
                format!("number `{}` is out of range", &source[start..i]),
                Span::new(start, i),
            )
            .label("does not fit in an f64")
            .hint("model values must be finite"),
        );
        return (
            Token {
                tok: Tok::Number(0.0),
                span: Span::new(start, i),
                line_start: false,
            },
            i,
        );
    }
    if end > i {
        // `300mm`: accept the glued unit as a separate identifier token would be; split it.
        return (
            Token {
                tok: Tok::Number(value),
                span: Span::new(start, i),
                line_start: false,
            },
            i,
        );
    }
    (
        Token {
            tok: Tok::Number(value),
            span,
            line_start: false,
        },
        end,
    )
}

fn is_glued_unit(text: &str) -> bool {
    crate::units::lookup_simple(text).is_some()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(src: &str) -> Vec<Tok> {
        let mut e = Vec::new();
        lex(src, &mut e).into_iter().map(|t| t.tok).collect()
    }

    #[test]
    fn numbers_units_and_ranges() {
        assert_eq!(
            kinds("1..4 2.5e-3 300mm"),
            vec![
                Tok::Number(1.0),
                Tok::Punct(".."),
                Tok::Number(4.0),
                Tok::Number(2.5e-3),
                Tok::Number(300.0),
                Tok::Ident("mm".into()),
                Tok::Eof
            ]
        );
    }

    #[test]
    fn bad_input_is_reported_not_panicked() {
        let mut e = Vec::new();
        let toks = lex("a $ \"open\n 12abc 1e999 é", &mut e);
        assert_eq!(e.len(), 5, "{e:?}");
        assert_eq!(toks.last().map(|t| &t.tok), Some(&Tok::Eof));
    }
}
