//! The figures of one pose: its class, the conditioning of `J_x` and `J_q`, the dexterity and
//! amplification of `J`, and the tool error per encoder count (docs/analysis.md, section 2).
//!
//! With `L` the characteristic length, `S_x = diag(L for an angle coordinate, else 1)`,
//! `S_q = diag(L for a revolute joint, else 1)` and `D_r = diag(1 / |row i of J_x S_x^-1|)`:
//! - parallel conditioning `c_par = 1 / cond_2(D_r J_x S_x^-1)` (unit rows: the constraint
//!   normals in pose space; 0 at a parallel singularity);
//! - serial conditioning `c_ser = sigma_min(D_r J_q S_q^-1)` (how fast the least favoured
//!   constraint moves per unit joint rate, in units of `L`; 0 at a serial singularity);
//! - dexterity `1 / cond_2(S_x J S_q^-1)` with `J = J_x^-1 J_q`, and the velocity
//!   amplification, the singular values of `S_x J` (pose rate per joint rate: m/s per rad/s
//!   for revolute joints, per m/s for prismatic ones; a rotation counted as `L` times its
//!   angle); the force amplification (tool force per joint effort) is their inverses.

use super::dense;
use super::model::{MapRobot, PoseJacobians, Refusal};

/// What a pose is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PoseClass {
    /// Reachable, in every joint range, and both conditionings at least the threshold.
    Regular,
    /// Reachable, with `c_par` below the threshold.
    NearParallelSingularity,
    /// Reachable, with `c_ser` below the threshold (and `c_par` above it).
    NearSerialSingularity,
    /// A chain (1-based) has no root there.
    Unreachable(usize),
    /// A joint (1-based) is outside its declared range.
    JointOutOfRange(usize),
    /// Non-finite kinematics (or `J_x` not invertible at all).
    Degenerate,
}

impl PoseClass {
    /// Every joint exists and lies in its range.
    pub fn is_reachable(self) -> bool {
        matches!(
            self,
            PoseClass::Regular
                | PoseClass::NearParallelSingularity
                | PoseClass::NearSerialSingularity
        )
    }

    /// Whether the class counts in the regular volume.
    pub fn is_regular(self) -> bool {
        self == PoseClass::Regular
    }

    /// The CSV and report name.
    pub fn name(self) -> &'static str {
        match self {
            PoseClass::Regular => "regular",
            PoseClass::NearParallelSingularity => "near_parallel_singularity",
            PoseClass::NearSerialSingularity => "near_serial_singularity",
            PoseClass::Unreachable(_) => "unreachable",
            PoseClass::JointOutOfRange(_) => "joint_out_of_range",
            PoseClass::Degenerate => "degenerate",
        }
    }
}

/// The tool pose error for encoder errors of one count (first order: `dx = A e`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Accuracy {
    /// Largest position error (m) when each encoder is off by at most one count.
    pub position_worst: f64,
    /// Rms position error (m) when each encoder's error is independent with one count rms.
    pub position_rms: f64,
    /// Largest rotation error (rad), as `position_worst` (0 without angle coordinates).
    pub rotation_worst: f64,
    /// Rms rotation error (rad).
    pub rotation_rms: f64,
}

/// The figures of one pose; NaN where the class leaves a figure undefined.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseFigures {
    /// The class.
    pub class: PoseClass,
    /// `c_par` (module docs).
    pub parallel_conditioning: f64,
    /// `c_ser` (module docs).
    pub serial_conditioning: f64,
    /// `1 / cond_2(S_x J S_q^-1)`.
    pub dexterity: f64,
    /// Smallest and largest singular values of `S_x J` (m/s per rad/s or per m/s).
    pub velocity_amplification: (f64, f64),
    /// Accuracy from the motor encoders alone (`A = J`); `None` without declared resolutions.
    pub accuracy: Option<Accuracy>,
    /// Accuracy of the redundant-sensor law (`A = J M+`, the TEJ over motors and sensors).
    pub accuracy_with_sensors: Option<Accuracy>,
}

impl PoseFigures {
    /// A pose without figures.
    pub fn refused(class: PoseClass) -> Self {
        Self {
            class,
            parallel_conditioning: f64::NAN,
            serial_conditioning: f64::NAN,
            dexterity: f64::NAN,
            velocity_amplification: (f64::NAN, f64::NAN),
            accuracy: None,
            accuracy_with_sensors: None,
        }
    }

