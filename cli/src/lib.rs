//! `pkmc`: the command-line front end of the pkm compiler, as a library so that its tests and
//! benchmarks can call the same code as the binary.
//!
//! - [`model`]: reading a model file and running the macro's pipeline on it
//!   ([`pkm_codegen::expand::compile_source`]), pretty-printing the expansion;
//! - [`ops`]: operation counts of every generated function, after and before common
//!   subexpression elimination, computed the way `pkm_codegen::emit` computes its `OP_COUNTS`;
//! - [`eval`]: a run-time evaluator of a model that interprets the expression graph with
//!   [`pkm_codegen::graph::eval`] (IKM, Jacobians, readings, TEJ) and prints JSON;
//! - [`fkm`]: `pkmc fkm`, the runtime's closed-form, Newton and redundant FKM on the
//!   interpreted graph (its Newton is also `pkmc calibrate`'s FKM);
//! - [`param_table`]: the joint and parameter lines of `pkmc check` (range, encoder
//!   resolution; nominal value, tolerance);
//! - [`params`]: parsing of the number lists (`--pose`, `--joints`, ...) and of `--params`;
//! - [`calibrate`]: `pkmc calibrate`, identification of any model file by interpretation of
//!   its graph (including the parameter Jacobians);
//! - [`emit_c`]: `pkmc emit-c`, the model printed as C99 by the C back end;
//! - [`workspace`]: `pkmc workspace`, the sampled and certified maps of the interpreted model.

pub mod calibrate;
pub mod emit_c;
pub mod eval;
pub mod fkm;
pub mod model;
pub mod ops;
pub mod param_table;
pub mod params;
pub mod workspace;
