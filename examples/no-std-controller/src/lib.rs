//! A `#![no_std]` library running the redundant-sensor controller of Marquet et al.
//! (ICRA 2002) on the H4 robot in `f32`, the way it would run on an embedded board with an
//! f32 FPU and no operating system.
//!
//! It depends on `pkm` with `default-features = false`: the robot is compiled by
//! [`pkm::parallel_robot!`] inside this crate ([`h4`]), the controller, the FKM and the TEJ
//! come from `pkm`, and every `sin`, `sqrt`, `atan2` goes through `libm`. Nothing allocates:
//! [`run`] writes into a buffer the caller owns.
//!
//! ```
//! use no_std_controller::{Sample, run};
//!
//! let mut trace = [Sample::<f32>::default(); 200];
//! run(&mut trace)?;
//! assert!(trace[199].torque.iter().all(|u| u.is_finite()));
//! # Ok::<(), pkm::Error>(())
//! ```

#![no_std]

use pkm::ParallelRobot;
use pkm::control::{PidGains, RedundantPd};
use pkm::fkm::{FkmConfig, fkm};
use pkm::nalgebra::{self, RealField, SVector, Vector4};

pkm::parallel_robot!(pub mod h4 = "../../robots/h4.robot");

/// Control period (s): 1 kHz.
pub const DT: f64 = 1e-3;

/// Joint inertia of the simulated plant (kg m^2).
pub const INERTIA: f64 = 0.02;

/// Closed-loop bandwidth (rad/s): a triple pole at 10 Hz.
pub const BANDWIDTH: f64 = 2.0 * core::f64::consts::PI * 10.0;

/// One control period of [`run`]: the real pose and the command.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample<T> {
    /// Real pose `(x, y, z, theta)` (m, m, m, rad): the FKM of the real geometry at the
    /// motor positions the step read.
    pub x: [T; 4],
    /// The controller's motor commands (N m).
    pub torque: [T; 4],
}

/// Desired pose and velocity at time `t` (s): a 20 mm circle in the horizontal plane at
/// 1 Hz around `(0.05, -0.05, -0.40)`, with `theta` swinging by 0.1 rad around 0.2 rad.
pub fn trajectory<T: RealField + Copy>(t: T) -> (Vector4<T>, Vector4<T>) {
    let c = |v: f64| -> T { nalgebra::convert(v) };
    let w = c(2.0 * core::f64::consts::PI);
    let (s, co) = ((w * t).sin(), (w * t).cos());
    let x_d = Vector4::new(
        c(0.05) + c(0.02) * co,
        c(-0.05) + c(0.02) * s,
        c(-0.40),
        c(0.2) + c(0.1) * s,
    );
    let xd_dot = Vector4::new(
        -c(0.02) * w * s,
        c(0.02) * w * co,
        T::zero(),
        c(0.1) * w * co,
    );
    (x_d, xd_dot)
}

/// Runs `trace.len()` periods of the redundant controller on [`trajectory`], from rest on
/// the trajectory, and records each period in `trace`; `T` is `f32` on the target (`f64`
/// gives the reference the tests measure the f32 error against).
///
/// The controller uses the nominal H4; the plant is a "real" H4 whose forearm 1 is 5 mm
/// longer, one inertia ([`INERTIA`]) per motor, integrated by semi-implicit Euler at
/// [`DT`]. Its pose is the FKM of the real geometry and its gripper reading the RKM.
///
/// # Errors
/// The first [`pkm::Error`] of the IKM, the FKM or a controller step.
pub fn run<T: RealField + Copy>(trace: &mut [Sample<T>]) -> pkm::Result<()> {
    type H4 = h4::Robot;
    let c = |v: f64| -> T { nalgebra::convert(v) };
    let nominal = h4::Params::<T>::nominal();
    let mut real = nominal;
    real.L[0] += c(0.005);
    let (inertia, w, dt) = (c(INERTIA), c(BANDWIDTH), c(DT));
    let gains = PidGains::uniform(
        c(3.0) * inertia * w * w,
        inertia * w * w * w,
        c(3.0) * inertia * w,
    );
    let mut ctl = RedundantPd::<H4, T, 4, 1>::new(nominal, gains);
    let config = FkmConfig::default();

    let (x0, _) = trajectory(T::zero());
    let mut q = <H4 as ParallelRobot<T, 4, 1>>::ikm(&nominal, &x0)?;
    let mut q_dot = SVector::<T, 4>::zeros();
    let mut x = x0;
    for (k, sample) in trace.iter_mut().enumerate() {
        let (x_d, xd_dot) = trajectory(c(k as f64 * DT));
        x = fkm::<H4, T, 4, 1>(&real, &q, &x, &config)?.pose;
        let r = <H4 as ParallelRobot<T, 4, 1>>::rkm(&real, &x, &q);
        let cmd = ctl.step(&x_d, &xd_dot, &q, Some(&r), dt)?;
        q_dot += cmd.torque * (dt / inertia);
        q += q_dot * dt;
        *sample = Sample {
            x: x.into(),
            torque: cmd.torque.into(),
        };
    }
    Ok(())
}
