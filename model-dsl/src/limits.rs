//! The compiler's limits, so that any input is compiled or refused in bounded time, stack and
//! memory (docs/model-language.md, §8.1 "Limits").
//!
//! Every recursive stage recurses at most as deep as an expression tree, and the tree is at
//! most [`MAX_DEPTH`] levels deep: the parser counts each nesting level and each term of a sum
//! or product, and lowering measures the IR of every expression with its `let`s substituted
//! ([`crate::heights::Heights`]). The stages that walk shared IR or graph nodes visit each node once.

/// The one depth limit: the levels of an expression tree (parentheses, brackets, calls,
/// indices, fields, unary minus, powers and the terms of a sum or product each count one;
/// nested blocks count one each).
pub const MAX_DEPTH: usize = 200;

/// Diagnostics reported in full; the rest are counted in one final "too many errors".
pub const MAX_ERRORS: usize = 50;

/// Characters of a source line shown in a diagnostic; longer lines are cut around the caret.
pub const MAX_SHOWN_LINE: usize = 120;

/// Distinct IR nodes of one model (the size budget).
pub const MAX_IR_NODES: usize = 1 << 17;
