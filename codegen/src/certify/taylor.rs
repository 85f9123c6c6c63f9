//! The mean-value (first-order Taylor) and second-order enclosures of the joints and of the
//! Jacobians over a box, as functions of the pose alone (the inequalities are in the [module
//! docs of `certify`](super), "The joints" and "The Jacobians").
//!
//! [`Taylor::new`] differentiates every non-constant entry of `J_x` and `J_q` once more, with
//! respect to every pose coordinate and every joint, on a copy of the kinematics' graph. A box
//! is then evaluated by [`Certifier::enclose`]: `J` at the box centre, the joints shaved
//! ([`super::shave`]), then `J`, its partial derivatives and `f` over the box and the shaved
//! joints (the natural enclosures, the joints' slopes and Hessians, the entries' gradients),
//! and last the entries' mean-value forms.

use super::{Certifier, pt};
use crate::graph::diff;
use crate::graph::expr::{Graph, NodeId, Terms, Var};
use crate::graph::interval::{Inputs, Interval, IntervalProgram};
use crate::passes::differentiate::Kinematics;
use crate::passes::ikm::ChainSolution;
use crate::passes::interval_solve::ChainVerdict;

/// The buffers [`Certifier::enclose`] works in (fields of the verdict's scratch, lent one by
/// one so that this module does not depend on the verdict's).
pub(super) struct EncloseBuffers<'a> {
    /// The node values of the interval programs.
    pub(super) nodes: &'a mut Vec<Interval>,
    /// The box.
    pub(super) pose: &'a mut Vec<Interval>,
    /// The joint enclosures (shaved in place).
    pub(super) joints: &'a mut Vec<Interval>,
    /// `J_x` then `J_q`, written.
    pub(super) jacobians: &'a mut Vec<Interval>,
    /// The mean-value forms' own buffers.
    pub(super) work: &'a mut TaylorWork,
}

/// What a partial derivative of a Jacobian entry is taken with respect to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Wrt {
    /// Pose coordinate `x_l`.
    Pose(usize),
    /// Joint `q_k`.
    Joint(usize),
}

/// A partial derivative that is not the constant 0: of Jacobian entry `entry` (`J_x` then
/// `J_q`, row-major), with respect to `wrt`, output `output` of [`Taylor::full`].
#[derive(Clone, Copy, Debug)]
struct Term {
    entry: usize,
    wrt: Wrt,
    output: usize,
}

/// The compiled programs of the mean-value enclosures of one model.
#[derive(Clone, Debug)]
pub(super) struct Taylor {
    /// Whether the enclosures apply: every off-diagonal entry of `J_q` is the constant 0
    /// (each constraint reads its own chain's joint only), so `dq_k/dx_l = J_x[k][l] /
    /// J_q[k][k]`. Otherwise only the natural enclosures are used.
    enabled: bool,
    /// Whether each entry of `J_x` then `J_q` is a constant of the graph (its enclosure is
    /// exact; it has no partial derivatives).
    constant: Vec<bool>,
    /// `J_x`, `J_q` (row-major) then the constraints `f`.
    base: IntervalProgram,
    /// The constraints `f`, for [`Certifier::shave`].
    pub(super) residual: IntervalProgram,
    /// Per chain the discriminant `D_k` of its closed form, then its two terms (`a^2 + b^2`
    /// and `c^2`, or `k1^2` and `4 k2 k0`; `D_k = 1`, `0`, `0` for a linear chain), for
    /// [`Certifier::discriminants`].
    pub(super) discriminant: IntervalProgram,
    /// `dD_k/dx_l`, row-major `n x n`.
    pub(super) discriminant_gradient: IntervalProgram,
    /// `J_x`, `J_q`, then the partial derivatives of `terms`, in order, then `f`.
    full: IntervalProgram,
    /// The first output of `f` in [`Taylor::full`].
    full_constraints: usize,
    /// The partial derivatives, grouped by entry in increasing order.
    terms: Vec<Term>,
}

