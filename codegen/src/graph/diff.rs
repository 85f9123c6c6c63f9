//! Symbolic differentiation, one rule per operation.
//!
//! The derivative is built by a forward pass over node ids in increasing
//! order (children always precede parents), so there is no recursion and the
//! depth of an expression does not matter. Each node's derivative is computed
//! once per call and shared, and the graph's constructors fold away the zero
//! and one factors that the rules produce.

use crate::graph::expr::{Graph, Node, NodeId, Var};
use crate::graph::op_rules;

/// The derivative of `f` with respect to `wrt`.
///
/// The rule of each operation is [`op_rules::derivative`].
pub fn derivative(g: &mut Graph, f: NodeId, wrt: Var) -> NodeId {
    if f.index() >= g.len() {
        // `f` does not belong to this graph; there is nothing to differentiate.
        return g.zero();
    }
    let seen = g.reachable(&[f]);
    let n = seen.len();
    // d[i] is None for nodes that are unreachable or do not depend on `wrt`
    // (their derivative is zero), which is the cheap dependency check.
    let mut d: Vec<Option<NodeId>> = vec![None; n];
    for i in 0..n {
        if !seen[i] {
            continue;
        }
        let id = NodeId(i as u32);
        let node = g.node(id);
        let depends = match node {
            Node::Var(v) => v == wrt,
            _ => node
                .children()
                .into_iter()
                .flatten()
                .any(|c| d[c.index()].is_some()),
        };
        if depends {
            d[i] = Some(rule(g, id, node, &d));
        }
    }
    d.last().copied().flatten().unwrap_or_else(|| g.zero())
}

/// The gradient of `f`: one derivative per entry of `wrt`, in order.
pub fn gradient(g: &mut Graph, f: NodeId, wrt: &[Var]) -> Vec<NodeId> {
    wrt.iter().map(|&v| derivative(g, f, v)).collect()
}

/// The derivative of node `id` (which is `node`), given its operands' derivatives.
fn rule(g: &mut Graph, id: NodeId, node: Node, d: &[Option<NodeId>]) -> NodeId {
    // Children are older than `id`, so their entries are already filled.
    let dv = |g: &mut Graph, c: NodeId| d[c.index()].unwrap_or_else(|| g.zero());
    match node.op() {
        None if matches!(node, Node::Var(_)) => g.one(),
        None => g.zero(),
        Some((op, [a, b])) => {
            let (da, db) = (dv(g, a), dv(g, b));
            op_rules::derivative(g, op, id, [a, b], [da, db])
        }
    }
}
