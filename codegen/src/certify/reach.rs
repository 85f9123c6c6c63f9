//! The mean-value enclosures of the chains' discriminants (see the [module docs of
//! `certify`](super), "Reachability"): a chain whose discriminant is negative at every pose of
//! the box has no root there, whichever its branch; one whose discriminant is positive has
//! both, and [`Certifier::resolve`] goes on with them.

use super::taylor::{TaylorWork, centre_point, meet};
use super::{Certifier, pt};
use crate::graph::interval::Interval;

/// The discriminant must be below `-MARGIN (|plus| + |minus|)`: a margin far above the
/// rounding of the `f64` IKM, so that it refuses too.
const MARGIN: f64 = 1e-9;

impl Certifier {
    /// `w.tight`: per chain the mean-value enclosure of its discriminant over the box `pose`
    /// (met with the natural one; undefined where that is) and the margin its sign is judged
    /// beyond.
    pub(super) fn discriminants(
        &self,
        pose: &[Interval],
        joints: &[Interval],
        nodes: &mut Vec<Interval>,
        w: &mut TaylorWork,
    ) {
        let n = self.n;
        let t = &self.taylor;
        centre_point(pose, w);
        self.run(&t.discriminant, pose, &[], nodes, &mut w.roots);
        let get = |v: &[Interval], i: usize| v.get(i).copied().unwrap_or(Interval::UNDEFINED);
        // The mean-value forms only where they may decide: an undecided chain whose natural
        // enclosure holds 0.
        let straddles = |k: usize| {
            let d = get(&w.roots, k);
            get(joints, k).is_undefined() && d.lo <= 0.0 && d.hi >= 0.0
        };
        let forms = (0..n).any(straddles);
        if forms {
            self.run(&t.discriminant, &w.centre, &[], nodes, &mut w.centre_roots);
            self.run(
                &t.discriminant_gradient,
                pose,
                &[],
                nodes,
                &mut w.root_slopes,
            );
        }
        w.tight.clear();
        for k in 0..n {
            let natural = get(&w.roots, k);
            let mut d = natural;
            // The mean-value form needs D_k continuous over the box: its natural enclosure
            // defined.
            if forms && !natural.is_undefined() {
                let mut form = get(&w.centre_roots, k);
                for (l, &dx) in w.delta.iter().enumerate() {
                    form = form + get(&w.root_slopes, k * n + l) * dx;
                }
                d = meet(natural, form);
            }
            let scale = get(&w.roots, n + k).mag() + get(&w.roots, 2 * n + k).mag();
            let margin = (pt(MARGIN) * pt(scale)).hi;
            // A NaN margin decides nothing.
            w.tight.push((
                d,
                if margin.is_nan() {
                    f64::INFINITY
                } else {
                    margin
                },
            ));
        }
    }
}
