//! Beyond the paper: calibration from the model. A simulated measurement campaign on the
//! erroneous robot (poses chosen by [`pkm::calibration::select_poses`] from a candidate set of
//! the Table 2 workspace), identification of the parameters with [`pkm::calibration::identify()`],
//! then the accuracy experiment of Table 3 with the identified parameters in the controllers.
//!
//! Three measurement sources, each a [`Source`]:
//! - an external tracker measuring x, y, z and theta (noise as [`Measurement`]);
//! - self-calibration from `h4_rich`'s redundant readings alone (gripper and three telemeters);
//! - self-calibration from H4's gripper encoder alone.
//!
//! Motor encoders and redundant sensors are quantised as in the plant
//! ([`SensorModel::QUANTISED`]); the robot is held at the commanded (quantised) motor positions,
//! as a joint servo on its encoders does.

use crate::equilibrium::{Law, real_state};
use crate::errors::ErrorDraw;
use crate::experiment::{Measurement, accuracy, h4_estimators};
use crate::plant::{SensorModel, quantise};
use crate::progress::Progress;
use crate::rng::Rng;
use crate::stats::Table3;
use nalgebra::SVector;
use pkm::ParallelRobot;
use pkm::calibration::{
    Calibration, CalibrationConfig, CalibrationError, Measured, Observation, RobotModel, identify,
    select_poses,
};
use pkm::fkm::RedundantFkmConfig;
use pkm::robots::{h4, h4_rich};
use rayon::prelude::*;

/// What a campaign measures at each pose.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// An external tracker: x, y, z and theta.
    Tracker,
    /// The robot's redundant readings alone (no external instrument).
    Readings,
}

/// The laws compared after calibration.
pub const LAWS: [Law; 2] = [Law::Joint, Law::Redundant];

/// Settings of the study.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StudyConfig {
    /// Candidate poses drawn uniformly in the Table 2 box.
    pub candidates: usize,
    /// Poses measured (chosen among the candidates).
    pub poses: usize,
    /// Tracker noise.
    pub measurement: Measurement,
    /// Encoder quantisation.
    pub sensors: SensorModel,
}

impl Default for StudyConfig {
    /// 400 candidates, 50 measured poses, the report's tracker noise, quantised encoders.
    fn default() -> Self {
        Self {
            candidates: 400,
            poses: 50,
            measurement: Measurement::default(),
            sensors: SensorModel::QUANTISED,
        }
    }
}

/// Candidate calibration poses, uniform in the Table 2 box (x, y in +-100 mm, z in -450..-350 mm,
/// theta in +-30 deg).
pub fn candidate_poses(count: usize, rng: &mut Rng) -> Vec<SVector<f64, 4>> {
    (0..count)
        .map(|_| {
            SVector::<f64, 4>::new(
                rng.uniform(-0.1, 0.1),
                rng.uniform(-0.1, 0.1),
                rng.uniform(-0.45, -0.35),
                rng.uniform(-30f64.to_radians(), 30f64.to_radians()),
            )
        })
        .collect()
}

/// The calibration settings of the study: motor quantisation as motor noise, the tracker's
/// noise, the FKM started at the centre of the Table 2 workspace.
pub fn calibration_config(config: &StudyConfig) -> CalibrationConfig {
    let motor_sigma = config.sensors.motor_resolution / 12f64.sqrt();
    CalibrationConfig {
        translation_sigma: config.measurement.position_sigma,
        rotation_sigma: config.measurement.angle_sigma,
        motor_sigma: if motor_sigma > 0.0 {
            vec![motor_sigma; 4]
        } else {
            Vec::new()
        },
        start_pose: vec![0.0, 0.0, -0.4, 0.0],
        ..CalibrationConfig::default()
    }
}

