//! `pkmc calibrate`: identification of a model known only at run time.
//!
//! [`InterpretedModel`] is the [`CalibrationModel`] of a compiled model file: every quantity,
//! including the parameter Jacobians `df/dp` and `dh/dp` of [`Kinematics`], is the expression
//! graph interpreted by [`pkm_codegen::graph::eval::eval`] (the IKM through [`Evaluator::ikm`]).
//! [`run`] is the command: read the data and the optional start file, identify, print the
//! report, and only then write the output file.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::DVector;
use pkm::Error;
use pkm::calibration::data::distances::read_distances;
use pkm::calibration::data::{Columns, DataError, read_rows};
use pkm::calibration::{
    Calibration, CalibrationConfig, CalibrationError, CalibrationModel, CrossValidation, Distance,
    Linearisation, Measurements, Observation, SensorSpec, cross_validate, identify,
};
use pkm::fkm::FkmConfig;
use pkm::params_file::{ParamsFileError, format_slots, parse_slots};
use pkm_codegen::graph::eval::eval;
use pkm_codegen::graph::expr::NodeId;
use pkm_codegen::passes::differentiate::Kinematics;
use pkm_dsl::ir::{ActuatorKind, Model, PoseKind};
use pkm_dsl::units::Dim;

use crate::eval::{Evaluator, env, full_pose_or_nan, matrix};
use crate::fkm::check_input;
use crate::params::slot_names;

/// A compiled model file as a [`CalibrationModel`], by interpretation of its graph.
#[derive(Debug)]
pub struct InterpretedModel {
    evaluator: Evaluator,
    /// Every output of [`linearise`](CalibrationModel::linearise), in one list so that one
    /// pass over the graph computes them all: f, jx, jq, fp, h, hx, hq, hp.
    outputs: Vec<NodeId>,
}

impl InterpretedModel {
    /// The calibration model of an evaluator.
    pub fn new(evaluator: Evaluator) -> Self {
        let kin = evaluator.kinematics();
        let outputs = [
            &kin.constraints,
            &kin.jx,
            &kin.jq,
            &kin.fp,
            &kin.sensors,
            &kin.hx,
            &kin.hq,
            &kin.hp,
        ]
        .into_iter()
        .flatten()
        .copied()
        .collect();
        Self { evaluator, outputs }
    }

    /// The IR.
    pub fn model(&self) -> &Model {
        self.evaluator.model()
    }

    fn kin(&self) -> &Kinematics {
        self.evaluator.kinematics()
    }
}

impl CalibrationModel for InterpretedModel {
    fn name(&self) -> String {
        self.model().name.clone()
    }

    fn pose_names(&self) -> Vec<String> {
        self.model().pose.iter().map(|v| v.name.clone()).collect()
    }

    fn joint_names(&self) -> Vec<String> {
        self.model()
            .chains
            .iter()
            .map(|c| c.joint_name.clone())
            .collect()
    }

    fn param_names(&self) -> Vec<String> {
        slot_names(self.model())
    }

    fn pose_is_angle(&self) -> Vec<bool> {
        self.model()
            .pose
            .iter()
            .map(|v| v.kind == PoseKind::Angle)
            .collect()
    }

    fn sensors(&self) -> Vec<SensorSpec> {
        self.model()
            .sensors
            .iter()
            .map(|s| SensorSpec {
                name: s.name.clone(),
                ratio: s.ratio,
                resolution: s.resolution,
                unit: s.dim.si_unit(),
            })
            .collect()
    }

    fn nominal(&self) -> Vec<f64> {
        self.evaluator.nominal()
    }

    fn tolerances(&self) -> Vec<Option<(f64, f64)>> {
        let model = self.model();
        let mut out = vec![None; model.param_slots];
        for p in &model.params {
            for (k, t) in p.tolerance.iter().enumerate() {
                if let Some(slot) = out.get_mut(p.first_slot + k) {
                    *slot = *t;
                }
            }
        }
        if out.iter().all(Option::is_none) {
            Vec::new()
        } else {
            out
        }
    }

