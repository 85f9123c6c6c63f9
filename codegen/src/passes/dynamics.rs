//! Stage "dynamics": from the model's inertial data, the model-specific terms of the rigid-body
//! dynamics as nodes of the kinematics graph (docs/dynamics.md). The configuration is
//! `z = (x, q)` (`2 N`) and its rate `v = (xdot, qdot)` ([`Var::Rate`](crate::graph::expr::Var::Rate)), as if every chain were
//! cut at its closure; the runtime (`pkm::dynamics`) then closes the chains with `J` and the
//! acceleration bias.
//!
//! - the closure's second derivative along `v`, `D2f[v, v]` (per chain), so that
//!   `J_x xdd = J_q qdd - D2f[v, v]`;
//! - the mass matrix in `z`, `M_z = sum J_k^T I_k J_k`, as its blocks `M_xx`, `M_xq`, `M_qq`
//!   (each point mass: `J_k = dp/dz`, `I_k = m`; each rotating body: `J_k = d omega / dv`,
//!   `I_k` its inertia in the base axes; each link inertia on the diagonal of `M_qq`);
//! - the forces in `z` that do not depend on the accelerations, `h = sum J_k^T (I_k beta_k +
//!   omega x I_k omega) - sum J_p^T m g`, with `beta_k = D2p[v, v]` (or `d omega/dz v`);
//! - the potential energy `V = -sum m g . p`, and each motor's friction coefficients.
//!
//! Every derivative is symbolic (the rules of `op_rules`); nothing is differenced.

use crate::graph::diff;
use crate::graph::expr::{Graph, NodeId, Terms, Var};
use crate::passes::closures::IrNodes;
use pkm_dsl::ir::{Inertia, Model, RotationalInertia};

/// The dynamics' outputs, as nodes of a copy of the kinematics graph (a copy, so that the
/// other functions' fused graphs keep their node numbers, hence their generated names).
#[derive(Clone, Debug)]
pub struct DynamicsNodes {
    /// The kinematics graph plus the dynamics' nodes.
    pub graph: Graph,
    /// `D2f[v, v]`, one per chain.
    pub closure_acceleration: Vec<NodeId>,
    /// `M_xx`, `M_xq` and `M_qq`, each `N x N` row-major.
    pub inertia_blocks: Vec<NodeId>,
    /// `h_x` then `h_q`.
    pub inertial_forces: Vec<NodeId>,
    /// The potential energy `V`.
    pub potential_energy: Vec<NodeId>,
    /// The viscous coefficients, then the Coulomb forces, one per chain.
    pub friction: Vec<NodeId>,
}

/// Directional derivatives along the rate `v`: `Df[v] = sum_k df/dz_k v_k`.
struct Along {
    coords: Vec<Var>,
    rates: Vec<NodeId>,
}

impl Along {
    fn new(g: &mut Graph, n: usize) -> Along {
        let coords: Vec<Var> = (0..n)
            .map(|j| Var::Pose(j as u16))
            .chain((0..n).map(|j| Var::Joint(j as u16)))
            .collect();
        let rates = (0..2 * n).map(|k| g.var(Var::Rate(k as u16))).collect();
        Along { coords, rates }
    }

    /// `dp/dz` (`2 N`).
    fn jacobian(&self, g: &mut Graph, f: NodeId) -> Vec<NodeId> {
        diff::gradient(g, f, &self.coords)
    }

    /// `Df[v]`, holding `v` fixed.
    fn first(&self, g: &mut Graph, f: NodeId) -> NodeId {
        let gradient = self.jacobian(g, f);
        dot(g, &gradient, &self.rates)
    }

    /// `D2f[v, v]`.
    fn second(&self, g: &mut Graph, f: NodeId) -> NodeId {
        let d = self.first(g, f);
        self.first(g, d)
    }
}

fn dot(g: &mut Graph, a: &[NodeId], b: &[NodeId]) -> NodeId {
    let mut acc = g.zero();
    for (&x, &y) in a.iter().zip(b) {
        let xy = g.mul(x, y);
        acc = g.add(acc, xy);
    }
    acc
}

