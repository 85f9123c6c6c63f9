//! Build-time evaluation of what a model states about itself, in `f64` at the nominal
//! parameters, with the closed-form solves of [`crate::closed_form`] (the same description the
//! generated IKM is written from):
//!
//! - `branch where CONDITION;` ([`resolve_branches`]): both roots of the chain's closure are
//!   computed at the model's reference poses (its `check ikm` poses, in order) and the
//!   condition is evaluated at each. The root at which it holds is the chain's branch, and the
//!   generated IKM is exactly the one of the equivalent `branch +;` / `branch -;` (or `max` /
//!   `min`). At a reference pose, both roots or neither satisfying it is an error. Without a
//!   reachable reference pose, the choice is made at seeded probe poses of the workspace, and
//!   probes that disagree are an error (the condition does not name one branch of the closed
//!   form there).
//! - `check ikm at POSE = JOINTS within TOL;` ([`check_references`]): the IKM at the pose must
//!   give the joints within the tolerance; a mismatch or an unreachable pose is an error at
//!   the statement, showing the computed and expected values.

use crate::closed_form::{self, F64, SolveError};
use crate::eval;
use crate::expr::{Graph, Var};
use crate::ikm::ChainSolution;
use pkm_dsl::Diagnostic;
use pkm_dsl::ir::{ActuatorKind, Branch, BranchCondition, Expr, IkmCheck, Model, PoseKind};
use std::collections::HashSet;

/// Probe poses drawn when the model has no reachable reference pose.
const PROBES: usize = 256;
/// Decisive probes after which the choice is taken as made.
const DECISIVE_PROBES: usize = 16;

/// The nominal value of every parameter slot.
fn nominal(model: &Model) -> Vec<f64> {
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

/// The solution with its root replaced.
fn with_branch(solution: ChainSolution, root: Branch) -> ChainSolution {
    match solution {
        ChainSolution::Revolute { a, b, c, .. } => ChainSolution::Revolute {
            a,
            b,
            c,
            branch: root,
        },
        ChainSolution::Quadratic { k2, k1, k0, .. } => ChainSolution::Quadratic {
            k2,
            k1,
            k0,
            branch: root,
        },
        linear @ ChainSolution::Linear { .. } => linear,
    }
}

/// The two roots a branch chooses between (none for a linear closure).
fn roots(solution: &ChainSolution) -> Option<[Branch; 2]> {
    match solution {
        ChainSolution::Revolute { .. } => Some([Branch::Plus, Branch::Minus]),
        ChainSolution::Quadratic { .. } => Some([Branch::Max, Branch::Min]),
        ChainSolution::Linear { .. } => None,
    }
}

/// How a root is written in a model file.
fn root_name(root: Branch) -> &'static str {
    match root {
        Branch::Plus => "+",
        Branch::Minus => "-",
        Branch::Max => "max",
        Branch::Min => "min",
    }
}

/// Chain `k`'s joint at pose `x` with parameters `p`, as the generated IKM computes it.
fn solve_chain(
    g: &Graph,
    k: usize,
    solution: &ChainSolution,
    p: &[f64],
    x: &[f64],
) -> Result<f64, SolveError> {
    let env = |v: Var| {
        let (values, i) = match v {
            Var::Pose(i) => (x, i),
            Var::Param(i) => (p, i),
            Var::Joint(_) => return f64::NAN,
        };
        values.get(usize::from(i)).copied().unwrap_or(f64::NAN)
    };
    let coefficients = eval::eval(g, &solution.coefficients(), &env);
    let mut next = coefficients.into_iter();
    let solved = closed_form::solve(
        &mut F64,
        k + 1,
        solution,
        || next.next().unwrap_or(f64::NAN),
        "q",
    )?;
    Ok(solved.q)
}

