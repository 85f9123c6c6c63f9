//! A compiled model file as a [`MapModel`], by interpretation of its graph: the chains solved
//! one by one as the generated IKM solves them, without its joint-range check, so that a root
//! outside its range is told apart from no root.

use pkm::analysis::{MapModel, MapRobot, MapSensor, PoseJacobians, Refusal};
use pkm_codegen::graph::eval::eval;
use pkm_codegen::graph::expr::NodeId;
use pkm_codegen::passes::closed_form::SolveError;
use pkm_codegen::passes::numeric::{self, ChainError};
use pkm_dsl::ir::{ActuatorKind, PoseKind};

use pkm_codegen::passes::differentiate::Kinematics;
use pkm_dsl::ir::Model;

use crate::eval::{env, full_pose_or_nan};

/// A model's kinematics, its description and the parameters it is swept at (the IR itself is
/// not kept: its expressions are reference-counted, and the maps run on every core).
#[derive(Debug)]
pub struct InterpretedMap {
    kin: Kinematics,
    robot: MapRobot,
    params: Vec<f64>,
    /// `J_x`, `J_q`, `dh/dx`, `dh/dq` (row-major), in one list for one pass over the graph.
    outputs: Vec<NodeId>,
}

/// The description of `model` for the maps.
fn describe(model: &Model) -> MapRobot {
    MapRobot {
        name: model.name.clone(),
        pose_names: model.pose.iter().map(|v| v.name.clone()).collect(),
        pose_is_angle: model
            .pose
            .iter()
            .map(|v| v.kind == PoseKind::Angle)
            .collect(),
        pose_ranges: model.pose.iter().map(|v| v.range).collect(),
        joint_names: model.chains.iter().map(|c| c.joint_name.clone()).collect(),
        joint_is_angle: model
            .chains
            .iter()
            .map(|c| c.actuator == ActuatorKind::Revolute)
            .collect(),
        joint_limits: model.chains.iter().map(|c| c.limits).collect(),
        joint_resolutions: model.chains.iter().map(|c| c.joint_resolution).collect(),
        sensors: model
            .sensors
            .iter()
            .map(|s| MapSensor {
                name: s.name.clone(),
                ratio: s.ratio,
                resolution: s.resolution,
                weight: s.weight,
            })
            .collect(),
    }
}

impl InterpretedMap {
    /// The map model of a compiled model at the parameter slots `params`.
    pub fn new(model: &Model, kin: Kinematics, params: Vec<f64>) -> Self {
        let outputs = [&kin.jx, &kin.jq, &kin.hx, &kin.hq]
            .into_iter()
            .flatten()
            .copied()
            .collect();
        Self {
            robot: describe(model),
            kin,
            params,
            outputs,
        }
    }

    /// The parameter slots.
    pub fn params(&self) -> &[f64] {
        &self.params
    }
}

impl MapModel for InterpretedMap {
    fn robot(&self) -> MapRobot {
        self.robot.clone()
    }

    fn jacobians_at(&self, x: &[f64], q: &[f64], out: &mut PoseJacobians) -> Result<(), Refusal> {
        let (n, r) = (self.kin.n, self.kin.r);
        if x.len() != n || q.len() != n || out.q.len() != n || out.hx.nrows() != r {
            return Err(Refusal::NonFinite);
        }
        let x = &full_pose_or_nan(&self.kin, &self.params, x);
        let values = eval(
            &self.kin.graph,
            &self.outputs,
            &env(&self.kin.graph, &self.params, x, q),
        );
        if !values.iter().all(|v| v.is_finite()) || !q.iter().all(|v| v.is_finite()) {
            return Err(Refusal::NonFinite);
        }
        let mut at = values.into_iter();
        // Row-major graph outputs into column-major matrices.
        for m in [&mut out.jx, &mut out.jq, &mut out.hx, &mut out.hq] {
            for i in 0..m.nrows() {
                for j in 0..n {
                    m[(i, j)] = at.next().unwrap_or(f64::NAN);
                }
            }
        }
        out.q.copy_from_slice(q);
        Ok(())
    }

    fn linearise_at(&self, x: &[f64], out: &mut PoseJacobians) -> Result<(), Refusal> {
        let kin = &self.kin;
        let mut q = Vec::with_capacity(kin.n);
        let full = &full_pose_or_nan(kin, &self.params, x);
        for (k, s) in kin.ikm.iter().enumerate() {
            match numeric::solve_chain(&kin.graph, k, s, &self.params, full) {
                Ok(v) if v.is_finite() => q.push(v),
                Ok(_) => return Err(Refusal::NonFinite),
                Err(ChainError::BranchCondition { chain }) => {
                    return Err(Refusal::Unreachable { chain });
                }
                Err(ChainError::Solve(SolveError::Unreachable { chain, .. })) => {
                    return Err(Refusal::Unreachable { chain });
                }
                Err(ChainError::Solve(_)) => return Err(Refusal::NonFinite),
            }
        }
        self.jacobians_at(x, &q, out)
    }
}
