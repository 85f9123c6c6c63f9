//! Rotation inputs and twist Jacobians: [`RobotFrame`], implemented by every generated robot
//! whose model has an orientation.
//!
//! **Which body.** The pose describes one body: the model's top-level
//! `body NAME = frame(origin, rotation)` whose rotation mentions an angle pose variable
//! (H4's `bar = frame([x, y, z], rot_z(theta))`, not the `pivot` bodies built on it;
//! Gough-Stewart's `platform`). A model with no such body, or with several, has no
//! orientation and does not implement the trait: the compiler derives none rather than a
//! wrong one. Delta and the linear Delta (no angle pose variable) have none.
//!
//! **Euler rates.** The pose's angles `theta` are not an angular velocity: with `R(x)` the
//! body's rotation, its angular velocity in the fixed frame is `omega = E(x) xdot`, where
//! `[omega]x = Rdot R^T`, so column `k` of `E` is `vee(dR/dx_k R^T)` (zero for a translation
//! variable). For `R = rot_z(yaw) rot_y(pitch) rot_x(roll)` (Gough-Stewart),
//! `omega = ez yawdot + rot_z(yaw) ey pitchdot + rot_z(yaw) rot_y(pitch) ex rolldot`, and
//! `det E = cos(pitch)`: at `pitch = +-90 deg` (the Euler, or gimbal-lock, singularity) the
//! roll and yaw axes coincide, `E` is singular, and an angular velocity has no unique angle
//! rates ([`Error::Singular`]).
//!
//! **Twist.** With `t(x)` the body's origin, the twist `(tdot, omega)` (6) is
//! `P(x) xdot`, `P = [dt/dx; E]` (6 x N, [`RobotFrame::pose_map`]), so
//! `(tdot, omega) = J_twist qdot` with `J_twist = P J` (6 x N, [`RobotFrame::twist_jacobian`]),
//! `J = jx^-1 jq` the Jacobian of angle rates. A robot with fewer than three rotations has
//! rows of `P` that are identically zero (H4: `omega_x`, `omega_y`, since the nacelle turns
//! about `z` only); [`RobotFrame::TWIST_ROWS`] says which rows exist, and the rows that do
//! not are zero in `J_twist`.

mod convention;

use nalgebra::{Matrix3, RealField, Rotation3, SMatrix, SVector, UnitQuaternion, Vector3};

pub use convention::Convention;

use crate::error::{Error, Result};
use crate::linalg::{self, all_finite, to_f64};
use crate::robot::ParallelRobot;

/// Newton iterations of [`RobotFrame::pose_from_rotation`] before `NotConverged`.
pub const POSE_SOLVE_ITERATIONS: usize = 30;

