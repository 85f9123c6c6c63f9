//! The accuracy experiment for any compiled robot (`pkm-sim reproduce --robot NAME`): a grid of
//! poses around the middle of its workspace, relative geometric errors on every calibratable
//! parameter, and each controller's quasi-static equilibrium, with per-axis statistics.

use crate::equilibrium::{Law, equilibrium};
use crate::errors::ErrorDraw;
use crate::progress::Progress;
use crate::report::{Csv, Report, WriteError, law_row};
use crate::rng::Rng;
use crate::scenario::Timing;
use crate::stats::AxisStats;
use crate::tracking;
use crate::workspace::{grid, home};
use nalgebra::SVector;
use pkm::ParallelRobot;
use pkm::fkm::RedundantFkmConfig;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::time::Instant;

/// Why [`run`] failed; `robot` is the model's name.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The model has no redundant sensor.
    #[error(
        "model `{robot}` declares no redundant sensors: the redundant and Cartesian controllers would equal joint control; add a `sensor` to its model file"
    )]
    NoRedundantSensor {
        /// The model.
        robot: &'static str,
    },
    /// No [`home`] pose.
    #[error("no reachable pose found on the vertical axis of `{robot}`")]
    NoHome {
        /// The model.
        robot: &'static str,
    },
    /// No [`tracking::workspace_move`].
    #[error("no move found in the workspace of `{robot}`")]
    NoMove {
        /// The model.
        robot: &'static str,
    },
    /// The dynamic simulation.
    #[error(transparent)]
    Tracking(#[from] tracking::TrackingError),
    /// The report's files.
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// Every parameter slot scaled by (1 + u), u uniform in [-rel, rel].
pub fn relative_draw<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    rel: f64,
    rng: &mut Rng,
) -> ErrorDraw {
    let nominal = Rb::nominal();
    let errors = Rb::PARAM_NAMES
        .iter()
        .enumerate()
        .filter_map(|(slot, name)| {
            Rb::param(&nominal, slot).map(|v| (name.to_string(), v * rng.uniform(-rel, rel)))
        })
        .collect();
    ErrorDraw { errors }
}

/// Per-axis statistics of one law (errors in mm or deg).
#[derive(Clone, Debug, PartialEq)]
pub struct AxisAccuracy {
    /// The law.
    pub law: Law,
    /// One entry per pose variable.
    pub axes: Vec<AxisStats>,
    /// Norm of the translation errors (mm).
    pub translation_norm: AxisStats,
    /// Equilibria that failed.
    pub failures: usize,
}

/// Each law's resting errors over `grid` on `real`, controllers computing with the nominal model.
pub fn accuracy<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    real: &Rb::Params,
    grid: &[SVector<f64, N>],
    estimator: &RedundantFkmConfig<f64, N, R>,
) -> Vec<AxisAccuracy>
where
    Rb::Params: Sync,
{
    let nominal = Rb::nominal();
    Law::ALL
        .iter()
        .map(|&law| {
            let rests: Vec<_> = grid
                .par_iter()
                .map(|x_d| equilibrium::<Rb, N, R>(law, &nominal, real, x_d, estimator))
                .collect();
            let failures = rests.iter().filter(|r| r.is_err()).count();
            let errs: Vec<SVector<f64, N>> = rests
                .into_iter()
                .zip(grid)
                .filter_map(|(rest, x_d)| rest.ok().map(|rest| rest.x - x_d))
                .collect();
            let scale = |i: usize| {
                if Rb::POSE_IS_ANGLE[i] {
                    180.0 / std::f64::consts::PI
                } else {
                    1e3
                }
            };
            let axes = (0..N)
                .map(|i| AxisStats::of(&errs.iter().map(|e| e[i] * scale(i)).collect::<Vec<_>>()))
                .collect();
            let norm: Vec<f64> = errs
                .iter()
                .map(|e| {
                    1e3 * (0..N)
                        .filter(|&i| !Rb::POSE_IS_ANGLE[i])
                        .map(|i| e[i] * e[i])
                        .sum::<f64>()
                        .sqrt()
                })
                .collect();
            AxisAccuracy {
                law,
                axes,
                translation_norm: AxisStats::of(&norm),
                failures,
            }
        })
        .collect()
}