    fn ikm(&self, p: &[f64], x: &[f64]) -> Result<Vec<f64>, Error> {
        check_input(p, self.model().param_slots, "params")?;
        check_input(x, self.kin().n, "pose")?;
        self.evaluator.ikm(p, x)
    }

    fn linearise(&self, p: &[f64], x: &[f64], q: &[f64]) -> Result<Linearisation, Error> {
        let (n, r, slots) = (self.kin().n, self.kin().r, self.model().param_slots);
        check_input(p, slots, "params")?;
        check_input(x, n, "pose")?;
        check_input(q, n, "joints")?;
        let x = &full_pose_or_nan(self.kin(), p, x);
        let values = eval(
            &self.kin().graph,
            &self.outputs,
            &env(&self.kin().graph, p, x, q),
        );
        if !values.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFinite { what: "result" });
        }
        let mut rest = values.as_slice();
        let mut take = |count: usize| {
            let (head, tail) = rest.split_at(count.min(rest.len()));
            rest = tail;
            head
        };
        let f = DVector::from_column_slice(take(n));
        let jx = matrix(n, n, take(n * n));
        let jq = matrix(n, n, take(n * n));
        let fp = matrix(n, slots, take(n * slots));
        let h = DVector::from_column_slice(take(r));
        let hx = matrix(r, n, take(r * n));
        let hq = matrix(r, n, take(r * n));
        let hp = matrix(r, slots, take(r * slots));
        Ok(Linearisation {
            f,
            jx,
            jq,
            fp,
            h,
            hx,
            hq,
            hp,
        })
    }

    /// The runtime's [`pkm::fkm()`] (its [`FkmConfig`] defaults) on the interpreted model: the
    /// closed form where the compiler recognised the spheres ([`crate::fkm::closed_form`]),
    /// else [`crate::fkm::newton`]; a pose of another assembly mode is refused, as the
    /// generated robots' FKM refuses it.
    fn fkm(&self, p: &[f64], q: &[f64], start: &[f64]) -> Result<Vec<f64>, Error> {
        let (ev, config) = (&self.evaluator, FkmConfig::default());
        let solution = crate::fkm::closed_form(ev, p, q, start, &config)
            .unwrap_or_else(|| crate::fkm::newton(ev, p, q, start, &config))?;
        Ok(solution.pose)
    }
}

/// The arguments of `pkmc calibrate`.
#[derive(Clone, Debug)]
pub struct Request {
    /// The model file.
    pub model: PathBuf,
    /// The measurements (CSV).
    pub data: PathBuf,
    /// Where to write the identified parameters (TOML), if anywhere.
    pub out: Option<PathBuf>,
    /// Starting parameters (TOML); default: the model's nominal values.
    pub start: Option<PathBuf>,
    /// Slots held at their starting values.
    pub fixed: Vec<String>,
    /// Distances between observations (CSV), if any.
    pub distances: Option<PathBuf>,
    /// Folds of the held-out check (0: no check).
    pub folds: usize,
    /// Ignore the model's tolerances (plain least squares).
    pub no_priors: bool,
}