/// The orientation of a generated robot's pose body, its rate maps and the twist Jacobians.
///
/// The generated robot supplies `R(x)`, `E(x)` and the origin with its Jacobian (emitted
/// functions with their op counts, in `OP_COUNTS` as `rotation`, `euler_rates` and
/// `frame_origin`); the provided methods build the twist Jacobian, its inverse and the pose
/// helpers from them.
pub trait RobotFrame<T: RealField + Copy, const N: usize, const R: usize>:
    ParallelRobot<T, N, R>
{
    /// The model's body whose frame the pose describes.
    const BODY: &'static str;
    /// Which components of the twist `(vx, vy, vz, omega_x, omega_y, omega_z)` the pose
    /// moves: `false` for a row of [`pose_map`](Self::pose_map) that is identically zero
    /// (H4: `[true, true, true, false, false, true]`).
    const TWIST_ROWS: [bool; 6];
    /// How the model writes the rotation, when the compiler recognises it: the closed-form
    /// angles the pose solve starts from.
    const CONVENTION: Convention = Convention::General;

    /// The body's rotation `R(x)` (3 x 3), body to fixed frame.
    fn rotation_matrix(p: &Self::Params, x: &SVector<T, N>) -> Matrix3<T>;

    /// The Euler-rate map `E(x)` (3 x N): the angular velocity in the fixed frame is
    /// `omega = E(x) xdot`.
    fn euler_rates(p: &Self::Params, x: &SVector<T, N>) -> SMatrix<T, 3, N>;

    /// The body's origin `t(x)` (3) and its Jacobian `dt/dx` (3 x N).
    fn frame_origin(p: &Self::Params, x: &SVector<T, N>) -> (Vector3<T>, SMatrix<T, 3, N>);

    /// `P(x) = [dt/dx; E(x)]` (6 x N): the twist `(tdot, omega) = P(x) xdot`.
    fn pose_map(p: &Self::Params, x: &SVector<T, N>) -> SMatrix<T, 6, N> {
        let (_, dt) = Self::frame_origin(p, x);
        let e = Self::euler_rates(p, x);
        SMatrix::from_fn(|i, j| if i < 3 { dt[(i, j)] } else { e[(i - 3, j)] })
    }

    /// The body's rotation at `x` as a [`Rotation3`].
    ///
    /// # Errors
    /// [`Error::NonFinite`] `{ what: "pose" }` for a non-finite pose, `{ what: "result" }`
    /// when `R` overflows (non-finite parameters).
    fn rotation(p: &Self::Params, x: &SVector<T, N>) -> Result<Rotation3<T>> {
        check(all_finite(x), "pose")?;
        let m = Self::rotation_matrix(p, x);
        check(all_finite(&m), "result")?;
        Ok(Rotation3::from_matrix_unchecked(m))
    }

    /// The body's rotation at `x` as a unit quaternion.
    ///
    /// # Errors
    /// Those of [`rotation`](Self::rotation).
    fn quaternion(p: &Self::Params, x: &SVector<T, N>) -> Result<UnitQuaternion<T>> {
        Ok(UnitQuaternion::from_rotation_matrix(&Self::rotation(p, x)?))
    }

    /// The twist Jacobian `J_twist = P(x) J` (6 x N): `(tdot, omega) = J_twist qdot`, with
    /// `omega` the angular velocity in the fixed frame (rows of [`TWIST_ROWS`](Self::TWIST_ROWS)
    /// that do not exist are zero).
    ///
    /// # Errors
    /// Those of [`ParallelRobot::jacobians`] (`Singular` at a parallel singularity).
    fn twist_jacobian(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
    ) -> Result<SMatrix<T, 6, N>> {
        let j = Self::jacobians(p, x, q)?.j;
        let jt = Self::pose_map(p, x) * j;
        check(all_finite(&jt), "result")?;
        Ok(jt)
    }

    /// The pose rates `xdot` of a twist `(tdot, omega)`: the least-squares solution of
    /// `P(x) xdot = twist`, exact for a twist the pose can make; components the pose cannot
    /// make (`TWIST_ROWS` false) are ignored.
    ///
    /// # Errors
    /// [`Error::Singular`] where `E(x)` loses rank (the Euler singularity, `pitch = +-90 deg`
    /// for Z-Y-X angles), [`Error::NonFinite`] for non-finite inputs.
    fn pose_rates_from_twist(
        p: &Self::Params,
        x: &SVector<T, N>,
        twist: &SVector<T, 6>,
    ) -> Result<SVector<T, N>> {
        check(all_finite(x), "pose")?;
        check(all_finite(twist), "twist")?;
        least_squares(&Self::pose_map(p, x), twist)
    }

    /// The joint rates `qdot` of a twist: `xdot` by
    /// [`pose_rates_from_twist`](Self::pose_rates_from_twist), then `jq qdot = jx xdot`.
    ///
    /// # Errors
    /// Those of [`pose_rates_from_twist`](Self::pose_rates_from_twist), and
    /// [`Error::Singular`] where `jq` is singular (a serial singularity).
    fn joint_rates_from_twist(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
        twist: &SVector<T, 6>,
    ) -> Result<SVector<T, N>> {
        check(all_finite(q), "joints")?;
        let xdot = Self::pose_rates_from_twist(p, x, twist)?;
        let (jx, jq) = Self::constraint_jacobians(p, x, q);
        linalg::solve_checked(&jq, &(jx * xdot))
    }

    /// The pose whose body sits at `position` with rotation `rotation`, within
    /// [`ROTATION_TOLERANCE`](rotation_tolerance) rad (see
    /// [`pose_from_rotation_within`](Self::pose_from_rotation_within)).
    ///
    /// # Errors
    /// As [`pose_from_rotation_within`](Self::pose_from_rotation_within).
    fn pose_from_rotation(
        p: &Self::Params,
        position: &Vector3<T>,
        rotation: &Rotation3<T>,
    ) -> Result<SVector<T, N>> {
        Self::pose_from_rotation_within(p, position, rotation, rotation_tolerance::<T>())
    }

    /// The pose whose body sits at `position` with rotation `quaternion` (see
    /// [`pose_from_rotation`](Self::pose_from_rotation)).
    ///
    /// # Errors
    /// As [`pose_from_rotation_within`](Self::pose_from_rotation_within).
    fn pose_from_quaternion(
        p: &Self::Params,
        position: &Vector3<T>,
        quaternion: &UnitQuaternion<T>,
    ) -> Result<SVector<T, N>> {
        Self::pose_from_rotation(p, position, &quaternion.to_rotation_matrix())
    }

    /// The pose `x` with `t(x) = position` and `R(x) = rotation`, matched to within
    /// `tolerance`: the norm of the residual `(position - t(x), log(rotation R(x)^T))` (m and
    /// rad; for the rotation alone, the angle between `rotation` and `R(x)`).
    ///
    /// Gauss-Newton on the rotation group: the residual is `(position - t(x),
    /// log(rotation R(x)^T))` and the step solves `P(x) dx = residual` in least squares. It
    /// starts from the middle of the declared pose ranges (zero where none), with the angles
    /// in closed form for a recognised [`Convention`] (one axis, Z-Y-X; then it only polishes
    /// them and solves the position), so that of the several angle sets of one rotation it
    /// finds the one in range (for Z-Y-X, `|pitch| <= 90 deg`). Each angle is then moved by
    /// whole turns into its declared range (or into `(-pi, pi]` without one) when that keeps
    /// the rotation.
    ///
    /// # Errors
    /// - [`Error::NonFinite`] for a non-finite position or rotation;
    /// - [`Error::Unrepresentable`] when the closest pose is further than `tolerance` (a
    ///   rotation the pose cannot make, e.g. H4 given a tilt), or when `rotation` is not a
    ///   rotation (`|R^T R - I|` above `tolerance`, or a reflection: `Rotation3` built
    ///   unchecked);
    /// - [`Error::Singular`] at a rotation where `E` loses rank (the Euler singularity,
    ///   whose angles are not unique);
    /// - [`Error::OutOfRange`] when the angles lie outside a declared range;
    /// - [`Error::NotConverged`] after [`POSE_SOLVE_ITERATIONS`].
    fn pose_from_rotation_within(
        p: &Self::Params,
        position: &Vector3<T>,
        rotation: &Rotation3<T>,
        tolerance: T,
    ) -> Result<SVector<T, N>> {
        check(all_finite(position), "position")?;
        check(all_finite(rotation.matrix()), "rotation")?;
        not_a_rotation(rotation.matrix(), tolerance)?;
        let x = solve_pose::<Self, T, N, R>(p, position, rotation, tolerance)?;
        let x = into_ranges::<Self, T, N, R>(p, x, position, rotation, tolerance);
        for (k, range) in Self::POSE_RANGES.iter().enumerate() {
            if let Some((lo, hi)) = *range {
                crate::__private::check_pose_range(Self::POSE_NAMES[k], x[k], lo, hi)?;
            }
        }
        Ok(x)
    }
}

