//! Control laws: what turns a step's setpoint and measurements into the
//! `N` joint errors `e` that the shared PID acts on.
//!
//! | law | joint error `e` | reads sensors |
//! |---|---|---|
//! | [`JointLaw`] | `q_d - q` | no |
//! | [`RedundantLaw`] | `M+(x_d, q_d) [q_d - q; (r_d - r) / ratio]`, `r_d = RKM(x_d, q_d)` | yes |
//! | [`CartesianLaw`] | `J^-1(x_hat, q) (x_d - x_hat)`, `x_hat` = redundant FKM of `(q, r)` | yes |
//!
//! A law that reads the sensors only sees readings that passed the
//! [`SensorMonitor`](super::SensorMonitor); a faulty reading or an error of the
//! law makes the controller use `q_d - q` for that step instead.

use nalgebra::{RealField, SVector};

use super::Mode;
use crate::error::{Error, Result};
use crate::fkm::{RedundantFkmConfig, fkm_redundant};
use crate::linalg;
use crate::robot::ParallelRobot;

/// The redundant readings of a step, once the monitor found them sound.
#[derive(Clone, Copy, Debug)]
pub struct Readings<'a, T, const R: usize> {
    /// The measured readings `r` (`R`, reading units).
    pub r: &'a SVector<T, R>,
    /// The expected readings `r_d = RKM(x_d, q_d)` (`R`, reading units).
    pub r_d: &'a SVector<T, R>,
    /// The sensor ratios (`R`): measured quantity = reading / ratio.
    pub ratio: &'a SVector<T, R>,
}

/// Everything a law may use in one step.
#[derive(Clone, Copy, Debug)]
pub struct LawInput<'a, T, const N: usize, const R: usize> {
    /// The desired pose `x_d` (`N`).
    pub x_d: &'a SVector<T, N>,
    /// The desired joints `q_d = IKM(x_d)` (`N`).
    pub q_d: &'a SVector<T, N>,
    /// The measured motor positions `q` (`N`).
    pub q: &'a SVector<T, N>,
    /// The sound readings, `Some` exactly when the law
    /// [reads the sensors](Law::READS_SENSORS).
    pub readings: Option<Readings<'a, T, R>>,
}

impl<'a, T: Copy, const N: usize, const R: usize> LawInput<'a, T, N, R> {
    /// The readings, or [`Error::NonFinite`] `{ what: "readings" }` when the
    /// step has none (only for a law that does not declare
    /// [`Law::READS_SENSORS`]).
    pub fn readings(&self) -> Result<Readings<'a, T, R>> {
        self.readings.ok_or(Error::NonFinite { what: "readings" })
    }
}

/// A control law of the [`PidController`](super::PidController).
///
/// The controller checks the inputs, computes `q_d = IKM(x_d)` and the
/// desired joint velocity, runs the [`SensorMonitor`](super::SensorMonitor)
/// when [`READS_SENSORS`](Law::READS_SENSORS), asks the law for `e`, and
/// feeds `e` to the PID. The law's [`Memory`](Law::Memory) is committed only
/// when the whole step succeeds, and cleared on a fallback or a reset.
pub trait Law<Rb, T, const N: usize, const R: usize>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    /// The mode reported when the command comes from this law's own error.
    const MODE: Mode;
    /// Whether the law uses the redundant readings (which then go through
    /// the sensor monitor first).
    const READS_SENSORS: bool;
    /// What the law keeps from one step to the next (`()` for none); its
    /// `Default` is the state after a reset or a fallback.
    type Memory: Copy + Default;

    /// The joint error `e` (`N`) of this step, and the memory after it.
    ///
    /// # Errors
    /// Any [`Error`] of the law's own computation; the controller then falls
    /// back to `q_d - q` and reports it as [`Fault::Estimator`](super::Fault::Estimator).
    fn error(
        &self,
        params: &Rb::Params,
        memory: &Self::Memory,
        input: &LawInput<'_, T, N, R>,
    ) -> Result<(SVector<T, N>, Self::Memory)>;
}

/// Joint-space law: `e = q_d - q`; the readings are ignored.
///
/// On the ideal robot the integral term removes every static error
/// (`q -> q_d` gives `x -> x_d`); with geometric errors the pose is
/// `FKM_real(IKM_nominal(x_d))`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointLaw;