/// What would be measured at each commanded pose (values are the nominal predictions: only the
/// pattern of measured entries matters for the pose selection).
fn planned<Rb: ParallelRobot<f64, 4, R>, const R: usize>(
    nominal: &Rb::Params,
    poses: &[SVector<f64, 4>],
    source: Source,
) -> Vec<Observation> {
    poses
        .iter()
        .filter_map(|x| {
            let q = Rb::ikm(nominal, x).ok()?;
            let mut o = Observation::motors(q.as_slice().to_vec(), 4, R);
            match source {
                Source::Tracker => {
                    for (j, m) in o.pose.iter_mut().enumerate() {
                        *m = Some(Measured::new(x[j]));
                    }
                }
                Source::Readings => {
                    let r = Rb::rkm(nominal, x, &q);
                    for (k, m) in o.readings.iter_mut().enumerate() {
                        *m = Some(Measured::new(r[k]));
                    }
                }
            }
            Some(o)
        })
        .collect()
}

/// Why a calibration of the study failed; `robot` is the model's name.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StudyError {
    /// The pose selection.
    #[error("{robot}: pose selection: {source}")]
    PoseSelection {
        /// The model.
        robot: &'static str,
        /// The selection's error.
        source: CalibrationError,
    },
    /// Measuring the real robot at a pose.
    #[error("{robot}: calibration pose {pose}: {source}")]
    Measurement {
        /// The model.
        robot: &'static str,
        /// Index into the chosen poses.
        pose: usize,
        /// The IKM's or the real robot's error.
        source: pkm::Error,
    },
    /// The identification.
    #[error("{robot}: identification: {source}")]
    Identification {
        /// The model.
        robot: &'static str,
        /// The identification's error.
        source: CalibrationError,
    },
    /// The identified parameter vector.
    #[error("{robot}: identified parameters: {source}")]
    IdentifiedParameters {
        /// The model.
        robot: &'static str,
        /// Its error.
        source: pkm::Error,
    },
}

/// The `config.poses` candidates that [`select_poses`] picks for `source` at the nominal
/// parameters (chosen once, before the robot is measured).
///
/// # Errors
/// [`StudyError::PoseSelection`].
pub fn choose_poses<Rb: ParallelRobot<f64, 4, R>, const R: usize>(
    candidates: &[SVector<f64, 4>],
    source: Source,
    config: &StudyConfig,
) -> Result<Vec<SVector<f64, 4>>, StudyError> {
    let nominal = Rb::nominal();
    let reachable: Vec<SVector<f64, 4>> = candidates
        .iter()
        .copied()
        .filter(|x| Rb::ikm(&nominal, x).is_ok())
        .collect();
    let plan = planned::<Rb, R>(&nominal, &reachable, source);
    let model = RobotModel::<Rb, 4, R>::new();
    let chosen = select_poses(
        &model,
        &RobotModel::<Rb, 4, R>::slots(&nominal),
        &plan,
        config.poses,
        &calibration_config(config),
    )
    .map_err(|source| StudyError::PoseSelection {
        robot: Rb::NAME,
        source,
    })?;
    Ok(chosen.into_iter().map(|i| reachable[i]).collect())
}

/// Measure the real robot at `poses`: motors commanded by the nominal IKM and read quantised,
/// the robot at those motors (true pose from the real FKM), then the tracker (with noise) or the
/// quantised redundant readings.
///
/// # Errors
/// A message when the real robot cannot be put at a pose.
pub fn measure<Rb: ParallelRobot<f64, 4, R>, const R: usize>(
    real: &Rb::Params,
    poses: &[SVector<f64, 4>],
    source: Source,
    config: &StudyConfig,
    rng: &mut Rng,
) -> Result<Vec<Observation>, StudyError> {
    let nominal = Rb::nominal();
    let m = config.measurement;
    let mut out = Vec::with_capacity(poses.len());
    for (i, x_c) in poses.iter().enumerate() {
        let fail = |source| StudyError::Measurement {
            robot: Rb::NAME,
            pose: i,
            source,
        };
        let q_cmd = Rb::ikm(&nominal, x_c).map_err(fail)?;
        let q = q_cmd.map(|v| quantise(v, config.sensors.motor_resolution));
        let (x, r) = real_state::<Rb, 4, R>(real, &q, x_c).map_err(fail)?;
        let mut o = Observation::motors(q.as_slice().to_vec(), 4, R);
        match source {
            Source::Tracker => {
                for (j, slot) in o.pose.iter_mut().enumerate() {
                    let sigma = if Rb::POSE_IS_ANGLE[j] {
                        m.angle_sigma
                    } else {
                        m.position_sigma
                    };
                    *slot = Some(Measured::new(x[j] + sigma * rng.normal()));
                }
            }
            Source::Readings => {
                for (k, slot) in o.readings.iter_mut().enumerate() {
                    let step = if config.sensors.quantise_redundant {
                        Rb::SENSORS[k].resolution
                    } else {
                        0.0
                    };
                    *slot = Some(Measured::new(quantise(r[k], step)));
                }
            }
        }
        out.push(o);
    }
    Ok(out)
}

