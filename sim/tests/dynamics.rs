//! The dynamic plant and computed-torque control (issue 14, items 4-5), written once over
//! [`RobotDynamics`] and run for each robot of `robots!`: every robot with its generated
//! dynamics, and the lumped H4 (`Lumped<h4::Robot>`, the hand-written reference of
//! `pkm_sim::lumped`). The energy check runs each robot without gravity and friction
//! (`Conservative<Rb>` for the generated ones).

use nalgebra::SVector;
use pkm::dynamics::RobotDynamics;
use pkm::fkm::RedundantFkmConfig;
use pkm::robots::h4;
use pkm::robots::{delta, gough_stewart, h4_rich, linear_delta};
use pkm_sim::conservative::Conservative;
use pkm_sim::equilibrium::Law;
use pkm_sim::lumped::{Dynamics, Lumped, LumpedParams};
use pkm_sim::plant::{Plant, SensorModel};
use pkm_sim::scenario::{Control, Move, Timing, simulate};
use pkm_sim::tracking::peak_norms;

/// What the tests need of one robot.
struct Entry<P, const N: usize> {
    /// The model of the controllers and of the ideal plant.
    nominal: P,
    /// The same robot without gravity and friction (a conservative system: without gravity
    /// it can coast for 1 s inside the workspace; under gravity H4 would fall out of it).
    conservative: P,
    /// The energy check's initial pose and pose velocity: a 1 s coast from there stays
    /// inside the workspace, away from singularities.
    start: SVector<f64, N>,
    start_velocity: SVector<f64, N>,
    /// The move of the tracking comparison.
    mv: Move<N>,
}

fn lumped_h4() -> Entry<LumpedParams<h4::Params<f64>, 4>, 4> {
    let geometry = h4::Params::nominal();
    let lumped = |dynamics| LumpedParams { geometry, dynamics };
    Entry {
        nominal: lumped(Dynamics::h4()),
        conservative: lumped(Dynamics::h4().conservative_without_gravity()),
        start: SVector::<f64, 4>::new(0.0, 0.0, -0.45, 0.0),
        // 5 cm, 3 cm, 4 cm and 0.2 rad in the 1 s.
        start_velocity: SVector::<f64, 4>::new(0.05, -0.03, 0.04, 0.2),
        // The move of Figure 11 with a short hold (the comparison is during the move).
        mv: Move {
            from: SVector::<f64, 4>::new(0.0, 0.0, -0.5, 0.0),
            to: SVector::<f64, 4>::new(0.1, -0.1, -0.4, 0.2),
            duration: 0.2,
            hold: 0.05,
        },
    }
}

/// A generated robot's entry: its nominal parameters (gravity and friction are removed by
/// [`Conservative`] for the energy check), a start and a move around `centre`.
fn generated<P: Clone, const N: usize>(
    nominal: P,
    centre: [f64; N],
    velocity: [f64; N],
    offset: [f64; N],
) -> Entry<P, N> {
    let centre = SVector::from(centre);
    Entry {
        conservative: nominal.clone(),
        nominal,
        start: centre,
        start_velocity: SVector::from(velocity),
        mv: Move {
            from: centre,
            to: centre + SVector::from(offset),
            duration: 0.2,
            hold: 0.05,
        },
    }
}

/// H4 and h4_rich (the same geometry): the start and the move of the lumped H4.
fn h4_geometry_generated<P: Clone>(nominal: P) -> Entry<P, 4> {
    let mut e = generated(
        nominal,
        [0.0, 0.0, -0.45, 0.0],
        [0.05, -0.03, 0.04, 0.2],
        [0.1, -0.1, 0.1, 0.2],
    );
    e.mv = lumped_h4().mv;
    e
}

fn h4_generated() -> Entry<h4::Params<f64>, 4> {
    h4_geometry_generated(h4::Params::nominal())
}

fn h4_rich_generated() -> Entry<h4_rich::Params<f64>, 4> {
    h4_geometry_generated(h4_rich::Params::nominal())
}

fn delta_generated() -> Entry<delta::Params<f64>, 3> {
    generated(
        delta::Params::nominal(),
        [0.0, 0.0, -0.95],
        [0.03, -0.02, 0.02],
        [0.05, -0.05, 0.05],
    )
}

