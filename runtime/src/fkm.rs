//! Forward kinematics (FKM), written once for every [`ParallelRobot`]: the
//! pose `x` (`N`) from the motor positions `q` (`N`), and the best pose
//! estimate from the motors *and* the `R` redundant sensors.
//!
//! - [`fkm`]: Newton's method on the closure equations `f(x, q) = 0`,
//!   `x <- x - J_x^-1 f(x, q)` with `J_x = df/dx`, from a start pose (the
//!   previous pose when tracking).
//! - [`fkm_redundant`]: Gauss-Newton on the closure equations plus the
//!   redundant sensor equations `h(x, q) = reading / ratio`, each weighted by
//!   the inverse variance of its sensor.
//!
//! Both are allocation-free (fixed-size `nalgebra` only), never panic, and
//! return a typed [`Error`] (`NotConverged`, `OtherAssemblyMode`, `Singular`,
//! `NonFinite`, `Inconsistent`) instead of a wrong pose: an `Ok` pose is finite,
//! closes the loops in the IKM's working mode and, for [`fkm_redundant`], is a
//! pose of the workspace whose IKM gives back the motors (and, with the
//! consistency gate on, explains all the readings to the configured chi-square
//! bound).
//!
//! **Assembly modes.** The closure equations also hold in the robot's other
//! assembly modes (an H4 nacelle turned by about half a turn, a Gough-Stewart
//! platform mirrored below its base, ...), and Newton from a far start may
//! converge to one. A converged pose is returned only if it is the model's:
//! every pose variable within its declared range (`pose { theta: angle in
//! -45 deg .. 45 deg; }`, [`ParallelRobot::POSE_RANGES`]) and, for [`fkm`],
//! `IKM(pose)` giving back `q` within [`FkmConfig::branch_tolerance`] (the
//! IKM's working mode, its `branch` per chain). Any other converged pose is
//! [`Error::OtherAssemblyMode`]; a mode that is inside the declared ranges and
//! has the same joints as the model's cannot be told apart by either check.
//!
//! An example on the H4 is in the `pkm` crate's documentation of its robots
//! ([`pkm::robots`](https://docs.rs/pkm/latest/pkm/robots/index.html#forward-kinematics-of-the-h4)),
//! where the robot is compiled.

use core::cmp::Ordering;

use nalgebra::{Cholesky, RealField, SMatrix, SVector};
// Without std, `f64::sqrt` is the trait method (libm); with std the inherent one.
#[cfg(not(feature = "std"))]
use nalgebra::ComplexField as _;

use crate::error::{Error, Result};
use crate::linalg;
use crate::robot::{ParallelRobot, SensorInfo, sensor_ratios};

mod chi_square;
mod closed_form;
pub use crate::spheres::{ClosureSpheres, ModeMargin, Sphere, intersect};
pub use chi_square::chi_square_quantile;
pub use closed_form::{fkm_measured, fkm_roots, working_mode_test};

/// The default tail probability of the consistency gate
/// ([`RedundantFkmConfig::with_chi2_gate`]): a false alarm once in `1e9`
/// estimates when the readings follow the configured noise (the bound is 37.3
/// for one sensor, 41.4 for two, 47.9 for four).
pub const DEFAULT_GATE_TAIL: f64 = 1e-9;

/// Stopping rules and step limiting of the Newton / Gauss-Newton iterations.
///
/// An iteration has converged when **both**
/// - the last step was small: `|dx|_inf <= step_tolerance * (1 + |x|_inf)`
///   (relative to the pose, absolute near the origin; pose units m / rad), and
/// - the closure residual at the new pose is small:
///   `|f(x, q)|_inf <= residual_tolerance` (constraint units; the generated
///   closures `|A - B|^2 - L^2` are in m^2).
///
/// Each step is limited to `max_step` (pose units, max-norm) by scaling the
/// whole step, so Newton's direction is kept: `dx <- dx * min(1, max_step / |dx|_inf)`.
/// This damps the first steps from a far start and never changes the final
/// quadratic convergence (the last steps are tiny).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FkmConfig<T> {
    /// Iteration limit; past it the solver returns [`Error::NotConverged`].
    pub max_iterations: usize,
    /// Relative step tolerance (default `max(1e-12, 100 eps)`).
    pub step_tolerance: T,
    /// Closure residual tolerance, constraint units (default `max(1e-14, 100 eps)`).
    pub residual_tolerance: T,
    /// Largest step, max-norm in pose units (m or rad; default 0.1).
    pub max_step: T,
    /// Largest accepted `|IKM(x) - q|_inf` (joint units) when checking that
    /// the solution is in the IKM's working mode (default `max(1e-6, 1e3 eps)`).
    /// A pose that closes the loops in another assembly or working mode is
    /// refused with [`Error::OtherAssemblyMode`] (see [`fkm`]).
    pub branch_tolerance: T,
}

