//! A hand-written [`RobotDynamics`](pkm::RobotDynamics): the lumped model of docs/h4.md
//! section 5, wrapped around any generated robot: the independent reference of the generated
//! dynamics (`sim/tests/dynamics.rs` runs the same checks on both; `tests/tests/dynamics.rs`
//! compares H4's mass matrix and torques).
//!
//! Model (virtual work on the velocity model `xd = J qd`, `J` the generated Jacobian):
//!
//! `tau = (I_a + Jᵀ M_x J) qdd + Γ_g,arm(q) + Jᵀ (M_x b − W_g) + F qd`
//!
//! with `I_a` the motor + arm + elbow-mass inertias, `Γ_g,arm = −c cos q` the arms' gravity
//! torque, `M_x` a constant diagonal platform inertia (half of each forearm's mass at each
//! end), `W_g` the platform's weight, `F` viscous friction, and `b = J̇ qd` the acceleration bias
//! (`xdd = J qdd + b`). Its energies are `T = ½ qdᵀ (I_a + Jᵀ M_x J) qd` and
//! `V = −Σ c_i sin q_i − W_g · x`, whose gradients are the gravity terms above, so the model
//! conserves `T + V` without friction and input torque.
//!
//! `b` is a central difference of `J` along the motion: `(J(x + h xd, q + h qd) − J(x − h xd,
//! q − h qd)) qd / 2h` with the step `h` scaled so that `h max(|xd|, |qd|) = δ = 6e-6` (the cube
//! root of the machine epsilon): truncation error `O(δ²)`, rounding error `O(ε / δ)`, of order
//! 1e-10 relative by that estimate (`sim/tests/dynamics.rs` checks `b` against second
//! differences of a trajectory: 2.7e-7 relative on H4, the resolution of that check). The pose
//! arguments are the consistent `(x, q)` of the plant; `J` is evaluated off the closure
//! manifold by `O(δ²)`, which is within that error.

use nalgebra::{SMatrix, SVector};
use pkm::robots::h4;
use pkm::{Error, ParallelRobot};
use std::marker::PhantomData;

/// Standard gravity (m/s^2).
pub const G: f64 = 9.81;

/// Lumped dynamic parameters (SI), per joint or per pose coordinate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dynamics<const N: usize> {
    /// Inertia about each motor axis: motor (reflected) + arm + elbow share of the forearm (kg m^2).
    pub arm_inertia: [f64; N],
    /// Arm gravity coefficient c_i: Γ_g,arm,i = −c_i cos q_i (N m), for arms turning about
    /// horizontal axes with q = 0 horizontal.
    pub arm_gravity: [f64; N],
    /// Diagonal of M_x: mass for translations (kg), inertia for rotations (kg m^2).
    pub platform_inertia: [f64; N],
    /// Gravity wrench on the pose coordinates (N, N m).
    pub platform_weight: [f64; N],
    /// Viscous friction at each motor (N m s / rad).
    pub viscous: [f64; N],
}

impl Dynamics<4> {
    /// The placeholder H4 figures of docs/h4.md section 5 (order of magnitude of a 2000-era
    /// Delta-class prototype): forearm 0.15 kg, lateral parts 0.10 kg, bar 0.15 kg, tool inertia
    /// 2e-5 kg m^2 (seen x16 through the x4 amplification), arm + motor 0.02 kg m^2, arm mass
    /// 0.3 kg with its centre of mass at l/2, l = 0.3 m, h = 0.06 m.
    pub fn h4() -> Self {
        let (m_fa, m_lat, m_bar, i_tool, i_arm, m_arm, l, h) =
            (0.15, 0.10, 0.15, 2e-5, 0.02, 0.3, 0.3, 0.06);
        let m_e = m_fa / 2.0;
        let i_a = i_arm + m_e * l * l;
        let c = (m_arm * l / 2.0 + m_e * l) * G;
        let m_n = m_bar + 2.0 * m_lat + 4.0 * m_fa / 2.0;
        let i_bar = m_bar * (2.0 * h) * (2.0 * h) / 12.0;
        let i_theta = i_bar + 16.0 * i_tool + (2.0 * m_lat + 4.0 * m_fa / 2.0) * h * h;
        Dynamics {
            arm_inertia: [i_a; 4],
            arm_gravity: [c; 4],
            platform_inertia: [m_n, m_n, m_n, i_theta],
            platform_weight: [0.0, 0.0, -m_n * G, 0.0],
            viscous: [0.01; 4],
        }
    }
}