impl Taylor {
    /// The programs of `kin` (its graph is copied, not changed).
    pub(super) fn new(kin: &Kinematics) -> Taylor {
        let n = kin.n;
        let mut g: Graph = kin.graph.clone();
        let jacobians = kin.constraint_jacobian_outputs();
        let zero = |g: &Graph, id: NodeId| id.index() < g.len() && g.as_const(id) == Some(0.0);
        let enabled = (0..n * n)
            .filter(|e| e / n != e % n)
            .all(|e| kin.jq.get(e).is_some_and(|&id| zero(&g, id)));
        let constant: Vec<bool> = (jacobians.iter())
            .map(|&id| id.index() >= g.len() || g.as_const(id).is_some())
            .collect();
        let mut outputs = jacobians.clone();
        let mut terms = Vec::new();
        if enabled {
            let wrts = (0..n).map(Wrt::Pose).chain((0..n).map(Wrt::Joint));
            let wrts: Vec<Wrt> = wrts.collect();
            for (entry, &id) in jacobians.iter().enumerate() {
                if constant.get(entry) != Some(&false) {
                    continue;
                }
                for &wrt in &wrts {
                    let var = match wrt {
                        Wrt::Pose(l) => Var::Pose(l as u16),
                        Wrt::Joint(k) => Var::Joint(k as u16),
                    };
                    let d = diff::derivative(&mut g, id, var);
                    if !zero(&g, d) {
                        terms.push(Term {
                            entry,
                            wrt,
                            output: outputs.len(),
                        });
                        outputs.push(d);
                    }
                }
            }
        }
        let base_outputs = [jacobians.as_slice(), &kin.constraints].concat();
        let full_constraints = outputs.len();
        outputs.extend(&kin.constraints);
        let (discriminant, gradient) = discriminants(&mut g, kin);
        Taylor {
            enabled,
            constant,
            base: IntervalProgram::new(&g, &base_outputs),
            residual: IntervalProgram::new(&g, &kin.constraints),
            discriminant: IntervalProgram::new(&g, &discriminant),
            discriminant_gradient: IntervalProgram::new(&g, &gradient),
            full: IntervalProgram::new(&g, &outputs),
            full_constraints,
            terms,
        }
    }

    /// The program of `J_x`, `J_q` then `f`.
    pub(super) fn base(&self) -> &IntervalProgram {
        &self.base
    }

    /// Whether `J_q` is diagonal (every off-diagonal entry the constant 0).
    pub(super) fn diagonal(&self) -> bool {
        self.enabled
    }

    /// The number of partial derivatives that are not the constant 0 (for the tests).
    #[cfg(test)]
    pub(super) fn terms(&self) -> usize {
        self.terms.len()
    }
}

/// The outputs of [`Taylor::discriminant`] and [`Taylor::discriminant_gradient`], built in
/// `g`.
fn discriminants(g: &mut Graph, kin: &Kinematics) -> (Vec<NodeId>, Vec<NodeId>) {
    let (mut d, mut plus, mut minus) = (Vec::new(), Vec::new(), Vec::new());
    for solution in &kin.ikm {
        let (p, m) = match *solution {
            ChainSolution::Revolute { a, b, c, .. } => {
                let (a2, b2) = (g.mul(a, a), g.mul(b, b));
                (g.add(a2, b2), g.mul(c, c))
            }
            ChainSolution::Quadratic { k2, k1, k0, .. } => {
                let four = g.constant(4.0);
                let k2k0 = g.mul(k2, k0);
                (g.mul(k1, k1), g.mul(four, k2k0))
            }
            // `Certifier::new` refuses numeric chains; a linear one is always solvable.
            ChainSolution::Linear { .. } | ChainSolution::Numeric { .. } => (g.one(), g.zero()),
        };
        d.push(g.sub(p, m));
        plus.push(p);
        minus.push(m);
    }
    let mut gradients = Vec::new();
    for k in 0..d.len() {
        for l in 0..kin.n {
            let dk = d.get(k).copied().unwrap_or_else(|| g.zero());
            gradients.push(diff::derivative(g, dk, Var::Pose(l as u16)));
        }
    }
    ([d, plus, minus].concat(), gradients)
}

