//! # pkm
//!
//! pkm is a compiler for parallel-robot (parallel kinematic machine) models:
//! a model file describing the chains, motors and redundant sensors of a
//! robot is turned into Rust code for its inverse kinematics, closure
//! equations, Jacobians and redundant-sensor models.
//!
//! This is the crate users depend on. It holds:
//!
//! - [`parallel_robot!`], which compiles a model file into a robot module at
//!   build time (from `pkm-macros`);
//! - [`robots`], the robots of the pkm repository, compiled by it;
//! - the runtime that generated code calls, re-exported from `pkm-runtime`
//!   under the same paths: [`ParallelRobot`], the trait every generated robot
//!   implements, so that forward kinematics ([`fkm`](mod@fkm)), controllers
//!   ([`control`]) and simulation are written once; [`linalg`],
//!   allocation-free linear algebra (Jacobian solves with a conditioning
//!   check, the TEJ for redundant sensing); [`Error`], returned instead of
//!   panicking on any bad input; and, with `std`, offline geometric
//!   [`calibration`] and parameter files.
//!
//! Everything except [`calibration`] is generic over
//! `T: nalgebra::RealField + Copy` (f32 and f64) and uses fixed-size matrices
//! only, so no function allocates. [`calibration`] is offline code in `f64`
//! with dynamic sizes: it allocates, and it does not panic either.
//!
//! The default feature `std` adds [`calibration`], parameter files and [`rng`].
//! Without it (`default-features = false`) the crate is `#![no_std]`: the
//! robots, forward kinematics, the TEJ and the controllers remain, with their
//! math (`sin`, `sqrt`, ...) through `libm`. The features are pkm-runtime's,
//! forwarded.

#![cfg_attr(not(feature = "std"), no_std)]

// Lets the robots generated inside this crate name it as `::pkm`, like outside users do.
extern crate self as pkm;

// The runtime under the paths users and generated code name (`pkm::linalg`, `pkm::Error`,
// `pkm::__private`, ...): every public name of pkm-runtime's root, listed (a glob would copy
// nalgebra's whole documentation into pkm's); tests/tests/reexports.rs checks the list.
#[cfg(feature = "analysis")]
#[doc(inline)]
pub use pkm_runtime::analysis;
#[cfg(feature = "std")]
#[doc(inline)]
pub use pkm_runtime::calibration;
#[cfg(feature = "params-file")]
#[doc(inline)]
pub use pkm_runtime::params_file;
#[doc(inline)]
pub use pkm_runtime::{control, dynamics, error, fkm, linalg, robot, rotation, spheres, step};

#[doc(hidden)]
pub use pkm_runtime::__private;

pub use pkm_runtime::nalgebra;
#[cfg(feature = "std")]
pub use pkm_runtime::rng;

pub use pkm_runtime::{
    CartesianPd, Command, ControlStep, Controller, Error, Fault, FaultConfig, FkmConfig,
    FkmSolution, Jacobians, JointPd, Mode, ParallelRobot, PidController, PidGains,
    RedundantFkmConfig, RedundantPd, Result, RobotDynamics, RobotFrame, SensorInfo, SensorMonitor,
    Status, Tej, fkm_redundant,
};

pub use pkm_macros::parallel_robot;

pub mod robots;