impl<T: RealField + Copy> Default for FkmConfig<T> {
    /// 50 iterations, step `1e-12` relative, residual `1e-14`, step limit 0.1,
    /// working-mode check `1e-6` (floored at a few hundred `eps` of `T`, so
    /// `f32` can converge too).
    fn default() -> Self {
        let eps = T::default_epsilon();
        let floor = |v: f64, k: f64| {
            let v: T = nalgebra::convert(v);
            let e = eps * nalgebra::convert::<f64, T>(k);
            if v > e { v } else { e }
        };
        Self {
            max_iterations: 50,
            step_tolerance: floor(1e-12, 100.0),
            residual_tolerance: floor(1e-14, 100.0),
            max_step: nalgebra::convert(0.1),
            branch_tolerance: floor(1e-6, 1e3),
        }
    }
}

/// A converged forward-kinematics solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FkmSolution<T, const N: usize> {
    /// The pose `x` (`N`, m / rad).
    pub pose: SVector<T, N>,
    /// Newton (or Gauss-Newton) iterations used; 0 for the closed form.
    pub iterations: usize,
    /// [`fkm`]: closure residual `|f(x, q)|_inf` at `pose` (constraint units).
    /// [`fkm_redundant`]: weighted residual norm `sqrt(e^T W e)` of the
    /// stacked motor and sensor residuals (dimensionless, in standard
    /// deviations).
    pub residual: T,
}

/// Forward kinematics: the closed form where the model has one
/// ([`ParallelRobot::fkm_spheres`], the translational platforms: the intersection of three
/// spheres, see [`intersect`]), else [`fkm_newton`].
///
/// The closed form computes both roots and returns the one that is a pose of the model
/// (within the declared ranges, `IKM(pose) = q` within `branch_tolerance`), the one nearer
/// `start` when both are, with `iterations: 0`; `start` serves only for that choice. Its
/// errors: those of [`fkm_newton`] below but `NotConverged`, plus [`Error::Unreachable`] when
/// the spheres do not meet (no pose has these joints) and [`Error::Singular`] for collinear
/// centres (see [`intersect`]); `OtherAssemblyMode` (with `iterations: 0`) is the refusal of
/// the root nearer `start` when neither root is the model's.
///
/// # Errors
/// See above and [`fkm_newton`].
pub fn fkm<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    q: &SVector<T, N>,
    start: &SVector<T, N>,
    config: &FkmConfig<T>,
) -> Result<FkmSolution<T, N>>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    check_inputs(q, start)?;
    closed_form::closed_form::<Rb, T, N, R>(p, q, start, config)
        .unwrap_or_else(|| newton::<Rb, T, N, R>(p, q, start, config))
}

/// `NonFinite` for non-finite joints (`"joints"`) or start pose (`"pose"`).
pub(crate) fn check_inputs<T: RealField + Copy, const N: usize>(
    q: &SVector<T, N>,
    start: &SVector<T, N>,
) -> Result<()> {
    if !linalg::all_finite(q) {
        return Err(Error::NonFinite { what: "joints" });
    }
    if !linalg::all_finite(start) {
        return Err(Error::NonFinite { what: "pose" });
    }
    Ok(())
}

