//! One identification problem: validation of the observations and the configuration, and the
//! whitened output-error residuals and Jacobian at a parameter set (shared by
//! [`identify`](super::identify()) and [`select_poses`](super::select_poses)).

use nalgebra::{DMatrix, DVector};

use super::config::CalibrationConfig;
use super::error::CalibrationError;
use super::identifiability::{IdentifiabilityReport, analyse, conditioning};
use super::model::{CalibrationModel, Linearisation, SensorSpec};
use super::observation::{Distance, Measurements, Observation};
use super::residuals::{ResidualKind, ResidualSummary};
use super::validation::{check_config, check_distance, check_observation, priors};
use crate::error::Error;

/// Columns `cols` of `jacobian`, column `c` divided by `scales[c]`.
pub(crate) fn scaled_columns(
    jacobian: &DMatrix<f64>,
    cols: &[usize],
    scales: &[f64],
) -> DMatrix<f64> {
    let mut a = jacobian.select_columns(cols);
    for (c, mut column) in a.column_iter_mut().enumerate() {
        column /= scales[c];
    }
    a
}

/// Which kind a raw residual is: pose translation, pose rotation, sensor `k`, a distance, or
/// the prior of a slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    Translation,
    Rotation,
    Sensor(usize),
    Distance,
    Prior,
}

/// Whitened residuals and Jacobian (all `P` slots) of every measurement at one parameter
/// set: the observations' blocks, then one row per distance (the data rows), then one row per
/// slot with a prior.
pub(crate) struct Evaluation {
    /// Whitened residuals (`M`).
    pub residual: DVector<f64>,
    /// Whitened Jacobian (`M x P`).
    pub jacobian: DMatrix<f64>,
    /// Unweighted residuals and their kinds (`M`).
    pub raw: Vec<(Kind, f64)>,
    /// The first row of each observation's block (`observations + 1` entries).
    pub offsets: Vec<usize>,
    /// Rows that are measurements (the rest are priors).
    pub data_rows: usize,
    /// FKM pose of each observation.
    pub poses: Vec<Vec<f64>>,
    /// `dx/dp` (`N x P`) of each observation at its pose.
    pub sensitivities: Vec<DMatrix<f64>>,
}

impl Evaluation {
    pub(crate) fn cost(&self) -> f64 {
        self.residual.norm_squared()
    }

    /// The whitened Jacobian rows of the measurements alone (`data_rows x P`).
    pub(crate) fn data_jacobian(&self) -> DMatrix<f64> {
        self.jacobian.rows(0, self.data_rows).into_owned()
    }
}

/// The analysis of the first evaluation, with the column scales and identified slots.
pub(crate) struct Analysis {
    pub report: IdentifiabilityReport,
    /// Slot indices solved for.
    pub identified: Vec<usize>,
    /// Column norm of each identified slot's whitened Jacobian column at the start.
    pub scales: Vec<f64>,
}

/// One identification problem: the model, the validated observations and the configuration.
pub(crate) struct Problem<'a> {
    pub model: &'a dyn CalibrationModel,
    pub observations: &'a [Observation],
    pub distances: &'a [Distance],
    pub config: &'a CalibrationConfig,
    pose_names: Vec<String>,
    pose_is_angle: Vec<bool>,
    sensors: Vec<SensorSpec>,
    pub param_names: Vec<String>,
    /// Slots analysed (not fixed by the configuration).
    pub free: Vec<usize>,
    /// FKM starting poses of the first evaluation, when known better than the measured
    /// coordinates tell (the held-out check's folds start from the whole data's poses).
    pub starts: Option<Vec<Vec<f64>>>,
    /// `(mean, sigma)` of the prior of each slot (`P`; `None`: no prior, or fixed).
    pub prior: Vec<Option<(f64, f64)>>,
    /// The pose coordinates that are translations (a distance's coordinates).
    translations: Vec<usize>,
}

