//! The depth and size limits of lowered values ([`crate::limits`]): a chain of `let`s can
//! nest IR far deeper than any one statement, so the value of every expression is measured
//! (each IR node once, [`crate::heights::Heights`]).

use super::Lowerer;
use super::values::Value;
use crate::diagnostic::{Diagnostic, Span};
use crate::ir::ExprRef;
use crate::limits::{MAX_DEPTH, MAX_IR_NODES};

impl Lowerer<'_> {
    /// Whether `value`, of the expression at `span`, is within the limits; if not, the error
    /// is reported.
    /// A value's depth is the height of its scalar expressions, and for a rotation also the
    /// number of elementary rotations it composes (each becomes levels when applied).
    pub(super) fn within_limits(&mut self, span: Span, value: &Value) -> bool {
        let depth = match value {
            // The common case, without collecting.
            Value::Scalar(e, _) => self.heights.of(e),
            _ => self.depth_of(value),
        };
        self.report_limits(span, depth)
    }

    /// The depth of a value that is not a scalar.
    fn depth_of(&mut self, value: &Value) -> usize {
        let mut depth = 0;
        let mut scalars: Vec<&ExprRef> = Vec::new();
        let mut stack = vec![value];
        while let Some(v) = stack.pop() {
            match v {
                Value::Scalar(e, _) => scalars.push(e),
                Value::Vector(c, _) => scalars.extend(c),
                Value::Rotation(r) => {
                    depth = depth.max(r.0.len());
                    scalars.extend(r.0.iter().map(|(_, a)| a));
                }
                Value::Frame { origin, rot, angle } => {
                    depth = depth.max(rot.0.len());
                    scalars.extend(origin);
                    scalars.extend(rot.0.iter().map(|(_, a)| a));
                    scalars.extend(angle);
                }
                Value::Array(items) => stack.extend(items),
                Value::Error => {}
            }
        }
        for e in scalars {
            depth = depth.max(self.heights.of(e));
        }
        depth
    }

    /// Whether a value of `depth` at `span` is within the limits; if not, the error is
    /// reported.
    fn report_limits(&mut self, span: Span, depth: usize) -> bool {
        if depth > MAX_DEPTH {
            self.err(
                Diagnostic::new(
                    format!("expression nested too deeply: {depth} levels"),
                    span,
                )
                .label("counting the levels of the names it uses")
                .hint(format!(
                    "an expression is at most {MAX_DEPTH} levels deep, counting the levels of the `let`s it uses"
                )),
            );
            return false;
        }
        if self.heights.nodes() > MAX_IR_NODES {
            // Reported once: every later expression is refused silently.
            if self.over_budget {
                return false;
            }
            self.over_budget = true;
            self.err(
                Diagnostic::new(
                    format!(
                        "the model is too large: more than {MAX_IR_NODES} distinct expression nodes"
                    ),
                    span,
                )
                .label("the budget is exceeded here")
                .hint("a model this size is not a robot; look for a runaway chain of `let`s"),
            );
            return false;
        }
        true
    }
}
