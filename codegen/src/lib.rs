//! `pkm-codegen`: compiles parallel-robot model files into Rust code.
//!
//! The driver is [`pipeline`], whose functions read as the list of stages. The crate has three
//! layers, one folder each:
//!
//! - [`graph`]: the symbolic core, a hash-consed scalar expression graph whose operations are
//!   declared once ([`pkm_dsl::op`], [`graph::op_rules`]), with symbolic differentiation,
//!   a numeric interpreter, a straight-line scheduler and operation counts;
//! - [`passes`]: the stages from the model to the plan: closures, closed-form IKM, branch
//!   choice, reference checks, Jacobians, orientation, dynamics, the fuse rewrite and the plan
//!   of the generated functions;
//! - [`emit`]: the printers of the plan: the robot's Rust module, its programs, and the
//!   stand-in module after a model error.
//!
//! [`expand`](mod@expand) is the macro's entry and [`ops`] the operation counts `pkmc ops`
//! prints.

pub mod graph;

pub mod passes;

pub mod emit;

/// The driver: the list of stages from model text to module tokens.
pub mod pipeline;

/// Operation counts of the generated functions (rustdoc, `OP_COUNTS`, `pkmc ops`).
pub mod ops;

/// The macro's entry: input -> model text -> pipeline -> tokens (or diagnostics).
pub mod expand;

/// Regions of the pose space proven reachable and regular, by interval branch and bound.
pub mod certify;

pub use expand::expand;
