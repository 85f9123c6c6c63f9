//! Regions of the pose space proven reachable and regular, by interval branch and bound.
//!
//! A [`Certifier`](crate::certify::Certifier) decides a box of poses
//! ([`PoseBox`](crate::certify::PoseBox)) in one of three ways
//! ([`Certifier::verdict`](crate::certify::Certifier::verdict)): *certified*, proven that **every**
//! pose of the box is reachable and regular; *refused*, proven that **no** pose of it is reachable;
//! *undecided*, nothing proven. [`Certifier::certify`](crate::certify::Certifier::certify) bisects
//! the undecided boxes of a region level by level until each is decided, or the depth or the
//! evaluation budget runs out ([`Certification`](crate::certify::Certification)).
//!
//! # The figures
//!
//! For a pose `x` with joints `q` (the IKM's) and the characteristic length `L` (see
//! [`CertifyConfig`](crate::certify::CertifyConfig)):
//!
//! - `S_x = diag(s_i)`, `s_i = L` for an angle pose coordinate, `1` for a length;
//!   `S_q = diag(t_j)`, `t_j = L` for a revolute joint, `1` for a prismatic one;
//! - `n_i = || row i of J_x S_x^-1 ||_2`, `D_r = diag(1 / n_i)`;
//! - `A_par = D_r J_x S_x^-1` (unit rows), the parallel conditioning
//!   `c_par = sigma_min(A_par) / sigma_max(A_par)`;
//! - `A_ser = D_r J_q S_q^-1`, the serial conditioning `c_ser = sigma_min(A_ser)`;
//! - a pose is *regular* when `c_par >= eps` and `c_ser >= eps` (`eps`: `singular_below`),
//!   *reachable* when every chain's IKM has its root and every joint with a declared range lies in
//!   it (closed range). Declared pose ranges are not part of it: the region is the caller's.
//!
//! # The proof
//!
//! Everything below is outward-rounded interval arithmetic
//! ([`Interval`](crate::graph::interval::Interval)): an enclosure `[v](X)` of an expression over
//! a box holds its exact value at every point of the box, and an undefined one proves nothing.
//! `X` is the pose box, `m` its centre (a point of it), `Δ_l = X_l - m_l`; "natural" is the
//! plain interval evaluation of an expression over the box. Two enclosures of the same values
//! are intersected whenever both are known.
//!
//! ## Reachability
//!
//! [`ChainIntervalSolver`](crate::passes::interval_solve::ChainIntervalSolver) runs chain `k`'s
//! closed form over `X`: it proves the IKM refuses every pose (no root, or neither root meets
//! the `branch where` condition), or gives an interval `Q_k` that holds the IKM's joint
//! `q_k(x)` at every pose; the closed form then takes the same decisions over the whole box and
//! each of its operations is defined there, so `q_k` is **continuous** over `X`. A box is
//! refused when some chain refuses it, or some `Q_k` lies entirely outside the joint's declared
//! range.
//!
//! Where that solve is undecided (`Certifier::resolve`), the discriminant `D_k` (`a^2 + b^2 -
//! c^2` of `a cos q + b sin q = c`, `k1^2 - 4 k2 k0` of a quadratic) is enclosed once more by its
//! mean-value form `[D_k](X) ⊆ D_k(m) + sum_l [dD_k/dx_l](X) Δ_l` (`D_k` is smooth where its
//! natural enclosure is defined): `D_k < 0` at every pose means no real joint satisfies the
//! closure (`a cos q + b sin q` ranges over `[-sqrt(a^2 + b^2), sqrt(a^2 + b^2)]`), the box is
//! refused; `D_k > 0` lets the closed form go on. Both are judged beyond a margin of `1e-9
//! (|plus| + |minus|)` (the two terms of `D_k`), far above the rounding of the `f64` IKM, which
//! then decides alike. Each root is then solved alone (no condition), its interval shaved (see
//! "The joints"), and the condition evaluated over it, in the IKM's order: the first root where
//! it is proven positive over the box, the other one where the first's is proven non-positive,
//! a refusal where both are.
//!
//! ## The joints
//!
//! The closed form solves the closure exactly: `f_k(x, q_k(x)) = 0` at every pose.
//!
//! - *Shaving* (module `shave`): let `t` be a number with `t < q_k(m)` (proven: below the
//!   interval solve of the point `m`) and `0 ∉ [f_k](X, t)`. Then `q_k(x) > t` at every pose:
//!   else, `q_k` being continuous on the segment from `m` to a pose `x'` with `q_k(x') <= t`,
//!   some pose `x*` has `q_k(x*) = t`, and `f_k(x*, t) = 0`. Likewise above. The trials start at
//!   the ends of the first-order prediction and move outwards.
//! - *First order* (implicit function theorem): where `f_k` is defined over `X x Q_k` and
//!   `J_q[k][k] = -df_k/dq_k` excludes 0 there (each constraint reads its own chain's joint only:
//!   `J_q` is diagonal, checked at
//!   [`Certifier::new`](crate::certify::Certifier::new); else only the natural enclosures are
//!   used), `q_k` is `C^1` with `dq_k/dx_l = J_x[k][l] / J_q[k][k]`, so by the mean value
//!   theorem `q_k(X) ⊆ [q_k(m)] + sum_l [dq_k/dx_l](X, Q) Δ_l`, `[q_k(m)]` the point solve.
//! - *Second order*: with `H_k[j][l] = d(dq_k/dx_l)/dx_j = (dJ_x[k][l]/dx_j - dq_k/dx_l
//!   dJ_q[k][k]/dx_j) / J_q[k][k]`, the total derivatives `dA/dx_j` below, Taylor's theorem with
//!   the Lagrange remainder along the segment gives `q_k(X) ⊆ [q_k(m)] + sum_l [dq_k/dx_l(m)]
//!   Δ_l + 1/2 sum_j [H_k[j][j]] Δ_j^2 + sum_{j<l} [H_k[j][l]] Δ_j Δ_l` (`[H_k[j][l]]` met with
//!   `[H_k[l][j]]`: the Hessian is symmetric), and the slopes' own mean-value form
//!   `dq_k/dx_l(X) ⊆ [dq_k/dx_l(m)] + sum_j [H_k[j][l]] Δ_j`.
//!
//! The operations are smooth wherever their enclosures and those of their derivatives are
//! defined (a division by an interval holding 0, a square root or `asin` at the end of its
//! domain, the branch cut of `atan2`, a pole of `tan` are undefined), so these forms are used
//! only where every enclosure they read is defined.
//!
//! ## The Jacobians
//!
//! Each entry `A` of `J_x` and `J_q` is a function of the pose alone along the IKM,
//! `A(x) = A(x, q(x))`, with `dA/dx_l = dA/dx_l (partial) + sum_k dA/dq_k dq_k/dx_l` (the second
//! partial derivatives of `f`, built by symbolic differentiation once, at
//! [`Certifier::new`](crate::certify::Certifier::new), on
//! a copy of the kinematics' graph), so `A(X) ⊆ [A(m)] + sum_l [dA/dx_l](X, Q) Δ_l`, met with the
//! natural `[A](X, Q)`.
//!
//! ## The conditioning bounds
//!
//! For an interval matrix `A` holding the exact matrix of every pose (see
//! [`regular`](crate::certify::regular)), with `M = mid(A)`, `C ~ M^-1` any `f64` matrix (its
//! accuracy only affects how tight the bound is) and `beta` an upper bound of `||I - C A||_F`
//! over `A`, evaluated in interval arithmetic with `C` as point intervals: if `beta < 1`, then
//! for every point matrix `Ã` of `A` and every unit vector `v`,
//!
//! ```text
//! ||C Ã v|| >= ||v|| - ||(I - C Ã) v|| >= 1 - ||I - C Ã||_2 >= 1 - ||I - C Ã||_F >= 1 - beta
//! ||C Ã v|| <= ||C||_2 ||Ã v||
//! => sigma_min(Ã) = min_v ||Ã v|| >= (1 - beta) / ||C||_2
//! ```
//!
//! - *Centred residual*: where the entries have their mean-value forms, `Ã = A(x) ∈ [A(m)] +
//!   sum_l G_l Δ_l` with `G_l` the interval matrix of the `[dA/dx_l]`, so `I - C A(x) ∈ I - C
//!   [A(m)] - sum_l (C G_l) Δ_l`, each product in interval arithmetic; its Frobenius bound is a
//!   second `beta`, the smaller one taken. It keeps the cancellations within `C G_l` that the
//!   entrywise enclosure loses.
//! - `||C||_2 <= min(||C||_F, sqrt(||C||_1 ||C||_inf))`, or by repeated squaring (only where
//!   the first may not decide): for `s > 0`, `G = (C / s)^T (C / s)` and `K = 2^3`,
//!   `||C||_2^2 / s^2 = ||G||_2` and `||G||_2^K = ||G^K||_2 <= ||G^K||_inf` (symmetric: `||.||_2
//!   <= sqrt(||.||_1 ||.||_inf) = ||.||_inf`), so `||C||_2 <= s ||G^K||_inf^(1 / 2K)`, within a
//!   factor `n^(1 / 4K)` (1.044 for `n = 4`) of `||C||_2`, with no appeal to an SVD's accuracy.
//! - `sigma_max(Ã) <= ||Ã||_F <= sqrt(sum mag(A_ij)^2)`, or `sigma_max(Ã) <= ||M||_2 + ||Ã -
//!   M||_2 <= ||M||_2 + ||R||_F` with `R_ij >= |A_ij - M_ij|` (Weyl's inequality; `||M||_2` by
//!   squaring).
//!
//! *Point row scaling*: the row norms `n_i` are enclosed (natural, met with their mean-value
//! form `n_i(m) + sum_l [sum_j a_ij da_ij/dx_l / n_i] Δ_l`, `a_ij` the entries of `J_x S_x^-1`,
//! valid as `n_i > 0`), `nu_i = mid(n_i)` and `B = D' J_x S_x^-1` with the point scaling
//! `D' = diag(1 / nu_i)`, so `A_par(x) = diag(nu_i / n_i(x)) B(x)` with `shrink <= nu_i /
//! n_i(x) <= stretch` over the box (`nu_i / [n_i]`). As `sigma_min(E F) >= sigma_min(E)
//! sigma_min(F)` and `sigma_max(E F) <= sigma_max(E) sigma_max(F)`, and the rows of `A_par` are
//! unit vectors (`sigma_max(A_par) <= ||A_par||_F = sqrt(n)`), every quotient rounded down and
//! every norm rounded up,
//!
//! ```text
//! c_par >= shrink sigma_min_lower(B) / min(sqrt(n), stretch sigma_max_upper(B))
//! ```
//!
//! (the scaling's dependency stays out of `B`). `J_q` diagonal makes `A_ser` diagonal:
//! `c_ser = min_k |J_q[k][k]| / (t_k n_k) >= min_k mig([J_q[k][k]]) / (t_k n_k.hi)`; else
//! `c_ser >= shrink sigma_min_lower(D' J_q S_q^-1)`. A box is certified when both lower bounds
//! are at least `eps` and every `Q_k` lies in its joint's declared range.
//!
//! The bounds are of the exact real figures at the real poses of the box; the `f64` figures
//! computed at a pose differ from those by their own rounding (a few ulps of a well-conditioned
//! computation).
//!
//! # The bisection
//!
//! Not part of the proof: an undecided box is halved in the pose coordinate that made most of
//! its Jacobian enclosures' widths (`sum` over the entries of `mag(dA/dx_l Δ_l)`, each entry
//! scaled as in `J S^-1`), unless that coordinate is much narrower, relative to the region,
//! than the widest one (then, and where the enclosures are not known, the widest).