impl<'a> Problem<'a> {
    /// Validate everything that does not need the model evaluated, and that the data (with
    /// the priors) are at least as many values as the slots to identify.
    pub fn new(
        model: &'a dyn CalibrationModel,
        data: Measurements<'a>,
        config: &'a CalibrationConfig,
    ) -> Result<Self, CalibrationError> {
        let problem = Self::unchecked_count(model, data, config)?;
        let measured = data.measured_count();
        let priors = problem.prior.iter().flatten().count();
        if data.observations.is_empty() || measured + priors < problem.free.len() {
            return Err(CalibrationError::TooFewObservations {
                observations: data.observations.len(),
                measured,
                parameters: problem.free.len(),
            });
        }
        Ok(problem)
    }

    /// [`new`](Self::new) without the count of values (to evaluate residuals only).
    pub fn unchecked_count(
        model: &'a dyn CalibrationModel,
        data: Measurements<'a>,
        config: &'a CalibrationConfig,
    ) -> Result<Self, CalibrationError> {
        let observations = data.observations;
        let pose_names = model.pose_names();
        let joint_names = model.joint_names();
        let sensors = model.sensors();
        let param_names = model.param_names();
        let n = pose_names.len();
        let mut fixed = Vec::new();
        for name in &config.fixed {
            match param_names.iter().position(|p| p == name) {
                Some(s) => fixed.push(s),
                None => return Err(CalibrationError::UnknownParameter { name: name.clone() }),
            }
        }
        let free: Vec<usize> = (0..param_names.len())
            .filter(|s| !fixed.contains(s))
            .collect();
        check_config(config, n, &joint_names)?;
        for (o, obs) in observations.iter().enumerate() {
            check_observation(o, obs, &joint_names, &pose_names, &sensors)?;
        }
        for (d, distance) in data.distances.iter().enumerate() {
            check_distance(d, distance, observations.len())?;
        }
        let prior = if config.priors {
            priors(model, &param_names, &free)?
        } else {
            vec![None; param_names.len()]
        };
        let pose_is_angle = model.pose_is_angle();
        let translations = (0..pose_names.len())
            .filter(|&j| !pose_is_angle.get(j).copied().unwrap_or(false))
            .collect();
        Ok(Self {
            model,
            observations,
            distances: data.distances,
            translations,
            config,
            prior,
            pose_is_angle,
            pose_names,
            sensors,
            param_names,
            free,
            starts: None,
        })
    }

    /// `start` must have one finite value per slot.
    pub fn check_start(&self, start: &[f64]) -> Result<(), CalibrationError> {
        if start.len() != self.param_names.len() {
            return Err(CalibrationError::Length {
                observation: None,
                what: "start",
                expected: self.param_names.len(),
                found: start.len(),
            });
        }
        if let Some(s) = start.iter().position(|v| !v.is_finite()) {
            return Err(CalibrationError::NonFinite {
                observation: None,
                what: format!("start {}", self.param_names[s]),
            });
        }
        Ok(())
    }

    /// FKM starting poses: the measured coordinates, the rest from the previous observation
    /// (the configured start pose for the first).
    pub fn initial_starts(&self) -> Vec<Vec<f64>> {
        if let Some(starts) = &self.starts {
            return starts.clone();
        }
        let n = self.pose_names.len();
        let mut previous: Vec<f64> = if self.config.start_pose.len() == n {
            self.config.start_pose.clone()
        } else {
            vec![0.0; n]
        };
        let mut starts = Vec::with_capacity(self.observations.len());
        for obs in self.observations {
            let x: Vec<f64> = (0..n)
                .map(|j| {
                    obs.pose
                        .get(j)
                        .copied()
                        .flatten()
                        .map_or(previous[j], |m| m.value)
                })
                .collect();
            previous.clone_from(&x);
            starts.push(x);
        }
        starts
    }

    /// Residuals and Jacobians at `p`, each observation's FKM started at `starts[o]`.
    pub fn evaluate(&self, p: &[f64], starts: &[Vec<f64>]) -> Result<Evaluation, CalibrationError> {
        self.evaluate_from(p, starts, false)
    }