/// Adds `k` to `acc`.
fn accumulate(g: &mut Graph, acc: &mut NodeId, k: NodeId) {
    *acc = g.add(*acc, k);
}

/// The accumulated `M_z` (`2N x 2N`, row-major, upper triangle), `h` and `V`.
struct Sums {
    m: usize,
    mass: Vec<NodeId>,
    forces: Vec<NodeId>,
    potential: NodeId,
}

impl Sums {
    /// Adds `J^T I J` and `J^T f` for a feature with rows `rows` (each `2N`), the symmetric
    /// `3 x 3` inertia `inertia` and the force `f` (3).
    fn add_feature(
        &mut self,
        g: &mut Graph,
        rows: &[Vec<NodeId>; 3],
        inertia: &[[NodeId; 3]; 3],
        force: &[NodeId; 3],
    ) {
        // The feature's Jacobian column by column of z, and I J.
        let columns: Vec<[NodeId; 3]> = (0..self.m)
            .map(|b| [rows[0][b], rows[1][b], rows[2][b]])
            .collect();
        let ij: Vec<[NodeId; 3]> = columns
            .iter()
            .map(|col| [0, 1, 2].map(|r| dot(g, &inertia[r], col)))
            .collect();
        for (a, col_a) in columns.iter().enumerate() {
            for (b, ij_b) in ij.iter().enumerate().skip(a) {
                let term = dot(g, col_a, ij_b);
                accumulate(g, &mut self.mass[a * self.m + b], term);
            }
            let term = dot(g, col_a, force);
            accumulate(g, &mut self.forces[a], term);
        }
    }
}

/// The dynamics of `model` on `graph` (a copy of the kinematics graph, whose nodes `nodes`
/// and `constraints` name), or `None` if it declares no inertial data.
pub fn derive(
    mut graph: Graph,
    nodes: &mut IrNodes,
    model: &Model,
    constraints: &[NodeId],
) -> Option<DynamicsNodes> {
    let inertia = &model.inertia;
    if !inertia.is_declared() {
        return None;
    }
    let g = &mut graph;
    let n = model.pose.len();
    let along = Along::new(g, n);
    let closure_acceleration = constraints.iter().map(|&f| along.second(g, f)).collect();
    let zero = g.zero();
    let gravity = match &inertia.gravity {
        Some((p, _)) => [0, 1, 2].map(|c| nodes.graph_of(g, &p[c])),
        None => [zero; 3],
    };
    let m = 2 * n;
    let mut sums = Sums {
        m,
        mass: vec![zero; m * m],
        forces: vec![zero; m],
        potential: zero,
    };
    point_masses(g, nodes, &along, inertia, gravity, &mut sums);
    for body in &inertia.rotations {
        rotation(g, nodes, &along, body, &mut sums);
    }
    for link in &inertia.links {
        let i = nodes.graph_of(g, &link.inertia);
        let k = (n + link.chain) * m + n + link.chain;
        if let Some(entry) = sums.mass.get_mut(k) {
            let sum = g.add(*entry, i);
            *entry = sum;
        }
    }
    let mut friction = vec![zero; 2 * n];
    for f in &inertia.friction {
        if f.chain < n {
            friction[f.chain] = nodes.graph_of(g, &f.viscous);
            friction[n + f.chain] = nodes.graph_of(g, &f.coulomb);
        }
    }
    // The lower triangle of M_z is the upper one.
    let entry = |a: usize, b: usize| sums.mass[a.min(b) * m + a.max(b)];
    let block = |r0: usize, c0: usize| {
        (0..n * n)
            .map(|k| entry(r0 + k / n, c0 + k % n))
            .collect::<Vec<_>>()
    };
    let inertia_blocks = [block(0, 0), block(0, n), block(n, n)].concat();
    Some(DynamicsNodes {
        graph,
        closure_acceleration,
        inertia_blocks,
        inertial_forces: sums.forces,
        potential_energy: vec![sums.potential],
        friction,
    })
}

