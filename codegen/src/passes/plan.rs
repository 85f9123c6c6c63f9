//! Stage "plan": the generated functions, each with its outputs, its scheduled straight-line
//! program and its operation counts, built once and read by the emitter, by the generated
//! `OP_COUNTS` and by `pkmc ops` (through [`crate::ops`]).
//!
//! Adding a generated function is one [`Function`](crate::passes::plan::Function) variant (its name, whether it is in
//! `OP_COUNTS`), its outputs in [`Plan::build`](crate::passes::plan::Plan::build), and its emission in `emit`.

use crate::graph::expr::Node;
use crate::graph::expr::{Graph, NodeId, Terms};
use crate::graph::op_count::FunctionOps;
use crate::graph::schedule::{Program, count_scheduled, count_tree, schedule};
use crate::passes::closed_form;
use crate::passes::differentiate::Kinematics;
use crate::passes::dynamics::DynamicsNodes;
use crate::passes::ikm;
use crate::passes::ikm::ChainSolution;
use crate::passes::rewrite::{self, Rewritten};
use crate::passes::rotation::FrameNodes;
use pkm_dsl::ir::Model;
use std::collections::HashSet;

/// A generated function with a scheduled program.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Function {
    /// The IKM coefficients (the closed-form solves follow them).
    Ikm,
    /// The closure residuals f(x, q).
    Constraints,
    /// `J_x` then `J_q`.
    ConstraintJacobians,
    /// The readings `ratio * h(x, q)`.
    Rkm,
    /// `dh/dx` then `dh/dq`.
    SensorJacobians,
    /// `df/dp` then `dh/dp` (calibration).
    ParamJacobians,
    /// The constraint Jacobians at q = IKM(x), on the fused graph, after the IKM's steps.
    IkmConstraintJacobians,
    /// `J_x`, the diagonal of `J_q`, `dh/dx` and `dh/dq` at (x, q), one program (the fused
    /// redundant-sensor error `tej_error`).
    TejJacobians,
    /// `J_x`, the diagonal of `J_q`, the readings, `dh/dx` and `dh/dq` at q = IKM(x), on the
    /// step graph (sin q, cos q as leaves), after the IKM's steps (the fused `control_step`).
    ControlStep,
    /// `D2f[v, v]`, the closure's second derivative along the rates (dynamics).
    ClosureAcceleration,
    /// `M_xx`, `M_xq`, `M_qq`: the mass matrix of the cut chains (dynamics).
    InertiaBlocks,
    /// `h_x`, `h_q`: the velocity and gravity forces of the cut chains (dynamics).
    InertialForces,
    /// The gravitational potential energy (dynamics).
    PotentialEnergy,
    /// Each motor's viscous and Coulomb coefficients (dynamics).
    Friction,
    /// The pose body's rotation `R(x)`, row-major 3 x 3 (models with an orientation only).
    Rotation,
    /// The Euler-rate map `E(x)`, row-major 3 x N: `omega = E(x) xdot`.
    EulerRates,
    /// The pose body's origin `t(x)` then `dt/dx` (row-major 3 x N).
    FrameOrigin,
    /// The closures as spheres in the pose at q: per chain the centre (3) then the radius^2,
    /// then (when every chain's root is fixed at build time) per chain the working-mode
    /// margin's gradient (3) and offset (translational platforms only,
    /// [`crate::passes::sphere_fkm`]).
    FkmSpheres,
    /// `f(x, q)` then `J_x` (row-major), one program: a Newton iteration of the FKM.
    ConstraintsAndJacobian,
}

impl Function {
    /// Every function, in `OP_COUNTS` order (the fused ones last).
    pub const ALL: [Function; 19] = [
        Function::Ikm,
        Function::Constraints,
        Function::ConstraintJacobians,
        Function::Rkm,
        Function::SensorJacobians,
        Function::ParamJacobians,
        Function::IkmConstraintJacobians,
        Function::TejJacobians,
        Function::ControlStep,
        Function::ClosureAcceleration,
        Function::InertiaBlocks,
        Function::InertialForces,
        Function::PotentialEnergy,
        Function::Friction,
        Function::Rotation,
        Function::EulerRates,
        Function::FrameOrigin,
        Function::FkmSpheres,
        Function::ConstraintsAndJacobian,
    ];

