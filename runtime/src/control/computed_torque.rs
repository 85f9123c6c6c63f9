//! Computed-torque control: the inverse-dynamics feed-forward in front of the PID
//! ([`ComputedTorque`]).

use nalgebra::{RealField, SVector};

use super::{Command, Controller, Law, PidController, check_step_inputs};
use crate::dynamics::RobotDynamics;
use crate::error::{Error, Result};
use crate::linalg;

/// The desired motion of one control period: pose, velocity and acceleration (`N` each).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesiredMotion<T, const N: usize> {
    /// Desired pose `x_d`.
    pub x: SVector<T, N>,
    /// Desired pose velocity `xd_d`.
    pub xd: SVector<T, N>,
    /// Desired pose acceleration `xdd_d`.
    pub xdd: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> DesiredMotion<T, N> {
    /// Holding the pose `x` (zero velocity and acceleration).
    pub fn hold(x: SVector<T, N>) -> Self {
        Self {
            x,
            xd: SVector::zeros(),
            xdd: SVector::zeros(),
        }
    }
}

/// The feed-forward torques `ID(x_d, q_d, qd_d, qdd_d)` (`N`) of `motion` on the model `p`
/// (see [`ComputedTorque`]).
///
/// # Errors
/// [`Error::NonFinite`] for a non-finite acceleration (`"desired acceleration"`) or result
/// (`"feed-forward"`); those of the IKM at `x_d` ([`Error::Unreachable`], ...), of the Jacobian
/// solve ([`Error::Singular`]) and of the dynamics.
pub fn feed_forward<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    motion: &DesiredMotion<T, N>,
) -> Result<SVector<T, N>>
where
    Rb: RobotDynamics<T, N, R>,
    T: RealField + Copy,
{
    Ok(feed_forward_terms::<Rb, T, N, R>(p, motion)?.0)
}

/// [`feed_forward`] and `xdd_d - b`, the part of the desired pose acceleration that the motors
/// produce (`J qdd_d`).
fn feed_forward_terms<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    motion: &DesiredMotion<T, N>,
) -> Result<(SVector<T, N>, SVector<T, N>)>
where
    Rb: RobotDynamics<T, N, R>,
    T: RealField + Copy,
{
    linalg::check_finite("desired acceleration", &motion.xdd)?;
    let (q_d, jx, jq) = Rb::ikm_with_constraint_jacobians(p, &motion.x)?;
    let jinv = linalg::solve_jacobian(&jq, &jx)?;
    let qd_d = jinv * motion.xd;
    let b = Rb::acceleration_bias(p, &motion.x, &q_d, &motion.xd, &qd_d)?;
    let driven = motion.xdd - b;
    let tau = Rb::inverse_dynamics(p, &motion.x, &q_d, &qd_d, &(jinv * driven))?;
    linalg::check_finite("feed-forward", &tau)?;
    Ok((tau, driven))
}

/// Computed-torque control: the feed-forward of the robot's inverse dynamics along the desired
/// trajectory plus the PID of any [`Law`] (so also the redundant sensors' TEJ error):
///
/// `tau = ID(x_d, q_d, qd_d, qdd_d) + PID(e)`, with `q_d = IKM(x_d)`, `qd_d = J^-1 xd_d` and
/// `qdd_d = J^-1 (xdd_d - b(x_d, q_d, xd_d, qd_d))` (from `xdd = J qdd + b`), `J^-1 = J_q^-1 J_x`
/// at `(x_d, q_d)`, `b` the [acceleration bias](RobotDynamics::acceleration_bias) and `ID`
/// [`RobotDynamics::inverse_dynamics`], all on the PID's (nominal) model. On the ideal robot
/// the feed-forward alone produces the motion; the PID corrects what the model and the
/// sampling miss.
///
/// The PID's velocity is a backward difference, half a period old, so its reference is the
/// desired velocity of half a period earlier, `J^-1 (xd_d - (xdd_d - b) dt / 2)` (to first
/// order); without it the derivative term pushes by `Kd qdd_d dt / 2` during a move.
///
/// The desired acceleration enters through [`DesiredMotion`] and
/// [`Controller::step_motion`]; [`Controller::step`] on a `ComputedTorque` uses `xdd_d = 0`.
pub struct ComputedTorque<Rb, T, const N: usize, const R: usize, L>
where
    Rb: RobotDynamics<T, N, R>,
    T: RealField + Copy,
    L: Law<Rb, T, N, R>,
{
    /// The feedback part; its `params` are the model of the feed-forward too.
    pub pid: PidController<Rb, T, N, R, L>,
}

impl<Rb, T, const N: usize, const R: usize, L> ComputedTorque<Rb, T, N, R, L>
where
    Rb: RobotDynamics<T, N, R>,
    T: RealField + Copy,
    L: Law<Rb, T, N, R>,
{
    /// The feed-forward of `pid`'s model in front of `pid`.
    pub fn new(pid: PidController<Rb, T, N, R, L>) -> Self {
        Self { pid }
    }
}

impl<Rb, T, const N: usize, const R: usize, L> Controller<T, N, R>
    for ComputedTorque<Rb, T, N, R, L>
where
    Rb: RobotDynamics<T, N, R>,
    T: RealField + Copy,
    L: Law<Rb, T, N, R>,
{
    /// [`step_motion`](Controller::step_motion) with zero desired acceleration.
    fn step(
        &mut self,
        x_d: &SVector<T, N>,
        xd_dot: &SVector<T, N>,
        q: &SVector<T, N>,
        r: Option<&SVector<T, R>>,
        dt: T,
    ) -> Result<Command<T, N>> {
        let motion = DesiredMotion {
            x: *x_d,
            xd: *xd_dot,
            xdd: SVector::zeros(),
        };
        self.step_motion(&motion, q, r, dt)
    }

    /// One control period: `feed_forward(motion) + PID` for the measured motors `q` (`N`) and
    /// readings `r` (`R`; `None` if lost); the status is the PID's.
    ///
    /// # Errors
    /// Those of [`PidController::step`] and [`feed_forward`], and [`Error::NonFinite`]
    /// (`"command"`) for a non-finite sum. The state is unchanged on error.
    fn step_motion(
        &mut self,
        motion: &DesiredMotion<T, N>,
        q: &SVector<T, N>,
        r: Option<&SVector<T, R>>,
        dt: T,
    ) -> Result<Command<T, N>> {
        check_step_inputs(&motion.x, &motion.xd, q, dt)?;
        let (tau_ff, driven) = feed_forward_terms::<Rb, T, N, R>(&self.pid.params, motion)?;
        // The PID's reference velocity half a period earlier (see the type's documentation).
        let half: T = nalgebra::convert(0.5);
        let xd_then = motion.xd - driven * (dt * half);
        let before = (self.pid.pid, self.pid.monitor, self.pid.memory);
        let mut cmd = self.pid.step(&motion.x, &xd_then, q, r, dt)?;
        cmd.torque += tau_ff;
        if !linalg::all_finite(&cmd.torque) {
            (self.pid.pid, self.pid.monitor, self.pid.memory) = before;
            return Err(Error::NonFinite { what: "command" });
        }
        Ok(cmd)
    }

    fn reset(&mut self) {
        self.pid.reset();
    }
}
