//! Time simulation of a controller driving the plant (scenario 1: the paper's Figures 11-13).

use crate::equilibrium::{Law, equilibrium};
use crate::plant::{Plant, SensorModel};
use nalgebra::SVector;
use pkm::Error;
use pkm::control::{
    CartesianLaw, ComputedTorque, Controller, DesiredMotion, JointLaw, PidController, PidGains,
    RedundantLaw,
};
use pkm::dynamics::RobotDynamics;
use pkm::fkm::RedundantFkmConfig;

/// Rates and the controller bandwidth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    /// Control period (s).
    pub control_period: f64,
    /// Integration step of the plant (s), a divisor of the control period.
    pub sim_step: f64,
    /// Closed-loop bandwidth of each joint loop (rad/s).
    pub bandwidth: f64,
}

impl Default for Timing {
    /// 1 kHz control, 10 kHz integration, 20 Hz joint loops (docs/h4.md section 5).
    fn default() -> Self {
        Timing {
            control_period: 1e-3,
            sim_step: 1e-4,
            bandwidth: std::f64::consts::TAU * 20.0,
        }
    }
}

/// Fifth-degree point-to-point profile from `a` to `b` in `duration`: pose and velocity at `t`.
pub fn quintic<const N: usize>(
    a: &SVector<f64, N>,
    b: &SVector<f64, N>,
    duration: f64,
    t: f64,
) -> (SVector<f64, N>, SVector<f64, N>) {
    let s = (t / duration).clamp(0.0, 1.0);
    let pos = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
    let vel = if t < duration {
        30.0 * s * s * (1.0 - s) * (1.0 - s) / duration
    } else {
        0.0
    };
    (a + (b - a) * pos, (b - a) * vel)
}

/// [`quintic`] with the acceleration: the desired motion at `t`.
pub fn quintic_motion<const N: usize>(
    a: &SVector<f64, N>,
    b: &SVector<f64, N>,
    duration: f64,
    t: f64,
) -> DesiredMotion<f64, N> {
    let (x, xd) = quintic(a, b, duration, t);
    let s = (t / duration).clamp(0.0, 1.0);
    let acc = if t < duration {
        60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (duration * duration)
    } else {
        0.0
    };
    DesiredMotion {
        x,
        xd,
        xdd: (b - a) * acc,
    }
}

/// PID gains placing each joint loop at `bandwidth` on the nominal joint inertia at `x`:
/// kp = m w^2, kd = 2 m w (critically damped PD), ki = kp w / 10 (slow integral, removes the
/// static error of gravity and of the geometric mismatch).
pub fn gains<Rb: RobotDynamics<f64, N, R>, const N: usize, const R: usize>(
    nominal: &Rb::Params,
    x: &SVector<f64, N>,
    bandwidth: f64,
) -> Result<PidGains<f64, N>, Error> {
    let q = Rb::ikm(nominal, x)?;
    let m = Rb::mass_matrix(nominal, x, &q)?;
    let w = bandwidth;
    let mut g = PidGains::uniform(0.0, 0.0, 0.0);
    for i in 0..N {
        let mi = m[(i, i)];
        g.kp[i] = mi * w * w;
        g.kd[i] = 2.0 * mi * w;
        g.ki[i] = g.kp[i] * w / 10.0;
    }
    Ok(g)
}

/// A controller of the comparison: one of the paper's laws, with or without the
/// computed-torque feed-forward.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Control {
    /// The law of the PID's error.
    pub law: Law,
    /// Whether the inverse-dynamics feed-forward is added ([`ComputedTorque`]).
    pub feed_forward: bool,
}

impl From<Law> for Control {
    /// The PID of `law` alone.
    fn from(law: Law) -> Self {
        Control {
            law,
            feed_forward: false,
        }
    }
}

impl Control {
    /// Computed torque: the feed-forward plus the PID of `law`.
    pub fn computed_torque(law: Law) -> Self {
        Control {
            law,
            feed_forward: true,
        }
    }

    /// Display name, e.g. `joint PID` or `computed torque + redundant PID`.
    pub fn name(self) -> String {
        if self.feed_forward {
            format!("computed torque + {} PID", self.law.name())
        } else {
            format!("{} PID", self.law.name())
        }
    }
}

