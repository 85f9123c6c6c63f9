//! Hash-consed scalar expression graph.
//!
//! Every node is interned: building the same operation on the same operands
//! twice yields the same [`NodeId`](crate::expr::NodeId), so common subexpressions are shared by
//! construction. The constructors also fold constants and apply a small set
//! of local identities, so the graph never holds a foldable node.
//!
//! Operands are always created before the node that uses them, hence a child
//! id is always smaller than its parent's id. The other modules rely on this
//! to process nodes with a single forward pass over increasing ids.
//!
//! Constant operands fold by the model language's operation table ([`pkm_dsl::op`]), the same
//! rule the IR's folder applies; the per-operation rules of the code generator (derivative,
//! emitted tokens, cost) are in [`crate::op_rules`].

use pkm_dsl::op::Op;
use std::collections::{BTreeSet, HashMap};

/// Index of a node in a [`Graph`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub u32);

impl NodeId {
    /// The id as a `usize` index into the graph's node list.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Leaf inputs. Indices are 0-based slots.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Var {
    /// Slot of the end-effector pose vector.
    Pose(u16),
    /// Slot of the joint vector.
    Joint(u16),
    /// Slot of the geometric parameter vector.
    Param(u16),
    /// Slot of the velocity vector `(xdot, qdot)` (`2 N`: the pose rates, then the joint
    /// rates); only the dynamics' functions use it.
    Rate(u16),
}

/// One node of the expression graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A constant, stored as `f64` bits; always finite, `-0.0` normalised to `0.0`.
    Const(u64),
    /// A leaf input.
    Var(Var),
    /// `-a`.
    Neg(NodeId),
    /// `a + b` (operands in canonical order).
    Add(NodeId, NodeId),
    /// `a - b`.
    Sub(NodeId, NodeId),
    /// `a * b` (operands in canonical order).
    Mul(NodeId, NodeId),
    /// `a / b`.
    Div(NodeId, NodeId),
    /// Square root.
    Sqrt(NodeId),
    /// Sine.
    Sin(NodeId),
    /// Cosine.
    Cos(NodeId),
    /// Tangent.
    Tan(NodeId),
    /// Arc sine.
    Asin(NodeId),
    /// Arc cosine.
    Acos(NodeId),
    /// Four-quadrant arc tangent of `(y, x)`.
    Atan2(NodeId, NodeId),
}

impl Node {
    /// The operation at this node and its operands (the second one unused by unary
    /// operations, and set to the first); `None` for leaves.
    pub fn op(&self) -> Option<(Op, [NodeId; 2])> {
        Some(match *self {
            Node::Const(_) | Node::Var(_) => return None,
            Node::Neg(a) => (Op::Neg, [a, a]),
            Node::Sqrt(a) => (Op::Sqrt, [a, a]),
            Node::Sin(a) => (Op::Sin, [a, a]),
            Node::Cos(a) => (Op::Cos, [a, a]),
            Node::Tan(a) => (Op::Tan, [a, a]),
            Node::Asin(a) => (Op::Asin, [a, a]),
            Node::Acos(a) => (Op::Acos, [a, a]),
            Node::Add(a, b) => (Op::Add, [a, b]),
            Node::Sub(a, b) => (Op::Sub, [a, b]),
            Node::Mul(a, b) => (Op::Mul, [a, b]),
            Node::Div(a, b) => (Op::Div, [a, b]),
            Node::Atan2(a, b) => (Op::Atan2, [a, b]),
        })
    }

    /// The node applying `op` to `a` (and `b` for binary operations), as stored (no folding).
    fn of_op(op: Op, a: NodeId, b: NodeId) -> Node {
        match op {
            Op::Neg => Node::Neg(a),
            Op::Add => Node::Add(a, b),
            Op::Sub => Node::Sub(a, b),
            Op::Mul => Node::Mul(a, b),
            Op::Div => Node::Div(a, b),
            Op::Sqrt => Node::Sqrt(a),
            Op::Sin => Node::Sin(a),
            Op::Cos => Node::Cos(a),
            Op::Tan => Node::Tan(a),
            Op::Asin => Node::Asin(a),
            Op::Acos => Node::Acos(a),
            Op::Atan2 => Node::Atan2(a, b),
        }
    }

    /// The operands of this node in order (`[None, None]` for leaves).
    pub fn children(&self) -> [Option<NodeId>; 2] {
        match self.op() {
            None => [None, None],
            Some((op, [a, b])) => [Some(a), (op.arity() == 2).then_some(b)],
        }
    }

