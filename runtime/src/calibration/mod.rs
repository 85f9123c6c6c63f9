//! Geometric calibration: identify the parameter slots of a robot from measured poses and
//! redundant readings (offline code: it allocates, it never panics).
//!
//! - `data`: measurements from CSV files (header by joint, pose and sensor names; feature
//!   `calibration-data`);
//! - [`config`], [`error`](mod@error), [`residuals`]: the settings, the failures and the residual
//!   summaries of an identification;
//! - [`observation`]: what was measured at each calibration pose;
//! - [`model`]: the robot as calibration sees it ([`CalibrationModel`], dynamic sizes, `f64`),
//!   with [`RobotModel`] adapting every [`ParallelRobot`](crate::ParallelRobot);
//! - [`identify`](mod@identify): weighted Levenberg-Marquardt over the parameters (the
//!   residuals and their validation in the internal `problem` module);
//! - [`identifiability`](mod@identifiability): SVD rank, condition, observability index, held set and the named
//!   unidentifiable combinations;
//! - [`cross_validation`]: the held-out check (k-fold over the measurements);
//! - [`selection`]: greedy D-optimal choice of calibration poses;
//! - [`weak`]: the directions the data see no better than the priors, the gauge freedoms
//!   and the measurements that would resolve them.
//!
//! The method and its equations are in `docs/calibration.md`.

mod analysis;
pub mod config;
pub mod cross_validation;
#[cfg(feature = "calibration-data")]
pub mod data;
pub mod error;
pub mod identifiability;
pub mod identify;
pub mod model;
pub mod observation;
mod problem;
pub mod residuals;
pub mod selection;
mod terms;
#[cfg(test)]
mod tests;
mod validation;
pub mod weak;

pub use config::CalibrationConfig;
pub use cross_validation::{CrossValidation, cross_validate};
pub use error::CalibrationError;
pub use identifiability::{
    Gauge, IdentifiabilityReport, NullDirection, Recommendation, WeakDirection,
};
pub use identify::{Calibration, identifiability, identify};
pub use model::{CalibrationModel, Linearisation, RobotModel, SensorSpec};
pub use observation::{Distance, Measured, Measurements, Observation};
pub use residuals::{ResidualKind, ResidualSummary};
pub use selection::{observability, select_poses};
