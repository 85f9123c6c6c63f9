//! Motion controllers for any [`ParallelRobot`]: a joint PID, the
//! redundant-sensor PID of Marquet et al. (ICRA 2002, Figure 2) and a
//! Cartesian PID on the redundant FKM estimate.
//!
//! All three are one [`PidController`] with a pluggable [`Law`] ([`JointLaw`],
//! [`RedundantLaw`], [`CartesianLaw`]), and implement the [`Controller`] trait.
//! [`ComputedTorque`] adds the inverse-dynamics feed-forward of a
//! [`RobotDynamics`](crate::dynamics::RobotDynamics) robot to any of them.
//! Its [`step`](PidController::step) takes
//! the desired pose `x_d` (`N`), the desired pose velocity `xd_dot` (`N`),
//! the measured motor positions `q` (`N`), the redundant readings `r` (`R`,
//! reading units, `None` when the sample was lost) and the period `dt`, and
//! returns a [`Command`]: `N` torque-like motor commands and a [`Status`]
//! saying which law produced them and which sensor fault (if any) was seen.
//!
//! All three share the same PID ([`PidGains`]) on an `N`-vector of joint
//! errors `e`:
//!
//! `u = Kp e + Ki I + Kd (qd_dot - q_dot)`, `I <- clamp(I + e dt, +-integral_limit)`,
//!
//! with `q_dot = (q - q_prev) / dt` (backward difference; 0 on the first step
//! after [`reset`](PidController::reset)), `qd_dot = J^-1 xd_dot` the desired joint
//! velocity (`J^-1 = J_q^-1 J_x` at `(x_d, q_d)`), `q_d = IKM(x_d)`, and all
//! gains diagonal (component-wise products). They differ in `e`:
//!
//! | controller | joint error `e` |
//! |---|---|
//! | [`JointPd`] | `q_d - q` |
//! | [`RedundantPd`] | `M+(x_d, q_d) [q_d - q; (r_d - r) / ratio]`, `r_d = RKM(x_d, q_d)` |
//! | [`CartesianPd`] | `J^-1(x_hat, q) (x_d - x_hat)`, `x_hat` = redundant FKM of `(q, r)` |
//!
//! The integral term removes the static error of the law's own variable: the
//! joint PID converges to `q = q_d`, the redundant one to
//! `M+ [q_d - q; (r_d - r)/ratio] = 0`, the Cartesian one to `x_hat = x_d`.
//!
//! **Sensor faults.** Before each step of a law that reads the sensors
//! ([`RedundantPd`], [`CartesianPd`]) the readings go through a [`SensorMonitor`]: a missing sample (`None`), a
//! non-finite value, a frozen value (bit-identical for
//! [`FaultConfig::frozen_steps`] steps while `r_d` moved by more than
//! [`FaultConfig::frozen_motion`]) or an implausible value (innovation
//! `|r - r_d| / |ratio| > max_innovation`) makes the step fall back to the
//! joint law `e = q_d - q` and report [`Mode::Joint`] with the [`Fault`]. The
//! next sound reading resumes the redundant law. The PID state (integral and
//! previous `q`) is shared by both laws, so the switch is bumpless in the
//! derivative term.
//!
//! **Errors, no panics.** A non-finite or unreachable `x_d`, a non-finite
//! `xd_dot` or `q`, a non-finite or non-positive `dt`, a serial singularity at
//! `x_d`, or a non-finite command give an [`Error`] and leave the controller's
//! state untouched; no NaN command is ever returned. No `step` allocates.
//!
//! # Example
//!
//! The H4 driven by the redundant controller, its forearm 1 too long, is in the
//! `pkm` crate's documentation of its robots
//! ([`pkm::robots`](https://docs.rs/pkm/latest/pkm/robots/index.html#control-the-h4-with-the-redundant-controller)),
//! where the robot is compiled.

mod computed_torque;
mod law;
mod monitor;
mod pid;

use core::marker::PhantomData;

