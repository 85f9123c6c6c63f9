//! The robot as the maps see it: its description (names, ranges, resolutions) and, at one pose,
//! the joints and the Jacobians. [`RobotModel`] adapts every generated [`ParallelRobot`].

use nalgebra::{DMatrix, DVector};

use crate::calibration::RobotModel;
use crate::error::Error;
use crate::robot::ParallelRobot;

/// One redundant sensor, as the accuracy map needs it.
#[derive(Clone, Debug, PartialEq)]
pub struct MapSensor {
    /// Name in the model file.
    pub name: String,
    /// `reading = ratio * h(x, q)`.
    pub ratio: f64,
    /// One count of the reading (reading units).
    pub resolution: f64,
    /// Weight in the TEJ (motors weigh 1).
    pub weight: f64,
}

/// What a map needs to know of a robot besides its kinematics (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct MapRobot {
    /// Robot name.
    pub name: String,
    /// The `N` pose coordinates.
    pub pose_names: Vec<String>,
    /// Which pose coordinates are angles (rad); the others are lengths (m).
    pub pose_is_angle: Vec<bool>,
    /// Declared range of each pose coordinate, `None` where undeclared.
    pub pose_ranges: Vec<Option<(f64, f64)>>,
    /// The `N` joints.
    pub joint_names: Vec<String>,
    /// Which joints are revolute (rad); the others are prismatic (m).
    pub joint_is_angle: Vec<bool>,
    /// Declared range of each joint, `None` where undeclared.
    pub joint_limits: Vec<Option<(f64, f64)>>,
    /// One count of each motor's encoder (rad or m), `None` where undeclared.
    pub joint_resolutions: Vec<Option<f64>>,
    /// The `R` redundant sensors.
    pub sensors: Vec<MapSensor>,
}

impl MapRobot {
    /// Degrees of freedom.
    pub fn n(&self) -> usize {
        self.pose_names.len()
    }
}

/// The joints and the first-order kinematics at one pose, written in place so that a map
/// reuses one of these per thread.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseJacobians {
    /// Joints `q = IKM(x)` (`N`).
    pub q: DVector<f64>,
    /// `J_x = df/dx` (`N x N`).
    pub jx: DMatrix<f64>,
    /// `J_q = -df/dq` (`N x N`).
    pub jq: DMatrix<f64>,
    /// `dh/dx` of the measured quantities (`R x N`).
    pub hx: DMatrix<f64>,
    /// `dh/dq` (`R x N`).
    pub hq: DMatrix<f64>,
}

impl PoseJacobians {
    /// Zeros for `n` degrees of freedom and `r` sensors.
    pub fn zeros(n: usize, r: usize) -> Self {
        Self {
            q: DVector::zeros(n),
            jx: DMatrix::zeros(n, n),
            jq: DMatrix::zeros(n, n),
            hx: DMatrix::zeros(r, n),
            hq: DMatrix::zeros(r, n),
        }
    }
}

/// Why a pose has no figures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Refusal {
    /// Chain `chain` (1-based) has no root there (or, for a model that cannot tell the two
    /// apart, its root is outside the joint's declared range).
    Unreachable {
        /// 1-based chain.
        chain: usize,
    },
    /// The root of joint `joint` (1-based) exists but lies outside its declared range.
    JointOutOfRange {
        /// 1-based joint.
        joint: usize,
        /// The root (rad or m).
        value: f64,
    },
    /// A non-finite joint or Jacobian entry (or another error of the model).
    NonFinite,
}

impl From<Error> for Refusal {
    fn from(e: Error) -> Self {
        match e {
            Error::Unreachable { chain, .. } | Error::BranchCondition { chain, .. } => {
                Refusal::Unreachable { chain }
            }
            _ => Refusal::NonFinite,
        }
    }
}

/// A robot the maps can sweep: its description, and the IKM with the Jacobians at a pose.
pub trait MapModel: Sync {
    /// Names, ranges and resolutions.
    fn robot(&self) -> MapRobot;