/// The point masses (kinetic and weight) and the links' weights (weight only).
fn point_masses(
    g: &mut Graph,
    nodes: &mut IrNodes,
    along: &Along,
    inertia: &Inertia,
    gravity: [NodeId; 3],
    sums: &mut Sums,
) {
    let zero = g.zero();
    let moving = inertia.points.iter().map(|p| (p, true));
    let weighing = inertia.weights.iter().map(|p| (p, false));
    for (point, moves) in moving.chain(weighing) {
        let mass = nodes.graph_of(g, &point.mass);
        let at = [0, 1, 2].map(|c| nodes.graph_of(g, &point.at[c]));
        let rows = at.map(|c| along.jacobian(g, c));
        // m (a_bias - g): the bias of a moving mass, the weight of either kind.
        let force = [0, 1, 2].map(|c| {
            let bias = if moves { along.second(g, at[c]) } else { zero };
            let relative = g.sub(bias, gravity[c]);
            g.mul(mass, relative)
        });
        let weight = dot(g, &gravity, &at);
        let energy = g.mul(mass, weight);
        sums.potential = g.sub(sums.potential, energy);
        let m = if moves { mass } else { zero };
        let scalar = [[m, zero, zero], [zero, m, zero], [zero, zero, m]];
        sums.add_feature(g, &rows, &scalar, &force);
    }
}

/// A rigid body's rotation: `omega` from `[omega]x = Rdot R^T`, its Jacobian `d omega / dv`
/// and bias `d omega / dz v`, the inertia `R I R^T` in the base axes, and Euler's equation.
fn rotation(
    g: &mut Graph,
    nodes: &mut IrNodes,
    along: &Along,
    body: &RotationalInertia,
    sums: &mut Sums,
) {
    let r: Vec<NodeId> = body.rotation.iter().map(|e| nodes.graph_of(g, e)).collect();
    let rdot: Vec<NodeId> = r.iter().map(|&e| along.first(g, e)).collect();
    // W = Rdot R^T; omega = (W_21, W_02, W_10).
    let w = |g: &mut Graph, i: usize, j: usize| {
        let row_i = [rdot[3 * i], rdot[3 * i + 1], rdot[3 * i + 2]];
        let row_j = [r[3 * j], r[3 * j + 1], r[3 * j + 2]];
        dot(g, &row_i, &row_j)
    };
    let omega = [w(g, 2, 1), w(g, 0, 2), w(g, 1, 0)];
    let rates: Vec<Var> = (0..sums.m).map(|k| Var::Rate(k as u16)).collect();
    let rows = omega.map(|o| diff::gradient(g, o, &rates));
    let bias = omega.map(|o| along.first(g, o));
    let [ixx, iyy, izz, ixy, ixz, iyz] = body.inertia.clone().map(|e| nodes.graph_of(g, &e));
    let local = [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]];
    // R I R^T.
    let ri: Vec<[NodeId; 3]> = (0..3)
        .map(|i| {
            let row = [r[3 * i], r[3 * i + 1], r[3 * i + 2]];
            [0, 1, 2].map(|j| {
                let col = [local[0][j], local[1][j], local[2][j]];
                dot(g, &row, &col)
            })
        })
        .collect();
    let world = [0, 1, 2].map(|i| {
        [0, 1, 2].map(|j| {
            let row_j = [r[3 * j], r[3 * j + 1], r[3 * j + 2]];
            dot(g, &ri[i], &row_j)
        })
    });
    let apply = |g: &mut Graph, v: &[NodeId; 3]| [0, 1, 2].map(|i| dot(g, &world[i], v));
    let spin = apply(g, &omega);
    let accel = apply(g, &bias);
    let gyro = cross(g, &omega, &spin);
    let torque = [0, 1, 2].map(|i| g.add(accel[i], gyro[i]));
    sums.add_feature(g, &rows, &world, &torque);
}

fn cross(g: &mut Graph, a: &[NodeId; 3], b: &[NodeId; 3]) -> [NodeId; 3] {
    let c = |g: &mut Graph, i: usize, j: usize| {
        let ab = g.mul(a[i], b[j]);
        let ba = g.mul(a[j], b[i]);
        g.sub(ab, ba)
    };
    [c(g, 1, 2), c(g, 2, 0), c(g, 0, 1)]
}
