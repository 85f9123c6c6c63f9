//! Hash-consed scalar expression graph.
//!
//! Every node is interned: building the same operation on the same operands
//! twice yields the same [`NodeId`](crate::graph::expr::NodeId), so common subexpressions are shared by
//! construction. The constructors also fold constants and apply a small set
//! of local identities, so the graph never holds a foldable node.
//!
//! Operands are always created before the node that uses them, hence a child
//! id is always smaller than its parent's id. The other modules rely on this
//! to process nodes with a single forward pass over increasing ids.
//!
//! Constant operands fold by the model language's operation table ([`pkm_dsl::op`]), the same
//! rule the IR's folder applies; the per-operation rules of the code generator (derivative,
//! emitted tokens, cost) are in [`crate::graph::op_rules`].

use pkm_dsl::op::Op;
pub use pkm_dsl::op::Terms;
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
    /// Implicit unknown (a dependent pose coordinate or a passive joint), by index into the
    /// model's `implicit`: a function of the pose whose derivatives come from its equations
    /// (the graph's implicit rules, [`Graph::set_implicit_rules`]).
    Implicit(u16),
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
    /// A unary operation of the operation table.
    Unary(Op, NodeId),
    /// A binary operation of the operation table (operands of a commutative one in
    /// canonical order: constants first, then by id).
    Binary(Op, NodeId, NodeId),
}

impl Node {
    /// The operation at this node and its operands (the second one unused by unary
    /// operations, and set to the first); `None` for leaves.
    pub fn op(&self) -> Option<(Op, [NodeId; 2])> {
        match *self {
            Node::Const(_) | Node::Var(_) => None,
            Node::Unary(op, a) => Some((op, [a, a])),
            Node::Binary(op, a, b) => Some((op, [a, b])),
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
    /// The equations of the implicit unknowns, one block each, for their derivatives.
    implicit: Vec<ImplicitRule>,
    /// `(block, wrt) ->` the block's slopes `du/d(wrt)`, built once.
    slopes: HashMap<(usize, Var), Vec<NodeId>>,
    /// Pose variables: a full pose `[x, u]` holds implicit unknown `k` at `pose_len + k`.
    pose_len: usize,
    /// The implicit unknowns solved in closed form: their value, which the conversion of the
    /// IR puts in place of the leaf (`passes::closures::IrNodes`).
    closed: Vec<(u16, NodeId)>,
}

/// One block of implicit unknowns `u` and its equations `g(x, u) = 0` (as many as unknowns):
/// `du/dv = -(dg/du)^-1 dg/dv` for any other leaf `v`, the implicit function theorem.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ImplicitRule {
    /// The block's unknowns (`Var::Implicit`), in order.
    pub unknowns: Vec<Var>,
    /// Its equations' residuals, in order.
    pub residuals: Vec<NodeId>,
    /// `dg_i/du_j`, row-major, with the unknowns as independent leaves.
    pub jacobian: Vec<NodeId>,
}

/// The graph's constructors ([`Terms::add`], [`Terms::sin`], ...) fold constants and apply the
/// operation table's identities, then intern the node.
impl Terms for Graph {
    type Id = NodeId;
    const MERGES_CONSTANT_FACTORS: bool = true;

    fn value(&self, id: &NodeId) -> Option<f64> {
        self.as_const(*id)
    }

    fn operation(&self, id: &NodeId) -> Option<(Op, [NodeId; 2])> {
        self.node(*id).op()
    }

    fn same(&self, a: &NodeId, b: &NodeId) -> bool {
        // Hash-consed: equal structure is equal id.
        a == b
    }

    fn number(&mut self, v: f64) -> NodeId {
        self.constant(v)
    }

    fn make(&mut self, op: Op, a: NodeId, b: NodeId) -> NodeId {
        let node = if op.arity() == 1 {
            Node::Unary(op, a)
        } else if op.is_commutative() {
            let (a, b) = self.order(a, b);
            Node::Binary(op, a, b)
        } else {
            Node::Binary(op, a, b)
        };
        self.intern(node)
    }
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
            return self.div(zero, zero);
        }
        let one = self.one();
        let inf = self.div(one, zero);
        if v > 0.0 { inf } else { self.neg(inf) }
    }

    /// The constant `0`.
    pub fn zero(&mut self) -> NodeId {
        self.intern(Node::Const(0.0f64.to_bits()))
    }

    /// The constant `1`.
    pub fn one(&mut self) -> NodeId {
        self.intern(Node::Const(1.0f64.to_bits()))
    }

    /// Install the implicit unknowns' equations, one rule per block (before any derivative
    /// is taken: the derivatives of an unknown read them).
    pub fn set_implicit_rules(&mut self, rules: Vec<ImplicitRule>, pose_len: usize) {
        self.implicit = rules;
        self.slopes.clear();
        self.pose_len = pose_len;
    }

    /// Record that implicit unknown `k` is `value` (solved in closed form): the IR's leaf of
    /// it converts to `value` from now on.
    pub fn set_implicit_value(&mut self, k: u16, value: NodeId) {
        self.closed.push((k, value));
    }

    /// The closed-form value of implicit unknown `k`, if it has one.
    pub fn implicit_value(&self, k: u16) -> Option<NodeId> {
        self.closed.iter().find(|(u, _)| *u == k).map(|(_, v)| *v)
    }

    /// Where implicit unknown `k` sits in a full pose `[x, u]`: `pose_len + k`.
    pub fn full_pose_index(&self, v: Var) -> Option<usize> {
        match v {
            Var::Pose(i) => Some(usize::from(i)),
            Var::Implicit(k) => Some(self.pose_len + usize::from(k)),
            _ => None,
        }
    }

    /// The implicit rules, one per block.
    pub fn implicit_rules(&self) -> &[ImplicitRule] {
        &self.implicit
    }

    /// The block of implicit unknown `v` and its position in it.
    pub fn implicit_block_of(&self, v: Var) -> Option<(usize, usize)> {
        self.implicit
            .iter()
            .enumerate()
            .find_map(|(b, rule)| rule.unknowns.iter().position(|u| *u == v).map(|k| (b, k)))
    }

    /// The memoised slopes of block `block` with respect to `wrt`.
    pub(crate) fn cached_slopes(&self, block: usize, wrt: Var) -> Option<&Vec<NodeId>> {
        self.slopes.get(&(block, wrt))
    }

    /// Remember the slopes of block `block` with respect to `wrt`.
    pub(crate) fn cache_slopes(&mut self, block: usize, wrt: Var, slopes: Vec<NodeId>) {
        self.slopes.insert((block, wrt), slopes);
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

    /// Canonical operand order for commutative ops: constants first, then by id.
    fn order(&self, a: NodeId, b: NodeId) -> (NodeId, NodeId) {
        let key = |id: NodeId| (self.as_const(id).is_none(), id);
        if key(b) < key(a) { (b, a) } else { (a, b) }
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
        assert_eq!(g.as_const(pole), None, "the pole is not folded");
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
        let ninf = g.constant(f64::NEG_INFINITY);
        let nan = g.constant(f64::NAN);
        // Built as expressions (their values: codegen/tests/symbolic.rs).
        assert!([inf, ninf, nan].iter().all(|&id| !g.node(id).is_leaf()));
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