/// The buffers of the mean-value enclosures, reused from box to box.
#[derive(Clone, Debug, Default)]
pub(super) struct TaylorWork {
    /// The box centre `m` (point intervals), and `X - m`.
    pub(super) centre: Vec<Interval>,
    pub(super) delta: Vec<Interval>,
    /// Enclosures of the joints at the centre, `q(m)`.
    pub(super) centre_joints: Vec<Interval>,
    /// The outputs of [`Taylor::full`] over the box (of [`Taylor::base`] where the forms do
    /// not apply).
    pub(super) values: Vec<Interval>,
    /// `J` at the centre, then `dq/dx` there (row-major `n x n`).
    pub(super) centre_values: Vec<Interval>,
    pub(super) centre_slopes: Vec<Interval>,
    /// `dq_k/dx_l` over the box, row-major `n x n`, and its mean-value enclosure.
    pub(super) slopes: Vec<Interval>,
    pub(super) slope_forms: Vec<Interval>,
    /// Whether each constraint `f_k` is defined over the box and the joints (or at the centre).
    pub(super) smooth: Vec<bool>,
    /// The Hessian of one joint over the box, row-major `n x n`.
    pub(super) hessian: Vec<Interval>,
    /// Per chain, the mean-value enclosure of the discriminant and its margin.
    pub(super) tight: Vec<(Interval, f64)>,
    /// The outputs of [`Taylor::discriminant`] over the box and at its centre, and of
    /// [`Taylor::discriminant_gradient`] over the box.
    pub(super) roots: Vec<Interval>,
    pub(super) centre_roots: Vec<Interval>,
    pub(super) root_slopes: Vec<Interval>,
    /// The trial joints of [`Certifier::shave`], and `f` there over the box.
    pub(super) trial: Vec<Interval>,
    pub(super) trial_values: Vec<Interval>,
    /// The joints of one chain (the others undefined), for [`Certifier::resolve`].
    pub(super) single: Vec<Interval>,
    /// Per chain, the last trial and its deficit (for a secant step).
    pub(super) trial_last: Vec<(f64, f64)>,
    /// `dA/dx_l` of every entry `A` of `J_x` then `J_q` over the box, entry-major (`n` per
    /// entry).
    pub(super) gradients: Vec<Interval>,
    /// Per pose coordinate `l`, the sum over the entries of `mag(dA/dx_l (X_l - m_l))`, each
    /// entry scaled as in `J S^-1`: how much of the entries' widths coordinate `l` makes.
    pub(super) smear: Vec<f64>,
}

impl Certifier {
    /// `J` and `dq/dx` at the box centre (`w.centre`, `w.centre_joints`) into
    /// `w.centre_values`, `w.smooth` and `w.centre_slopes`: where the joints' shaving starts.
    pub(super) fn slopes_at_centre(&self, nodes: &mut Vec<Interval>, w: &mut TaylorWork) {
        let n = self.n;
        self.run(
            self.taylor.base(),
            &w.centre,
            &w.centre_joints,
            nodes,
            &mut w.centre_values,
        );
        smoothness(n, &w.centre_values, &mut w.smooth);
        slopes(n, &w.centre_values, &w.smooth, &mut w.centre_slopes);
    }

    /// Runs `program` at the pose box (or point) `pose` and the joints `joints`, into `out`.
    pub(super) fn run(
        &self,
        program: &IntervalProgram,
        pose: &[Interval],
        joints: &[Interval],
        nodes: &mut Vec<Interval>,
        out: &mut Vec<Interval>,
    ) {
        out.clear();
        out.resize(program.outputs_len(), Interval::UNDEFINED);
        let inputs = Inputs {
            params: &self.params,
            pose,
            joints,
        };
        program.run_inputs(&inputs, nodes, out);
    }

