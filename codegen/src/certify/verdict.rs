//! The test of one box: the chains' interval solves, the joint ranges, then the conditioning
//! bounds of [`super::regular`].

use super::regular::{self, Lower, Work};
use super::taylor::{EncloseBuffers, TaylorWork, meet};
use super::{Certifier, PoseBox, pt, sqrt_of_squares};
use crate::graph::interval::Interval;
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
    pub(super) nodes: Vec<Interval>,
    pub(super) pose: Vec<Interval>,
    pub(super) joints: Vec<Interval>,
    /// `J_x` then `J_q`.
    pub(super) jacobians: Vec<Interval>,
    /// The row norms `n_i` of `J_x S_x^-1`.
    rows: Vec<Interval>,
    /// `D' J_x S_x^-1` or `D' J_q S_q^-1`.
    scaled: Vec<Interval>,
    work: Work,
    pub(super) taylor: TaylorWork,
    centred: Centred,
}

/// The centred form of `D' J_x S_x^-1`: its centre value and its partial derivatives.
#[derive(Clone, Debug, Default)]
struct Centred {
    centre: Vec<Interval>,
    gradients: Vec<Interval>,
}

impl Scratch {
    /// Empty buffers (they grow on the first box).
    pub fn new() -> Scratch {
        Scratch::default()
    }

    /// The pose coordinate that made most of the Jacobian enclosures' widths in the last
    /// verdict (the one to bisect), if that verdict computed them all (finite).
    pub(super) fn split_hint(&self) -> Option<usize> {
        let smear = &self.taylor.smear;
        if smear.is_empty() || smear.iter().any(|s| !s.is_finite()) {
            return None;
        }
        let mut best: Option<(usize, f64)> = None;
        for (i, &s) in smear.iter().enumerate() {
            // Strictly larger: a tie keeps the lower index.
            if best.is_none_or(|(_, b)| s > b) {
                best = Some((i, s));
            }
        }
        best.filter(|&(_, s)| s > 0.0).map(|(i, _)| i)
    }
}

impl Certifier {
    /// What is proven about the box `b` (see [`BoxVerdict`]); a box with another number of
    /// coordinates than [`Certifier::dim`], or with `lo > hi` or a non-finite bound somewhere,
    /// is undecided.
    pub fn verdict(&self, b: &PoseBox, scratch: &mut Scratch) -> BoxVerdict {
        // No hint from an earlier box.
        scratch.taylor.smear.clear();
        if b.lo.len() != self.n || b.hi.len() != self.n {
            return BoxVerdict::Undecided;
        }
        scratch.pose.clear();
        let pose = (b.lo.iter().zip(&b.hi)).map(|(&lo, &hi)| Interval::new(lo, hi));
        scratch.pose.extend(pose);
        if scratch.pose.iter().any(|i| i.is_undefined()) {
            return BoxVerdict::Undecided;
        }
        if let Err(refused) = self.joints(scratch) {
            return refused;
        }
        // The enclosures can only help where every chain is solved (the box may be certified)
        // or a solved joint straddles an end of its range (the box may be refused).
        let solved = scratch.joints.iter().all(|q| !q.is_undefined());
        if !solved && self.ranges(&scratch.joints).is_ok() && !self.straddles(&scratch.joints) {
            return BoxVerdict::Undecided;
        }
        self.enclose(EncloseBuffers {
            nodes: &mut scratch.nodes,
            pose: &mut scratch.pose,
            joints: &mut scratch.joints,
            jacobians: &mut scratch.jacobians,
            work: &mut scratch.taylor,
        });
        match self.ranges(&scratch.joints) {
            Err(refused) => refused,
            Ok(false) => BoxVerdict::Undecided,
            Ok(true) if self.regular(scratch) => BoxVerdict::Certified,
            Ok(true) => BoxVerdict::Undecided,
        }
    }

