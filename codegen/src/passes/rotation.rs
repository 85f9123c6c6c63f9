//! Stage "differentiate", orientation part: the frame of the body the pose describes
//! ([`pkm_dsl::ir::Model::orientation`]): its origin `t(x)`, its rotation `R(x)` (3 x 3) and
//! their rate maps `dt/dx` and `E(x)` (3 x N each), with `omega = E(x) xdot` the body's angular
//! velocity in the fixed frame.
//!
//! `R` is built from the factors it was written as, `R = R_1(a_1) R_2(a_2) ... R_k(a_k)`
//! (each a rotation about a constant unit axis `u_i`). Then
//! `[omega]x = Rdot R^T = sum_i adot_i (R_1 .. R_(i-1)) [u_i]x (R_1 .. R_(i-1))^T`, so
//! column `j` of `E`, `vee(dR/dx_j R^T)`, is `sum_i (da_i/dx_j) R_1 .. R_(i-1) u_i`: the
//! same map as differentiating the nine entries of `R`, without the `sin^2 + cos^2` terms
//! that the graph cannot fold (`rot_z(theta)` gives `E = [0, 0, 1]` exactly).

use crate::graph::diff;
use crate::graph::expr::{Graph, NodeId, Terms, Var};
use crate::passes::closures::IrNodes;
use pkm_dsl::ir::{Expr, ExprRef, Model, PoseFrame};

/// The nodes of the pose's frame, in their own copy of the kinematics graph (so the nodes
/// of the other functions, and of the graphs copied from it, keep their numbers).
#[derive(Clone, Debug)]
pub struct FrameNodes {
    /// The kinematics graph plus the frame's nodes.
    pub graph: Graph,
    /// The body's name in the model.
    pub body: String,
    /// `R(x)`, row-major 3 x 3.
    pub rotation: Vec<NodeId>,
    /// `E(x)`, row-major 3 x N: `omega = E(x) xdot`.
    pub euler_rates: Vec<NodeId>,
    /// The origin `t(x)` (3).
    pub origin: Vec<NodeId>,
    /// `dt/dx`, row-major 3 x N.
    pub origin_rates: Vec<NodeId>,
    /// Each factor of the rotation as (coordinate axis 0, 1, 2 for x, y, z; pose index) when
    /// every factor turns about a positive coordinate axis by a bare pose variable (how the
    /// emitter recognises the conventions with closed-form angles); `None` otherwise.
    pub elementary: Option<Vec<(usize, usize)>>,
}

impl FrameNodes {
    /// `t` then `dt/dx`, the outputs of `frame_origin`.
    pub fn origin_outputs(&self) -> Vec<NodeId> {
        [self.origin.as_slice(), &self.origin_rates].concat()
    }
}

type Matrix3 = [[NodeId; 3]; 3];

/// The frame of `model`'s pose body, on a copy of `kinematics` (its IR expressions
/// converted afresh: hash-consing finds the nodes the copy already has); `None` when the
/// model has none.
pub fn derive(kinematics: &Graph, model: &Model) -> Option<FrameNodes> {
    let frame = model.orientation()?;
    let mut g = kinematics.clone();
    let mut nodes = IrNodes::new();
    let mut derived = frame_nodes(&mut g, &mut nodes, frame, model.pose.len());
    derived.graph = g;
    Some(derived)
}

fn frame_nodes(g: &mut Graph, nodes: &mut IrNodes, frame: &PoseFrame, n: usize) -> FrameNodes {
    let pose_vars: Vec<Var> = (0..n).map(|j| Var::Pose(j as u16)).collect();
    let mut product = identity(g);
    let zero = g.zero();
    let mut euler_rates = vec![zero; 3 * n];
    for (axis, angle) in &frame.factors {
        let a = nodes.graph_of(g, angle);
        // The partial angular velocity of this factor: (R_1 .. R_(i-1)) u_i.
        let u = axis.map(|c| g.constant(c));
        let w = [0, 1, 2].map(|r| dot(g, &product[r], &u));
        for (j, da) in diff::gradient(g, a, &pose_vars).into_iter().enumerate() {
            for (r, &w_r) in w.iter().enumerate() {
                let term = g.mul(da, w_r);
                euler_rates[r * n + j] = g.add(euler_rates[r * n + j], term);
            }
        }
        let factor = axis_rotation(g, *axis, a);
        product = mat_mul(g, &product, &factor);
    }
    let origin: Vec<NodeId> = frame.origin.iter().map(|e| nodes.graph_of(g, e)).collect();
    let origin_rates = origin
        .iter()
        .flat_map(|&t| diff::gradient(g, t, &pose_vars))
        .collect();
    FrameNodes {
        graph: Graph::default(),
        body: frame.body.clone(),
        rotation: product.iter().flatten().copied().collect(),
        euler_rates,
        origin,
        origin_rates,
        elementary: elementary(frame),
    }
}

/// [`FrameNodes::elementary`] of `frame`.
fn elementary(frame: &PoseFrame) -> Option<Vec<(usize, usize)>> {
    let factor = |(axis, angle): &([f64; 3], ExprRef)| {
        let axis = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
            .iter()
            .position(|e| e == axis)?;
        match **angle {
            Expr::Pose(k) => Some((axis, k)),
            _ => None,
        }
    };
    frame.factors.iter().map(factor).collect()
}

fn identity(g: &mut Graph) -> Matrix3 {
    let (zero, one) = (g.zero(), g.one());
    [[one, zero, zero], [zero, one, zero], [zero, zero, one]]
}

fn dot(g: &mut Graph, a: &[NodeId; 3], b: &[NodeId; 3]) -> NodeId {
    let mut sum = g.zero();
    for k in 0..3 {
        let t = g.mul(a[k], b[k]);
        sum = g.add(sum, t);
    }
    sum
}

fn mat_mul(g: &mut Graph, a: &Matrix3, b: &Matrix3) -> Matrix3 {
    let columns = [0, 1, 2].map(|c| [b[0][c], b[1][c], b[2][c]]);
    [0, 1, 2].map(|r| [0, 1, 2].map(|c| dot(g, &a[r], &columns[c])))
}

/// Rodrigues' formula `c I + s [u]x + (1 - c) u u^T` for the constant unit axis `u`; the
/// graph folds the zero entries, so `rot_z` gives the usual sparse matrix.
fn axis_rotation(g: &mut Graph, u: [f64; 3], angle: NodeId) -> Matrix3 {
    let c = g.cos(angle);
    let s = g.sin(angle);
    let one = g.one();
    let one_minus_c = g.sub(one, c);
    let cross = [[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]];
    [0, 1, 2].map(|r| {
        [0, 1, 2].map(|k| {
            if r == k && u[r].abs() == 1.0 {
                // The axis itself: c + (1 - c) u_r^2, which the graph does not fold, is 1.
                return g.one();
            }
            let diagonal = if r == k { c } else { g.zero() };
            let skew = g.constant(cross[r][k]);
            let skew = g.mul(skew, s);
            let outer = g.constant(u[r] * u[k]);
            let outer = g.mul(outer, one_minus_c);
            let sum = g.add(diagonal, skew);
            g.add(sum, outer)
        })
    })
}
