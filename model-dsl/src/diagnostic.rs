//! Diagnostics located inside a model file, rendered like rustc's (file:line:col, the source
//! line, a caret under the offending part and a hint).

use crate::limits::{MAX_ERRORS, MAX_SHOWN_LINE};
use std::fmt::Write as _;

/// A byte range in the model source.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Span {
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
}

impl Span {
    /// A span from `start` to `end` (bytes).
    pub fn new(start: usize, end: usize) -> Self {
        Span { start, end }
    }

    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        Span::new(self.start.min(other.start), self.end.max(other.end))
    }
}

/// One error in a model file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    /// What is wrong, one line.
    pub message: String,
    /// Where.
    pub span: Span,
    /// Short text printed after the carets.
    pub label: String,
    /// How to fix it.
    pub hint: Option<String>,
    /// For a placeholder left by [`Capped`]: the number of errors it stands for (they were
    /// counted, not kept); 0 for an ordinary diagnostic.
    pub suppressed: usize,
}

impl Diagnostic {
    /// A diagnostic with a message and a location; add a label and a hint with the builders.
    pub fn new(message: impl Into<String>, span: Span) -> Self {
        Diagnostic {
            message: message.into(),
            span,
            label: String::new(),
            hint: None,
            suppressed: 0,
        }
    }

    /// Text under the carets.
    pub fn label(mut self, label: impl Into<String>) -> Self {
        self.label = label.into();
        self
    }

    /// How to fix it.
    pub fn hint(mut self, hint: impl Into<String>) -> Self {
        self.hint = Some(hint.into());
        self
    }

    /// Render against the source text, naming the file as `file`.
    pub fn render(&self, file: &str, source: &str) -> String {
        self.render_in(file, &Lines::new(source))
    }

    /// Render with the line table of the source built once (see [`Diagnostics::render`]).
    fn render_in(&self, file: &str, lines: &Lines<'_>) -> String {
        let source = lines.source;
        let offset = clamp_to_char(source, self.span.start);
        let (line_no, start, line_text) = lines.locate(offset);
        let col = source[start..offset].chars().count();
        let end_in_line = self.span.end.min(start + line_text.len());
        let width = source
            .get(offset.min(end_in_line)..end_in_line)
            .map_or(1, |s| s.chars().count())
            .max(1);
        let (shown, caret_start, width) = window(line_text.trim_end(), col, width);
        let gutter = line_no.to_string().len();
        let pad = " ".repeat(gutter);
        let mut out = String::new();
        let _ = writeln!(out, "error: {}", self.message);
        let _ = writeln!(out, "{pad}--> {file}:{line_no}:{}", col + 1);
        let _ = writeln!(out, "{pad} |");
        let _ = writeln!(out, "{line_no} | {shown}");
        let _ = write!(
            out,
            "{pad} | {}{}",
            " ".repeat(caret_start),
            "^".repeat(width)
        );
        if self.label.is_empty() {
            out.push('\n');
        } else {
            let _ = writeln!(out, " {}", self.label);
        }
        if let Some(hint) = &self.hint {
            let _ = writeln!(out, "{pad} = hint: {hint}");
        }
        out
    }
}

/// Every diagnostic of one compilation, in source order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl Diagnostics {
    /// Render all, separated by blank lines. The source's line table is built once, so the
    /// cost is linear in the source and the number of diagnostics.
    pub fn render(&self, file: &str, source: &str) -> String {
        let lines = Lines::new(source);
        let mut parts: Vec<String> = self.0.iter().map(|d| d.render_in(file, &lines)).collect();
        if self.0.len() > 1 {
            parts.push(format!(
                "error: aborting due to {} previous errors\n",
                self.0.len()
            ));
        }
        parts.join("\n")
    }

    /// Sort by position and drop exact duplicates, so output is stable; then keep the first
    /// [`MAX_ERRORS`] and count the rest (and those a [`Capped`] stage only counted) in one
    /// last diagnostic.
    pub fn normalise(&mut self) {
        self.0
            .sort_by(|a, b| a.span.cmp(&b.span).then(a.message.cmp(&b.message)));
        self.0.dedup();
        let counted: usize = self.0.iter().map(|d| d.suppressed).sum();
        let placeholder = self.0.iter().find(|d| d.suppressed > 0).map(|d| d.span);
        self.0.retain(|d| d.suppressed == 0);
        let total = self.0.len() + counted;
        if total <= MAX_ERRORS {
            return;
        }
        let first_hidden = self
            .0
            .get(MAX_ERRORS)
            .map(|d| d.span)
            .or(placeholder)
            .unwrap_or_default();
        self.0.truncate(MAX_ERRORS);
        self.0.push(
            Diagnostic::new(
                format!(
                    "too many errors: {} more not shown ({total} in all)",
                    total - self.0.len()
                ),
                first_hidden,
            )
            .label("the next error is here")
            .hint(format!(
                "fix the errors above and compile again (the first {MAX_ERRORS} are shown)"
            )),
        );
    }
}

