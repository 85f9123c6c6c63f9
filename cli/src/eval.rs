//! Run-time evaluation of a model: the derived expression graph interpreted with
//! [`pkm_codegen::graph::eval::eval`], and the same closed forms and matrix steps as the generated
//! code, on dynamically sized nalgebra matrices.
//!
//! - IKM: each chain's coefficients from the graph, then the closed-form solve of
//!   [`pkm_codegen::passes::closed_form`] (the description the generated code is emitted from), run in
//!   `f64` by [`pkm_codegen::passes::numeric::solve_chain`] (with the run-time root selection
//!   of a `branch where` chain);
//! - `J = J_x^-1 J_q` by a row-equilibrated LU with the generated code's conditioning check
//!   (refused past `1 / sqrt(eps)`);
//! - `H = dh/dx J + dh/dq`, and `TEJ = M+ = (M^T W M)^-1 M^T W` with `M = [I; H]` and
//!   `W = diag(1, .., 1, weights)`, by a Cholesky factorisation of `I + H^T diag(w) H`.
//!
//! Errors are reported the way the generated code reports them (same kinds, chains and
//! discriminants): [`EvalError`] is `pkm::Error`.

use nalgebra::DMatrix;
use pkm_codegen::graph::eval::eval;
use pkm_codegen::graph::expr::{Graph, NodeId, Var};
use pkm_codegen::passes::closed_form::SolveError;
use pkm_codegen::passes::differentiate::Kinematics;
use pkm_codegen::passes::implicit::{self, ImplicitError};
use pkm_codegen::passes::numeric::{self, ChainError};
use pkm_dsl::ir::Model;
use serde_json::{Value, json};

use crate::params::slot_names;

/// Why an evaluation failed: the runtime's error, with the kinds, chains and discriminants
/// the generated code returns.
pub type EvalError = pkm::Error;

/// `{"error": {"kind": .., .., "message": ..}}`, the error object `pkmc eval` prints.
pub fn error_json(error: &EvalError) -> Value {
    let mut body = match *error {
        EvalError::Unreachable {
            chain,
            discriminant,
        } => json!({"kind": "unreachable", "chain": chain, "discriminant": discriminant}),
        EvalError::Singular { condition } => json!({
            "kind": "singular",
            "condition": finite_or_inf(condition),
        }),
        EvalError::NonFinite { what } => json!({"kind": "non_finite", "what": what}),
        EvalError::NotConverged {
            iterations,
            residual,
        } => json!({"kind": "not_converged", "iterations": iterations, "residual": residual}),
        EvalError::Length {
            what,
            expected,
            found,
        } => json!({"kind": "length", "what": what, "expected": expected, "found": found}),
        EvalError::OutOfRange { variable, value } => {
            json!({"kind": "out_of_range", "variable": variable, "value": value})
        }
        EvalError::BranchCondition { chain } => json!({"kind": "branch_condition", "chain": chain}),
        EvalError::Underflow { chain, scale } => {
            json!({"kind": "underflow", "chain": chain, "scale": scale})
        }
        EvalError::Inconsistent { what, value, bound } => {
            json!({"kind": "inconsistent", "what": what, "value": value, "bound": bound})
        }
        EvalError::OtherAssemblyMode {
            iterations,
            outside,
            joint_mismatch,
        } => json!({
            "kind": "other_assembly_mode",
            "iterations": iterations,
            "outside": outside.map(|(variable, value)| json!({"variable": variable, "value": value})),
            "joint_mismatch": finite_or_inf(joint_mismatch),
        }),
        EvalError::Unrepresentable { residual } => {
            json!({"kind": "unrepresentable", "residual": residual})
        }
        // `pkm::Error` is non-exhaustive: a kind added later still prints its message.
        _ => json!({"kind": "other"}),
    };
    body["message"] = json!(message(error));
    json!({ "error": body })
}

/// `v`, or `"inf"` where JSON has no number for it.
fn finite_or_inf(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        json!("inf")
    }
}

/// The runtime's message, except that `pkmc eval` has always named a non-finite quantity
/// without the runtime's "(NaN or infinity)".
fn message(error: &EvalError) -> String {
    match *error {
        EvalError::NonFinite { what } => format!("non-finite value in {what}"),
        _ => error.to_string(),
    }
}

