//! Motion controllers for any [`ParallelRobot`]: a joint PID, the
//! redundant-sensor PID of Marquet et al. (ICRA 2002, Figure 2) and a
//! Cartesian PID on the redundant FKM estimate.
//!
//! Every controller is a small struct whose [`step`](RedundantPd::step) takes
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
//! after [`reset`](JointPd::reset)), `qd_dot = J^-1 xd_dot` the desired joint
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
//! **Sensor faults.** Before each step of [`RedundantPd`] and [`CartesianPd`]
//! the readings go through a [`SensorMonitor`]: a missing sample (`None`), a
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
//! # Example: H4 with the redundant controller
//!
//! A quasi-static "real" H4 whose forearm 1 is 5 mm too long, driven by the
//! redundant controller built on the nominal model. The plant is a unit
//! inertia per joint, integrated at 1 kHz; the real pose is the FKM of the
//! real geometry, the gripper reading its RKM.
//!
//! ```
//! use pkm::control::{Mode, PidGains, RedundantPd};
//! use pkm::fkm::{fkm, FkmConfig};
//! use pkm::nalgebra::SVector;
//! use pkm::robots::h4;
//! use pkm::ParallelRobot;
//!
//! type H4 = h4::Robot;
//! let nominal = h4::Params::<f64>::nominal();
//! let mut real = nominal;
//! real.L[0] += 0.005;
//!
//! // Triple closed-loop pole at 10 Hz for a joint inertia of 0.02 kg m^2.
//! let (inertia, w) = (0.02, 2.0 * std::f64::consts::PI * 10.0);
//! let gains = PidGains::uniform(3.0 * inertia * w * w, inertia * w.powi(3), 3.0 * inertia * w);
//! let mut ctl = RedundantPd::<H4, f64, 4, 1>::new(nominal, gains);
//!
//! let x_d = h4::Pose::new(0.05, -0.05, -0.40, 0.2).to_vector();
//! let still = SVector::<f64, 4>::zeros();
//! let mut q = <H4 as ParallelRobot<f64, 4, 1>>::ikm(&nominal, &x_d)?;
//! let mut q_dot = SVector::<f64, 4>::zeros();
//! let mut x = x_d;
//! let dt = 1e-3;
//! for _ in 0..3000 {
//!     x = fkm::<H4, f64, 4, 1>(&real, &q, &x, &FkmConfig::default())?.pose;
//!     let r = <H4 as ParallelRobot<f64, 4, 1>>::rkm(&real, &x, &q);
//!     let cmd = ctl.step(&x_d, &still, &q, Some(&r), dt)?;
//!     assert_eq!(cmd.status.mode, Mode::Redundant);
//!     q_dot += cmd.torque * (dt / inertia);
//!     q += q_dot * dt;
//! }
//! // Joint control would leave the nacelle at FKM_real(IKM_nominal(x_d)).
//! let q_d = <H4 as ParallelRobot<f64, 4, 1>>::ikm(&nominal, &x_d)?;
//! let x_joint = fkm::<H4, f64, 4, 1>(&real, &q_d, &x_d, &FkmConfig::default())?.pose;
//! let (e_joint, e_red) = ((x_joint[3] - x_d[3]).abs(), (x[3] - x_d[3]).abs());
//! assert!(e_red < 0.3 * e_joint, "theta error {e_red} vs joint control {e_joint}");
//! # Ok::<(), pkm::Error>(())
//! ```

use core::marker::PhantomData;

use nalgebra::{RealField, SVector};

use crate::error::{Error, Result};
use crate::fkm::{RedundantFkmConfig, fkm_redundant};
use crate::linalg;
use crate::robot::ParallelRobot;

/// Diagonal PID gains for `N` joints (component-wise: joint `i` uses
/// `kp[i]`, `ki[i]`, `kd[i]`).
///
/// Units for a revolute joint and a torque command: `kp` N m / rad, `ki`
/// N m / (rad s), `kd` N m s / rad.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidGains<T, const N: usize> {
    /// Proportional gains (`N`).
    pub kp: SVector<T, N>,
    /// Integral gains (`N`).
    pub ki: SVector<T, N>,
    /// Derivative gains (`N`), on `qd_dot - q_dot`.
    pub kd: SVector<T, N>,
    /// Anti-windup bound on each integral `|I_i| <= integral_limit[i]`
    /// (`N`, joint units x s; infinite by default).
    pub integral_limit: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> PidGains<T, N> {
    /// The same `kp`, `ki`, `kd` on every joint, no integral bound.
    pub fn uniform(kp: T, ki: T, kd: T) -> Self {
        Self {
            kp: SVector::repeat(kp),
            ki: SVector::repeat(ki),
            kd: SVector::repeat(kd),
            integral_limit: SVector::repeat(nalgebra::convert(f64::INFINITY)),
        }
    }
}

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

