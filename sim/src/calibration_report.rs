//! The report's calibration section: identifiability of each measurement source, Table 3 with
//! the identified parameters, the Monte Carlo over the error draws, and one figure comparing the
//! laws before and after calibration.

use crate::calibration_study::{Calibrated, DrawResult, StudyConfig, StudyError, theta_rms};
use crate::experiment::MonteCarlo;
use crate::report::Csv;
use crate::stats::{Table3, mean_std};
use crate::svg::{FigureError, Panel, Series, figure};
use std::fmt::Write as _;

/// The rendered section.
pub struct CalibrationSection {
    /// Markdown text.
    pub markdown: String,
    /// `case,draw,xyz_norm_average_mm,theta_rms_deg` per calibrated draw.
    pub csv: String,
    /// The figure (SVG), or why it could not be drawn.
    pub svg: Result<String, FigureError>,
}

/// The cases of the section, in report order: (label, law index, per-draw value).
struct Case {
    label: &'static str,
    /// (xyz norm average mm, theta rms deg) per draw; `None` where the calibration failed.
    values: Vec<Option<(f64, f64)>>,
}

fn from_table(t: &Table3, count: usize) -> (f64, f64) {
    (t.rows[4].mean, theta_rms(t, count))
}

fn calibrated_case(
    label: &'static str,
    law: usize,
    results: &[DrawResult],
    pick: fn(&DrawResult) -> &Result<Calibrated, StudyError>,
) -> Case {
    Case {
        label,
        values: results
            .iter()
            .map(|r| {
                pick(r)
                    .as_ref()
                    .ok()
                    .map(|c| from_table(&c.tables[law], c.converged[law]))
            })
            .collect(),
    }
}

fn cases(before: &MonteCarlo, grid_len: usize, results: &[DrawResult]) -> Vec<Case> {
    let nominal = |label, law: usize| Case {
        label,
        values: before
            .tables
            .iter()
            .map(|t| Some(from_table(&t[law], grid_len)))
            .collect(),
    };
    vec![
        nominal("joint, nominal model", 0),
        nominal("redundant, nominal model", 1),
        calibrated_case("joint, tracker calibration", 0, results, |r| &r.tracker),
        calibrated_case("redundant, tracker calibration", 1, results, |r| &r.tracker),
        calibrated_case("joint, self-calibration h4_rich", 0, results, |r| &r.rich),
        calibrated_case("redundant, self-calibration h4_rich", 1, results, |r| {
            &r.rich
        }),
        calibrated_case("joint, self-calibration gripper", 0, results, |r| {
            &r.gripper
        }),
        calibrated_case("redundant, self-calibration gripper", 1, results, |r| {
            &r.gripper
        }),
    ]
}

fn source_block(s: &mut String, title: &str, result: &Result<Calibrated, StudyError>) {
    let _ = writeln!(s, "**{title}**\n");
    match result {
        Ok(c) => {
            let cal = &c.calibration;
            let _ = writeln!(
                s,
                "```text\n{}\nresiduals before: {}\nresiduals after:  {}\niterations: {}\n```\n",
                // Every slot of H4 is a length: spreads in mm.
                cal.identifiability.render(&|_| ("mm".to_owned(), 1e3)),
                cal.residuals_before,
                cal.residuals_after,
                cal.iterations
            );
        }
        Err(e) => {
            let _ = writeln!(s, "identification failed: {e}\n");
        }
    }
}

