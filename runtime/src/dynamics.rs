//! Rigid-body dynamics in motor space: the [`RobotDynamics`] trait that robots whose model
//! file declares inertial data implement (generated), so that plants, feed-forward and
//! computed-torque control are written once for every robot.
//!
//! The generated part is [`DynamicsTerms`], the model-specific derivatives of the chains cut at
//! their closures (coordinates `z = (x, q)`); a [`Configuration`] closes the chains and
//! assembles what [`RobotDynamics`] returns (docs/dynamics.md):
//!
//! - `b = -J_x^-1 D2f[v, v]` with `v = (xd, qd)`, so `xdd = J qdd + b`;
//! - `M = J^T M_xx J + J^T M_xq + M_xq^T J + M_qq`;
//! - `tau = J^T F_x + F_q + viscous qd + coulomb sign(qd)`, with `(F_x, F_q) = M_z (xdd, qdd) + h`,
//!   by virtual work (`delta x = J delta q`); `sign(0) = 0` (exact, not smoothed);
//! - `T = (xd, qd)^T M_z (xd, qd) / 2`, `V` generated.
//!
//! Conventions: `x` is the pose and `q` the motors of one consistent configuration (the caller
//! holds both, e.g. a plant tracking `x = FKM(q)`); `xd`, `qd`, `qdd` are their first and second
//! time derivatives; SI units throughout (torques in N m for revolute motors, forces in N for
//! prismatic ones; energies in J).

use nalgebra::{RealField, SMatrix, SVector};

use crate::error::{Error, Result};
use crate::linalg;
use crate::robot::{Jacobians, ParallelRobot};

/// The model-specific terms of a robot's dynamics, generated from its model file's inertial
/// data, on the chains cut at their closures (coordinates `z = (x, q)`, rates `v = (xd, qd)`).
/// The free functions of this module assemble [`RobotDynamics`] from them.
pub trait DynamicsTerms<T: RealField + Copy, const N: usize, const R: usize>:
    ParallelRobot<T, N, R>
{
    /// `D2f[v, v]`: the closures' second directional derivative along `v` (`N`), so that
    /// `J_x xdd = J_q qdd - D2f[v, v]`.
    fn closure_acceleration(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
        xd: &SVector<T, N>,
        qd: &SVector<T, N>,
    ) -> SVector<T, N>;

    /// The blocks `[M_xx, M_xq, M_qq]` of the mass matrix in `z` (`M_qx = M_xq^T`).
    fn inertia_blocks(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
    ) -> [SMatrix<T, N, N>; 3];

    /// `(h_x, h_q)`: the forces in `z` at zero acceleration (velocity terms and weight).
    fn inertial_forces(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
        xd: &SVector<T, N>,
        qd: &SVector<T, N>,
    ) -> (SVector<T, N>, SVector<T, N>);

    /// The gravitational potential energy (J), zero at the base origin.
    fn gravity_potential(p: &Self::Params, x: &SVector<T, N>, q: &SVector<T, N>) -> T;

    /// `(viscous, coulomb)` per motor.
    fn friction_coefficients(p: &Self::Params) -> (SVector<T, N>, SVector<T, N>);
}

/// The result, unless it has a non-finite entry.
fn finite_result<T: RealField + Copy, const A: usize, const B: usize>(
    m: SMatrix<T, A, B>,
) -> Result<SMatrix<T, A, B>> {
    linalg::check_finite("result", &m).map(|()| m)
}

/// A configuration `(x, q)` with its velocity Jacobians, where the generated terms are
/// closed into the motor-space dynamics of [`RobotDynamics`].
pub struct Configuration<'a, Rb, T, const N: usize, const R: usize>
where
    Rb: DynamicsTerms<T, N, R> + ?Sized,
    T: RealField + Copy,
{
    p: &'a Rb::Params,
    x: SVector<T, N>,
    q: SVector<T, N>,
    jac: Jacobians<T, N>,
}