/// Why a redundant controller fell back to joint control for one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// No reading this step (`r` was `None`).
    Missing,
    /// Reading `sensor` (0-based) is NaN or infinite.
    NonFinite {
        /// Index of the sensor in [`ParallelRobot::SENSORS`].
        sensor: usize,
    },
    /// Reading `sensor` is bit-identical for `steps` steps while the
    /// expected reading moved by more than [`FaultConfig::frozen_motion`].
    Frozen {
        /// Index of the sensor in [`ParallelRobot::SENSORS`].
        sensor: usize,
        /// Consecutive steps with an unchanged value.
        steps: usize,
    },
    /// Reading `sensor` disagrees with the expected one by
    /// `innovation = |r - r_d| / |ratio|` (measured units), more than
    /// [`FaultConfig::max_innovation`].
    Implausible {
        /// Index of the sensor in [`ParallelRobot::SENSORS`].
        sensor: usize,
        /// `|r - r_d| / |ratio|` (measured units: m or rad).
        innovation: f64,
    },
    /// The redundant law could not be evaluated (TEJ, redundant FKM or
    /// Jacobian failure at the estimate).
    Estimator(Error),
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

/// Thresholds of the [`SensorMonitor`] (`R` sensors).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultConfig<T, const R: usize> {
    /// Largest plausible innovation `|r - r_d| / |ratio|` per sensor (`R`,
    /// measured units; default 0.2 m or rad). It must exceed the tracking
    /// error plus the geometric error the sensor is there to correct.
    pub max_innovation: SVector<T, R>,
    /// A reading unchanged (bit-identical) for this many consecutive steps
    /// may be frozen (default 50).
    pub frozen_steps: usize,
    /// ... and is declared frozen when the expected measured quantity
    /// `r_d / ratio` moved by more than this since the value froze (`R`,
    /// measured units; default 1e-3 m or rad, about 10 counts of the H4
    /// gripper encoder).
    pub frozen_motion: SVector<T, R>,
}

impl<T: RealField + Copy, const R: usize> Default for FaultConfig<T, R> {
    fn default() -> Self {
        Self {
            max_innovation: SVector::repeat(nalgebra::convert(0.2)),
            frozen_steps: 50,
            frozen_motion: SVector::repeat(nalgebra::convert(1e-3)),
        }
    }
}

/// Plausibility checks of the `R` redundant readings, with the little state
/// the frozen-reading detector needs (fixed size, `Copy`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorMonitor<T, const R: usize> {
    last: SVector<T, R>,
    have_last: bool,
    count: [usize; R],
    anchor: SVector<T, R>,
}

impl<T: RealField + Copy, const R: usize> Default for SensorMonitor<T, R> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: RealField + Copy, const R: usize> SensorMonitor<T, R> {
    /// A monitor with no history.
    pub fn new() -> Self {
        Self {
            last: SVector::zeros(),
            have_last: false,
            count: [0; R],
            anchor: SVector::zeros(),
        }
    }

    /// Checks the readings `r` (`R`, reading units) against the expected
    /// readings `r_d` (`R`) with the sensor ratios `ratio` (`R`), and updates
    /// the frozen-reading history. Returns the first fault found, in the
    /// order: missing, non-finite, frozen, implausible; `None` when sound.
    ///
    /// Frozen detection: for each sensor, the number of consecutive steps
    /// with a bit-identical value and the expected measured value `r_d / ratio`
    /// at the start of that run are kept; the sensor is frozen when the run
    /// is at least `frozen_steps` long and `|r_d - r_d(start)| / |ratio| >
    /// frozen_motion`. Missing or non-finite samples leave the history as is.
    pub fn check(
        &mut self,
        config: &FaultConfig<T, R>,
        r: Option<&SVector<T, R>>,
        r_d: &SVector<T, R>,
        ratio: &SVector<T, R>,
    ) -> Option<Fault> {
        let r = match r {
            None => return Some(Fault::Missing),
            Some(r) => r,
        };
        if let Some(k) = r.iter().position(|v| !v.is_finite()) {
            return Some(Fault::NonFinite { sensor: k });
        }
        let mut fault = None;
        for k in 0..R {
            if self.have_last && r[k] == self.last[k] {
                self.count[k] = self.count[k].saturating_add(1);
            } else {
                self.count[k] = 0;
                self.anchor[k] = r_d[k];
            }
            self.last[k] = r[k];
            let moved = ((r_d[k] - self.anchor[k]) / ratio[k]).abs();
            if fault.is_none()
                && self.count[k] >= config.frozen_steps
                && moved > config.frozen_motion[k]
            {
                fault = Some(Fault::Frozen {
                    sensor: k,
                    steps: self.count[k],
                });
            }
        }
        self.have_last = true;
        if fault.is_some() {
            return fault;
        }
        for k in 0..R {
            let innovation = ((r[k] - r_d[k]) / ratio[k]).abs();
            // A NaN innovation (zero ratio) or bound is implausible too.
            let plausible = innovation
                .partial_cmp(&config.max_innovation[k])
                .is_some_and(|o| o != core::cmp::Ordering::Greater);
            if !plausible {
                return Some(Fault::Implausible {
                    sensor: k,
                    innovation: linalg::to_f64(innovation),
                });
            }
        }
        None
    }
}