/// Velocity Jacobians, as the generated `pkm::Jacobians`.
#[derive(Clone, Debug, PartialEq)]
pub struct Jacobians {
    /// `df/dx` (N x N).
    pub jx: DMatrix<f64>,
    /// `-df/dq` (N x N).
    pub jq: DMatrix<f64>,
    /// `J_x^-1 J_q` (N x N).
    pub j: DMatrix<f64>,
}

/// Everything `pkmc eval` prints for one pose.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// The pose (N).
    pub pose: Vec<f64>,
    /// The parameter slots used.
    pub params: Vec<f64>,
    /// IKM joints (N).
    pub q: Vec<f64>,
    /// Closure residuals at (x, q) (N; about zero).
    pub constraints: Vec<f64>,
    /// The Jacobians.
    pub jacobians: Jacobians,
    /// Sensor readings `ratio * h` (R).
    pub readings: Vec<f64>,
    /// `H = dh/dx J + dh/dq` (R x N).
    pub h: DMatrix<f64>,
    /// `M+` (N x (N + R)).
    pub tej: DMatrix<f64>,
}

/// A compiled model ready to evaluate: its IR, its derived graph and the output lists.
#[derive(Debug)]
pub struct Evaluator {
    model: Model,
    kin: Kinematics,
    jac_outputs: Vec<NodeId>,
    sensor_jac_outputs: Vec<NodeId>,
}

/// `Var -> value` for the full pose `x` (the pose, then the implicit unknowns:
/// [`implicit::full_pose`]), joints `q` and parameters `p` (NaN outside them).
pub(crate) fn env<'a>(
    g: &'a Graph,
    p: &'a [f64],
    x: &'a [f64],
    q: &'a [f64],
) -> impl Fn(Var) -> f64 + 'a {
    move |v| {
        let (vals, i) = match v {
            Var::Pose(_) | Var::Implicit(_) => match g.full_pose_index(v) {
                Some(i) => (x, i),
                None => return f64::NAN,
            },
            Var::Joint(i) => (q, usize::from(i)),
            Var::Param(i) => (p, usize::from(i)),
            // `pkmc eval` evaluates no function of the rates.
            Var::Rate(_) => return f64::NAN,
        };
        vals.get(i).copied().unwrap_or(f64::NAN)
    }
}

/// The full pose `[x, u]` at `x`, the implicit unknowns NaN where their solve fails (the
/// functions without an error return then give NaN, as the generated ones do).
pub(crate) fn full_pose_or_nan(kin: &Kinematics, p: &[f64], x: &[f64]) -> Vec<f64> {
    implicit::full_pose(&kin.implicit, &kin.graph, p, x)
        .unwrap_or_else(|_| [x, &vec![f64::NAN; kin.implicit.count]].concat())
}

/// The full pose `[x, u]` at `x`, or the solve's error as the generated IKM reports it.
///
/// # Errors
/// `OutOfRange` naming the unknown, or the solve's `NotConverged` / `Singular` / `NonFinite`.
pub(crate) fn full_pose(kin: &Kinematics, p: &[f64], x: &[f64]) -> Result<Vec<f64>, EvalError> {
    implicit::full_pose(&kin.implicit, &kin.graph, p, x).map_err(|e| match e {
        ImplicitError::OutOfRange { name, value } => EvalError::OutOfRange {
            // A `&'static str`, as the generated code's: one short name leaked on this error
            // path of a one-shot command.
            variable: Box::leak(name.into_boxed_str()),
            value,
        },
        ImplicitError::Solve(e) => e,
    })
}

/// A failed closed-form solve as the generated code reports it.
fn solve_error(e: SolveError) -> EvalError {
    match e {
        SolveError::Unreachable {
            chain,
            discriminant,
        } => EvalError::Unreachable {
            chain,
            discriminant,
        },
        SolveError::NonFiniteDiscriminant => EvalError::NonFinite {
            what: "discriminant",
        },
        SolveError::Underflow { chain, scale } => EvalError::Underflow { chain, scale },
        SolveError::NotConverged {
            iterations,
            residual,
            ..
        } => EvalError::NotConverged {
            iterations,
            residual,
        },
    }
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Row-major `rows x cols` entries as a matrix.
pub(crate) fn matrix(rows: usize, cols: usize, entries: &[f64]) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |i, j| {
        entries.get(i * cols + j).copied().unwrap_or(f64::NAN)
    })
}

