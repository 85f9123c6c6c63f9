//! The chains whose plain interval solve is undecided, solved again with what the certifier
//! knows more (see the [module docs of `certify`](super), "Reachability"): the
//! discriminant's mean-value enclosure in place of its natural one, each root solved on its
//! own and its enclosure shaved (see [`super::shave`]) before the `branch where` condition is
//! evaluated over it, in the order the IKM tries the roots.

use super::Certifier;
use super::taylor::{TaylorWork, centre_point, meet};
use crate::graph::expr::Graph;
use crate::graph::interval::{Inputs, Interval, IntervalProgram};
use crate::passes::closed_form::{self, Backend};
use crate::passes::ikm::ChainSolution;
use crate::passes::interval_solve::{ChainVerdict, IntervalBackend, IntervalSolveError};

/// The programs of one chain's second solve.
#[derive(Clone, Debug)]
pub(super) struct Resolver {
    /// 0-based chain index.
    k: usize,
    /// The roots in the order the IKM tries them, each without a condition: the chain's own
    /// for a chain without a run-time condition.
    roots: Vec<ChainSolution>,
    /// The coefficients, in [`ChainSolution::coefficients`] order.
    coefficients: IntervalProgram,
    /// The condition's value, for a root selected at run time.
    condition: Option<IntervalProgram>,
}

impl Resolver {
    /// The programs of chain `k` (0-based) of shape `solution`, whose nodes are in `g`.
    pub(super) fn new(g: &Graph, k: usize, solution: &ChainSolution) -> Resolver {
        let (roots, condition) = match solution.branch() {
            Some((first, Some(condition))) => {
                let other = ChainSolution::other_root(first);
                let roots = [first, other].map(|b| solution.with_branch(b, None));
                (roots.to_vec(), Some(IntervalProgram::new(g, &[condition])))
            }
            _ => (vec![*solution], None),
        };
        Resolver {
            k,
            roots,
            coefficients: IntervalProgram::new(g, &solution.coefficients()),
            condition,
        }
    }
}

/// [`IntervalBackend`] with the discriminant known better: `d` is the meet of `plus - minus`
/// and `tight`, a second enclosure of the exact discriminant that need not hold the `f64`
/// rounding, so it decides a sign only beyond `margin`.
struct Tight {
    tight: Interval,
    margin: f64,
}

impl Backend for Tight {
    type Value = Interval;
    type Error = IntervalSolveError;
    fn lit(&mut self, v: f64) -> Interval {
        IntervalBackend.lit(v)
    }
    fn neg(&mut self, a: Interval) -> Interval {
        IntervalBackend.neg(a)
    }
    fn add(&mut self, a: Interval, b: Interval) -> Interval {
        IntervalBackend.add(a, b)
    }
    fn sub(&mut self, a: Interval, b: Interval) -> Interval {
        IntervalBackend.sub(a, b)
    }
    fn mul(&mut self, a: Interval, b: Interval) -> Interval {
        IntervalBackend.mul(a, b)
    }
    fn div(&mut self, a: Interval, b: Interval) -> Interval {
        IntervalBackend.div(a, b)
    }
    fn bind<const K: usize>(
        &mut self,
        _: [&str; K],
        values: [Interval; K],
        _: bool,
    ) -> [Interval; K] {
        values
    }
    /// As [`IntervalBackend`]'s, with the sign of `d` also decided by `tight` beyond `margin`.
    fn sqrt_discriminant(
        &mut self,
        chain: usize,
        plus: Interval,
        minus: Interval,
    ) -> Result<Interval, IntervalSolveError> {
        let plain = IntervalBackend.sqrt_discriminant(chain, plus, minus);
        if !matches!(plain, Err(IntervalSolveError::Undecided)) {
            return plain;
        }
        let d = meet(plus - minus, self.tight);
        if self.tight.hi < -self.margin {
            return Err(IntervalSolveError::Unreachable);
        }
        let scale = plus.mig().max(minus.mig());
        if self.tight.lo > self.margin && d.lo > 0.0 && scale >= f64::MIN_POSITIVE {
            Ok(d.sqrt())
        } else {
            Err(IntervalSolveError::Undecided)
        }
    }
    fn revolute_angle(&mut self, y: Interval, x: Interval, r: Interval) -> Interval {
        IntervalBackend.revolute_angle(y, x, r)
    }
    fn sign(&mut self, v: Interval) -> Interval {
        IntervalBackend.sign(v)
    }
}

