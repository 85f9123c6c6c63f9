//! Validation of an identification's input before any model evaluation: the configuration,
//! each observation, each distance, and the priors from the model's declared tolerances.

use super::config::CalibrationConfig;
use super::error::CalibrationError;
use super::model::{CalibrationModel, SensorSpec};
use super::observation::{Distance, Observation};

pub(crate) fn check_config(
    config: &CalibrationConfig,
    n: usize,
    joint_names: &[String],
) -> Result<(), CalibrationError> {
    for (what, sigma) in [
        ("the default translation", config.translation_sigma),
        ("the default rotation", config.rotation_sigma),
        ("the default distance", config.distance_sigma),
    ] {
        if !(sigma.is_finite() && sigma > 0.0) {
            return Err(CalibrationError::BadSigma {
                observation: None,
                what: what.into(),
                sigma,
            });
        }
    }
    check_optional_length("motor_sigma", config.motor_sigma.len(), n)?;
    for (j, s) in config.motor_sigma.iter().enumerate() {
        if !(s.is_finite() && *s >= 0.0) {
            return Err(CalibrationError::BadSigma {
                observation: None,
                what: format!("motor {}", joint_names.get(j).map_or("?", |s| s.as_str())),
                sigma: *s,
            });
        }
    }
    check_optional_length("start_pose", config.start_pose.len(), n)?;
    if !(config.rank_tolerance.is_finite()
        && config.rank_tolerance > 0.0
        && config.rank_tolerance < 1.0)
    {
        return Err(CalibrationError::BadSigma {
            observation: None,
            what: "the rank tolerance".into(),
            sigma: config.rank_tolerance,
        });
    }
    Ok(())
}

/// `Length` unless an optional per-joint setting is empty (unused) or has `n` entries.
fn check_optional_length(
    what: &'static str,
    found: usize,
    n: usize,
) -> Result<(), CalibrationError> {
    if found == 0 || found == n {
        Ok(())
    } else {
        Err(CalibrationError::Length {
            observation: None,
            what,
            expected: n,
            found,
        })
    }
}

pub(crate) fn check_observation(
    o: usize,
    obs: &Observation,
    joint_names: &[String],
    pose_names: &[String],
    sensors: &[SensorSpec],
) -> Result<(), CalibrationError> {
    let n = joint_names.len();
    let length = |what, expected, found| CalibrationError::Length {
        observation: Some(o),
        what,
        expected,
        found,
    };
    if obs.q.len() != n {
        return Err(length("q", n, obs.q.len()));
    }
    if obs.pose.len() != pose_names.len() {
        return Err(length("pose", pose_names.len(), obs.pose.len()));
    }
    if obs.readings.len() != sensors.len() {
        return Err(length("readings", sensors.len(), obs.readings.len()));
    }
    let non_finite = |what: String| CalibrationError::NonFinite {
        observation: Some(o),
        what,
    };
    for (j, v) in obs.q.iter().enumerate() {
        if !v.is_finite() {
            return Err(non_finite(joint_names[j].clone()));
        }
    }
    let entries = obs
        .pose
        .iter()
        .zip(pose_names)
        .map(|(m, name)| (m, format!("pose {name}")))
        .chain(
            obs.readings
                .iter()
                .zip(sensors)
                .map(|(m, s)| (m, format!("reading {}", s.name))),
        );
    for (m, what) in entries {
        let Some(m) = m else { continue };
        if !m.value.is_finite() {
            return Err(non_finite(what));
        }
        if let Some(sigma) = m.sigma
            && !(sigma.is_finite() && sigma > 0.0)
        {
            return Err(CalibrationError::BadSigma {
                observation: Some(o),
                what,
                sigma,
            });
        }
    }
    Ok(())
}

/// A distance must name two different observations and be finite, non-negative, with a
/// positive sigma.
pub(crate) fn check_distance(
    d: usize,
    distance: &Distance,
    observations: usize,
) -> Result<(), CalibrationError> {
    for observation in [distance.a, distance.b] {
        if observation >= observations {
            return Err(CalibrationError::UnknownObservation {
                distance: d,
                observation,
                observations,
            });
        }
    }
    let what = format!("distance {d}");
    if distance.a == distance.b {
        return Err(CalibrationError::BadDistance {
            distance: d,
            reason: format!("it names observation {} twice", distance.a),
        });
    }
    if !(distance.value.is_finite() && distance.value >= 0.0) {
        return Err(CalibrationError::BadDistance {
            distance: d,
            reason: format!(
                "its value {} m is not a finite non-negative length",
                distance.value
            ),
        });
    }
    if let Some(sigma) = distance.sigma
        && !(sigma.is_finite() && sigma > 0.0)
    {
        return Err(CalibrationError::BadSigma {
            observation: None,
            what,
            sigma,
        });
    }
    Ok(())
}

/// The prior `(mean, sigma)` of each free slot with a declared tolerance: the normal
/// distribution with the mean and the variance of a uniform one over the tolerance range
/// (mean at its centre, sigma its half-width over `sqrt(3)`).
pub(crate) fn priors(
    model: &dyn CalibrationModel,
    names: &[String],
    free: &[usize],
) -> Result<Vec<Option<(f64, f64)>>, CalibrationError> {
    let tolerances = model.tolerances();
    let nominal = model.nominal();
    let mut prior = vec![None; names.len()];
    if tolerances.is_empty() {
        return Ok(prior);
    }
    if tolerances.len() != names.len() || nominal.len() != names.len() {
        return Err(CalibrationError::Length {
            observation: None,
            what: "tolerances",
            expected: names.len(),
            found: tolerances.len(),
        });
    }
    for &slot in free {
        let Some((lo, hi)) = tolerances[slot] else {
            continue;
        };
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(CalibrationError::BadSigma {
                observation: None,
                what: format!("the tolerance of {} ({lo} .. {hi})", names[slot]),
                sigma: hi - lo,
            });
        }
        prior[slot] = Some((
            nominal[slot] + 0.5 * (lo + hi),
            0.5 * (hi - lo) / 3f64.sqrt(),
        ));
    }
    Ok(prior)
}
