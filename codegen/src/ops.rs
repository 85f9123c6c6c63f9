//! Operation counts of the generated functions, after and before common-subexpression
//! elimination: the single source of the figures in each function's rustdoc, the generated
//! `OP_COUNTS` and `pkmc ops`. They are read from the [`Plan`](crate::passes::plan::Plan), which
//! schedules each function once; the closed-form solves are counted on their description
//! ([`closed_form::cost`](crate::passes::closed_form::cost)).

pub use crate::graph::op_count::FunctionOps;
use crate::passes::differentiate::Kinematics;
use pkm_dsl::ir::Model;

/// Counts of `ikm`, `constraints`, `constraint_jacobians`, `rkm`, `sensor_jacobians`,
/// `param_jacobians` and `control_step` (its steps after the IKM), in the order of the generated `OP_COUNTS` (plans the functions of `kin`).
pub fn op_counts(model: &Model, kin: &Kinematics) -> Vec<FunctionOps> {
    crate::pipeline::plan(model, kin).op_counts()
}