use crate::graph::interval::Interval;
use crate::passes::differentiate::Kinematics;
use crate::passes::ikm::ChainSolution;
use crate::passes::interval_solve::ChainIntervalSolver;
use pkm_dsl::ir::{ActuatorKind, Model, PoseKind};
use std::fmt;

mod bisect;
mod branch;
mod reach;
pub mod regular;
mod shave;
mod taylor;
mod verdict;

pub use bisect::Certification;
use branch::Resolver;
use taylor::Taylor;
pub use verdict::{BoxVerdict, RefusalReason, Scratch};

/// The settings of a certification.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CertifyConfig {
    /// `L` (m): the length that makes angles comparable to lengths (default 0.1 m).
    pub characteristic_length: f64,
    /// `eps`: a pose is regular when both conditionings are at least this (default 0.01).
    pub singular_below: f64,
    /// The deepest bisection level (the region is level 0; default 24).
    pub max_depth: u32,
    /// The budget of box evaluations (default 2 000 000).
    pub max_boxes: usize,
}

impl Default for CertifyConfig {
    fn default() -> Self {
        CertifyConfig {
            characteristic_length: 0.1,
            singular_below: 0.01,
            max_depth: 24,
            max_boxes: 2_000_000,
        }
    }
}

/// Why a [`Certifier`] cannot be built.
#[derive(Clone, Debug, PartialEq)]
pub enum CertifyError {
    /// The parameter vector does not have one value per parameter slot.
    ParamLength {
        /// The model's parameter slots.
        expected: usize,
        /// The values given.
        found: usize,
    },
    /// The characteristic length is not a positive finite number.
    CharacteristicLength(f64),
    /// The singularity threshold is not a positive finite number.
    SingularBelow(f64),
    /// The model and its kinematics disagree on the number of pose coordinates, chains and
    /// Jacobian entries (kinematics derived from another model).
    Shape {
        /// Pose coordinates of the model.
        pose: usize,
        /// Chains of the model.
        chains: usize,
        /// Degrees of freedom of the kinematics.
        n: usize,
    },
    /// Chain `chain` (1-based) has no closed-form IKM: its joint is solved numerically, and
    /// the enclosures need the closed forms.
    NumericChain {
        /// 1-based chain number.
        chain: usize,
    },
    /// The model has implicit unknowns (passive joints, dependent coordinates), solved
    /// numerically: the enclosures need closed forms.
    ImplicitUnknowns {
        /// How many.
        count: usize,
    },
}

