//! The symbolic core: a hash-consed scalar expression graph and what works on it, independent
//! of robots. Every operation is declared once, in [`pkm_dsl::op`] (name, arity, evaluation,
//! folding, identities) and [`op_rules`] (derivative, emitted tokens, cost).

/// Hash-consed scalar expression graph with constant folding.
pub mod expr;

/// The code generator's per-operation rules: derivative, emitted tokens, cost.
pub mod op_rules;

/// Symbolic differentiation over the expression graph.
pub mod diff;

/// Numeric `f64` interpreter for expression graphs.
pub mod eval;

/// Interval evaluation of expression graphs, with outward rounding.
pub mod interval;

/// Replacing variables by other nodes (e.g. the pose by zero).
pub mod substitute;

/// Arithmetic operation counts (the cost unit of the op table and the programs).
pub mod op_count;

/// Straight-line programs, dead-code removal and operation counts.
pub mod schedule;
