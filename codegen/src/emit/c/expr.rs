//! C text of the graph's operations and of a scheduled [`Program`]: the same steps, in the same
//! order, as the Rust printer (`emit_program`), one `const pkm_real tN = ...;` per step.

use super::Scalar;
use crate::graph::expr::{Graph, Node, NodeId, Var};
use crate::graph::op_rules;
use crate::graph::schedule::Program;

/// The printed program: its statements and one C expression per output.
pub struct CProgram {
    /// One declaration per step, each on its own line, indented by four spaces.
    pub statements: String,
    /// A `tN`, a leaf or a literal per output, in order.
    pub outputs: Vec<String>,
}

/// A constant of the scalar type: the shortest decimal that reads back as the same `f64`
/// (so the C compiler's double is the graph's), converted to `float` by a cast for
/// `Scalar::Float` (round to nearest, as `pkm::__private::lit::<f32>`).
pub fn lit(v: f64, scalar: Scalar) -> String {
    if !v.is_finite() {
        // Graph constants are finite by construction; stay total anyway.
        return "((pkm_real)NAN)".to_owned();
    }
    let text = format!("{:?}", v.abs());
    let text = if v.is_sign_negative() {
        format!("(-{text})")
    } else {
        text
    };
    match scalar {
        Scalar::Double => text,
        Scalar::Float => format!("((float){text})"),
    }
}

/// The C text of program `p` on graph `g`; `leaf` names the leaves (`x[0]`, `p->l[2]`, ...).
pub fn program(g: &Graph, p: &Program, leaf: &dyn Fn(Var) -> String, scalar: Scalar) -> CProgram {
    let operand = |id: NodeId| -> String {
        match g.node(id) {
            Node::Const(bits) => lit(f64::from_bits(bits), scalar),
            Node::Var(v) => leaf(v),
            _ => format!("t{}", id.0),
        }
    };
    let mut statements = String::new();
    for &id in p.steps.iter().filter(|id| id.index() < g.len()) {
        let rhs = match g.node(id).op() {
            Some((op, [a, b])) => op_rules::c(op, [&operand(a), &operand(b)]),
            None => operand(id),
        };
        statements.push_str(&format!("    const pkm_real t{} = {rhs};\n", id.0));
    }
    let outputs = p
        .outputs
        .iter()
        .map(|&id| {
            if id.index() < g.len() {
                operand(id)
            } else {
                "((pkm_real)NAN)".to_owned()
            }
        })
        .collect();
    CProgram {
        statements,
        outputs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::expr::Terms;
    use crate::graph::schedule::schedule;

    #[test]
    fn prints_steps_in_order_with_exact_literals() {
        let mut g = Graph::new();
        let x = g.var(Var::Pose(0));
        let c = g.constant(-0.1);
        let m = g.mul(c, x);
        let s = g.sin(m);
        let program = program(
            &g,
            &schedule(&g, &[s, c]),
            &|_| "x[0]".into(),
            Scalar::Double,
        );
        assert_eq!(
            program.statements,
            format!(
                "    const pkm_real t{} = ((-0.1) * x[0]);\n    const pkm_real t{} = PKM_SIN(t{});\n",
                m.0, s.0, m.0
            )
        );
        assert_eq!(program.outputs, [format!("t{}", s.0), "(-0.1)".into()]);
        assert_eq!(lit(0.5, Scalar::Float), "((float)0.5)");
        assert_eq!(lit(1e-300, Scalar::Double), "1e-300");
    }
}
