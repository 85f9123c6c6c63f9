//! The chains solved in `f64` at given parameters and poses, as the generated IKM computes
//! them (the closed forms of [`crate::passes::closed_form`] and the run-time root selection of
//! a `branch where` chain), and how their numbers are shown in diagnostics. The branch choice
//! and the reference checks both use them; `pkmc eval` solves with `solve_chain`.

use crate::graph::eval;
use crate::graph::expr::{Graph, NodeId, Var};
use crate::passes::closed_form::{self, F64, SolveError};
use crate::passes::ikm::{ChainSolution, NumericSolve};
use pkm_dsl::ir::{Branch, IkmCheck, Model, PoseKind};
use pkm_runtime::__private::solve_in_range;
use pkm_runtime::Error;

/// Why one chain's `f64` solve failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ChainError {
    /// The closed form has no (finite) root.
    Solve(SolveError),
    /// Neither root satisfies the chain's run-time `branch where` condition.
    BranchCondition {
        /// 1-based chain number.
        chain: usize,
    },
}

/// `Var -> value` for the full pose `x` (the pose, then the implicit unknowns:
/// [`crate::passes::implicit::full_pose`]) and parameters `p`, joint `k` at `q` (NaN
/// elsewhere).
fn env<'a>(
    g: &'a Graph,
    p: &'a [f64],
    x: &'a [f64],
    joint: Option<(usize, f64)>,
) -> impl Fn(Var) -> f64 + 'a {
    move |v| match v {
        Var::Pose(_) | Var::Implicit(_) => g
            .full_pose_index(v)
            .and_then(|i| x.get(i))
            .copied()
            .unwrap_or(f64::NAN),
        Var::Param(i) => p.get(usize::from(i)).copied().unwrap_or(f64::NAN),
        Var::Joint(i) => match joint {
            Some((k, q)) if usize::from(i) == k => q,
            _ => f64::NAN,
        },
        // The IKM reads no velocity.
        Var::Rate(_) => f64::NAN,
    }
}

/// Chain `k`'s root `root` at pose `x` with parameters `p`, as the generated IKM computes it.
pub fn solve_root(
    g: &Graph,
    k: usize,
    solution: &ChainSolution,
    root: Option<Branch>,
    p: &[f64],
    x: &[f64],
) -> Result<f64, SolveError> {
    let solution = match root {
        Some(root) => solution.with_branch(root, None),
        None => *solution,
    };
    if let Some(solve) = solution.numeric() {
        return numeric_root(g, k, &solve, p, x);
    }
    let coefficients = eval::eval(g, &solution.coefficients(), &env(g, p, x, None));
    let mut next = coefficients.into_iter();
    let solved = closed_form::solve(
        &mut F64,
        k + 1,
        &solution,
        || next.next().unwrap_or(f64::NAN),
        "q",
    )?;
    Ok(solved.q)
}

/// Chain `k`'s numeric root, by the generated IKM's own solve (`pkm::__private`) on the
/// residual and slope evaluated from the graph.
fn numeric_root(
    g: &Graph,
    k: usize,
    solve: &NumericSolve,
    p: &[f64],
    x: &[f64],
) -> Result<f64, SolveError> {
    let chain = k + 1;
    let f = |q: f64| {
        let v = eval::eval(g, &solve.outputs, &env(g, p, x, Some((k, q))));
        (
            v.first().copied().unwrap_or(f64::NAN),
            v.get(1).copied().unwrap_or(f64::NAN),
        )
    };
    solve_in_range(chain, solve.range, solve.side, f).map_err(|e| match e {
        Error::Unreachable { discriminant, .. } => SolveError::Unreachable {
            chain,
            discriminant,
        },
        Error::NotConverged {
            iterations,
            residual,
        } => SolveError::NotConverged {
            chain,
            iterations,
            residual,
        },
        _ => SolveError::NonFiniteDiscriminant,
    })
}

/// Whether the condition node `condition` of chain `k` is positive at joint `q`.
fn holds(g: &Graph, condition: NodeId, k: usize, p: &[f64], x: &[f64], q: f64) -> bool {
    let value = eval::eval(g, &[condition], &env(g, p, x, Some((k, q))));
    value.first().is_some_and(|v| *v > 0.0)
}

/// Chain `k`'s joint at pose `x`, as the generated IKM computes it: its branch's root, or for
/// a run-time `branch where`, the first root at which the condition holds.
///
/// # Errors
/// The solve's error, or `BranchCondition` when neither root satisfies the condition.
pub fn solve_chain(
    g: &Graph,
    k: usize,
    solution: &ChainSolution,
    p: &[f64],
    x: &[f64],
) -> Result<f64, ChainError> {
    let q = solve_root(g, k, solution, None, p, x).map_err(ChainError::Solve)?;
    let Some((first, Some(condition))) = solution.branch() else {
        return Ok(q);
    };
    if holds(g, condition, k, p, x, q) {
        return Ok(q);
    }
    let other = ChainSolution::other_root(first);
    let q = solve_root(g, k, solution, Some(other), p, x).map_err(ChainError::Solve)?;
    if holds(g, condition, k, p, x, q) {
        Ok(q)
    } else {
        Err(ChainError::BranchCondition { chain: k + 1 })
    }
}

/// How a root is written in a model file.
pub fn root_name(root: Branch) -> &'static str {
    match root {
        Branch::Plus => "+",
        Branch::Minus => "-",
        Branch::Max => "max",
        Branch::Min => "min",
    }
}

/// A value in the unit of an entry: `-20.5470 deg`.
pub fn shown(value: f64, unit: &str, scale: f64, decimals: usize) -> String {
    format!("{:.decimals$} {unit}", value / scale)
}

/// A value with at most `decimals` decimals, trailing zeros dropped: `-900 mm`, `0.2 rad`.
fn shown_short(value: f64, unit: &str, scale: f64, decimals: usize) -> String {
    let text = format!("{:.decimals$}", value / scale);
    let text = if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.')
    } else {
        &text
    };
    let text = if text == "-0" { "0" } else { text };
    format!("{text} {unit}")
}

/// A number of any size: six decimals in the usual range, else an exponent.
pub fn number(v: f64) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        format!("{v:.6}")
    } else {
        format!("{v:.3e}")
    }
}

/// A pose in the units its check was written in (SI for a probe pose).
pub fn pose_text(model: &Model, x: &[f64], check: Option<&IkmCheck>) -> String {
    let entries: Vec<String> = x
        .iter()
        .enumerate()
        .map(|(i, v)| match check.and_then(|c| c.pose.get(i)) {
            Some(q) => shown_short(*v, &q.unit, q.scale, 6),
            None => match model.pose.get(i).map(|p| p.kind) {
                Some(PoseKind::Angle) => shown_short(*v, "deg", 1f64.to_radians(), 3),
                _ => shown_short(*v, "mm", 1e-3, 1),
            },
        })
        .collect();
    format!("[{}]", entries.join(", "))
}
