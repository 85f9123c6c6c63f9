//! The redundant estimate: the runtime's [`pkm::fkm::fkm_redundant`] on the interpreted graph.

use std::cmp::Ordering;

use nalgebra::{DMatrix, DVector};
use pkm::Error;
use pkm::SensorInfo;
use pkm::fkm::{DEFAULT_GATE_TAIL, FkmConfig, chi_square_quantile, quantisation_sigma};
use pkm_dsl::ir::Model;

use super::{
    Method, Solution, Verdict, all_finite, check_input, check_pose_ranges, limit_step, newton,
    small_step, solve_vector,
};
use crate::eval::{Evaluator, matrix};

/// The noise model and stopping rules of [`redundant`], as the runtime's
/// `RedundantFkmConfig` at run-time sizes.
#[derive(Clone, Debug, PartialEq)]
pub struct RedundantConfig {
    /// Stopping rules and step limit of the Newton start and the Gauss-Newton steps.
    pub newton: FkmConfig<f64>,
    /// Standard deviation of each motor (N, joint units); finite and `> 0`.
    pub motor_sigma: Vec<f64>,
    /// Standard deviation of each measured quantity `reading / ratio` (R); finite and `> 0`.
    pub sensor_sigma: Vec<f64>,
    /// The largest accepted `chi^2`, or `None` for no statistical gate.
    pub chi2_bound: Option<f64>,
}

impl RedundantConfig {
    /// As `RedundantFkmConfig::quantisation`: `motor_sigma` on every motor, each sensor's
    /// quantisation noise, and the gate at [`DEFAULT_GATE_TAIL`].
    pub fn quantisation(model: &Model, motor_sigma: f64) -> Self {
        let sensor_sigma = model
            .sensors
            .iter()
            .map(|s| {
                quantisation_sigma(&SensorInfo {
                    name: "",
                    ratio: s.ratio,
                    resolution: s.resolution,
                    weight: s.weight,
                    unit: "",
                })
            })
            .collect();
        let bound = chi_square_quantile(model.sensors.len(), DEFAULT_GATE_TAIL);
        Self {
            newton: FkmConfig::default(),
            motor_sigma: vec![motor_sigma; model.chains.len()],
            sensor_sigma,
            chi2_bound: bound.is_finite().then_some(bound),
        }
    }

    /// This configuration without the chi-square gate (the workspace check stays).
    pub fn without_chi2_gate(self) -> Self {
        Self {
            chi2_bound: None,
            ..self
        }
    }
}

/// `g^T diag(w)` of a `C x N` matrix `g`.
fn weighted_transpose(g: &DMatrix<f64>, w: &[f64]) -> DMatrix<f64> {
    let mut gt = g.transpose();
    for (mut col, wk) in gt.column_iter_mut().zip(w) {
        col *= *wk;
    }
    gt
}

/// `sum_k w_k e_k^2`.
fn weighted_square(e: &[f64], w: &[f64]) -> f64 {
    e.iter().zip(w).map(|(e, w)| e * e * w).sum()
}