impl fmt::Display for CertifyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CertifyError::ParamLength { expected, found } => write!(
                f,
                "{found} parameter values given, the model has {expected} parameter slots"
            ),
            CertifyError::CharacteristicLength(v) => {
                write!(f, "the characteristic length must be positive, not {v}")
            }
            CertifyError::SingularBelow(v) => {
                write!(f, "the singularity threshold must be positive, not {v}")
            }
            CertifyError::Shape { pose, chains, n } => write!(
                f,
                "the model has {pose} pose coordinates and {chains} chains, its kinematics {n} \
                 degrees of freedom"
            ),
            CertifyError::NumericChain { chain } => write!(
                f,
                "chain {chain} is solved numerically (no closed-form IKM): certification needs \
                 every chain's closed form"
            ),
            CertifyError::ImplicitUnknowns { count } => write!(
                f,
                "the model has {count} implicit unknowns (passive joints or dependent \
                 coordinates) solved numerically: certification needs closed forms"
            ),
        }
    }
}

impl std::error::Error for CertifyError {}

/// A box of poses: coordinate `i` in `[lo[i], hi[i]]` (SI: m, rad). A fixed coordinate has
/// `lo == hi`.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseBox {
    /// Lower corner.
    pub lo: Vec<f64>,
    /// Upper corner.
    pub hi: Vec<f64>,
}

