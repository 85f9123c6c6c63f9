//! Stage 4: whole-model rules, one function each, run by [`crate::compile`] on a model that
//! lowered cleanly. They read the IR alone. Each says why it exists.

use crate::diagnostic::{Diagnostic, Span};
use crate::ir::{ActuatorKind, Chain, Expr, Model, Quantity};
use crate::units::Dim;

/// Run every rule; push one diagnostic per violation.
pub fn validate(model: &Model, errors: &mut Vec<Diagnostic>) {
    for rule in [
        check_chain_count,
        check_chain_numbering,
        check_closure_uses_actuator,
        check_closure_touches_platform,
        check_positive_lengths,
        check_finite_nominals,
        check_branch_conditions,
        check_reference_cases,
        check_implicit_blocks,
    ] {
        rule(model, errors);
    }
}

/// A fully parallel robot has one actuated chain per degree of freedom; otherwise the IKM is
/// under- or over-determined and J_x is not square.
fn check_chain_count(model: &Model, errors: &mut Vec<Diagnostic>) {
    if model.pose.is_empty() {
        return;
    }
    let pose = model.pose_span;
    if model.chains.len() != model.pose.len() {
        errors.push(
            Diagnostic::new(
                format!(
                    "the pose has {} degree{} of freedom but the model has {} chain{}",
                    model.pose.len(),
                    if model.pose.len() == 1 { "" } else { "s" },
                    model.chains.len(),
                    if model.chains.len() == 1 { "" } else { "s" },
                ),
                Span::new(pose.start, pose.start + 4),
            )
            .label("pose declared here")
            .hint(if model.chains.len() > model.pose.len() {
                "actuation redundancy (more actuated chains than degrees of freedom) is not \
                 supported: declare one actuated chain per pose variable; what an extra chain \
                 would measure can be declared as a redundant sensor (`sensor NAME { measures \
                 ...; }`, or a `sensor` inside a chain)"
            } else {
                "declare one actuated chain per pose variable"
            }),
        );
    }
}

/// Chains are numbered 1..n so that joint and error vectors have a fixed order.
fn check_chain_numbering(model: &Model, errors: &mut Vec<Diagnostic>) {
    for (k, c) in model.chains.iter().enumerate() {
        if c.number != k + 1 {
            errors.push(
                Diagnostic::new(
                    format!(
                        "chain {} is declared where chain {} was expected",
                        c.number,
                        k + 1
                    ),
                    c.actuator_span,
                )
                .label("out of order")
                .hint("number chains 1, 2, 3, ... in declaration order, each once"),
            );
            return;
        }
    }
}

/// If the closure does not depend on the actuator, no motor position can satisfy it: the IKM
/// has nothing to solve for.
fn check_closure_uses_actuator(model: &Model, errors: &mut Vec<Diagnostic>) {
    for (k, c) in model.chains.iter().enumerate() {
        if !closure_mentions(model, k, |e| e.uses_joint(k)) {
            let what = match c.actuator {
                ActuatorKind::Revolute => {
                    "the arm end should move with the motor, e.g. `P + l * (cos(q) * a - sin(q) * ez)`"
                }
                ActuatorKind::Prismatic => {
                    "the carriage or the leg length should depend on the joint, e.g. `base + q * ez`"
                }
            };
            errors.push(
                Diagnostic::new(
                    format!(
                        "the closure of chain {} does not depend on its actuator `{}`",
                        c.number, c.joint_name
                    ),
                    c.closure_span,
                )
                .label("constant in the joint variable")
                .hint(what),
            );
        }
    }
}

/// A forearm that never reaches the platform leaves the pose free: J_x would have a zero row.
fn check_closure_touches_platform(model: &Model, errors: &mut Vec<Diagnostic>) {
    for (k, c) in model.chains.iter().enumerate() {
        if !closure_mentions(model, k, Expr::moves_with_pose) {
            errors.push(
                Diagnostic::new(format!("the closure of chain {} is not connected to the platform", c.number), c.closure_span)
                    .label("depends on no pose variable")
                    .hint(if c.closure_residual.is_some() {
                        "a closure equation must involve the platform: a point of it (`side1 * [d, 0 mm, 0 mm]`) or a pose coordinate"
                    } else {
                        "one end of the distance must be a platform point, e.g. `side1 * [d, 0 mm, 0 mm]`"
                    }),
            );
        }
    }
}

