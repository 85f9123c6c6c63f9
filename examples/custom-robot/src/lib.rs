//! A user crate with its own parallel robot: the planar five-bar of `robot/five_bar.robot`,
//! compiled at build time by [`pkm::parallel_robot!`] into the module [`my_robot`], and a few
//! functions using it the way an application would.
//!
//! ```
//! use custom_robot::{motor_angles, my_robot};
//!
//! let q = motor_angles(0.02, 0.17)?; // m -> rad, elbows out
//! let p = my_robot::Params::<f64>::nominal();
//! let x = my_robot::Pose::new(0.02, 0.17);
//! let f = my_robot::constraints(&p, &x, &my_robot::Joints::new(q[0], q[1]));
//! assert!(f.amax() < 1e-12); // the closure holds
//! # Ok::<(), pkm::Error>(())
//! ```

use pkm::ParallelRobot;
use pkm::nalgebra::{SMatrix, SVector, Vector2};

pkm::parallel_robot!(pub mod my_robot = "robot/five_bar.robot");

/// Motor angles `[q1, q2]` (rad) that put the end effector at `(x, y)` (m), with the nominal
/// geometry of the model file.
///
/// # Errors
/// [`pkm::Error::Unreachable`] when `(x, y)` is out of reach of a chain.
pub fn motor_angles(x: f64, y: f64) -> pkm::Result<[f64; 2]> {
    let p = my_robot::Params::nominal();
    let q = my_robot::ikm(&p, &my_robot::Pose::new(x, y))?;
    Ok([q.q1, q.q2])
}

/// End-effector velocity `(xdot, ydot)` (m/s) at `(x, y)` for motor speeds `qdot` (rad/s):
/// `xdot = J qdot` with the generated Jacobians.
///
/// # Errors
/// As [`motor_angles`], and [`pkm::Error::Singular`] at a parallel singularity.
pub fn end_effector_velocity(x: f64, y: f64, qdot: [f64; 2]) -> pkm::Result<[f64; 2]> {
    let p = my_robot::Params::nominal();
    let pose = my_robot::Pose::new(x, y);
    let q = my_robot::ikm(&p, &pose)?;
    let jac = my_robot::jacobians(&p, &pose, &q)?;
    let v = jac.j * Vector2::new(qdot[0], qdot[1]);
    Ok([v[0], v[1]])
}

/// Redundant-sensor correction at `(x, y)`: the modified motor errors
/// `TEJ [e_q; e_r]` (rad) from the motor errors `motor_error` (rad) and the telemeter error
/// `range_error` (m), which the controller then drives to zero instead of `e_q`.
///
/// # Errors
/// As [`end_effector_velocity`].
pub fn corrected_motor_error(
    x: f64,
    y: f64,
    motor_error: [f64; 2],
    range_error: f64,
) -> pkm::Result<[f64; 2]> {
    let p = my_robot::Params::nominal();
    let pose = my_robot::Pose::new(x, y);
    let q = my_robot::ikm(&p, &pose)?;
    let tej = my_robot::tej(&p, &pose, &q)?; // 2 x 3: [motor block | sensor block]
    let e = tej * SVector::<f64, 3>::new(motor_error[0], motor_error[1], range_error);
    Ok([e[0], e[1]])
}

/// Forward kinematics of any generated robot, written once against [`pkm::ParallelRobot`]:
/// Newton's method on the IKM, `x <- x + J (q - IKM(x))`, from the guess `x0`, until the
/// joint residual is below `tol`.
///
/// # Errors
/// [`pkm::Error::NotConverged`] after 50 iterations, and the errors of the IKM and of
/// [`pkm::ParallelRobot::jacobians`] along the way.
pub fn fkm<Rb, const N: usize, const R: usize>(
    p: &Rb::Params,
    q: &SVector<f64, N>,
    x0: &SVector<f64, N>,
    tol: f64,
) -> pkm::Result<SVector<f64, N>>
where
    Rb: ParallelRobot<f64, N, R>,
{
    const MAX_ITERATIONS: usize = 50;
    let mut x = *x0;
    let mut residual = f64::INFINITY;
    for _ in 0..MAX_ITERATIONS {
        let qx = Rb::ikm(p, &x)?;
        let dq = q - qx;
        residual = dq.amax();
        if residual <= tol {
            return Ok(x);
        }
        let j: SMatrix<f64, N, N> = Rb::jacobians(p, &x, &qx)?.j;
        x += j * dq;
    }
    Err(pkm::Error::NotConverged {
        iterations: MAX_ITERATIONS,
        residual,
    })
}