    /// The figures of a refused pose, by the refusal.
    pub fn from_refusal(r: Refusal) -> Self {
        Self::refused(match r {
            Refusal::Unreachable { chain } => PoseClass::Unreachable(chain),
            Refusal::JointOutOfRange { joint, .. } => PoseClass::JointOutOfRange(joint),
            Refusal::NonFinite => PoseClass::Degenerate,
        })
    }
}

/// The scales and the threshold of the figures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FigureConfig {
    /// `L` (m): a rotation of 1 rad weighs as a translation of `L`.
    pub characteristic_length: f64,
    /// A conditioning below it is near a singularity.
    pub singular_below: f64,
}

impl Default for FigureConfig {
    fn default() -> Self {
        Self {
            characteristic_length: 0.1,
            singular_below: 0.01,
        }
    }
}

/// The buffers of [`figures`], sized on first use and reused for every later pose (one per
/// thread in a map), so a pose's figures allocate nothing.
#[derive(Clone, Debug, Default)]
pub struct FigureWork {
    /// `n x n`: the matrix whose singular values are wanted (destroyed by them).
    a: Vec<f64>,
    /// `n x n`: `J = J_x^-1 J_q`.
    j: Vec<f64>,
    /// `n x n`: LU factors.
    lu: Vec<f64>,
    /// `n x (n + r)`: the map from encoder counts to pose error.
    counts: Vec<f64>,
    /// `n x r`: `H^T W`.
    htw: Vec<f64>,
    /// `n`: singular values.
    sigma: Vec<f64>,
    /// `n + r`: one count of each encoder.
    res: Vec<f64>,
    /// The rows of `counts` of one kind (position or rotation), compacted.
    rows: Vec<f64>,
    /// A vertex's error in the worst-case search.
    v: Vec<f64>,
}

impl FigureWork {
    /// Buffers for `n` degrees of freedom and `r` sensors (resizing only when they grow).
    fn prepare(&mut self, n: usize, r: usize) {
        let m = n + r;
        for (buffer, len) in [
            (&mut self.a, n * n),
            (&mut self.j, n * n),
            (&mut self.lu, n * n),
            (&mut self.counts, n * m),
            (&mut self.htw, n * r),
            (&mut self.sigma, n),
            (&mut self.res, m),
            (&mut self.rows, n * m),
            (&mut self.v, n),
        ] {
            buffer.resize(len, 0.0);
        }
    }

    /// The smallest and largest singular values of the `n x n` matrix `a` (0 for an empty one).
    fn singular_range(&mut self, n: usize) -> (f64, f64) {
        dense::singular_values(&mut self.a, n, n, &mut self.sigma);
        let max = self.sigma.iter().copied().fold(0.0, f64::max);
        let min = self.sigma.iter().copied().fold(f64::INFINITY, f64::min);
        // A NaN value does not survive `max`/`min`: report it.
        if self.sigma.iter().any(|s| s.is_nan()) {
            return (f64::NAN, f64::NAN);
        }
        (min, max)
    }
}

/// Whether `k`'s matrices have the shapes of `robot` (`N x N`, `R x N`).
fn shapes_agree(robot: &MapRobot, k: &PoseJacobians) -> bool {
    let (n, r) = (robot.n(), robot.sensors.len());
    k.q.len() == n
        && k.jx.shape() == (n, n)
        && k.jq.shape() == (n, n)
        && k.hx.shape() == (r, n)
        && k.hq.shape() == (r, n)
        && robot.pose_is_angle.len() == n
        && robot.joint_is_angle.len() == n
        && robot.joint_resolutions.len() == n
}