    /// Solves every chain over `scratch.pose` into `scratch.joints` (the interval solves, and
    /// [`Certifier::resolve`] where those are undecided; undefined for a chain not decided):
    /// `Err` with the refusal of a chain proven to refuse the box, by its root or its joint
    /// range.
    fn joints(&self, scratch: &mut Scratch) -> Result<(), BoxVerdict> {
        let Scratch {
            nodes,
            pose,
            joints,
            ..
        } = scratch;
        joints.clear();
        let refused = |chain: usize, reason| BoxVerdict::Refused {
            chain: chain + 1,
            reason,
        };
        for (k, solver) in self.solvers.iter().enumerate() {
            let q = match solver.solve(&self.params, pose, nodes) {
                ChainVerdict::Joint(q) => q,
                ChainVerdict::Unreachable => return Err(refused(k, RefusalReason::NoRoot)),
                // Another chain may still refuse the box.
                ChainVerdict::Undecided => Interval::UNDEFINED,
            };
            joints.push(q);
            if self.range(k, q) == Err(RefusalReason::JointRange) {
                return Err(refused(k, RefusalReason::JointRange));
            }
        }
        if joints.iter().all(|q| !q.is_undefined()) {
            return Ok(());
        }
        // The undecided chains again, with the discriminants' mean-value enclosures: first
        // the refusals, then the solves until one stays undecided (the box is then undecided
        // unless refused, which the rest could only prove by their range).
        let w = &mut scratch.taylor;
        self.discriminants(pose, joints, nodes, w);
        for (k, q) in joints.iter().enumerate() {
            let tight = w
                .tight
                .get(k)
                .copied()
                .unwrap_or((Interval::UNDEFINED, 0.0));
            if q.is_undefined() && tight.0.hi < -tight.1 {
                return Err(refused(k, RefusalReason::NoRoot));
            }
        }
        for (k, q) in joints.iter_mut().enumerate() {
            if !q.is_undefined() {
                continue;
            }
            let tight = w
                .tight
                .get(k)
                .copied()
                .unwrap_or((Interval::UNDEFINED, 0.0));
            match self.resolve(k, pose, tight, nodes, w) {
                ChainVerdict::Joint(resolved) => *q = resolved,
                ChainVerdict::Unreachable => return Err(refused(k, RefusalReason::NoRoot)),
                ChainVerdict::Undecided => break,
            }
            if self.range(k, *q) == Err(RefusalReason::JointRange) {
                return Err(refused(k, RefusalReason::JointRange));
            }
        }
        Ok(())
    }

    /// Whether every joint of `joints` (from chain 1 on) is defined and within its declared
    /// range over the box: `Err` with the refusal of the first one that lies entirely outside
    /// its range.
    fn ranges(&self, joints: &[Interval]) -> Result<bool, BoxVerdict> {
        let mut decided = true;
        for (k, &q) in joints.iter().enumerate() {
            match self.range(k, q) {
                Ok(inside) => decided &= inside,
                Err(reason) => {
                    return Err(BoxVerdict::Refused {
                        chain: k + 1,
                        reason,
                    });
                }
            }
        }
        Ok(decided)
    }

    /// Whether chain `k`'s joint interval `q` is defined and proven within the chain's
    /// declared range; `Err(JointRange)` if it lies entirely outside it.
    fn range(&self, k: usize, q: Interval) -> Result<bool, RefusalReason> {
        if q.is_undefined() {
            return Ok(false);
        }
        match self.limits.get(k) {
            Some(&Some((lo, hi))) if q.hi < lo || q.lo > hi => Err(RefusalReason::JointRange),
            Some(&Some((lo, hi))) => Ok(lo <= q.lo && q.hi <= hi),
            _ => Ok(true),
        }
    }

    /// Whether some defined joint of `joints` straddles an end of its declared range.
    fn straddles(&self, joints: &[Interval]) -> bool {
        (joints.iter().zip(&self.limits)).any(|(q, limits)| match limits {
            Some((lo, hi)) => !q.is_undefined() && (q.lo < *lo || q.hi > *hi),
            None => false,
        })
    }