impl Certifier {
    /// Chain `k`'s verdict over the box `pose`, for a chain whose plain interval solve is
    /// undecided, with `tight` and `margin` the discriminant's second enclosure (see [`Tight`]):
    /// as the IKM, the first root where the condition holds over the whole box, the other one
    /// where the first one's fails over it and the other one's holds, none where both fail.
    pub(super) fn resolve(
        &self,
        k: usize,
        pose: &[Interval],
        (tight, margin): (Interval, f64),
        nodes: &mut Vec<Interval>,
        w: &mut TaylorWork,
    ) -> ChainVerdict {
        let Some(resolver) = self.resolvers.get(k) else {
            return ChainVerdict::Undecided;
        };
        for root in &resolver.roots {
            let q = match self.solve_root(resolver, root, pose, (tight, margin), nodes) {
                ChainVerdict::Joint(q) => self.shave_root(resolver, root, q, pose, nodes, w),
                // Both roots share the discriminant: the first one's refusal is the chain's.
                other => return other,
            };
            let Some(condition) = &resolver.condition else {
                return ChainVerdict::Joint(q);
            };
            single(w, self.n, k, q);
            let mut value = [Interval::UNDEFINED];
            let inputs = Inputs {
                params: &self.params,
                pose,
                joints: &w.single,
            };
            condition.run_inputs(&inputs, nodes, &mut value);
            let [value] = value;
            // As the IKM: the root where the condition is positive.
            if value.lo > 0.0 {
                return ChainVerdict::Joint(q);
            }
            if value.hi > 0.0 || value.is_undefined() {
                return ChainVerdict::Undecided;
            }
        }
        ChainVerdict::Unreachable
    }

    /// The closed form of one root over the pose box `x` (a box or a point), the
    /// discriminant also enclosed by `tight` beyond `margin`.
    fn solve_root(
        &self,
        resolver: &Resolver,
        root: &ChainSolution,
        x: &[Interval],
        (tight, margin): (Interval, f64),
        nodes: &mut Vec<Interval>,
    ) -> ChainVerdict {
        let mut c = [Interval::UNDEFINED; 3];
        let inputs = Inputs {
            params: &self.params,
            pose: x,
            joints: &[],
        };
        resolver.coefficients.run_inputs(&inputs, nodes, &mut c);
        let mut next = c.iter().copied();
        let mut backend = Tight { tight, margin };
        let coefficient = || next.next().unwrap_or(Interval::UNDEFINED);
        match closed_form::solve(&mut backend, resolver.k + 1, root, coefficient, "q") {
            Ok(s) if !s.q.is_undefined() => ChainVerdict::Joint(s.q),
            Ok(_) | Err(IntervalSolveError::Undecided) => ChainVerdict::Undecided,
            Err(IntervalSolveError::Unreachable) => ChainVerdict::Unreachable,
        }
    }

    /// The enclosure `q` of one root of a chain over the box, shaved.
    fn shave_root(
        &self,
        resolver: &Resolver,
        root: &ChainSolution,
        q: Interval,
        pose: &[Interval],
        nodes: &mut Vec<Interval>,
        w: &mut TaylorWork,
    ) -> Interval {
        let (n, k) = (self.n, resolver.k);
        centre_point(pose, w);
        let centre = std::mem::take(&mut w.centre);
        // At a point the plain closed form decides (no second enclosure needed).
        let at_centre = self.solve_root(resolver, root, &centre, (Interval::UNDEFINED, 0.0), nodes);
        w.centre = centre;
        let ChainVerdict::Joint(qm) = at_centre else {
            return q;
        };
        single(w, n, k, meet(qm, q));
        std::mem::swap(&mut w.centre_joints, &mut w.single);
        self.slopes_at_centre(nodes, w);
        single(w, n, k, q);
        let mut joints = std::mem::take(&mut w.single);
        self.shave(pose, &mut joints, nodes, w);
        let shaved = joints.get(k).copied().unwrap_or(q);
        w.single = joints;
        // Shaving only moves ends inwards, within q.
        if shaved.is_undefined() { q } else { shaved }
    }
}

/// `w.single`: joint `k` at `q`, the other `n - 1` undefined.
fn single(w: &mut TaylorWork, n: usize, k: usize, q: Interval) {
    w.single.clear();
    w.single.resize(n, Interval::UNDEFINED);
    if let Some(slot) = w.single.get_mut(k) {
        *slot = q;
    }
}
