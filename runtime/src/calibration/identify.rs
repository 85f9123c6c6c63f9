//! Identification: weighted nonlinear least squares over the parameter slots, by
//! Levenberg-Marquardt with column scaling, in the output-error form (every residual is a
//! measured value minus its prediction through the FKM at the measured motors).

use nalgebra::DVector;

use super::analysis::{analysed_at, analysed_from};
use super::config::CalibrationConfig;
use super::error::CalibrationError;
use super::identifiability::IdentifiabilityReport;
use super::model::CalibrationModel;
use super::observation::Measurements;
use super::problem::scaled_columns;
use super::residuals::ResidualSummary;

/// The result of [`identify`].
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    /// Identified parameter slots (`P`, `PARAM_NAMES` order); held and fixed slots keep
    /// their starting values.
    pub params: Vec<f64>,
    /// Standard deviation of each slot from the covariance `(A^T A)^-1` of the whitened
    /// Jacobian `A` of the identified slots at the solution (the given sigmas taken as
    /// exact, not rescaled by the residual); NaN for held and fixed slots (not estimated).
    pub sigma: Vec<f64>,
    /// The analysis of the data at the starting parameters.
    pub identifiability: IdentifiabilityReport,
    /// Residuals at the starting parameters.
    pub residuals_before: ResidualSummary,
    /// Residuals at the identified parameters.
    pub residuals_after: ResidualSummary,
    /// Levenberg-Marquardt iterations (accepted and rejected steps).
    pub iterations: usize,
}

/// Identify the parameter slots from `observations`, starting at `start` (`P`, e.g. the
/// nominal slots).
///
/// Residuals (output-error form): for observation `o` with motors `q_o`, the pose
/// `x_o = FKM(q_o; p)`; a measured pose coordinate gives `x_o[j] - x_meas` (angles wrapped to
/// `(-pi, pi]`), a reading `h_k(x_o, q_o; p) - r_k / ratio_k`. Their parameter sensitivities
/// are `dx/dp = -J_x^-1 df/dp` and `dh/dp + dh/dx dx/dp`. Each residual is divided by its
/// sigma (with motor noise, the residuals of one observation are whitened by the Cholesky
/// factor of their covariance). The slots analysed are all but `config.fixed`; those the data
/// cannot see are held (see [`IdentifiabilityReport`]); the rest are solved by
/// Levenberg-Marquardt on the column-scaled problem.
///
/// # Errors
/// See [`CalibrationError`]: bad input is reported before any solve.
pub fn identify<'a>(
    model: &dyn CalibrationModel,
    start: &[f64],
    data: impl Into<Measurements<'a>>,
    config: &CalibrationConfig,
) -> Result<Calibration, CalibrationError> {
    identify_from(model, start, data.into(), config, None, true)
}

/// [`identify`] with the first evaluation's FKM started at `starts` when given, and the
/// report's weak directions and gauges only when `describe` (see `analysed_from`).
pub(crate) fn identify_from(
    model: &dyn CalibrationModel,
    start: &[f64],
    data: Measurements<'_>,
    config: &CalibrationConfig,
    starts: Option<Vec<Vec<f64>>>,
    describe: bool,
) -> Result<Calibration, CalibrationError> {
    let (problem, first, analysis) = analysed_from(model, data, config, start, starts, describe)?;
    let residuals_before = problem.summary(&first);
    let scales = analysis.scales.clone();
    let solved = analysis.identified.clone();
    let mut p = start.to_vec();
    let mut current = first;
    let mut lambda: Option<f64> = None;
    let mut iterations = 0;
    let mut converged = false;
    while iterations < problem.config.max_iterations {
        iterations += 1;
        let a = scaled_columns(&current.jacobian, &solved, &scales);
        let svd = a.svd(true, true);
        let (Some(u), Some(vt)) = (svd.u.as_ref(), svd.v_t.as_ref()) else {
            break;
        };
        let ur = u.transpose() * &current.residual;
        let cost = current.cost();
        // Gauss-Newton can lower the cost by at most |U^T r|^2: stop at rounding level.
        if ur.norm_squared() <= 1e-14 * cost || cost == 0.0 {
            converged = true;
            break;
        }
        let largest = svd.singular_values.max();
        let damping = lambda.get_or_insert(1e-3 * largest * largest);
        let step_scaled = {
            let filtered = DVector::from_fn(ur.len(), |i, _| {
                let s = svd.singular_values[i];
                s / (s * s + *damping) * ur[i]
            });
            -(vt.transpose() * filtered)
        };
        let mut trial = p.clone();
        for (c, &slot) in solved.iter().enumerate() {
            trial[slot] += step_scaled[c] / scales[c];
        }
        let accepted = match problem.evaluate(&trial, &current.poses) {
            Ok(next) if next.cost() < cost => Some(next),
            _ => None,
        };
        match accepted {
            Some(next) => {
                let small = solved.iter().enumerate().all(|(c, &slot)| {
                    (step_scaled[c] / scales[c]).abs()
                        <= problem.config.step_tolerance * (1.0 + trial[slot].abs())
                });
                p = trial;
                current = next;
                *damping = (*damping / 10.0).max(1e-20 * largest * largest);
                if small {
                    converged = true;
                    break;
                }
            }
            None => {
                *damping *= 10.0;
                if *damping > 1e20 * largest * largest {
                    // No step lowers the cost: the minimum is at rounding level.
                    converged = true;
                    break;
                }
            }
        }
    }
    if !converged {
        return Err(CalibrationError::NotConverged {
            iterations,
            cost: current.cost(),
        });
    }
    let sigma = problem.sigma(&current, &solved);
    let residuals_after = problem.summary(&current);
    Ok(Calibration {
        params: p,
        sigma,
        identifiability: analysis.report,
        residuals_before,
        residuals_after,
        iterations,
    })
}