/// The figures at a reachable pose whose Jacobians are `k` (joint ranges already checked),
/// with `work`'s buffers. Jacobians of the wrong shape give [`PoseClass::Degenerate`].
pub fn figures(
    robot: &MapRobot,
    k: &PoseJacobians,
    config: &FigureConfig,
    work: &mut FigureWork,
) -> PoseFigures {
    if !shapes_agree(robot, k) {
        return PoseFigures::refused(PoseClass::Degenerate);
    }
    let (n, r) = (robot.n(), robot.sensors.len());
    work.prepare(n, r);
    let l = config.characteristic_length;
    let scale = |angle: bool| if angle { l } else { 1.0 };
    let sx = |i: usize| scale(robot.pose_is_angle[i]);
    let sq = |j: usize| scale(robot.joint_is_angle[j]);
    // The norm of each row of J_x S_x^-1 (D_r^-1).
    let mut degenerate = false;
    for i in 0..n {
        let norm = (0..n)
            .map(|j| (k.jx[(i, j)] / sx(j)).powi(2))
            .sum::<f64>()
            .sqrt();
        degenerate |= !(norm > 0.0 && norm.is_finite());
        work.v[i] = norm;
    }
    if degenerate {
        return PoseFigures::refused(PoseClass::Degenerate);
    }
    fill(&mut work.a, n, |i, j| k.jx[(i, j)] / sx(j) / work.v[i]);
    let (pmin, pmax) = work.singular_range(n);
    let c_par = if pmax > 0.0 { pmin / pmax } else { 0.0 };
    fill(&mut work.a, n, |i, j| k.jq[(i, j)] / sq(j) / work.v[i]);
    let c_ser = work.singular_range(n).0;
    let eps = config.singular_below;
    // NaN conditionings count as singular.
    let class = if c_par.is_nan() || c_par < eps {
        PoseClass::NearParallelSingularity
    } else if c_ser.is_nan() || c_ser < eps {
        PoseClass::NearSerialSingularity
    } else {
        PoseClass::Regular
    };
    let mut out = PoseFigures {
        class,
        parallel_conditioning: c_par,
        serial_conditioning: c_ser,
        ..PoseFigures::refused(class)
    };
    // J = J_x^-1 J_q; at an exact parallel singularity it does not exist (figures stay NaN).
    work.lu.copy_from_slice(k.jx.as_slice());
    work.j.copy_from_slice(k.jq.as_slice());
    if !dense::lu_solve(&mut work.lu, n, &mut work.j, n) || !work.j.iter().all(|v| v.is_finite()) {
        return out;
    }
    let j = &work.j;
    fill(&mut work.a, n, |r, c| j[c * n + r] * sx(r));
    let (vmin, vmax) = work.singular_range(n);
    out.velocity_amplification = (vmin, vmax);
    // With every joint of one kind S_q is a multiple of I and leaves the condition alone.
    let uniform_joints = (1..n).all(|c| sq(c) == sq(0));
    let (dmin, dmax) = if uniform_joints {
        (vmin, vmax)
    } else {
        let j = &work.j;
        fill(&mut work.a, n, |r, c| j[c * n + r] * sx(r) / sq(c));
        work.singular_range(n)
    };
    out.dexterity = if dmax > 0.0 { dmin / dmax } else { 0.0 };
    // The motors' counts fill `res[..n]` once for both accuracies (neither changes them).
    if motor_resolutions(robot, &mut work.res) {
        work.counts[..n * n].copy_from_slice(&work.j);
        out.accuracy = accuracy(robot, n, work);
        out.accuracy_with_sensors = sensor_accuracy(robot, k, work);
    }
    out
}

/// Writes `f(i, j)` into the column-major `n x n` matrix `a`.
fn fill(a: &mut [f64], n: usize, f: impl Fn(usize, usize) -> f64) {
    for j in 0..n {
        for i in 0..n {
            a[j * n + i] = f(i, j);
        }
    }
}

/// Every motor's resolution into `res` (its first `N`), when all are declared and positive.
fn motor_resolutions(robot: &MapRobot, res: &mut [f64]) -> bool {
    for (to, from) in res.iter_mut().zip(&robot.joint_resolutions) {
        match from {
            Some(v) if *v > 0.0 => *to = *v,
            _ => return false,
        }
    }
    true
}

/// The accuracy through the first `m` columns of `work.counts` (`N x m`, the pose error per
/// encoder error) for the counts `work.res[..m]`.
fn accuracy(robot: &MapRobot, m: usize, work: &mut FigureWork) -> Option<Accuracy> {
    let n = robot.n();
    if work.res[..m].iter().any(|r| r.is_nan() || *r <= 0.0) {
        return None;
    }
    // Column j scaled by one count: the pose error of encoder j off by one count.
    for j in 0..m {
        for i in 0..n {
            work.counts[j * n + i] *= work.res[j];
        }
    }
    let (position_worst, position_rms) = error_norms(robot, m, false, work);
    let (rotation_worst, rotation_rms) = error_norms(robot, m, true, work);
    Some(Accuracy {
        position_worst,
        position_rms,
        rotation_worst,
        rotation_rms,
    })
}

/// Worst-case and rms norm of the rows of kind `angle` of `C e` with `C = work.counts`
/// (columns scaled to one count), `|e_j| <= 1` (worst) or independent with unit rms.
fn error_norms(robot: &MapRobot, m: usize, angle: bool, work: &mut FigureWork) -> (f64, f64) {
    let n = robot.n();
    let kept = (0..n).filter(|&i| robot.pose_is_angle[i] == angle).count();
    if kept == 0 {
        return (0.0, 0.0);
    }
    // The kept rows, compacted (column-major, `kept x m`).
    let mut at = 0;
    for j in 0..m {
        for i in (0..n).filter(|&i| robot.pose_is_angle[i] == angle) {
            work.rows[at] = work.counts[j * n + i];
            at += 1;
        }
    }
    let rows = &work.rows[..kept * m];
    let rms = rows.iter().map(|v| v * v).sum::<f64>().sqrt();
    (worst_norm(rows, kept, m, &mut work.v[..kept]), rms)
}