    /// The name, as in `OP_COUNTS`.
    pub fn name(self) -> &'static str {
        match self {
            Function::Ikm => "ikm",
            Function::Constraints => "constraints",
            Function::ConstraintJacobians => "constraint_jacobians",
            Function::Rkm => "rkm",
            Function::SensorJacobians => "sensor_jacobians",
            Function::ParamJacobians => "param_jacobians",
            Function::IkmConstraintJacobians => "ikm_constraint_jacobians",
            Function::TejJacobians => "tej_error",
            Function::ControlStep => "control_step",
            Function::ClosureAcceleration => "closure_acceleration",
            Function::InertiaBlocks => "inertia_blocks",
            Function::InertialForces => "inertial_forces",
            Function::PotentialEnergy => "potential_energy",
            Function::Friction => "friction",
            Function::Rotation => "rotation",
            Function::EulerRates => "euler_rates",
            Function::FrameOrigin => "frame_origin",
            Function::FkmSpheres => "fkm_spheres",
            Function::ConstraintsAndJacobian => "constraints_and_jacobian",
        }
    }

    /// Whether it is listed in `OP_COUNTS`. The fused IKM + Jacobians, `tej_error` and Newton's `f` + `J_x` share
    /// the other functions' steps and are not; `control_step` is, with the steps it adds after
    /// the IKM (the `ikm` row counts the IKM itself).
    pub fn in_op_counts(self) -> bool {
        !matches!(
            self,
            Function::IkmConstraintJacobians
                | Function::TejJacobians
                | Function::ConstraintsAndJacobian
        )
    }

    /// Whether it is one of the dynamics' functions (planned only for a model with inertial
    /// data).
    pub fn is_dynamics(self) -> bool {
        matches!(
            self,
            Function::ClosureAcceleration
                | Function::InertiaBlocks
                | Function::InertialForces
                | Function::PotentialEnergy
                | Function::Friction
        )
    }

    /// Whether it describes the pose body's frame (planned, emitted and counted only for a
    /// model with an orientation).
    pub fn is_frame(self) -> bool {
        matches!(
            self,
            Function::Rotation | Function::EulerRates | Function::FrameOrigin
        )
    }

    /// Whether it is the closed-form FKM's (planned, emitted and counted only for a model whose
    /// closures are spheres in the pose).
    pub fn is_sphere_fkm(self) -> bool {
        self == Function::FkmSpheres
    }

    /// Whether its nodes live in the fused graph ([`Plan::fused_graph`]).
    pub fn on_fused_graph(self) -> bool {
        self == Function::IkmConstraintJacobians
    }

    /// Whether its program follows the IKM's, whose steps it drops.
    fn after_ikm(self) -> bool {
        matches!(
            self,
            Function::IkmConstraintJacobians | Function::ControlStep
        )
    }
}

/// One planned function.
#[derive(Clone, Debug)]
pub struct PlannedFunction {
    /// Which function.
    pub function: Function,
    /// Its results, in the caller's order.
    pub outputs: Vec<NodeId>,
    /// The steps computing them.
    pub program: Program,
    /// Its operation counts (including the closed-form solves for the IKM).
    pub ops: FunctionOps,
}

