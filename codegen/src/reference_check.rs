//! The `check ikm` reference cases, run at build time in `f64` at the nominal parameters with
//! the closed-form solves of [`crate::closed_form`] (the same description the generated IKM is
//! written from) and the run-time root selection of a `branch where` chain: the IKM at each
//! pose must give the joints within the tolerance. A mismatch, or a pose out of reach, is an
//! error at the statement, showing the computed and expected values. The roots of the
//! `branch where` chains are decided before, by [`crate::branch_choice`].

use crate::closed_form::{self, F64, SolveError};
use crate::eval;
use crate::expr::{Graph, NodeId, Var};
use crate::ikm::ChainSolution;
use pkm_dsl::Diagnostic;
use pkm_dsl::ir::{ActuatorKind, Branch, IkmCheck, Model, PoseKind};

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

/// The nominal value of every parameter slot.
pub(crate) fn nominal(model: &Model) -> Vec<f64> {
    let mut p = vec![0.0; model.param_slots];
    for param in &model.params {
        for (i, v) in param.nominal.iter().enumerate() {
            if let Some(slot) = p.get_mut(param.first_slot + i) {
                *slot = *v;
            }
        }
    }
    p
}

/// `Var -> value` for pose `x` and parameters `p`, joint `k` at `q` (NaN elsewhere).
fn env<'a>(p: &'a [f64], x: &'a [f64], joint: Option<(usize, f64)>) -> impl Fn(Var) -> f64 + 'a {
    move |v| match v {
        Var::Pose(i) => x.get(usize::from(i)).copied().unwrap_or(f64::NAN),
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
    let coefficients = eval::eval(g, &solution.coefficients(), &env(p, x, None));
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

/// Whether the condition node `condition` of chain `k` is positive at joint `q`.
fn holds(g: &Graph, condition: NodeId, k: usize, p: &[f64], x: &[f64], q: f64) -> bool {
    let value = eval::eval(g, &[condition], &env(p, x, Some((k, q))));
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
pub(crate) fn root_name(root: Branch) -> &'static str {
    match root {
        Branch::Plus => "+",
        Branch::Minus => "-",
        Branch::Max => "max",
        Branch::Min => "min",
    }
}

/// A value in the unit of an entry: `-20.5470 deg`.
pub(crate) fn shown(value: f64, unit: &str, scale: f64, decimals: usize) -> String {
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
pub(crate) fn number(v: f64) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        format!("{v:.6}")
    } else {
        format!("{v:.3e}")
    }
}

/// A pose in the units its check was written in (SI for a probe pose).
pub(crate) fn pose_text(model: &Model, x: &[f64], check: Option<&IkmCheck>) -> String {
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

/// Run every `check ikm` of the model against the IKM of `solutions`.
///
/// # Errors
/// One diagnostic per failing check: a pose out of reach or joints off by more than the
/// tolerance.
pub fn check_references(
    g: &Graph,
    model: &Model,
    solutions: &[ChainSolution],
) -> Result<(), Vec<Diagnostic>> {
    let p = nominal(model);
    let errors: Vec<Diagnostic> = model
        .checks
        .iter()
        .filter_map(|check| check_one(g, model, solutions, &p, check).err())
        .collect();
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}

fn check_one(
    g: &Graph,
    model: &Model,
    solutions: &[ChainSolution],
    p: &[f64],
    check: &IkmCheck,
) -> Result<(), Diagnostic> {
    let x: Vec<f64> = check.pose.iter().map(|q| q.value).collect();
    let at = pose_text(model, &x, Some(check));
    let unreachable = |why: String| {
        Diagnostic::new(
            format!("the reference pose {at} is unreachable"),
            check.pose_span,
        )
        .label("out of the robot's reach")
        .hint(why)
    };
    for (v, value) in model.pose.iter().zip(&x) {
        if let Some((lo, hi)) = v.range
            && !(*value >= lo && *value <= hi)
        {
            return Err(unreachable(format!(
                "`{}` is outside its declared range",
                v.name
            )));
        }
    }
    let mut q = Vec::with_capacity(solutions.len());
    for (k, (solution, chain)) in solutions.iter().zip(&model.chains).enumerate() {
        let qk = solve_chain(g, k, solution, p, &x).map_err(|e| {
            unreachable(match e {
                ChainError::BranchCondition { .. } => format!(
                    "no root of chain {} satisfies its branch condition there: give a pose of the model's assembly mode",
                    chain.number
                ),
                ChainError::Solve(SolveError::Unreachable { discriminant, .. }) => format!(
                    "chain {} cannot reach it (discriminant {}): give a pose of the workspace",
                    chain.number,
                    number(discriminant)
                ),
                _ => format!("the solve of chain {} is not finite there", chain.number),
            })
        })?;
        if let Some((lo, hi)) = chain.limits
            && !(qk >= lo && qk <= hi)
        {
            return Err(unreachable(format!(
                "chain {} needs `{}` outside its joint range",
                chain.number, chain.joint_name
            )));
        }
        q.push(qk);
    }
    compare(model, check, &q)
}

/// The computed joints against the expected ones (revolute differences taken modulo a turn).
fn compare(model: &Model, check: &IkmCheck, q: &[f64]) -> Result<(), Diagnostic> {
    let tol = &check.tolerance;
    let decimals = (-(tol.value / tol.scale).log10()).ceil().clamp(0.0, 12.0) as usize + 2;
    let mut worst: Option<(usize, f64)> = None;
    for (k, (chain, (got, want))) in model
        .chains
        .iter()
        .zip(q.iter().zip(&check.joints))
        .enumerate()
    {
        let mut off = got - want.value;
        if chain.actuator == ActuatorKind::Revolute {
            off = (off + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
        }
        if (off.is_nan() || off.abs() > tol.value) && worst.is_none_or(|(_, w)| off.abs() > w) {
            worst = Some((k, off.abs()));
        }
    }
    let Some((k, off)) = worst else {
        return Ok(());
    };
    let list = |values: Vec<f64>| {
        let entries: Vec<String> = values
            .iter()
            .zip(&check.joints)
            .map(|(v, e)| shown(*v, &e.unit, e.scale, decimals))
            .collect();
        format!("[{}]", entries.join(", "))
    };
    let expected = list(check.joints.iter().map(|e| e.value).collect());
    Err(Diagnostic::new(
        format!(
            "the IKM does not match the reference case: chain {} is off by {} (tolerance {})",
            model.chains[k].number,
            shown(off, &check.joints[k].unit, check.joints[k].scale, decimals),
            shown(tol.value, &tol.unit, tol.scale, decimals),
        ),
        check.span,
    )
    .label("check failed")
    .hint(format!(
        "computed {}, expected {expected}",
        list(q.to_vec())
    )))
}
