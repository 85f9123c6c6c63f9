//! The main job's workspace section: H4 at theta = 0 and z = -400 mm with the paper's Table 2
//! grid drawn on it, and the Delta at z = -900 mm, each sampled through the generated robot
//! and certified on the model file's graph ([`crate::workspace_study`]).

use std::fmt::Write as _;
use std::path::Path;

use pkm::analysis::{FigureConfig, MapModel, Sweep};
use pkm::calibration::RobotModel;
use pkm::robots::{delta, h4};
use pkm_codegen::certify::{Certifier, CertifyConfig};

use crate::experiment::table2_grid;
use crate::workspace_study::{self, Marks, Study, StudyError};

/// Cells per swept coordinate of the report's slices.
const CELLS: usize = 200;
/// Bisection depth of the report's certification: boxes down to 1/256 of the slice per side
/// (4.7 mm on H4's, 9.4 mm on the Delta's), enough for the pictures at a few seconds.
const DEPTH: u32 = 16;

/// One robot's slice: its generated model, its model file and the slice.
struct Slice<'a> {
    model: &'a dyn MapModel,
    source: &'static str,
    name: &'static str,
    fixed: Vec<(String, f64)>,
    marks: Marks,
}

/// Why the section failed.
#[derive(Debug, thiserror::Error)]
pub enum SectionError {
    /// The study failed.
    #[error(transparent)]
    Study(#[from] StudyError),
    /// The model file does not compile (a bug: the same file built the generated robot).
    #[error("{0}")]
    Model(String),
}

/// Runs one slice into `dir/sub`.
fn study(slice: &Slice<'_>, dir: &Path, sub: &str) -> Result<(Study, Vec<String>), SectionError> {
    let config = FigureConfig::default();
    let (model, kin) =
        pkm_codegen::pipeline::front_end(slice.source, slice.name).map_err(SectionError::Model)?;
    let certify = CertifyConfig {
        characteristic_length: config.characteristic_length,
        singular_below: config.singular_below,
        max_depth: DEPTH,
        ..CertifyConfig::default()
    };
    let certifier = Certifier::new(&model, &kin, &model.nominal_slots(), &certify)
        .map_err(|e| SectionError::Model(e.to_string()))?;
    let sweep = Sweep::new(&slice.model.robot(), &slice.fixed, &[], CELLS)
        .map_err(|e| SectionError::Model(e.to_string()))?;
    let s = workspace_study::run(
        slice.model,
        Some(&certifier),
        &sweep,
        &config,
        slice.marks.clone(),
    )?;
    let files = workspace_study::write(&s, &dir.join(sub))?;
    let names = files
        .iter()
        .filter_map(|f| f.strip_prefix(dir).ok())
        .map(|f| f.display().to_string())
        .collect();
    Ok((s, names))
}

/// The section's markdown and the files it wrote (relative to `dir`).
///
/// # Errors
/// [`SectionError`] when a file cannot be written.
pub fn section(dir: &Path) -> Result<(String, Vec<String>), SectionError> {
    let h4_model = RobotModel::<h4::Robot, 4, 1>::new();
    let delta_model = RobotModel::<delta::Robot, 3, 1>::new();
    let mut grid: Vec<(f64, f64)> = table2_grid().iter().map(|x| (x[0], x[1])).collect();
    grid.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    grid.dedup();
    let slices = [
        (
            Slice {
                model: &h4_model,
                source: include_str!("../../robots/h4.robot"),
                name: "robots/h4.robot",
                fixed: vec![("z".into(), -0.4), ("theta".into(), 0.0)],
                marks: Marks {
                    points: grid,
                    label: "Table 2 locations (x, y)".into(),
                },
            },
            "workspace_h4",
        ),
        (
            Slice {
                model: &delta_model,
                source: include_str!("../../robots/delta.robot"),
                name: "robots/delta.robot",
                fixed: vec![("z".into(), -0.9)],
                marks: Marks::default(),
            },
            "workspace_delta",
        ),
    ];
    let mut text = String::from(
        "\n## Beyond the paper: workspace, singularity and accuracy maps\n\nEach slice is sampled at \
         cell centres through the generated robot (`pkm::analysis`), then its region is \
         certified by interval arithmetic on the model file's graph (`pkm_codegen::certify`): \
         the certified boxes are proven reachable and regular at every pose, a lower bound of \
         the regular area; the check counts the samples that would contradict a box (docs/analysis.md).\n",
    );
    let mut files = Vec::new();
    for (slice, sub) in &slices {
        let (s, mut names) = study(slice, dir, sub)?;
        text.push('\n');
        text.push_str(&workspace_study::summary_markdown(&s, 3));
        let pictures: Vec<&String> = names.iter().filter(|n| n.ends_with(".svg")).collect();
        let _ = writeln!(
            text,
            "\nPictures: {}.",
            pictures
                .iter()
                .map(|p| format!("[{p}]({p})"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        files.append(&mut names);
    }
    Ok((text, files))
}
