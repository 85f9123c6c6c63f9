//! The generic run-time baseline that `benches/kinematics.rs` times the generated code against.
//!
//! It knows nothing of any robot beyond what a generic model-based kinematics library would:
//! the model's closure constraints `f(x, q)` and sensor models `h(x, q)`, evaluated at run time
//! from the expression graph that `pkm_codegen::pipeline::kinematics` builds from the model file, and
//! general numerical methods on dynamically sized matrices:
//!
//! - IKM: Newton's method on each chain's scalar constraint `f_i(x, q_i) = 0`, derivative by
//!   central differences, warm-started from the previous solution (as a controller would);
//! - Jacobians: central finite differences of the interpreted constraints, `J = J_x^-1 J_q` by
//!   LU (`DMatrix`);
//! - readings: `ratio * h` interpreted;
//! - TEJ: finite-difference `dh/dx`, `dh/dq`, `H = dh/dx J + dh/dq`, and the weighted
//!   pseudo-inverse `M+ = (W^1/2 M)^+ W^1/2` of `M = [I; H]` by SVD.
//!
//! Two interpreters of the graph are offered ([`Interp`]): [`pkm_codegen::graph::eval::eval`] as it
//! is (it walks the whole graph for every call), and a tape scheduled once per output set (the
//! reachable nodes only, in order), which is what a careful generic library would do.

use nalgebra::{DMatrix, DVector};
use pkm_codegen::graph::expr::{Graph, Node, NodeId, Var};
use pkm_codegen::passes::differentiate::Kinematics;
use pkm_dsl::ir::Model;
use pkm_dsl::op::Op;
/// The velocity Jacobians `(jx, jq, j)` the baseline returns: the type of `pkmc eval`.
pub use pkmc::eval::Jacobians;

/// How the baseline evaluates expressions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interp {
    /// [`pkm_codegen::graph::eval::eval`] on the shared graph, every call.
    Graph,
    /// A tape of the reachable nodes, scheduled once.
    Tape,
}

/// One instruction of a [`Tape`]; operands index earlier slots (the second one is ignored by
/// unary operations).
#[derive(Clone, Copy, Debug)]
enum Step {
    Const(f64),
    Var(Var),
    Apply(Op, usize, usize),
}

/// The nodes reachable from some outputs, renumbered densely in evaluation order.
#[derive(Clone, Debug)]
pub struct Tape {
    ops: Vec<Step>,
    outputs: Vec<usize>,
    /// The same outputs in the shared graph (for [`Interp::Graph`]).
    roots: Vec<NodeId>,
}

impl Tape {
    /// Schedule `outputs` of `g`.
    pub fn new(g: &Graph, outputs: &[NodeId]) -> Self {
        let upto = outputs.iter().map(|o| o.index() + 1).max().unwrap_or(0);
        let mut seen = vec![false; upto];
        for o in outputs {
            seen[o.index()] = true;
        }
        for i in (0..upto).rev() {
            if seen[i] {
                for c in g.node(NodeId(i as u32)).children().into_iter().flatten() {
                    seen[c.index()] = true;
                }
            }
        }
        let mut slot = vec![usize::MAX; upto];
        let mut ops = Vec::new();
        for i in (0..upto).filter(|&i| seen[i]) {
            let s = |id: NodeId| slot[id.index()];
            let node = g.node(NodeId(i as u32));
            let op = match (node, node.op()) {
                (Node::Const(bits), _) => Step::Const(f64::from_bits(bits)),
                (Node::Var(v), _) => Step::Var(v),
                (_, Some((op, [a, b]))) => Step::Apply(op, s(a), s(b)),
                (_, None) => Step::Const(f64::NAN),
            };
            slot[i] = ops.len();
            ops.push(op);
        }
        Self {
            ops,
            outputs: outputs.iter().map(|o| slot[o.index()]).collect(),
            roots: outputs.to_vec(),
        }
    }

    /// Evaluate with `env` giving each variable.
    pub fn run(&self, env: &dyn Fn(Var) -> f64) -> Vec<f64> {
        let mut v: Vec<f64> = Vec::with_capacity(self.ops.len());
        for op in &self.ops {
            let x = match *op {
                Step::Const(c) => c,
                Step::Var(x) => env(x),
                Step::Apply(op, a, b) => op.eval(v[a], v[b]),
            };
            v.push(x);
        }
        self.outputs.iter().map(|&o| v[o]).collect()
    }

    /// Number of instructions.
    pub fn len(&self) -> usize {
        self.ops.len()
    }

    /// Whether the tape is empty.
    pub fn is_empty(&self) -> bool {
        self.ops.is_empty()
    }
}