/// The accuracy experiment for a robot other than H4 (no published reference): a grid around
/// the middle of its workspace, relative errors of 0.1 % on every parameter, each law's
/// equilibria over `draws` error draws; writes `report.md` and a CSV into `out`. With
/// `tracking` (a robot with [`RobotDynamics`](pkm::dynamics::RobotDynamics):
/// `Some(tracking::section::<Rb, N, R>)`), also the dynamic simulation of a move
/// ([`tracking::workspace_move`]) under the PID laws and computed torque, on the ideal robot
/// and on the first error draw.
///
/// # Errors
/// [`RunError`]: the model has no redundant sensor, no reachable pose or move is found, a
/// dynamic run fails or the report cannot be written.
pub fn run<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    out: &std::path::Path,
    seed: u64,
    draws: usize,
    tracking: Option<tracking::Section<Rb::Params, N, R>>,
) -> Result<(), RunError>
where
    Rb::Params: Sync,
{
    if R == 0 {
        return Err(RunError::NoRedundantSensor { robot: Rb::NAME });
    }
    let started = Instant::now();
    let nominal = Rb::nominal();
    let home = home::<Rb, N, R>(&nominal).ok_or(RunError::NoHome { robot: Rb::NAME })?;
    let grid = grid::<Rb, N, R>(&nominal, &home, 5, 625);
    let rel = 1e-3;
    let est = RedundantFkmConfig::quantisation::<Rb>(1e-4).without_chi2_gate();
    let mut rng = Rng::new(seed);
    println!(
        "pkm-sim reproduce --robot {}: {} poses around {:?}, {} error draws",
        Rb::NAME,
        grid.len(),
        home.as_slice(),
        draws
    );
    let mut rep = Report::new(out)?;
    let unit = |i: usize| if Rb::POSE_IS_ANGLE[i] { "deg" } else { "mm" };
    let mut md = format!(
        "# Redundant sensors on `{}`\n\nGenerated by `pkm-sim reproduce --robot {} --seed {} --draws {}`. No published experiment exists for this robot; this is the paper's Table 3 experiment transposed: {} poses (5 values per pose variable, +-50 mm / +-10 deg around the middle of the workspace {:?}, reachable and non-singular ones), each held by each controller on a robot whose every calibratable parameter is off by a uniform relative error of +-{} %, the resting pose from the controllers' quasi-static equilibria. Sensors: {}.\n",
        Rb::NAME,
        Rb::NAME,
        seed,
        draws,
        grid.len(),
        home.as_slice(),
        rel * 100.0,
        Rb::SENSORS
            .iter()
            .map(|s| format!(
                "`{}` (resolution {:e} {}, weight {})",
                s.name, s.resolution, s.unit, s.weight
            ))
            .collect::<Vec<_>>()
            .join(", ")
    );
    // The draws from one stream, in order; then their equilibria in parallel.
    let reals: Vec<Rb::Params> = (0..draws.max(1))
        .map(|_| relative_draw::<Rb, N, R>(rel, &mut rng).apply::<Rb, N, R>(&nominal))
        .collect();
    let progress = Progress::new("monte carlo", reals.len());
    let per_law: Vec<Vec<AxisAccuracy>> = reals
        .par_iter()
        .map(|real| {
            let acc = accuracy::<Rb, N, R>(real, &grid, &est);
            progress.tick();
            acc
        })
        .collect();
    drop(progress);
    let _ = writeln!(
        md,
        "\n## Average of absolute errors, mean ± std over {} draws\n\n| axis | joint | redundant | cartesian |\n|---|---:|---:|---:|",
        per_law.len()
    );
    let mut csv = Csv::new(&["axis", "law", "mean_abs_mean", "mean_abs_std"]);
    for i in 0..=N {
        let label = if i < N {
            format!("{} ({})", Rb::POSE_NAMES[i], unit(i))
        } else {
            "translation norm (mm)".into()
        };
        let row = law_row(&label, |l| {
            let v: Vec<f64> = per_law
                .iter()
                .map(|d| {
                    if i < N {
                        d[l].axes[i].mean_abs
                    } else {
                        d[l].translation_norm.mean_abs
                    }
                })
                .collect();
            let sp = crate::stats::mean_std(&v);
            let (mean, std) = (sp.0.to_string(), sp.1.to_string());
            csv.row([label.as_str(), Law::ALL[l].name(), &mean, &std]);
            sp
        });
        let _ = writeln!(md, "{row}");
    }
    let failures: usize = per_law
        .iter()
        .flat_map(|d| d.iter().map(|a| a.failures))
        .sum();
    let _ = writeln!(md, "\nEquilibria that failed: {failures}.");
    rep.write(&format!("{}_accuracy.csv", Rb::NAME), &csv.finish())?;
    if let Some(section) = tracking {
        md.push_str(&dynamic_section::<Rb, N, R>(
            &mut rep, section, &reals[0], &est,
        )?);
    }
    let _ = writeln!(md, "\nRun time {:.1} s.", started.elapsed().as_secs_f64());
    rep.md(&md);
    rep.finish_and_announce(started)?;
    Ok(())
}

/// The dynamic simulation of `--robot NAME`: `section` on a move inside the workspace
/// ([`tracking::workspace_move`]), the ideal robot and `real`.
fn dynamic_section<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    rep: &mut Report,
    section: tracking::Section<Rb::Params, N, R>,
    real: &Rb::Params,
    est: &RedundantFkmConfig<f64, N, R>,
) -> Result<String, RunError> {
    let nominal = Rb::nominal();
    let mv = tracking::workspace_move::<Rb, N, R>(&nominal)
        .ok_or(RunError::NoMove { robot: Rb::NAME })?;
    println!(
        "dynamic simulation: {:?} -> {:?} ...",
        mv.from.as_slice(),
        mv.to.as_slice()
    );
    let body = section(
        rep,
        "tracking",
        &nominal,
        real,
        &Timing::default(),
        &mv,
        est,
    )?;
    Ok(format!(
        "\n## Dynamic simulation: computed torque vs PID\n\nThe 0.2 s fifth-degree move from {:?} to {:?} (SI), then a 1 s hold; the plant is the robot's dynamics (RK4, 0.1 ms), exact sensors; the erroneous robot is the first error draw.\n\n{body}",
        mv.from.as_slice(),
        mv.to.as_slice()
    ))
}
