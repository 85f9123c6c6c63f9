//! Stage: the root of each `branch where CONDITION;` chain, decided at build time in `f64` at
//! the nominal parameters.
//!
//! Both roots of the chain's closed form (`+` / `-`, or `max` / `min`) are computed, and the
//! condition is evaluated at each, at the model's reference poses (its `check ikm` poses, in
//! order) and at seeded probe poses drawn in the declared pose ranges:
//!
//! - at a reference pose, both roots or neither satisfying it is an error;
//! - when every reference and probe pose where exactly one root satisfies it selects the same
//!   root, that root is the chain's branch, and the generated IKM is exactly the one of the
//!   equivalent `branch +;` / `branch -;` (`max` / `min`);
//! - when two of them select different roots (the closed form's sign that matches the
//!   assembly changes across the workspace), the root is selected at run time: the IKM
//!   computes the first root, evaluates the condition there, falls back to the other root,
//!   and returns `Error::BranchCondition` when neither satisfies it;
//! - a condition no pose decides, or written on a closure with a single root, is an error.

use crate::graph::expr::Graph;
use crate::passes::closures::IrNodes;
use crate::passes::ikm::ChainSolution;
use crate::passes::implicit::{self, ImplicitSystem};
use crate::passes::numeric::{number, pose_text, root_name, shown, solve_root};
use pkm_dsl::Diagnostic;
use pkm_dsl::ir::{ActuatorKind, Branch, BranchCondition, Expr, Model};
use std::collections::HashSet;

/// Probe poses drawn per condition.
const PROBES: usize = 256;
/// Decisive probes after which the probing stops.
const DECISIVE_PROBES: usize = 16;

/// How a chain's root is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Choice {
    /// The same root wherever the condition decides.
    Fixed(Branch),
    /// Different roots at different poses: selected by the generated code.
    AtRunTime,
}

