//! The test of one box: the chains' interval solves, the joint ranges, then the conditioning
//! bounds of [`super::regular`].

use super::regular::{self, Work};
use super::{Certifier, PoseBox, pt, sqrt_of_squares};
use crate::graph::interval::{Inputs, Interval};
use crate::passes::interval_solve::ChainVerdict;

/// Why a box is refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RefusalReason {
    /// The chain's IKM has no root at any pose of the box.
    NoRoot,
    /// The chain's joint lies outside its declared range at every pose of the box.
    JointRange,
}

/// What [`Certifier::verdict`] proves about a box.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoxVerdict {
    /// Every pose of the box is reachable and regular.
    Certified,
    /// No pose of the box is reachable.
    Refused {
        /// The chain that refuses every pose (1-based).
        chain: usize,
        /// Why.
        reason: RefusalReason,
    },
    /// Nothing proven.
    Undecided,
}

/// The buffers of [`Certifier::verdict`], reused from box to box (one per thread): after the
/// first box a verdict allocates nothing.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    /// The node values of the interval programs.
    nodes: Vec<Interval>,
    pose: Vec<Interval>,
    joints: Vec<Interval>,
    /// `J_x` then `J_q`.
    jacobians: Vec<Interval>,
    /// The row norms `n_i` of `J_x S_x^-1`.
    rows: Vec<Interval>,
    /// `A_par` or `A_ser`.
    scaled: Vec<Interval>,
    work: Work,
}

impl Scratch {
    /// Empty buffers (they grow on the first box).
    pub fn new() -> Scratch {
        Scratch::default()
    }
}

impl Certifier {
    /// What is proven about the box `b` (see [`BoxVerdict`]); a box with another number of
    /// coordinates than [`Certifier::dim`], or with `lo > hi` or a non-finite bound somewhere,
    /// is undecided.
    pub fn verdict(&self, b: &PoseBox, scratch: &mut Scratch) -> BoxVerdict {
        if b.lo.len() != self.n || b.hi.len() != self.n {
            return BoxVerdict::Undecided;
        }
        scratch.pose.clear();
        let pose = (b.lo.iter().zip(&b.hi)).map(|(&lo, &hi)| Interval::new(lo, hi));
        scratch.pose.extend(pose);
        if scratch.pose.iter().any(|i| i.is_undefined()) {
            return BoxVerdict::Undecided;
        }
        match self.joints(scratch) {
            Err(refused) => refused,
            Ok(false) => BoxVerdict::Undecided,
            Ok(true) if self.regular(scratch) => BoxVerdict::Certified,
            Ok(true) => BoxVerdict::Undecided,
        }
    }

    /// Solves every chain over `scratch.pose` into `scratch.joints`: `Err` with the refusal
    /// of the first chain proven to refuse the box, else whether every chain is proven to
    /// reach it within its joint range.
    fn joints(&self, scratch: &mut Scratch) -> Result<bool, BoxVerdict> {
        let Scratch {
            nodes,
            pose,
            joints,
            ..
        } = scratch;
        joints.clear();
        let mut decided = true;
        for (k, solver) in self.solvers.iter().enumerate() {
            let refused = |reason| BoxVerdict::Refused {
                chain: k + 1,
                reason,
            };
            let q = match solver.solve(&self.params, pose, nodes) {
                ChainVerdict::Joint(q) => q,
                ChainVerdict::Unreachable => return Err(refused(RefusalReason::NoRoot)),
                ChainVerdict::Undecided => {
                    // Another chain may still refuse the box.
                    decided = false;
                    Interval::UNDEFINED
                }
            };
            if let Some(&Some((lo, hi))) = self.limits.get(k)
                && !q.is_undefined()
            {
                if q.hi < lo || q.lo > hi {
                    return Err(refused(RefusalReason::JointRange));
                }
                decided &= lo <= q.lo && q.hi <= hi;
            }
            joints.push(q);
        }
        Ok(decided)
    }

    /// Whether both conditionings are proven at least `eps` over the box, with the joints of
    /// [`Certifier::joints`].
    fn regular(&self, scratch: &mut Scratch) -> bool {
        let n = self.n;
        let Scratch {
            nodes,
            pose,
            joints,
            jacobians,
            rows,
            scaled,
            work,
        } = scratch;
        jacobians.clear();
        jacobians.resize(2 * n * n, Interval::UNDEFINED);
        let inputs = Inputs {
            params: &self.params,
            pose,
            joints,
        };
        self.jacobians.run_inputs(&inputs, nodes, jacobians);
        let (jx, jq) = jacobians.split_at(n * n);
        // Row norms of J_x S_x^-1, each proven positive (else D_r is not defined).
        rows.clear();
        for i in 0..n {
            let sum = (0..n).fold(pt(0.0), |s, j| s + self.entry(jx, i, j, true).sqr());
            let norm = sqrt_of_squares(sum);
            if norm.is_undefined() || norm.lo <= 0.0 {
                return false;
            }
            rows.push(norm);
        }
        let eps = self.config.singular_below;
        // c_par: the exact rows of A_par are unit vectors, so ||A_par||_F = sqrt(n) too.
        self.scale(jx, rows, true, scaled);
        let Some(sigma_min) = regular::sigma_min_lower(scaled, n, work) else {
            return false;
        };
        let unit_rows = pt(n as f64).sqrt().hi;
        let sigma_max = regular::frobenius_upper(scaled).map_or(unit_rows, |f| f.min(unit_rows));
        // A NaN quotient proves nothing, as a small one.
        let c_par = (pt(sigma_min) / pt(sigma_max)).lo;
        if c_par.is_nan() || c_par < eps {
            return false;
        }
        // c_ser.
        self.scale(jq, rows, false, scaled);
        regular::sigma_min_lower(scaled, n, work).is_some_and(|s| s >= eps)
    }

    /// Entry `(i, j)` of `J S^-1` (`pose`: `J_x S_x^-1`, else `J_q S_q^-1`), `J` row-major.
    fn entry(&self, j: &[Interval], row: usize, column: usize, pose: bool) -> Interval {
        let scale = if pose {
            &self.pose_scale
        } else {
            &self.joint_scale
        };
        match (j.get(row * self.n + column), scale.get(column)) {
            (Some(&e), Some(&s)) => e / pt(s),
            _ => Interval::UNDEFINED,
        }
    }

    /// `out = D_r J S^-1` with the row norms `rows` (see [`Certifier::entry`]).
    fn scale(&self, j: &[Interval], rows: &[Interval], pose: bool, out: &mut Vec<Interval>) {
        out.clear();
        for (i, &norm) in rows.iter().enumerate() {
            out.extend((0..self.n).map(|c| self.entry(j, i, c, pose) / norm));
        }
    }
}