/// Every generated function's program.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The kinematics graph plus the readings `ratio * h`.
    pub graph: Graph,
    /// The rewritten graph of the fused function.
    pub fused_graph: Graph,
    /// The rewritten graph of the fused control step (a copy of [`Plan::graph`] plus its
    /// rewritten nodes).
    pub step_graph: Graph,
    /// Whether `J_q` is diagonal (literal zeros off the diagonal): the fused step functions
    /// take only its diagonal, and are emitted only then.
    pub jq_diagonal: bool,
    /// Whether the model has inertial data (the dynamics' functions are planned and emitted).
    pub has_dynamics: bool,
    /// The graph of the dynamics' functions (empty without inertial data).
    pub dynamics_graph: Graph,
    /// Indexed by `Function as usize` (built from [`Function::ALL`], in that order).
    functions: [PlannedFunction; 19],
    /// Whether the model has an orientation ([`Function::is_frame`]).
    pub has_frame: bool,
    /// The graph of the frame functions (empty without an orientation).
    pub frame_graph: Graph,
    /// Whether the closures are spheres in the pose ([`Function::is_sphere_fkm`]).
    pub has_spheres: bool,
    /// The graph of the spheres (empty without them).
    pub sphere_graph: Graph,
    /// Whether [`Function::FkmSpheres`] has the working-mode margins (every root fixed).
    pub has_working_mode: bool,
}

impl Plan {
    /// Plans every function of `kin`; `fused` is the fuse stage's rewrite of the constraint
    /// Jacobians (on a copy of `kin.graph`).
    pub fn build(model: &Model, kin: &Kinematics, fused: Rewritten) -> Plan {
        let mut graph = kin.graph.clone();
        let readings: Vec<NodeId> = model
            .sensors
            .iter()
            .zip(&kin.sensors)
            .map(|(s, &h)| {
                let ratio = graph.constant(s.ratio);
                graph.mul(ratio, h)
            })
            .collect();
        let ikm_outputs = ikm::coefficients(&kin.ikm);
        let ikm_steps: HashSet<NodeId> = schedule(&graph, &ikm_outputs).steps.into_iter().collect();
        let solve_cost = kin
            .ikm
            .iter()
            .map(closed_form::cost)
            .fold(Default::default(), |a, b| a + b);
        let jq_diagonal = is_diagonal(&graph, &kin.jq, kin.n);
        let jq_diag: Vec<NodeId> = (0..kin.n)
            .filter_map(|i| kin.jq.get(i * kin.n + i).copied())
            .collect();
        let step_jacobians = [kin.jx.as_slice(), &jq_diag, &readings, &kin.hx, &kin.hq].concat();
        let step =
            rewrite::substitute_joint_trig(&graph, &step_jacobians, &revolute_chains(&kin.ikm));
        let tej_jacobians = [kin.jx.as_slice(), &jq_diag, &kin.hx, &kin.hq].concat();
        let dynamics = kin.dynamics.as_ref();
        let dynamics_graph = dynamics.map(|d| d.graph.clone()).unwrap_or_default();
        let dynamic =
            |f: fn(&DynamicsNodes) -> &Vec<NodeId>| dynamics.map(f).cloned().unwrap_or_default();
        let frame_graph = kin
            .frame
            .as_ref()
            .map(|f| f.graph.clone())
            .unwrap_or_default();
        let sphere_graph = kin
            .spheres
            .as_ref()
            .map(|s| s.graph.clone())
            .unwrap_or_default();
        let sphere_outputs: Vec<NodeId> = kin
            .spheres
            .as_ref()
            .map(|s| [s.outputs.clone(), s.margins.clone().unwrap_or_default()].concat())
            .unwrap_or_default();
        let functions = Function::ALL.map(|function| {
            let (outputs, g) = match function {
                Function::ClosureAcceleration => {
                    (dynamic(|d| &d.closure_acceleration), &dynamics_graph)
                }
                Function::InertiaBlocks => (dynamic(|d| &d.inertia_blocks), &dynamics_graph),
                Function::InertialForces => (dynamic(|d| &d.inertial_forces), &dynamics_graph),
                Function::PotentialEnergy => (dynamic(|d| &d.potential_energy), &dynamics_graph),
                Function::Friction => (dynamic(|d| &d.friction), &dynamics_graph),
                Function::Ikm => (ikm_outputs.clone(), &graph),
                Function::Constraints => (kin.constraints.clone(), &graph),
                Function::ConstraintJacobians => (kin.constraint_jacobian_outputs(), &graph),
                Function::Rkm => (readings.clone(), &graph),
                Function::SensorJacobians => (kin.sensor_jacobian_outputs(), &graph),
                Function::ParamJacobians => (kin.param_jacobian_outputs(), &graph),
                Function::IkmConstraintJacobians => (fused.outputs.clone(), &fused.graph),
                Function::TejJacobians => (tej_jacobians.clone(), &graph),
                Function::ControlStep => (step.outputs.clone(), &step.graph),
                Function::Rotation => (frame_outputs(kin, |f| f.rotation.clone()), &frame_graph),
                Function::EulerRates => {
                    (frame_outputs(kin, |f| f.euler_rates.clone()), &frame_graph)
                }
                Function::FrameOrigin => {
                    (frame_outputs(kin, FrameNodes::origin_outputs), &frame_graph)
                }
                Function::FkmSpheres => (sphere_outputs.clone(), &sphere_graph),
                Function::ConstraintsAndJacobian => {
                    ([kin.constraints.as_slice(), &kin.jx].concat(), &graph)
                }
            };
            let mut program = schedule(g, &outputs);
            if function.after_ikm() {
                // The IKM program already computed these (they depend on x and p only).
                program.steps.retain(|id| !ikm_steps.contains(id));
            }
            let mut ops = FunctionOps {
                name: function.name(),
                after: count_scheduled(g, &program),
                before: count_tree(g, &outputs),
            };
            if function == Function::Ikm {
                ops.after += solve_cost;
                ops.before += solve_cost;
            }
            PlannedFunction {
                function,
                outputs,
                program,
                ops,
            }
        });
        Plan {
            graph,
            fused_graph: fused.graph,
            step_graph: step.graph,
            jq_diagonal,
            has_dynamics: dynamics.is_some(),
            dynamics_graph,
            has_frame: kin.frame.is_some(),
            frame_graph,
            has_spheres: kin.spheres.is_some(),
            has_working_mode: kin.spheres.as_ref().is_some_and(|s| s.margins.is_some()),
            sphere_graph,
            functions,
        }
    }

