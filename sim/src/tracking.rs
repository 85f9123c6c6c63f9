//! Computed-torque control against the PID laws on one move (the move of Figure 11 for H4, a
//! move inside the workspace for the other robots): the tracking error during the move and the
//! static error after it, for any robot with [`RobotDynamics`].

use crate::equilibrium::Law;
use crate::plant::SensorModel;
use crate::report::{Csv, Report, WriteError};
use crate::scenario::{Control, Move, Run, Timing, simulate};
use crate::svg::{FigureError, Panel, Series, figure};
use crate::workspace::home;
use nalgebra::SVector;
use pkm::ParallelRobot;
use pkm::dynamics::RobotDynamics;
use pkm::fkm::RedundantFkmConfig;
use rayon::prelude::*;
use std::fmt::Write as _;

/// Why the comparison or its section failed.
#[derive(Debug, thiserror::Error)]
pub enum TrackingError {
    /// One run of the [`CASES`].
    #[error("{control} on the {robot}: {source}")]
    Run {
        /// The controller's name.
        control: String,
        /// `ideal robot` or `erroneous robot`.
        robot: &'static str,
        /// The simulation's error.
        source: pkm::Error,
    },
    /// The figure.
    #[error(transparent)]
    Figure(#[from] FigureError),
    /// The report's files.
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// The runs of the comparison: each law with and without the feed-forward on the ideal robot
/// (plant geometry = controller geometry), and the redundant law on the erroneous robot.
pub const CASES: [(Control, bool); 6] = [
    (control(Law::Joint, false), false),
    (control(Law::Joint, true), false),
    (control(Law::Redundant, false), false),
    (control(Law::Redundant, true), false),
    (control(Law::Redundant, false), true),
    (control(Law::Redundant, true), true),
];

const fn control(law: Law, feed_forward: bool) -> Control {
    Control { law, feed_forward }
}

/// One run of the comparison and its figures.
#[derive(Clone, Debug)]
pub struct Tracked<const N: usize> {
    /// The controller.
    pub control: Control,
    /// Whether the plant is the erroneous robot.
    pub erroneous: bool,
    /// The recorded run (exact sensors).
    pub run: Run<N>,
    /// Largest absolute error of each pose variable during the move.
    pub peak: SVector<f64, N>,
}

/// Largest translation-error norm (m) and rotation error (rad) of `e` split by `is_angle`.
pub fn split_norms<const N: usize>(e: &SVector<f64, N>, is_angle: &[bool; N]) -> (f64, f64) {
    let (mut t, mut r) = (0.0f64, 0.0f64);
    for i in 0..N {
        if is_angle[i] {
            r = r.max(e[i].abs());
        } else {
            t += e[i] * e[i];
        }
    }
    (t.sqrt(), r)
}

/// The largest translation-error norm (m) and rotation error (rad) of `run` over the samples
/// with `t <= until` (the largest norm over the samples, not the norm of per-axis peaks).
pub fn peak_norms<const N: usize>(run: &Run<N>, is_angle: &[bool; N], until: f64) -> (f64, f64) {
    run.t
        .iter()
        .zip(&run.error)
        .filter(|(t, _)| **t <= until)
        .map(|(_, e)| split_norms(e, is_angle))
        .fold((0.0, 0.0), |(a, b), (t, r)| (a.max(t), b.max(r)))
}

impl<const N: usize> Tracked<N> {
    /// Peak translation-error norm (m) and rotation error (rad) during the move: the largest
    /// norm over the samples (not the norm of the per-axis peaks).
    pub fn peak_norms(&self, is_angle: &[bool; N], duration: f64) -> (f64, f64) {
        peak_norms(&self.run, is_angle, duration)
    }

    /// Static translation-error norm (m) and rotation error (rad) at the end of the hold.
    pub fn final_norms(&self, is_angle: &[bool; N]) -> (f64, f64) {
        split_norms(&self.run.final_error(), is_angle)
    }

    /// `ideal robot` or `erroneous robot`.
    pub fn robot(&self) -> &'static str {
        robot_name(self.erroneous)
    }
}

/// The [`CASES`] on `nominal` (the controllers' model and the ideal plant) and `real` (the
/// erroneous plant), in parallel.
///
/// # Errors
/// The first failing run's error, with its case.
pub fn compare<Rb: RobotDynamics<f64, N, R>, const N: usize, const R: usize>(
    nominal: &Rb::Params,
    real: &Rb::Params,
    timing: &Timing,
    mv: &Move<N>,
    estimator: &RedundantFkmConfig<f64, N, R>,
) -> Result<Vec<Tracked<N>>, TrackingError>
where
    Rb::Params: Sync,
{
    CASES
        .par_iter()
        .map(|&(control, erroneous)| {
            let plant = if erroneous { real } else { nominal };
            let run = simulate::<Rb, N, R>(
                control,
                nominal,
                plant,
                SensorModel::IDEAL,
                timing,
                mv,
                estimator,
            )
            .map_err(|source| TrackingError::Run {
                control: control.name(),
                robot: robot_name(erroneous),
                source,
            })?;
            let peak = run.peak_error(mv.duration);
            Ok(Tracked {
                control,
                erroneous,
                run,
                peak,
            })
        })
        .collect()
}

fn robot_name(erroneous: bool) -> &'static str {
    if erroneous {
        "erroneous robot"
    } else {
        "ideal robot"
    }
}