/// The default tolerance of [`RobotFrame::pose_from_rotation`]: `sqrt(eps)` of `T` (f64:
/// about 1.5e-8 rad, f32: 3.5e-4 rad). A measured rotation of a robot with fewer than three
/// rotations (H4) carries a small tilt: pass its size to
/// [`RobotFrame::pose_from_rotation_within`].
pub fn rotation_tolerance<T: RealField + Copy>() -> T {
    T::default_epsilon().sqrt()
}

/// The rotation vector (axis times angle, rad) of the rotation matrix `m`: the log map of the
/// rotation group, `exp([w]x) = m`.
///
/// Up to a quarter turn it is `atan2(|s|, c) s / |s|` with `s = vee(m - m^T) / 2`
/// (`sin(angle)` times the axis) and `c = (trace m - 1) / 2`, accurate to rounding at small
/// angles, where `acos(c)` (nalgebra's `scaled_axis`) loses half the digits: the finite
/// differences of angular velocities need it. Past a quarter turn `s` loses the axis, and it
/// is nalgebra's.
pub fn rotation_vector<T: RealField + Copy>(m: &Matrix3<T>) -> Vector3<T> {
    let half: T = nalgebra::convert(0.5);
    let s = Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    ) * half;
    let c = (m.trace() - T::one()) * half;
    if c <= T::zero() {
        return Rotation3::from_matrix_unchecked(*m).scaled_axis();
    }
    let sin = s.norm();
    if sin == T::zero() {
        return s;
    }
    s * (sin.atan2(c) / sin)
}

/// `Unrepresentable` for a matrix that is not a rotation within `tolerance`
/// (`|m^T m - I|_max`, infinite for a reflection): `Rotation3::from_matrix_unchecked` admits
/// any matrix, whose log map would be meaningless.
fn not_a_rotation<T: RealField + Copy>(m: &Matrix3<T>, tolerance: T) -> Result<()> {
    let orthogonality = (m.transpose() * m - Matrix3::identity()).amax();
    if m.determinant() <= T::zero() {
        return Err(Error::Unrepresentable {
            residual: f64::INFINITY,
        });
    }
    if orthogonality > tolerance {
        return Err(Error::Unrepresentable {
            residual: to_f64(orthogonality),
        });
    }
    Ok(())
}