/// One calibration of one robot and what it gives.
#[derive(Clone, Debug)]
pub struct Calibrated {
    /// The identification (report, residuals, parameters).
    pub calibration: Calibration,
    /// Table 3 of each law of [`LAWS`] with the identified parameters.
    pub tables: [Table3; 2],
    /// Locations whose equilibrium converged, per law (the others failed).
    pub converged: [usize; 2],
}

/// Calibrate the robot `real` (of model `Rb`) from a campaign at `poses`, then run the Table 3
/// experiment on `grid` with the identified parameters.
///
/// # Errors
/// A message when the campaign or the identification fails.
#[allow(clippy::too_many_arguments)]
pub fn calibrate_and_evaluate<Rb: ParallelRobot<f64, 4, R>, const R: usize>(
    real: &Rb::Params,
    poses: &[SVector<f64, 4>],
    source: Source,
    grid: &[SVector<f64, 4>],
    estimator: &RedundantFkmConfig<f64, 4, R>,
    config: &StudyConfig,
    rng: &mut Rng,
) -> Result<Calibrated, StudyError>
where
    Rb::Params: Sync,
{
    let nominal = Rb::nominal();
    let observations = measure::<Rb, R>(real, poses, source, config, rng)?;
    let model = RobotModel::<Rb, 4, R>::new();
    let calibration = identify(
        &model,
        &RobotModel::<Rb, 4, R>::slots(&nominal),
        &observations,
        &calibration_config(config),
    )
    .map_err(|source| StudyError::Identification {
        robot: Rb::NAME,
        source,
    })?;
    let identified = RobotModel::<Rb, 4, R>::params(&calibration.params).map_err(|source| {
        StudyError::IdentifiedParameters {
            robot: Rb::NAME,
            source,
        }
    })?;
    let acc = accuracy::<Rb, R>(
        &identified,
        real,
        grid,
        &LAWS,
        estimator,
        &config.measurement,
        rng,
    );
    Ok(Calibrated {
        calibration,
        tables: [acc[0].table, acc[1].table],
        converged: [acc[0].errors.len(), acc[1].errors.len()],
    })
}

/// The poses each source measures, chosen once.
#[derive(Clone, Debug)]
pub struct Plan {
    /// H4 with the tracker.
    pub tracker: Vec<SVector<f64, 4>>,
    /// `h4_rich`'s readings alone.
    pub rich: Vec<SVector<f64, 4>>,
    /// H4's gripper alone.
    pub gripper: Vec<SVector<f64, 4>>,
}

/// Results of the three sources on one robot (an error message where a source failed).
#[derive(Clone, Debug)]
pub struct DrawResult {
    /// Tracker calibration (H4 model).
    pub tracker: Result<Calibrated, StudyError>,
    /// Self-calibration from `h4_rich`'s readings.
    pub rich: Result<Calibrated, StudyError>,
    /// Self-calibration from H4's gripper.
    pub gripper: Result<Calibrated, StudyError>,
}