/// A forearm of zero or negative nominal length is not a physical link.
fn check_positive_lengths(model: &Model, errors: &mut Vec<Diagnostic>) {
    let distances = model.chains.iter().filter(|c| c.closure_residual.is_none());
    let nominal_lengths = distances.filter_map(|c| {
        let length = model.nominal_value(&c.closure_length)?;
        Some((length, c.closure_length_span))
    });
    for (v, span) in nominal_lengths {
        if v.is_nan() || v <= 0.0 {
            errors.push(
                Diagnostic::new(
                    format!("closure length is {v} m at its nominal value"),
                    span,
                )
                .label("not a positive length")
                .hint("forearm lengths must be positive"),
            );
        }
    }
}

/// Generated code embeds nominal values as literals, which must be finite.
fn check_finite_nominals(model: &Model, errors: &mut Vec<Diagnostic>) {
    for p in &model.params {
        if p.nominal.iter().any(|v| !v.is_finite()) {
            errors.push(
                Diagnostic::new(
                    format!("nominal value of `{}` is not finite", p.name),
                    p.span,
                )
                .label("infinite or NaN")
                .hint("give a finite number"),
            );
        }
    }
}

/// Whether some term of chain `k`'s closure satisfies `mentions`. Chains after the first of
/// their template count as mentioning, so a template mistake is reported once.
fn closure_mentions(model: &Model, k: usize, mentions: impl Fn(&Expr) -> bool) -> bool {
    if first_of_template(model, k) != k {
        return true;
    }
    let c: &Chain = &model.chains[k];
    c.closure_a
        .iter()
        .chain(c.closure_b.iter())
        .chain(std::iter::once(&c.closure_length))
        .chain(c.closure_residual.iter())
        .any(|e| mentions(e))
}

/// Index of the first chain expanded from the same template as chain `k` (same closure
/// statement), so a template mistake is reported once, not once per chain.
fn first_of_template(model: &Model, k: usize) -> usize {
    let span = model.chains[k].closure_span;
    model
        .chains
        .iter()
        .position(|c| c.closure_span == span)
        .unwrap_or(k)
}

/// A condition that does not move with the joint has one sign at both roots: it selects
/// neither or both, so it cannot choose the assembly.
fn check_branch_conditions(model: &Model, errors: &mut Vec<Diagnostic>) {
    for (k, c) in model.chains.iter().enumerate() {
        let Some(condition) = &c.branch_condition else {
            continue;
        };
        if first_of_template(model, k) != k || condition.value.uses_joint(k) {
            continue;
        }
        let what = match &*condition.value {
            Expr::Num(v) if *v == 0.0 => "is identically zero".to_string(),
            Expr::Num(_) => "is constant".to_string(),
            _ => format!("does not depend on the actuator `{}`", c.joint_name),
        };
        errors.push(
            Diagnostic::new(
                format!("the branch condition of chain {} {what}", c.number),
                condition.span,
            )
            .label("the same sign at both roots")
            .hint("state where the moving link lies, e.g. `branch where dot(cross(B - P, A - P), u) > 0;` with B on the arm"),
        );
    }
}

/// A reference case gives one value per pose variable and per chain, in their units, so that
/// the compiler can evaluate it (`pkm_codegen`'s reference-check stage).
fn check_reference_cases(model: &Model, errors: &mut Vec<Diagnostic>) {
    let pose_dims: Vec<Dim> = model.pose.iter().map(|v| v.kind.dim()).collect();
    let joint_dims: Vec<Dim> = model.chains.iter().map(|c| c.actuator.dim()).collect();
    for check in &model.checks {
        let before = errors.len();
        arity(
            "pose",
            &check.pose,
            check.pose_span,
            pose_dims.len(),
            errors,
        );
        arity(
            "joint",
            &check.joints,
            check.joints_span,
            joint_dims.len(),
            errors,
        );
        if errors.len() > before {
            continue;
        }
        let names = model.pose.iter().map(|v| v.name.clone());
        units_of(&check.pose, &pose_dims, names, "pose variable", errors);
        let names = model.chains.iter().map(|c| c.joint_name.clone());
        units_of(&check.joints, &joint_dims, names, "joint", errors);
        let tol = &check.tolerance;
        if let Some(dim) = joint_dims.iter().find(|d| **d != tol.dim) {
            errors.push(
                Diagnostic::new(format!("the tolerance is {}, the joints are {dim}", tol.dim), tol.span)
                    .label(format!("expected {dim}"))
                    .hint("give the tolerance in the joints' unit, e.g. `within 0.001 deg` (revolute) or `within 0.001 mm` (prismatic); one check compares joints of one kind"),
            );
        }
    }
}

