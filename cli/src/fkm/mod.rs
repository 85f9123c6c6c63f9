//! Forward kinematics of a model known only at run time: the runtime's [`pkm::fkm()`] and
//! [`pkm::fkm::fkm_redundant`] (same closed form, stopping rules, step limit, solves,
//! assembly-mode check and consistency gate) on the graph interpreted by [`Evaluator`], for
//! `pkmc fkm` and `pkmc calibrate`.
//!
//! - [`closed_form`] (`closed_form.rs`): the translational platforms' three spheres
//!   intersected, the root that is the model's pose;
//! - [`newton`]: Newton on the closures `f(x, q) = 0` from a start pose;
//! - [`measured`] (`closed_form.rs`): the pose coordinates the sensors measure exactly from
//!   the readings, the rest from the spheres (the H4's theta);
//! - [`redundant`] (`redundant.rs`): weighted Gauss-Newton on the closures and the redundant
//!   sensor equations, from the [`measured`], [`closed_form`] or [`newton`] solution;
//! - [`json`] (`report.rs`): what `pkmc fkm` prints.
//!
//! Errors are the runtime's ([`pkm::Error`]), with its kinds and fields, so that
//! [`crate::eval::error_json`] prints them as `pkmc eval` prints its own.

use nalgebra::{DMatrix, DVector};
use pkm::Error;
use pkm::fkm::FkmConfig;
use pkm_dsl::ir::Model;

use crate::eval::Evaluator;

mod closed_form;
mod redundant;
mod report;

pub use closed_form::{closed_form, measured, roots};
pub use redundant::{RedundantConfig, redundant};
pub use report::json;

/// How the pose was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Newton on the closures ([`newton`]).
    Newton,
    /// Weighted Gauss-Newton on the closures and the sensors ([`redundant`]).
    GaussNewton,
    /// The intersection of the closures' spheres ([`closed_form`]).
    ClosedForm,
}

impl Method {
    /// The name `pkmc fkm` prints.
    pub fn name(self) -> &'static str {
        match self {
            Method::Newton => "newton",
            Method::GaussNewton => "gauss-newton",
            Method::ClosedForm => "closed form",
        }
    }
}

/// Why the pose is taken for the model's assembly and working mode (any other mode is an
/// [`Error::OtherAssemblyMode`] or [`Error::Inconsistent`] instead of a solution).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Verdict {
    /// Within every declared pose range, and `|IKM(x) - q|_inf = joint_mismatch <=
    /// tolerance` (joint units).
    WorkingMode {
        /// `|IKM(x) - q|_inf`.
        joint_mismatch: f64,
        /// [`FkmConfig::branch_tolerance`].
        tolerance: f64,
    },
    /// The redundant estimate: within every declared pose range, `IKM(x)` defined, the
    /// working mode of the Newton start, and the gate passed.
    Consistent {
        /// `chi^2 = e^T W e` of the estimate.
        chi2: f64,
        /// The gate's bound on `chi2`, if the gate is on.
        chi2_bound: Option<f64>,
        /// `max_k (|IKM(x)_k - q_k| - branch_tolerance) / motor_sigma_k`, when the gate is
        /// on (its bound is `sqrt(chi2_bound)`).
        motor_sigmas: Option<f64>,
    },
}

/// A converged forward kinematics.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// The pose (N, SI), in the model's pose order.
    pub pose: Vec<f64>,
    /// How it was found.
    pub method: Method,
    /// Iterations used (Newton and Gauss-Newton together for [`redundant`], 0 for
    /// [`closed_form`]).
    pub iterations: usize,
    /// [`newton`], [`closed_form`]: `|f(x, q)|_inf` (constraint units); [`redundant`]:
    /// `sqrt(e^T W e)` (standard deviations).
    pub residual: f64,
    /// The assembly and working mode check.
    pub verdict: Verdict,
    /// [`closed_form`]: both roots (poses whose closures hold, the solution among them);
    /// `None` for the iterative methods.
    pub roots: Option<[Vec<f64>; 2]>,
}

/// The default start pose: the centre of each declared pose range, else that coordinate of
/// the model's reference pose (its first `check ikm` pose), else 0.
pub fn default_start(model: &Model) -> Vec<f64> {
    let reference = model.checks.first().map(|c| c.pose.as_slice());
    model
        .pose
        .iter()
        .enumerate()
        .map(|(i, v)| match v.range {
            Some((lo, hi)) => 0.5 * (lo + hi),
            None => reference
                .and_then(|pose| pose.get(i))
                .map_or(0.0, |q| q.value),
        })
        .collect()
}

/// `Length` unless `v` has `expected` values, then `NonFinite { what }` unless all are finite.
pub(crate) fn check_input(v: &[f64], expected: usize, what: &'static str) -> Result<(), Error> {
    if v.len() != expected {
        return Err(Error::Length {
            what,
            expected,
            found: v.len(),
        });
    }
    if !all_finite(v) {
        return Err(Error::NonFinite { what });
    }
    Ok(())
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// `|v|_inf` of finite values (`f64::max` would skip a NaN).
fn amax(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m: f64, x| m.max(x.abs()))
}

/// `a^-1 b` for a vector `b`, by the runtime's checked solve (row-equilibrated elimination,
/// `Singular { condition }` past `1 / sqrt(eps)`).
fn solve_vector(a: &DMatrix<f64>, b: &[f64]) -> Result<DVector<f64>, Error> {
    let b = DMatrix::from_column_slice(b.len(), 1, b);
    let x = pkm::linalg::solve_checked_dynamic(a, &b)?;
    Ok(DVector::from_column_slice(x.as_slice()))
}

