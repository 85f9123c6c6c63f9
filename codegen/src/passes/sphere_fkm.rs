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
//! With more than three pose coordinates, those a redundant sensor measures exactly
//! (`measures theta;`, as the H4's gripper encoder does) are known from the readings; when
//! three coordinates are left and every closure is a sphere in them (its centre may depend on
//! the measured ones), the FKM with the readings (`pkm::fkm::fkm_measured`) intersects three
//! of the spheres and checks the rest.
//!
//! A root is the model's pose when the IKM gives back `q` there. With `f_i(x, q) = 0` exact,
//! that is which of the chain's two roots `q` is, told by the sign of `df_i/dq = -J_q,ii`:
//! `a cos q + b sin q = c` has `df/dq = -+ sqrt(a^2 + b^2 - c^2)` at its `+` / `-` root, and
//! `k2 q^2 + k1 q + k0 = 0` has `df/dq = +- k2 (r_max - r_min)` at its larger / smaller root.
//! So the margins `m_i = s_i jq_ii` with `s_i = 1` (`+`), `-1` (`-`), `-k2` (larger), `k2`
//! (smaller) are all `>= 0` exactly there: the working-mode test without the IKM (none for a
//! chain whose `branch where` is decided at run time, or whose `k2` depends on the pose). On
//! the sphere, `jq_ii = 2 (x - c_i) . dc_i/dq_i + d(L_i^2)/dq_i`, so the margin is
//! `g_i . (x - c_i) + e_i` with `g_i = 2 s_i dc_i/dq_i` and `e_i = s_i d(L_i^2)/dq_i`,
//! functions of `q` computed with the centres (one program, their sines and cosines shared).

use crate::graph::diff;
use crate::graph::expr::{Graph, Node, NodeId, Terms, Var};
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
    /// Per chain, the working-mode margin's gradient `g_i` (3) and offset `e_i` (see the
    /// module's documentation), `None` when a chain's root is chosen at run time.
    pub margins: Option<Vec<NodeId>>,
    /// The three pose coordinates the spheres live in, in pose order.
    pub free: [u16; 3],
    /// The other pose coordinates, each measured exactly by a redundant sensor (`measures x`):
    /// `(pose coordinate, sensor)`; the centres may depend on them.
    pub measured: Vec<(u16, usize)>,
}

/// The spheres of `model` (its closures in `graph`, built through `nodes`), `None` unless
/// three pose coordinates are left once those a sensor measures exactly are known (`sensors`:
/// the measured quantities' nodes) and every closure has the shape above in them; `ikm` gives
/// the margins. A model of three pose coordinates uses all three.
pub fn recognise(
    graph: &Graph,
    nodes: &mut IrNodes,
    model: &Model,
    (ikm, sensors): (&[ChainSolution], &[NodeId]),
) -> Option<SphereNodes> {
    // An implicit unknown moves with the pose: a term of it is not a constant of the sphere;
    // a general closure is no sphere.
    if !model.implicit.is_empty() || model.chains.iter().any(|c| c.closure_residual.is_some()) {
        return None;
    }
    let n = model.pose.len();
    let mut measured: Vec<(u16, usize)> = Vec::new();
    if n > 3 {
        for (s, &h) in sensors.iter().enumerate() {
            if let Node::Var(Var::Pose(k)) = graph.node(h)
                && !measured.iter().any(|(m, _)| *m == k)
            {
                measured.push((k, s));
            }
        }
    }
    let free: Vec<u16> = (0..u16::try_from(n).ok()?)
        .filter(|k| !measured.iter().any(|(m, _)| m == k))
        .collect();
    let free: [u16; 3] = free.try_into().ok()?;
    if model.chains.len() != n {
        return None;
    }
    let mut g = graph.clone();
    let mut outputs = Vec::with_capacity(4 * n);
    for chain in &model.chains {
        outputs.extend(sphere(&mut g, nodes, chain, free)?);
    }
    let mut margins = Some(Vec::with_capacity(12));
    for (i, solution) in ikm.iter().enumerate() {
        let sphere = outputs.get(4 * i..4 * i + 4).unwrap_or_default().to_vec();
        match (margin(&mut g, solution, i, &sphere), margins.as_mut()) {
            (Some(m), Some(all)) => all.extend(m),
            _ => margins = None,
        }
    }
    Some(SphereNodes {
        graph: g,
        outputs,
        margins,
        free,
        measured,
    })
}

/// Chain `i`'s margin gradient and offset from its sphere (centre, radius^2), `None` for a
/// run-time choice or a pose-dependent `k2`.
fn margin(
    g: &mut Graph,
    solution: &ChainSolution,
    i: usize,
    sphere: &[NodeId],
) -> Option<[NodeId; 4]> {
    let s = match *solution {
        ChainSolution::Revolute {
            branch,
            condition: None,
            ..
        } => g.constant(if branch == Branch::Minus { -1.0 } else { 1.0 }),
        ChainSolution::Quadratic {
            k2,
            branch,
            condition: None,
            ..
        } => {
            if g.vars_of(k2).iter().any(|v| matches!(v, Var::Pose(_))) {
                return None;
            }
            if branch == Branch::Min { k2 } else { g.neg(k2) }
        }
        // One root: the margin 1 (gradient 0).
        ChainSolution::Linear { .. } => {
            let (zero, one) = (g.zero(), g.one());
            return Some([zero, zero, zero, one]);
        }
        _ => return None,
    };
    let q = Var::Joint(u16::try_from(i).ok()?);
    let two_s = g.add(s, s);
    let mut m = [g.zero(); 4];
    for (k, slot) in m.iter_mut().enumerate() {
        let d = diff::derivative(g, *sphere.get(k)?, q);
        *slot = g.mul(if k < 3 { two_s } else { s }, d);
    }
    Some(m)
}

/// The centre (3, in the order of `free`) and radius squared of `chain`'s closure, if it is a
/// sphere in the pose coordinates `free`.
fn sphere(
    g: &mut Graph,
    nodes: &mut IrNodes,
    chain: &Chain,
    free: [u16; 3],
) -> Option<[NodeId; 4]> {
    let pose: [Var; 3] = free.map(Var::Pose);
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
        let at_origin = substitute_vars(g, &[d], &|g, v| {
            matches!(v, Var::Pose(k) if free.contains(&k)).then(|| g.zero())
        });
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