fn linear_delta_generated() -> Entry<linear_delta::Params<f64>, 3> {
    generated(
        linear_delta::Params::nominal(),
        [0.0, 0.0, 0.1],
        [0.01, -0.01, 0.01],
        [0.02, -0.02, 0.02],
    )
}

fn gough_stewart_generated() -> Entry<gough_stewart::Params<f64>, 6> {
    generated(
        gough_stewart::Params::nominal(),
        [0.0, 0.0, 0.7, 0.0, 0.0, 0.0],
        [0.02, -0.01, 0.02, 0.05, -0.03, 0.04],
        [0.03, -0.03, 0.03, 0.05, -0.05, 0.08],
    )
}

/// The checks of the dynamics, on one robot's [`Entry`]: written once for every
/// [`RobotDynamics`].
trait DynamicsChecks<const N: usize, const R: usize>: RobotDynamics<f64, N, R> + Sized {
    /// No friction, no input torque: RK4 at 0.1 ms for 1 s, the largest relative drift of the
    /// total energy below 1e-6.
    fn energy_is_conserved(e: &Entry<Self::Params, N>) {
        let mut plant =
            Plant::<Self, N, R>::at_rest(e.conservative.clone(), SensorModel::IDEAL, &e.start)
                .expect("start pose");
        let j = Self::jacobians(&plant.real, &plant.x, &plant.q)
            .expect("regular start")
            .j;
        plant.qd = j.try_inverse().expect("regular start") * e.start_velocity;
        let e0 = plant.energy().expect("energy");
        assert!(e0 > 0.0, "no kinetic energy to conserve: {e0}");
        let (mut drift, tau) = (0.0f64, SVector::<f64, N>::zeros());
        for _ in 0..10_000 {
            plant
                .step(&tau, 1e-4)
                .expect("the coast stays in the workspace");
            drift = drift.max((plant.energy().expect("energy") - e0).abs() / e0);
        }
        println!(
            "{}: energy {e0:.6e} J, largest relative drift over 1 s {drift:.3e}, pose after 1 s {:?}",
            Self::NAME,
            plant.x.as_slice()
        );
        assert!(drift < 1e-6, "relative energy drift {drift:e}");
    }

    /// The gravity torques `ID(x, q, 0, 0)` are the gradient of the potential energy along the
    /// closure (central differences along `(J v, v)`), at poses along the move.
    fn gravity_is_the_gradient_of_the_potential(e: &Entry<Self::Params, N>) {
        let p = &e.nominal;
        let mut worst = 0.0f64;
        for k in 0..=10 {
            let x = e.mv.from + (e.mv.to - e.mv.from) * (f64::from(k) / 10.0);
            let q = Self::ikm(p, &x).expect("reachable");
            let j = Self::jacobians(p, &x, &q).expect("regular").j;
            let still = SVector::<f64, N>::zeros();
            let g = Self::inverse_dynamics(p, &x, &q, &still, &still).expect("gravity");
            for i in 0..N {
                let v = SVector::<f64, N>::from_fn(|r, _| if r == i { 1.0 } else { 0.0 });
                let h = 1e-6;
                let up = Self::potential_energy(p, &(x + j * v * h), &(q + v * h)).expect("V");
                let down = Self::potential_energy(p, &(x - j * v * h), &(q - v * h)).expect("V");
                let dv = (up - down) / (2.0 * h);
                worst = worst.max((dv - g[i]).abs() / g.amax().max(1e-12));
            }
        }
        println!(
            "{}: gravity torques vs dV/dq, worst relative {worst:.2e}",
            Self::NAME
        );
        assert!(worst < 1e-6, "gravity vs potential: {worst:e}");
    }

