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

use nalgebra::{DMatrix, DVector};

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

/// `sigma_min / sigma_max` and the extreme singular values of `a` (0 for a zero matrix).
fn singular_range(a: &DMatrix<f64>) -> (f64, f64) {
    let s = a.singular_values();
    let max = s.iter().copied().fold(0.0, f64::max);
    let min = s.iter().copied().fold(f64::INFINITY, f64::min);
    (min, max)
}

/// The figures at a reachable pose whose Jacobians are `k` (joint ranges already checked).
pub fn figures(robot: &MapRobot, k: &PoseJacobians, config: &FigureConfig) -> PoseFigures {
    let n = robot.n();
    let l = config.characteristic_length;
    let sx = |i: usize| {
        if robot.pose_is_angle.get(i) == Some(&true) {
            l
        } else {
            1.0
        }
    };
    let sq = |j: usize| {
        if robot.joint_is_angle.get(j) == Some(&true) {
            l
        } else {
            1.0
        }
    };
    let jx_scaled = DMatrix::from_fn(n, n, |i, j| k.jx[(i, j)] / sx(j));
    let norms: Vec<f64> = (0..n).map(|i| jx_scaled.row(i).norm()).collect();
    if norms
        .iter()
        .any(|v| v.is_nan() || *v <= 0.0 || !v.is_finite())
    {
        return PoseFigures::refused(PoseClass::Degenerate);
    }
    let a_par = DMatrix::from_fn(n, n, |i, j| jx_scaled[(i, j)] / norms[i]);
    let a_ser = DMatrix::from_fn(n, n, |i, j| k.jq[(i, j)] / sq(j) / norms[i]);
    let (pmin, pmax) = singular_range(&a_par);
    let c_par = if pmax > 0.0 { pmin / pmax } else { 0.0 };
    let c_ser = singular_range(&a_ser).0;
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
    let Some(j) = k.jx.clone().lu().solve(&k.jq) else {
        return out;
    };
    if !j.iter().all(|v| v.is_finite()) {
        return out;
    }
    let scaled = DMatrix::from_fn(n, n, |r, c| j[(r, c)] * sx(r) / sq(c));
    let (dmin, dmax) = singular_range(&scaled);
    out.dexterity = if dmax > 0.0 { dmin / dmax } else { 0.0 };
    out.velocity_amplification = singular_range(&DMatrix::from_fn(n, n, |r, c| j[(r, c)] * sx(r)));
    out.accuracy = motor_resolutions(robot).and_then(|res| accuracy(robot, &j, &res));
    out.accuracy_with_sensors = sensor_accuracy(robot, k, &j);
    out
}

/// Every motor's resolution, when all are declared.
fn motor_resolutions(robot: &MapRobot) -> Option<Vec<f64>> {
    robot.joint_resolutions.iter().copied().collect()
}

/// The accuracy through `a` (`N x M`) for the encoder counts `res` (`M`).
fn accuracy(robot: &MapRobot, a: &DMatrix<f64>, res: &[f64]) -> Option<Accuracy> {
    if a.ncols() != res.len() || res.iter().any(|r| r.is_nan() || *r <= 0.0) {
        return None;
    }
    let rows = |angle: bool| -> Vec<usize> {
        (0..a.nrows())
            .filter(|&i| robot.pose_is_angle.get(i).copied().unwrap_or(false) == angle)
            .collect()
    };
    let (position, rotation) = (rows(false), rows(true));
    let (position_worst, position_rms) = error_norms(a, res, &position);
    let (rotation_worst, rotation_rms) = error_norms(a, res, &rotation);
    Some(Accuracy {
        position_worst,
        position_rms,
        rotation_worst,
        rotation_rms,
    })
}

/// Worst-case and rms norm of rows `rows` of `a e`, `|e_j| <= res_j` (worst) or `sd res_j`.
fn error_norms(a: &DMatrix<f64>, res: &[f64], rows: &[usize]) -> (f64, f64) {
    if rows.is_empty() {
        return (0.0, 0.0);
    }
    let rms = rows
        .iter()
        .map(|&i| {
            (0..res.len())
                .map(|j| (a[(i, j)] * res[j]).powi(2))
                .sum::<f64>()
        })
        .sum::<f64>()
        .sqrt();
    (worst_norm(a, res, rows), rms)
}

/// Up to this many error terms the worst case visits every vertex of the box of errors (a
/// convex norm is largest at one); beyond, the bound by each row's worst case.
const EXACT_WORST_TERMS: usize = 12;

/// `max |(a e)_rows|_2` over `|e_j| <= res_j`.
fn worst_norm(a: &DMatrix<f64>, res: &[f64], rows: &[usize]) -> f64 {
    let m = res.len();
    let column = |j: usize| -> Vec<f64> { rows.iter().map(|&i| a[(i, j)] * res[j]).collect() };
    if m > EXACT_WORST_TERMS {
        return rows
            .iter()
            .map(|&i| {
                (0..m)
                    .map(|j| (a[(i, j)] * res[j]).abs())
                    .sum::<f64>()
                    .powi(2)
            })
            .sum::<f64>()
            .sqrt();
    }
    let columns: Vec<Vec<f64>> = (0..m).map(column).collect();
    // Gray code: each vertex differs from the previous one in one sign.
    let mut v: Vec<f64> = vec![0.0; rows.len()];
    for c in &columns {
        for (vi, ci) in v.iter_mut().zip(c) {
            *vi += ci;
        }
    }
    let mut signs = vec![1.0f64; m];
    let mut best = v.iter().map(|e| e * e).sum::<f64>();
    for step in 1u32..(1u32 << m) {
        let j = step.trailing_zeros() as usize;
        let (Some(sign), Some(c)) = (signs.get_mut(j), columns.get(j)) else {
            break;
        };
        for (vi, ci) in v.iter_mut().zip(c) {
            *vi -= 2.0 * *sign * ci;
        }
        *sign = -*sign;
        best = best.max(v.iter().map(|e| e * e).sum::<f64>());
    }
    best.sqrt()
}

/// The accuracy of the redundant-sensor law: `dx = -J M+ [n_q; n_r]` (at the steady state
/// `M+ [e_q; e_r] = 0` with `M+ M = I`), `n_r` one count of each reading over its ratio.
fn sensor_accuracy(robot: &MapRobot, k: &PoseJacobians, j: &DMatrix<f64>) -> Option<Accuracy> {
    let r = robot.sensors.len();
    if r == 0 {
        return None;
    }
    let n = robot.n();
    let mut res = motor_resolutions(robot)?;
    res.extend(robot.sensors.iter().map(|s| s.resolution / s.ratio.abs()));
    let h = &k.hx * j + &k.hq;
    let w = DVector::from_iterator(r, robot.sensors.iter().map(|s| s.weight));
    let htw = DMatrix::from_fn(n, r, |a, b| h[(b, a)] * w[b]);
    let normal = DMatrix::<f64>::identity(n, n) + &htw * &h;
    let inverse = normal.cholesky()?.inverse();
    let mut m_plus = DMatrix::zeros(n, n + r);
    m_plus.columns_mut(0, n).copy_from(&inverse);
    m_plus.columns_mut(n, r).copy_from(&(&inverse * &htw));
    accuracy(robot, &(j * m_plus), &res)
}