    /// Fills `scratch.jacobians` with enclosures of `J_x` then `J_q` over the box
    /// `scratch.pose` (along the IKM's joints), tightening `scratch.joints` on the way: the
    /// natural enclosures, intersected with the mean-value ones where they apply.
    ///
    /// Every joint of `scratch.joints` that is defined encloses a closed form that is defined,
    /// hence continuous, over the box (the chain's interval solve, or [`Certifier::resolve`]);
    /// an undefined one is left so, and the entries that depend on it are undefined.
    pub(super) fn enclose(&self, bufs: EncloseBuffers<'_>) {
        let (n, t) = (self.n, &self.taylor);
        let EncloseBuffers {
            nodes,
            pose,
            joints,
            jacobians,
            work: w,
        } = bufs;
        let size = 2 * n * n;
        if !t.enabled {
            self.run(&t.base, pose, joints, nodes, &mut w.values);
            jacobians.clear();
            jacobians.extend(w.values.iter().take(size).copied());
            return;
        }
        // J and dq/dx at the centre, then the joints shaved from there.
        self.centre(pose, joints, nodes, w);
        self.slopes_at_centre(nodes, w);
        self.shave(pose, joints, nodes, w);
        // The natural enclosures and the partial derivatives over the shaved joints: the
        // joints' first-order forms, the entries' gradients, the joints' second-order forms
        // and the slopes' mean-value forms, then the gradients again with those slopes.
        self.run(&t.full, pose, joints, nodes, &mut w.values);
        smoothness_at(n, &w.values, t.full_constraints, &mut w.smooth);
        jacobians.clear();
        jacobians.extend(w.values.iter().take(size).copied());
        slopes(n, &w.values, &w.smooth, &mut w.slopes);
        tighten(joints, &w.centre_joints, &w.slopes, &w.delta, n);
        for (qm, &q) in w.centre_joints.iter_mut().zip(joints.iter()) {
            *qm = meet(*qm, q);
        }
        self.gradients(w);
        w.slope_forms.clear();
        w.slope_forms.resize(n * n, Interval::UNDEFINED);
        self.second_order(joints, w);
        for (s, &form) in w.slopes.iter_mut().zip(&w.slope_forms) {
            *s = meet(*s, form);
        }
        self.gradients(w);
        self.mean_value(jacobians, w);
    }

    /// The centre `m` of the box, `X - m`, and enclosures of the joints at `m`: the chain's
    /// interval solve at the point (the IKM at `m`, a pose of the box), within the box's joint
    /// enclosure; that enclosure where the point solve is undecided.
    fn centre(
        &self,
        pose: &[Interval],
        joints: &[Interval],
        nodes: &mut Vec<Interval>,
        w: &mut TaylorWork,
    ) {
        centre_point(pose, w);
        w.centre_joints.clear();
        for (solver, &q) in self.solvers.iter().zip(joints) {
            let at_centre = match solver.solve(&self.params, &w.centre, nodes) {
                // Not proven continuous over the box: no form.
                _ if q.is_undefined() => Interval::UNDEFINED,
                // Both hold the exact `q(m)`: their common part is not empty (an empty one,
                // which would be a defect, is undefined and disables the chain's forms).
                ChainVerdict::Joint(qm) => qm.intersect(q),
                _ => q,
            };
            w.centre_joints.push(at_centre);
        }
    }

    /// `w.gradients`: `dA/dx_l = dA/dx_l (partial) + sum_k dA/dq_k dq_k/dx_l` of every entry
    /// over the box, from the partial derivatives in `w.values` (the outputs of
    /// [`Taylor::full`]) and `w.slopes`: 0 for a constant entry, undefined for an entry whose
    /// natural enclosure is (not proven continuous over the box).
    fn gradients(&self, w: &mut TaylorWork) {
        let (n, t) = (self.n, &self.taylor);
        w.gradients.clear();
        let mut terms = t.terms.iter().peekable();
        for entry in 0..2 * n * n {
            let start = w.gradients.len();
            let defined = w.values.get(entry).is_some_and(|v| !v.is_undefined());
            let fill = match t.constant.get(entry) {
                Some(true) => pt(0.0),
                _ if defined => pt(0.0),
                _ => Interval::UNDEFINED,
            };
            w.gradients.resize(start + n, fill);
            let gradient = w.gradients.get_mut(start..).unwrap_or_default();
            while let Some(term) = terms.next_if(|term| term.entry == entry) {
                let d = w.values.get(term.output).copied();
                let d = d.unwrap_or(Interval::UNDEFINED);
                match term.wrt {
                    Wrt::Pose(l) => {
                        if let Some(g) = gradient.get_mut(l) {
                            *g = *g + d;
                        }
                    }
                    Wrt::Joint(k) => {
                        for (l, g) in gradient.iter_mut().enumerate() {
                            let s = w.slopes.get(k * n + l).copied();
                            *g = *g + d * s.unwrap_or(Interval::UNDEFINED);
                        }
                    }
                }
            }
        }
    }

