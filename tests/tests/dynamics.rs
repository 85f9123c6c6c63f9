//! The generated dynamics (`pkm::RobotDynamics`, from each model file's inertial data) of every
//! robot of the test registry, against independent formulations (docs/dynamics.md):
//!
//! - inverse dynamics against Lagrange's equations in motor coordinates, `L(q, qd) = T - V` with
//!   `x = FKM(q)`, every derivative a (Richardson-extrapolated) central difference of the
//!   generated energies: 200 states per robot;
//! - the acceleration bias against second differences of `x(t) = FKM(q(t))`;
//! - the mass matrix symmetric positive definite, and the Jacobian of the inverse dynamics
//!   with respect to `qdd`;
//! - H4: the mass matrix and the torques of the hand model of docs/h4.md section 5.
//!
//! `cargo test -p pkm-tests --test dynamics -- --nocapture` prints the worst errors.

use nalgebra::{SMatrix, SVector};
use pkm::dynamics::DynamicsTerms;
use pkm::fkm::{FkmConfig, fkm};
use pkm::{ParallelRobot, RobotDynamics};
use pkm_tests::Rng;
use pkm_tests::registry::Entry;

/// States per robot.
const STATES: usize = 200;

/// A consistent state: pose, motors and the motors' rate and acceleration.
struct State<const N: usize> {
    x: SVector<f64, N>,
    q: SVector<f64, N>,
    qd: SVector<f64, N>,
    qdd: SVector<f64, N>,
}

/// `STATES` states at poses of the registry's sampler, with motor rates of about 1 rad/s
/// (0.2 m/s) and accelerations of about 10 rad/s^2 (2 m/s^2).
fn states<Rb, const N: usize, const R: usize>(entry: &Entry<N>, seed: u64) -> Vec<State<N>>
where
    Rb: ParallelRobot<f64, N, R>,
{
    let p = Rb::nominal();
    let scale = if entry.joint_unit == "m" { 0.2 } else { 1.0 };
    let mut rng = Rng::new(seed);
    let mut out = Vec::with_capacity(STATES);
    while out.len() < STATES {
        let x = (entry.sample)(&mut rng);
        let qd = SVector::<f64, N>::from_fn(|_, _| scale * rng.normal());
        let qdd = SVector::<f64, N>::from_fn(|_, _| 10.0 * scale * rng.normal());
        if let Ok(q) = Rb::ikm(&p, &x)
            && Rb::jacobians(&p, &x, &q).is_ok()
        {
            out.push(State { x, q, qd, qdd });
        }
    }
    out
}

/// `x = FKM(q)` from the nearby pose `guess`.
fn pose_of<Rb, const N: usize, const R: usize>(
    p: &Rb::Params,
    q: &SVector<f64, N>,
    guess: &SVector<f64, N>,
) -> SVector<f64, N>
where
    Rb: ParallelRobot<f64, N, R>,
{
    let cfg = FkmConfig {
        max_iterations: 100,
        ..FkmConfig::default()
    };
    fkm::<Rb, f64, N, R>(p, q, guess, &cfg)
        .expect("FKM near a sampled state")
        .pose
}

/// Central difference of `f` at 0 with step `h`, Richardson-extrapolated (error O(h^4)).
fn derivative<const N: usize>(h: f64, f: impl Fn(f64) -> SVector<f64, N>) -> SVector<f64, N> {
    let central = |h: f64| (f(h) - f(-h)) / (2.0 * h);
    (central(h / 2.0) * 4.0 - central(h)) / 3.0
}

/// The Lagrangian's parts in motor coordinates at the state, through the FKM.
struct Lagrange<'a, Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize> {
    p: &'a Rb::Params,
    guess: SVector<f64, N>,
}

