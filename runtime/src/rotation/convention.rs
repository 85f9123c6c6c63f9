//! The rotation conventions the compiler recognises in a pose body's `frame(...)`, and their
//! closed-form angles: the start of the pose solve of
//! [`RobotFrame::pose_from_rotation`](crate::rotation::RobotFrame::pose_from_rotation).

use nalgebra::{Matrix3, RealField, SVector};

/// How a model writes its pose body's rotation, as recognised by the compiler.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Convention {
    /// One rotation about a coordinate axis (`0` = x, `1` = y, `2` = z) by the pose variable
    /// `angle` (H4's `rot_z(theta)`).
    Axis {
        /// The coordinate axis.
        axis: usize,
        /// Index of the angle in the pose.
        angle: usize,
    },
    /// `rot_z(yaw) * rot_y(pitch) * rot_x(roll)`, three pose variables (fixed-axis X-Y-Z,
    /// Gough-Stewart's), singular at `pitch = +-90 deg`.
    ZyxFixed {
        /// Index of the angle about x.
        roll: usize,
        /// Index of the angle about y.
        pitch: usize,
        /// Index of the angle about z.
        yaw: usize,
    },
    /// Any other product of rotations: the pose solve starts from the middle of the ranges.
    General,
}

impl Convention {
    /// `start` with the angles of `m` in closed form written in: for one axis the angle of
    /// `m` about it (its tilt ignored), for Z-Y-X `pitch = asin(-m_20)` in `[-90, 90] deg`,
    /// `roll = atan2(m_21, m_22)`, `yaw = atan2(m_10, m_00)` (at `pitch = +-90 deg` any
    /// split of roll and yaw; the solve then reports the singularity).
    pub fn start<T: RealField + Copy, const N: usize>(
        self,
        m: &Matrix3<T>,
        mut start: SVector<T, N>,
    ) -> SVector<T, N> {
        match self {
            Convention::Axis { axis, angle } if axis < 3 && angle < N => {
                let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
                start[angle] = m[(j, i)].atan2(m[(i, i)]);
            }
            Convention::ZyxFixed { roll, pitch, yaw } if roll < N && pitch < N && yaw < N => {
                let s = -m[(2, 0)];
                let s = if s > T::one() { T::one() } else { s };
                let s = if s < -T::one() { -T::one() } else { s };
                start[pitch] = s.asin();
                start[roll] = m[(2, 1)].atan2(m[(2, 2)]);
                start[yaw] = m[(1, 0)].atan2(m[(0, 0)]);
            }
            _ => {}
        }
        start
    }
}