    /// The second-order forms, from the Hessian of each joint over the box,
    /// `H_k[j][l] = d(dq_k/dx_l)/dx_j = (dJ_x[k][l]/dx_j - dq_k/dx_l dJ_q[k][k]/dx_j) /
    /// J_q[k][k]` (from `w.gradients`, `w.slopes` and the natural `J_q` in `w.values`):
    /// `q_k(X) ⊆ q_k(m) + sum_l dq_k/dx_l(m) (X_l - m_l) + 1/2 sum_jl H_k[j][l] (X_j - m_j)
    /// (X_l - m_l)` tightens `joints`; `dq_k/dx_l(X) ⊆ dq_k/dx_l(m) + sum_j H_k[j][l] (X_j -
    /// m_j)` goes to `w.slope_forms`.
    fn second_order(&self, joints: &mut [Interval], w: &mut TaylorWork) {
        let n = self.n;
        let get = |v: &[Interval], i: usize| v.get(i).copied().unwrap_or(Interval::UNDEFINED);
        for (k, q) in joints.iter_mut().enumerate() {
            let diagonal = n * n + k * n + k;
            let jq = get(&w.values, diagonal);
            // (dJ_x[k][l]/dx_j - dq_k/dx_l dJ_q[k][k]/dx_j) / J_q[k][k], row-major in (j, l).
            w.hessian.clear();
            for j in 0..n {
                let djq = get(&w.gradients, diagonal * n + j);
                for l in 0..n {
                    let djx = get(&w.gradients, (k * n + l) * n + j);
                    w.hessian.push((djx - get(&w.slopes, k * n + l) * djq) / jq);
                }
            }
            // Symmetric: each enclosure of H_k[j][l] also holds H_k[l][j].
            for j in 0..n {
                for l in j + 1..n {
                    let both = meet(get(&w.hessian, j * n + l), get(&w.hessian, l * n + j));
                    for at in [j * n + l, l * n + j] {
                        if let Some(h) = w.hessian.get_mut(at) {
                            *h = both;
                        }
                    }
                }
            }
            let mut form = get(&w.centre_joints, k);
            for (j, &dj) in w.delta.iter().enumerate() {
                form = form + get(&w.centre_slopes, k * n + j) * dj;
                form = form + pt(0.5) * get(&w.hessian, j * n + j) * dj.sqr();
                for (l, &dl) in w.delta.iter().enumerate().skip(j + 1) {
                    form = form + get(&w.hessian, j * n + l) * (dj * dl);
                }
            }
            *q = meet(*q, form);
            for l in 0..n {
                let mut slope = get(&w.centre_slopes, k * n + l);
                for (j, &dj) in w.delta.iter().enumerate() {
                    slope = slope + get(&w.hessian, j * n + l) * dj;
                }
                if let Some(s) = w.slope_forms.get_mut(k * n + l) {
                    *s = meet(*s, slope);
                }
            }
        }
    }