/// One value per variable.
fn arity(
    what: &str,
    values: &[Quantity],
    span: Span,
    expected: usize,
    errors: &mut Vec<Diagnostic>,
) {
    if values.len() != expected {
        errors.push(
            Diagnostic::new(
                format!(
                    "the check gives {} {what} values, the model has {expected}",
                    values.len()
                ),
                span,
            )
            .label(format!("expected {expected} values"))
            .hint(format!(
                "give one value per {what} variable, in declaration order"
            )),
        );
    }
}

/// Each value in its variable's dimension.
fn units_of(
    values: &[Quantity],
    dims: &[Dim],
    names: impl Iterator<Item = String>,
    what: &str,
    errors: &mut Vec<Diagnostic>,
) {
    for ((v, dim), name) in values.iter().zip(dims).zip(names) {
        if v.dim != *dim {
            let example = if *dim == Dim::ANGLE { "deg" } else { "mm" };
            errors.push(
                Diagnostic::new(
                    format!("the {what} `{name}` is {dim}, the check gives {}", v.dim),
                    v.span,
                )
                .label(format!("expected {dim}"))
                .hint(format!("write it with a unit of {dim}, e.g. `{example}`")),
            );
        }
    }
}

/// Each block of implicit unknowns has as many equations as unknowns (else it is under- or
/// over-determined and its Jacobian is not square), and at most
/// [`MAX_BLOCK`](crate::implicit_blocks::MAX_BLOCK) of them.
fn check_implicit_blocks(model: &Model, errors: &mut Vec<Diagnostic>) {
    use crate::implicit_blocks::{MAX_BLOCK, implicit_blocks};
    let name = |u: &usize| {
        model
            .implicit
            .get(*u)
            .map_or_else(String::new, |v| format!("`{}`", v.name))
    };
    for block in implicit_blocks(model) {
        let names: Vec<String> = block.unknowns.iter().map(name).collect();
        let names = names.join(", ");
        let Some(&first) = block.equations.first() else {
            if let Some(v) = block.unknowns.first().and_then(|u| model.implicit.get(*u)) {
                errors.push(
                    Diagnostic::new(format!("no constraint determines `{}`", v.name), v.span)
                        .label("in no `constraint`")
                        .hint("write the equation that fixes it from the pose, e.g. `constraint P = [x, y, z];` for a passive leg ending at the platform, or remove it"),
                );
            }
            continue;
        };
        let span = model
            .constraints
            .get(first)
            .map(|c| c.span)
            .unwrap_or_default();
        let (n_eq, n_un) = (block.equations.len(), block.unknowns.len());
        if n_eq != n_un {
            let plural = |n: usize, w: &str| format!("{n} {w}{}", if n == 1 { "" } else { "s" });
            errors.push(
                Diagnostic::new(
                    format!(
                        "{} tie {} ({names})",
                        plural(n_eq, "constraint equation"),
                        plural(n_un, "unknown"),
                    ),
                    span,
                )
                .label("first equation of the group")
                .hint(if n_eq > n_un {
                    "over-determined: remove an equation (a vector constraint counts three), or declare the passive variable it needs"
                } else {
                    "under-determined: each passive variable and dependent coordinate needs one equation (a vector constraint gives three)"
                }),
            );
        } else if n_un > MAX_BLOCK {
            errors.push(
                Diagnostic::new(
                    format!("{n_un} unknowns solved together ({names}); at most {MAX_BLOCK} are supported"),
                    span,
                )
                .label("first equation of the group")
                .hint("split the system: constraints that share no unknown are solved apart, so write each leg's equations with its own passive variables"),
            );
        }
    }
}