/// Up to this many error terms the worst case visits every vertex of the box of errors (a
/// convex norm is largest at one); beyond, the bound by each row's worst case.
const EXACT_WORST_TERMS: usize = 12;

/// `max |C e|_2` over `|e_j| <= 1` for the `kept x m` column-major `c`; `v` is `kept` long.
fn worst_norm(c: &[f64], kept: usize, m: usize, v: &mut [f64]) -> f64 {
    if m > EXACT_WORST_TERMS {
        return (0..kept)
            .map(|i| (0..m).map(|j| c[j * kept + i].abs()).sum::<f64>().powi(2))
            .sum::<f64>()
            .sqrt();
    }
    // Start at e = (1, ..., 1); a Gray code flips one sign per vertex.
    for (i, vi) in v.iter_mut().enumerate() {
        *vi = (0..m).map(|j| c[j * kept + i]).sum();
    }
    let mut negative = 0u32;
    let mut best = v.iter().map(|e| e * e).sum::<f64>();
    for step in 1u32..(1u32 << m) {
        let j = step.trailing_zeros() as usize;
        let sign = if negative & (1 << j) == 0 { 1.0 } else { -1.0 };
        for (i, vi) in v.iter_mut().enumerate() {
            *vi -= 2.0 * sign * c[j * kept + i];
        }
        negative ^= 1 << j;
        best = best.max(v.iter().map(|e| e * e).sum::<f64>());
    }
    best.sqrt()
}

/// The accuracy of the redundant-sensor law (`work.res[..N]` holding the motors' counts):
/// `dx = -J M+ [n_q; n_r]` (at the steady state `M+ [e_q; e_r] = 0` with `M+ M = I`), `n_r`
/// one count of each reading over its ratio.
/// With `H = H_x J + H_q` and `W` the weights, `J M+ = J (I + H^T W H)^-1 [I, H^T W]`.
fn sensor_accuracy(robot: &MapRobot, k: &PoseJacobians, work: &mut FigureWork) -> Option<Accuracy> {
    let (n, r) = (robot.n(), robot.sensors.len());
    if r == 0 {
        return None;
    }
    for (b, s) in robot.sensors.iter().enumerate() {
        // A weight of zero or less would leave I + H^T W H without a Cholesky factor.
        if !(s.weight > 0.0 && s.weight.is_finite()) {
            return None;
        }
        work.res[n + b] = s.resolution / s.ratio.abs();
    }
    // H^T W (n x r), H = H_x J + H_q.
    let j = &work.j;
    for b in 0..r {
        for a in 0..n {
            let h = (0..n).map(|c| k.hx[(b, c)] * j[a * n + c]).sum::<f64>() + k.hq[(b, a)];
            work.htw[b * n + a] = h * robot.sensors[b].weight;
        }
    }
    // The normal matrix I + H^T W H into `lu`; H = (H^T W)^T / w, row b.
    let htw = &work.htw;
    let weight = |b: usize| robot.sensors[b].weight;
    fill(&mut work.lu, n, |a, c| {
        let ata: f64 = (0..r)
            .map(|b| htw[b * n + a] * htw[b * n + c] / weight(b))
            .sum();
        ata + if a == c { 1.0 } else { 0.0 }
    });
    // B = J N^-1, so B^T = N^-1 J^T (N symmetric): solved into the first n columns of counts.
    for c in 0..n {
        for a in 0..n {
            work.counts[c * n + a] = work.j[a * n + c];
        }
    }
    if !dense::lu_solve(&mut work.lu, n, &mut work.counts[..n * n], n) {
        return None;
    }
    // Transpose in place to B, then the sensor columns B H^T W.
    for a in 0..n {
        for c in a + 1..n {
            work.counts.swap(c * n + a, a * n + c);
        }
    }
    for b in 0..r {
        for a in 0..n {
            work.counts[(n + b) * n + a] = (0..n)
                .map(|c| work.counts[c * n + a] * work.htw[b * n + c])
                .sum();
        }
    }
    if !work.counts.iter().all(|v| v.is_finite()) {
        return None;
    }
    accuracy(robot, n + r, work)
}

#[cfg(test)]
mod tests;