    /// The first evaluation: as [`evaluate`](Self::evaluate) from
    /// [`initial_starts`](Self::initial_starts), with each unmeasured pose coordinate started
    /// from the previous observation's FKM solution (observations taken along a path are
    /// then started close to their pose).
    pub fn evaluate_first(&self, p: &[f64]) -> Result<Evaluation, CalibrationError> {
        self.evaluate_from(p, &self.initial_starts(), true)
    }

    fn evaluate_from(
        &self,
        p: &[f64],
        starts: &[Vec<f64>],
        chain_unmeasured: bool,
    ) -> Result<Evaluation, CalibrationError> {
        let slots = self.param_names.len();
        let mut residual = Vec::new();
        let mut rows: Vec<f64> = Vec::new(); // row-major M x P
        let mut raw = Vec::new();
        let mut offsets = vec![0];
        let mut poses: Vec<Vec<f64>> = Vec::with_capacity(self.observations.len());
        let mut sensitivities = Vec::with_capacity(self.observations.len());
        for (o, obs) in self.observations.iter().enumerate() {
            let mut start = starts.get(o).cloned().unwrap_or_default();
            if chain_unmeasured
                && self.starts.is_none()
                && let Some(previous) = poses.last()
            {
                for (j, value) in start.iter_mut().enumerate() {
                    if obs.pose.get(j).copied().flatten().is_none() {
                        *value = previous.get(j).copied().unwrap_or(*value);
                    }
                }
            }
            let x = self.model.fkm(p, &obs.q, &start).map_err(|cause| {
                CalibrationError::Unreachable {
                    observation: o,
                    cause,
                }
            })?;
            let block = self.observation_block(o, obs, p, &x)?;
            residual.extend(block.residual.iter());
            rows.extend(block.jacobian.transpose().iter());
            raw.extend(block.raw);
            offsets.push(residual.len());
            poses.push(x);
            sensitivities.push(block.dxdp);
        }
        for distance in self.distances {
            let (e, sigma, row) = self.distance_row(distance, &poses, &sensitivities);
            residual.push(e / sigma);
            rows.extend(row.iter().map(|v| v / sigma));
            raw.push((Kind::Distance, e));
        }
        let data_rows = residual.len();
        for (slot, prior) in self.prior.iter().enumerate() {
            let Some((mean, sigma)) = prior else { continue };
            let e = p[slot] - mean;
            residual.push(e / sigma);
            rows.extend((0..slots).map(|c| if c == slot { 1.0 / sigma } else { 0.0 }));
            raw.push((Kind::Prior, e));
        }
        let m = residual.len();
        Ok(Evaluation {
            residual: DVector::from_vec(residual),
            jacobian: DMatrix::from_row_slice(m, slots, &rows),
            raw,
            offsets,
            data_rows,
            poses,
            sensitivities,
        })
    }

    /// The pose coordinate names.
    pub fn pose_names(&self) -> &[String] {
        &self.pose_names
    }

    /// Which pose coordinates are angles.
    pub fn pose_angles(&self) -> &[bool] {
        &self.pose_is_angle
    }

    /// The pose coordinates that are translations (the distance's coordinates).
    pub fn translations(&self) -> &[usize] {
        &self.translations
    }

