//! Numeric `f64` interpreter for expression graphs.
//!
//! Plain IEEE semantics: domain errors give NaN or infinities, never a panic.
//! It serves as the compile-time probe and as a reference for the emitted code.

use crate::graph::expr::{Graph, Node, NodeId, Var};

/// Evaluate the graph in f64. `env` gives each Var's value. Returns the values of `outputs`.
///
/// Only nodes reachable from `outputs` are evaluated, so `env` is asked only
/// about variables the outputs use. An output id that is not in the graph
/// evaluates to NaN.
pub fn eval(g: &Graph, outputs: &[NodeId], env: &dyn Fn(Var) -> f64) -> Vec<f64> {
    let seen = g.reachable(outputs);
    let mut vals = vec![f64::NAN; seen.len()];
    for (i, &s) in seen.iter().enumerate() {
        if s {
            vals[i] = apply(g.node(NodeId(i as u32)), &vals, env);
        }
    }
    outputs
        .iter()
        .map(|o| vals.get(o.index()).copied().unwrap_or(f64::NAN))
        .collect()
}

/// Same but returns every node value up to the max output id (for repeated lookups).
///
/// The result is indexed by [`NodeId::index`] and holds the values of all
/// nodes `0..=upto` (fewer if `upto` is past the end of the graph); `env` is
/// asked about every variable among them.
pub fn eval_all(g: &Graph, upto: NodeId, env: &dyn Fn(Var) -> f64) -> Vec<f64> {
    let n = (upto.index() + 1).min(g.len());
    let mut vals = Vec::with_capacity(n);
    for i in 0..n {
        let v = apply(g.node(NodeId(i as u32)), &vals, env);
        vals.push(v);
    }
    vals
}

/// The value of one node given the values of all older nodes.
fn apply(node: Node, vals: &[f64], env: &dyn Fn(Var) -> f64) -> f64 {
    // Children are older than their parent, so they are already in `vals`.
    let v = |id: NodeId| vals.get(id.index()).copied().unwrap_or(f64::NAN);
    match node {
        Node::Const(bits) => f64::from_bits(bits),
        Node::Var(x) => env(x),
        _ => node
            .op()
            .map_or(f64::NAN, |(op, [a, b])| op.eval(v(a), v(b))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::expr::Terms;

    #[test]
    fn evaluates_and_tolerates_bad_ids() {
        let mut g = Graph::new();
        let x = g.var(Var::Joint(0));
        let one = g.one();
        let f = g.add(x, one);
        let out = eval(&g, &[f, NodeId(999)], &|_| 2.0);
        assert_eq!(out[0], 3.0);
        assert!(out[1].is_nan());
        let all = eval_all(&g, NodeId(999), &|_| 2.0);
        assert_eq!(all.len(), g.len());
        assert_eq!(all[f.index()], 3.0);
    }
}