impl PoseBox {
    /// The box `[lo, hi]`.
    pub fn new(lo: Vec<f64>, hi: Vec<f64>) -> PoseBox {
        PoseBox { lo, hi }
    }

    /// The box of one pose.
    pub fn point(x: &[f64]) -> PoseBox {
        PoseBox {
            lo: x.to_vec(),
            hi: x.to_vec(),
        }
    }

    /// Number of coordinates (of the shorter corner, if they differ).
    pub fn dim(&self) -> usize {
        self.lo.len().min(self.hi.len())
    }

    /// The coordinates the box sweeps (`hi > lo`), in increasing order.
    pub fn swept(&self) -> Vec<usize> {
        (self.lo.iter().zip(&self.hi).enumerate())
            .filter(|(_, (lo, hi))| hi > lo)
            .map(|(i, _)| i)
            .collect()
    }

    /// The product of the widths of `coordinates` (1 for none; a missing coordinate counts 0).
    pub fn volume_over(&self, coordinates: &[usize]) -> f64 {
        coordinates
            .iter()
            .map(|&i| match (self.lo.get(i), self.hi.get(i)) {
                (Some(lo), Some(hi)) if hi > lo => hi - lo,
                _ => 0.0,
            })
            .product()
    }

    /// Whether pose `x` lies in the box (closed).
    pub fn contains(&self, x: &[f64]) -> bool {
        x.len() == self.lo.len()
            && x.len() == self.hi.len()
            && (x.iter().zip(self.lo.iter().zip(&self.hi))).all(|(v, (lo, hi))| lo <= v && v <= hi)
    }
}