/// One stage's access to the shared list of diagnostics: it keeps the stage's first
/// [`MAX_ERRORS`] and only counts the rest, so a file of a million bad tokens does not hold a
/// million diagnostics. A stage reports in source order, so the dropped ones would not be
/// shown anyway; [`Capped::finish`] leaves their count for [`Diagnostics::normalise`].
#[derive(Debug)]
pub struct Capped<'e> {
    list: &'e mut Vec<Diagnostic>,
    kept: usize,
    dropped: usize,
    first_dropped: Span,
}

impl<'e> Capped<'e> {
    /// A view of `list`.
    pub fn new(list: &'e mut Vec<Diagnostic>) -> Self {
        Capped {
            list,
            kept: 0,
            dropped: 0,
            first_dropped: Span::default(),
        }
    }

    /// Report `d` (kept or counted).
    pub fn push(&mut self, d: Diagnostic) {
        if self.kept < MAX_ERRORS {
            self.kept += 1;
            self.list.push(d);
        } else {
            if self.dropped == 0 {
                self.first_dropped = d.span;
            }
            self.dropped += 1;
        }
    }

    /// Whether no diagnostic is in the shared list.
    pub fn is_empty(&self) -> bool {
        self.list.is_empty() && self.dropped == 0
    }

    /// Leave the count of the dropped diagnostics in the list, as one placeholder.
    pub fn finish(self) {
        if self.dropped > 0 {
            let mut d = Diagnostic::new("errors not kept", self.first_dropped);
            d.suppressed = self.dropped;
            self.list.push(d);
        }
    }
}

/// The start of every line of a source, so locating an offset is a binary search.
struct Lines<'a> {
    source: &'a str,
    starts: Vec<usize>,
}

impl<'a> Lines<'a> {
    fn new(source: &'a str) -> Self {
        let starts = std::iter::once(0)
            .chain(source.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        Lines { source, starts }
    }

    /// (1-based line, line start, text of the line) of a char-boundary `offset`.
    fn locate(&self, offset: usize) -> (usize, usize, &'a str) {
        let line = self.starts.partition_point(|&s| s <= offset).max(1);
        let start = self.starts[line - 1];
        let end = self
            .starts
            .get(line)
            .map_or(self.source.len(), |&next| next - 1);
        (line, start, &self.source[start..end])
    }
}

fn clamp_to_char(source: &str, offset: usize) -> usize {
    let mut o = offset.min(source.len());
    while o > 0 && !source.is_char_boundary(o) {
        o -= 1;
    }
    o
}

/// The part of `line` shown for a caret at char `col`, `width` chars wide: the whole line
/// when it has at most [`MAX_SHOWN_LINE`] chars, else a window around the caret with `...`
/// where it is cut. Returns (text, caret column in it, caret width).
fn window(line: &str, col: usize, width: usize) -> (String, usize, usize) {
    let len = line.chars().count();
    if len <= MAX_SHOWN_LINE {
        return (line.to_string(), col, width);
    }
    let context = MAX_SHOWN_LINE / 3;
    let from = col.saturating_sub(context);
    let to = (from + MAX_SHOWN_LINE).min(len);
    let mut text: String = line.chars().skip(from).take(to - from).collect();
    let mut caret = col - from;
    if from > 0 {
        text.insert_str(0, "...");
        caret += 3;
    }
    if to < len {
        text.push_str("...");
    }
    let width = width.min(to.saturating_sub(col)).max(1);
    (text, caret, width)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_location_caret_and_hint() {
        let src = "robot a;\nparam l = 3 mmm;\n";
        let d = Diagnostic::new("unknown unit `mmm`", Span::new(21, 24))
            .label("not a unit")
            .hint("units are mm, cm, m, deg, rad");
        let text = d.render("a.robot", src);
        assert_eq!(
            text,
            "error: unknown unit `mmm`\n --> a.robot:2:13\n  |\n2 | param l = 3 mmm;\n  |             ^^^ not a unit\n  = hint: units are mm, cm, m, deg, rad\n"
        );
    }

    #[test]
    fn span_past_end_does_not_panic() {
        let d = Diagnostic::new("unexpected end of file", Span::new(100, 200));
        let text = d.render("a.robot", "robot a");
        assert!(text.contains("a.robot:1:8"), "{text}");
    }
}