/// PID state: integral and previous motor positions.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PidState<T, const N: usize> {
    integral: SVector<T, N>,
    q_prev: Option<SVector<T, N>>,
}

impl<T: RealField + Copy, const N: usize> PidState<T, N> {
    fn new() -> Self {
        Self {
            integral: SVector::zeros(),
            q_prev: None,
        }
    }

    /// `u = Kp e + Ki I' + Kd (qd_dot - q_dot)` and the next state
    /// (`I' = clamp(I + e dt)`, `q_prev' = q`); nothing is committed here.
    fn law(
        &self,
        g: &PidGains<T, N>,
        e: &SVector<T, N>,
        qd_dot: &SVector<T, N>,
        q: &SVector<T, N>,
        dt: T,
    ) -> Result<(SVector<T, N>, Self)> {
        let q_dot = self.q_prev.map_or_else(SVector::zeros, |qp| (q - qp) / dt);
        let mut integral = self.integral + e * dt;
        for (v, &lim) in integral.iter_mut().zip(g.integral_limit.iter()) {
            if *v > lim {
                *v = lim;
            } else if *v < -lim {
                *v = -lim;
            }
        }
        let u = g.kp.component_mul(e)
            + g.ki.component_mul(&integral)
            + g.kd.component_mul(&(qd_dot - q_dot));
        if !linalg::all_finite(&u) || !linalg::all_finite(&integral) {
            return Err(Error::NonFinite { what: "command" });
        }
        Ok((
            u,
            Self {
                integral,
                q_prev: Some(*q),
            },
        ))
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
    if !linalg::all_finite(x_d) {
        return Err(Error::NonFinite { what: "pose" });
    }
    if !linalg::all_finite(xd_dot) {
        return Err(Error::NonFinite {
            what: "desired velocity",
        });
    }
    if !linalg::all_finite(q) {
        return Err(Error::NonFinite { what: "joints" });
    }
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

/// The sensor ratios of `Rb` (`R`).
fn ratios<Rb, T, const N: usize, const R: usize>() -> SVector<T, R>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    SVector::from_fn(|k, _| {
        Rb::SENSORS
            .get(k)
            .map_or_else(T::one, |s| nalgebra::convert(s.ratio))
    })
}

/// Joint-space PID: `e = q_d - q`, `q_d = IKM(x_d)`,
/// `u = Kp e + Ki int e dt + Kd (qd_dot - q_dot)` with `qd_dot = J^-1 xd_dot`
/// and `q_dot = (q - q_prev) / dt`.
///
/// On the ideal robot the integral term removes every static error
/// (`q -> q_d` gives `x -> x_d`); with geometric errors the pose is
/// `FKM_real(IKM_nominal(x_d))`. The readings are ignored.
pub struct JointPd<Rb, T, const N: usize, const R: usize>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    /// The (nominal) model the controller computes with.
    pub params: Rb::Params,
    /// PID gains.
    pub gains: PidGains<T, N>,
    pid: PidState<T, N>,
    robot: PhantomData<fn() -> Rb>,
}