/// Best pose from the motors `q` and the readings `r` (reading units), step for step the
/// runtime's [`pkm::fkm::fkm_redundant`]: from [`super::measured`] or, without it or when it
/// refuses the readings, [`super::closed_form`] or [`newton`] from `start` (which fixes the
/// working mode), then Gauss-Newton on `e_q = J_q^-1 f(x, q)` (weights `1 / motor_sigma^2`) and
/// `e_r = h(x, q + e_q) - r / ratio` (weights `1 / sensor_sigma^2`) until the step is small;
/// the estimate must lie within the declared pose ranges, have an IKM, and pass the gate.
///
/// # Errors
/// Those of [`newton`]; `Length` / `NonFinite { "readings" }` for bad readings, `NonFinite {
/// "sigma" }` for a bad standard deviation, `NonFinite { "result" / "residual" }` on
/// overflow, `Singular` for a near-singular `J_q` or normal matrix, `NotConverged`,
/// `OtherAssemblyMode` outside a pose range, `Inconsistent` when the gate refuses.
pub fn redundant(
    ev: &Evaluator,
    p: &[f64],
    q: &[f64],
    r: &[f64],
    start: &[f64],
    config: &RedundantConfig,
) -> Result<Solution, Error> {
    let (n, rr) = (ev.n(), ev.r());
    check_input(r, rr, "readings")?;
    let positive = |v: &f64| v.is_finite() && *v > 0.0;
    let sigmas_ok = config.motor_sigma.len() == n && config.sensor_sigma.len() == rr;
    if !sigmas_ok
        || !config.motor_sigma.iter().all(positive)
        || !config.sensor_sigma.iter().all(positive)
    {
        return Err(Error::NonFinite { what: "sigma" });
    }
    let wq: Vec<f64> = config.motor_sigma.iter().map(|s| 1.0 / (s * s)).collect();
    let wr: Vec<f64> = config.sensor_sigma.iter().map(|s| 1.0 / (s * s)).collect();
    let ratio: Vec<f64> = ev.model().sensors.iter().map(|s| s.ratio).collect();
    let target: Vec<f64> = r.iter().zip(&ratio).map(|(r, k)| r / k).collect();

    // The runtime's start: the measured closed form, else (none, or it refuses the readings)
    // the joints alone.
    let plain = match super::measured(ev, p, q, r, start, &config.newton) {
        Some(Ok(s)) => s,
        _ => super::closed_form(ev, p, q, start, &config.newton)
            .unwrap_or_else(|| newton(ev, p, q, start, &config.newton))?,
    };
    let mut x = DVector::from_vec(plain.pose);
    let mut used = plain.iterations;
    let mut chi = 0.0;
    for _ in 0..config.newton.max_iterations {
        used += 1;
        let f = ev.constraints(p, x.as_slice(), q);
        let (jx, jq) = ev.constraint_jacobians(p, x.as_slice(), q);
        let gq = pkm::linalg::solve_checked_dynamic(&jq, &jx)?;
        let eq = solve_vector(&jq, &f)?;
        let qhat: Vec<f64> = q.iter().zip(eq.iter()).map(|(q, e)| q + e).collect();
        let (hx, hq) = ev.sensor_jacobians(p, x.as_slice(), &qhat);
        let hr = ev.readings(p, x.as_slice(), &qhat);
        let er: Vec<f64> = (0..rr).map(|k| hr[k] / ratio[k] - target[k]).collect();
        let gr = hx + hq * &gq;
        if !all_finite(gr.as_slice()) || !all_finite(&er) {
            return Err(Error::NonFinite { what: "result" });
        }
        chi = (weighted_square(eq.as_slice(), &wq) + weighted_square(&er, &wr)).sqrt();
        if !chi.is_finite() {
            return Err(Error::NonFinite { what: "residual" });
        }
        let gqw = weighted_transpose(&gq, &wq);
        let grw = weighted_transpose(&gr, &wr);
        let a = &gqw * &gq + &grw * &gr;
        let b = &gqw * &eq + &grw * matrix(rr, 1, &er);
        let chol = a.cholesky().ok_or(Error::Singular {
            condition: f64::INFINITY,
        })?;
        let step = -chol.solve(&b);
        let dx = limit_step(
            DVector::from_column_slice(step.as_slice()),
            config.newton.max_step,
        );
        x += &dx;
        if !all_finite(x.as_slice()) {
            return Err(Error::NonFinite { what: "result" });
        }
        if small_step(&dx, &x, config.newton.step_tolerance) {
            let x = super::snap_to_ranges(ev, x.as_slice(), config.newton.step_tolerance);
            check_pose_ranges(ev.model(), &x, used)?;
            let verdict = check_consistency(ev, p, &x, q, chi, config)?;
            return Ok(Solution {
                pose: x,
                method: Method::GaussNewton,
                iterations: used,
                residual: chi,
                verdict,
                roots: None,
            });
        }
    }
    Err(Error::NotConverged {
        iterations: used,
        residual: chi,
    })
}

/// The runtime's gate at the converged estimate `x` with weighted residual `chi`: `chi^2`
/// within the bound, `IKM(x)` defined and, with the bound, within `sqrt(bound)` motor
/// sigmas of `q` (less `branch_tolerance` of rounding).
fn check_consistency(
    ev: &Evaluator,
    p: &[f64],
    x: &[f64],
    q: &[f64],
    chi: f64,
    config: &RedundantConfig,
) -> Result<Verdict, Error> {
    let chi2 = chi * chi;
    // A NaN bound refuses too.
    let within = |b: f64| matches!(chi2.partial_cmp(&b), Some(Ordering::Less | Ordering::Equal));
    if let Some(b) = config.chi2_bound
        && !within(b)
    {
        return Err(Error::Inconsistent {
            what: "chi2",
            value: chi2,
            bound: b,
        });
    }
    let limit = config.chi2_bound.map(f64::sqrt);
    let motors_bound = limit.unwrap_or(f64::INFINITY);
    let qx = ev.ikm(p, x).map_err(|_| Error::Inconsistent {
        what: "motors",
        value: f64::INFINITY,
        bound: motors_bound,
    })?;
    let verdict = |motor_sigmas| Verdict::Consistent {
        chi2,
        chi2_bound: config.chi2_bound,
        motor_sigmas,
    };
    let Some(limit) = limit else {
        return Ok(verdict(None));
    };
    let tol = config.newton.branch_tolerance;
    let mut worst = 0.0f64;
    for ((a, b), s) in qx.iter().zip(q).zip(&config.motor_sigma) {
        worst = worst.max(((a - b).abs() - tol) / s);
    }
    if worst <= limit {
        Ok(verdict(Some(worst)))
    } else {
        Err(Error::Inconsistent {
            what: "motors",
            value: worst,
            bound: motors_bound,
        })
    }
}
