//! How every calibration entry point begins: the problem validated, the first evaluation at
//! the starting parameters, the rank analysis, then the weak directions, the gauge freedoms
//! and the whole-frame motions among the held directions.

use super::config::CalibrationConfig;
use super::error::CalibrationError;
use super::model::CalibrationModel;
use super::observation::Measurements;
use super::problem::{Analysis, Evaluation, Problem};
use super::weak::{rigid_motion, weak_directions};

/// [`Problem::new`], [`Problem::check_start`] of `p`, the first evaluation at `p`, its
/// [`Problem::analyse`] and the weak-direction analysis of its report.
pub(crate) fn analysed_at<'a>(
    model: &'a dyn CalibrationModel,
    data: Measurements<'a>,
    config: &'a CalibrationConfig,
    p: &[f64],
) -> Result<(Problem<'a>, Evaluation, Analysis), CalibrationError> {
    analysed_from(model, data, config, p, None, true)
}

/// [`analysed_at`] with the first evaluation's FKM started at `starts` (one pose per
/// observation) when given; the weak directions and gauges are looked for only when
/// `describe` (a fit nobody reads the report of, a held-out fold's, does not need them).
pub(crate) fn analysed_from<'a>(
    model: &'a dyn CalibrationModel,
    data: Measurements<'a>,
    config: &'a CalibrationConfig,
    p: &[f64],
    starts: Option<Vec<Vec<f64>>>,
    describe: bool,
) -> Result<(Problem<'a>, Evaluation, Analysis), CalibrationError> {
    let mut problem = Problem::new(model, data, config)?;
    problem.starts = starts;
    problem.check_start(p)?;
    let first = problem.evaluate_first(p)?;
    let mut analysis = problem.analyse(&first)?;
    let report = &mut analysis.report;
    report.priors = (0..problem.param_names.len())
        .filter(|&s| problem.prior[s].is_some())
        .map(|s| problem.param_names[s].clone())
        .collect();
    if !describe {
        return Ok((problem, first, analysis));
    }
    (report.gauges, report.weak_directions) =
        weak_directions(&problem, &first, &analysis.identified);
    for direction in &mut report.null_directions {
        let dp: Vec<f64> = problem
            .param_names
            .iter()
            .map(|n| {
                direction
                    .terms
                    .iter()
                    .find(|(t, _)| t == n)
                    .map_or(0.0, |(_, c)| *c)
            })
            .collect();
        direction.gauge = rigid_motion(&problem, &first, &dp);
    }
    Ok((problem, first, analysis))
}
