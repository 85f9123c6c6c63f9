//! Stage "fuse": the graph rewrite behind the fused IKM + constraint Jacobians function. At
//! q = IKM(x), `sin q_k` and `cos q_k` of a revolute chain are known from its closed-form solve,
//! so they become leaves instead of library calls.

use crate::graph::expr::{Graph, Node, NodeId, Terms, Var};
use pkm_dsl::op::Op;

/// Expressions rewritten into their own graph.
#[derive(Clone, Debug)]
pub struct Rewritten {
    /// A copy of the source graph plus the rewritten nodes.
    pub graph: Graph,
    /// The rewritten outputs, in the order asked for.
    pub outputs: Vec<NodeId>,
}

/// The leaf standing for `sin q_k` (`Joint(N + k)`, `N` the number of chains).
pub fn sin_leaf(n: usize, k: usize) -> Var {
    Var::Joint(u16::try_from(n + k).unwrap_or(u16::MAX))
}

/// The leaf standing for `cos q_k` (`Joint(2N + k)`).
pub fn cos_leaf(n: usize, k: usize) -> Var {
    Var::Joint(u16::try_from(2 * n + k).unwrap_or(u16::MAX))
}

/// Copies the expressions `outputs` of `g` into a clone of `g`, with `sin(q_k)` and `cos(q_k)`
/// of each chain `k` marked in `revolute` replaced by [`sin_leaf`] and [`cos_leaf`]
/// (`N = revolute.len()`). Unchanged subexpressions keep their ids (the graph is hash-consed).
pub fn substitute_joint_trig(g: &Graph, outputs: &[NodeId], revolute: &[bool]) -> Rewritten {
    let n = revolute.len();
    let mut out = g.clone();
    let reach = g.reachable(outputs);
    let mut map: Vec<Option<NodeId>> = vec![None; reach.len()];
    let revolute_joint = |id: NodeId| -> Option<usize> {
        match g.node(id) {
            Node::Var(Var::Joint(k)) if revolute.get(usize::from(k)).copied().unwrap_or(false) => {
                Some(usize::from(k))
            }
            _ => None,
        }
    };
    for (i, &r) in reach.iter().enumerate() {
        if !r {
            continue;
        }
        let id = NodeId(u32::try_from(i).unwrap_or(u32::MAX));
        let m = |c: NodeId| map.get(c.index()).copied().flatten().unwrap_or(c);
        let node = g.node(id);
        let trig_leaf = match node {
            Node::Unary(Op::Sin, a) => revolute_joint(a).map(|k| sin_leaf(n, k)),
            Node::Unary(Op::Cos, a) => revolute_joint(a).map(|k| cos_leaf(n, k)),
            _ => None,
        };
        let new = match (trig_leaf, node, node.op()) {
            (Some(leaf), _, _) => out.var(leaf),
            (None, Node::Const(bits), _) => out.constant(f64::from_bits(bits)),
            (None, Node::Var(v), _) => out.var(v),
            (None, _, Some((op, [a, b]))) => out.apply(op, m(a), m(b)),
            (None, _, None) => id,
        };
        if let Some(slot) = map.get_mut(i) {
            *slot = Some(new);
        }
    }
    let outputs = outputs
        .iter()
        .map(|o| map.get(o.index()).copied().flatten().unwrap_or(*o))
        .collect();
    Rewritten {
        graph: out,
        outputs,
    }
}