impl<Rb, T, const N: usize, const R: usize> Law<Rb, T, N, R> for JointLaw
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    const MODE: Mode = Mode::Joint;
    const READS_SENSORS: bool = false;
    type Memory = ();

    fn error(
        &self,
        _params: &Rb::Params,
        _memory: &(),
        input: &LawInput<'_, T, N, R>,
    ) -> Result<(SVector<T, N>, ())> {
        Ok((input.q_d - input.q, ()))
    }
}

/// The redundant-sensor law of Marquet et al. (ICRA 2002, Figure 2).
///
/// The extended error `[q_d - q; (r_d - r) / ratio]` (`N + R`) is mapped to
/// modified joint errors by the TEJ evaluated at the desired configuration
/// (as in the paper, so no FKM is needed):
///
/// `e = M+(x_d, q_d) [q_d - q; (r_d - r) / ratio]` (`N`),
/// `M+ = (M^T W M)^-1 M^T W`, `M = [I; H]`.
///
/// The PID's derivative acts on the joint velocity error: since
/// `M+ [I; H] = I`, a velocity error consistent with the model is passed
/// unchanged by the TEJ, and the reading is not differentiated. At rest the
/// integral drives `e` to zero, which for one sensor leaves a pose error of
/// about `e_joint / (1 + |j|^2)` (docs/h4.md §2.6), `j` the sensitivity of
/// the measured quantity to the motors.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RedundantLaw;

impl<Rb, T, const N: usize, const R: usize> Law<Rb, T, N, R> for RedundantLaw
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    const MODE: Mode = Mode::Redundant;
    const READS_SENSORS: bool = true;
    type Memory = ();

    fn error(
        &self,
        params: &Rb::Params,
        _memory: &(),
        input: &LawInput<'_, T, N, R>,
    ) -> Result<(SVector<T, N>, ())> {
        let readings = input.readings()?;
        let eq = input.q_d - input.q;
        let er = (readings.r_d - readings.r).component_div(readings.ratio);
        // The fused `M+ [eq; er]` of generated robots (`tej(..)?.apply(..)` otherwise).
        let e = Rb::tej_error(params, input.x_d, input.q_d, &eq, &er)?;
        Ok((e, ()))
    }
}

/// Cartesian law on the redundant FKM estimate.
///
/// `x_hat` = [`fkm_redundant`]`(q, r)` (warm-started at the previous
/// estimate, or at `x_d`), the Cartesian error `x_d - x_hat` (`N`) is mapped
/// to joint errors by the inverse velocity Jacobian at the estimate,
///
/// `e = J^-1(x_hat, q) (x_d - x_hat)`, `J^-1 = J_q^-1 J_x` (`N x N`).
///
/// At rest the integral drives `x_hat` to `x_d`: the pose that best explains
/// the motor and redundant readings with the nominal model is put on target.
/// The memory is the last estimate; after a fallback the next estimate
/// starts again from `x_d`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartesianLaw<T, const N: usize, const R: usize> {
    /// Noise model and stopping rules of the redundant FKM.
    pub estimator: RedundantFkmConfig<T, N, R>,
}

impl<Rb, T, const N: usize, const R: usize> Law<Rb, T, N, R> for CartesianLaw<T, N, R>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    const MODE: Mode = Mode::Cartesian;
    const READS_SENSORS: bool = true;
    type Memory = Option<SVector<T, N>>;

    fn error(
        &self,
        params: &Rb::Params,
        memory: &Option<SVector<T, N>>,
        input: &LawInput<'_, T, N, R>,
    ) -> Result<(SVector<T, N>, Option<SVector<T, N>>)> {
        let readings = input.readings()?;
        let start = memory.unwrap_or(*input.x_d);
        let sol =
            fkm_redundant::<Rb, T, N, R>(params, input.q, readings.r, &start, &self.estimator)?;
        let (jx, jq) = Rb::constraint_jacobians(params, &sol.pose, input.q);
        let jinv = linalg::solve_jacobian(&jq, &jx)?;
        Ok((jinv * (input.x_d - sol.pose), Some(sol.pose)))
    }
}