/// The controller of `control` computing with `nominal`.
fn controller<'a, Rb, const N: usize, const R: usize>(
    control: Control,
    nominal: Rb::Params,
    gains: PidGains<f64, N>,
    estimator: RedundantFkmConfig<f64, N, R>,
) -> Box<dyn Controller<f64, N, R> + 'a>
where
    Rb: RobotDynamics<f64, N, R> + 'a,
    Rb::Params: 'a,
{
    fn boxed<'a, Rb, L, const N: usize, const R: usize>(
        pid: PidController<Rb, f64, N, R, L>,
        feed_forward: bool,
    ) -> Box<dyn Controller<f64, N, R> + 'a>
    where
        Rb: RobotDynamics<f64, N, R> + 'a,
        Rb::Params: 'a,
        L: pkm::control::Law<Rb, f64, N, R> + 'a,
    {
        if feed_forward {
            Box::new(ComputedTorque::new(pid))
        } else {
            Box::new(pid)
        }
    }
    let ff = control.feed_forward;
    match control.law {
        Law::Joint => boxed(
            PidController::<Rb, f64, N, R, _>::with_law(nominal, gains, JointLaw),
            ff,
        ),
        Law::Redundant => boxed(
            PidController::<Rb, f64, N, R, _>::with_law(nominal, gains, RedundantLaw),
            ff,
        ),
        Law::Cartesian => boxed(
            PidController::<Rb, f64, N, R, _>::with_law(nominal, gains, CartesianLaw { estimator }),
            ff,
        ),
    }
}

/// A recorded run.
#[derive(Clone, Debug, PartialEq)]
pub struct Run<const N: usize> {
    /// Sample times (s), one per control period.
    pub t: Vec<f64>,
    /// True pose error x - x_d at each sample.
    pub error: Vec<SVector<f64, N>>,
    /// Control periods in which a redundant law fell back to joint control.
    pub fallbacks: usize,
}

impl<const N: usize> Run<N> {
    /// The last error (the static error after the hold).
    pub fn final_error(&self) -> SVector<f64, N> {
        self.error.last().copied().unwrap_or_else(SVector::zeros)
    }

    /// The largest absolute error of each pose variable over the samples with `t <= until`
    /// (the tracking error during a move that ends at `until`).
    pub fn peak_error(&self, until: f64) -> SVector<f64, N> {
        self.t
            .iter()
            .zip(&self.error)
            .filter(|(t, _)| **t <= until)
            .fold(SVector::zeros(), |peak, (_, e)| peak.sup(&e.abs()))
    }
}

/// What to simulate.
#[derive(Clone, Copy, Debug)]
pub struct Move<const N: usize> {
    /// Start pose (the plant starts at rest where the controller holds this pose).
    pub from: SVector<f64, N>,
    /// End pose.
    pub to: SVector<f64, N>,
    /// Duration of the fifth-degree move (s).
    pub duration: f64,
    /// Hold after the move (s).
    pub hold: f64,
}

/// Simulate `control` (computing with `nominal`) on the robot `real` along `mv`.
pub fn simulate<Rb: RobotDynamics<f64, N, R>, const N: usize, const R: usize>(
    control: impl Into<Control>,
    nominal: &Rb::Params,
    real: &Rb::Params,
    sensors: SensorModel,
    timing: &Timing,
    mv: &Move<N>,
    estimator: &RedundantFkmConfig<f64, N, R>,
) -> Result<Run<N>, Error> {
    let control = control.into();
    let g = gains::<Rb, N, R>(nominal, &mv.from, timing.bandwidth)?;
    let mut ctl = controller::<Rb, N, R>(control, nominal.clone(), g, *estimator);
    // Start at rest where this law holds the start pose (no initial transient).
    let rest = equilibrium::<Rb, N, R>(control.law, nominal, real, &mv.from, estimator)?;
    let mut plant = Plant::<Rb, N, R>::at_rest(real.clone(), sensors, &rest.x)?;
    plant.q = rest.q;
    let substeps = (timing.control_period / timing.sim_step).round().max(1.0) as usize;
    let periods = ((mv.duration + mv.hold) / timing.control_period).round() as usize;
    let mut run = Run {
        t: Vec::with_capacity(periods + 1),
        error: Vec::with_capacity(periods + 1),
        fallbacks: 0,
    };
    for k in 0..=periods {
        let t = k as f64 * timing.control_period;
        let motion = quintic_motion(&mv.from, &mv.to, mv.duration, t);
        run.t.push(t);
        run.error.push(plant.x - motion.x);
        if k == periods {
            break;
        }
        let (q_m, r_m) = plant.readings();
        let cmd = ctl.step_motion(&motion, &q_m, Some(&r_m), timing.control_period)?;
        run.fallbacks += usize::from(cmd.status.is_fallback());
        for _ in 0..substeps {
            plant.step(&cmd.torque, timing.control_period / substeps as f64)?;
        }
    }
    Ok(run)
}