/// The interval tests of one model at fixed parameters, compiled once; shared by the threads
/// of [`Certifier::certify`] (it is `Sync`), each with its own [`Scratch`].
#[derive(Clone, Debug)]
pub struct Certifier {
    /// Degrees of freedom.
    n: usize,
    params: Vec<f64>,
    config: CertifyConfig,
    /// One solver per chain, in chain order.
    solvers: Vec<ChainIntervalSolver>,
    /// Per chain, the programs of [`Certifier::resolve`].
    resolvers: Vec<Resolver>,
    /// Declared joint ranges, per chain.
    limits: Vec<Option<(f64, f64)>>,
    /// The programs of the Jacobians' enclosures.
    taylor: Taylor,
    /// `s_i` per pose coordinate, `t_j` per joint.
    pose_scale: Vec<f64>,
    joint_scale: Vec<f64>,
}

impl Certifier {
    /// The certifier of `model` (whose kinematics are `kin`) at parameters `params` (one value
    /// per slot, as [`Model::nominal_slots`] gives them).
    ///
    /// # Errors
    /// A parameter vector of the wrong length, a characteristic length or threshold that is
    /// not positive, kinematics of another shape than the model.
    pub fn new(
        model: &Model,
        kin: &Kinematics,
        params: &[f64],
        config: &CertifyConfig,
    ) -> Result<Certifier, CertifyError> {
        let n = kin.n;
        if model.pose.len() != n
            || model.chains.len() != n
            || kin.ikm.len() != n
            || kin.jx.len() != n * n
            || kin.jq.len() != n * n
        {
            return Err(CertifyError::Shape {
                pose: model.pose.len(),
                chains: model.chains.len(),
                n,
            });
        }
        if let Some(k) = kin.ikm.iter().position(ChainSolution::is_numeric) {
            return Err(CertifyError::NumericChain { chain: k + 1 });
        }
        if !kin.implicit.is_empty() {
            return Err(CertifyError::ImplicitUnknowns {
                count: kin.implicit.count,
            });
        }
        if params.len() != kin.p {
            return Err(CertifyError::ParamLength {
                expected: kin.p,
                found: params.len(),
            });
        }
        let l = config.characteristic_length;
        if !(l > 0.0 && l.is_finite()) {
            return Err(CertifyError::CharacteristicLength(l));
        }
        let eps = config.singular_below;
        if !(eps > 0.0 && eps.is_finite()) {
            return Err(CertifyError::SingularBelow(eps));
        }
        let solvers = (kin.ikm.iter().enumerate())
            .map(|(k, s)| ChainIntervalSolver::new(&kin.graph, k, s))
            .collect();
        let resolvers = (kin.ikm.iter().enumerate())
            .map(|(k, s)| Resolver::new(&kin.graph, k, s))
            .collect();
        let pose_scale = (model.pose.iter())
            .map(|v| match v.kind {
                PoseKind::Angle => l,
                PoseKind::Length => 1.0,
            })
            .collect();
        let joint_scale = (model.chains.iter())
            .map(|c| match c.actuator {
                ActuatorKind::Revolute => l,
                ActuatorKind::Prismatic => 1.0,
            })
            .collect();
        Ok(Certifier {
            n,
            params: params.to_vec(),
            config: *config,
            solvers,
            resolvers,
            limits: model.chains.iter().map(|c| c.limits).collect(),
            taylor: Taylor::new(kin),
            pose_scale,
            joint_scale,
        })
    }

    /// Degrees of freedom (the coordinates of a [`PoseBox`]).
    pub fn dim(&self) -> usize {
        self.n
    }

    /// The settings it was built with.
    pub fn config(&self) -> &CertifyConfig {
        &self.config
    }
}

/// `[v, v]`, the interval of an exact number (shorthand).
fn pt(v: f64) -> Interval {
    Interval::point(v)
}

/// The square root of a sum of squares: its lower bound may have been rounded below 0 (an
/// addition rounds `0 + 0` down to `-0x1p-1074`), where [`Interval::sqrt`] is undefined.
fn sqrt_of_squares(sum: Interval) -> Interval {
    Interval::new(sum.lo.max(0.0), sum.hi).sqrt()
}

#[cfg(test)]
mod tests;