impl<Rb, T, const N: usize, const R: usize> JointPd<Rb, T, N, R>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    /// A controller on the model `params` with `gains`, zero integral.
    pub fn new(params: Rb::Params, gains: PidGains<T, N>) -> Self {
        Self {
            params,
            gains,
            pid: PidState::new(),
            robot: PhantomData,
        }
    }

    /// Clears the integral and the velocity history.
    pub fn reset(&mut self) {
        self.pid = PidState::new();
    }

    /// One control period: the command `u` (`N`) for `x_d` (`N`), `xd_dot`
    /// (`N`), measured `q` (`N`), readings `r` (`R`, unused) and period `dt`
    /// (s). The status is always [`Mode::Joint`] without fault.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for non-finite inputs (or `dt <= 0`, reported as
    /// `"dt"`) or command; [`Error::Unreachable`] when `x_d` is outside the
    /// workspace; [`Error::Singular`] at a serial singularity of `x_d`. The
    /// state is unchanged on error.
    pub fn step(
        &mut self,
        x_d: &SVector<T, N>,
        xd_dot: &SVector<T, N>,
        q: &SVector<T, N>,
        r: Option<&SVector<T, R>>,
        dt: T,
    ) -> Result<Command<T, N>> {
        let _ = r;
        check_step_inputs(x_d, xd_dot, q, dt)?;
        let (q_d, qd_dot) = desired::<Rb, T, N, R>(&self.params, x_d, xd_dot)?;
        let (torque, pid) = self.pid.law(&self.gains, &(q_d - q), &qd_dot, q, dt)?;
        self.pid = pid;
        Ok(Command {
            torque,
            status: Status {
                mode: Mode::Joint,
                fault: None,
            },
        })
    }
}

/// The redundant-sensor controller of Marquet et al. (ICRA 2002, Figure 2).
///
/// `q_d = IKM(x_d)`, `r_d = RKM(x_d, q_d)`; the extended error
/// `[q_d - q; (r_d - r) / ratio]` (`N + R`) is mapped to modified joint
/// errors by the TEJ evaluated at the desired configuration (as in the
/// paper, so no FKM is needed):
///
/// `e = M+(x_d, q_d) [q_d - q; (r_d - r) / ratio]` (`N`),
/// `M+ = (M^T W M)^-1 M^T W`, `M = [I; H]`,
///
/// then the PID `u = Kp e + Ki int e dt + Kd (qd_dot - q_dot)` of
/// [`JointPd`]. The derivative acts on the joint velocity error: since
/// `M+ [I; H] = I`, a velocity error consistent with the model is passed
/// unchanged by the TEJ, and the reading is not differentiated. At rest the
/// integral drives `e` to zero, which for one sensor leaves a pose error of
/// about `e_joint / (1 + |j|^2)` (h4-model.md §2.6), `j` the sensitivity of
/// the measured quantity to the motors.
///
/// Faulty readings (see [`SensorMonitor`]) make the step use `e = q_d - q`
/// and report the fault; a TEJ failure at `x_d` likewise
/// ([`Fault::Estimator`]).
pub struct RedundantPd<Rb, T, const N: usize, const R: usize>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    /// The (nominal) model the controller computes with.
    pub params: Rb::Params,
    /// PID gains.
    pub gains: PidGains<T, N>,
    /// Sensor fault thresholds.
    pub faults: FaultConfig<T, R>,
    pid: PidState<T, N>,
    monitor: SensorMonitor<T, R>,
    robot: PhantomData<fn() -> Rb>,
}

impl<Rb, T, const N: usize, const R: usize> RedundantPd<Rb, T, N, R>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    /// A controller on the model `params` with `gains` and the default
    /// [`FaultConfig`].
    pub fn new(params: Rb::Params, gains: PidGains<T, N>) -> Self {
        Self {
            params,
            gains,
            faults: FaultConfig::default(),
            pid: PidState::new(),
            monitor: SensorMonitor::new(),
            robot: PhantomData,
        }
    }

    /// Clears the integral, the velocity history and the fault history.
    pub fn reset(&mut self) {
        self.pid = PidState::new();
        self.monitor = SensorMonitor::new();
    }

    /// One control period: the command `u` (`N`) for `x_d` (`N`), `xd_dot`
    /// (`N`), measured `q` (`N`), readings `r` (`R`, reading units; `None`
    /// if lost) and period `dt` (s).
    ///
    /// # Errors
    /// As [`JointPd::step`]; faulty readings are not errors (see the
    /// returned [`Status`]). The state is unchanged on error.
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
        let r_d = Rb::rkm(p, x_d, &q_d);
        let ratio = ratios::<Rb, T, N, R>();
        let mut monitor = self.monitor;
        let eq = q_d - q;
        let (e, status) = match (monitor.check(&self.faults, r, &r_d, &ratio), r) {
            (None, Some(r)) => match Rb::tej(p, x_d, &q_d) {
                Ok(tej) => {
                    let er = (r_d - r).component_div(&ratio);
                    (tej.apply(&eq, &er), sound(Mode::Redundant))
                }
                Err(err) => (eq, fallback(Fault::Estimator(err))),
            },
            (fault, _) => (eq, fallback(fault.unwrap_or(Fault::Missing))),
        };
        let (torque, pid) = self.pid.law(&self.gains, &e, &qd_dot, q, dt)?;
        self.pid = pid;
        self.monitor = monitor;
        Ok(Command { torque, status })
    }
}