/// The identifiability analysis [`identify`] performs first, alone: at parameters `p` (`P`).
///
/// # Errors
/// Those of [`identify`] before its solve.
pub fn identifiability<'a>(
    model: &dyn CalibrationModel,
    p: &[f64],
    data: impl Into<Measurements<'a>>,
    config: &CalibrationConfig,
) -> Result<IdentifiabilityReport, CalibrationError> {
    let (_, _, analysis) = analysed_at(model, data.into(), config, p)?;
    Ok(analysis.report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::{Linearisation, Measured, Observation, SensorSpec};
    use crate::error::Error;
    use nalgebra::DMatrix;

    /// A toy model through the provided Newton FKM: `f = [x0 + p0 - q0, x1 p1 - q1]`, no
    /// sensor; `broken` returns a `df/dp` of the wrong shape.
    struct Toy {
        broken: bool,
    }

    impl CalibrationModel for Toy {
        fn name(&self) -> String {
            "toy".into()
        }
        fn pose_names(&self) -> Vec<String> {
            vec!["x".into(), "y".into()]
        }
        fn joint_names(&self) -> Vec<String> {
            vec!["q1".into(), "q2".into()]
        }
        fn param_names(&self) -> Vec<String> {
            vec!["a".into(), "b".into()]
        }
        fn pose_is_angle(&self) -> Vec<bool> {
            vec![false, false]
        }
        fn sensors(&self) -> Vec<SensorSpec> {
            Vec::new()
        }
        fn nominal(&self) -> Vec<f64> {
            vec![0.1, 2.0]
        }
        fn ikm(&self, p: &[f64], x: &[f64]) -> Result<Vec<f64>, Error> {
            Ok(vec![x[0] + p[0], x[1] * p[1]])
        }
        fn linearise(&self, p: &[f64], x: &[f64], q: &[f64]) -> Result<Linearisation, Error> {
            let cols = if self.broken { 1 } else { 2 };
            Ok(Linearisation {
                f: DVector::from_vec(vec![x[0] + p[0] - q[0], x[1] * p[1] - q[1]]),
                jx: DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, p[1]]),
                jq: DMatrix::identity(2, 2),
                fp: DMatrix::from_fn(2, cols, |i, j| match (i, j) {
                    (0, 0) => 1.0,
                    (1, 1) => x[1],
                    _ => 0.0,
                }),
                h: DVector::zeros(0),
                hx: DMatrix::zeros(0, 2),
                hq: DMatrix::zeros(0, 2),
                hp: DMatrix::zeros(0, 2),
            })
        }
    }

    fn observations(model: &Toy, truth: &[f64]) -> Vec<Observation> {
        (0..5)
            .map(|k| {
                let x = [0.1 * f64::from(k), 1.0 + 0.2 * f64::from(k)];
                Observation {
                    q: model.ikm(truth, &x).unwrap_or_default(),
                    pose: x.iter().map(|v| Some(Measured::new(*v))).collect(),
                    readings: Vec::new(),
                }
            })
            .collect()
    }

    #[test]
    fn a_hand_written_model_is_identified_through_the_provided_fkm() {
        let model = Toy { broken: false };
        let truth = [0.13, 1.9];
        let cal = identify(
            &model,
            &model.nominal(),
            &observations(&model, &truth),
            &CalibrationConfig::default(),
        )
        .unwrap();
        assert!(
            (cal.params[0] - truth[0]).abs() < 1e-12 && (cal.params[1] - truth[1]).abs() < 1e-12,
            "{cal:?}"
        );
        assert_eq!(cal.identifiability.rank, 2);
        assert!(cal.sigma.iter().all(|s| s.is_finite() && *s > 0.0));
    }

    #[test]
    fn a_model_with_wrong_shapes_is_a_typed_error() {
        let model = Toy { broken: true };
        let obs = observations(&Toy { broken: false }, &[0.13, 1.9]);
        let e = identify(
            &model,
            &model.nominal(),
            &obs,
            &CalibrationConfig::default(),
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                CalibrationError::Model {
                    observation: 0,
                    cause: Error::Length { what: "fp", .. }
                }
            ),
            "{e}"
        );
    }
}
