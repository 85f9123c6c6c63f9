//! The "real" robot: the rigid-body dynamics of any [`RobotDynamics`] on the erroneous
//! geometry, integrated with a fixed-step RK4, with quantised sensors.
//!
//! Each stage of the integrator takes the pose as the real robot's FKM of q (warm-started from
//! the last pose) and q̈ from [`RobotDynamics::forward_dynamics`]: every robot's generated
//! dynamics (from its model file's inertial data), or the hand-written [`crate::lumped`] model.

use nalgebra::SVector;
use pkm::Error;
use pkm::dynamics::RobotDynamics;
use pkm::fkm::{FkmConfig, fkm};

/// Sensor models of the plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorModel {
    /// Motor encoder count (rad or m); 0 for ideal.
    pub motor_resolution: f64,
    /// Whether redundant readings are rounded to their declared resolution.
    pub quantise_redundant: bool,
}

impl SensorModel {
    /// Exact sensors (for checking equilibria against the quasi-static analysis).
    pub const IDEAL: SensorModel = SensorModel {
        motor_resolution: 0.0,
        quantise_redundant: false,
    };
    /// 2^20 counts per revolution on the arm axes, redundant sensors at their resolution.
    pub const QUANTISED: SensorModel = SensorModel {
        motor_resolution: std::f64::consts::TAU / 1_048_576.0,
        quantise_redundant: true,
    };
}

/// `v` rounded to a multiple of `res` (an encoder's count); `res <= 0` leaves it exact.
pub fn quantise(v: f64, res: f64) -> f64 {
    if res > 0.0 {
        (v / res).round() * res
    } else {
        v
    }
}

/// The simulated robot.
#[derive(Clone, Debug)]
pub struct Plant<Rb: RobotDynamics<f64, N, R>, const N: usize, const R: usize> {
    /// Real (erroneous) geometry and its dynamic parameters.
    pub real: Rb::Params,
    /// Sensors.
    pub sensors: SensorModel,
    /// Motor positions.
    pub q: SVector<f64, N>,
    /// Motor velocities.
    pub qd: SVector<f64, N>,
    /// True pose.
    pub x: SVector<f64, N>,
    /// Time (s).
    pub t: f64,
}

impl<Rb: RobotDynamics<f64, N, R>, const N: usize, const R: usize> Plant<Rb, N, R> {
    /// At rest at pose `x0` of the real robot.
    pub fn at_rest(
        real: Rb::Params,
        sensors: SensorModel,
        x0: &SVector<f64, N>,
    ) -> Result<Self, Error> {
        let q = Rb::ikm(&real, x0)?;
        Ok(Plant {
            real,
            sensors,
            q,
            qd: SVector::zeros(),
            x: *x0,
            t: 0.0,
        })
    }

    fn pose(&self, q: &SVector<f64, N>, guess: &SVector<f64, N>) -> Result<SVector<f64, N>, Error> {
        Ok(fkm::<Rb, f64, N, R>(&self.real, q, guess, &FkmConfig::default())?.pose)
    }

    /// q̈ for torques `tau` at (q, q̇); also the pose at q.
    fn accel(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Result<(SVector<f64, N>, SVector<f64, N>), Error> {
        let x = self.pose(q, &self.x)?;
        Ok((Rb::forward_dynamics(&self.real, &x, q, qd, tau)?, x))
    }

    /// Total energy (J): kinetic plus potential at the current state.
    ///
    /// # Errors
    /// Those of [`RobotDynamics::kinetic_energy`] and [`RobotDynamics::potential_energy`].
    pub fn energy(&self) -> Result<f64, Error> {
        Ok(Rb::kinetic_energy(&self.real, &self.x, &self.q, &self.qd)?
            + Rb::potential_energy(&self.real, &self.x, &self.q)?)
    }

    /// Advance by `dt` under constant torques `tau` (classical RK4).
    pub fn step(&mut self, tau: &SVector<f64, N>, dt: f64) -> Result<(), Error> {
        let (q0, v0) = (self.q, self.qd);
        let (a1, x) = self.accel(&q0, &v0, tau)?;
        self.x = x;
        let (q2, v2) = (q0 + v0 * (dt / 2.0), v0 + a1 * (dt / 2.0));
        let (a2, _) = self.accel(&q2, &v2, tau)?;
        let (q3, v3) = (q0 + v2 * (dt / 2.0), v0 + a2 * (dt / 2.0));
        let (a3, _) = self.accel(&q3, &v3, tau)?;
        let (q4, v4) = (q0 + v3 * dt, v0 + a3 * dt);
        let (a4, _) = self.accel(&q4, &v4, tau)?;
        self.q = q0 + (v0 + 2.0 * v2 + 2.0 * v3 + v4) * (dt / 6.0);
        self.qd = v0 + (a1 + 2.0 * a2 + 2.0 * a3 + a4) * (dt / 6.0);
        self.x = self.pose(&self.q.clone(), &self.x.clone())?;
        self.t += dt;
        Ok(())
    }

    /// What the controller reads: quantised motor positions and redundant readings.
    pub fn readings(&self) -> (SVector<f64, N>, SVector<f64, R>) {
        let q = self.q.map(|v| quantise(v, self.sensors.motor_resolution));
        let r_true = Rb::rkm(&self.real, &self.x, &self.q);
        let r = SVector::<f64, R>::from_fn(|k, _| {
            if self.sensors.quantise_redundant {
                quantise(r_true[k], Rb::SENSORS[k].resolution)
            } else {
                r_true[k]
            }
        });
        (q, r)
    }
}
