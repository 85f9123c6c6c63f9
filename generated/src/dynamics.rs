//! Rigid-body dynamics in motor space: the [`RobotDynamics`] trait that robots whose model
//! file declares inertial data implement (generated), so that plants, feed-forward and
//! computed-torque control are written once for every robot.
//!
//! Conventions: `x` is the pose and `q` the motors of one consistent configuration (the caller
//! holds both, e.g. a plant tracking `x = FKM(q)`); `xd`, `qd`, `qdd` are their first and second
//! time derivatives; SI units throughout (torques in N m for revolute motors, forces in N for
//! prismatic ones; energies in J).

use nalgebra::{RealField, SMatrix, SVector};

use crate::error::{Error, Result};
use crate::robot::ParallelRobot;

/// Dynamics of a parallel robot with `N` motors and `R` redundant sensors.
pub trait RobotDynamics<T: RealField + Copy, const N: usize, const R: usize>:
    ParallelRobot<T, N, R>
{
    /// Acceleration bias `b` of the closure: `xdd = J qdd + b(x, q, xd, qd)` (`N`), from the
    /// second time derivative of the closure equations.
    ///
    /// # Errors
    /// [`Error::Singular`] at a parallel singularity, [`Error::NonFinite`] on non-finite input.
    fn acceleration_bias(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
        xd: &SVector<T, N>,
        qd: &SVector<T, N>,
    ) -> Result<SVector<T, N>>;

    /// Motor-space mass matrix `M(x, q)` (`N x N`, symmetric positive definite).
    ///
    /// # Errors
    /// As [`acceleration_bias`](Self::acceleration_bias).
    fn mass_matrix(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
    ) -> Result<SMatrix<T, N, N>>;

    /// Inverse dynamics: the motor torques `tau = M qdd + c(x, q, qd) + g(x, q) + friction(qd)`
    /// that produce the motion `(q, qd, qdd)` (`N`).
    ///
    /// # Errors
    /// As [`acceleration_bias`](Self::acceleration_bias).
    fn inverse_dynamics(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        qdd: &SVector<T, N>,
    ) -> Result<SVector<T, N>>;

    /// Kinetic energy of every moving body (J).
    ///
    /// # Errors
    /// As [`acceleration_bias`](Self::acceleration_bias).
    fn kinetic_energy(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
    ) -> Result<T>;

    /// Gravitational potential energy of every moving body (J), zero at the base origin.
    ///
    /// # Errors
    /// [`Error::NonFinite`] on non-finite input.
    fn potential_energy(p: &Self::Params, x: &SVector<T, N>, q: &SVector<T, N>) -> Result<T>;

    /// Forward dynamics: `qdd = M^-1 (tau - inverse_dynamics(q, qd, 0))` (`N`), by a Cholesky
    /// solve of the mass matrix.
    ///
    /// # Errors
    /// [`Error::Singular`] (`condition` infinite) when the mass matrix is not positive definite,
    /// and the errors of [`inverse_dynamics`](Self::inverse_dynamics).
    fn forward_dynamics(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        tau: &SVector<T, N>,
    ) -> Result<SVector<T, N>> {
        let bias = Self::inverse_dynamics(p, x, q, qd, &SVector::zeros())?;
        let mass = Self::mass_matrix(p, x, q)?;
        let cholesky = mass.cholesky().ok_or(Error::Singular {
            condition: f64::INFINITY,
        })?;
        Ok(cholesky.solve(&(tau - bias)))
    }
}
