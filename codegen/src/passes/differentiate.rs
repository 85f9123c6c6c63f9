//! Stage "differentiate": the constraint Jacobians, the sensor models and their Jacobians,
//! added to the graph that holds the closures and the IKM coefficients, so shared subterms are
//! shared.

use crate::graph::diff;
use crate::graph::expr::{Graph, NodeId, Terms, Var};
use crate::passes::closures::IrNodes;
use crate::passes::dynamics::DynamicsNodes;
use crate::passes::ikm::ChainSolution;
use crate::passes::implicit::ImplicitSystem;
use crate::passes::rotation::{self, FrameNodes};
use crate::passes::sphere_fkm::SphereNodes;
use pkm_dsl::ir::Model;

/// The derived kinematics of a model, as nodes of one graph.
#[derive(Debug)]
pub struct Kinematics {
    /// The graph holding every expression below.
    pub graph: Graph,
    /// Degrees of freedom (pose variables = chains = joints).
    pub n: usize,
    /// Redundant sensors.
    pub r: usize,
    /// f_i(x, q) = |A_i - B_i|^2 - L_i^2, one per chain.
    pub constraints: Vec<NodeId>,
    /// Closed-form IKM of each chain.
    pub ikm: Vec<ChainSolution>,
    /// J_x = df/dx, row-major n x n.
    pub jx: Vec<NodeId>,
    /// J_q = -df/dq, row-major n x n (diagonal: each chain has one joint).
    pub jq: Vec<NodeId>,
    /// h_k(x, q): the measured quantity of each sensor (reading / ratio).
    pub sensors: Vec<NodeId>,
    /// dh/dx, row-major r x n.
    pub hx: Vec<NodeId>,
    /// dh/dq, row-major r x n.
    pub hq: Vec<NodeId>,
    /// Parameter slots (`Var::Param(0..p)`, in `PARAM_NAMES` order).
    pub p: usize,
    /// df/dp, row-major n x p: the closures' sensitivity to the geometry (calibration).
    pub fp: Vec<NodeId>,
    /// dh/dp, row-major r x p.
    pub hp: Vec<NodeId>,
    /// The dynamics' terms, when the model declares inertial data (on their own copy of the
    /// graph, by [`crate::passes::dynamics::derive`]).
    pub dynamics: Option<DynamicsNodes>,
    /// The pose body's frame (R, E, origin and its rates), when the model has one
    /// ([`pkm_dsl::ir::Model::orientation`]).
    pub frame: Option<FrameNodes>,
    /// The closures as spheres in the pose, when they are (the closed-form FKM; set by
    /// [`crate::passes::sphere_fkm::recognise`] after this stage).
    pub spheres: Option<SphereNodes>,
    /// The implicit unknowns' solve (empty without them; set by the pipeline).
    pub implicit: ImplicitSystem,
}

impl Kinematics {
    /// `J_x` then `J_q`, the outputs of `constraint_jacobians`.
    pub fn constraint_jacobian_outputs(&self) -> Vec<NodeId> {
        [self.jx.as_slice(), &self.jq].concat()
    }

    /// `dh/dx` then `dh/dq`, the outputs of `sensor_jacobians`.
    pub fn sensor_jacobian_outputs(&self) -> Vec<NodeId> {
        [self.hx.as_slice(), &self.hq].concat()
    }

    /// `df/dp` then `dh/dp`, the outputs of `param_jacobians`.
    pub fn param_jacobian_outputs(&self) -> Vec<NodeId> {
        [self.fp.as_slice(), &self.hp].concat()
    }
}

/// Differentiates the constraints (`J_x = df/dx`, `J_q = -df/dq`), then converts and
/// differentiates each sensor model in turn (converting a sensor right before its gradient
/// fixes the graph's node numbering, hence the generated names), then differentiates the
/// constraints and the sensors with respect to every parameter slot (last, so the nodes of
/// the other functions keep their numbers).
pub fn differentiate(
    mut g: Graph,
    nodes: &mut IrNodes,
    model: &Model,
    constraints: Vec<NodeId>,
    ikm: Vec<ChainSolution>,
) -> Kinematics {
    let n = model.pose.len();
    let pose_vars: Vec<Var> = (0..n).map(|j| Var::Pose(j as u16)).collect();
    let joint_vars: Vec<Var> = (0..n).map(|j| Var::Joint(j as u16)).collect();
    let mut jx = Vec::with_capacity(n * n);
    let mut jq = Vec::with_capacity(n * n);
    for &f in &constraints {
        jx.extend(diff::gradient(&mut g, f, &pose_vars));
        for d in diff::gradient(&mut g, f, &joint_vars) {
            jq.push(g.neg(d));
        }
    }
    let mut sensors = Vec::new();
    let mut hx = Vec::new();
    let mut hq = Vec::new();
    for s in &model.sensors {
        let h = nodes.graph_of(&mut g, &s.measured);
        sensors.push(h);
        hx.extend(diff::gradient(&mut g, h, &pose_vars));
        hq.extend(diff::gradient(&mut g, h, &joint_vars));
    }
    let p = model.param_slots;
    let param_vars: Vec<Var> = (0..p).map(|s| Var::Param(s as u16)).collect();
    let mut fp = Vec::with_capacity(n * p);
    for &f in &constraints {
        fp.extend(diff::gradient(&mut g, f, &param_vars));
    }
    let mut hp = Vec::with_capacity(sensors.len() * p);
    for &h in &sensors {
        hp.extend(diff::gradient(&mut g, h, &param_vars));
    }
    let frame = rotation::derive(&g, model);
    Kinematics {
        graph: g,
        n,
        r: model.sensors.len(),
        constraints,
        ikm,
        jx,
        jq,
        sensors,
        hx,
        hq,
        p,
        fp,
        hp,
        dynamics: None,
        frame,
        spheres: None,
        implicit: ImplicitSystem::default(),
    }
}