    /// The acceleration bias against second differences of a trajectory: along
    /// `x(t) = x0 + v t + a t^2 / 2` through the middle of the move, `q(t) = IKM(x(t))`, `qd` and
    /// `qdd` by central differences (steps 1 and 2 ms, extrapolated), `b = a - J qdd` must match
    /// `acceleration_bias(x, q, v, qd)` to 1e-6 relative.
    fn bias_matches_second_differences(e: &Entry<Self::Params, N>) {
        let p = &e.nominal;
        let x0 = (e.mv.from + e.mv.to) * 0.5;
        let v = (e.mv.to - e.mv.from) * 2.0;
        let a = SVector::<f64, N>::from_fn(|i, _| if i % 2 == 0 { 1.0 } else { -0.5 }) * v.amax();
        let ikm = |t: f64| Self::ikm(p, &(x0 + v * t + a * (t * t / 2.0))).expect("reachable");
        // Central differences at steps h and 2h, extrapolated (Richardson): truncation O(h^4),
        // rounding about eps |q| / h^2. At h = 1 ms both stay far below 1e-6 relative; a plain
        // second difference needs a step between its rounding (1.3e-6 on Gough-Stewart's 0.77 m
        // legs at 0.1 ms) and its truncation (2.1e-6 on H4 at 1 ms), and no one step fits all.
        let h = 1e-3;
        let q = ikm(0.0);
        let diffs = |h: f64| {
            let (up, down) = (ikm(h), ikm(-h));
            ((up - down) / (2.0 * h), (up - q * 2.0 + down) / (h * h))
        };
        let ((qd1, qdd1), (qd2, qdd2)) = (diffs(h), diffs(2.0 * h));
        let qd = (qd1 * 4.0 - qd2) / 3.0;
        let qdd = (qdd1 * 4.0 - qdd2) / 3.0;
        let j = Self::jacobians(p, &x0, &q).expect("regular").j;
        let expected = a - j * qdd;
        let b = Self::acceleration_bias(p, &x0, &q, &v, &qd).expect("bias");
        let rel = (b - expected).amax() / expected.amax();
        println!(
            "{}: acceleration bias {:?} vs second differences: relative {rel:.2e}",
            Self::NAME,
            b.as_slice()
        );
        assert!(rel < 1e-6, "bias {b:?} vs {expected:?}");
    }

    /// Computed torque on the ideal robot (plant = controller model): the peak tracking error
    /// during the move at least 10 times below the PID's, for the joint and the redundant law.
    fn computed_torque_tracks_ten_times_better(e: &Entry<Self::Params, N>) {
        let est = RedundantFkmConfig::quantisation::<Self>(1e-4).without_chi2_gate();
        let peak = |control: Control| {
            let run = simulate::<Self, N, R>(
                control,
                &e.nominal,
                &e.nominal,
                SensorModel::IDEAL,
                &Timing::default(),
                &e.mv,
                &est,
            )
            .expect("runs");
            peak_norms(&run, &Self::POSE_IS_ANGLE, e.mv.duration)
        };
        for law in [Law::Joint, Law::Redundant] {
            let (pid, ct) = (peak(law.into()), peak(Control::computed_torque(law)));
            let ratio = (pid.0 / ct.0, pid.1 / ct.1.max(1e-300));
            println!(
                "{}: {} law, peak tracking error during the move: PID {:.4} mm / {:.5} deg, computed torque {:.4} mm / {:.5} deg: {:.1}x / {:.1}x smaller",
                Self::NAME,
                law.name(),
                pid.0 * 1e3,
                pid.1.to_degrees(),
                ct.0 * 1e3,
                ct.1.to_degrees(),
                ratio.0,
                ratio.1
            );
            assert!(ratio.0 >= 10.0, "translation: PID {} vs CT {}", pid.0, ct.0);
            if Self::POSE_IS_ANGLE.iter().any(|a| *a) {
                assert!(ratio.1 >= 10.0, "rotation: PID {} vs CT {}", pid.1, ct.1);
            }
        }
    }
}

impl<Rb: RobotDynamics<f64, N, R>, const N: usize, const R: usize> DynamicsChecks<N, R> for Rb {}

/// The four tests of each robot, one per check: the energy check on the robot without
/// gravity and friction (`conservative`), the others on the robot itself.
macro_rules! robots {
    ($($name:ident: $rb:ty, conservative $rc:ty, $n:literal, $r:literal, $entry:expr;)*) => {$(
        mod $name {
            use super::*;

            robots! { @tests $n, $r, $entry;
                energy_drift_below_1e_6_over_1_s: $rc, energy_is_conserved;
                gravity_torques_are_the_potential_gradient: $rb,
                    gravity_is_the_gradient_of_the_potential;
                acceleration_bias_matches_second_differences: $rb, bias_matches_second_differences;
                computed_torque_tracking_error_ten_times_smaller: $rb,
                    computed_torque_tracks_ten_times_better;
            }
        }
    )*};
    (@tests $n:literal, $r:literal, $entry:expr; $($test:ident: $robot:ty, $check:ident;)*) => {$(
        #[test]
        fn $test() {
            <$robot as DynamicsChecks<$n, $r>>::$check(&$entry);
        }
    )*};
}