    /// The Jacobians at `(x, q)` into `out` (its `q` set to `q`). Lengths are the caller's
    /// (`N`); a wrong one is [`Refusal::NonFinite`].
    ///
    /// # Errors
    /// [`Refusal::NonFinite`] for non-finite entries.
    fn jacobians_at(&self, x: &[f64], q: &[f64], out: &mut PoseJacobians) -> Result<(), Refusal>;

    /// `q = IKM(x)`, then [`jacobians_at`](Self::jacobians_at).
    ///
    /// # Errors
    /// The IKM's refusal, then those of `jacobians_at`.
    fn linearise_at(&self, x: &[f64], out: &mut PoseJacobians) -> Result<(), Refusal>;
}

/// A fixed-size vector from a slice of length `N` (`None` otherwise).
fn fixed<const N: usize>(v: &[f64]) -> Option<nalgebra::SVector<f64, N>> {
    (v.len() == N).then(|| nalgebra::SVector::from_column_slice(v))
}

impl<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize> MapModel
    for RobotModel<Rb, N, R>
{
    fn robot(&self) -> MapRobot {
        MapRobot {
            name: Rb::NAME.to_string(),
            pose_names: Rb::POSE_NAMES.iter().map(|s| s.to_string()).collect(),
            pose_is_angle: Rb::POSE_IS_ANGLE.to_vec(),
            pose_ranges: Rb::POSE_RANGES.to_vec(),
            joint_names: Rb::JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            joint_is_angle: Rb::JOINT_IS_ANGLE.to_vec(),
            joint_limits: Rb::JOINT_LIMITS.to_vec(),
            joint_resolutions: Rb::JOINT_RESOLUTIONS.to_vec(),
            sensors: Rb::SENSORS
                .iter()
                .map(|s| MapSensor {
                    name: s.name.to_string(),
                    ratio: s.ratio,
                    resolution: s.resolution,
                    weight: s.weight,
                })
                .collect(),
        }
    }

    fn jacobians_at(&self, x: &[f64], q: &[f64], out: &mut PoseJacobians) -> Result<(), Refusal> {
        let (Some(xs), Some(qs)) = (fixed::<N>(x), fixed::<N>(q)) else {
            return Err(Refusal::NonFinite);
        };
        let p = Rb::nominal();
        let (jx, jq) = Rb::constraint_jacobians(&p, &xs, &qs);
        let (hx, hq) = Rb::sensor_jacobians(&p, &xs, &qs);
        write_jacobians(
            out,
            q,
            jx.as_slice(),
            jq.as_slice(),
            hx.as_slice(),
            hq.as_slice(),
        )
    }

    fn linearise_at(&self, x: &[f64], out: &mut PoseJacobians) -> Result<(), Refusal> {
        let Some(xs) = fixed::<N>(x) else {
            return Err(Refusal::NonFinite);
        };
        let p = Rb::nominal();
        let (q, jx, jq) = Rb::ikm_with_constraint_jacobians(&p, &xs)?;
        let (hx, hq) = Rb::sensor_jacobians(&p, &xs, &q);
        write_jacobians(
            out,
            q.as_slice(),
            jx.as_slice(),
            jq.as_slice(),
            hx.as_slice(),
            hq.as_slice(),
        )
    }
}

/// Copies column-major Jacobians into `out` (shapes as `out`'s), checking finiteness.
fn write_jacobians(
    out: &mut PoseJacobians,
    q: &[f64],
    jx: &[f64],
    jq: &[f64],
    hx: &[f64],
    hq: &[f64],
) -> Result<(), Refusal> {
    let pairs: [(&mut [f64], &[f64]); 5] = [
        (out.q.as_mut_slice(), q),
        (out.jx.as_mut_slice(), jx),
        (out.jq.as_mut_slice(), jq),
        (out.hx.as_mut_slice(), hx),
        (out.hq.as_mut_slice(), hq),
    ];
    for (to, from) in pairs {
        if to.len() != from.len() || !from.iter().all(|v| v.is_finite()) {
            return Err(Refusal::NonFinite);
        }
        to.copy_from_slice(from);
    }
    Ok(())
}