    /// One distance's residual (model minus measured, m), sigma and unweighted Jacobian row
    /// (`P`): `e = |t_a - t_b| - d`, `de/dp = u^T (dt_a/dp - dt_b/dp)` with `u` the unit vector
    /// from `b` to `a` (zero when the two coincide).
    fn distance_row(
        &self,
        d: &Distance,
        poses: &[Vec<f64>],
        sensitivities: &[DMatrix<f64>],
    ) -> (f64, f64, Vec<f64>) {
        let slots = self.param_names.len();
        let sigma = d.sigma.unwrap_or(self.config.distance_sigma);
        let t = &self.translations;
        let (Some(xa), Some(xb), Some(sa), Some(sb)) = (
            poses.get(d.a),
            poses.get(d.b),
            sensitivities.get(d.a),
            sensitivities.get(d.b),
        ) else {
            return (0.0, sigma, vec![0.0; slots]);
        };
        let delta: Vec<f64> = t.iter().map(|&j| xa[j] - xb[j]).collect();
        let length = delta.iter().map(|v| v * v).sum::<f64>().sqrt();
        let mut row = vec![0.0; slots];
        if length > 0.0 {
            for (k, &j) in t.iter().enumerate() {
                let u = delta[k] / length;
                for (c, value) in row.iter_mut().enumerate() {
                    *value += u * (sa[(j, c)] - sb[(j, c)]);
                }
            }
        }
        (length - d.value, sigma, row)
    }

    /// The whitened residuals and Jacobian of one observation at its FKM pose `x`.
    pub fn observation_block(
        &self,
        o: usize,
        obs: &Observation,
        p: &[f64],
        x: &[f64],
    ) -> Result<Block, CalibrationError> {
        let model_err = |cause| CalibrationError::Model {
            observation: o,
            cause,
        };
        let lin = self.model.linearise(p, x, &obs.q).map_err(model_err)?;
        self.check_dimensions(x, &lin).map_err(model_err)?;
        let lu = lin.jx.clone().lu();
        let singular = || CalibrationError::Unreachable {
            observation: o,
            cause: Error::Singular {
                condition: f64::INFINITY,
            },
        };
        let dxdp = -lu.solve(&lin.fp).ok_or_else(singular)?;
        let j = lu.solve(&lin.jq).ok_or_else(singular)?;
        let slots = self.param_names.len();
        let n = self.pose_names.len();
        let mut values = Vec::new();
        let mut sigmas = Vec::new();
        let mut a_rows: Vec<DMatrix<f64>> = Vec::new();
        let mut g_rows: Vec<DMatrix<f64>> = Vec::new();
        let mut raw = Vec::new();
        for (jdx, measured) in obs.pose.iter().enumerate() {
            let Some(m) = measured else { continue };
            let angle = self.pose_is_angle.get(jdx).copied().unwrap_or(false);
            let mut e = x[jdx] - m.value;
            if angle {
                e = wrap_angle(e);
            }
            let default = if angle {
                self.config.rotation_sigma
            } else {
                self.config.translation_sigma
            };
            values.push(e);
            sigmas.push(m.sigma.unwrap_or(default));
            a_rows.push(dxdp.rows(jdx, 1).into_owned());
            g_rows.push(j.rows(jdx, 1).into_owned());
            raw.push((
                if angle {
                    Kind::Rotation
                } else {
                    Kind::Translation
                },
                e,
            ));
        }
        for (k, measured) in obs.readings.iter().enumerate() {
            let Some(m) = measured else { continue };
            let Some(sensor) = self.sensors.get(k) else {
                continue;
            };
            let e = lin.h[k] - m.value / sensor.ratio;
            let sigma = m.sigma.unwrap_or(sensor.resolution / 12f64.sqrt()) / sensor.ratio.abs();
            values.push(e);
            sigmas.push(sigma);
            let hx = lin.hx.rows(k, 1);
            a_rows.push(lin.hp.rows(k, 1) + hx * &dxdp);
            g_rows.push(hx * &j + lin.hq.rows(k, 1));
            raw.push((Kind::Sensor(k), e));
        }
        let count = values.len();
        let a = stack(&a_rows, slots);
        let e = DVector::from_vec(values);
        let motor: Vec<f64> = self.config.motor_sigma.clone();
        let (residual, jacobian) = if motor.iter().all(|s| *s == 0.0) {
            let w = DVector::from_fn(count, |i, _| 1.0 / sigmas[i]);
            (
                e.component_mul(&w),
                DMatrix::from_fn(count, slots, |i, c| a[(i, c)] * w[i]),
            )
        } else {
            // Covariance of this observation's residuals: measurement noise plus the motor
            // noise through the residuals' motor sensitivity G.
            let g = stack(&g_rows, n);
            let sq = DMatrix::from_fn(n, n, |i, c| if i == c { motor[i] * motor[i] } else { 0.0 });
            let mut cov = &g * sq * g.transpose();
            for (i, s) in sigmas.iter().enumerate() {
                cov[(i, i)] += s * s;
            }
            let chol = cov.cholesky().ok_or_else(|| {
                model_err(Error::Singular {
                    condition: f64::INFINITY,
                })
            })?;
            let l = chol.l();
            let solve = |b: &DMatrix<f64>| l.solve_lower_triangular(b);
            let wr = solve(&DMatrix::from_column_slice(count, 1, e.as_slice()));
            let wa = solve(&a);
            match (wr, wa) {
                (Some(wr), Some(wa)) => (DVector::from_column_slice(wr.as_slice()), wa),
                _ => {
                    return Err(model_err(Error::Singular {
                        condition: f64::INFINITY,
                    }));
                }
            }
        };
        if !residual
            .iter()
            .chain(jacobian.iter())
            .all(|v| v.is_finite())
        {
            return Err(model_err(Error::NonFinite { what: "result" }));
        }
        Ok(Block {
            residual,
            jacobian,
            raw,
            dxdp,
        })
    }

