//! Stage "implicit unknowns": the `depends { }` coordinates and `passive` variables with their
//! `constraint` equations, block by block (`pkm_dsl::implicit_blocks`): each block's residuals
//! and their Jacobian in its unknowns become graph nodes, installed in the graph as the rules
//! of the unknowns' derivatives, and the description of the Newton solve the generated code
//! runs before anything reads an unknown. The same solve in `f64` serves the build-time
//! evaluations (reference checks, branch choice, `pkmc`).

use crate::graph::diff;
use crate::graph::eval;
use crate::graph::expr::{Graph, ImplicitRule, NodeId, Terms, Var};
use crate::graph::substitute::substitute_vars;
use crate::passes::closures::IrNodes;
use pkm_dsl::implicit_blocks::implicit_blocks;
use pkm_dsl::ir::Model;
use pkm_runtime::__private::solve_block;
use pkm_runtime::Error;

/// One block's solve.
#[derive(Clone, Debug, PartialEq)]
pub struct BlockSolve {
    /// Its unknowns (indices into the model's `implicit`), in order.
    pub unknowns: Vec<usize>,
    /// The residuals `g` (m), then `dg/du` row-major (m x m): the Newton step's inputs.
    pub outputs: Vec<NodeId>,
    /// Where the iteration starts: the middle of each declared range, else 0.
    pub start: Vec<f64>,
    /// Each unknown's declared range (SI), if any.
    pub ranges: Vec<Option<(f64, f64)>>,
    /// Each unknown's name.
    pub names: Vec<String>,
}

/// An unknown solved in closed form: a block of one equation affine in it, `a u + b = 0`
/// with `a` free of `u`, so `u = -b / a`.
#[derive(Clone, Debug, PartialEq)]
pub struct ClosedForm {
    /// The unknown (an index into the model's `implicit`).
    pub unknown: usize,
    /// Its value, a node of the pose and the parameters.
    pub value: NodeId,
    /// Its declared range (SI), if any: the IKM refuses a value outside it.
    pub range: Option<(f64, f64)>,
    /// Its name.
    pub name: String,
}

/// Every block of a model, in solve order; empty without implicit unknowns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ImplicitSystem {
    /// The blocks solved numerically.
    pub blocks: Vec<BlockSolve>,
    /// The unknowns solved in closed form (computed after the blocks).
    pub closed: Vec<ClosedForm>,
    /// Number of implicit unknowns (the model's `implicit`).
    pub count: usize,
}

impl ImplicitSystem {
    /// Whether the model has no implicit unknown.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }
}

/// Convert the constraints to graph nodes, install the derivative rules in `g` and describe
/// the solve. Nothing is added to the graph for a model without implicit unknowns, so its
/// numbering (and every other model's generated code) is unchanged.
pub fn build(g: &mut Graph, model: &Model) -> ImplicitSystem {
    let mut rules = Vec::new();
    let mut blocks = Vec::new();
    let mut closed = Vec::new();
    // The residuals on a map of their own: the main conversion must not remember an unknown
    // solved in closed form as a leaf.
    let mut nodes = IrNodes::new();
    for block in implicit_blocks(model) {
        let unknowns: Vec<Var> = block
            .unknowns
            .iter()
            .map(|&u| Var::Implicit(u as u16))
            .collect();
        let residuals: Vec<NodeId> = block
            .equations
            .iter()
            .filter_map(|&e| model.constraints.get(e))
            .map(|c| nodes.graph_of(g, &c.residual))
            .collect();
        if let Some(form) = closed_form(g, model, &block.unknowns, &residuals) {
            let k = form.unknown as u16;
            g.set_implicit_value(k, form.value);
            closed.push(form);
            continue;
        }
        let jacobian: Vec<NodeId> = residuals
            .iter()
            .flat_map(|&r| unknowns.iter().map(move |&u| (r, u)))
            .collect::<Vec<_>>()
            .into_iter()
            .map(|(r, u)| diff::partial_derivative(g, r, u))
            .collect();
        let vars = block.unknowns.iter().filter_map(|&u| model.implicit.get(u));
        let start = vars
            .clone()
            .map(|v| v.range.map_or(0.0, |(lo, hi)| 0.5 * (lo + hi)))
            .collect();
        let ranges = vars.clone().map(|v| v.range).collect();
        let names = vars.map(|v| v.name.clone()).collect();
        blocks.push(BlockSolve {
            unknowns: block.unknowns.clone(),
            outputs: [residuals.as_slice(), &jacobian].concat(),
            start,
            ranges,
            names,
        });
        rules.push(ImplicitRule {
            unknowns,
            residuals,
            jacobian,
        });
    }
    g.set_implicit_rules(rules, model.pose.len());
    ImplicitSystem {
        blocks,
        closed,
        count: model.implicit.len(),
    }
}

