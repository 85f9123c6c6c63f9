//! `pkm-codegen`: compiles parallel-robot model files into Rust code.
//!
//! The driver is [`pipeline`]; its stages, one module each: [`closures`] (IR -> graph of the
//! closure constraints), [`ikm`] (closed-form IKM by equation-shape recognition), [`branch_choice`] (the
//! `branch where` roots), [`reference_check`] (the `check ikm` cases),
//! [`differentiate`] (Jacobians and sensor models), [`rewrite`] (the fuse stage's graph
//! rewrite), [`plan`] (the generated functions' programs and op counts) and [`emit`] (module
//! tokens); [`expand`](mod@expand) is the macro's entry.
//!
//! The symbolic core is a hash-consed scalar expression graph ([`expr`]) whose operations are
//! declared once ([`pkm_dsl::op`], [`op_rules`]), with symbolic differentiation ([`diff`]), a
//! numeric interpreter ([`eval`]), a straight-line scheduler ([`schedule`]) and a token
//! emitter ([`emit_program`]). The closed-form joint solves are described once
//! ([`closed_form`]) and run as tokens, as `f64` and as op counts.

/// Hash-consed scalar expression graph with constant folding.
pub mod expr;

/// The code generator's per-operation rules: derivative, emitted tokens, cost.
pub mod op_rules;

/// Symbolic differentiation over the expression graph.
pub mod diff;

/// Numeric `f64` interpreter for expression graphs.
pub mod eval;

/// Arithmetic operation counts (the cost unit of the op table and the programs).
pub mod op_count;

/// Straight-line programs, dead-code removal and operation counts.
pub mod schedule;

/// Rust token emission for scheduled programs.
pub mod emit_program;

/// The driver: the list of stages from model text to module tokens.
pub mod pipeline;

/// Stage: IR expressions -> graph nodes, and the closure constraints.
pub mod closures;

/// Stage: closed-form IKM by recognising the closure equation's shape in the actuator variable.
pub mod ikm;

/// The closed-form joint solves, one description for tokens, `f64` and op counts.
pub mod closed_form;

/// Stage: the root of each `branch where` chain, decided at build time in `f64`.
pub mod branch_choice;

/// Stage: the `check ikm` reference cases, run at build time in `f64`.
pub mod reference_check;

/// Stage: constraint and sensor Jacobians.
pub mod differentiate;

/// Stage: the rigid-body dynamics' model-specific terms, from the inertial data.
pub mod dynamics;
/// Stage "differentiate", orientation part: the pose body's R(x), E(x), origin and its rates.
pub mod rotation;

/// Stage "fuse": the graph rewrite of the fused IKM + Jacobians function.
pub mod rewrite;

/// Stage: the generated functions' programs and op counts, built once.
pub mod plan;

/// Operation counts of the generated functions (rustdoc, `OP_COUNTS`, `pkmc ops`).
pub mod ops;

/// Stage: emission of the per-robot Rust module.
pub mod emit;

/// The macro's entry: input -> model text -> pipeline -> tokens (or diagnostics).
pub mod expand;

/// The stand-in module emitted after a model error, with the failed model's public shape.
pub mod stand_in;

pub use expand::expand;
