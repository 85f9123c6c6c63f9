//! `pkm-sim`: the project's main job. Reproduces the simulation and the accuracy experiment of
//! Marquet, Company, Krut and Pierrot, "Enhancing Parallel Robots Accuracy with Redundant
//! Sensors" (ICRA 2002) on the compiled H4 model, and goes beyond it (Cartesian control on the
//! redundant FKM, Monte Carlo over error draws, a richer sensor set).
//!
//! Stages, one module each: [`errors`] (geometric error draws), [`lumped`] (the hand-written
//! reference dynamics), [`plant`] (the real robot's dynamic simulation), [`equilibrium`]
//! (quasi-static rest poses of each law), [`scenario`] (time runs: Figures 11-13), [`experiment`]
//! (Tables 2-3 and Monte Carlo), [`stats`], [`svg`] (plots, through `plotters`), [`report`]
//! (markdown, CSV, SVG), [`tracking`] (computed torque vs PID on one move), [`workspace`] (home
//! pose and grid of any robot), [`progress`] (stderr), [`parallel`] (the thread pool) and
//! [`parameters`] (the parameter lines of `pkm-sim summary`); [`campaign`] simulates
//! calibration measurements (the example data file), [`calibration_study`] and
//! [`calibration_report`] the report's calibration section.

pub mod calibration_report;
pub mod calibration_study;
pub mod campaign;
pub mod conservative;
pub mod delegate;
pub mod equilibrium;
pub mod errors;
pub mod experiment;
pub mod generic;
/// SVG heat maps and class maps of a workspace map sweeping two pose coordinates.
pub mod heat_map;
pub mod lumped;
/// CSV tables of a workspace map: one row per pose, one row per certified or refused box.
pub mod map_csv;
pub mod parallel;
pub mod parameters;
pub mod plant;
pub mod progress;
pub mod report;
/// The seeded generator of every run: the workspace's one ([`pkm::rng`]).
pub use pkm::rng;
pub mod scenario;
pub mod stats;
pub mod svg;
pub mod tracking;
pub mod workspace;
pub mod workspace_report;
pub mod workspace_study;