impl<const N: usize> Dynamics<N> {
    /// The same bodies without gravity and friction (the energy check's conservative system).
    pub fn conservative_without_gravity(self) -> Self {
        Dynamics {
            arm_gravity: [0.0; N],
            platform_weight: [0.0; N],
            viscous: [0.0; N],
            ..self
        }
    }
}

/// The lumped figures a robot's [`Lumped`] wrapper starts from ([`ParallelRobot::nominal`]).
pub trait LumpedFigures<const N: usize> {
    /// The nominal lumped dynamics.
    fn lumped() -> Dynamics<N>;
}

impl LumpedFigures<4> for h4::Robot {
    fn lumped() -> Dynamics<4> {
        Dynamics::h4()
    }
}

/// Parameters of a [`Lumped`] robot: the generated robot's geometry and the lumped dynamics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LumpedParams<P, const N: usize> {
    /// Geometry (the generated robot's parameters; error draws and calibration address these).
    pub geometry: P,
    /// Lumped dynamic parameters.
    pub dynamics: Dynamics<N>,
}

/// The robot `Rb` with the lumped dynamics: every kinematic call goes to `Rb` (same values to
/// the bit), [`RobotDynamics`](pkm::RobotDynamics) is the model of the
/// [module documentation](self).
#[derive(Clone, Copy, Debug)]
pub struct Lumped<Rb>(PhantomData<fn() -> Rb>);

/// The relative step δ of the central difference of `J` (see the module documentation).
const BIAS_STEP: f64 = 6e-6;

crate::delegate_kinematics!(
    Lumped,
    LumpedFigures<N>,
    params = LumpedParams<Rb::Params, N>,
    nominal = LumpedParams {
        geometry: Rb::nominal(),
        dynamics: Rb::lumped(),
    },
    |p| p.geometry
);

crate::dynamics_at!(
    Lumped,
    LumpedFigures<N>,
    at = State::<Rb, N, R>::new,
    potential = potential_energy
);

/// The lumped terms at one state, from one Jacobian: `tau = M qdd + bias_torque`.
struct Terms<const N: usize> {
    mass: SMatrix<f64, N, N>,
    /// `Γ_g,arm + Jᵀ (M_x b − W_g) + F qd`: everything but `M qdd`.
    bias_torque: SVector<f64, N>,
}

impl<const N: usize> Terms<N> {
    /// The torques of the acceleration `qdd` (inverse dynamics).
    fn torque(&self, qdd: &SVector<f64, N>) -> SVector<f64, N> {
        self.mass * qdd + self.bias_torque
    }

    /// The acceleration of the torques `tau` (forward dynamics), solved by `solve_checked`
    /// (the conditioning check of the other solves) rather than the generated robots' Cholesky.
    fn acceleration(&self, tau: &SVector<f64, N>) -> Result<SVector<f64, N>, Error> {
        pkm::linalg::solve_checked(&self.mass, &(tau - self.bias_torque))
    }
}

/// The consistent state `(x, q)` of a [`Lumped`] robot, where its
/// [`RobotDynamics`](pkm::RobotDynamics) functions are evaluated. Each function that needs the
/// Jacobian at `(x, q)` evaluates it once; the bias needs only the Jacobians beside `(x, q)`.
struct State<'a, Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize> {
    p: &'a LumpedParams<Rb::Params, N>,
    x: &'a SVector<f64, N>,
    q: &'a SVector<f64, N>,
}

