//! Substituting leaves: the expressions of a graph with some variables replaced by other
//! nodes, built in the same graph through its folding constructors (so `x * 0` folds away and
//! the untouched subexpressions keep their ids).

use crate::graph::expr::{Graph, Node, NodeId, Terms, Var};

/// `outputs` with every variable `v` for which `with(g, v)` is `Some(node)` replaced by that
/// node. One forward sweep over the reachable ids (children precede parents), no recursion.
pub fn substitute_vars(
    g: &mut Graph,
    outputs: &[NodeId],
    with: &dyn Fn(&mut Graph, Var) -> Option<NodeId>,
) -> Vec<NodeId> {
    let reach = g.reachable(outputs);
    let mut map: Vec<Option<NodeId>> = vec![None; reach.len()];
    for (i, &r) in reach.iter().enumerate() {
        if !r {
            continue;
        }
        let id = NodeId(u32::try_from(i).unwrap_or(u32::MAX));
        let m = |c: NodeId| map.get(c.index()).copied().flatten().unwrap_or(c);
        let new = match g.node(id) {
            Node::Var(v) => with(g, v).unwrap_or(id),
            Node::Const(_) => id,
            node => match node.op() {
                Some((op, [a, b])) => {
                    let (na, nb) = (m(a), m(b));
                    if (na, nb) == (a, b) {
                        id
                    } else {
                        g.apply(op, na, nb)
                    }
                }
                None => id,
            },
        };
        map[i] = Some(new);
    }
    outputs
        .iter()
        .map(|&o| map.get(o.index()).copied().flatten().unwrap_or(o))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::eval::eval;

    #[test]
    fn substitutes_and_folds() {
        let mut g = Graph::new();
        let (x, y) = (g.var(Var::Pose(0)), g.var(Var::Joint(0)));
        let xy = g.mul(x, y);
        let f = g.add(xy, y);
        let zero = |g: &mut Graph, v: Var| (v == Var::Pose(0)).then(|| g.zero());
        let out = substitute_vars(&mut g, &[f, y], &zero);
        // x y + y at x = 0 folds to y itself; y is untouched.
        assert_eq!(out, vec![y, y]);
        let two = |g: &mut Graph, v: Var| (v == Var::Pose(0)).then(|| g.constant(2.0));
        let out = substitute_vars(&mut g, &[f], &two);
        let v = eval(&g, &out, &|v| if v == Var::Joint(0) { 3.0 } else { 0.0 });
        assert_eq!(v, vec![9.0]);
    }
}