/// Cartesian PID on the redundant FKM estimate.
///
/// `x_hat` = [`fkm_redundant`]`(q, r)` (warm-started at the previous
/// estimate, or at `x_d`), the Cartesian error `x_d - x_hat` (`N`) is mapped
/// to joint errors by the inverse velocity Jacobian at the estimate,
///
/// `e = J^-1(x_hat, q) (x_d - x_hat)`, `J^-1 = J_q^-1 J_x` (`N x N`),
///
/// then the PID of [`JointPd`] (derivative on `qd_dot - q_dot`). At rest the
/// integral drives `x_hat` to `x_d`: the pose that best explains the motor
/// and redundant readings with the nominal model is put on target.
///
/// Faulty readings (see [`SensorMonitor`]) or a failure of the estimator
/// ([`Fault::Estimator`]) make the step use `e = q_d - q`; the next
/// estimate then starts again from `x_d`.
pub struct CartesianPd<Rb, T, const N: usize, const R: usize>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    /// The (nominal) model the controller computes with.
    pub params: Rb::Params,
    /// PID gains.
    pub gains: PidGains<T, N>,
    /// Sensor fault thresholds.
    pub faults: FaultConfig<T, R>,
    /// Noise model and stopping rules of the redundant FKM.
    pub estimator: RedundantFkmConfig<T, N, R>,
    pid: PidState<T, N>,
    monitor: SensorMonitor<T, R>,
    estimate: Option<SVector<T, N>>,
    robot: PhantomData<fn() -> Rb>,
}

impl<Rb, T, const N: usize, const R: usize> CartesianPd<Rb, T, N, R>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    /// A controller on the model `params` with `gains`, the estimator
    /// configuration `estimator` and the default [`FaultConfig`].
    pub fn new(
        params: Rb::Params,
        gains: PidGains<T, N>,
        estimator: RedundantFkmConfig<T, N, R>,
    ) -> Self {
        Self {
            params,
            gains,
            faults: FaultConfig::default(),
            estimator,
            pid: PidState::new(),
            monitor: SensorMonitor::new(),
            estimate: None,
            robot: PhantomData,
        }
    }

    /// Clears the integral, the velocity and fault histories and the estimate.
    pub fn reset(&mut self) {
        self.pid = PidState::new();
        self.monitor = SensorMonitor::new();
        self.estimate = None;
    }

    /// The last pose estimate `x_hat` (`N`), if the last step used it.
    pub fn estimate(&self) -> Option<SVector<T, N>> {
        self.estimate
    }

    /// One control period: the command `u` (`N`) for `x_d` (`N`), `xd_dot`
    /// (`N`), measured `q` (`N`), readings `r` (`R`, reading units; `None`
    /// if lost) and period `dt` (s).
    ///
    /// # Errors
    /// As [`JointPd::step`]; faulty readings and estimator failures are not
    /// errors (see the returned [`Status`]). The state is unchanged on error.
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
        let r_d = Rb::rkm(p, x_d, &q_d);
        let ratio = ratios::<Rb, T, N, R>();
        let mut monitor = self.monitor;
        let eq = q_d - q;
        let (e, status, estimate) = match (monitor.check(&self.faults, r, &r_d, &ratio), r) {
            (None, Some(r)) => {
                let start = self.estimate.unwrap_or(*x_d);
                let cartesian = fkm_redundant::<Rb, T, N, R>(p, q, r, &start, &self.estimator)
                    .and_then(|sol| {
                        let (jx, jq) = Rb::constraint_jacobians(p, &sol.pose, q);
                        let jinv = linalg::solve_jacobian(&jq, &jx)?;
                        Ok((sol.pose, jinv * (x_d - sol.pose)))
                    });
                match cartesian {
                    Ok((x_hat, e)) => (e, sound(Mode::Cartesian), Some(x_hat)),
                    Err(err) => (eq, fallback(Fault::Estimator(err)), None),
                }
            }
            (fault, _) => (eq, fallback(fault.unwrap_or(Fault::Missing)), None),
        };
        let (torque, pid) = self.pid.law(&self.gains, &e, &qd_dot, q, dt)?;
        self.pid = pid;
        self.monitor = monitor;
        self.estimate = estimate;
        Ok(Command { torque, status })
    }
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