impl Evaluator {
    /// An evaluator of an already derived model.
    pub fn new(model: Model, kin: Kinematics) -> Self {
        let jac_outputs = kin.constraint_jacobian_outputs();
        let sensor_jac_outputs = kin.sensor_jacobian_outputs();
        Self {
            model,
            kin,
            jac_outputs,
            sensor_jac_outputs,
        }
    }

    /// Compile model text (diagnostics rendered against `display`, as the macro renders them).
    ///
    /// # Errors
    /// [`SourceError::Diagnostics`](crate::model::SourceError::Diagnostics).
    pub fn from_source(text: &str, display: &str) -> Result<Self, crate::model::SourceError> {
        let (model, kin) = crate::model::Source::inline(text, display, "robot").compile()?;
        Ok(Self::new(model, kin))
    }

    /// The IR.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The derived kinematics (graph and output nodes).
    pub fn kinematics(&self) -> &Kinematics {
        &self.kin
    }

    /// Degrees of freedom.
    pub fn n(&self) -> usize {
        self.kin.n
    }

    /// Redundant sensors.
    pub fn r(&self) -> usize {
        self.kin.r
    }

    /// The nominal parameter slots.
    pub fn nominal(&self) -> Vec<f64> {
        self.model.nominal_slots()
    }

    /// Closed-form IKM `q(x)` (N).
    ///
    /// # Errors
    /// `NonFinite` for a non-finite pose (`"pose"`), parameters (`"params"`), discriminant or
    /// result; `OutOfRange` for a pose outside a declared pose range; `Unreachable` when a
    /// chain cannot reach the pose.
    pub fn ikm(&self, p: &[f64], x: &[f64]) -> Result<Vec<f64>, EvalError> {
        if x.len() != self.n() || !all_finite(x) {
            return Err(EvalError::NonFinite { what: "pose" });
        }
        // Declared pose ranges, as the generated code checks them (before any solve).
        for (v, value) in self.model.pose.iter().zip(x) {
            if let Some((lo, hi)) = v.range
                && !(*value >= lo && *value <= hi)
            {
                // The error names the variable with a `&'static str`, as the generated code's
                // does: one short name leaked on this error path of a one-shot command.
                let variable: &'static str = Box::leak(v.name.clone().into_boxed_str());
                return Err(EvalError::OutOfRange {
                    variable,
                    value: *value,
                });
            }
        }
        if p.len() != self.model.param_slots || !all_finite(p) {
            return Err(EvalError::NonFinite { what: "params" });
        }
        // The implicit unknowns first, as the generated IKM solves them.
        let x = &full_pose(&self.kin, p, x)?;
        // Each chain's solve, with the run-time root selection of a `branch where` chain.
        let mut q = Vec::with_capacity(self.n());
        for (k, s) in self.kin.ikm.iter().enumerate() {
            let solved = numeric::solve_chain(&self.kin.graph, k, s, p, x);
            q.push(solved.map_err(|e| match e {
                ChainError::Solve(e) => solve_error(e),
                ChainError::BranchCondition { chain } => EvalError::BranchCondition { chain },
            })?);
        }
        if !all_finite(&q) {
            return Err(EvalError::NonFinite { what: "result" });
        }
        // Declared joint ranges, as the generated code checks them.
        for (k, (chain, v)) in self.model.chains.iter().zip(&q).enumerate() {
            if let Some((lo, hi)) = chain.limits
                && !(*v >= lo && *v <= hi)
            {
                let outside = if *v < lo { lo - v } else { v - hi };
                return Err(EvalError::Unreachable {
                    chain: k + 1,
                    discriminant: -outside,
                });
            }
        }
        Ok(q)
    }

    /// Closure residuals `f(x, q)` (N).
    pub fn constraints(&self, p: &[f64], x: &[f64], q: &[f64]) -> Vec<f64> {
        eval(
            &self.kin.graph,
            &self.kin.constraints,
            &env(&self.kin.graph, p, &full_pose_or_nan(&self.kin, p, x), q),
        )
    }

