//! Symbolic differentiation, one rule per operation.
//!
//! The derivative is built by a forward pass over node ids in increasing
//! order (children always precede parents), so there is no recursion and the
//! depth of an expression does not matter. Each node's derivative is computed
//! once per call and shared, and the graph's constructors fold away the zero
//! and one factors that the rules produce.
//!
//! An implicit unknown `u` (a leaf the model's constraints define as a function of the pose)
//! is differentiated by the implicit function theorem: its block's equations `g(x, u) = 0`
//! give `du/dv = -(dg/du)^-1 dg/dv`, by Cramer's rule (blocks have at most three unknowns).

use crate::graph::expr::{Graph, Node, NodeId, Terms, Var};
use crate::graph::op_rules;

/// The total derivative of `f` with respect to `wrt`: implicit unknowns vary with it.
///
/// The rule of each operation is [`op_rules::derivative`].
pub fn derivative(g: &mut Graph, f: NodeId, wrt: Var) -> NodeId {
    forward(g, f, wrt, true)
}

/// The partial derivative of `f` with respect to `wrt`, implicit unknowns held fixed (the
/// Jacobians of their own equations).
pub fn partial_derivative(g: &mut Graph, f: NodeId, wrt: Var) -> NodeId {
    forward(g, f, wrt, false)
}

/// The gradient of `f`: one derivative per entry of `wrt`, in order.
pub fn gradient(g: &mut Graph, f: NodeId, wrt: &[Var]) -> Vec<NodeId> {
    wrt.iter().map(|&v| derivative(g, f, v)).collect()
}

fn forward(g: &mut Graph, f: NodeId, wrt: Var, total: bool) -> NodeId {
    // With respect to an unknown itself, the others of its block are held: a partial derivative.
    let total = total && !matches!(wrt, Var::Implicit(_));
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
        d[i] = match node {
            Node::Var(v) if v == wrt => Some(g.one()),
            Node::Var(v @ Var::Implicit(_)) if total => {
                let s = implicit_slope(g, v, wrt);
                (g.as_const(s) != Some(0.0)).then_some(s)
            }
            Node::Var(_) | Node::Const(_) => None,
            _ if node
                .children()
                .into_iter()
                .flatten()
                .any(|c| d[c.index()].is_some()) =>
            {
                Some(rule(g, id, node, &d))
            }
            _ => None,
        };
    }
    d.last().copied().flatten().unwrap_or_else(|| g.zero())
}

/// `du/d(wrt)` of implicit unknown `u`: zero when its block's equations do not mention
/// `wrt` (nor, through another block, anything that does; blocks share no unknown).
fn implicit_slope(g: &mut Graph, u: Var, wrt: Var) -> NodeId {
    let Some((block, k)) = g.implicit_block_of(u) else {
        // No rule: a free leaf.
        return g.zero();
    };
    if let Some(slopes) = g.cached_slopes(block, wrt) {
        return slopes.get(k).copied().unwrap_or_else(|| g.zero());
    }
    let Some(rule) = g.implicit_rules().get(block).cloned() else {
        return g.zero();
    };
    let m = rule.unknowns.len();
    let b: Vec<NodeId> = rule
        .residuals
        .iter()
        .map(|&r| partial_derivative(g, r, wrt))
        .collect();
    let slopes = if b.iter().all(|&x| g.as_const(x) == Some(0.0)) {
        vec![g.zero(); m]
    } else {
        cramer(g, &rule.jacobian, &b, m)
    };
    g.cache_slopes(block, wrt, slopes.clone());
    slopes.get(k).copied().unwrap_or_else(|| g.zero())
}

/// `x = -A^-1 b` for the `m x m` row-major `a` (m <= 3), by Cramer's rule.
fn cramer(g: &mut Graph, a: &[NodeId], b: &[NodeId], m: usize) -> Vec<NodeId> {
    let at = |i: usize, j: usize| a.get(i * m + j).copied();
    let Some(full) = (0..m * m)
        .map(|e| at(e / m, e % m))
        .collect::<Option<Vec<_>>>()
    else {
        return vec![g.zero(); m];
    };
    let det_a = det(g, &full, m);
    (0..m)
        .map(|k| {
            // A with column k replaced by b.
            let replaced: Vec<NodeId> = (0..m * m)
                .map(|e| {
                    if e % m == k {
                        b.get(e / m).copied().unwrap_or(full[e])
                    } else {
                        full[e]
                    }
                })
                .collect();
            let det_k = det(g, &replaced, m);
            let ratio = g.div(det_k, det_a);
            g.neg(ratio)
        })
        .collect()
}

/// The determinant of the `m x m` row-major `a`, by cofactors along the first row (blocks
/// have at most three unknowns, so the expansion stays small).
fn det(g: &mut Graph, a: &[NodeId], m: usize) -> NodeId {
    match m {
        0 => g.one(),
        1 => a.first().copied().unwrap_or_else(|| g.zero()),
        _ => {
            let mut sum = g.zero();
            for c in 0..m {
                let minor: Vec<NodeId> = (m..m * m)
                    .filter(|e| e % m != c)
                    .filter_map(|e| a.get(e).copied())
                    .collect();
                let cofactor = det(g, &minor, m - 1);
                let Some(&head) = a.get(c) else {
                    continue;
                };
                let term = g.mul(head, cofactor);
                sum = if c % 2 == 0 {
                    g.add(sum, term)
                } else {
                    g.sub(sum, term)
                };
            }
            sum
        }
    }
}

/// The derivative of node `id` (which is `node`), given its operands' derivatives.
fn rule(g: &mut Graph, id: NodeId, node: Node, d: &[Option<NodeId>]) -> NodeId {
    // Children are older than `id`, so their entries are already filled.
    let dv = |g: &mut Graph, c: NodeId| d[c.index()].unwrap_or_else(|| g.zero());
    match node.op() {
        Some((op, [a, b])) => {
            let (da, db) = (dv(g, a), dv(g, b));
            op_rules::derivative(g, op, id, [a, b], [da, db])
        }
        None => g.zero(),
    }
}