/// The three calibrations of one error draw `k`, with its own noise stream.
#[allow(clippy::too_many_arguments)]
pub fn study_draw<A, B>(
    draw: &ErrorDraw,
    plan: &Plan,
    grid: &[SVector<f64, 4>],
    estimator: &RedundantFkmConfig<f64, 4, 1>,
    estimator_rich: &RedundantFkmConfig<f64, 4, 4>,
    config: &StudyConfig,
    seed: u64,
) -> DrawResult
where
    A: ParallelRobot<f64, 4, 1>,
    B: ParallelRobot<f64, 4, 4>,
    A::Params: Sync,
    B::Params: Sync,
{
    let real = draw.apply::<A, 4, 1>(&A::nominal());
    let real_rich = draw.apply::<B, 4, 4>(&B::nominal());
    let mut rng = Rng::new(seed);
    let tracker = calibrate_and_evaluate::<A, 1>(
        &real,
        &plan.tracker,
        Source::Tracker,
        grid,
        estimator,
        config,
        &mut rng,
    );
    let rich = calibrate_and_evaluate::<B, 4>(
        &real_rich,
        &plan.rich,
        Source::Readings,
        grid,
        estimator_rich,
        config,
        &mut rng,
    );
    let gripper = calibrate_and_evaluate::<A, 1>(
        &real,
        &plan.gripper,
        Source::Readings,
        grid,
        estimator,
        config,
        &mut rng,
    );
    DrawResult {
        tracker,
        rich,
        gripper,
    }
}

/// The main job's study: [`run_study`] of `h4` and `h4_rich` with the report's estimators
/// ([`h4_estimators`]).
///
/// # Errors
/// As [`run_study`].
pub fn run_h4_study(
    draws: &[ErrorDraw],
    grid: &[SVector<f64, 4>],
    config: &StudyConfig,
    seed: u64,
    progress: &Progress,
) -> Result<(Plan, Vec<DrawResult>), StudyError> {
    let (estimator, estimator_rich) = h4_estimators();
    run_study::<h4::Robot, h4_rich::Robot>(
        draws,
        grid,
        &estimator,
        &estimator_rich,
        config,
        seed,
        progress,
    )
}

/// Root mean square of the theta error (deg) of a [`Table3`] over `count` locations.
pub fn theta_rms(t: &Table3, count: usize) -> f64 {
    (t.rows[3].sum_sq / count.max(1) as f64).sqrt()
}

/// The whole study: candidates and pose choice (once, at the nominal model), then the three
/// calibrations of every draw (`h4`-shaped model `A` with one sensor, its `h4_rich` variant `B`
/// with four), the draws in parallel, ticking `progress` after each.
///
/// # Errors
/// [`StudyError::PoseSelection`] when the pose selection fails (a failed calibration of one draw is kept in its
/// [`DrawResult`]).
#[allow(clippy::too_many_arguments)]
pub fn run_study<A, B>(
    draws: &[ErrorDraw],
    grid: &[SVector<f64, 4>],
    estimator: &RedundantFkmConfig<f64, 4, 1>,
    estimator_rich: &RedundantFkmConfig<f64, 4, 4>,
    config: &StudyConfig,
    seed: u64,
    progress: &Progress,
) -> Result<(Plan, Vec<DrawResult>), StudyError>
where
    A: ParallelRobot<f64, 4, 1>,
    B: ParallelRobot<f64, 4, 4>,
    A::Params: Sync,
    B::Params: Sync,
{
    let mut rng = Rng::new(seed ^ 0xca1b_2a7e);
    let candidates = candidate_poses(config.candidates, &mut rng);
    let plan = Plan {
        tracker: choose_poses::<A, 1>(&candidates, Source::Tracker, config)?,
        rich: choose_poses::<B, 4>(&candidates, Source::Readings, config)?,
        gripper: choose_poses::<A, 1>(&candidates, Source::Readings, config)?,
    };
    let results = draws
        .par_iter()
        .enumerate()
        .map(|(k, draw)| {
            let r = study_draw::<A, B>(
                draw,
                &plan,
                grid,
                estimator,
                estimator_rich,
                config,
                seed ^ (0x5eed_ca1b * (k as u64 + 1)),
            );
            progress.tick();
            r
        })
        .collect();
    Ok((plan, results))
}
