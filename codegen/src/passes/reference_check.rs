//! The `check ikm` reference cases, run at build time in `f64` at the nominal parameters with
//! the closed-form solves of [`crate::passes::closed_form`] (the same description the generated IKM is
//! written from) and the run-time root selection of a `branch where` chain: the IKM at each
//! pose must give the joints within the tolerance. A mismatch, or a pose out of reach, is an
//! error at the statement, showing the computed and expected values. The roots of the
//! `branch where` chains are decided before, by [`crate::passes::branch_choice`].

use crate::graph::expr::Graph;
use crate::passes::closed_form::SolveError;
use crate::passes::ikm::ChainSolution;
use crate::passes::implicit::{self, ImplicitError, ImplicitSystem};
use crate::passes::numeric::{ChainError, number, pose_text, shown, solve_chain};
use pkm_dsl::Diagnostic;
use pkm_dsl::ir::{ActuatorKind, IkmCheck, Model, PoseKind};

/// Run every `check ikm` of the model against the IKM of `solutions`.
///
/// # Errors
/// One diagnostic per failing check: a pose out of reach or joints off by more than the
/// tolerance.
pub fn check_references(
    g: &Graph,
    (model, system): (&Model, &ImplicitSystem),
    solutions: &[ChainSolution],
) -> Result<(), Vec<Diagnostic>> {
    let p = model.nominal_slots();
    let errors: Vec<Diagnostic> = model
        .checks
        .iter()
        .filter_map(|check| check_one((g, system), model, solutions, &p, check).err())
        .collect();
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}

fn check_one(
    (g, system): (&Graph, &ImplicitSystem),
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
    // The pose with its implicit unknowns, as the generated IKM solves them first.
    let x =
        implicit::full_pose(system, g, p, &x).map_err(|e| unreachable(implicit_text(model, &e)))?;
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

/// Why the implicit unknowns have no solution at a reference pose, in the unknown's unit.
fn implicit_text(model: &Model, e: &ImplicitError) -> String {
    let ImplicitError::OutOfRange { name, value } = e else {
        return format!("{e}: give a pose of the workspace");
    };
    let Some(v) = model.implicit.iter().find(|v| &v.name == name) else {
        return e.to_string();
    };
    let (unit, scale) = match v.kind {
        PoseKind::Angle => ("deg", 1f64.to_radians()),
        PoseKind::Length => ("mm", 1e-3),
    };
    let range = v.range.map_or_else(String::new, |(lo, hi)| {
        format!(
            " {} .. {}",
            shown(lo, unit, scale, 3),
            shown(hi, unit, scale, 3)
        )
    });
    format!(
        "its constraints put `{name}` at {}, outside its declared range{range}: give a pose of the workspace",
        shown(*value, unit, scale, 3)
    )
}