impl<'a, Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize> State<'a, Rb, N, R> {
    /// Never fails: the `Result` is that of [`pkm::dynamics::Configuration::new`] (which
    /// evaluates the Jacobian there), as [`dynamics_at!`](crate::dynamics_at) calls both.
    fn new(
        p: &'a LumpedParams<Rb::Params, N>,
        x: &'a SVector<f64, N>,
        q: &'a SVector<f64, N>,
    ) -> Result<Self, Error> {
        Ok(State { p, x, q })
    }

    fn jacobian(&self) -> Result<SMatrix<f64, N, N>, Error> {
        Ok(Rb::jacobians(&self.p.geometry, self.x, self.q)?.j)
    }

    /// `I_a + Jᵀ M_x J`.
    fn mass(&self, j: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
        let d = &self.p.dynamics;
        let mx = SMatrix::<f64, N, N>::from_diagonal(&SVector::from(d.platform_inertia));
        SMatrix::from_diagonal(&SVector::from(d.arm_inertia)) + j.transpose() * mx * j
    }

    /// The terms moving with `qd` (so `xd = J qd`).
    fn terms(&self, qd: &SVector<f64, N>) -> Result<Terms<N>, Error> {
        let (d, q) = (&self.p.dynamics, self.q);
        let j = self.jacobian()?;
        let b = self.acceleration_bias(&(j * qd), qd)?;
        let mx = SVector::<f64, N>::from(d.platform_inertia);
        let gravity_arm = SVector::<f64, N>::from_fn(|i, _| -d.arm_gravity[i] * q[i].cos());
        let weight = SVector::<f64, N>::from(d.platform_weight);
        let friction = SVector::<f64, N>::from_fn(|i, _| d.viscous[i] * qd[i]);
        Ok(Terms {
            mass: self.mass(&j),
            bias_torque: gravity_arm + j.transpose() * (mx.component_mul(&b) - weight) + friction,
        })
    }

    // The functions of `RobotDynamics` (through `dynamics_at!`), on the remaining arguments.

    /// `b = J̇ qd` by the central difference of the module documentation (zero at rest).
    fn acceleration_bias(
        &self,
        xd: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, Error> {
        pkm::linalg::check_finite("pose rate", xd)?;
        pkm::linalg::check_finite("joint rate", qd)?;
        let speed = xd.amax().max(qd.amax());
        if speed == 0.0 {
            // Zero at rest, but still `Singular` at a singular configuration, as the trait says.
            self.jacobian()?;
            return Ok(SVector::zeros());
        }
        let h = BIAS_STEP / speed;
        let (p, x, q) = (&self.p.geometry, self.x, self.q);
        let ahead = Rb::jacobians(p, &(x + xd * h), &(q + qd * h))?.j;
        let behind = Rb::jacobians(p, &(x - xd * h), &(q - qd * h))?.j;
        Ok((ahead - behind) * qd / (2.0 * h))
    }

    fn mass_matrix(&self) -> Result<SMatrix<f64, N, N>, Error> {
        Ok(self.mass(&self.jacobian()?))
    }

    fn inverse_dynamics(
        &self,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, Error> {
        Ok(self.terms(qd)?.torque(qdd))
    }

    fn kinetic_energy(&self, qd: &SVector<f64, N>) -> Result<f64, Error> {
        let m = self.mass_matrix()?;
        Ok(0.5 * qd.dot(&(m * qd)))
    }

    /// One Jacobian for the mass matrix and the bias torque.
    fn forward_dynamics(
        &self,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, Error> {
        self.terms(qd)?.acceleration(tau)
    }
}

/// `V = −Σ c_i sin q_i − W_g · x`, defined at singularities too.
fn potential_energy<P, const N: usize>(
    p: &LumpedParams<P, N>,
    x: &SVector<f64, N>,
    q: &SVector<f64, N>,
) -> Result<f64, Error> {
    pkm::linalg::check_finite("pose", x)?;
    pkm::linalg::check_finite("joints", q)?;
    let d = &p.dynamics;
    let arms: f64 = (0..N).map(|i| -d.arm_gravity[i] * q[i].sin()).sum();
    Ok(arms - SVector::<f64, N>::from(d.platform_weight).dot(x))
}
