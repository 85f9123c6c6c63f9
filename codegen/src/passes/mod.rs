//! The stages from a validated model to the plan of the generated functions, in pipeline
//! order (see [`crate::pipeline`]).

/// Stage: IR expressions -> graph nodes, and the closure constraints.
pub mod closures;

/// Stage: the implicit unknowns' equations, their derivative rules and their Newton solve.
pub mod implicit;

/// Stage: closed-form IKM by recognising the closure equation's shape in the actuator variable.
pub mod ikm;

/// The closed-form joint solves, one description for tokens, `f64` and op counts.
pub mod closed_form;

/// The chains solved in `f64` at given parameters and poses, and how their numbers are shown
/// in diagnostics (shared by the branch choice and the reference checks).
pub mod numeric;

/// The closed-form solves on intervals: the joint interval of a box of poses, or a proof that
/// the IKM refuses the whole box.
pub mod interval_solve;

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

/// Stage: the translational platforms' closed-form FKM (three spheres).
pub mod sphere_fkm;

/// Stage "fuse": the graph rewrite of the fused IKM + Jacobians function.
pub mod rewrite;

/// Stage: the generated functions' programs and op counts, built once.
pub mod plan;
