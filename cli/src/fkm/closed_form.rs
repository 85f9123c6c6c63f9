//! The closed-form FKM of the translational platforms on the interpreted graph: the spheres
//! the compiler recognised ([`pkm_codegen::passes::sphere_fkm`]) evaluated at the joints,
//! intersected by the runtime's [`pkm::spheres::intersect`], and the root chosen as the
//! generated `pkm::fkm` chooses it, with the interpreted IKM and the declared ranges.

use pkm::Error;
use pkm::fkm::FkmConfig;
use pkm::nalgebra::Vector3;
use pkm::spheres::{Sphere, intersect};
use pkm_codegen::graph::eval::eval;

use super::{Method, Solution, Verdict, all_finite, amax, check_input, check_mode};
use crate::eval::{Evaluator, env};

/// Both points where the model's spheres meet at joints `q` (pose vectors, in the model's
/// pose order), neither checked against the ranges or the IKM; `None` when the model has no
/// spheres.
///
/// # Errors
/// `Length` / `NonFinite` `"params"` / `"joints"` for bad input, else those of
/// [`intersect`]: `NonFinite` `"result"`, `Singular { condition }` for (near) collinear
/// centres, `Unreachable { chain, discriminant }` when the spheres do not meet.
pub fn roots(ev: &Evaluator, p: &[f64], q: &[f64]) -> Option<Result<[Vec<f64>; 2], Error>> {
    // The closed form from the joints alone (a measured coordinate needs the readings).
    let spheres = ev
        .kinematics()
        .spheres
        .as_ref()
        .filter(|s| s.measured.is_empty())?;
    let check = check_input(p, ev.model().param_slots, "params")
        .and_then(|()| check_input(q, ev.n(), "joints"));
    if let Err(e) = check {
        return Some(Err(e));
    }
    // The spheres are functions of the joints and parameters only.
    let v = eval(&spheres.graph, &spheres.outputs, &env(p, &[], q));
    let sphere = |k: usize| -> Option<Sphere<f64>> {
        let s = v.get(4 * k..4 * k + 4)?;
        Some(Sphere {
            centre: Vector3::new(s[0], s[1], s[2]),
            radius_squared: s[3],
        })
    };
    // The recogniser emits three spheres of four outputs each; anything else is no closed
    // form rather than a panic.
    let (Some(a), Some(b), Some(c)) = (sphere(0), sphere(1), sphere(2)) else {
        return None;
    };
    Some(intersect(&[a, b, c]).map(|r| r.map(|x| x.as_slice().to_vec())))
}

/// `pkm::fkm` by the closed form, on the interpreted model: the root of [`roots`] that is the
/// model's pose (declared pose ranges, `IKM(x) = q` within `branch_tolerance`), the one
/// nearer `start` (max-norm) when both are, with `iterations: 0`, both roots in
/// [`Solution::roots`] and the residual `|f(x, q)|_inf`; `None` when the model has no
/// spheres.
///
/// # Errors
/// Those of [`roots`], `Length` / `NonFinite` `"pose"` for a bad `start`, and
/// `OtherAssemblyMode` (`iterations: 0`, the refusal of the root nearer `start`) when
/// neither root is the model's.
pub fn closed_form(
    ev: &Evaluator,
    p: &[f64],
    q: &[f64],
    start: &[f64],
    config: &FkmConfig<f64>,
) -> Option<Result<Solution, Error>> {
    ev.kinematics()
        .spheres
        .as_ref()
        .filter(|s| s.measured.is_empty())?;
    // The inputs checked in Newton's order, before the spheres.
    let checked = check_input(p, ev.model().param_slots, "params")
        .and_then(|()| check_input(q, ev.n(), "joints"))
        .and_then(|()| check_input(start, ev.n(), "pose"));
    if let Err(e) = checked {
        return Some(Err(e));
    }
    let found = roots(ev, p, q)?;
    Some(found.and_then(|roots| choose(ev, p, q, start, config, roots)))
}

/// The root that is the model's, as the generated `closed_form` picks it.
fn choose(
    ev: &Evaluator,
    p: &[f64],
    q: &[f64],
    start: &[f64],
    config: &FkmConfig<f64>,
    mut roots: [Vec<f64>; 2],
) -> Result<Solution, Error> {
    // A root a rounding error past a declared bound is the pose on it (the runtime's snap).
    for root in &mut roots {
        for (v, var) in root.iter_mut().zip(&ev.model().pose) {
            if let Some((lo, hi)) = var.range {
                let tol = config.step_tolerance;
                if *v < lo && lo - *v <= tol * (1.0 + lo.abs()) {
                    *v = lo;
                } else if *v > hi && *v - hi <= tol * (1.0 + hi.abs()) {
                    *v = hi;
                }
            }
        }
    }
    let distance = |x: &[f64]| amax(&x.iter().zip(start).map(|(a, b)| a - b).collect::<Vec<_>>());
    // Ties go to the first root, as in the generated code.
    let (near, far) = if distance(&roots[0]) <= distance(&roots[1]) {
        (&roots[0], &roots[1])
    } else {
        (&roots[1], &roots[0])
    };
    let (x, joint_mismatch) = match check_mode(ev, p, near, q, 0, config) {
        Ok(m) => (near, m),
        Err(refusal) => match check_mode(ev, p, far, q, 0, config) {
            Ok(m) => (far, m),
            Err(_) => return Err(refusal),
        },
    };
    let f = ev.constraints(p, x, q);
    if !all_finite(&f) {
        return Err(Error::NonFinite { what: "result" });
    }
    Ok(Solution {
        pose: x.clone(),
        method: Method::ClosedForm,
        iterations: 0,
        residual: amax(&f),
        verdict: Verdict::WorkingMode {
            joint_mismatch,
            tolerance: config.branch_tolerance,
        },
        roots: Some(roots),
    })
}