/// The generic baseline for one model.
#[derive(Debug)]
pub struct Baseline {
    kin: Kinematics,
    interp: Interp,
    /// All constraints.
    constraints: Tape,
    /// Chain i's constraint alone (Newton).
    chain: Vec<Tape>,
    /// The measured quantities h.
    sensors: Tape,
    ratios: Vec<f64>,
    weights: Vec<f64>,
    nominal: Vec<f64>,
}

/// Relative step of the central differences.
const FD_STEP: f64 = 1e-6;

impl Baseline {
    /// From model text.
    ///
    /// # Panics
    /// If the model does not compile (the benches only use the repository's models).
    pub fn new(source: &str, interp: Interp) -> Self {
        let model: Model = pkm_dsl::compile(source).expect("model compiles");
        let kin = pkm_codegen::pipeline::kinematics(&model).expect("kinematics derive");
        let g = &kin.graph;
        let nominal = model.nominal_slots();
        Self {
            constraints: Tape::new(g, &kin.constraints),
            chain: kin
                .constraints
                .iter()
                .map(|&f| Tape::new(g, &[f]))
                .collect(),
            sensors: Tape::new(g, &kin.sensors),
            ratios: model.sensors.iter().map(|s| s.ratio).collect(),
            weights: model.sensors.iter().map(|s| s.weight).collect(),
            nominal,
            interp,
            kin,
        }
    }

    /// Degrees of freedom.
    pub fn n(&self) -> usize {
        self.kin.n
    }

    /// Redundant sensors.
    pub fn r(&self) -> usize {
        self.kin.r
    }

    /// Sensor ratios (reading per measured unit).
    pub fn ratios(&self) -> &[f64] {
        &self.ratios
    }

    /// Nominal parameter slots.
    pub fn nominal(&self) -> &[f64] {
        &self.nominal
    }

    /// Instructions in the constraints' tape (for reports).
    pub fn constraint_tape_len(&self) -> usize {
        self.constraints.len()
    }

    fn run(&self, t: &Tape, p: &[f64], x: &[f64], q: &[f64]) -> Vec<f64> {
        let env = |v: Var| match v {
            Var::Pose(i) => x[i as usize],
            Var::Joint(i) => q[i as usize],
            Var::Param(i) => p[i as usize],
            // The kinematics' tapes have no rate leaves (only the dynamics use them); the
            // benchmarked robots have no implicit unknowns.
            Var::Rate(_) | Var::Implicit(_) => f64::NAN,
        };
        match self.interp {
            Interp::Graph => pkm_codegen::graph::eval::eval(&self.kin.graph, &t.roots, &env),
            Interp::Tape => t.run(&env),
        }
    }

    /// `f(x, q)` (N).
    pub fn constraints(&self, p: &[f64], x: &[f64], q: &[f64]) -> Vec<f64> {
        self.run(&self.constraints, p, x, q)
    }

    /// IKM by Newton on each chain's constraint from `q0`; `None` if a chain does not converge.
    pub fn ikm(&self, p: &[f64], x: &[f64], q0: &[f64]) -> Option<Vec<f64>> {
        let mut q = q0.to_vec();
        for i in 0..self.n() {
            let mut converged = false;
            for _ in 0..50 {
                let qi = q[i];
                let h = FD_STEP * qi.abs().max(1.0);
                let f = self.run(&self.chain[i], p, x, &q)[0];
                q[i] = qi + h;
                let fp = self.run(&self.chain[i], p, x, &q)[0];
                q[i] = qi - h;
                let fm = self.run(&self.chain[i], p, x, &q)[0];
                let d = (fp - fm) / (2.0 * h);
                let step = f / d;
                q[i] = qi - step;
                if !q[i].is_finite() {
                    return None;
                }
                if step.abs() <= 1e-13 * qi.abs().max(1.0) {
                    converged = true;
                    break;
                }
            }
            if !converged {
                return None;
            }
        }
        Some(q)
    }

