//! The JSON that `pkmc fkm` prints for a solution.

use serde_json::{Value, json};

use super::{Solution, Verdict};
use crate::eval::Evaluator;

/// `v`, or `null` where JSON has no number for it (an infinite or NaN value).
fn number(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

/// The verdict as `{"mode": .., ..}`.
fn verdict(v: &Verdict) -> Value {
    match *v {
        Verdict::WorkingMode {
            joint_mismatch,
            tolerance,
        } => json!({
            "mode": "the model's assembly and working mode",
            "pose_ranges": "within",
            "joint_mismatch": joint_mismatch,
            "joint_tolerance": tolerance,
        }),
        Verdict::Consistent {
            chi2,
            chi2_bound,
            motor_sigmas,
        } => json!({
            "mode": "the working mode of the Newton start, consistent with the readings",
            "pose_ranges": "within",
            "chi2": chi2,
            "chi2_bound": chi2_bound.map_or(Value::Null, number),
            "motor_sigmas": motor_sigmas.map_or(Value::Null, number),
            "motor_sigmas_bound": chi2_bound.map_or(Value::Null, |b| number(b.sqrt())),
        }),
    }
}

/// What `pkmc fkm` prints: the robot, the pose with its names and SI units, the method, the
/// iterations, the residual and the verdict, the inputs (joints, readings), and both roots
/// of a closed form.
pub fn json(ev: &Evaluator, q: &[f64], readings: Option<&[f64]>, s: &Solution) -> Value {
    let model = ev.model();
    let residual = match s.verdict {
        Verdict::WorkingMode { .. } => "closure |f(x, q)|_inf, constraint units",
        Verdict::Consistent { .. } => "weighted sqrt(e^T W e), standard deviations",
    };
    let mut out = json!({
        "robot": model.name,
        "method": s.method.name(),
        "pose_names": model.pose.iter().map(|v| v.name.as_str()).collect::<Vec<_>>(),
        "pose_units": model.pose.iter().map(|v| v.kind.dim().si_unit()).collect::<Vec<_>>(),
        "pose": s.pose,
        "iterations": s.iterations,
        "residual": s.residual,
        "residual_kind": residual,
        "assembly_mode": verdict(&s.verdict),
        "joint_names": model.chains.iter().map(|c| c.joint_name.as_str()).collect::<Vec<_>>(),
        "q": q,
    });
    if let Some(r) = readings {
        out["sensor_names"] = json!(
            model
                .sensors
                .iter()
                .map(|s| s.name.as_str())
                .collect::<Vec<_>>()
        );
        out["readings"] = json!(r);
    }
    if let Some(roots) = &s.roots {
        out["roots"] = json!(roots);
    }
    out
}