    /// A model's FKM pose and linearisation must have the sizes its names announce (a
    /// hand-written [`CalibrationModel`] could get them wrong).
    fn check_dimensions(&self, x: &[f64], lin: &Linearisation) -> Result<(), Error> {
        let (n, r, slots) = (
            self.pose_names.len(),
            self.sensors.len(),
            self.param_names.len(),
        );
        let shapes = [
            ("fkm pose", (x.len(), 1), (n, 1)),
            ("f", lin.f.shape(), (n, 1)),
            ("jx", lin.jx.shape(), (n, n)),
            ("jq", lin.jq.shape(), (n, n)),
            ("fp", lin.fp.shape(), (n, slots)),
            ("h", lin.h.shape(), (r, 1)),
            ("hx", lin.hx.shape(), (r, n)),
            ("hq", lin.hq.shape(), (r, n)),
            ("hp", lin.hp.shape(), (r, slots)),
        ];
        for (what, found, expected) in shapes {
            if found != expected {
                return Err(Error::Length {
                    what,
                    expected: expected.0 * expected.1,
                    found: found.0 * found.1,
                });
            }
        }
        Ok(())
    }

    /// Column scales, the identifiability report and the identified slots of `first`.
    pub fn analyse(&self, first: &Evaluation) -> Result<Analysis, CalibrationError> {
        let names: Vec<String> = self
            .free
            .iter()
            .map(|&s| self.param_names[s].clone())
            .collect();
        let norms: Vec<f64> = self
            .free
            .iter()
            .map(|&s| first.jacobian.column(s).norm())
            .collect();
        let unit: Vec<f64> = norms
            .iter()
            .map(|&v| if v > 0.0 { v } else { 1.0 })
            .collect();
        let a = scaled_columns(&first.jacobian, &self.free, &unit);
        let (mut report, identified) = analyse(&a, &norms, &names, self.config.rank_tolerance);
        report.residuals = first.data_rows;
        report.fixed = self
            .config
            .fixed
            .iter()
            .filter(|n| self.param_names.contains(n))
            .cloned()
            .collect();
        let max_held = self.config.max_held.unwrap_or(self.free.len() / 2);
        if report.rank == 0 || report.held.len() > max_held {
            return Err(CalibrationError::RankDeficient {
                rank: report.rank,
                parameters: self.free.len(),
                held: report.held.clone(),
            });
        }
        let scales = identified.iter().map(|&c| unit[c]).collect();
        let identified: Vec<usize> = identified.iter().map(|&c| self.free[c]).collect();
        Ok(Analysis {
            report,
            identified,
            scales,
        })
    }

