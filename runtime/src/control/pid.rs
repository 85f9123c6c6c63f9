//! The PID shared by every law: diagonal gains and the integral / velocity
//! state, `u = Kp e + Ki I + Kd (qd_dot - q_dot)`.

use nalgebra::{RealField, SVector};

use crate::error::Result;
use crate::linalg;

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

/// PID state: integral and previous motor positions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PidState<T, const N: usize> {
    integral: SVector<T, N>,
    q_prev: Option<SVector<T, N>>,
}

impl<T: RealField + Copy, const N: usize> PidState<T, N> {
    pub(crate) fn new() -> Self {
        Self {
            integral: SVector::zeros(),
            q_prev: None,
        }
    }

    /// `u = Kp e + Ki I' + Kd (qd_dot - q_dot)` and the next state
    /// (`I' = clamp(I + e dt)`, `q_prev' = q`); nothing is committed here.
    pub(crate) fn law(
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
        linalg::check_finite("command", &u)?;
        linalg::check_finite("command", &integral)?;
        Ok((
            u,
            Self {
                integral,
                q_prev: Some(*q),
            },
        ))
    }
}