use nalgebra::{RealField, SVector};

pub use computed_torque::{ComputedTorque, DesiredMotion, feed_forward};
pub use law::{CartesianLaw, JointLaw, Law, LawInput, Readings, RedundantLaw};
pub use monitor::{Fault, FaultConfig, SensorMonitor};
pub use pid::PidGains;

use crate::error::{Error, Result};
use crate::fkm::RedundantFkmConfig;
use crate::linalg;
use crate::robot::{ParallelRobot, sensor_ratios};
use pid::PidState;

/// Which law produced a command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Joint PID on `q_d - q` (the [`JointPd`] law, and the fallback of the
    /// others on a sensor or estimator fault).
    Joint,
    /// PID on the TEJ-modified error (the [`RedundantPd`] law).
    Redundant,
    /// PID on the Cartesian error of the redundant FKM (the [`CartesianPd`] law).
    Cartesian,
}

/// The outcome of a step besides the command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Status {
    /// The law that produced the command.
    pub mode: Mode,
    /// The fault that caused a fallback, if any.
    pub fault: Option<Fault>,
}

impl Status {
    /// `true` when a fault made a redundant controller use the joint law.
    pub fn is_fallback(&self) -> bool {
        self.fault.is_some()
    }
}

/// Motor commands of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command<T, const N: usize> {
    /// Torque-like command for each motor (`N`, finite).
    pub torque: SVector<T, N>,
    /// Which law was used and why.
    pub status: Status,
}

/// A motion controller: one command per control period.
///
/// Implemented by every [`PidController`] (so by [`JointPd`], [`RedundantPd`]
/// and [`CartesianPd`]); object safe, so `Box<dyn Controller<f64, 4, 1>>`
/// holds any of them.
pub trait Controller<T, const N: usize, const R: usize> {
    /// One control period: the command for the desired pose `x_d` (`N`), its
    /// velocity `xd_dot` (`N`), the measured motors `q` (`N`), the redundant
    /// readings `r` (`R`, reading units; `None` if lost) and the period `dt`
    /// (s). See [`PidController::step`].
    ///
    /// # Errors
    /// As [`PidController::step`]; the state is unchanged on error.
    fn step(
        &mut self,
        x_d: &SVector<T, N>,
        xd_dot: &SVector<T, N>,
        q: &SVector<T, N>,
        r: Option<&SVector<T, R>>,
        dt: T,
    ) -> Result<Command<T, N>>;

    /// [`step`](Controller::step) for a desired motion that includes the acceleration; a
    /// controller without feed-forward ignores `motion.xdd` (the default), a
    /// [`ComputedTorque`] uses it.
    ///
    /// # Errors
    /// As [`step`](Controller::step); the state is unchanged on error.
    fn step_motion(
        &mut self,
        motion: &DesiredMotion<T, N>,
        q: &SVector<T, N>,
        r: Option<&SVector<T, R>>,
        dt: T,
    ) -> Result<Command<T, N>> {
        self.step(&motion.x, &motion.xd, q, r, dt)
    }

    /// Clears every history (integral, velocity, faults, law memory).
    fn reset(&mut self);
}

/// The PID of [`PidGains`] on the joint error of the law `L` (see the
/// [module documentation](self)), with the [`SensorMonitor`] in front of
/// laws that read the sensors.
pub struct PidController<Rb, T, const N: usize, const R: usize, L>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
    L: Law<Rb, T, N, R>,
{
    /// The (nominal) model the controller computes with.
    pub params: Rb::Params,
    /// PID gains.
    pub gains: PidGains<T, N>,
    /// Sensor fault thresholds (unused by a law that ignores the sensors).
    pub faults: FaultConfig<T, R>,
    /// The law and its settings.
    pub law: L,
    pid: PidState<T, N>,
    monitor: SensorMonitor<T, R>,
    memory: L::Memory,
    robot: PhantomData<fn() -> Rb>,
}