/// A move of 0.2 s (then a 1 s hold) from the middle of the workspace ([`home`]) by 30 mm on
/// each translation and 5 deg on each rotation (alternating signs), halved until the IKM and
/// the Jacobians succeed at 41 poses along it; `None` when no such move is found.
pub fn workspace_move<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    nominal: &Rb::Params,
) -> Option<Move<N>> {
    let from = home::<Rb, N, R>(nominal)?;
    let offset = SVector::<f64, N>::from_fn(|i, _| {
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        sign * if Rb::POSE_IS_ANGLE[i] {
            5f64.to_radians()
        } else {
            0.03
        }
    });
    let sound = |x: &SVector<f64, N>| {
        Rb::ikm(nominal, x)
            .and_then(|q| Rb::jacobians(nominal, x, &q))
            .is_ok()
    };
    (0..5).map(|k| offset / f64::from(1u32 << k)).find_map(|d| {
        (0..=40)
            .all(|s| sound(&(from + d * (f64::from(s) / 40.0))))
            .then_some(Move {
                from,
                to: from + d,
                duration: 0.2,
                hold: 1.0,
            })
    })
}

/// `1.23 mm` for a length in m, `0.0123 deg` for an angle in rad, tiny values in scientific
/// notation.
fn show(v: f64, angle: bool) -> String {
    let (v, unit) = if angle {
        (v.to_degrees(), "deg")
    } else {
        (v * 1e3, "mm")
    };
    if v.abs() < 1e-3 {
        format!("{v:.2e} {unit}")
    } else {
        format!("{v:.4} {unit}")
    }
}

/// The comparison's markdown table and its summary sentence.
pub fn markdown<const N: usize>(runs: &[Tracked<N>], is_angle: &[bool; N], mv: &Move<N>) -> String {
    let rotations = is_angle.iter().any(|a| *a);
    let mut md = String::from(
        "| plant | controller | peak error during the move: translation | rotation | static error at the end: translation | rotation | fallbacks |\n|---|---|---:|---:|---:|---:|---:|\n",
    );
    for r in runs {
        let (pt, pr) = r.peak_norms(is_angle, mv.duration);
        let (ft, fr) = r.final_norms(is_angle);
        let rot = |v: f64| {
            if rotations { show(v, true) } else { "-".into() }
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} |",
            r.robot(),
            r.control.name(),
            show(pt, false),
            rot(pr),
            show(ft, false),
            rot(fr),
            r.run.fallbacks
        );
    }
    for law in [Law::Joint, Law::Redundant] {
        let find = |ff: bool| {
            runs.iter()
                .find(|r| !r.erroneous && r.control.law == law && r.control.feed_forward == ff)
        };
        if let (Some(pid), Some(ct)) = (find(false), find(true)) {
            let (a, b) = (
                pid.peak_norms(is_angle, mv.duration),
                ct.peak_norms(is_angle, mv.duration),
            );
            let _ = write!(
                md,
                "\nOn the ideal robot the feed-forward divides the {} PID's peak translation tracking error by {:.1}",
                law.name(),
                a.0 / b.0
            );
            if rotations {
                let _ = write!(md, " and its peak rotation error by {:.1}", a.1 / b.1);
            }
            md.push('.');
        }
    }
    md.push('\n');
    md
}

/// The curves of `data` (one per run of `runs`, labelled by `names`), of the computed-torque
/// runs only when `only_ct`.
fn curves<'a, const N: usize>(
    runs: &[&Tracked<N>],
    data: &'a [Vec<(f64, f64)>],
    names: &'a [String],
    only_ct: bool,
) -> Vec<Series<'a>> {
    runs.iter()
        .zip(data)
        .zip(names)
        .filter(|((r, _), _)| !only_ct || r.control.feed_forward)
        .map(|((_, points), label)| Series { label, points })
        .collect()
}