/// The step scaled to max-norm at most `max_step`, as the runtime's `limit_step`.
fn limit_step(mut dx: DVector<f64>, max_step: f64) -> DVector<f64> {
    let s = dx.amax();
    if s > max_step && max_step > 0.0 {
        dx *= max_step / s;
    }
    dx
}

/// `|dx|_inf <= tol (1 + |x|_inf)`.
fn small_step(dx: &DVector<f64>, x: &DVector<f64>, tol: f64) -> bool {
    dx.amax() <= tol * (1.0 + x.amax())
}

/// `x` with each coordinate within `tol (1 + |bound|)` outside a declared bound put on it
/// (the runtime's snap: a root a rounding error past a bound is the pose on it).
pub(crate) fn snap_to_ranges(ev: &Evaluator, x: &[f64], tol: f64) -> Vec<f64> {
    let mut x = x.to_vec();
    for (v, var) in x.iter_mut().zip(&ev.model().pose) {
        if let Some((lo, hi)) = var.range {
            if *v < lo && lo - *v <= tol * (1.0 + lo.abs()) {
                *v = lo;
            } else if *v > hi && *v - hi <= tol * (1.0 + hi.abs()) {
                *v = hi;
            }
        }
    }
    x
}

/// `OtherAssemblyMode` naming the first pose variable of `x` outside its declared range.
fn check_pose_ranges(model: &Model, x: &[f64], iterations: usize) -> Result<(), Error> {
    for (v, value) in model.pose.iter().zip(x) {
        if let Some((lo, hi)) = v.range
            && !(*value >= lo && *value <= hi)
        {
            // The error names the variable with a `&'static str`, as the generated code's
            // does (see `Evaluator::ikm`): one short name leaked on an error path.
            let name: &'static str = Box::leak(v.name.clone().into_boxed_str());
            return Err(Error::OtherAssemblyMode {
                iterations,
                outside: Some((name, *value)),
                joint_mismatch: f64::INFINITY,
            });
        }
    }
    Ok(())
}

/// Newton on the interpreted closures, step for step the runtime's [`pkm::fkm()`]:
/// `x <- x - s J_x^-1 f(x, q)` from `start`, the step limited to `max_step`, until the step
/// and the residual are both small; then the converged pose must be the model's (declared
/// pose ranges, `IKM(x) = q` within `branch_tolerance`).
///
/// # Errors
/// `Length` for a wrong count of `p` / `q` / `start`, `NonFinite` `"params"` / `"joints"` /
/// `"pose"` for non-finite ones and `"result"` for an overflowing iterate, `Singular {
/// condition }` for a near-singular `J_x` on the way, `NotConverged` after
/// `max_iterations`, `OtherAssemblyMode` for a pose of another mode.
pub fn newton(
    ev: &Evaluator,
    p: &[f64],
    q: &[f64],
    start: &[f64],
    config: &FkmConfig<f64>,
) -> Result<Solution, Error> {
    let n = ev.n();
    check_input(p, ev.model().param_slots, "params")?;
    check_input(q, n, "joints")?;
    check_input(start, n, "pose")?;
    let mut x = DVector::from_column_slice(start);
    let mut f = ev.constraints(p, x.as_slice(), q);
    if !all_finite(&f) {
        return Err(Error::NonFinite { what: "result" });
    }
    for k in 1..=config.max_iterations {
        let (jx, _) = ev.constraint_jacobians(p, x.as_slice(), q);
        let dx = limit_step(solve_vector(&jx, &f)?, config.max_step);
        x -= &dx;
        f = ev.constraints(p, x.as_slice(), q);
        if !all_finite(x.as_slice()) || !all_finite(&f) {
            return Err(Error::NonFinite { what: "result" });
        }
        let residual = amax(&f);
        if small_step(&dx, &x, config.step_tolerance) && residual <= config.residual_tolerance {
            let x = snap_to_ranges(ev, x.as_slice(), config.step_tolerance);
            let joint_mismatch = check_mode(ev, p, &x, q, k, config)?;
            return Ok(Solution {
                pose: x,
                method: Method::Newton,
                iterations: k,
                residual,
                verdict: Verdict::WorkingMode {
                    joint_mismatch,
                    tolerance: config.branch_tolerance,
                },
                roots: None,
            });
        }
    }
    Err(Error::NotConverged {
        iterations: config.max_iterations,
        residual: amax(&f),
    })
}

/// `|IKM(x) - q|_inf` when the converged `x` is the model's pose for `q`, else
/// `OtherAssemblyMode` (as the runtime's `check_assembly_mode`).
fn check_mode(
    ev: &Evaluator,
    p: &[f64],
    x: &[f64],
    q: &[f64],
    iterations: usize,
    config: &FkmConfig<f64>,
) -> Result<f64, Error> {
    check_pose_ranges(ev.model(), x, iterations)?;
    let mismatch = match ev.ikm(p, x) {
        Ok(qx) => qx
            .iter()
            .zip(q)
            .fold(0.0, |m: f64, (a, b)| m.max((a - b).abs())),
        Err(_) => f64::INFINITY,
    };
    // A NaN mismatch is refused too.
    if mismatch <= config.branch_tolerance {
        return Ok(mismatch);
    }
    Err(Error::OtherAssemblyMode {
        iterations,
        outside: None,
        joint_mismatch: mismatch,
    })
}