    /// Whether this node is a leaf (a constant or a variable).
    pub fn is_leaf(&self) -> bool {
        matches!(self, Node::Const(_) | Node::Var(_))
    }
}

/// A hash-consed expression graph.
#[derive(Clone, Debug, Default)]
pub struct Graph {
    nodes: Vec<Node>,
    // Only used for lookup, never iterated, so output order stays deterministic.
    memo: HashMap<Node, NodeId>,
}

/// The graph's unary constructors, one line each: `name => Op` builds `Op(a)` through
/// [`Graph::unary`] (folding by the operation table, then interning).
macro_rules! unary_constructors {
    ($($(#[$doc:meta])* $name:ident => $op:ident,)*) => {$(
        $(#[$doc])*
        pub fn $name(&mut self, a: NodeId) -> NodeId {
            self.unary(Op::$op, a)
        }
    )*};
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the graph has no nodes.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node stored under `id` (which must come from this graph).
    pub fn node(&self, id: NodeId) -> Node {
        self.nodes[id.index()]
    }

    /// Interns `n`, returning the existing id if the same node was built before.
    fn intern(&mut self, n: Node) -> NodeId {
        if let Some(&id) = self.memo.get(&n) {
            return id;
        }
        // Memory runs out long before 2^32 nodes, so the cast cannot wrap.
        let id = NodeId(self.nodes.len() as u32);
        self.nodes.push(n);
        self.memo.insert(n, id);
        id
    }

    /// A constant node, or `None` if `v` is not finite.
    pub fn try_constant(&mut self, v: f64) -> Option<NodeId> {
        if !v.is_finite() {
            return None;
        }
        // Normalise -0.0 so that 0.0 and -0.0 share one node.
        let v = if v == 0.0 { 0.0 } else { v };
        Some(self.intern(Node::Const(v.to_bits())))
    }

    /// A constant node. Meant for finite values (use [`Graph::try_constant`]
    /// for user data). A non-finite value cannot be stored as a constant, so
    /// it is built as the equivalent expression (`0/0` for NaN, `1/0` and
    /// `-(1/0)` for the infinities), which evaluates to the same value.
    pub fn constant(&mut self, v: f64) -> NodeId {
        if let Some(id) = self.try_constant(v) {
            return id;
        }
        let zero = self.zero();
        if v.is_nan() {
            return self.intern(Node::Div(zero, zero));
        }
        let one = self.one();
        let inf = self.intern(Node::Div(one, zero));
        if v > 0.0 { inf } else { self.neg(inf) }
    }

    /// Internal constant helper for folded results: `None` if not finite.
    fn fold(&mut self, v: f64) -> Option<NodeId> {
        self.try_constant(v)
    }

    /// `op` on constant operands, folded by the operation table (`None` if not foldable).
    fn fold_op(&mut self, op: Op, a: NodeId, b: NodeId) -> Option<NodeId> {
        let x = self.as_const(a)?;
        let y = if op.arity() == 2 {
            self.as_const(b)?
        } else {
            0.0
        };
        op.fold(x, y).and_then(|v| self.fold(v))
    }

    /// `op` applied to `a` (and `b` for binary operations) through the smart constructor of
    /// that operation, so the result is folded and canonical.
    pub fn apply(&mut self, op: Op, a: NodeId, b: NodeId) -> NodeId {
        match op {
            Op::Neg => self.neg(a),
            Op::Add => self.add(a, b),
            Op::Sub => self.sub(a, b),
            Op::Mul => self.mul(a, b),
            Op::Div => self.div(a, b),
            Op::Atan2 => self.atan2(a, b),
            Op::Sqrt | Op::Sin | Op::Cos | Op::Tan | Op::Asin | Op::Acos => self.unary(op, a),
        }
    }

    /// The constant `0`.
    pub fn zero(&mut self) -> NodeId {
        self.intern(Node::Const(0.0f64.to_bits()))
    }

    /// The constant `1`.
    pub fn one(&mut self) -> NodeId {
        self.intern(Node::Const(1.0f64.to_bits()))
    }

    /// A leaf input.
    pub fn var(&mut self, v: Var) -> NodeId {
        self.intern(Node::Var(v))
    }

    /// The value of `id` if it is a constant.
    pub fn as_const(&self, id: NodeId) -> Option<f64> {
        match self.node(id) {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    /// Whether `id` is the constant `c`.
    fn is_const(&self, id: NodeId, c: f64) -> bool {
        self.as_const(id) == Some(c)
    }

    /// The operand of `id` if it is a negation.
    fn as_neg(&self, id: NodeId) -> Option<NodeId> {
        match self.node(id) {
            Node::Neg(x) => Some(x),
            _ => None,
        }
    }

    /// Canonical operand order for commutative ops: constants first, then by id.
    fn order(&self, a: NodeId, b: NodeId) -> (NodeId, NodeId) {
        let key = |id: NodeId| (self.as_const(id).is_none(), id);
        if key(b) < key(a) { (b, a) } else { (a, b) }
    }

    /// `-a`.
    pub fn neg(&mut self, a: NodeId) -> NodeId {
        if let Some(c) = self.as_const(a) {
            // Negating a finite value is finite.
            return self.constant(-c);
        }
        if let Some(x) = self.as_neg(a) {
            return x;
        }
        self.intern(Node::Neg(a))
    }

    /// `a + b`.
    pub fn add(&mut self, a: NodeId, b: NodeId) -> NodeId {
        if let Some(id) = self.fold_op(Op::Add, a, b) {
            return id;
        }
        match (self.as_neg(a), self.as_neg(b)) {
            _ if self.is_const(a, 0.0) => b,
            _ if self.is_const(b, 0.0) => a,
            (_, Some(y)) => self.sub(a, y),
            (Some(x), None) => self.sub(b, x),
            (None, None) => {
                let (a, b) = self.order(a, b);
                self.intern(Node::Add(a, b))
            }
        }
    }

    /// `a - b`.
    pub fn sub(&mut self, a: NodeId, b: NodeId) -> NodeId {
        if let Some(id) = self.fold_op(Op::Sub, a, b) {
            return id;
        }
        match self.as_neg(b) {
            _ if self.is_const(b, 0.0) => a,
            _ if self.is_const(a, 0.0) => self.neg(b),
            _ if a == b => self.zero(),
            Some(y) => self.add(a, y),
            None => self.intern(Node::Sub(a, b)),
        }
    }

    /// `a * b`.
    pub fn mul(&mut self, a: NodeId, b: NodeId) -> NodeId {
        if let Some(id) = self.fold_op(Op::Mul, a, b) {
            return id;
        }
        let (a, b) = self.order(a, b);
        if let Some(c) = self.as_const(a) {
            if c == 0.0 {
                return self.zero();
            }
            if c == 1.0 {
                return b;
            }
            if c == -1.0 {
                return self.neg(b);
            }
            // c * (d * x) = (c * d) * x, when c * d is representable.
            if let Node::Mul(d, x) = self.node(b)
                && let Some(d) = self.as_const(d)
                && let Some(cd) = self.fold(c * d)
            {
                return self.mul(cd, x);
            }
            // c * (-x) = (-c) * x: the sign goes into the constant for free.
            if let Some(x) = self.as_neg(b) {
                let nc = self.constant(-c);
                return self.mul(nc, x);
            }
        }
        match (self.as_neg(a), self.as_neg(b)) {
            (Some(x), Some(y)) => self.mul(x, y),
            (Some(x), None) => {
                let m = self.mul(x, b);
                self.neg(m)
            }
            (None, Some(y)) => {
                let m = self.mul(a, y);
                self.neg(m)
            }
            (None, None) => self.intern(Node::Mul(a, b)),
        }
    }

    /// `a / b`. Never folds `x / x`: `x` may be zero or infinite at run time.
    pub fn div(&mut self, a: NodeId, b: NodeId) -> NodeId {
        if let Some(id) = self.fold_op(Op::Div, a, b) {
            return id;
        }
        if self.is_const(b, 1.0) {
            return a;
        }
        if self.is_const(b, -1.0) {
            return self.neg(a);
        }
        if self.is_const(a, 0.0) && !self.is_const(b, 0.0) {
            return self.zero();
        }
        self.intern(Node::Div(a, b))
    }

    /// A unary call (`sqrt`, trigonometry), folded by the operation table: exact at multiples
    /// of pi/2 for sine, cosine and tangent, never at a tangent pole.
    fn unary(&mut self, op: Op, a: NodeId) -> NodeId {
        if let Some(id) = self.fold_op(op, a, a) {
            return id;
        }
        self.intern(Node::of_op(op, a, a))
    }

    unary_constructors! {
        /// Square root.
        sqrt => Sqrt,
        /// Sine; exact at multiples of pi/2.
        sin => Sin,
        /// Cosine; exact at multiples of pi/2.
        cos => Cos,
        /// Tangent; exactly 0 at multiples of pi, not folded at odd multiples of pi/2.
        tan => Tan,
        /// Arc sine.
        asin => Asin,
        /// Arc cosine.
        acos => Acos,
    }

    /// Four-quadrant arc tangent of `y / x`.
    pub fn atan2(&mut self, y: NodeId, x: NodeId) -> NodeId {
        if let Some(id) = self.fold_op(Op::Atan2, y, x) {
            return id;
        }
        self.intern(Node::Atan2(y, x))
    }

    /// Marks every node reachable from `roots` (indices up to the largest root).
    pub(crate) fn reachable(&self, roots: &[NodeId]) -> Vec<bool> {
        let n = roots
            .iter()
            .map(|r| r.index() + 1)
            .max()
            .unwrap_or(0)
            .min(self.nodes.len());
        let mut seen = vec![false; n];
        for r in roots {
            if let Some(s) = seen.get_mut(r.index()) {
                *s = true;
            }
        }
        // Children have smaller ids, so one downward sweep reaches everything.
        for i in (0..n).rev() {
            if seen[i] {
                for c in self.nodes[i].children().into_iter().flatten() {
                    seen[c.index()] = true;
                }
            }
        }
        seen
    }

    /// The leaf variables reachable from `id`.
    pub fn vars_of(&self, id: NodeId) -> BTreeSet<Var> {
        self.reachable(&[id])
            .iter()
            .enumerate()
            .filter(|&(_, &s)| s)
            .filter_map(|(i, _)| match self.nodes[i] {
                Node::Var(v) => Some(v),
                _ => None,
            })
            .collect()
    }

    /// Whether `v` is reachable from `id`.
    pub fn depends_on(&self, id: NodeId, v: Var) -> bool {
        // The Var node's id is known via the memo, so only its presence matters.
        match self.memo.get(&Node::Var(v)) {
            Some(&leaf) if leaf <= id => self.reachable(&[id]).get(leaf.index()) == Some(&true),
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trig_folds_exactly_at_quarter_turns() {
        use std::f64::consts::PI;
        let mut g = Graph::new();
        let pi = g.constant(PI);
        let half = g.constant(PI / 2.0);
        let (s, c, t) = (g.sin(pi), g.cos(pi), g.tan(pi));
        assert_eq!(
            [s, c, t].map(|id| g.as_const(id)),
            [Some(0.0), Some(-1.0), Some(0.0)]
        );
        let pole = g.tan(half);
        assert!(matches!(g.node(pole), Node::Tan(_)));
    }

    #[test]
    fn negative_zero_is_normalised() {
        let mut g = Graph::new();
        let a = g.constant(0.0);
        let b = g.constant(-0.0);
        assert_eq!(a, b);
        assert_eq!(g.as_const(a).map(f64::to_bits), Some(0.0f64.to_bits()));
    }

    #[test]
    fn non_finite_constants() {
        let mut g = Graph::new();
        assert_eq!(g.try_constant(f64::NAN), None);
        assert_eq!(g.try_constant(f64::INFINITY), None);
        let inf = g.constant(f64::INFINITY);
        assert!(matches!(g.node(inf), Node::Div(_, _)));
        let ninf = g.constant(f64::NEG_INFINITY);
        assert!(matches!(g.node(ninf), Node::Neg(_)));
    }

    #[test]
    fn children_are_older_than_parents() {
        let mut g = Graph::new();
        let x = g.var(Var::Pose(0));
        let y = g.var(Var::Joint(1));
        let s = g.add(y, x);
        let t = g.sin(s);
        let u = g.atan2(t, x);
        for id in [s, t, u] {
            for c in g.node(id).children().into_iter().flatten() {
                assert!(c < id);
            }
        }
        assert!(g.depends_on(u, Var::Joint(1)));
        assert!(!g.depends_on(u, Var::Param(0)));
        assert!(!g.depends_on(x, Var::Joint(1)));
        let vars: Vec<Var> = g.vars_of(u).into_iter().collect();
        assert_eq!(vars, vec![Var::Pose(0), Var::Joint(1)]);
    }
}
