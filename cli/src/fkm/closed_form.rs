//! The closed-form FKM on the interpreted graph: the spheres the compiler recognised
//! ([`pkm_codegen::passes::sphere_fkm`]) evaluated at the joints (and, for
//! [`measured`], the pose coordinates the sensors measure), intersected by the runtime's
//! [`pkm::spheres::intersect_triple`], and the root chosen as the generated `pkm::fkm` and
//! `pkm::fkm::fkm_measured` choose it: the nearer one first, accepted by the working-mode
//! margins, the joint ranges and the pose ranges, else (put on the bounds it misses by a
//! rounding error) by the declared ranges and the interpreted IKM.

use pkm::Error;
use pkm::fkm::FkmConfig;
use pkm::nalgebra::Vector3;
use pkm::spheres::{ModeMargin, Sphere, intersect_triple, margins_hold};
use pkm_codegen::graph::eval::eval;
use pkm_codegen::passes::sphere_fkm::SphereNodes;

use super::{Method, Solution, Verdict, all_finite, amax, check_input, check_mode, snap_to_ranges};
use crate::eval::{Evaluator, env};

/// The closures as spheres at one configuration, with their working-mode margins.
struct Closure {
    spheres: Vec<Sphere<f64>>,
    margins: Option<Vec<ModeMargin<f64>>>,
}

/// The spheres (and margins) of `nodes` at `(p, x, q)`, one per chain; `None` when the
/// recogniser's outputs are not four per chain (no closed form rather than a panic).
fn closure_at(
    ev: &Evaluator,
    nodes: &SphereNodes,
    p: &[f64],
    x: &[f64],
    q: &[f64],
) -> Option<Closure> {
    let quads = |outputs: &[pkm_codegen::graph::expr::NodeId]| -> Option<Vec<[f64; 4]>> {
        // Spheres are recognised only without implicit unknowns: `x` is the full pose.
        let v = eval(&nodes.graph, outputs, &env(&nodes.graph, p, x, q));
        let quads: Vec<[f64; 4]> = v
            .chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect();
        (quads.len() == ev.n() && v.len() == 4 * ev.n()).then_some(quads)
    };
    let spheres = quads(&nodes.outputs)?
        .into_iter()
        .map(|[a, b, c, r2]| Sphere {
            centre: Vector3::new(a, b, c),
            radius_squared: r2,
        })
        .collect();
    let margins = match &nodes.margins {
        Some(m) => Some(
            quads(m)?
                .into_iter()
                .map(|[a, b, c, e]| ModeMargin {
                    gradient: Vector3::new(a, b, c),
                    offset: e,
                })
                .collect(),
        ),
        None => None,
    };
    Some(Closure { spheres, margins })
}

/// `x` with its coordinates `free` set to `t`.
fn with_translation(x: &[f64], free: [u16; 3], t: &Vector3<f64>) -> Vec<f64> {
    let mut out = x.to_vec();
    for (k, v) in free.iter().zip(t.iter()) {
        if let Some(slot) = out.get_mut(usize::from(*k)) {
            *slot = *v;
        }
    }
    out
}

/// The coordinates `free` of `x` (0 where `x` is short).
fn translation(x: &[f64], free: [u16; 3]) -> Vector3<f64> {
    Vector3::from_fn(|k, _| x.get(usize::from(free[k])).copied().unwrap_or(0.0))
}

/// Both points where the model's spheres meet at joints `q` (pose vectors, in the model's
/// pose order), neither checked against the ranges or the IKM; `None` when the model has no
/// spheres from the joints alone.
///
/// # Errors
/// `Length` / `NonFinite` `"params"` / `"joints"` for bad input, else those of
/// [`intersect_triple`]: `NonFinite` `"result"`, `Singular { condition }` for (near)
/// collinear centres, `Unreachable { chain, discriminant }` when the spheres do not meet.
pub fn roots(ev: &Evaluator, p: &[f64], q: &[f64]) -> Option<Result<[Vec<f64>; 2], Error>> {
    let nodes = joint_spheres(ev)?;
    let check = check_input(p, ev.model().param_slots, "params")
        .and_then(|()| check_input(q, ev.n(), "joints"));
    if let Err(e) = check {
        return Some(Err(e));
    }
    let x0 = vec![0.0; ev.n()];
    let closure = closure_at(ev, nodes, p, &x0, q)?;
    Some(intersect_triple(&closure.spheres).map(|(foot, tn)| {
        [
            with_translation(&x0, nodes.free, &(foot - tn)),
            with_translation(&x0, nodes.free, &(foot + tn)),
        ]
    }))
}

/// The spheres from the joints alone (a measured coordinate needs the readings).
fn joint_spheres(ev: &Evaluator) -> Option<&SphereNodes> {
    ev.kinematics()
        .spheres
        .as_ref()
        .filter(|s| s.measured.is_empty())
}