/// Forward kinematics by Newton's method on the closure equations.
///
/// Solves `f(x, q) = 0` (`N` equations, `N` unknowns) for `x`, from `start`
/// (`N`, the previous pose when tracking), with the iteration
///
/// `x_{k+1} = x_k - s_k J_x(x_k, q)^-1 f(x_k, q)`, `J_x = df/dx` (`N x N`),
///
/// where `s_k <= 1` is the step limit of [`FkmConfig`] and the stopping rule
/// is that of [`FkmConfig`]. `f` and `J_x` come from one generated program
/// ([`ParallelRobot::constraints_and_jacobian`]); the solve is the certified LU,
/// with [`linalg::solve_checked`] (row-equilibrated elimination, exact condition
/// number) deciding whatever the LU's bound does not.
///
/// After convergence the pose is checked (see the module's "Assembly modes"),
/// once a coordinate a rounding error (`step_tolerance (1 + |bound|)`) past a
/// declared bound is put on it (a pose on the bound, the nozzle on the bed, converges
/// on either side; `residual` stays the last iterate's): it
/// must lie within every declared pose range ([`ParallelRobot::POSE_RANGES`])
/// and `IKM(x)` must reproduce `q` within `branch_tolerance`; otherwise it is
/// a pose of another assembly or working mode and is refused.
///
/// # Errors
/// - [`Error::NonFinite`] `{ what: "joints" }` / `{ what: "pose" }` for
///   non-finite `q` / `start`, `{ what: "result" }` if an iterate or residual
///   overflows;
/// - [`Error::Singular`] if `J_x` is (near) singular at an iterate (a
///   parallel singularity on the way);
/// - [`Error::NotConverged`] `{ iterations, residual }` after
///   `max_iterations` (residual `|f|_inf`, constraint units);
/// - [`Error::OtherAssemblyMode`] `{ iterations, outside, joint_mismatch }`
///   when the solver converged to a pose of another assembly or working mode:
///   `outside` names the first pose variable outside its declared range (with
///   its value), else `joint_mismatch` is `|IKM(x) - q|_inf > branch_tolerance`
///   (joint units; infinite if the IKM refuses the pose).
pub fn fkm_newton<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    q: &SVector<T, N>,
    start: &SVector<T, N>,
    config: &FkmConfig<T>,
) -> Result<FkmSolution<T, N>>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    check_inputs(q, start)?;
    newton::<Rb, T, N, R>(p, q, start, config)
}

/// [`fkm_newton`] on checked inputs.
fn newton<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    q: &SVector<T, N>,
    start: &SVector<T, N>,
    config: &FkmConfig<T>,
) -> Result<FkmSolution<T, N>>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    let mut x = *start;
    // f and J_x at each iterate in one program (the last J_x goes unused).
    let (mut f, mut jx) = Rb::constraints_and_jacobian(p, &x, q);
    if !linalg::all_finite(&f) {
        return Err(Error::NonFinite { what: "result" });
    }
    for k in 1..=config.max_iterations {
        let dx = solve_vector(&jx, &f)?;
        let dx = limit_step(dx, config.max_step);
        x -= dx;
        (f, jx) = Rb::constraints_and_jacobian(p, &x, q);
        if !linalg::all_finite(&x) || !linalg::all_finite(&f) {
            return Err(Error::NonFinite { what: "result" });
        }
        let residual = f.amax();
        if small_step(&dx, &x, config.step_tolerance) && residual <= config.residual_tolerance {
            // A pose on a bound (the nozzle on the bed) converges a rounding error off it.
            let x = snap_to_ranges::<Rb, T, N, R>(x, config.step_tolerance);
            check_assembly_mode::<Rb, T, N, R>(p, &x, q, k, config.branch_tolerance)?;
            return Ok(FkmSolution {
                pose: x,
                iterations: k,
                residual,
            });
        }
    }
    Err(Error::NotConverged {
        iterations: config.max_iterations,
        residual: linalg::to_f64(f.amax()),
    })
}

/// Noise model and stopping rules of [`fkm_redundant`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RedundantFkmConfig<T, const N: usize, const R: usize> {
    /// Stopping rules and step limit, for the initial [`fkm`] solve and for
    /// the Gauss-Newton iterations (which use the step test only).
    pub newton: FkmConfig<T>,
    /// Standard deviation of each motor measurement (`N`, joint units: rad or
    /// m). Must be finite and `> 0`.
    pub motor_sigma: SVector<T, N>,
    /// Standard deviation of each measured quantity `h_k = reading_k / ratio_k`
    /// (`R`, measured units). Must be finite and `> 0`.
    pub sensor_sigma: SVector<T, R>,
    /// The consistency gate: the largest accepted weighted residual sum of
    /// squares `chi^2 = e^T W e` of the estimate (see [`fkm_redundant`]), or
    /// `None` for no statistical gate (the estimate must still be a pose of
    /// the workspace). [`with_chi2_gate`](Self::with_chi2_gate) sets it to a
    /// chi-square quantile.
    pub chi2_bound: Option<T>,
}