    /// Central differences of the tape `t` (m outputs) in x and in q: (m x N, m x N).
    fn fd(&self, t: &Tape, p: &[f64], x: &[f64], q: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = self.n();
        let m = t.outputs.len();
        let mut dx = DMatrix::zeros(m, n);
        let mut dq = DMatrix::zeros(m, n);
        let (mut xs, mut qs) = (x.to_vec(), q.to_vec());
        for j in 0..n {
            let h = FD_STEP * x[j].abs().max(1.0);
            xs[j] = x[j] + h;
            let fp = self.run(t, p, &xs, q);
            xs[j] = x[j] - h;
            let fm = self.run(t, p, &xs, q);
            xs[j] = x[j];
            for i in 0..m {
                dx[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
            }
            let h = FD_STEP * q[j].abs().max(1.0);
            qs[j] = q[j] + h;
            let fp = self.run(t, p, x, &qs);
            qs[j] = q[j] - h;
            let fm = self.run(t, p, x, &qs);
            qs[j] = q[j];
            for i in 0..m {
                dq[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        (dx, dq)
    }

    /// `J_x`, `J_q` by central differences, `J = J_x^-1 J_q` by LU; `None` if singular.
    pub fn jacobians(&self, p: &[f64], x: &[f64], q: &[f64]) -> Option<Jacobians> {
        let (jx, dfdq) = self.fd(&self.constraints, p, x, q);
        let jq = -dfdq;
        let j = jx.clone().lu().solve(&jq)?;
        Some(Jacobians { jx, jq, j })
    }

    /// Readings `ratio * h` (R).
    pub fn rkm(&self, p: &[f64], x: &[f64], q: &[f64]) -> Vec<f64> {
        self.run(&self.sensors, p, x, q)
            .into_iter()
            .zip(&self.ratios)
            .map(|(h, r)| r * h)
            .collect()
    }

    /// The TEJ `M+` (N x (N + R)) by SVD of the weighted extended Jacobian.
    pub fn tej(&self, p: &[f64], x: &[f64], q: &[f64]) -> Option<DMatrix<f64>> {
        let (n, r) = (self.n(), self.r());
        let jac = self.jacobians(p, x, q)?;
        let (hx, hq) = self.fd(&self.sensors, p, x, q);
        let h = hx * &jac.j + hq;
        // W^1/2 M with M = [I; H].
        let sw: Vec<f64> = std::iter::repeat_n(1.0, n)
            .chain(self.weights.iter().map(|w| w.sqrt()))
            .collect();
        let mut m = DMatrix::zeros(n + r, n);
        m.view_mut((0, 0), (n, n)).fill_with_identity();
        m.view_mut((n, 0), (r, n)).copy_from(&h);
        for (i, s) in sw.iter().enumerate() {
            m.row_mut(i).scale_mut(*s);
        }
        let mut pinv = m.pseudo_inverse(1e-12).ok()?;
        for (j, s) in sw.iter().enumerate() {
            pinv.column_mut(j).scale_mut(*s);
        }
        Some(pinv)
    }

    /// FKM by Newton on the interpreted closure constraints from `start`:
    /// `x <- x - J_x^-1 f(x, q)` with `J_x` by central differences, until the step is below
    /// `1e-12 (1 + |x|)` and `|f| <= 1e-14` (the generated FKM's default stopping rule; no step
    /// limit and no working-mode check). Returns (pose, iterations).
    pub fn fkm(&self, p: &[f64], q: &[f64], start: &[f64]) -> Option<(Vec<f64>, usize)> {
        let mut x = DVector::from_column_slice(start);
        for k in 1..=50 {
            let f = DVector::from_vec(self.constraints(p, x.as_slice(), q));
            let (jx, _) = self.fd(&self.constraints, p, x.as_slice(), q);
            let dx = jx.lu().solve(&f)?;
            x -= &dx;
            let r = self.constraints(p, x.as_slice(), q);
            let small = dx.amax() <= 1e-12 * (1.0 + x.amax());
            if !x.iter().all(|v| v.is_finite()) {
                return None;
            }
            if small && r.iter().all(|v| v.abs() <= 1e-14) {
                return Some((x.as_slice().to_vec(), k));
            }
        }
        None
    }

    /// One redundant control step: IKM of the set-point `xd` (warm-started from `q0`), its
    /// readings, Jacobians and TEJ, then the modified joint error `M+ [q - q_meas;
    /// (r - r_meas) / ratio]`. Returns (q, error).
    pub fn step(
        &self,
        p: &[f64],
        xd: &[f64],
        q0: &[f64],
        q_meas: &[f64],
        r_meas: &[f64],
    ) -> Option<(Vec<f64>, DVector<f64>)> {
        let (n, r) = (self.n(), self.r());
        let q = self.ikm(p, xd, q0)?;
        let rd = self.rkm(p, xd, &q);
        let jac = self.jacobians(p, xd, &q)?;
        std::hint::black_box(&jac);
        let tej = self.tej(p, xd, &q)?;
        let e = DVector::from_fn(n + r, |i, _| {
            if i < n {
                q[i] - q_meas[i]
            } else {
                (rd[i - n] - r_meas[i - n]) / self.ratios[i - n]
            }
        });
        Some((q, tej * e))
    }
}

/// Poses per benchmark trajectory.
pub const TRAJECTORY_POSES: usize = 64;

/// The benchmark trajectory of one robot, shared by the bench and `examples/parts.rs`: a closed
/// Lissajous loop of [`TRAJECTORY_POSES`] poses around `centre`, the joints of each pose, and
/// measured joints and readings a small tracking error away (1e-4 per joint index, 2e-4 per
/// reading). Returns `(poses, joints, measured joints, measured readings)`.
///
/// # Panics
/// If a pose of the loop is unreachable (the centre and amplitude are chosen per robot).
#[allow(clippy::type_complexity)]
pub fn trajectory<Rb: pkm::ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    p: &Rb::Params,
    centre: [f64; N],
    amplitude: [f64; N],
) -> (
    Vec<nalgebra::SVector<f64, N>>,
    Vec<nalgebra::SVector<f64, N>>,
    Vec<nalgebra::SVector<f64, N>>,
    Vec<nalgebra::SVector<f64, R>>,
) {
    use nalgebra::SVector;
    let xs: Vec<SVector<f64, N>> = (0..TRAJECTORY_POSES)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / TRAJECTORY_POSES as f64;
            SVector::from_fn(|j, _| {
                centre[j] + amplitude[j] * (t * (1 + j % 3) as f64 + 1.1 * j as f64).sin()
            })
        })
        .collect();
    let qs: Vec<SVector<f64, N>> = xs
        .iter()
        .map(|x| Rb::ikm(p, x).expect("trajectory reachable"))
        .collect();
    let q_meas = qs
        .iter()
        .map(|q| q + SVector::from_fn(|j, _| 1e-4 * (j as f64 - 1.5)))
        .collect();
    let r_meas = xs
        .iter()
        .zip(&qs)
        .map(|(x, q)| Rb::rkm(p, x, q) + SVector::repeat(2e-4))
        .collect();
    (xs, qs, q_meas, r_meas)
}

/// One timed call of a generated function of the pose and the joints: `f(p, xs[k], qs[k])`
/// with its inputs and its result behind [`std::hint::black_box`], so that the compiler can
/// neither hoist the call out of the timing loop nor drop it.
pub fn opaque_call<P, V, T>(f: impl Fn(&P, &V, &V) -> T, p: &P, xs: &[V], qs: &[V], k: usize) {
    use std::hint::black_box;
    black_box(f(black_box(p), black_box(&xs[k]), black_box(&qs[k])));
}

/// One timed call of a generated function of the pose alone: `f(p, xs[k])`, inputs and
/// result behind [`std::hint::black_box`] (as [`opaque_call`]).
pub fn opaque_pose_call<P, V, T>(f: impl Fn(&P, &V) -> T, p: &P, xs: &[V], k: usize) {
    use std::hint::black_box;
    black_box(f(black_box(p), black_box(&xs[k])));
}

/// The ns per call of `f(i)` (`i` the call index) in `batches` timed batches, sorted
/// ascending. The batch size is calibrated first: doubled until one run lasts at least
/// `calibrate_secs` (or reaches 2^26 calls), then set so that a batch lasts about
/// `batch_secs`.
pub fn batch_times(
    mut f: impl FnMut(usize),
    calibrate_secs: f64,
    batch_secs: f64,
    batches: usize,
) -> Vec<f64> {
    let mut n = 1usize;
    let batch = loop {
        let t = std::time::Instant::now();
        for i in 0..n {
            f(i);
        }
        let e = t.elapsed().as_secs_f64();
        if e >= calibrate_secs || n >= 1 << 26 {
            break ((batch_secs / (e / n as f64)) as usize).max(1);
        }
        n *= 2;
    };
    let mut v: Vec<f64> = (0..batches)
        .map(|_| {
            let t = std::time::Instant::now();
            for i in 0..batch {
                f(i);
            }
            t.elapsed().as_nanos() as f64 / batch as f64
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

/// A timed variant of an interleaved comparison: its label and one call on pose `k`.
pub type Variant<'a> = (String, Box<dyn FnMut(usize) + 'a>);

/// `(median of the round medians, minimum batch)` ns per call of each variant, interleaved:
/// `rounds` rounds, each timing every variant once (10 batches of ~2 ms), call `i` of a batch
/// on pose `pose(i)`. `quick`: one call of each on `pose(0)` and zeros.
pub fn interleaved(
    quick: bool,
    rounds: usize,
    pose: impl Fn(usize) -> usize,
    variants: &mut [Variant<'_>],
) -> Vec<(f64, f64)> {
    if quick {
        variants.iter_mut().for_each(|(_, f)| f(pose(0)));
        return vec![(0.0, 0.0); variants.len()];
    }
    let mut medians = vec![Vec::new(); variants.len()];
    let mut minima = vec![f64::INFINITY; variants.len()];
    for _ in 0..rounds {
        for (k, (_, f)) in variants.iter_mut().enumerate() {
            let v = batch_times(|i| f(pose(i)), 5e-4, 2e-3, 10);
            medians[k].push(v[5]);
            minima[k] = minima[k].min(v[0]);
        }
    }
    medians
        .into_iter()
        .zip(minima)
        .map(|(mut m, min)| {
            m.sort_by(f64::total_cmp);
            (m[rounds / 2], min)
        })
        .collect()
}

/// `max |a - b| / max(1, |b|)`.
pub fn relative_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / y.abs().max(1.0))
        .fold(0.0, f64::max)
}