/// Decide the root of every `branch where` chain and write it into `solutions` (adding the
/// condition's nodes to the graph for a root selected at run time).
///
/// # Errors
/// One diagnostic per condition that selects both roots or neither at a reference pose, that
/// no pose decides, or that is written on a chain with a single root.
pub fn resolve_branches(
    g: &mut Graph,
    nodes: &mut IrNodes,
    (model, system): (&Model, &ImplicitSystem),
    solutions: &mut [ChainSolution],
) -> Result<(), Vec<Diagnostic>> {
    let p = model.nominal_slots();
    let mut errors = Vec::new();
    // Chains of one template share the condition: one report for all of them.
    let mut reported = HashSet::new();
    for (k, chain) in model.chains.iter().enumerate() {
        let Some(condition) = &chain.branch_condition else {
            continue;
        };
        let Some(solution) = solutions.get(k).copied() else {
            continue;
        };
        let choice = match roots(&solution) {
            Some(roots) => decide(g, (model, system), k, &solution, roots, &p),
            None => Err(single_root(model, k, condition)),
        };
        match choice {
            Ok(Choice::Fixed(root)) => solutions[k] = solution.with_branch(root, None),
            Ok(Choice::AtRunTime) => {
                let node = nodes.graph_of(g, &condition.value);
                let first = solution.branch().map_or(Branch::Plus, |(b, _)| b);
                solutions[k] = solution.with_branch(first, Some(node));
            }
            Err(d) => {
                if reported.insert(condition.span) {
                    errors.push(d);
                }
            }
        }
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}

/// The two roots a branch chooses between (none for a linear closure).
fn roots(solution: &ChainSolution) -> Option<[Branch; 2]> {
    match solution {
        ChainSolution::Revolute { .. } => Some([Branch::Plus, Branch::Minus]),
        ChainSolution::Quadratic { .. } => Some([Branch::Max, Branch::Min]),
        // A numeric chain with a `branch where` is refused before (`ikm::solve`).
        ChainSolution::Linear { .. } | ChainSolution::Numeric { .. } => None,
    }
}

fn single_root(model: &Model, k: usize, condition: &BranchCondition) -> Diagnostic {
    let chain = &model.chains[k];
    Diagnostic::new(
        format!(
            "the closure of chain {} is linear in `{}`: it has one root, so there is no branch to choose",
            chain.number, chain.joint_name
        ),
        condition.span,
    )
    .label("nothing to choose between")
    .hint("write `branch max;` (a linear closure ignores it) instead of `branch where ...`")
}

/// The condition's value at joint `q` of chain `k` (the IR, before any node of it exists),
/// at the full pose `x` (the `n` pose variables, then the implicit unknowns).
fn condition_at(
    c: &BranchCondition,
    (k, n): (usize, usize),
    p: &[f64],
    x: &[f64],
    q: f64,
) -> Option<f64> {
    c.value.eval_with(&|leaf| match *leaf {
        Expr::Pose(i) => x.get(i).copied(),
        Expr::Implicit(i) => x.get(n + i).copied(),
        Expr::Param(i) => p.get(i).copied(),
        Expr::Joint(j) if j == k => Some(q),
        _ => None,
    })
}

/// What the condition says at one pose.
enum Verdict {
    /// Exactly this root satisfies it.
    Selects(Branch),
    /// Both roots (or neither): each root, its joint and the condition's value there.
    Ambiguous([(Branch, f64, f64); 2]),
    /// A root could not be computed: the pose is out of this chain's reach.
    Unreachable,
}

fn verdict(
    (g, system): (&Graph, &ImplicitSystem),
    (condition, k, n): (&BranchCondition, usize, usize),
    solution: &ChainSolution,
    [first, second]: [Branch; 2],
    p: &[f64],
    x: &[f64],
) -> Verdict {
    let Ok(x) = implicit::full_pose(system, g, p, x) else {
        return Verdict::Unreachable;
    };
    let x = x.as_slice();
    let at = |root| {
        let q = solve_root(g, k, solution, Some(root), p, x).ok()?;
        let v = condition_at(condition, (k, n), p, x, q).filter(|v| v.is_finite())?;
        Some((root, q, v))
    };
    let (Some(a), Some(b)) = (at(first), at(second)) else {
        return Verdict::Unreachable;
    };
    match (a.2 > 0.0, b.2 > 0.0) {
        (true, false) => Verdict::Selects(first),
        (false, true) => Verdict::Selects(second),
        _ => Verdict::Ambiguous([a, b]),
    }
}

/// `0.01 at the `+` root (q1 = 12.3 deg) and ...`, for both roots.
fn ambiguity_text(model: &Model, k: usize, roots: &[(Branch, f64, f64); 2]) -> String {
    let chain = &model.chains[k];
    let parts: Vec<String> = roots
        .iter()
        .map(|(root, q, v)| {
            let joint = match chain.actuator {
                ActuatorKind::Revolute => shown(*q, "deg", 1f64.to_radians(), 3),
                ActuatorKind::Prismatic => shown(*q, "mm", 1e-3, 3),
            };
            format!(
                "{} at the `{}` root ({} = {joint})",
                number(*v),
                root_name(*root),
                chain.joint_name
            )
        })
        .collect();
    format!(
        "the condition (left - right side, SI) is {}",
        parts.join(" and ")
    )
}

/// How chain `k`'s condition chooses: at the reference poses, then at probe poses.
fn decide(
    g: &Graph,
    (model, system): (&Model, &ImplicitSystem),
    k: usize,
    solution: &ChainSolution,
    roots: [Branch; 2],
    p: &[f64],
) -> Result<Choice, Diagnostic> {
    let n = model.pose.len();
    let chain = &model.chains[k];
    let Some(condition) = &chain.branch_condition else {
        return Ok(Choice::Fixed(chain.branch));
    };
    let mut selected: Option<Branch> = None;
    let mut disagree = false;
    let mut note = |root: Branch| match selected {
        Some(first) => disagree |= first != root,
        None => selected = Some(root),
    };
    for check in &model.checks {
        let x: Vec<f64> = check.pose.iter().map(|q| q.value).collect();
        match verdict((g, system), (condition, k, n), solution, roots, p, &x) {
            Verdict::Unreachable => {}
            Verdict::Selects(root) => note(root),
            Verdict::Ambiguous(values) => {
                let which = if values[0].2 > 0.0 {
                    "both roots satisfy"
                } else {
                    "neither root satisfies"
                };
                let at = pose_text(model, &x, Some(check));
                return Err(Diagnostic::new(
                    format!(
                        "{which} the branch condition of chain {} at the reference pose {at}",
                        chain.number
                    ),
                    condition.span,
                )
                .label("does not choose one root")
                .hint(format!(
                    "{}; the condition must hold at exactly one root",
                    ambiguity_text(model, k, &values)
                )));
            }
        }
    }
    // Seeded, so builds are reproducible.
    let mut rng = pkm_rng::Rng::new(0x6272_616e_6368 ^ k as u64);
    let mut decisive = 0;
    for _ in 0..PROBES {
        let x = model.sample_pose(&mut |lo, hi| rng.uniform(lo, hi));
        if let Verdict::Selects(root) =
            verdict((g, system), (condition, k, n), solution, roots, p, &x)
        {
            note(root);
            decisive += 1;
            if decisive == DECISIVE_PROBES {
                break;
            }
        }
    }
    match (selected, disagree) {
        (Some(_), true) => Ok(Choice::AtRunTime),
        (Some(root), false) => Ok(Choice::Fixed(root)),
        (None, _) => Err(Diagnostic::new(
            format!(
                "the branch condition of chain {} could not be decided",
                chain.number
            ),
            condition.span,
        )
        .label("holds at neither or both roots everywhere probed")
        .hint(format!(
            "it holds at exactly one root at none of {PROBES} probe poses: add a `check ikm` reference pose of the workspace"
        ))),
    }
}