robots! {
    h4_lumped: Lumped<h4::Robot>, conservative Lumped<h4::Robot>, 4, 1, lumped_h4();
    h4_model: h4::Robot, conservative Conservative<h4::Robot>, 4, 1, h4_generated();
    h4_rich_model: h4_rich::Robot, conservative Conservative<h4_rich::Robot>, 4, 4,
        h4_rich_generated();
    delta_model: delta::Robot, conservative Conservative<delta::Robot>, 3, 1, delta_generated();
    linear_delta_model: linear_delta::Robot, conservative Conservative<linear_delta::Robot>, 3, 1,
        linear_delta_generated();
    gough_stewart_model: gough_stewart::Robot, conservative Conservative<gough_stewart::Robot>, 6, 2,
        gough_stewart_generated();
}

/// A failing computed-torque step (non-finite desired acceleration, unreachable pose) is a
/// typed error and leaves the controller as it was: the next step equals a fresh controller's.
#[test]
fn computed_torque_errors_leave_the_state_unchanged() {
    use pkm::control::{ComputedTorque, Controller, DesiredMotion, JointPd, PidGains};
    let e = lumped_h4();
    let gains = PidGains::uniform(100.0, 10.0, 1.0);
    let new = || {
        ComputedTorque::new(JointPd::<Lumped<h4::Robot>, f64, 4, 1>::new(
            e.nominal, gains,
        ))
    };
    let (mut used, mut fresh) = (new(), new());
    let x = e.mv.from;
    let q = <Lumped<h4::Robot> as pkm::ParallelRobot<f64, 4, 1>>::ikm(&e.nominal, &x).expect("ikm");
    let r = SVector::<f64, 1>::zeros();
    let mut bad = DesiredMotion::hold(x);
    bad.xdd[0] = f64::NAN;
    assert!(matches!(
        used.step_motion(&bad, &q, Some(&r), 1e-3),
        Err(pkm::Error::NonFinite { .. })
    ));
    let far = DesiredMotion::hold(SVector::<f64, 4>::new(0.0, 0.0, -5.0, 0.0));
    assert!(used.step_motion(&far, &q, Some(&r), 1e-3).is_err());
    let mut moving = DesiredMotion::hold(x);
    moving.xd[0] = 0.1;
    moving.xdd[2] = 2.0;
    let a = used.step_motion(&moving, &q, Some(&r), 1e-3).expect("step");
    let b = fresh
        .step_motion(&moving, &q, Some(&r), 1e-3)
        .expect("step");
    assert_eq!(a, b);
    // The feed-forward is there: at rest on target the command is the gravity torque.
    let still = SVector::<f64, 4>::zeros();
    let gravity = <Lumped<h4::Robot> as RobotDynamics<f64, 4, 1>>::inverse_dynamics(
        &e.nominal, &x, &q, &still, &still,
    )
    .expect("gravity");
    let held = new()
        .step_motion(&DesiredMotion::hold(x), &q, Some(&r), 1e-3)
        .expect("step");
    assert!(
        (held.torque - gravity).amax() < 1e-9 * gravity.amax(),
        "{held:?} vs {gravity:?}"
    );
}

/// The `--robot` path with dynamics (`generic::run` with `Some(tracking::section)`), as the
/// generated robots will run it: the report has the computed-torque section.
#[test]
fn generic_run_writes_the_tracking_section() {
    let out = std::env::temp_dir().join(format!("pkm-sim-dynamics-{}", std::process::id()));
    pkm_sim::generic::run::<Lumped<h4::Robot>, 4, 1>(
        &out,
        1,
        1,
        Some(pkm_sim::tracking::section::<Lumped<h4::Robot>, 4, 1>),
    )
    .expect("runs");
    let md = std::fs::read_to_string(out.join("report.md")).expect("report");
    let _ = std::fs::remove_dir_all(&out);
    assert!(
        md.contains("## Dynamic simulation: computed torque vs PID"),
        "{md}"
    );
    assert!(
        md.contains("| ideal robot | computed torque + joint PID |"),
        "{md}"
    );
}
