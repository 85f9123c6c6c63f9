//! Symbolic differentiation, one rule per operation.
//!
//! The derivative is built by a forward pass over node ids in increasing
//! order (children always precede parents), so there is no recursion and the
//! depth of an expression does not matter. Each node's derivative is computed
//! once per call and shared, and the graph's constructors fold away the zero
//! and one factors that the rules produce.

use crate::expr::{Graph, Node, NodeId, Var};

/// The derivative of `f` with respect to `wrt`.
///
/// Rules (with `u'` the derivative of the operand):
/// - `sqrt u -> u' / (2 sqrt u)`, reusing the `sqrt` node;
/// - `sin u -> cos(u) u'`, `cos u -> -(sin(u) u')`;
/// - `tan u -> u' (1 + tan(u)^2)`, reusing the `tan` node;
/// - `asin u -> u' / sqrt(1 - u^2)`, `acos u -> -(u' / sqrt(1 - u^2))`;
/// - `atan2(y, x) -> (x y' - y x') / (x^2 + y^2)`;
/// - `a / b -> (a' - q b') / b` with `q = a / b` the quotient node itself,
///   which reuses the division and needs no `b^2`.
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
    match node {
        Node::Const(_) => g.zero(),
        Node::Var(_) => g.one(),
        Node::Neg(a) => {
            let da = dv(g, a);
            g.neg(da)
        }
        Node::Add(a, b) => {
            let (da, db) = (dv(g, a), dv(g, b));
            g.add(da, db)
        }
        Node::Sub(a, b) => {
            let (da, db) = (dv(g, a), dv(g, b));
            g.sub(da, db)
        }
        Node::Mul(a, b) => {
            let (da, db) = (dv(g, a), dv(g, b));
            let l = g.mul(da, b);
            let r = g.mul(a, db);
            g.add(l, r)
        }
        Node::Div(a, b) => {
            let (da, db) = (dv(g, a), dv(g, b));
            let qdb = g.mul(id, db);
            let num = g.sub(da, qdb);
            g.div(num, b)
        }
        Node::Sqrt(a) => {
            let da = dv(g, a);
            let two = g.constant(2.0);
            let den = g.mul(two, id);
            g.div(da, den)
        }
        Node::Sin(a) => {
            let da = dv(g, a);
            let c = g.cos(a);
            g.mul(c, da)
        }
        Node::Cos(a) => {
            let da = dv(g, a);
            let s = g.sin(a);
            let m = g.mul(s, da);
            g.neg(m)
        }
        Node::Tan(a) => {
            let da = dv(g, a);
            let one = g.one();
            let t2 = g.mul(id, id);
            let sec2 = g.add(one, t2);
            g.mul(da, sec2)
        }
        Node::Asin(a) | Node::Acos(a) => {
            let da = dv(g, a);
            let one = g.one();
            let a2 = g.mul(a, a);
            let rest = g.sub(one, a2);
            let den = g.sqrt(rest);
            let q = g.div(da, den);
            if matches!(node, Node::Acos(_)) {
                g.neg(q)
            } else {
                q
            }
        }
        Node::Atan2(y, x) => {
            let (dy, dx) = (dv(g, y), dv(g, x));
            let l = g.mul(x, dy);
            let r = g.mul(y, dx);
            let num = g.sub(l, r);
            let x2 = g.mul(x, x);
            let y2 = g.mul(y, y);
            let den = g.add(x2, y2);
            g.div(num, den)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn independent_is_zero() {
        let mut g = Graph::new();
        let x = g.var(Var::Joint(0));
        let s = g.sin(x);
        let d = derivative(&mut g, s, Var::Pose(0));
        assert_eq!(g.as_const(d), Some(0.0));
    }

    #[test]
    fn linear_is_constant() {
        let mut g = Graph::new();
        let x = g.var(Var::Joint(0));
        let three = g.constant(3.0);
        let f = g.mul(three, x);
        let d = derivative(&mut g, f, Var::Joint(0));
        assert_eq!(g.as_const(d), Some(3.0));
    }

    #[test]
    fn foreign_node_does_not_panic() {
        let mut g = Graph::new();
        let d = derivative(&mut g, NodeId(42), Var::Joint(0));
        assert_eq!(g.as_const(d), Some(0.0));
    }
}