    /// Intersects each non-constant entry of `jacobians` (the natural enclosures over the
    /// shaved joints, the first outputs of `w.values`) with its mean-value enclosure `A(m) + sum_l dA/dx_l (X_l - m_l)`
    /// (`w.gradients`); fills `w.smear`.
    fn mean_value(&self, jacobians: &mut [Interval], w: &mut TaylorWork) {
        let n = self.n;
        w.smear.clear();
        w.smear.resize(n, 0.0);
        let gradients = w.gradients.chunks(n.max(1));
        for (entry, gradient) in gradients.enumerate() {
            let Some(a) = jacobians.get_mut(entry) else {
                break;
            };
            if self.taylor.constant.get(entry) != Some(&false) || a.is_undefined() {
                // Constant: exact. Undefined: not proven continuous over the box.
                continue;
            }
            let column = entry % n;
            let scale = if entry < n * n {
                self.pose_scale.get(column)
            } else {
                self.joint_scale.get(column)
            };
            let scale = scale.copied().unwrap_or(1.0);
            let centre = w.centre_values.get(entry).copied();
            let mut form = centre.unwrap_or(Interval::UNDEFINED);
            for ((g, &dx), smear) in gradient.iter().zip(&w.delta).zip(w.smear.iter_mut()) {
                let term = *g * dx;
                form = form + term;
                *smear += term.mag() / scale;
            }
            *a = meet(*a, form);
        }
    }
}

/// Whether each constraint `f_k` is defined in `values` (the outputs of [`Taylor::base`]),
/// into `smooth`.
pub(super) fn smoothness(n: usize, values: &[Interval], smooth: &mut Vec<bool>) {
    smoothness_at(n, values, 2 * n * n, smooth);
}

/// Whether each constraint `f_k` is defined in `values`, where `f` starts at `start`.
fn smoothness_at(n: usize, values: &[Interval], start: usize, smooth: &mut Vec<bool>) {
    smooth.clear();
    let f = |k: usize| values.get(start + k).is_some_and(|f| !f.is_undefined());
    smooth.extend((0..n).map(f));
}

/// `w.centre`: the box centre `m` (point intervals), and `w.delta`: `X - m`.
pub(super) fn centre_point(pose: &[Interval], w: &mut TaylorWork) {
    w.centre.clear();
    w.centre.extend(pose.iter().map(|x| pt(x.mid())));
    w.delta.clear();
    w.delta
        .extend(pose.iter().zip(&w.centre).map(|(&x, &m)| x - m));
}

/// `dq_k/dx_l = J_x[k][l] / J_q[k][k]` over the box (row-major `n x n`), from `values` (`J_x`
/// then `J_q`); undefined in row `k` unless `f_k` is defined over the box (`smooth`) and
/// `J_q[k][k]` excludes 0.
pub(super) fn slopes(n: usize, values: &[Interval], smooth: &[bool], out: &mut Vec<Interval>) {
    out.clear();
    for k in 0..n {
        let diagonal = values.get(n * n + k * n + k).copied();
        let diagonal = diagonal.filter(|_| smooth.get(k) == Some(&true));
        let diagonal = diagonal.unwrap_or(Interval::UNDEFINED);
        for l in 0..n {
            let jx = values
                .get(k * n + l)
                .copied()
                .unwrap_or(Interval::UNDEFINED);
            out.push(jx / diagonal);
        }
    }
}

/// `Q_k := Q_k ∩ (q_k(m) + sum_l slope_kl (X_l - m_l))`, where the form is defined.
fn tighten(
    joints: &mut [Interval],
    centre: &[Interval],
    slopes: &[Interval],
    delta: &[Interval],
    n: usize,
) {
    for (k, q) in joints.iter_mut().enumerate() {
        let Some(&qm) = centre.get(k) else {
            continue;
        };
        let mut form = qm;
        for (l, &dx) in delta.iter().enumerate() {
            let s = slopes
                .get(k * n + l)
                .copied()
                .unwrap_or(Interval::UNDEFINED);
            form = form + s * dx;
        }
        *q = meet(*q, form);
    }
}

/// The common part of two enclosures of the same values: the defined one if the other is
/// undefined (it proves nothing), undefined if they do not meet (impossible for two true
/// enclosures: a defect proves nothing either).
pub(super) fn meet(a: Interval, b: Interval) -> Interval {
    if a.is_undefined() {
        b
    } else if b.is_undefined() {
        a
    } else {
        a.intersect(b)
    }
}