    /// `(J_x, J_q) = (df/dx, -df/dq)`, each N x N.
    pub fn constraint_jacobians(
        &self,
        p: &[f64],
        x: &[f64],
        q: &[f64],
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = self.n();
        let v = eval(
            &self.kin.graph,
            &self.jac_outputs,
            &env(&self.kin.graph, p, &full_pose_or_nan(&self.kin, p, x), q),
        );
        let (jx, jq) = v.split_at(n * n);
        (matrix(n, n, jx), matrix(n, n, jq))
    }

    /// `J_x`, `J_q` and `J = J_x^-1 J_q`.
    ///
    /// # Errors
    /// `NonFinite` for non-finite inputs (`"pose"`, `"joints"`) or Jacobians (`"jacobian"`),
    /// `Singular` near a parallel singularity.
    pub fn jacobians(&self, p: &[f64], x: &[f64], q: &[f64]) -> Result<Jacobians, EvalError> {
        if !all_finite(x) {
            return Err(EvalError::NonFinite { what: "pose" });
        }
        if !all_finite(q) {
            return Err(EvalError::NonFinite { what: "joints" });
        }
        let (jx, jq) = self.constraint_jacobians(p, x, q);
        if !all_finite(jx.as_slice()) || !all_finite(jq.as_slice()) {
            return Err(EvalError::NonFinite { what: "jacobian" });
        }
        // The generated code's row-equilibrated elimination and conditioning check.
        let j = pkm::linalg::solve_checked_dynamic(&jx, &jq)?;
        Ok(Jacobians { jx, jq, j })
    }

    /// Readings `ratio * h(x, q)` (R).
    pub fn readings(&self, p: &[f64], x: &[f64], q: &[f64]) -> Vec<f64> {
        let h = eval(
            &self.kin.graph,
            &self.kin.sensors,
            &env(&self.kin.graph, p, &full_pose_or_nan(&self.kin, p, x), q),
        );
        self.model
            .sensors
            .iter()
            .zip(h)
            .map(|(s, h)| s.ratio * h)
            .collect()
    }

    /// `(dh/dx, dh/dq)`, each R x N.
    pub fn sensor_jacobians(
        &self,
        p: &[f64],
        x: &[f64],
        q: &[f64],
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        let (n, r) = (self.n(), self.r());
        let v = eval(
            &self.kin.graph,
            &self.sensor_jac_outputs,
            &env(&self.kin.graph, p, &full_pose_or_nan(&self.kin, p, x), q),
        );
        let (hx, hq) = v.split_at(r * n);
        (matrix(r, n, hx), matrix(r, n, hq))
    }

    /// `H = dh/dx J + dh/dq` (R x N) given the Jacobians at (x, q).
    ///
    /// # Errors
    /// `NonFinite` for non-finite sensor Jacobians or result.
    pub fn sensor_jacobian(
        &self,
        p: &[f64],
        x: &[f64],
        q: &[f64],
        jac: &Jacobians,
    ) -> Result<DMatrix<f64>, EvalError> {
        let (hx, hq) = self.sensor_jacobians(p, x, q);
        if !all_finite(hx.as_slice()) || !all_finite(hq.as_slice()) {
            return Err(EvalError::NonFinite {
                what: "sensor jacobian",
            });
        }
        let h = hx * &jac.j + hq;
        if !all_finite(h.as_slice()) {
            return Err(EvalError::NonFinite { what: "result" });
        }
        Ok(h)
    }

    /// `M+ = (M^T W M)^-1 M^T W` (N x (N + R)) for `M = [I; H]`, `W = diag(1, .., weights)`.
    ///
    /// # Errors
    /// `Singular` when `I + H^T W H` is not positive definite (non-positive weights),
    /// `NonFinite` for an overflowing result.
    pub fn tej_from_h(&self, h: &DMatrix<f64>) -> Result<DMatrix<f64>, EvalError> {
        let (n, r) = (self.n(), self.r());
        let mut htw = h.transpose();
        for (k, s) in self.model.sensors.iter().enumerate() {
            htw.column_mut(k).scale_mut(s.weight);
        }
        let a = DMatrix::<f64>::identity(n, n) + &htw * h;
        let chol = a.cholesky().ok_or(EvalError::Singular {
            condition: f64::INFINITY,
        })?;
        let mut rhs = DMatrix::<f64>::zeros(n, n + r);
        rhs.view_mut((0, 0), (n, n)).fill_with_identity();
        rhs.view_mut((0, n), (n, r)).copy_from(&htw);
        let tej = chol.solve(&rhs);
        if !all_finite(tej.as_slice()) {
            return Err(EvalError::NonFinite { what: "result" });
        }
        Ok(tej)
    }