impl<Rb, const N: usize, const R: usize> Lagrange<'_, Rb, N, R>
where
    Rb: RobotDynamics<f64, N, R>,
{
    fn energies(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> (f64, f64) {
        let x = pose_of::<Rb, N, R>(self.p, q, &self.guess);
        let t = Rb::kinetic_energy(self.p, &x, q, qd).expect("kinetic energy");
        let v = Rb::potential_energy(self.p, &x, q).expect("potential energy");
        (t, v)
    }

    /// `dT/dqd`: T is quadratic in `qd`, so a central difference is exact but for rounding.
    fn momentum(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SVector<f64, N> {
        let h = 1e-3;
        SVector::from_fn(|i, _| {
            let mut e = SVector::<f64, N>::zeros();
            e[i] = h;
            (self.energies(q, &(qd + e)).0 - self.energies(q, &(qd - e)).0) / (2.0 * h)
        })
    }

    /// `d/dt dL/dqd - dL/dq` along `q(t) = q + qd t + qdd t^2 / 2`.
    fn torques(&self, s: &State<N>) -> SVector<f64, N> {
        let along = |t: f64| {
            let q = s.q + s.qd * t + s.qdd * (t * t / 2.0);
            self.momentum(&q, &(s.qd + s.qdd * t))
        };
        let rate = derivative(1e-3, along);
        let slope = SVector::from_fn(|i, _| {
            let lagrangian = |h: f64| {
                let mut q = s.q;
                q[i] += h;
                let (t, v) = self.energies(&q, &s.qd);
                SVector::<f64, 1>::new(t - v)
            };
            derivative(1e-4, lagrangian)[0]
        });
        rate - slope
    }
}

/// `viscous qd + coulomb sign(qd)` from the generated coefficients.
fn friction<Rb, const N: usize, const R: usize>(
    p: &Rb::Params,
    qd: &SVector<f64, N>,
) -> SVector<f64, N>
where
    Rb: DynamicsTerms<f64, N, R>,
{
    let (viscous, coulomb) = Rb::friction_coefficients(p);
    viscous.component_mul(qd)
        + coulomb.component_mul(&qd.map(|v| if v == 0.0 { 0.0 } else { v.signum() }))
}

/// `|a - b|_inf / |b|_inf`.
fn relative<const N: usize, const C: usize>(a: &SMatrix<f64, N, C>, b: &SMatrix<f64, N, C>) -> f64 {
    (a - b).amax() / b.amax().max(f64::MIN_POSITIVE)
}

/// Inverse dynamics against Lagrange's equations; returns the worst relative error of the
/// torques and of their dynamic part (the torques less the static ones, `qd = qdd = 0`).
fn inverse_dynamics_vs_lagrange<Rb, const N: usize, const R: usize>(entry: &Entry<N>) -> (f64, f64)
where
    Rb: RobotDynamics<f64, N, R> + DynamicsTerms<f64, N, R>,
{
    let p = Rb::nominal();
    let (mut worst, mut worst_dynamic) = (0.0f64, 0.0f64);
    for s in states::<Rb, N, R>(entry, entry.battery_seed + 101) {
        let lagrange = Lagrange::<Rb, N, R> { p: &p, guess: s.x };
        let reference = lagrange.torques(&s) + friction::<Rb, N, R>(&p, &s.qd);
        let tau = Rb::inverse_dynamics(&p, &s.x, &s.q, &s.qd, &s.qdd).expect("inverse dynamics");
        let zero = SVector::zeros();
        let statics = Rb::inverse_dynamics(&p, &s.x, &s.q, &zero, &zero).expect("static torques");
        let static_reference = lagrange.torques(&State {
            qd: zero,
            qdd: zero,
            ..s
        });
        worst = worst.max(relative(&tau, &reference));
        worst_dynamic =
            worst_dynamic.max(relative(&(tau - statics), &(reference - static_reference)));
    }
    (worst, worst_dynamic)
}

/// The acceleration bias against the second difference of `x(t) = FKM(q + qd t)` (`qdd = 0`,
/// so that `xdd = b`); returns the worst relative error.
fn bias_vs_second_differences<Rb, const N: usize, const R: usize>(entry: &Entry<N>) -> f64
where
    Rb: RobotDynamics<f64, N, R>,
{
    let p = Rb::nominal();
    let mut worst = 0.0f64;
    for s in states::<Rb, N, R>(entry, entry.battery_seed + 102) {
        let x_at = |t: f64| pose_of::<Rb, N, R>(&p, &(s.q + s.qd * t), &s.x);
        let second = |h: f64| (x_at(h) - x_at(0.0) * 2.0 + x_at(-h)) / (h * h);
        // Richardson twice (error O(h^6)) from 4 ms: with 1 ms alone the FKM's rounding
        // dominates, with 10 ms the truncation (docs/dynamics.md); the 3-PRS's tilts, fast on
        // its small platform, need the second level.
        let h = 4e-3;
        let fourth = |h: f64| (second(h / 2.0) * 4.0 - second(h)) / 3.0;
        let xdd = (fourth(h / 2.0) * 16.0 - fourth(h)) / 15.0;
        let xd = Rb::jacobians(&p, &s.x, &s.q).expect("J").j * s.qd;
        let b = Rb::acceleration_bias(&p, &s.x, &s.q, &xd, &s.qd).expect("bias");
        worst = worst.max(relative(&b, &xdd));
    }
    worst
}

/// The mass matrix: symmetric, positive definite, and `d tau / d qdd`; returns the worst
/// asymmetry, the smallest eigenvalue relative to the largest and the worst relative
/// difference with the Jacobian of the inverse dynamics.
fn mass_matrix_checks<Rb, const N: usize, const R: usize>(entry: &Entry<N>) -> (f64, f64, f64)
where
    Rb: RobotDynamics<f64, N, R>,
{
    let p = Rb::nominal();
    let (mut asymmetry, mut conditioning, mut jacobian) = (0.0f64, f64::INFINITY, 0.0f64);
    for s in states::<Rb, N, R>(entry, entry.battery_seed + 103) {
        let m = Rb::mass_matrix(&p, &s.x, &s.q).expect("mass matrix");
        asymmetry = asymmetry.max(relative(&m.transpose(), &m));
        assert!(m.cholesky().is_some(), "Cholesky of M");
        let eig = nalgebra::DMatrix::from_column_slice(N, N, m.as_slice()).symmetric_eigenvalues();
        conditioning = conditioning.min(eig.min() / eig.max());
        // tau is affine in qdd: a central difference is exact but for rounding.
        let columns = SMatrix::<f64, N, N>::from_fn(|i, j| {
            let mut e = SVector::<f64, N>::zeros();
            e[j] = 1.0;
            let tau = |qdd: SVector<f64, N>| {
                Rb::inverse_dynamics(&p, &s.x, &s.q, &s.qd, &qdd).expect("tau")
            };
            (tau(s.qdd + e) - tau(s.qdd - e))[i] / 2.0
        });
        jacobian = jacobian.max(relative(&columns, &m));
    }
    (asymmetry, conditioning, jacobian)
}

macro_rules! dynamics_tests {
    ($name:ident, $module:path, $n:literal, $r:literal, $entry:expr) => {
        mod $name {
            use $module as robot;
            use pkm_tests::registry::Entry;

            const ENTRY: Entry<$n> = $entry;
            type Rb = robot::Robot;

            #[test]
            fn inverse_dynamics_matches_lagrange() {
                let (worst, dynamic) = super::inverse_dynamics_vs_lagrange::<Rb, $n, $r>(&ENTRY);
                println!("{}: inverse dynamics vs Lagrange, worst relative error {worst:.2e} (dynamic part {dynamic:.2e}), {} states", stringify!($name), super::STATES);
                assert!(worst < 1e-6 && dynamic < 1e-6, "{worst:e} {dynamic:e}");
            }

            #[test]
            fn acceleration_bias_matches_second_differences() {
                let worst = super::bias_vs_second_differences::<Rb, $n, $r>(&ENTRY);
                println!("{}: acceleration bias vs second differences, worst relative error {worst:.2e}", stringify!($name));
                assert!(worst < 1e-6, "{worst:e}");
            }

            #[test]
            fn mass_matrix_is_spd_and_the_jacobian_of_the_torques() {
                let (asym, eig, jac) = super::mass_matrix_checks::<Rb, $n, $r>(&ENTRY);
                println!("{}: mass matrix asymmetry {asym:.2e}, min/max eigenvalue {eig:.2e}, vs d tau/d qdd {jac:.2e}", stringify!($name));
                assert!(asym < 1e-12, "{asym:e}");
                assert!(eig > 0.0, "{eig:e}");
                assert!(jac < 1e-9, "{jac:e}");
            }

            #[test]
            fn non_finite_input_is_a_typed_error() {
                use pkm::{Error, ParallelRobot, RobotDynamics};
                let p = <Rb as ParallelRobot<f64, $n, $r>>::nominal();
                let x = pkm_tests::home::<Rb, $n, $r>();
                let q = Rb::ikm(&p, &x).expect("home pose");
                let nan = nalgebra::SVector::<f64, $n>::repeat(f64::NAN);
                let zero = nalgebra::SVector::<f64, $n>::zeros();
                assert!(matches!(Rb::inverse_dynamics(&p, &x, &q, &nan, &zero), Err(Error::NonFinite { .. })));
                assert!(matches!(Rb::acceleration_bias(&p, &x, &q, &zero, &nan), Err(Error::NonFinite { .. })));
                assert!(matches!(Rb::mass_matrix(&p, &nan, &q), Err(Error::NonFinite { .. })));
                assert!(matches!(Rb::potential_energy(&p, &x, &nan), Err(Error::NonFinite { .. })));
                assert!(matches!(Rb::kinetic_energy(&p, &x, &q, &nan), Err(Error::NonFinite { .. })));
            }
        }
    };
}

pkm_tests::for_every_robot!(dynamics_tests);

/// H4: the generated dynamics with the lumped data of robots/h4.robot against the hand model
/// of docs/h4.md section 5 with the figures of `pkm_sim::lumped::Dynamics::h4()`,
/// `tau = I_a qdd + G_arm + J^T (M_x (J qdd + b) - W_g) + c qd`, `G_arm = -c_arm cos q`.
mod h4_hand_model {
    use nalgebra::{Matrix4, Vector4};
    use pkm::robots::h4::Robot;
    use pkm::{ParallelRobot, RobotDynamics};
    use pkm_sim::lumped::Dynamics;

    #[test]
    fn mass_matrix_and_torques_match_the_hand_model() {
        let p = Robot::nominal();
        let hand = Dynamics::h4();
        let i_a = Matrix4::from_diagonal(&Vector4::from(hand.arm_inertia));
        let mx = Matrix4::from_diagonal(&Vector4::from(hand.platform_inertia));
        let (c_arm, weight) = (
            Vector4::from(hand.arm_gravity),
            Vector4::from(hand.platform_weight),
        );
        let viscous = Vector4::from(hand.viscous);
        let (mut worst_m, mut worst_tau) = (0.0f64, 0.0f64);
        for s in super::states::<Robot, 4, 1>(&pkm_tests::registry::H4, 7) {
            let jac = Robot::jacobians(&p, &s.x, &s.q).expect("J");
            let hand_m = i_a + jac.j.transpose() * mx * jac.j;
            let m = Robot::mass_matrix(&p, &s.x, &s.q).expect("M");
            worst_m = worst_m.max(super::relative(&m, &hand_m));
            let xd = jac.j * s.qd;
            let b = Robot::acceleration_bias(&p, &s.x, &s.q, &xd, &s.qd).expect("b");
            let arm_gravity = -c_arm.component_mul(&s.q.map(f64::cos));
            let platform = jac.j.transpose() * (mx * (jac.j * s.qdd + b) - weight);
            let hand_tau = i_a * s.qdd + arm_gravity + platform + viscous.component_mul(&s.qd);
            let tau = Robot::inverse_dynamics(&p, &s.x, &s.q, &s.qd, &s.qdd).expect("tau");
            worst_tau = worst_tau.max(super::relative(&tau, &hand_tau));
        }
        println!(
            "h4: generated vs hand model (docs/h4.md 5): mass matrix {worst_m:.2e}, torques {worst_tau:.2e} (relative)"
        );
        assert!(worst_m < 1e-12, "{worst_m:e}");
        assert!(worst_tau < 1e-12, "{worst_tau:e}");
    }
}