/// Joint-space PID: `e = q_d - q` ([`JointLaw`]). The readings are ignored
/// and the status is always [`Mode::Joint`] without fault.
pub type JointPd<Rb, T, const N: usize, const R: usize> = PidController<Rb, T, N, R, JointLaw>;

/// The redundant-sensor controller of Marquet et al. (ICRA 2002, Figure 2):
/// the PID on the TEJ-modified error ([`RedundantLaw`]).
///
/// Faulty readings (see [`SensorMonitor`]) make the step use `e = q_d - q`
/// and report the fault; a TEJ failure at `x_d` likewise
/// ([`Fault::Estimator`]).
pub type RedundantPd<Rb, T, const N: usize, const R: usize> =
    PidController<Rb, T, N, R, RedundantLaw>;

/// Cartesian PID on the redundant FKM estimate ([`CartesianLaw`]).
///
/// Faulty readings (see [`SensorMonitor`]) or a failure of the estimator
/// ([`Fault::Estimator`]) make the step use `e = q_d - q`; the next
/// estimate then starts again from `x_d`.
pub type CartesianPd<Rb, T, const N: usize, const R: usize> =
    PidController<Rb, T, N, R, CartesianLaw<T, N, R>>;

impl<Rb, T, const N: usize, const R: usize, L> PidController<Rb, T, N, R, L>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
    L: Law<Rb, T, N, R>,
{
    /// A controller of `law` on the model `params` with `gains`, the default
    /// [`FaultConfig`] and no history.
    pub fn with_law(params: Rb::Params, gains: PidGains<T, N>, law: L) -> Self {
        Self {
            params,
            gains,
            faults: FaultConfig::default(),
            law,
            pid: PidState::new(),
            monitor: SensorMonitor::new(),
            memory: L::Memory::default(),
            robot: PhantomData,
        }
    }

    /// Clears the integral, the velocity and fault histories and the law's
    /// memory.
    pub fn reset(&mut self) {
        self.pid = PidState::new();
        self.monitor = SensorMonitor::new();
        self.memory = L::Memory::default();
    }

    /// One control period: the command `u` (`N`) for `x_d` (`N`), `xd_dot`
    /// (`N`), measured `q` (`N`), readings `r` (`R`, reading units; `None`
    /// if lost; unused by [`JointLaw`]) and period `dt` (s).
    ///
    /// # Errors
    /// [`Error::NonFinite`] for non-finite inputs (or `dt <= 0`, reported as
    /// `"dt"`) or command; [`Error::Unreachable`] when `x_d` is outside the
    /// workspace; [`Error::Singular`] at a serial singularity of `x_d`.
    /// Faulty readings and law failures are not errors (see the returned
    /// [`Status`]). The state is unchanged on error.
    pub fn step(
        &mut self,
        x_d: &SVector<T, N>,
        xd_dot: &SVector<T, N>,
        q: &SVector<T, N>,
        r: Option<&SVector<T, R>>,
        dt: T,
    ) -> Result<Command<T, N>> {
        check_step_inputs(x_d, xd_dot, q, dt)?;
        let p = &self.params;
        let (q_d, qd_dot) = desired::<Rb, T, N, R>(p, x_d, xd_dot)?;
        let mut monitor = self.monitor;
        let (r_d, ratio);
        let readings = if L::READS_SENSORS {
            r_d = Rb::rkm(p, x_d, &q_d);
            ratio = sensor_ratios::<Rb, T, N, R>();
            match (monitor.check(&self.faults, r, &r_d, &ratio), r) {
                (None, Some(r)) => Ok(Some(Readings {
                    r,
                    r_d: &r_d,
                    ratio: &ratio,
                })),
                (fault, _) => Err(fault.unwrap_or(Fault::Missing)),
            }
        } else {
            Ok(None)
        };
        let input = LawInput {
            x_d,
            q_d: &q_d,
            q,
            readings: readings.unwrap_or(None),
        };
        let law = readings.and_then(|_| {
            self.law
                .error(p, &self.memory, &input)
                .map_err(Fault::Estimator)
        });
        let (e, status, memory) = match law {
            Ok((e, memory)) => (e, sound(L::MODE), memory),
            Err(fault) => (q_d - q, fallback(fault), L::Memory::default()),
        };
        let (torque, pid) = self.pid.law(&self.gains, &e, &qd_dot, q, dt)?;
        self.pid = pid;
        self.monitor = monitor;
        self.memory = memory;
        Ok(Command { torque, status })
    }
}