    /// The planned `function`.
    pub fn get(&self, function: Function) -> &PlannedFunction {
        // `functions` holds `Function::ALL` in declaration order, so the index is in range.
        &self.functions[function as usize]
    }

    /// The graph that `function`'s nodes live in.
    pub fn graph_of(&self, function: Function) -> &Graph {
        match function {
            Function::IkmConstraintJacobians => &self.fused_graph,
            Function::ControlStep => &self.step_graph,
            f if f.is_dynamics() => &self.dynamics_graph,
            f if f.is_frame() => &self.frame_graph,
            f if f.is_sphere_fkm() => &self.sphere_graph,
            _ => &self.graph,
        }
    }

    /// The counts of the functions listed in `OP_COUNTS`, in its order.
    pub fn op_counts(&self) -> Vec<FunctionOps> {
        self.functions
            .iter()
            .filter(|f| {
                f.function.in_op_counts()
                    && (self.has_dynamics || !f.function.is_dynamics())
                    && (self.has_frame || !f.function.is_frame())
                    && (self.has_spheres || !f.function.is_sphere_fkm())
            })
            .map(|f| f.ops)
            .collect()
    }
}

/// The outputs `of` the pose body's frame, none without one.
fn frame_outputs(kin: &Kinematics, of: impl Fn(&FrameNodes) -> Vec<NodeId>) -> Vec<NodeId> {
    kin.frame.as_ref().map(of).unwrap_or_default()
}

/// Whether every off-diagonal entry of the row-major `n x n` matrix `m` is a literal zero.
fn is_diagonal(g: &Graph, m: &[NodeId], n: usize) -> bool {
    m.iter().enumerate().all(|(k, &id)| {
        k / n == k % n || matches!(g.node(id), Node::Const(bits) if f64::from_bits(bits) == 0.0)
    })
}

/// Which chains have a revolute joint (their sin q and cos q come from the closed-form solve).
pub fn revolute_chains(ikm: &[ChainSolution]) -> Vec<bool> {
    ikm.iter()
        .map(|s| matches!(s, ChainSolution::Revolute { .. }))
        .collect()
}
