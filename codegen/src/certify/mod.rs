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
//! Over a box, [`ChainIntervalSolver`](crate::passes::interval_solve::ChainIntervalSolver) gives
//! each chain's joint interval `I_k` (or proves that the IKM refuses every pose); `J_x`, `J_q` are
//! evaluated on the pose box and the `I_k`, and `A_par`, `A_ser` are built from them with the same
//! formulas in outward-rounded interval arithmetic
//! ([`Interval`](crate::graph::interval::Interval)), so each interval matrix `A` holds the exact
//! matrix of every pose of the box. For such an `A` (see [`regular`](crate::certify::regular)),
//! with `M = mid(A)`, `C ~ M^-1` any `f64` matrix (its accuracy only affects how tight the bound
//! is) and `beta` an upper bound of `||I - C A||_F` over `A`, evaluated in interval arithmetic with
//! `C` as point intervals: if `beta < 1`, then for every point matrix `Ã` of `A` and every unit
//! vector `v`,
//!
//! ```text
//! ||C Ã v|| >= ||v|| - ||(I - C Ã) v|| >= 1 - ||I - C Ã||_2 >= 1 - ||I - C Ã||_F >= 1 - beta
//! ||C Ã v|| <= ||C||_2 ||Ã v||
//! => sigma_min(Ã) = min_v ||Ã v|| >= (1 - beta) / ||C||_2
//! ```
//!
//! with `||C||_2 <= min(||C||_F, sqrt(||C||_1 ||C||_inf))` bounded above in interval arithmetic,
//! and `sigma_max(Ã) <= ||Ã||_F <= sqrt(sum mag(A_ij)^2)`. For `A_par`, whose exact rows are
//! unit vectors, also `||Ã||_F = sqrt(n)`; the smaller of the two bounds is taken. Hence, every
//! quotient rounded down and every norm rounded up,
//!
//! ```text
//! c_par >= (1 - beta) / (||C||_2 min(||A_par||_F, sqrt(n)))     c_ser >= (1 - beta') / ||C'||_2
//! ```
//!
//! and a box is certified when both lower bounds are at least `eps` and every `I_k` lies in its
//! joint's declared range. It is refused when some chain's IKM is proven to refuse every pose, or
//! some `I_k` lies entirely outside its range.
//!
//! The bounds are of the exact real figures at the real poses of the box; the `f64` figures
//! computed at a pose differ from those by their own rounding (a few ulps of a well-conditioned
//! computation).

use crate::graph::interval::{Interval, IntervalProgram};
use crate::passes::differentiate::Kinematics;
use crate::passes::interval_solve::ChainIntervalSolver;
use pkm_dsl::ir::{ActuatorKind, Model, PoseKind};
use std::fmt;

mod bisect;
pub mod regular;
mod verdict;

pub use bisect::Certification;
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
    /// Declared joint ranges, per chain.
    limits: Vec<Option<(f64, f64)>>,
    /// `J_x` then `J_q`, row-major n x n each.
    jacobians: IntervalProgram,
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
            limits: model.chains.iter().map(|c| c.limits).collect(),
            jacobians: IntervalProgram::new(&kin.graph, &kin.constraint_jacobian_outputs()),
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