    /// Whether both conditionings are proven at least `eps` over the box, with the Jacobian
    /// enclosures of [`Certifier::enclose`] (see the module docs, "The conditioning bounds").
    fn regular(&self, scratch: &mut Scratch) -> bool {
        let n = self.n;
        let Scratch {
            jacobians,
            rows,
            scaled,
            work,
            taylor,
            centred,
            ..
        } = scratch;
        let (jx, jq) = jacobians.split_at(jacobians.len().min(n * n));
        // Row norms of J_x S_x^-1, each proven positive (else D_r is not defined).
        rows.clear();
        for i in 0..n {
            let sum = (0..n).fold(pt(0.0), |s, j| s + self.entry(jx, i, j, true).sqr());
            let norm = sqrt_of_squares(sum);
            if norm.is_undefined() || norm.lo <= 0.0 {
                return false;
            }
            rows.push(meet(norm, self.row_form(i, jx, norm, taylor)));
        }
        // D_r = diag(nu_i / n_i) D' with D' = diag(1 / nu_i): `shrink` and `stretch` bound
        // nu_i / n_i below and above over the box.
        let (mut shrink, mut stretch) = (f64::INFINITY, 0.0f64);
        for norm in rows.iter() {
            let ratio = pt(norm.mid()) / *norm;
            if ratio.is_undefined() {
                return false;
            }
            shrink = shrink.min(ratio.lo);
            stretch = stretch.max(ratio.hi);
        }
        self.scale(jx, rows, true, scaled);
        let centred = self.centred(taylor, rows, centred);
        if !self.parallel(scaled, centred, (shrink, stretch), work) {
            return false;
        }
        if self.taylor.diagonal() {
            return self.serial_diagonal(jq, rows);
        }
        self.scale(jq, rows, false, scaled);
        let Some(mut lower) = regular::sigma_min_parts(scaled, n, work) else {
            return false;
        };
        let eps = self.config.singular_below;
        let bound = |l: &Lower| l.bound().map(|b| (pt(shrink) * pt(b)).lo);
        if bound(&lower).is_some_and(|b| b >= eps) {
            return true;
        }
        work.tighten(&mut lower, n);
        bound(&lower).is_some_and(|b| b >= eps)
    }

    /// `c_par >= eps` over the box, from `b = D' J_x S_x^-1` and the bounds `shrink <= nu_i /
    /// n_i <= stretch`: `sigma_min(A_par) >= shrink sigma_min(b)`, `sigma_max(A_par) <=
    /// min(sqrt(n), stretch sigma_max(b))`. The cheap norms first, the tight ones only where
    /// they may decide.
    fn parallel(
        &self,
        b: &[Interval],
        centred: Option<(&[Interval], &[Interval], &[Interval])>,
        (shrink, stretch): (f64, f64),
        work: &mut Work,
    ) -> bool {
        let n = self.n;
        let eps = self.config.singular_below;
        let Some(mut lower) = regular::sigma_min_parts(b, n, work) else {
            return false;
        };
        let unit_rows = pt(n as f64).sqrt().hi;
        let c_par = |lower: &Lower, sigma_max_b: Option<f64>| {
            let sigma_min = pt(shrink) * pt(lower.bound().unwrap_or(f64::NAN));
            let sigma_max = sigma_max_b.map_or(unit_rows, |s| (pt(stretch) * pt(s)).hi);
            // A NaN quotient proves nothing, as a small one.
            (sigma_min / pt(sigma_max.min(unit_rows))).lo
        };
        let cheap_max = regular::frobenius_upper(b);
        if c_par(&lower, cheap_max) >= eps {
            return true;
        }
        // At best (margin 1, ||C||_2 down by sqrt(n), sigma_max(A_par) down to 1, as its rows
        // are unit vectors) is it enough?
        let ideal = Lower {
            margin: 1.0,
            c_norm: (pt(lower.c_norm) / pt(unit_rows)).lo,
        };
        let ideal = c_par(&ideal, Some(1.0 / stretch));
        if ideal.is_nan() || ideal < eps {
            return false;
        }
        if let Some((centre, gradients, delta)) = centred {
            work.recentre(&mut lower, centre, gradients, delta, n);
        }
        if lower.margin <= 0.0 {
            return false;
        }
        work.tighten(&mut lower, n);
        let tight_max = regular::spectral_upper(b, n, work);
        c_par(&lower, tight_max) >= eps
    }

