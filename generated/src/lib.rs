//! # pkm
//!
//! pkm is a compiler for parallel-robot (parallel kinematic machine) models:
//! a model file describing the chains, motors and redundant sensors of a
//! robot is turned into Rust code for its inverse kinematics, closure
//! equations, Jacobians and redundant-sensor models.
//!
//! This crate holds the runtime that the generated code relies on and the
//! instantiated robots:
//!
//! - [`ParallelRobot`], the trait every generated robot implements, so that
//!   forward kinematics, controllers and simulation are written once;
//! - [`linalg`], allocation-free linear algebra: Jacobian solves with a
//!   conditioning check and the TEJ (pseudo-inverse of the extended Jacobian
//!   `[I; H]`) for redundant sensing;
//! - [`Error`], returned instead of panicking on any bad input;
//! - [`calibration`], offline geometric calibration of the parameter slots
//!   from measured poses and redundant readings.
//!
//! Everything except [`calibration`] is generic over
//! `T: nalgebra::RealField + Copy` (f32 and f64) and uses fixed-size matrices
//! only, so no function allocates. [`calibration`] is offline code in `f64`
//! with dynamic sizes: it allocates, and it does not panic either.

//!
//! The default feature `std` adds [`calibration`], parameter files and [`rng`].
//! Without it (`default-features = false`) the crate is `#![no_std]`: the
//! robots, forward kinematics, the TEJ and the controllers remain, with their
//! math (`sin`, `sqrt`, ...) through `libm`.

#![cfg_attr(not(feature = "std"), no_std)]

// Lets code generated inside this crate name it as `::pkm`, like outside users do.
extern crate self as pkm;

#[cfg(feature = "std")]
pub mod calibration;
pub mod control;
pub mod dynamics;
pub mod error;
pub mod fkm;
pub mod linalg;
#[cfg(feature = "params-file")]
pub mod params_file;
pub mod robot;
pub mod rotation;

pub mod robots;
pub mod step;
pub use pkm_macros::parallel_robot;
#[cfg(feature = "std")]
/// The workspace's seeded generator (PCG64 MCG over `rand`), shared with the code
/// generator, the simulation and the tests.
pub use pkm_rng as rng;

#[doc(hidden)]
#[path = "private.rs"]
pub mod __private;

pub use control::{
    CartesianPd, Command, Controller, Fault, FaultConfig, JointPd, Mode, PidController, PidGains,
    RedundantPd, SensorMonitor, Status,
};
pub use dynamics::RobotDynamics;
pub use error::{Error, Result};
pub use fkm::{FkmConfig, FkmSolution, RedundantFkmConfig, fkm, fkm_redundant};
pub use nalgebra;
pub use robot::{ControlStep, Jacobians, ParallelRobot, SensorInfo, Tej};
pub use rotation::RobotFrame;