impl<T: RealField + Copy, const N: usize, const R: usize> RedundantFkmConfig<T, N, R> {
    /// Default stopping rules, motor standard deviation `motor_sigma` on
    /// every motor, the quantisation noise of each sensor of `Rb`:
    /// `sigma_k = resolution_k / |ratio_k| / sqrt(12)` (see
    /// [`quantisation_sigma`]), and the chi-square gate at
    /// [`DEFAULT_GATE_TAIL`] (an estimate whose readings are further from the
    /// model than this noise allows is [`Error::Inconsistent`]).
    ///
    /// These sigmas describe the sensors, not the model: a nominal model
    /// driving a robot with millimetre geometric errors (the simulation's main
    /// job: H4 with the gripper) leaves residuals of hundreds of these sigmas
    /// (`chi` up to 500 measured), which the gate rightly refuses. Such a
    /// caller either states sigmas that cover the model's error or turns the
    /// gate off with [`without_chi2_gate`](Self::without_chi2_gate).
    pub fn quantisation<Rb: ParallelRobot<T, N, R>>(motor_sigma: T) -> Self {
        Self {
            chi2_bound: None,
            newton: FkmConfig::default(),
            motor_sigma: SVector::repeat(motor_sigma),
            sensor_sigma: SVector::from_fn(|k, _| {
                Rb::SENSORS
                    .get(k)
                    .map_or_else(T::one, |s| nalgebra::convert(quantisation_sigma(s)))
            }),
        }
        .with_chi2_gate(DEFAULT_GATE_TAIL)
    }
}

impl<T: RealField + Copy, const N: usize, const R: usize> RedundantFkmConfig<T, N, R> {
    /// This configuration with the consistency gate at the upper `tail`
    /// quantile of the chi-square distribution with `R` degrees of freedom
    /// (`N + R` measurements, `N` pose unknowns): with readings that follow
    /// the configured noise, a fraction `tail` of the estimates is refused
    /// ([`DEFAULT_GATE_TAIL`] = `1e-9`: 37.3 for one sensor). No bound for
    /// `R = 0` (nothing to compare) or a `tail` outside `(0, 1)`.
    pub fn with_chi2_gate(self, tail: f64) -> Self {
        let bound = chi_square_quantile(R, tail);
        Self {
            chi2_bound: bound.is_finite().then(|| nalgebra::convert(bound)),
            ..self
        }
    }

    /// This configuration without the chi-square gate (`chi2_bound: None`):
    /// the estimate must still be a pose of the workspace whose IKM gives back
    /// the motors, but its residual is not tested. For callers whose model is
    /// knowingly further from the robot than the configured sigmas (see
    /// [`quantisation`](Self::quantisation)).
    pub fn without_chi2_gate(self) -> Self {
        Self {
            chi2_bound: None,
            ..self
        }
    }
}

/// Standard deviation of the quantisation noise of a sensor, in measured
/// units: `resolution / |ratio| / sqrt(12)` (a uniform error over one count).
pub fn quantisation_sigma(s: &SensorInfo) -> f64 {
    s.resolution / s.ratio.abs() / 12f64.sqrt()
}