/// The closed form of a block of one unknown whose equation is affine in it: `r = a u + b`
/// with `a = dr/du` free of `u`, so `u = -b / a` (`b` is `r` at `u = 0`).
fn closed_form(
    g: &mut Graph,
    model: &Model,
    unknowns: &[usize],
    residuals: &[NodeId],
) -> Option<ClosedForm> {
    let (&[k], &[r]) = (unknowns, residuals) else {
        return None;
    };
    let u = Var::Implicit(k as u16);
    let a = diff::partial_derivative(g, r, u);
    if g.depends_on(a, u) || g.as_const(a) == Some(0.0) {
        return None;
    }
    let at_zero = substitute_vars(g, &[r], &|g: &mut Graph, v| (v == u).then(|| g.zero()));
    let b = at_zero.first().copied()?;
    let ratio = g.div(b, a);
    let value = g.neg(ratio);
    let var = model.implicit.get(k)?;
    Some(ClosedForm {
        unknown: k,
        value,
        range: var.range,
        name: var.name.clone(),
    })
}

/// Names the `f64` solve passes to the runtime (its error names an unknown by them).
const POSITION_NAMES: [&str; pkm_runtime::__private::MAX_BLOCK] = ["0", "1", "2"];

/// The implicit unknowns at pose `x` and parameters `p`, in `f64`, by the generated code's
/// own solve (`pkm::__private::solve_block`) on residuals evaluated from the graph; an
/// `OutOfRange` error names the unknown.
///
/// # Errors
/// The solve's error.
pub fn solve_f64(
    system: &ImplicitSystem,
    g: &Graph,
    p: &[f64],
    x: &[f64],
) -> Result<Vec<f64>, ImplicitError> {
    let mut u = vec![f64::NAN; system.count];
    for block in &system.blocks {
        let m = block.unknowns.len();
        let mut values = block.start.clone();
        let names = POSITION_NAMES.get(..m).unwrap_or(&POSITION_NAMES);
        let result = solve_block(&mut values, names, &block.ranges, |trial, gv, jac| {
            for (&k, &v) in block.unknowns.iter().zip(trial) {
                if let Some(slot) = u.get_mut(k) {
                    *slot = v;
                }
            }
            let env = |v: Var| match v {
                Var::Pose(i) => x.get(usize::from(i)).copied().unwrap_or(f64::NAN),
                Var::Param(i) => p.get(usize::from(i)).copied().unwrap_or(f64::NAN),
                Var::Implicit(i) => u.get(usize::from(i)).copied().unwrap_or(f64::NAN),
                Var::Joint(_) | Var::Rate(_) => f64::NAN,
            };
            let out = eval::eval(g, &block.outputs, &env);
            let (res, jv) = out.split_at(m.min(out.len()));
            gv.iter_mut().zip(res).for_each(|(a, b)| *a = *b);
            jac.iter_mut().zip(jv).for_each(|(a, b)| *a = *b);
        });
        result.map_err(|e| match e {
            Error::OutOfRange { variable, value } => {
                let position: usize = variable.parse().unwrap_or(0);
                ImplicitError::OutOfRange {
                    name: block.names.get(position).cloned().unwrap_or_default(),
                    value,
                }
            }
            other => ImplicitError::Solve(other),
        })?;
        for (&k, v) in block.unknowns.iter().zip(values) {
            if let Some(slot) = u.get_mut(k) {
                *slot = v;
            }
        }
    }
    let env = |v: Var| match v {
        Var::Pose(i) => x.get(usize::from(i)).copied().unwrap_or(f64::NAN),
        Var::Param(i) => p.get(usize::from(i)).copied().unwrap_or(f64::NAN),
        _ => f64::NAN,
    };
    let values: Vec<NodeId> = system.closed.iter().map(|c| c.value).collect();
    for (form, value) in system.closed.iter().zip(eval::eval(g, &values, &env)) {
        if !value.is_finite() {
            return Err(ImplicitError::Solve(Error::NonFinite {
                what: "implicit unknowns",
            }));
        }
        if let Some((lo, hi)) = form.range
            && !(lo..=hi).contains(&value)
        {
            return Err(ImplicitError::OutOfRange {
                name: form.name.clone(),
                value,
            });
        }
        if let Some(slot) = u.get_mut(form.unknown) {
            *slot = value;
        }
    }
    Ok(u)
}

/// The full pose `[x, u]` at pose `x`: `x` followed by the implicit unknowns (just `x`
/// without them), what the build-time evaluators read (`Graph::full_pose_index`).
///
/// # Errors
/// As [`solve_f64`].
pub fn full_pose(
    system: &ImplicitSystem,
    g: &Graph,
    p: &[f64],
    x: &[f64],
) -> Result<Vec<f64>, ImplicitError> {
    if system.is_empty() {
        return Ok(x.to_vec());
    }
    let u = solve_f64(system, g, p, x)?;
    Ok([x, &u].concat())
}

/// Why the `f64` solve of the implicit unknowns failed.
#[derive(Clone, Debug, PartialEq)]
pub enum ImplicitError {
    /// The solution lies outside the unknown's declared range.
    OutOfRange {
        /// The unknown.
        name: String,
        /// Its value (SI).
        value: f64,
    },
    /// The runtime solve's error (not converged, singular, not finite).
    Solve(Error),
}

impl std::fmt::Display for ImplicitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ImplicitError::OutOfRange { name, value } => write!(
                f,
                "the constraints put `{name}` at {value:.6e} (SI), outside its declared range"
            ),
            ImplicitError::Solve(e) => write!(f, "the constraints' solve failed: {e}"),
        }
    }
}
