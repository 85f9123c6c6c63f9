//! Joint enclosures by shaving (the inequality is in the [module docs of `certify`](super),
//! "The joints"): a trial joint `t` strictly below an enclosure of `q_k(m)` with
//! `0 ∉ f_k(X, t)` lies below `q_k` at every pose of the box, one strictly above above. The
//! trials start at the ends of the first-order prediction `q_k(m) + sum_l dq_k/dx_l(m) (X_l -
//! m_l)` and move outwards, by a secant step on the distance of `f_k(X, t)` from excluding 0,
//! until one is proven or they leave the current enclosure.

use super::taylor::{TaylorWork, meet};
use super::{Certifier, pt};
use crate::graph::interval::Interval;

/// Trials per end of a joint enclosure.
const TRIES: usize = 3;

/// How far past the predicted step a new trial goes (a margin for the curvature).
const OVERSHOOT: f64 = 1.25;

impl Certifier {
    /// Tightens the ends of `joints` (each undefined or enclosing a joint continuous over the
    /// box `pose`) by shaving, from the centre values of `w` (`q(m)` in `w.centre_joints`,
    /// `J(m)` in `w.centre_values`, `dq/dx(m)` in `w.centre_slopes`) and `w.delta`.
    pub(super) fn shave(
        &self,
        pose: &[Interval],
        joints: &mut [Interval],
        nodes: &mut Vec<Interval>,
        w: &mut TaylorWork,
    ) {
        for upper in [false, true] {
            self.shave_end(pose, joints, nodes, w, upper);
        }
    }

    /// One end of [`Certifier::shave`]: the lower ends of the joints, or the upper ones.
    fn shave_end(
        &self,
        pose: &[Interval],
        joints: &mut [Interval],
        nodes: &mut Vec<Interval>,
        w: &mut TaylorWork,
        upper: bool,
    ) {
        let n = self.n;
        let get = |v: &[Interval], i: usize| v.get(i).copied().unwrap_or(Interval::UNDEFINED);
        let direction = if upper { 1.0 } else { -1.0 };
        // The first trials, in f64 (only what they prove matters): the ends of the prediction.
        w.trial.clear();
        for (k, q) in joints.iter().enumerate() {
            let spread: f64 = (w.delta.iter().enumerate())
                .map(|(l, d)| get(&w.centre_slopes, k * n + l).mid().abs() * d.mag())
                .sum();
            let qm = get(&w.centre_joints, k);
            let t = if upper { qm.hi } else { qm.lo } + direction * spread;
            // Undefined (no trial) unless strictly inside the current enclosure.
            w.trial.push(if q.lo < t && t < q.hi {
                pt(t)
            } else {
                Interval::UNDEFINED
            });
        }
        w.trial_last.clear();
        w.trial_last.resize(n, (f64::NAN, f64::NAN));
        for _ in 0..TRIES {
            if w.trial.iter().all(|t| t.is_undefined()) {
                return;
            }
            self.run(
                &self.taylor.residual,
                pose,
                &w.trial,
                nodes,
                &mut w.trial_values,
            );
            for (k, q) in joints.iter_mut().enumerate() {
                let (Some(trial), Some(last)) = (w.trial.get_mut(k), w.trial_last.get_mut(k))
                else {
                    break;
                };
                if trial.is_undefined() {
                    continue;
                }
                let t = trial.lo;
                let f = get(&w.trial_values, k);
                let qm = get(&w.centre_joints, k);
                // t strictly beyond q(m), f_k(x, t) != 0 at every pose of the box.
                let beyond = if upper { t > qm.hi } else { t < qm.lo };
                if beyond && (f.lo > 0.0 || f.hi < 0.0) {
                    let shaved = if upper {
                        Interval::new(q.lo, t)
                    } else {
                        Interval::new(t, q.hi)
                    };
                    *q = meet(*q, shaved);
                    *trial = Interval::UNDEFINED;
                    continue;
                }
                // Moving t outwards by d shifts f by about -direction J_q(m) d (J_q = -df/dq):
                // the deficit is the distance of 0 from the end of f that must cross it. From
                // the second trial on, the rate at which the deficit fell, if it fell.
                let jq = get(&w.centre_values, n * n + k * n + k).mid();
                let deficit = if direction * jq < 0.0 { -f.lo } else { f.hi };
                let secant = (last.1 - deficit) / (t - last.0).abs();
                let rate = if secant > 0.0 { secant } else { jq.abs() };
                *last = (t, deficit);
                let next = t + direction * OVERSHOOT * deficit / rate;
                *trial = if f.is_undefined() || !(q.lo < next && next < q.hi) {
                    Interval::UNDEFINED
                } else {
                    pt(next)
                };
            }
        }
    }
}