/// Best pose estimate from the motor readings `q` (`N`) and the redundant
/// readings `r` (`R`, reading units), by weighted Gauss-Newton.
///
/// **Model.** The motor readings are measurements too (`q = q_true + noise`),
/// so the closure `f(x, q) = 0` is *not* imposed as a hard constraint: with
/// the measured `q` it alone fixes `x` (`N` equations, `N` unknowns) and the
/// redundant sensors would be ignored. Instead the closure rows are weighted
/// by the motor noise mapped through `J_q`: to first order
/// `f(x, q) = J_q (q(x) - q)` with `q(x)` the joints consistent with `x`, so
/// the closure residual expressed in joint units is
///
/// `e_q(x) = J_q^-1 f(x, q)` (`N`), weight `W_q = diag(1 / motor_sigma^2)`,
///
/// i.e. the closure block has weight `(J_q W_q^-1 J_q^T)^-1`. The sensor rows
/// are `e_r(x) = h(x, q + e_q) - r / ratio` (`R`, measured units), weight
/// `W_r = diag(1 / sensor_sigma^2)` (for quantisation
/// `sigma = resolution / ratio / sqrt(12)`, see
/// [`RedundantFkmConfig::quantisation`]). The estimate minimises
/// `e_q^T W_q e_q + e_r^T W_r e_r`, the first-order maximum-likelihood pose.
/// A very small `motor_sigma` (a "hard" closure) gives back [`fkm`].
///
/// **Iteration.** From [`fkm_measured`] (the coordinates a sensor measures
/// exactly from `r`, the rest in closed form: the H4's theta and translation)
/// or, without that form or when it refuses the readings, the [`fkm`]
/// solution for `q` (started at `start`, which also fixes the working mode), with `G_q = J_q^-1 J_x` (`N x N`) and
/// `G_r = dh/dx + dh/dq G_q` (`R x N`):
///
/// `(G_q^T W_q G_q + G_r^T W_r G_r) dx = -(G_q^T W_q e_q + G_r^T W_r e_r)`,
/// `x <- x + dx` (step-limited),
///
/// solved by Cholesky, until the step test of [`FkmConfig`] holds.
/// `iterations` counts the Newton and Gauss-Newton iterations together.
///
/// **Gate.** A converged estimate is returned only if it is consistent:
/// - with [`RedundantFkmConfig::chi2_bound`] set, the weighted residual of the
///   last iteration (the returned `residual`, squared) is at most the bound
///   (`chi^2 = e_q^T W_q e_q + e_r^T W_r e_r` has `R` degrees of freedom);
/// - always, `IKM(x)` is `Ok` (the estimate is a pose of the workspace) and,
///   with the bound set, gives back the motors: `|IKM(x)_k - q_k|`, less
///   `branch_tolerance` of rounding, is at most `sqrt(bound) motor_sigma_k`
///   (to first order `e_q = IKM(x) - q`, so this is the chi-square test's
///   own bound on each motor, checked without the linearisation).
///
/// A reading off by a gross error (a 1 rad jump of an encoder) or readings
/// that no pose explains then give [`Error::Inconsistent`] instead of a
/// pose centimetres away, and [`CartesianPd`](crate::control::CartesianPd)
/// falls back to joint control for that step ([`Fault::Estimator`](crate::control::Fault::Estimator)).
///
/// # Errors
/// - those of [`fkm`];
/// - [`Error::NonFinite`] `{ what: "readings" }` for non-finite `r`,
///   `{ what: "sigma" }` for a non-finite or non-positive standard deviation,
///   `{ what: "residual" }` when the weighted residual overflows (readings far outside the
///   model's range), so an `Ok` always carries a finite residual;
/// - [`Error::Singular`] when `J_q` is near singular (serial singularity) or
///   the normal matrix is not positive definite;
/// - [`Error::NotConverged`] after `max_iterations` Gauss-Newton iterations
///   (`residual`: the weighted residual norm);
/// - [`Error::OtherAssemblyMode`] `{ outside: Some(..), .. }` when the
///   converged estimate has a pose variable outside its declared range. The
///   estimate is not held to `IKM(x) = q` (the motors are measurements with
///   noise); its working mode is that of the initial solve.
/// - [`Error::Inconsistent`] `{ what: "chi2", value: chi^2, bound }` above the
///   gate, `{ what: "motors", value, bound: sqrt(bound) }` when the IKM of the
///   estimate misses a motor (in motor sigmas, less `branch_tolerance`), and
///   `value: inf` when the IKM of the estimate fails.
pub fn fkm_redundant<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    q: &SVector<T, N>,
    r: &SVector<T, R>,
    start: &SVector<T, N>,
    config: &RedundantFkmConfig<T, N, R>,
) -> Result<FkmSolution<T, N>>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    if !linalg::all_finite(r) {
        return Err(Error::NonFinite { what: "readings" });
    }
    let positive = |v: &T| v.is_finite() && *v > T::zero();
    if !config.motor_sigma.iter().all(positive) || !config.sensor_sigma.iter().all(positive) {
        return Err(Error::NonFinite { what: "sigma" });
    }
    let wq = config.motor_sigma.map(|s| T::one() / (s * s));
    let wr = config.sensor_sigma.map(|s| T::one() / (s * s));
    // Measured quantities h = reading / ratio.
    let ratio = sensor_ratios::<Rb, T, N, R>();
    let target = SVector::<T, R>::from_fn(|k, _| r[k] / ratio[k]);

    // The start: the pose coordinates the sensors measure exactly from the readings and the
    // rest in closed form (the H4's theta), else (no such form, or a reading that it cannot
    // take: a gross error) the joints alone.
    let plain = if Rb::FKM_MEASURED.is_empty() {
        // fkm_measured would be fkm itself: no second try of the same solve on a failure.
        fkm::<Rb, T, N, R>(p, q, start, &config.newton)
    } else {
        closed_form::fkm_measured::<Rb, T, N, R>(p, q, r, start, &config.newton)
            .or_else(|_| fkm::<Rb, T, N, R>(p, q, start, &config.newton))
    }?;
    let mut x = plain.pose;
    let mut used = plain.iterations;
    let mut chi = T::zero();
    for _ in 0..config.newton.max_iterations {
        used += 1;
        let f = Rb::constraints(p, &x, q);
        let (jx, jq) = Rb::constraint_jacobians(p, &x, q);
        let gq = linalg::solve_jacobian(&jq, &jx)?;
        let eq = solve_vector(&jq, &f)?;
        let qhat = q + eq;
        let (hx, hq) = Rb::sensor_jacobians(p, &x, &qhat);
        let hr = Rb::rkm(p, &x, &qhat);
        let er = SVector::<T, R>::from_fn(|k, _| hr[k] / ratio[k] - target[k]);
        let gr = hx + hq * gq;
        if !linalg::all_finite(&gr) || !linalg::all_finite(&er) {
            return Err(Error::NonFinite { what: "result" });
        }
        chi = (eq.component_mul(&eq).dot(&wq) + er.component_mul(&er).dot(&wr)).sqrt();
        if !chi.is_finite() {
            // Readings far outside the model's range (or sigmas near the float limits) make
            // the weighted residual overflow: an error, never an `Ok` with an infinite residual.
            return Err(Error::NonFinite { what: "residual" });
        }
        let gqw = weighted_transpose(&gq, &wq);
        let grw = weighted_transpose(&gr, &wr);
        let a = gqw * gq + grw * gr;
        let b = gqw * eq + grw * er;
        let chol = Cholesky::new(a).ok_or(Error::Singular {
            condition: f64::INFINITY,
        })?;
        let dx = limit_step(-chol.solve(&b), config.newton.max_step);
        x += dx;
        if !linalg::all_finite(&x) {
            return Err(Error::NonFinite { what: "result" });
        }
        if small_step(&dx, &x, config.newton.step_tolerance) {
            let x = snap_to_ranges::<Rb, T, N, R>(x, config.newton.step_tolerance);
            check_pose_ranges::<Rb, T, N, R>(&x, used)?;
            check_consistency::<Rb, T, N, R>(p, &x, q, chi, config)?;
            return Ok(FkmSolution {
                pose: x,
                iterations: used,
                residual: chi,
            });
        }
    }
    Err(Error::NotConverged {
        iterations: used,
        residual: linalg::to_f64(chi),
    })
}

