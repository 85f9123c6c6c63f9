//! The held-out check of an identification: k-fold cross-validation over the measurements.
//!
//! The output-error residuals have no unknown per observation (the pose is the FKM of the
//! measured motors), so any subset of the measurements can be left out of a fit and predicted
//! afterwards. The groups are each observation's measured values (pose coordinates and
//! readings together) and each distance; group `g` is in fold `g mod k`.

use super::config::CalibrationConfig;
use super::error::CalibrationError;
use super::identify::identify_from;
use super::model::CalibrationModel;
use super::observation::{Measurements, Observation};
use super::problem::Problem;

/// What the held-out check found.
#[derive(Clone, Debug, PartialEq)]
pub struct CrossValidation {
    /// Folds (at most the number of groups).
    pub folds: usize,
    /// Held-out residuals over all folds (each measured value is held out once).
    pub held_out: usize,
    /// Weighted rms of the held-out residuals at the starting parameters.
    pub start_rms: f64,
    /// Weighted rms of the held-out residuals, each at the parameters fitted without its fold.
    pub fitted_rms: f64,
}

impl CrossValidation {
    /// Whether the fit predicts the measurements it did not see better than the start does.
    pub fn improves(&self) -> bool {
        self.fitted_rms < self.start_rms
    }
}

/// Fit without each fold, predict the fold: [`CrossValidation`]. `folds` is clamped to the
/// number of groups (at least 2 groups are needed).
///
/// # Errors
/// Those of [`identify`](super::identify()) for the whole data or a fold's fit; [`CalibrationError::TooFewObservations`]
/// with fewer than two groups.
pub fn cross_validate<'a>(
    model: &dyn CalibrationModel,
    start: &[f64],
    data: impl Into<Measurements<'a>>,
    config: &CalibrationConfig,
    folds: usize,
) -> Result<CrossValidation, CalibrationError> {
    let data = data.into();
    // Every fold starts its FKM at the whole data's poses: an observation whose values are
    // left out keeps the start its measured coordinates gave. Every value is held out once,
    // so the held-out cost at the start is the whole data's.
    let problem = Problem::new(model, data, config)?;
    problem.check_start(start)?;
    let whole = problem.evaluate_first(start)?;
    let held_out = whole.data_rows;
    let start_cost = whole.residual.rows(0, held_out).norm_squared();
    let starts = whole.poses;
    let observation_groups: Vec<usize> = (0..data.observations.len())
        .filter(|&o| data.observations[o].measured_count() > 0)
        .collect();
    let groups = observation_groups.len() + data.distances.len();
    let folds = folds.min(groups);
    if folds < 2 {
        return Err(CalibrationError::TooFewObservations {
            observations: data.observations.len(),
            measured: data.measured_count(),
            parameters: 2,
        });
    }
    let in_fold = |group: usize, fold: usize| group % folds == fold;
    let mut fitted_cost = 0.0;
    for fold in 0..folds {
        let mut train = data.observations.to_vec();
        let mut test: Vec<Observation> = data.observations.to_vec();
        for (g, &o) in observation_groups.iter().enumerate() {
            let without = if in_fold(g, fold) {
                &mut train
            } else {
                &mut test
            };
            forget_values(&mut without[o]);
        }
        let (mut test_distances, mut train_distances) = (Vec::new(), Vec::new());
        for (d, distance) in data.distances.iter().enumerate() {
            if in_fold(observation_groups.len() + d, fold) {
                test_distances.push(*distance);
            } else {
                train_distances.push(*distance);
            }
        }
        let fit = identify_from(
            model,
            start,
            Measurements::new(&train, &train_distances),
            config,
            Some(starts.clone()),
            false,
        )?;
        let held = Measurements::new(&test, &test_distances);
        fitted_cost += held_out_cost(model, held, config, &fit.params, &starts)?;
    }
    let rms = |cost: f64| (cost / held_out.max(1) as f64).sqrt();
    Ok(CrossValidation {
        folds,
        held_out,
        start_rms: rms(start_cost),
        fitted_rms: rms(fitted_cost),
    })
}

/// Keep the motors, drop what was measured.
fn forget_values(observation: &mut Observation) {
    observation.pose.iter_mut().for_each(|m| *m = None);
    observation.readings.iter_mut().for_each(|m| *m = None);
}

/// Sum of squared whitened data residuals of `data` at `p`.
fn held_out_cost(
    model: &dyn CalibrationModel,
    data: Measurements<'_>,
    config: &CalibrationConfig,
    p: &[f64],
    starts: &[Vec<f64>],
) -> Result<f64, CalibrationError> {
    let mut problem = Problem::unchecked_count(model, data, config)?;
    problem.starts = Some(starts.to_vec());
    let evaluation = problem.evaluate_first(p)?;
    Ok(evaluation
        .residual
        .rows(0, evaluation.data_rows)
        .norm_squared())
}
