//! `pkm-codegen`: compiles parallel-robot model files into Rust code.
//!
//! The symbolic core is a hash-consed scalar expression graph ([`expr`]) with
//! symbolic differentiation ([`diff`]), a numeric interpreter ([`eval`]), a
//! straight-line scheduler ([`schedule`]) and a token emitter ([`emit_program`]).

/// Hash-consed scalar expression graph with constant folding.
pub mod expr;

/// Symbolic differentiation over the expression graph.
pub mod diff;

/// Numeric `f64` interpreter for expression graphs.
pub mod eval;

/// Straight-line programs, dead-code removal and operation counts.
pub mod schedule;

/// Rust token emission for scheduled programs.
pub mod emit_program;