/// The gate of [`fkm_redundant`] at the converged estimate `x` with weighted
/// residual `chi`: `chi^2` within the bound, and `IKM(x)` `Ok` and within
/// `sqrt(bound)` motor sigmas of `q`.
fn check_consistency<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    x: &SVector<T, N>,
    q: &SVector<T, N>,
    chi: T,
    config: &RedundantFkmConfig<T, N, R>,
) -> Result<()>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    let bound = config.chi2_bound;
    let chi2 = chi * chi;
    // A NaN bound refuses too.
    let within = |b: T| matches!(chi2.partial_cmp(&b), Some(Ordering::Less | Ordering::Equal));
    if let Some(b) = bound
        && !within(b)
    {
        return Err(Error::Inconsistent {
            what: "chi2",
            value: linalg::to_f64(chi2),
            bound: linalg::to_f64(b),
        });
    }
    let limit = bound.map(|b| b.sqrt());
    let motors_bound = limit.map_or(f64::INFINITY, linalg::to_f64);
    let qx = Rb::ikm(p, x).map_err(|_| Error::Inconsistent {
        what: "motors",
        value: f64::INFINITY,
        bound: motors_bound,
    })?;
    let Some(limit) = limit else {
        return Ok(());
    };
    let tol = config.newton.branch_tolerance;
    let mut worst = T::zero();
    for k in 0..N {
        let miss = (qx[k] - q[k]).abs() - tol;
        worst = worst.max(miss / config.motor_sigma[k]);
    }
    if worst <= limit {
        Ok(())
    } else {
        Err(Error::Inconsistent {
            what: "motors",
            value: linalg::to_f64(worst),
            bound: motors_bound,
        })
    }
}