/// `pkm::fkm` by the closed form, on the interpreted model: the root of [`roots`] that is the
/// model's pose, as the module's documentation says, with `iterations: 0`, both roots in
/// [`Solution::roots`] and the residual `|f(x, q)|_inf`; `None` when the model has no
/// spheres from the joints alone.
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
    let nodes = joint_spheres(ev)?;
    // The inputs checked in Newton's order, before the spheres.
    let checked = check_input(p, ev.model().param_slots, "params")
        .and_then(|()| check_input(q, ev.n(), "joints"))
        .and_then(|()| check_input(start, ev.n(), "pose"));
    if let Err(e) = checked {
        return Some(Err(e));
    }
    let x0 = vec![0.0; ev.n()];
    let closure = closure_at(ev, nodes, p, &x0, q)?;
    Some(choose(ev, nodes, &closure, (p, q, &x0, start), config))
}

/// `pkm::fkm::fkm_measured` on the interpreted model: the pose coordinates the sensors
/// measure exactly from the readings `r` (`reading / ratio`), the other three from the
/// spheres as in [`closed_form`]; `None` when the model has no such form.
///
/// # Errors
/// Those of [`closed_form`], and `Length` / `NonFinite` `"readings"` for bad readings.
pub fn measured(
    ev: &Evaluator,
    p: &[f64],
    q: &[f64],
    r: &[f64],
    start: &[f64],
    config: &FkmConfig<f64>,
) -> Option<Result<Solution, Error>> {
    let nodes = ev
        .kinematics()
        .spheres
        .as_ref()
        .filter(|s| !s.measured.is_empty())?;
    let checked = check_input(p, ev.model().param_slots, "params")
        .and_then(|()| check_input(q, ev.n(), "joints"))
        .and_then(|()| check_input(start, ev.n(), "pose"))
        .and_then(|()| check_input(r, ev.r(), "readings"));
    if let Err(e) = checked {
        return Some(Err(e));
    }
    let mut x0 = start.to_vec();
    for &(k, s) in &nodes.measured {
        let ratio = ev.model().sensors.get(s).map_or(1.0, |info| info.ratio);
        if let (Some(slot), Some(reading)) = (x0.get_mut(usize::from(k)), r.get(s)) {
            *slot = reading / ratio;
        }
    }
    let closure = closure_at(ev, nodes, p, &x0, q)?;
    Some(choose(ev, nodes, &closure, (p, q, &x0, start), config))
}

/// The root that is the model's, as the generated code picks it.
fn choose(
    ev: &Evaluator,
    nodes: &SphereNodes,
    closure: &Closure,
    (p, q, x0, start): (&[f64], &[f64], &[f64], &[f64]),
    config: &FkmConfig<f64>,
) -> Result<Solution, Error> {
    let (foot, tn) = intersect_triple(&closure.spheres)?;
    let free = nodes.free;
    let roots = [
        with_translation(x0, free, &(foot - tn)),
        with_translation(x0, free, &(foot + tn)),
    ];
    // The runtime's choice: the sign of tn . (start - foot) names the nearer root.
    let toward = tn.dot(&(translation(start, free) - foot)) > 0.0;
    let (near, far) = if toward {
        (&roots[1], &roots[0])
    } else {
        (&roots[0], &roots[1])
    };
    let model = ev.model();
    let joints_in_range = model
        .chains
        .iter()
        .zip(q)
        .all(|(chain, v)| chain.limits.is_none_or(|(lo, hi)| *v >= lo && *v <= hi));
    let fast = |x: &[f64]| {
        let margins = closure
            .margins
            .as_ref()
            .is_some_and(|m| margins_hold(&closure.spheres, m, &translation(x, free)));
        margins && joints_in_range && super::check_pose_ranges(model, x, 0).is_ok()
    };
    let slow = |root: &[f64]| {
        let x = snap_to_ranges(ev, root, config.step_tolerance);
        if fast(&x) {
            Ok(x)
        } else {
            check_mode(ev, p, &x, q, 0, config).map(|_| x)
        }
    };
    let x = if fast(near) {
        near.clone()
    } else {
        match slow(near) {
            Ok(x) => x,
            Err(refusal) => slow(far).map_err(|_| refusal)?,
        }
    };
    let f = ev.constraints(p, &x, q);
    if !all_finite(&f) {
        return Err(Error::NonFinite { what: "result" });
    }
    // The IKM's distance from q, reported (the margins accept without it).
    let joint_mismatch = ev.ikm(p, &x).map_or(f64::INFINITY, |qx| {
        amax(&qx.iter().zip(q).map(|(a, b)| a - b).collect::<Vec<_>>())
    });
    Ok(Solution {
        pose: x,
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