/// The condition's value at joint `q` of chain `k`.
fn condition_at(c: &BranchCondition, k: usize, p: &[f64], x: &[f64], q: f64) -> Option<f64> {
    c.value.eval_with(&|leaf| match *leaf {
        Expr::Pose(i) => x.get(i).copied(),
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
    g: &Graph,
    model: &Model,
    k: usize,
    solution: &ChainSolution,
    [first, second]: [Branch; 2],
    p: &[f64],
    x: &[f64],
) -> Verdict {
    let Some(c) = &model.chains[k].branch_condition else {
        return Verdict::Unreachable;
    };
    let at = |root| {
        let q = solve_chain(g, k, &with_branch(*solution, root), p, x).ok()?;
        let v = condition_at(c, k, p, x, q).filter(|v| v.is_finite())?;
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

/// A value in the unit of an entry: `-20.5470 deg`.
fn shown(value: f64, unit: &str, scale: f64, decimals: usize) -> String {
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
fn number(v: f64) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        format!("{v:.6}")
    } else {
        format!("{v:.3e}")
    }
}

/// A pose in the units its check was written in (SI for a probe pose).
fn pose_text(model: &Model, x: &[f64], check: Option<&IkmCheck>) -> String {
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

/// `the `+` root (q1 = 12.3 deg) gives 0.01`, for both roots.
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

/// A pose drawn in the declared pose ranges (else +-0.5 m, +-1 rad).
fn probe_pose(model: &Model, rng: &mut pkm_rng::Rng) -> Vec<f64> {
    model
        .pose
        .iter()
        .map(|v| match (v.range, v.kind) {
            (Some((lo, hi)), _) => rng.uniform(lo, hi),
            (None, PoseKind::Length) => rng.uniform(-0.5, 0.5),
            (None, PoseKind::Angle) => rng.uniform(-1.0, 1.0),
        })
        .collect()
}

/// Decide the root of every `branch where` chain and write it into `solutions`.
///
/// # Errors
/// One diagnostic per condition that selects both roots or neither at a reference pose, that
/// selects different roots at different poses, that cannot be decided, or that is written on
/// a chain with a single root.
pub fn resolve_branches(
    g: &Graph,
    model: &Model,
    solutions: &mut [ChainSolution],
) -> Result<(), Vec<Diagnostic>> {
    let p = nominal(model);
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
            Some(roots) => decide(g, model, k, &solution, roots, &p),
            None => Err(single_root(model, k, condition)),
        };
        match choice {
            Ok(root) => solutions[k] = with_branch(solution, root),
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

/// The root chain `k`'s condition selects: at the reference poses, else at probe poses.
fn decide(
    g: &Graph,
    model: &Model,
    k: usize,
    solution: &ChainSolution,
    roots: [Branch; 2],
    p: &[f64],
) -> Result<Branch, Diagnostic> {
    let chain = &model.chains[k];
    let Some(condition) = &chain.branch_condition else {
        return Ok(chain.branch);
    };
    let error = |message: String, hint: String| {
        Diagnostic::new(message, condition.span)
            .label("does not choose one root")
            .hint(hint)
    };
    let mut chosen: Option<(Branch, String)> = None;
    for check in &model.checks {
        let x: Vec<f64> = check.pose.iter().map(|q| q.value).collect();
        let at = pose_text(model, &x, Some(check));
        match verdict(g, model, k, solution, roots, p, &x) {
            Verdict::Unreachable => {}
            Verdict::Ambiguous(values) => {
                let which = if values[0].2 > 0.0 {
                    "both roots satisfy"
                } else {
                    "neither root satisfies"
                };
                return Err(error(
                    format!(
                        "{which} the branch condition of chain {} at the reference pose {at}",
                        chain.number
                    ),
                    format!(
                        "{}; the condition must hold at exactly one root",
                        ambiguity_text(model, k, &values)
                    ),
                ));
            }
            Verdict::Selects(root) => match &chosen {
                Some((first, first_at)) if *first != root => {
                    return Err(error(
                        format!(
                            "the branch condition of chain {} selects different roots at two reference poses",
                            chain.number
                        ),
                        format!(
                            "the `{}` root at {first_at}, the `{}` root at {at}",
                            root_name(*first),
                            root_name(root)
                        ),
                    ));
                }
                Some(_) => {}
                None => chosen = Some((root, at)),
            },
        }
    }
    if let Some((root, _)) = chosen {
        return Ok(root);
    }
    // No reachable reference pose: probe the workspace (seeded, so builds are reproducible).
    let mut rng = pkm_rng::Rng::new(0x6272_616e_6368 ^ k as u64);
    let mut decisive = 0;
    for _ in 0..PROBES {
        let x = probe_pose(model, &mut rng);
        let Verdict::Selects(root) = verdict(g, model, k, solution, roots, p, &x) else {
            continue;
        };
        let at = pose_text(model, &x, None);
        match &chosen {
            Some((first, first_at)) if *first != root => {
                return Err(error(
                    format!(
                        "the branch condition of chain {} selects different roots in the workspace",
                        chain.number
                    ),
                    format!(
                        "the `{}` root at {first_at}, the `{}` root at {at}: add a `check ikm` reference pose where it holds, or write `branch {}` / `branch {}`",
                        root_name(*first),
                        root_name(root),
                        root_name(roots[0]),
                        root_name(roots[1])
                    ),
                ));
            }
            Some(_) => {}
            None => chosen = Some((root, at)),
        }
        decisive += 1;
        if decisive == DECISIVE_PROBES {
            break;
        }
    }
    chosen.map(|(root, _)| root).ok_or_else(|| {
        error(
            format!("the branch condition of chain {} could not be decided", chain.number),
            format!("it holds at exactly one root at none of {PROBES} probe poses: add a `check ikm` reference pose"),
        )
    })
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
                SolveError::Unreachable { discriminant, .. } => format!(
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
        if !(off.abs() <= tol.value) && worst.is_none_or(|(_, w)| off.abs() > w) {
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
