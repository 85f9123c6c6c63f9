//! Straight-line programs, dead-code removal and operation counts.

use crate::graph::expr::{Graph, Node, NodeId};
pub use crate::graph::op_count::OpCount;

/// A straight-line program: the steps to compute, then the values to return.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Program {
    /// Non-leaf nodes to compute, children before parents.
    pub steps: Vec<NodeId>,
    /// The requested results, in the caller's order (may be leaves).
    pub outputs: Vec<NodeId>,
}

/// Reachable non-leaf nodes (not Const, not Var) in increasing NodeId order (children before parents).
///
/// Unreachable nodes are dropped, which is the dead-code removal. Output ids
/// that are not in the graph are kept in `outputs` but contribute no steps.
pub fn schedule(g: &Graph, outputs: &[NodeId]) -> Program {
    let steps = g
        .reachable(outputs)
        .iter()
        .enumerate()
        .filter(|&(_, &s)| s)
        .map(|(i, _)| NodeId(i as u32))
        .filter(|&id| !g.node(id).is_leaf())
        .collect();
    Program {
        steps,
        outputs: outputs.to_vec(),
    }
}

/// The cost of the single operation at the root of `node` (zero for leaves).
fn cost_of(node: Node) -> OpCount {
    node.op()
        .map_or_else(OpCount::default, |(op, _)| crate::graph::op_rules::cost(op))
}

/// After CSE: each scheduled node counted once.
pub fn count_scheduled(g: &Graph, p: &Program) -> OpCount {
    p.steps
        .iter()
        .filter(|id| id.index() < g.len())
        .fold(OpCount::default(), |acc, &id| acc + cost_of(g.node(id)))
}

/// Before CSE: the outputs expanded as trees (a shared node counted once per use), saturating.
pub fn count_tree(g: &Graph, outputs: &[NodeId]) -> OpCount {
    let seen = g.reachable(outputs);
    // tree[i] is the expanded cost of node i; children come first, so one pass suffices.
    let mut tree = vec![OpCount::default(); seen.len()];
    for (i, &s) in seen.iter().enumerate() {
        if s {
            let node = g.node(NodeId(i as u32));
            let mut c = cost_of(node);
            for ch in node.children().into_iter().flatten() {
                c += tree[ch.index()];
            }
            tree[i] = c;
        }
    }
    outputs
        .iter()
        .filter_map(|o| tree.get(o.index()).copied())
        .fold(OpCount::default(), |a, b| a + b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_and_total() {
        let c = OpCount {
            adds: 12,
            muls: 30,
            divs: 1,
            calls: 4,
        };
        assert_eq!(c.to_string(), "12 add, 30 mul, 1 div, 4 call");
        assert_eq!(c.total(), 47);
        let big = OpCount {
            adds: u64::MAX,
            ..c
        };
        assert_eq!((big + c).adds, u64::MAX);
        assert_eq!(big.total(), u64::MAX);
    }
}
