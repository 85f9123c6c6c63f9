//! Stage "derive the closures": IR expressions -> nodes of the expression graph, and each
//! chain's closure constraint `f(x, q) = |A - B|^2 - L^2`.

use crate::graph::expr::{Graph, Node, NodeId, Terms, Var};
use pkm_dsl::ir::{Chain, Expr};
use pkm_dsl::op::Op;
use std::collections::HashMap;
use std::rc::Rc;

/// The graph node of every IR expression converted so far, so that shared IR subtrees (`let`
/// bindings) become one node each.
#[derive(Debug, Default)]
pub struct IrNodes {
    // Keyed by address: the IR shares subtrees through `Rc`, and the model outlives this map.
    node_of: HashMap<*const Expr, NodeId>,
}

impl IrNodes {
    /// An empty map.
    pub fn new() -> Self {
        Self::default()
    }

    /// The node already built for `e`, if any.
    fn get(&self, e: &Rc<Expr>) -> Option<NodeId> {
        self.node_of.get(&Rc::as_ptr(e)).copied()
    }

    /// The graph node of IR expression `e`, built through the graph's folding constructors.
    pub fn graph_of(&mut self, g: &mut Graph, e: &Rc<Expr>) -> NodeId {
        // Post-order with an explicit stack: IR trees can be deep.
        let mut stack: Vec<(&Rc<Expr>, bool)> = vec![(e, false)];
        while let Some((cur, expanded)) = stack.pop() {
            if self.get(cur).is_some() {
                continue;
            }
            let args = cur
                .operation()
                .map(|(_, args)| args)
                .unwrap_or([None, None]);
            if !expanded && args.iter().flatten().any(|a| self.get(a).is_none()) {
                stack.push((cur, true));
                stack.extend(args.into_iter().flatten().map(|a| (a, false)));
                continue;
            }
            let node = self.node(g, cur);
            self.node_of.insert(Rc::as_ptr(cur), node);
        }
        self.get(e).unwrap_or_else(|| g.zero())
    }

    /// The node of `e`, whose operands are already built.
    fn node(&self, g: &mut Graph, e: &Rc<Expr>) -> NodeId {
        let built = |a: Option<&Rc<Expr>>| a.and_then(|a| self.get(a));
        match **e {
            Expr::Num(v) => g.try_constant(v).unwrap_or_else(|| g.zero()),
            Expr::Pose(i) => g.var(Var::Pose(i as u16)),
            Expr::Joint(i) => g.var(Var::Joint(i as u16)),
            Expr::Param(i) => g.var(Var::Param(i as u16)),
            // An unknown solved in closed form is its value (`passes::implicit`).
            Expr::Implicit(i) => g
                .implicit_value(i as u16)
                .unwrap_or_else(|| g.var(Var::Implicit(i as u16))),
            _ => match e.operation() {
                Some((op, [a, b])) => {
                    let a = built(a).unwrap_or_else(|| g.zero());
                    // Unary operations ignore the second operand.
                    let b = built(b).unwrap_or(a);
                    g.apply(op, a, b)
                }
                None => g.zero(),
            },
        }
    }
}

/// The closure constraint of `chain`: `f = |A - B|^2 - L^2` (or a general closure's
/// `LHS - RHS`), zero on a consistent configuration.
pub fn constraint(g: &mut Graph, nodes: &mut IrNodes, chain: &Chain) -> NodeId {
    // A general closure is its own residual, `LHS - RHS`.
    if let Some(residual) = &chain.closure_residual {
        return nodes.graph_of(g, residual);
    }
    let mut squared_distance = g.zero();
    for c in 0..3 {
        let a = nodes.graph_of(g, &chain.closure_a[c]);
        let b = nodes.graph_of(g, &chain.closure_b[c]);
        let d = g.sub(a, b);
        let d2 = g.mul(d, d);
        squared_distance = g.add(squared_distance, d2);
    }
    let length = nodes.graph_of(g, &chain.closure_length);
    // A length written sqrt(u) closes as |A - B|^2 = u: the same zeros (for u < 0 neither
    // form has one), and the form the IKM recognises (an elbow-actuated chain's natural
    // `sqrt(l1^2 + l2^2 + 2 l1 l2 cos q)` is then linear in cos q).
    let length2 = match g.node(length) {
        Node::Unary(Op::Sqrt, u) => u,
        _ => g.mul(length, length),
    };
    g.sub(squared_distance, length2)
}
