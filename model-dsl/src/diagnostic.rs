//! Diagnostics located inside a model file, rendered like rustc's (file:line:col, the source
//! line, a caret under the offending part and a hint).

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
}

impl Diagnostic {
    /// A diagnostic with a message and a location; add a label and a hint with the builders.
    pub fn new(message: impl Into<String>, span: Span) -> Self {
        Diagnostic {
            message: message.into(),
            span,
            label: String::new(),
            hint: None,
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
        let (line_no, col, line_text) = locate(source, self.span.start);
        let caret_start = line_text[..col_byte(line_text, col)].chars().count();
        let end_in_line = self
            .span
            .end
            .min(line_start(source, self.span.start) + line_text.len());
        let width = source
            .get(self.span.start.min(end_in_line)..end_in_line)
            .map_or(1, |s| s.chars().count())
            .max(1);
        let gutter = line_no.to_string().len();
        let pad = " ".repeat(gutter);
        let mut out = String::new();
        let _ = writeln!(out, "error: {}", self.message);
        let _ = writeln!(out, "{pad}--> {file}:{line_no}:{}", col + 1);
        let _ = writeln!(out, "{pad} |");
        let _ = writeln!(out, "{line_no} | {}", line_text.trim_end());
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
    /// Render all, separated by blank lines.
    pub fn render(&self, file: &str, source: &str) -> String {
        let mut parts: Vec<String> = self.0.iter().map(|d| d.render(file, source)).collect();
        if self.0.len() > 1 {
            parts.push(format!(
                "error: aborting due to {} previous errors\n",
                self.0.len()
            ));
        }
        parts.join("\n")
    }

    /// Sort by position and drop exact duplicates, so output is stable.
    pub fn normalise(&mut self) {
        self.0
            .sort_by(|a, b| a.span.cmp(&b.span).then(a.message.cmp(&b.message)));
        self.0.dedup();
    }
}

fn line_start(source: &str, offset: usize) -> usize {
    let offset = clamp_to_char(source, offset);
    source[..offset].rfind('\n').map_or(0, |i| i + 1)
}

fn clamp_to_char(source: &str, offset: usize) -> usize {
    let mut o = offset.min(source.len());
    while o > 0 && !source.is_char_boundary(o) {
        o -= 1;
    }
    o
}

/// (1-based line, 0-based char column, text of the line).
fn locate(source: &str, offset: usize) -> (usize, usize, &str) {
    let offset = clamp_to_char(source, offset);
    let start = line_start(source, offset);
    let end = source[start..]
        .find('\n')
        .map_or(source.len(), |i| start + i);
    let line_no = source[..start].matches('\n').count() + 1;
    let col = source[start..offset].chars().count();
    (line_no, col, &source[start..end])
}

fn col_byte(line: &str, col: usize) -> usize {
    line.char_indices().nth(col).map_or(line.len(), |(i, _)| i)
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