fn check(finite: bool, what: &'static str) -> Result<()> {
    if finite {
        Ok(())
    } else {
        Err(Error::NonFinite { what })
    }
}

/// `xdot` minimising `|P xdot - b|` by the normal equations `P^T P xdot = P^T b`.
fn least_squares<T: RealField + Copy, const N: usize>(
    pm: &SMatrix<T, 6, N>,
    b: &SVector<T, 6>,
) -> Result<SVector<T, N>> {
    linalg::solve_checked(&(pm.transpose() * pm), &(pm.transpose() * b))
}

/// The residual `(position - t(x), log(rotation R(x)^T))` (m, rad).
fn residual<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    x: &SVector<T, N>,
    position: &Vector3<T>,
    rotation: &Rotation3<T>,
) -> SVector<T, 6>
where
    Rb: RobotFrame<T, N, R> + ?Sized,
    T: RealField + Copy,
{
    let (t, _) = Rb::frame_origin(p, x);
    let r = Rb::rotation_matrix(p, x);
    let w = rotation_vector(&(rotation.matrix() * r.transpose()));
    let d = position - t;
    SVector::from([d[0], d[1], d[2], w[0], w[1], w[2]])
}

/// The middle of each declared pose range, zero where there is none.
fn range_middles<Rb, T, const N: usize, const R: usize>() -> SVector<T, N>
where
    Rb: RobotFrame<T, N, R> + ?Sized,
    T: RealField + Copy,
{
    SVector::from_fn(|k, _| {
        Rb::POSE_RANGES[k].map_or_else(T::zero, |(lo, hi)| nalgebra::convert(0.5 * (lo + hi)))
    })
}

/// Gauss-Newton for [`RobotFrame::pose_from_rotation_within`], before the range moves.
fn solve_pose<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    position: &Vector3<T>,
    rotation: &Rotation3<T>,
    tolerance: T,
) -> Result<SVector<T, N>>
where
    Rb: RobotFrame<T, N, R> + ?Sized,
    T: RealField + Copy,
{
    let mut x = Rb::CONVENTION.start(rotation.matrix(), range_middles::<Rb, T, N, R>());
    let step_tolerance = T::default_epsilon() * nalgebra::convert(64.0);
    for _ in 0..POSE_SOLVE_ITERATIONS {
        let pm = Rb::pose_map(p, &x);
        let r = residual::<Rb, T, N, R>(p, &x, position, rotation);
        let close = r.norm() <= tolerance;
        // The rotation is matched: its angles are unique only where E has full rank.
        let condition = linalg::equilibrated_condition(&(pm.transpose() * pm));
        if close && (condition.is_nan() || condition > linalg::singularity_limit::<T>()) {
            return Err(Error::Singular { condition });
        }
        let dx = least_squares(&pm, &r)?;
        x += dx;
        check(all_finite(&x), "result")?;
        if dx.amax() <= step_tolerance * (T::one() + x.amax()) {
            let r = residual::<Rb, T, N, R>(p, &x, position, rotation);
            if r.norm() > tolerance {
                return Err(Error::Unrepresentable {
                    residual: to_f64(r.norm()),
                });
            }
            return Ok(x);
        }
    }
    let r = residual::<Rb, T, N, R>(p, &x, position, rotation);
    Err(Error::NotConverged {
        iterations: POSE_SOLVE_ITERATIONS,
        residual: to_f64(r.norm()),
    })
}

/// `x` with each angle moved by whole turns into its declared range (into `(-pi, pi]`
/// without one), each move kept only if the rotation still matches (an angle may enter `R`
/// other than through its sine and cosine).
fn into_ranges<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    mut x: SVector<T, N>,
    position: &Vector3<T>,
    rotation: &Rotation3<T>,
    tolerance: T,
) -> SVector<T, N>
where
    Rb: RobotFrame<T, N, R> + ?Sized,
    T: RealField + Copy,
{
    let turn = T::two_pi();
    for k in 0..N {
        if !Rb::POSE_IS_ANGLE[k] {
            continue;
        }
        let middle: T =
            Rb::POSE_RANGES[k].map_or_else(T::zero, |(lo, hi)| nalgebra::convert(0.5 * (lo + hi)));
        let turns = ((x[k] - middle) / turn).round();
        if turns == T::zero() {
            continue;
        }
        let mut moved = x;
        moved[k] -= turns * turn;
        if residual::<Rb, T, N, R>(p, &moved, position, rotation).norm() <= tolerance {
            x = moved;
        }
    }
    x
}