/// Why `pkmc calibrate` failed.
#[derive(Debug, thiserror::Error)]
pub enum CalibrateError {
    /// The model file.
    #[error(transparent)]
    Model(#[from] crate::model::SourceError),
    /// A file cannot be read; `what` says which.
    #[error("cannot read {what} `{}`: {source}", path.display())]
    Read {
        /// `start parameters` or `data file`.
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// The file system's error.
        source: std::io::Error,
    },
    /// The start parameters' file.
    #[error("{}: {source}", path.display())]
    Start {
        /// The file.
        path: PathBuf,
        /// Its error (with its line).
        source: ParamsFileError,
    },
    /// The data file.
    #[error("{}: {source}", path.display())]
    Data {
        /// The file.
        path: PathBuf,
        /// Its error (with its line).
        source: DataError,
    },
    /// The distances file.
    #[error("{}: {source}", path.display())]
    Distances {
        /// The file.
        path: PathBuf,
        /// Its error (with its line).
        source: DataError,
    },
    /// The identification; `line` is the data file's line of the observation it names.
    #[error("{}{}", locate(.source, .data, *.line), hint.as_deref().map(|h| format!("\nhint: {h}")).unwrap_or_default())]
    Identification {
        /// The data file.
        data: PathBuf,
        /// The line of the failing observation, if one failed.
        line: Option<usize>,
        /// The library's error.
        source: Box<CalibrationError>,
        /// What the data suggest is wrong (values in the wrong unit).
        hint: Option<String>,
    },
    /// The identified parameters cannot be written as a parameter file.
    #[error("cannot write the parameters: {0}")]
    Output(#[source] ParamsFileError),
}

fn read_text(path: &Path, what: &'static str) -> Result<String, CalibrateError> {
    std::fs::read_to_string(path).map_err(|source| CalibrateError::Read {
        what,
        path: path.to_path_buf(),
        source,
    })
}

/// The observation an error of [`identify`] is about, if any.
fn observation_of(error: &CalibrationError) -> Option<usize> {
    match error {
        CalibrationError::Length { observation, .. }
        | CalibrationError::NonFinite { observation, .. }
        | CalibrationError::BadSigma { observation, .. } => *observation,
        CalibrationError::Unreachable { observation, .. }
        | CalibrationError::Model { observation, .. } => Some(*observation),
        _ => None,
    }
}

/// The message of [`CalibrateError::Identification`]: the data file, and the line for an error
/// of one observation.
fn locate(error: &CalibrationError, data: &Path, line: Option<usize>) -> String {
    match observation_of(error).zip(line) {
        Some((o, line)) => {
            // The line replaces the library's 0-based observation index.
            let message = error.to_string();
            let prefix = format!("observation {o}: ");
            let message = message.strip_prefix(&prefix).unwrap_or(&message);
            format!("{}: line {line}: {message}", data.display())
        }
        None => format!("{}: {error}", data.display()),
    }
}

/// `pkmc calibrate`: the text to print and the file to write, or the error message. Nothing
/// is written here: the caller writes `(path, text)` only after everything succeeded.
///
/// # Errors
/// [`CalibrateError`]: unreadable files, a model that does not compile, a bad data row or start
/// file (with its line), or an identification error.
pub fn run(request: &Request) -> Result<(String, Option<(PathBuf, String)>), CalibrateError> {
    let source = crate::model::Source::read(&request.model, None)?;
    let (model, kin) = source.compile()?;
    let robot = InterpretedModel::new(Evaluator::new(model, kin));
    let names = robot.param_names();
    let nominal = robot.nominal();
    let start = match &request.start {
        Some(path) => {
            let text = read_text(path, "start parameters")?;
            parse_slots(&text, &robot.name(), &names).map_err(|source| CalibrateError::Start {
                path: path.clone(),
                source,
            })?
        }
        None => nominal.clone(),
    };
    let text = read_text(&request.data, "data file")?;
    let rows = read_rows(&text, &Columns::of(&robot)).map_err(|source| CalibrateError::Data {
        path: request.data.clone(),
        source,
    })?;
    let distances: Vec<Distance> = match &request.distances {
        Some(path) => {
            let text = read_text(path, "distances file")?;
            read_distances(&text, &rows)
                .map_err(|source| CalibrateError::Distances {
                    path: path.clone(),
                    source,
                })?
                .into_iter()
                .map(|r| r.distance)
                .collect()
        }
        None => Vec::new(),
    };
    let lines: Vec<usize> = rows.iter().map(|r| r.line).collect();
    let observations: Vec<_> = rows.into_iter().map(|r| r.observation).collect();
    let config = CalibrationConfig {
        fixed: request.fixed.clone(),
        priors: !request.no_priors,
        ..CalibrationConfig::default()
    };
    let data = Measurements::new(&observations, &distances);
    let failed = |source: CalibrationError| CalibrateError::Identification {
        data: request.data.clone(),
        line: observation_of(&source).and_then(|o| lines.get(o).copied()),
        hint: unit_hint(robot.model(), &observations, &distances),
        source: Box::new(source),
    };
    let calibration = identify(&robot, &start, data, &config).map_err(failed)?;
    let check = if request.folds >= 2 {
        match cross_validate(&robot, &start, data, &config, request.folds) {
            Ok(check) if !check.improves() => {
                return Err(failed(CalibrationError::NoHeldOutImprovement {
                    start: check.start_rms,
                    fitted: check.fitted_rms,
                    folds: check.folds,
                }));
            }
            Ok(check) => Checked::Passed(check),
            Err(e) => Checked::NotPossible(e.to_string()),
        }
    } else {
        Checked::Skipped
    };
    let report = render(
        &robot,
        &request.data,
        (observations.len(), distances.len()),
        (&nominal, &start),
        &calibration,
        &check,
    );
    let output = match &request.out {
        Some(path) => {
            let comment = format!(
                "Calibrated parameters of robot `{}` (SI units: m, rad), by pkmc calibrate\nfrom {} ({} observations).",
                robot.name(),
                request.data.display(),
                observations.len()
            );
            let file = format_slots(&robot.name(), &names, &calibration.params, &comment)
                .map_err(CalibrateError::Output)?;
            Some((path.clone(), file))
        }
        None => None,
    };
    Ok((report, output))
}

/// The held-out check's outcome, as reported.
enum Checked {
    Passed(CrossValidation),
    NotPossible(String),
    Skipped,
}

/// A length above which a value in a data file is taken for millimetres (m).
const IMPLAUSIBLE_LENGTH: f64 = 20.0;
/// An angle above which a value is taken for degrees (rad): two turns.
const IMPLAUSIBLE_ANGLE: f64 = 4.0 * std::f64::consts::PI;

/// A hint when the data hold lengths or angles no robot has: a file in millimetres or
/// degrees (the data are SI: m, rad).
fn unit_hint(
    model: &Model,
    observations: &[Observation],
    distances: &[Distance],
) -> Option<String> {
    let largest =
        |values: &mut dyn Iterator<Item = f64>| values.fold(0.0f64, |m, v| m.max(v.abs()));
    let pose_angle: Vec<bool> = model
        .pose
        .iter()
        .map(|v| v.kind == PoseKind::Angle)
        .collect();
    let joint_angle: Vec<bool> = model
        .chains
        .iter()
        .map(|c| c.actuator == ActuatorKind::Revolute)
        .collect();
    let values = |angle: bool| {
        let mut all = observations.iter().flat_map(|o| {
            let pose = o
                .pose
                .iter()
                .zip(&pose_angle)
                .filter(move |(_, a)| **a == angle)
                .filter_map(|(m, _)| m.map(|m| m.value));
            let joints =
                o.q.iter()
                    .zip(&joint_angle)
                    .filter(move |(_, a)| **a == angle)
                    .map(|(q, _)| *q);
            pose.chain(joints)
        });
        largest(&mut all)
    };
    let length = values(false).max(largest(&mut distances.iter().map(|d| d.value)));
    let angle = values(true);
    let mut hints = Vec::new();
    if length > IMPLAUSIBLE_LENGTH {
        hints.push(format!(
            "the data hold lengths up to {length} m: data files are in SI units; if they are in millimetres, divide the lengths by 1000"
        ));
    }
    if angle > IMPLAUSIBLE_ANGLE {
        hints.push(format!(
            "the data hold angles up to {angle} rad: data files are in radians; if they are in degrees, multiply by pi/180"
        ));
    }
    (!hints.is_empty()).then(|| hints.join("; "))
}

/// A value in the display unit of its dimension: lengths in mm, angles in deg.
fn display_unit(dim: Dim) -> (&'static str, f64) {
    if dim == Dim::LENGTH {
        ("mm", 1e3)
    } else if dim == Dim::ANGLE {
        ("deg", 180.0 / std::f64::consts::PI)
    } else {
        ("", 1.0)
    }
}

/// What `pkmc calibrate` prints.
fn render(
    robot: &InterpretedModel,
    data: &Path,
    (observations, distances): (usize, usize),
    (nominal, start): (&[f64], &[f64]),
    c: &Calibration,
    check: &Checked,
) -> String {
    let model = robot.model();
    let names = robot.param_names();
    let mut dims = vec![Dim::NONE; model.param_slots];
    for p in &model.params {
        for k in 0..p.nominal.len() {
            if let Some(d) = dims.get_mut(p.first_slot + k) {
                *d = p.dim;
            }
        }
    }
    let unit_of = |slot: usize| display_unit(dims.get(slot).copied().unwrap_or(Dim::NONE));
    let tolerances = robot.tolerances();
    let show_start = start != nominal;
    let mut out = String::new();
    let _ = write!(
        out,
        "robot `{}`: {} observations from {}",
        robot.name(),
        observations,
        data.display()
    );
    if distances > 0 {
        let _ = write!(out, ", {distances} distances");
    }
    let by_name = |name: &str| {
        let (unit, k) = unit_of(names.iter().position(|n| n == name).unwrap_or(usize::MAX));
        (unit.to_owned(), k)
    };
    let _ = writeln!(out, "\n\n{}\n", c.identifiability.render(&by_name));
    let _ = writeln!(
        out,
        "parameters (lengths in mm, angles in deg; change = identified - {}):",
        if show_start { "start" } else { "nominal" }
    );
    let _ = write!(out, "  {:<10} {:>6} {:>14}", "name", "unit", "nominal");
    if !tolerances.is_empty() {
        let _ = write!(out, " {:>20}", "tolerance");
    }
    if show_start {
        let _ = write!(out, " {:>14}", "start");
    }
    let _ = writeln!(
        out,
        " {:>14} {:>10} {:>10}",
        "identified", "sigma", "change"
    );
    for (slot, name) in names.iter().enumerate() {
        let (unit, k) = unit_of(slot);
        let at = |v: &[f64]| v.get(slot).copied().unwrap_or(f64::NAN);
        let _ = write!(out, "  {name:<10} {unit:>6} {:>14.6}", at(nominal) * k);
        if !tolerances.is_empty() {
            let text = match tolerances.get(slot).copied().flatten() {
                Some((lo, hi)) if (lo + hi).abs() <= 1e-12 * (hi - lo) => {
                    format!("+-{:.4}", hi * k)
                }
                Some((lo, hi)) => format!("{:+.4} .. {:+.4}", lo * k, hi * k),
                None => "-".to_owned(),
            };
            let _ = write!(out, " {text:>20}");
        }
        if show_start {
            let _ = write!(out, " {:>14.6}", at(start) * k);
        }
        let sigma = at(&c.sigma);
        let sigma = if sigma.is_finite() {
            format!("{:.6}", sigma * k)
        } else if c.identifiability.fixed.contains(name) {
            "fixed".to_owned()
        } else {
            "held".to_owned()
        };
        let _ = writeln!(
            out,
            " {:>14.6} {sigma:>10} {:>+10.6}",
            at(&c.params) * k,
            (at(&c.params) - at(start)) * k
        );
    }
    if !c.identifiability.priors.is_empty() {
        let _ = writeln!(
            out,
            "  (sigma: the posterior standard deviation, data and priors together)"
        );
    }
    let _ = writeln!(
        out,
        "\nresiduals before (start parameters):\n{}",
        c.residuals_before
    );
    let _ = writeln!(
        out,
        "residuals after ({} iterations):\n{}",
        c.iterations, c.residuals_after
    );
    let _ = match check {
        Checked::Passed(v) => writeln!(
            out,
            "\nheld-out check ({}-fold cross-validation over {} values): weighted rms {:.4} with the fitted parameters, {:.4} with the start ones",
            v.folds, v.held_out, v.fitted_rms, v.start_rms
        ),
        Checked::NotPossible(why) => writeln!(out, "\nheld-out check: not possible ({why})"),
        Checked::Skipped => writeln!(out, "\nheld-out check: skipped (--folds 0)"),
    };
    out
}
