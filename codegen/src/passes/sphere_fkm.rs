//! Stage "sphere FKM": the translational platforms whose forward kinematics is the
//! intersection of three spheres (Delta, linear Delta, Orthoglide, 3-UPU, ...).
//!
//! Chain i's closure is `|A_i - B_i| = L_i`. When, in each coordinate, `A_i - B_i` is one pose
//! variable (each variable once, sign `s = +-1`) plus terms without the pose, and `L_i` does
//! not depend on the pose, then with the joints known the pose lies on the sphere of centre
//! `c_i` and radius `L_i`: `(A_i - B_i)_c = s_c (x_j - c_j)`, so `c_j = -s_c (A_i - B_i)_c`
//! at `x = 0`, a function of `q` and the parameters only. The runtime intersects the three
//! spheres (`pkm::fkm::intersect`). Recognised from the closures, so it needs no declaration;
//! on a copy of the graph, so the other functions keep their node numbers.
//!
//! A root is the model's pose when the IKM gives back `q` there. With `f_i(x, q) = 0` exact,
//! that is which of the chain's two roots `q` is, told by the sign of `df_i/dq = -J_q,ii`:
//! `a cos q + b sin q = c` has `df/dq = -+ sqrt(a^2 + b^2 - c^2)` at its `+` / `-` root, and
//! `k2 q^2 + k1 q + k0 = 0` has `df/dq = +- k2 (r_max - r_min)` at its larger / smaller root.
//! So the margins `m_i = jq_ii` (`+`), `-jq_ii` (`-`), `-k2 jq_ii` (larger), `k2 jq_ii`
//! (smaller), `1` (one root) are all `>= 0` exactly there: the working-mode test without the
//! IKM (none for a chain whose `branch where` is decided at run time).

use crate::graph::diff;
use crate::graph::expr::{Graph, NodeId, Terms, Var};
use crate::graph::substitute::substitute_vars;
use crate::passes::closures::IrNodes;
use crate::passes::ikm::ChainSolution;
use pkm_dsl::ir::{Branch, Chain, Model};

/// The spheres of a recognised model.
#[derive(Clone, Debug)]
pub struct SphereNodes {
    /// The kinematics graph plus the centres.
    pub graph: Graph,
    /// Per chain: the centre's three pose coordinates (m), then the radius squared (m^2).
    pub outputs: Vec<NodeId>,
    /// Per chain, the working-mode margin at (x, q) (see the module's documentation), `None`
    /// when a chain's root is chosen at run time.
    pub margins: Option<Vec<NodeId>>,
}

/// The spheres of `model` (its closures in `graph`, built through `nodes`), `None` unless it
/// has three pose variables and every closure has the shape above; `ikm` and `jq` (row-major
/// `J_q`) give the margins.
pub fn recognise(
    graph: &Graph,
    nodes: &mut IrNodes,
    model: &Model,
    (ikm, jq): (&[ChainSolution], &[NodeId]),
) -> Option<SphereNodes> {
    if model.pose.len() != 3 || model.chains.len() != 3 {
        return None;
    }
    let mut g = graph.clone();
    let mut outputs = Vec::with_capacity(12);
    for chain in &model.chains {
        outputs.extend(sphere(&mut g, nodes, chain)?);
    }
    let n = ikm.len();
    let margins = ikm
        .iter()
        .enumerate()
        .map(|(i, s)| margin(&mut g, s, *jq.get(i * n + i)?))
        .collect();
    Some(SphereNodes {
        graph: g,
        outputs,
        margins,
    })
}

/// Chain `solution`'s working-mode margin given its `jq_ii`, `None` for a run-time choice.
fn margin(g: &mut Graph, solution: &ChainSolution, jq: NodeId) -> Option<NodeId> {
    Some(match *solution {
        ChainSolution::Revolute {
            branch,
            condition: None,
            ..
        } => match branch {
            Branch::Minus => g.neg(jq),
            _ => jq,
        },
        ChainSolution::Quadratic {
            k2,
            branch,
            condition: None,
            ..
        } => {
            let m = g.mul(k2, jq);
            match branch {
                Branch::Min => m,
                _ => g.neg(m),
            }
        }
        ChainSolution::Linear { .. } => g.one(),
        _ => return None,
    })
}

/// The centre (3) and radius squared of `chain`'s closure, if it is a sphere in the pose.
fn sphere(g: &mut Graph, nodes: &mut IrNodes, chain: &Chain) -> Option<[NodeId; 4]> {
    let pose: [Var; 3] = [Var::Pose(0), Var::Pose(1), Var::Pose(2)];
    let length = nodes.graph_of(g, &chain.closure_length);
    if pose.iter().any(|&v| g.depends_on(length, v)) {
        return None;
    }
    let mut centre: [Option<NodeId>; 3] = [None; 3];
    for c in 0..3 {
        let a = nodes.graph_of(g, &chain.closure_a[c]);
        let b = nodes.graph_of(g, &chain.closure_b[c]);
        let d = g.sub(a, b);
        // The one pose variable of this coordinate and its sign.
        let mut found = None;
        for (j, &v) in pose.iter().enumerate() {
            let dj = diff::derivative(g, d, v);
            match g.as_const(dj) {
                Some(0.0) => {}
                Some(s) if (s == 1.0 || s == -1.0) && found.is_none() => found = Some((j, s)),
                _ => return None,
            }
        }
        let (j, s) = found?;
        let at_origin =
            substitute_vars(g, &[d], &|g, v| matches!(v, Var::Pose(_)).then(|| g.zero()));
        let m = *at_origin.first()?;
        let slot = centre.get_mut(j)?;
        if slot.is_some() {
            return None;
        }
        *slot = Some(if s > 0.0 { g.neg(m) } else { m });
    }
    let [c0, c1, c2] = centre;
    Some([c0?, c1?, c2?, g.mul(length, length)])
}