/// Translation-error norm (mm) and rotation error (deg) against time, one curve per run of the
/// ideal robot; the second column zooms on the computed-torque runs.
///
/// # Errors
/// A failure of the drawing backend.
pub fn tracking_figure<const N: usize>(
    title: &str,
    runs: &[Tracked<N>],
    is_angle: &[bool; N],
) -> Result<String, FigureError> {
    let ideal: Vec<&Tracked<N>> = runs.iter().filter(|r| !r.erroneous).collect();
    let names: Vec<String> = ideal.iter().map(|r| r.control.name()).collect();
    let curve = |r: &Tracked<N>, rotation: bool| -> Vec<(f64, f64)> {
        r.run
            .t
            .iter()
            .zip(&r.run.error)
            .map(|(t, e)| {
                let (tr, rot) = split_norms(e, is_angle);
                (*t, if rotation { rot.to_degrees() } else { tr * 1e3 })
            })
            .collect()
    };
    let translation: Vec<Vec<(f64, f64)>> = ideal.iter().map(|r| curve(r, false)).collect();
    let rotation: Vec<Vec<(f64, f64)>> = ideal.iter().map(|r| curve(r, true)).collect();
    let mut panels = Vec::new();
    for (data, what, unit) in [
        (&translation, "translation error", "error norm (mm)"),
        (&rotation, "rotation error", "largest |error| (deg)"),
    ] {
        if what == "rotation error" && !is_angle.iter().any(|a| *a) {
            continue;
        }
        for only_ct in [false, true] {
            panels.push(Panel {
                title: if only_ct {
                    "computed torque only (zoom)"
                } else {
                    what
                },
                x_label: "time (s)",
                y_label: unit,
                series: curves(&ideal, data, &names, only_ct),
            });
        }
    }
    figure(title, &panels, 2)
}

/// The signature of [`section`], for a robot whose dynamics are known (see
/// [`generic::run`](crate::generic::run)).
pub type Section<P, const N: usize, const R: usize> = fn(
    &mut Report,
    &str,
    &P,
    &P,
    &Timing,
    &Move<N>,
    &RedundantFkmConfig<f64, N, R>,
) -> Result<String, TrackingError>;

/// Runs the comparison for `Rb` and writes `{stem}.svg` and `{stem}.csv` (the per-run figures)
/// into the report; returns the section's markdown (table, summary, figure link).
///
/// # Errors
/// A failing run, the drawing backend or the file system.
#[allow(clippy::too_many_arguments)]
pub fn section<Rb: RobotDynamics<f64, N, R>, const N: usize, const R: usize>(
    rep: &mut Report,
    stem: &str,
    nominal: &Rb::Params,
    real: &Rb::Params,
    timing: &Timing,
    mv: &Move<N>,
    estimator: &RedundantFkmConfig<f64, N, R>,
) -> Result<String, TrackingError>
where
    Rb::Params: Sync,
{
    let runs = compare::<Rb, N, R>(nominal, real, timing, mv, estimator)?;
    let title = format!("{}: computed torque vs PID (ideal robot)", Rb::NAME);
    let svg = tracking_figure(&title, &runs, &Rb::POSE_IS_ANGLE)?;
    rep.write(&format!("{stem}.svg"), &svg)?;
    let mut csv = Csv::new(&["plant", "controller", "axis", "peak_during_move", "final"]);
    for r in &runs {
        let fin = r.run.final_error();
        for i in 0..N {
            csv.row([
                r.robot().to_string(),
                r.control.name(),
                Rb::POSE_NAMES[i].to_string(),
                format!("{:e}", r.peak[i]),
                format!("{:e}", fin[i]),
            ]);
        }
    }
    rep.write(&format!("{stem}.csv"), &csv.finish())?;
    for r in &runs {
        let (pt, pr) = r.peak_norms(&Rb::POSE_IS_ANGLE, mv.duration);
        println!(
            "  {} on the {}: peak tracking error {} / {}",
            r.control.name(),
            r.robot(),
            show(pt, false),
            show(pr, true)
        );
    }
    Ok(format!(
        "{}\n![Tracking error, computed torque vs PID]({stem}.svg) ([csv]({stem}.csv))\n",
        markdown(&runs, &Rb::POSE_IS_ANGLE, mv)
    ))
}