impl<Rb, T, const N: usize, const R: usize, L> PidController<Rb, T, N, R, L>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
    L: Law<Rb, T, N, R> + Default,
{
    /// A controller of a law without settings ([`JointPd`], [`RedundantPd`])
    /// on the model `params` with `gains`, the default [`FaultConfig`] and no
    /// history.
    pub fn new(params: Rb::Params, gains: PidGains<T, N>) -> Self {
        Self::with_law(params, gains, L::default())
    }
}

impl<Rb, T, const N: usize, const R: usize> PidController<Rb, T, N, R, CartesianLaw<T, N, R>>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    /// A Cartesian PID on the model `params` with `gains`, the estimator
    /// configuration `estimator` and the default [`FaultConfig`].
    pub fn new(
        params: Rb::Params,
        gains: PidGains<T, N>,
        estimator: RedundantFkmConfig<T, N, R>,
    ) -> Self {
        Self::with_law(params, gains, CartesianLaw { estimator })
    }

    /// The last pose estimate `x_hat` (`N`), if the last step used it.
    pub fn estimate(&self) -> Option<SVector<T, N>> {
        self.memory
    }
}

impl<Rb, T, const N: usize, const R: usize, L> Controller<T, N, R> for PidController<Rb, T, N, R, L>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
    L: Law<Rb, T, N, R>,
{
    fn step(
        &mut self,
        x_d: &SVector<T, N>,
        xd_dot: &SVector<T, N>,
        q: &SVector<T, N>,
        r: Option<&SVector<T, R>>,
        dt: T,
    ) -> Result<Command<T, N>> {
        PidController::step(self, x_d, xd_dot, q, r, dt)
    }

    fn reset(&mut self) {
        PidController::reset(self);
    }
}

/// `NonFinite` for a non-finite `x_d` ("pose"), `xd_dot` ("desired
/// velocity"), `q` ("joints"), or a non-finite or non-positive `dt` ("dt").
fn check_step_inputs<T: RealField + Copy, const N: usize>(
    x_d: &SVector<T, N>,
    xd_dot: &SVector<T, N>,
    q: &SVector<T, N>,
    dt: T,
) -> Result<()> {
    linalg::check_finite("pose", x_d)?;
    linalg::check_finite("desired velocity", xd_dot)?;
    linalg::check_finite("joints", q)?;
    if !(dt.is_finite() && dt > T::zero()) {
        return Err(Error::NonFinite { what: "dt" });
    }
    Ok(())
}

/// `q_d = IKM(x_d)` and `qd_dot = J^-1 xd_dot`, `J^-1 = J_q^-1 J_x` at `(x_d, q_d)`.
fn desired<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    x_d: &SVector<T, N>,
    xd_dot: &SVector<T, N>,
) -> Result<(SVector<T, N>, SVector<T, N>)>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    let q_d = Rb::ikm(p, x_d)?;
    let (jx, jq) = Rb::constraint_jacobians(p, x_d, &q_d);
    let jinv = linalg::solve_jacobian(&jq, &jx)?;
    Ok((q_d, jinv * xd_dot))
}

/// Status of a step that used its own law.
fn sound(mode: Mode) -> Status {
    Status { mode, fault: None }
}

/// Status of a step that fell back to the joint law because of `fault`.
fn fallback(fault: Fault) -> Status {
    Status {
        mode: Mode::Joint,
        fault: Some(fault),
    }
}