    /// The TEJ at (x, q) (N x (N + R)); the identity without sensors.
    ///
    /// # Errors
    /// As [`jacobians`](Self::jacobians), [`sensor_jacobian`](Self::sensor_jacobian) and
    /// [`tej_from_h`](Self::tej_from_h).
    pub fn tej(&self, p: &[f64], x: &[f64], q: &[f64]) -> Result<DMatrix<f64>, EvalError> {
        let jac = self.jacobians(p, x, q)?;
        let h = self.sensor_jacobian(p, x, q, &jac)?;
        self.tej_from_h(&h)
    }

    /// IKM at `x`, then everything else at (x, q).
    ///
    /// # Errors
    /// The first error of the chain IKM -> Jacobians -> H -> TEJ.
    pub fn evaluate(&self, p: &[f64], x: &[f64]) -> Result<Evaluation, EvalError> {
        let q = self.ikm(p, x)?;
        let constraints = self.constraints(p, x, &q);
        let jacobians = self.jacobians(p, x, &q)?;
        let readings = self.readings(p, x, &q);
        // An IKM-consistent pose can still give a non-finite output (a sensor measuring the
        // square root of a negative quantity): an error, never a NaN in the result.
        for (what, values) in [("constraints", &constraints), ("readings", &readings)] {
            if !pkm::linalg::all_finite_slice(values) {
                return Err(EvalError::NonFinite { what });
            }
        }
        let h = self.sensor_jacobian(p, x, &q, &jacobians)?;
        let tej = self.tej_from_h(&h)?;
        Ok(Evaluation {
            pose: x.to_vec(),
            params: p.to_vec(),
            q,
            constraints,
            jacobians,
            readings,
            h,
            tej,
        })
    }

    /// The JSON that `pkmc eval` prints.
    pub fn to_json(&self, e: &Evaluation) -> Value {
        let rows = |m: &DMatrix<f64>| -> Value {
            m.row_iter()
                .map(|r| r.iter().copied().collect::<Vec<f64>>())
                .collect::<Vec<_>>()
                .into()
        };
        let params: serde_json::Map<String, Value> = slot_names(&self.model)
            .into_iter()
            .zip(&e.params)
            .map(|(k, v)| (k, json!(v)))
            .collect();
        let mut out = json!({
            "robot": self.model.name,
            "pose_names": self.model.pose.iter().map(|v| v.name.as_str()).collect::<Vec<_>>(),
            "pose": e.pose,
            "params": params,
            "joint_names": self.model.chains.iter().map(|c| c.joint_name.as_str()).collect::<Vec<_>>(),
            "q": e.q,
            "constraints": e.constraints,
            "jx": rows(&e.jacobians.jx),
            "jq": rows(&e.jacobians.jq),
            "j": rows(&e.jacobians.j),
            "sensor_names": self.model.sensors.iter().map(|s| s.name.as_str()).collect::<Vec<_>>(),
            "readings": e.readings,
            "h": rows(&e.h),
            "tej": rows(&e.tej),
        });
        // The rest of the full pose and the passive joints, for models that have them.
        let full = full_pose_or_nan(&self.kin, &e.params, &e.pose);
        let unknowns = self.model.implicit.iter().zip(full.iter().skip(self.n()));
        for (key, dependent) in [("dependent", true), ("passive", false)] {
            let values: serde_json::Map<String, Value> = unknowns
                .clone()
                .filter(|(v, _)| v.dependent == dependent)
                .map(|(v, value)| (v.name.clone(), json!(value)))
                .collect();
            if let (false, Some(object)) = (values.is_empty(), out.as_object_mut()) {
                object.insert(key.to_owned(), Value::Object(values));
            }
        }
        out
    }
}