/// `a^-1 b` for a vector `b` (`N`), with the conditioning check of
/// [`linalg::solve_jacobian`] on `a` (`N x N`).
fn solve_vector<T: RealField + Copy, const N: usize>(
    a: &SMatrix<T, N, N>,
    b: &SVector<T, N>,
) -> Result<SVector<T, N>> {
    // The certified LU first (no inverse); the exact path decides whatever it does not.
    match linalg::bounded_lu::certified_solve(a, b) {
        Some(x) => Ok(x),
        None => linalg::solve_checked(a, b),
    }
}

/// `g^T diag(w)` (`N x C`) of a `C x N` matrix `g`.
fn weighted_transpose<T: RealField + Copy, const C: usize, const N: usize>(
    g: &SMatrix<T, C, N>,
    w: &SVector<T, C>,
) -> SMatrix<T, N, C> {
    let mut gt = g.transpose();
    for (mut col, &wk) in gt.column_iter_mut().zip(w.iter()) {
        col *= wk;
    }
    gt
}

/// The step scaled to max-norm at most `max_step` (a NaN limit leaves it as is).
fn limit_step<T: RealField + Copy, const N: usize>(
    dx: SVector<T, N>,
    max_step: T,
) -> SVector<T, N> {
    let s = dx.amax();
    if s > max_step && max_step > T::zero() {
        dx * (max_step / s)
    } else {
        dx
    }
}

/// `|dx|_inf <= tol (1 + |x|_inf)`.
fn small_step<T: RealField + Copy, const N: usize>(
    dx: &SVector<T, N>,
    x: &SVector<T, N>,
    tol: T,
) -> bool {
    dx.amax() <= tol * (T::one() + x.amax())
}

/// `OtherAssemblyMode` unless the converged pose `x` is within the declared pose ranges and
/// `IKM(x)` reproduces `q` within `tol` (the model's assembly and working mode).
pub(crate) fn check_assembly_mode<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    x: &SVector<T, N>,
    q: &SVector<T, N>,
    iterations: usize,
    tol: T,
) -> Result<()>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    check_pose_ranges::<Rb, T, N, R>(x, iterations)?;
    let mismatch = match Rb::ikm(p, x) {
        Ok(qx) if (qx - q).amax() <= tol => return Ok(()),
        Ok(qx) => linalg::to_f64((qx - q).amax()),
        Err(_) => f64::INFINITY,
    };
    Err(Error::OtherAssemblyMode {
        iterations,
        outside: None,
        joint_mismatch: mismatch,
    })
}

/// `x` with each coordinate within `tol (1 + |bound|)` outside a declared bound put on it: a
/// root computed a rounding error past a bound (the nozzle on the bed, z = 0) is the pose on
/// the bound, which the IKM takes.
pub(crate) fn snap_to_ranges<Rb, T, const N: usize, const R: usize>(
    mut x: SVector<T, N>,
    tol: T,
) -> SVector<T, N>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    let tol = linalg::to_f64(tol);
    for (v, range) in x.iter_mut().zip(Rb::POSE_RANGES.iter()) {
        if let Some((lo, hi)) = *range {
            let f = linalg::to_f64(*v);
            if f < lo && lo - f <= tol * (1.0 + lo.abs()) {
                *v = nalgebra::convert(lo);
            } else if f > hi && f - hi <= tol * (1.0 + hi.abs()) {
                *v = nalgebra::convert(hi);
            }
        }
    }
    x
}

/// `OtherAssemblyMode` naming the first pose variable of `x` outside its declared range
/// ([`ParallelRobot::POSE_RANGES`]), if any.
pub(crate) fn check_pose_ranges<Rb, T, const N: usize, const R: usize>(
    x: &SVector<T, N>,
    iterations: usize,
) -> Result<()>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    let names = Rb::POSE_NAMES.iter();
    for ((range, name), v) in Rb::POSE_RANGES.iter().zip(names).zip(x.iter()) {
        let v = linalg::to_f64(*v);
        if let Some((lo, hi)) = *range
            && !(v >= lo && v <= hi)
        {
            return Err(Error::OtherAssemblyMode {
                iterations,
                outside: Some((name, v)),
                joint_mismatch: f64::INFINITY,
            });
        }
    }
    Ok(())
}