    /// Standard deviations of the `solved` slots from the whitened Jacobian at `at`.
    pub(crate) fn sigma(&self, at: &Evaluation, solved: &[usize]) -> Vec<f64> {
        let mut sigma = vec![f64::NAN; self.param_names.len()];
        let norms: Vec<f64> = solved
            .iter()
            .map(|&s| at.jacobian.column(s).norm().max(f64::MIN_POSITIVE))
            .collect();
        let a = scaled_columns(&at.jacobian, solved, &norms);
        let svd = a.svd(false, true);
        if let Some(vt) = &svd.v_t {
            for (c, &slot) in solved.iter().enumerate() {
                let mut var = 0.0;
                for (i, s) in svd.singular_values.iter().enumerate() {
                    var += (vt[(i, c)] / s).powi(2);
                }
                sigma[slot] = var.sqrt() / norms[c];
            }
        }
        sigma
    }

    /// Residual rms by kind.
    pub fn summary(&self, at: &Evaluation) -> ResidualSummary {
        let mut kinds = Vec::new();
        let mut push = |name: String, unit: String, kind: Kind| {
            let values: Vec<f64> = at
                .raw
                .iter()
                .filter(|(k, _)| *k == kind)
                .map(|(_, v)| *v)
                .collect();
            if !values.is_empty() {
                let rms = (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt();
                kinds.push(ResidualKind {
                    name,
                    unit,
                    rms,
                    count: values.len(),
                });
            }
        };
        push("pose translation".into(), "m".into(), Kind::Translation);
        push("pose rotation".into(), "rad".into(), Kind::Rotation);
        push("distance".into(), "m".into(), Kind::Distance);
        for (k, s) in self.sensors.iter().enumerate() {
            push(
                format!("sensor {}", s.name),
                s.unit.clone(),
                Kind::Sensor(k),
            );
        }
        let count = at.data_rows;
        let weighted_rms = if count == 0 {
            0.0
        } else {
            (at.residual.rows(0, count).norm_squared() / count as f64).sqrt()
        };
        ResidualSummary {
            kinds,
            weighted_rms,
            count,
        }
    }

    /// O1 of the whitened Jacobian rows of `chosen` blocks of `blocks`, columns `cols`, scaled.
    pub fn observability_of(blocks: &[DMatrix<f64>], chosen: &[usize], cols: &[usize]) -> f64 {
        let rows: Vec<&DMatrix<f64>> = chosen.iter().filter_map(|&i| blocks.get(i)).collect();
        let m: usize = rows.iter().map(|b| b.nrows()).sum();
        let p = rows.first().map_or(0, |b| b.ncols());
        let mut a = DMatrix::zeros(m, p);
        let mut at = 0;
        for b in rows {
            a.rows_mut(at, b.nrows()).copy_from(b);
            at += b.nrows();
        }
        let norms: Vec<f64> = cols
            .iter()
            .map(|&c| a.column(c).norm().max(f64::MIN_POSITIVE))
            .collect();
        let scaled = scaled_columns(&a, cols, &norms);
        let all: Vec<usize> = (0..cols.len()).collect();
        conditioning(&scaled, &all).1
    }
}

/// One observation's whitened rows.
pub(crate) struct Block {
    pub residual: DVector<f64>,
    pub jacobian: DMatrix<f64>,
    pub raw: Vec<(Kind, f64)>,
    /// `dx/dp` (`N x P`) at the observation's pose.
    pub dxdp: DMatrix<f64>,
}

/// Rows (each `1 x cols`) stacked.
fn stack(rows: &[DMatrix<f64>], cols: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), cols, |i, c| rows[i][(0, c)])
}

/// An angle difference in `(-pi, pi]`.
fn wrap_angle(e: f64) -> f64 {
    let tau = core::f64::consts::TAU;
    let w = e - tau * (e / tau).round();
    if w <= -core::f64::consts::PI {
        w + tau
    } else {
        w
    }
}
