//! `pkmc workspace`: the workspace, singularity and accuracy maps of a model file over its
//! declared pose ranges (or a slice of them), optionally with the regions certified by interval
//! arithmetic; CSV, SVG (two swept coordinates) and a markdown summary into a directory.
//!
//! Every input is checked before anything is computed or written; a bad option is one line
//! naming it.

pub mod model;
pub mod options;

use std::path::{Path, PathBuf};

use pkm::analysis::{FigureConfig, MapModel, Sweep};
use pkm_codegen::certify::{Certifier, CertifyConfig};
use pkm_dsl::units::Dim;
use pkm_sim::workspace_study::{self, Marks, Study};

use crate::model::Source;
use crate::params::load_params;
use model::InterpretedMap;
use options::{parse_slice, quantity, split_entries};

/// The settings of one run, as given on the command line.
#[derive(Clone, Debug)]
pub struct WorkspaceArgs {
    /// The model file.
    pub model: PathBuf,
    /// The output directory.
    pub out: PathBuf,
    /// `--slice`.
    pub slice: Option<String>,
    /// Cells per swept coordinate; `None`: the default for the number of swept coordinates.
    pub resolution: Option<usize>,
    /// Certify regions too.
    pub certify: bool,
    /// `--length` (with a unit).
    pub length: String,
    /// `--singular-below`.
    pub singular_below: f64,
    /// `--params`.
    pub params: String,
    /// `--max-boxes`.
    pub max_boxes: usize,
}

/// About this many poses by default, whatever the number of swept coordinates.
const DEFAULT_POSES: f64 = 250_000.0;

/// The default cells per axis for `swept` coordinates: `DEFAULT_POSES^(1/swept)`, at least 2.
pub fn default_resolution(swept: usize) -> usize {
    let k = i32::try_from(swept.max(1)).unwrap_or(1);
    (DEFAULT_POSES.powf(1.0 / f64::from(k)).floor() as usize).max(2)
}

/// A checked run: the model, its sweep and the settings; nothing computed yet.
pub struct Plan {
    model: InterpretedMap,
    sweep: Sweep,
    figures: FigureConfig,
    certifier: Option<Certifier>,
    out: PathBuf,
}

/// Checks every input (the model compiles, the slice and options are valid, the output
/// directory is usable).
///
/// # Errors
/// One line naming the option (or the model's diagnostics).
pub fn plan(args: &WorkspaceArgs) -> Result<Plan, String> {
    let src = Source::read(&args.model, None).map_err(|e| format!("error: {e}"))?;
    let (m, kin) = src.compile().map_err(|e| e.to_string())?;
    let params = load_params(&m, &args.params).map_err(|e| format!("--params: {e}"))?;
    let length = quantity(&args.length, Dim::LENGTH, "--length")?;
    if length <= 0.0 {
        return Err(format!("--length: must be positive, not `{}`", args.length));
    }
    if !(args.singular_below > 0.0 && args.singular_below < 1.0) {
        return Err(format!(
            "--singular-below: must lie in (0, 1), not {}",
            args.singular_below
        ));
    }
    let figures = FigureConfig {
        characteristic_length: length,
        singular_below: args.singular_below,
    };
    let certifier = if args.certify {
        let config = CertifyConfig {
            characteristic_length: length,
            singular_below: args.singular_below,
            max_boxes: args.max_boxes,
            ..CertifyConfig::default()
        };
        Some(Certifier::new(&m, &kin, &params, &config).map_err(|e| format!("--certify: {e}"))?)
    } else {
        None
    };
    let model = InterpretedMap::new(&m, kin, params);
    let robot = model.robot();
    let entries = match &args.slice {
        Some(text) => parse_slice(text, &robot)?,
        None => Vec::new(),
    };
    let (fixed, ranges) = split_entries(&entries);
    let swept = robot.n().saturating_sub(fixed.len());
    if swept == 0 {
        return Err("--slice: every coordinate is fixed; leave at least one swept".into());
    }
    let resolution = args.resolution.unwrap_or_else(|| default_resolution(swept));
    if resolution == 0 {
        return Err("--resolution: must be at least 1".into());
    }
    let sweep = Sweep::new(&robot, &fixed, &ranges, resolution).map_err(|e| match e {
        pkm::analysis::SweepError::Size(_) => format!("--resolution: {e}"),
        _ => format!("--slice: {e}"),
    })?;
    if args.out.exists() && !args.out.is_dir() {
        return Err(format!(
            "--out: `{}` exists and is not a directory",
            args.out.display()
        ));
    }
    Ok(Plan {
        model,
        sweep,
        figures,
        certifier,
        out: args.out.clone(),
    })
}

/// Runs a checked plan and writes its files; returns the study and the files written.
///
/// # Errors
/// A one-line message when a file cannot be written.
pub fn execute(plan: &Plan) -> Result<(Study, Vec<PathBuf>), String> {
    let study = workspace_study::run(
        &plan.model,
        plan.certifier.as_ref(),
        &plan.sweep,
        &plan.figures,
        Marks::default(),
    )
    .map_err(|e| e.to_string())?;
    let files = workspace_study::write(&study, &plan.out).map_err(|e| e.to_string())?;
    Ok((study, files))
}

/// The paths of `files` relative to `dir` when inside it, for the closing line.
pub fn shown(files: &[PathBuf], dir: &Path) -> String {
    files
        .iter()
        .map(|f| f.strip_prefix(dir).unwrap_or(f).display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}