    /// The centred form of `D' J_x S_x^-1` for [`Certifier::parallel`] (see
    /// [`regular::Work::recentre`]): its value at the box centre and its partial derivatives
    /// over the box, from the mean-value data of [`Certifier::enclose`] (`None` where that does
    /// not apply), scaled as [`Certifier::scale`]; then `X - m`.
    fn centred<'a>(
        &self,
        taylor: &'a TaylorWork,
        rows: &[Interval],
        out: &'a mut Centred,
    ) -> Option<(&'a [Interval], &'a [Interval], &'a [Interval])> {
        let n = self.n;
        if !self.taylor.diagonal() {
            return None;
        }
        out.centre.clear();
        out.gradients.clear();
        for (i, norm) in rows.iter().enumerate() {
            let nu = pt(norm.mid());
            for j in 0..n {
                let scale = pt(self.pose_scale.get(j).copied().unwrap_or(f64::NAN)) * nu;
                let centre = taylor.centre_values.get(i * n + j).copied();
                out.centre
                    .push(centre.unwrap_or(Interval::UNDEFINED) / scale);
                for l in 0..n {
                    let g = taylor.gradients.get((i * n + j) * n + l).copied();
                    out.gradients.push(g.unwrap_or(Interval::UNDEFINED) / scale);
                }
            }
        }
        Some((&out.centre, &out.gradients, &taylor.delta))
    }

    /// The mean-value form of the norm `n_i` of row `i` of `J_x S_x^-1` over the box, given its
    /// natural enclosure `norm` (positive) and the entries' enclosures `jx`:
    /// `n_i(m) + sum_l (sum_j a_ij da_ij/dx_l / n_i) (X_l - m_l)`, `a_ij` the entries (see the
    /// module docs, "Point row scaling"); undefined where the mean-value data do not apply.
    fn row_form(&self, i: usize, jx: &[Interval], norm: Interval, taylor: &TaylorWork) -> Interval {
        let n = self.n;
        if !self.taylor.diagonal() {
            return Interval::UNDEFINED;
        }
        let get = |v: &[Interval], e: usize| v.get(e).copied().unwrap_or(Interval::UNDEFINED);
        let scale = |j: usize| pt(self.pose_scale.get(j).copied().unwrap_or(f64::NAN));
        let centre = (0..n).fold(pt(0.0), |s, j| {
            s + (get(&taylor.centre_values, i * n + j) / scale(j)).sqr()
        });
        let mut form = sqrt_of_squares(centre);
        for (l, &dx) in taylor.delta.iter().enumerate() {
            let mut slope = pt(0.0);
            for j in 0..n {
                let a = self.entry(jx, i, j, true);
                let d = get(&taylor.gradients, (i * n + j) * n + l) / scale(j);
                slope = slope + a * d;
            }
            form = form + slope / norm * dx;
        }
        form
    }

    /// `c_ser >= eps` over the box for a diagonal `J_q`: `A_ser` is diagonal, so
    /// `sigma_min(A_ser) = min_k |J_q[k][k]| / (t_k n_k)`.
    fn serial_diagonal(&self, jq: &[Interval], rows: &[Interval]) -> bool {
        let n = self.n;
        let eps = self.config.singular_below;
        (0..n).all(|k| {
            let entry = self.entry(jq, k, k, false);
            let norm = rows.get(k).copied().unwrap_or(Interval::UNDEFINED);
            // mig(entry) / n_k, rounded down; undefined proves nothing.
            let bound = (pt(entry.mig()) / norm).lo;
            bound >= eps
        })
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

    /// `out = D' J S^-1` with `D' = diag(1 / mid(n_i))` for the row norms `rows` (see
    /// [`Certifier::entry`]).
    fn scale(&self, j: &[Interval], rows: &[Interval], pose: bool, out: &mut Vec<Interval>) {
        out.clear();
        for (i, norm) in rows.iter().enumerate() {
            let nu = pt(norm.mid());
            out.extend((0..self.n).map(|c| self.entry(j, i, c, pose) / nu));
        }
    }
}