/// Render the section. `before` is the Monte Carlo of the nominal-model laws over the same
/// draws (in the same order as `results`).
pub fn render(
    study: &StudyConfig,
    grid_len: usize,
    before: &MonteCarlo,
    results: &[DrawResult],
) -> CalibrationSection {
    let mut md = format!(
        "## Beyond the paper: calibration from the model\n\n\
         Redundant-sensor control fixes theta but leaves x, y and z where joint control leaves them: the model is wrong. \
         Calibration identifies the model. For each error draw, a simulated campaign measures the erroneous robot at {} poses \
         chosen by greedy D-optimal design (`pkm::calibration::select_poses`) among {} candidates of the Table 2 workspace; \
         motors are commanded by the nominal IKM and read by the quantised encoders, and the robot rests at those motor positions. \
         `pkm::calibration::identify` (Levenberg-Marquardt, output-error form through the FKM, the parameter Jacobians generated \
         from the model) then identifies the parameters, and the 625 locations of Table 2 are run again with the identified \
         parameters in the controllers. Three sources of data: an external tracker measuring x, y, z, theta (noise {} mm, {} deg); \
         `h4_rich`'s gripper encoder and three telemeters alone (self-calibration, no instrument); H4's gripper encoder alone.\n\n",
        study.poses,
        study.candidates,
        study.measurement.position_sigma * 1e3,
        study.measurement.angle_sigma.to_degrees()
    );
    if let Some(first) = results.first() {
        md.push_str("### Identifiability, draw 1\n\n");
        source_block(&mut md, "Tracker (x, y, z, theta)", &first.tracker);
        source_block(&mut md, "Self-calibration, h4_rich readings", &first.rich);
        source_block(&mut md, "Self-calibration, gripper alone", &first.gripper);
        md.push_str(
            "In words: on H4, the motor radius R[i] and the attachment offset d[i] of chain i enter its closure only \
             through R[i] - d[i] (both lie along the arm direction a_i), so no measurement of the nacelle can separate them: \
             one of each pair is held at its nominal value and the other absorbs the difference; the controllers only need \
             the difference. The gripper alone gives one number per pose, theta, but through the closures theta depends on \
             every identifiable parameter, so 50 poses still determine them, less well conditioned than with a tracker or \
             the telemeters (compare the condition numbers above); the telemeters add three distances per pose.\n\n",
        );
    }
    let all = cases(before, grid_len, results);
    let _ = writeln!(
        md,
        "### Monte Carlo: {} robots, the 625 locations each\n\n\
         Mean ± standard deviation over the draws. The measurement noise of scenario 2 is included: alone it gives an \
         x-y-z norm average of {:.4} mm (2 sqrt(2 / pi) x {} mm per axis) and a theta rms of {} deg, the floor that the \
         calibrated figures reach.\n\n\
         | case | x-y-z norm, average (mm) | theta rms (deg) | draws calibrated |\n|---|---:|---:|---:|",
        results.len(),
        2.0 * (2.0 / std::f64::consts::PI).sqrt() * study.measurement.position_sigma * 1e3,
        study.measurement.position_sigma * 1e3,
        study.measurement.angle_sigma.to_degrees()
    );
    let mut csv = Csv::new(&["case", "draw", "xyz_norm_average_mm", "theta_rms_deg"]);
    for c in &all {
        let ok: Vec<(f64, f64)> = c.values.iter().flatten().copied().collect();
        let norms: Vec<f64> = ok.iter().map(|v| v.0).collect();
        let thetas: Vec<f64> = ok.iter().map(|v| v.1).collect();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {}/{} |",
            c.label,
            pm_significant(mean_std(&norms)),
            pm_significant(mean_std(&thetas)),
            ok.len(),
            c.values.len()
        );
        for (k, v) in c.values.iter().enumerate() {
            if let Some((n, t)) = v {
                let (draw, n, t) = ((k + 1).to_string(), format!("{n:e}"), format!("{t:e}"));
                csv.row([c.label, &draw, &n, &t]);
            }
        }
    }
    let failures: Vec<String> = results
        .iter()
        .enumerate()
        .flat_map(|(k, r)| {
            [
                ("tracker", &r.tracker),
                ("h4_rich", &r.rich),
                ("gripper", &r.gripper),
            ]
            .into_iter()
            .filter_map(move |(name, res)| {
                res.as_ref()
                    .err()
                    .map(|e| format!("draw {} {name}: {e}", k + 1))
            })
        })
        .collect();
    if !failures.is_empty() {
        let _ = writeln!(
            md,
            "\nCalibrations that failed ({}): {}.",
            failures.len(),
            failures.join("; ")
        );
    }
    CalibrationSection {
        markdown: md,
        csv: csv.finish(),
        svg: comparison_figure(&all),
    }
}

/// `mean ± std`, each to three significant digits (the spreads here are much smaller than the
/// means).
fn pm_significant((m, s): (f64, f64)) -> String {
    let sig = |v: f64| {
        if v == 0.0 || !v.is_finite() {
            return format!("{v}");
        }
        let decimals = (2 - v.abs().log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    };
    format!("{} ± {}", sig(m), sig(s))
}

fn pick<'a>(all: &[Case], data: &'a [Vec<(f64, f64)>], cases: &[usize]) -> Vec<Series<'a>> {
    cases
        .iter()
        .map(|&i| Series {
            label: all[i].label,
            points: &data[i],
        })
        .collect()
}

fn points(case: &Case, theta: bool) -> Vec<(f64, f64)> {
    case.values
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let y = v.map_or(f64::NAN, |(n, t)| if theta { t } else { n });
            ((k + 1) as f64, y)
        })
        .collect()
}

/// Four panels over the draws: the x-y-z norm and the theta rms, with the nominal model and with
/// the calibrated ones.
fn comparison_figure(all: &[Case]) -> Result<String, FigureError> {
    let norm: Vec<Vec<(f64, f64)>> = all.iter().map(|c| points(c, false)).collect();
    let theta: Vec<Vec<(f64, f64)>> = all.iter().map(|c| points(c, true)).collect();
    // Indices into `cases`: both laws on the nominal model; both after the tracker calibration
    // and the redundant law after each self-calibration.
    let nominal: &[usize] = &[0, 1];
    let calibrated: &[usize] = &[2, 3, 5, 7];
    let norm_label = "x-y-z norm, average [mm]";
    let theta_label = "theta rms [deg]";
    let layout = [
        (
            "Nominal model in the controllers",
            norm_label,
            &norm,
            nominal,
        ),
        (
            "Calibrated model in the controllers",
            norm_label,
            &norm,
            calibrated,
        ),
        ("Nominal model: theta", theta_label, &theta, nominal),
        ("Calibrated model: theta", theta_label, &theta, calibrated),
    ];
    let panels = layout.map(|(title, y_label, values, cases)| Panel {
        title,
        x_label: "error draw",
        y_label,
        series: pick(all, values, cases),
    });
    figure(
        "Accuracy over the Monte Carlo draws, before and after calibration",
        &panels,
        2,
    )
}