impl<'a, Rb, T, const N: usize, const R: usize> Configuration<'a, Rb, T, N, R>
where
    Rb: DynamicsTerms<T, N, R> + ?Sized,
    T: RealField + Copy,
{
    /// The configuration `(x, q)` of geometry `p`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite `x` or `q`, [`Error::Singular`] at a parallel
    /// singularity (from [`ParallelRobot::jacobians`]).
    pub fn new(p: &'a Rb::Params, x: &SVector<T, N>, q: &SVector<T, N>) -> Result<Self> {
        let jac = Rb::jacobians(p, x, q)?;
        Ok(Configuration {
            p,
            x: *x,
            q: *q,
            jac,
        })
    }

    /// `b = -J_x^-1 D2f[v, v]` with `v = (xd, qd)` ([`RobotDynamics::acceleration_bias`]).
    ///
    /// # Errors
    /// [`Error::NonFinite`] for non-finite rates, [`Error::Singular`] at a parallel singularity.
    pub fn acceleration_bias(
        &self,
        xd: &SVector<T, N>,
        qd: &SVector<T, N>,
    ) -> Result<SVector<T, N>> {
        linalg::check_finite("pose rate", xd)?;
        linalg::check_finite("joint rate", qd)?;
        let d2 = Rb::closure_acceleration(self.p, &self.x, &self.q, xd, qd);
        linalg::solve_checked(&self.jac.jx, &(-d2))
    }

    /// `M = J^T M_xx J + J^T M_xq + M_xq^T J + M_qq` ([`RobotDynamics::mass_matrix`]).
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite result.
    pub fn mass_matrix(&self) -> Result<SMatrix<T, N, N>> {
        let j = &self.jac.j;
        let [mxx, mxq, mqq] = Rb::inertia_blocks(self.p, &self.x, &self.q);
        let cross = j.transpose() * mxq;
        finite_result(j.transpose() * mxx * j + cross + cross.transpose() + mqq)
    }

    /// `tau = J^T F_x + F_q + friction`, `(F_x, F_q) = M_z (J qdd + b, qdd) + h`
    /// ([`RobotDynamics::inverse_dynamics`]).
    ///
    /// # Errors
    /// As [`acceleration_bias`](Self::acceleration_bias), and [`Error::NonFinite`] for a
    /// non-finite `qdd` or result.
    pub fn inverse_dynamics(
        &self,
        qd: &SVector<T, N>,
        qdd: &SVector<T, N>,
    ) -> Result<SVector<T, N>> {
        linalg::check_finite("joint acceleration", qdd)?;
        let (p, x, q, j) = (self.p, &self.x, &self.q, &self.jac.j);
        let xd = j * qd;
        let xdd = j * qdd + self.acceleration_bias(&xd, qd)?;
        let [mxx, mxq, mqq] = Rb::inertia_blocks(p, x, q);
        let (hx, hq) = Rb::inertial_forces(p, x, q, &xd, qd);
        let fx = mxx * xdd + mxq * qdd + hx;
        let fq = mxq.transpose() * xdd + mqq * qdd + hq;
        let (viscous, coulomb) = Rb::friction_coefficients(p);
        let sign = qd.map(|v| {
            if v > T::zero() {
                T::one()
            } else if v < T::zero() {
                -T::one()
            } else {
                T::zero()
            }
        });
        finite_result(
            j.transpose() * fx + fq + viscous.component_mul(qd) + coulomb.component_mul(&sign),
        )
    }

    /// `qdd = M^-1 (tau - inverse_dynamics(qd, 0))` ([`RobotDynamics::forward_dynamics`]),
    /// with this configuration's one Jacobian solve for both terms.
    ///
    /// # Errors
    /// As [`inverse_dynamics`](Self::inverse_dynamics), and [`Error::Singular`] when the
    /// mass matrix is not positive definite.
    pub fn forward_dynamics(
        &self,
        qd: &SVector<T, N>,
        tau: &SVector<T, N>,
    ) -> Result<SVector<T, N>> {
        let bias = self.inverse_dynamics(qd, &SVector::zeros())?;
        solve_mass(self.mass_matrix()?, &(tau - bias))
    }

    /// `T = (xd, qd)^T M_z (xd, qd) / 2` with `xd = J qd` ([`RobotDynamics::kinetic_energy`]).
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite `qd` or result.
    pub fn kinetic_energy(&self, qd: &SVector<T, N>) -> Result<T> {
        linalg::check_finite("joint rate", qd)?;
        let xd = self.jac.j * qd;
        let [mxx, mxq, mqq] = Rb::inertia_blocks(self.p, &self.x, &self.q);
        let two: T = nalgebra::convert(2.0);
        let energy = (xd.dot(&(mxx * xd)) + two * xd.dot(&(mxq * qd)) + qd.dot(&(mqq * qd))) / two;
        finite_result(SMatrix::<T, 1, 1>::new(energy)).map(|e| e[0])
    }
}

/// `V(x, q)` ([`RobotDynamics::potential_energy`]), defined at singularities too.
///
/// # Errors
/// [`Error::NonFinite`] for non-finite input or result.
pub fn potential_energy<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    x: &SVector<T, N>,
    q: &SVector<T, N>,
) -> Result<T>
where
    Rb: DynamicsTerms<T, N, R> + ?Sized,
    T: RealField + Copy,
{
    linalg::check_finite("pose", x)?;
    linalg::check_finite("joints", q)?;
    finite_result(SMatrix::<T, 1, 1>::new(Rb::gravity_potential(p, x, q))).map(|e| e[0])
}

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
        solve_mass(Self::mass_matrix(p, x, q)?, &(tau - bias))
    }
}

/// `mass^-1 rhs` by Cholesky; [`Error::Singular`] (`condition` infinite) when `mass` is not
/// positive definite.
fn solve_mass<T: RealField + Copy, const N: usize>(
    mass: SMatrix<T, N, N>,
    rhs: &SVector<T, N>,
) -> Result<SVector<T, N>> {
    let cholesky = mass.cholesky().ok_or(Error::Singular {
        condition: f64::INFINITY,
    })?;
    Ok(cholesky.solve(rhs))
}
