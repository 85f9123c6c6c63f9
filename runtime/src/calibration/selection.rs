//! Pose selection: choose the calibration poses that make the parameters most observable, so
//! that a user measures fewer poses.

use nalgebra::DMatrix;

use super::analysis::analysed_from;
use super::config::CalibrationConfig;
use super::error::CalibrationError;
use super::model::CalibrationModel;
use super::observation::Observation;
use super::problem::Problem;

/// Pick `k` of the `candidates` (observations whose measured entries say what would be
/// measured there; the values are not used) by greedy D-optimal design at parameters `p`.
///
/// Each candidate `c` contributes the information `A_c^T A_c` of its whitened Jacobian rows
/// (the slots [`identify`](super::identify()) would solve for with all candidates: the
/// structurally unidentifiable ones are left out). Starting from a tiny ridge, each step adds
/// the candidate that maximises the scale-free D-criterion
///
/// `log det(M') - sum_j log M'_jj`, `M' = M + A_c^T A_c`,
///
/// the log-determinant of the information of the column-scaled Jacobian, which for a fixed
/// number of residuals is `2 k log(O1 sqrt(m))`: the observability index O1 that
/// [`IdentifiabilityReport`](super::IdentifiabilityReport) reports. (Plain D-optimality on
/// unscaled columns favours the poses where a few parameters are very visible, at the
/// expense of the others.) `log det(M')` uses the matrix determinant lemma,
/// `log det(M) + log det(I + A_c M^-1 A_c^T)`. Returns the chosen indices in the order
/// chosen.
///
/// # Errors
/// Those of [`identify`](super::identify()) for the candidates (validation, unreachable
/// motors); [`CalibrationError::TooFewObservations`] when `k` exceeds the candidates.
pub fn select_poses(
    model: &dyn CalibrationModel,
    p: &[f64],
    candidates: &[Observation],
    k: usize,
    config: &CalibrationConfig,
) -> Result<Vec<usize>, CalibrationError> {
    if k > candidates.len() {
        return Err(CalibrationError::TooFewObservations {
            observations: candidates.len(),
            measured: k,
            parameters: k,
        });
    }
    let data_only = without_priors(config);
    let (_, all, analysis) = analysed_from(model, candidates.into(), &data_only, p, None, false)?;
    let cols = analysis.identified;
    let blocks = candidate_blocks(&all.jacobian, &all.offsets, &cols);
    Ok(greedy_d_optimal(&blocks, k))
}

/// The whitened Jacobian block of each candidate, columns `cols`, scaled to unit column norm
/// over all candidates.
fn candidate_blocks(
    jacobian: &DMatrix<f64>,
    offsets: &[usize],
    cols: &[usize],
) -> Vec<DMatrix<f64>> {
    let sub = jacobian.select_columns(cols);
    let norms: Vec<f64> = sub
        .column_iter()
        .map(|c| c.norm().max(f64::MIN_POSITIVE))
        .collect();
    offsets
        .windows(2)
        .map(|w| {
            let mut b = sub.rows(w[0], w[1] - w[0]).into_owned();
            for (c, mut column) in b.column_iter_mut().enumerate() {
                column /= norms[c];
            }
            b
        })
        .collect()
}

/// `config` without priors: the design maximises what the measurements themselves see (with
/// the priors every slot counts as identified, and a pair the data see only together, like
/// H4's `R[i]` and `d[i]`, would make the information singular).
fn without_priors(config: &CalibrationConfig) -> CalibrationConfig {
    CalibrationConfig {
        priors: false,
        ..config.clone()
    }
}

/// Greedy maximisation of the scale-free log-determinant of the accumulated information.
pub(crate) fn greedy_d_optimal(blocks: &[DMatrix<f64>], k: usize) -> Vec<usize> {
    let p = blocks.first().map_or(0, |b| b.ncols());
    // Ridge: a tiny fraction of the mean diagonal information of one candidate.
    let mean_diag = blocks
        .iter()
        .map(|b| b.iter().map(|v| v * v).sum::<f64>())
        .sum::<f64>()
        / (blocks.len().max(1) * p.max(1)) as f64;
    let mut info = DMatrix::<f64>::identity(p, p) * (1e-9 * mean_diag).max(f64::MIN_POSITIVE);
    let mut chosen: Vec<usize> = Vec::with_capacity(k);
    for _ in 0..k {
        let Some(inverse) = info.clone().cholesky().map(|c| c.inverse()) else {
            break;
        };
        let mut best: Option<(usize, f64)> = None;
        for (i, b) in blocks.iter().enumerate() {
            if chosen.contains(&i) || b.nrows() == 0 {
                continue;
            }
            let small = DMatrix::identity(b.nrows(), b.nrows()) + b * &inverse * b.transpose();
            let Some(lemma) = small.cholesky() else {
                continue;
            };
            let log_det = 2.0 * lemma.l().diagonal().iter().map(|d| d.ln()).sum::<f64>();
            let log_diag: f64 = (0..p)
                .map(|j| (info[(j, j)] + b.column(j).norm_squared()).ln())
                .sum();
            let gain = log_det - log_diag;
            if best.is_none_or(|(_, g)| gain > g) {
                best = Some((i, gain));
            }
        }
        let Some((i, _)) = best else { break };
        info += blocks[i].transpose() * &blocks[i];
        chosen.push(i);
    }
    chosen
}

/// The observability index O1 of the candidates `chosen` of `candidates` at `p`, over the
/// slots `identify` would solve for with all candidates (for comparing selections).
///
/// # Errors
/// As [`select_poses`].
pub fn observability(
    model: &dyn CalibrationModel,
    p: &[f64],
    candidates: &[Observation],
    chosen: &[usize],
    config: &CalibrationConfig,
) -> Result<f64, CalibrationError> {
    let data_only = without_priors(config);
    let (_, all, analysis) = analysed_from(model, candidates.into(), &data_only, p, None, false)?;
    let blocks: Vec<DMatrix<f64>> = all
        .offsets
        .windows(2)
        .map(|w| all.jacobian.rows(w[0], w[1] - w[0]).into_owned())
        .collect();
    Ok(Problem::observability_of(
        &blocks,
        chosen,
        &analysis.identified,
    ))
}
