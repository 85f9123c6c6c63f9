//! Workspace, singularity and accuracy maps of a robot (std, multi-core).
//!
//! A [`Sweep`] lays a grid over the declared pose ranges (some coordinates fixed: a slice);
//! [`sample_map`] classifies every pose (regular, near a parallel or a serial singularity,
//! unreachable by a chain, a joint out of its range) and measures it ([`PoseFigures`]: the
//! conditioning of `J_x` and `J_q`, the dexterity and velocity amplification of `J`, the tool
//! error per encoder count with and without the redundant sensors); [`Summary`] gives the
//! volumes and each figure's distribution. The definitions are in [`figures`](mod@figures) and
//! docs/analysis.md; any [`MapModel`] works, [`crate::calibration::RobotModel`] adapts every
//! generated robot.
//!
//! With a generated robot (the test `tests/tests/analysis.rs` and `pkm-bench`'s `analysis`
//! bench run this):
//!
//! ```text
//! use pkm::analysis::{FigureConfig, MapModel, Summary, Sweep, sample_map};
//! let model = pkm::calibration::RobotModel::<pkm::robots::delta::Robot, 3, 1>::new();
//! let sweep = Sweep::new(&model.robot(), &[("z".into(), -0.8)], &[], 200)?;
//! let map = sample_map(&model, &sweep, &FigureConfig::default(), &|_| {});
//! println!("{} m^2 regular", Summary::of(&map).regular_volume);
//! ```

mod dense;
pub mod figures;
pub mod map;
pub mod model;
pub mod summary;
pub mod sweep;

pub use figures::{Accuracy, FigureConfig, FigureWork, PoseClass, PoseFigures};
pub use map::{WorkspaceMap, configuration_figures, pose_figures, sample_map};
pub use model::{MapModel, MapRobot, MapSensor, PoseJacobians, Refusal};
pub use summary::{Distribution, FIGURES, Summary};
pub use sweep::{Axis, MAX_SAMPLES, Sweep, SweepError};
