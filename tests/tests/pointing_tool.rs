//! A body whose orientation depends on a translational pose gets a `RobotFrame`
//! (tests/models/pointing_tool.robot: Tsai's 3-UPU with a tool pointing along the platform's
//! position vector, the orientation a Tricept's passive centre leg imposes, written by hand):
//! `R(x)` against the direction it must have, `E(x)` against central differences of `R` and
//! `pose_from_rotation` back to the pose at 1000 poses, the twist of a joint motion against
//! central differences of the tool's frame along it at 200.

use nalgebra::{Matrix3, SVector, Vector3};
use pkm::{ParallelRobot, RobotFrame};
use pkm_tests::Rng;

pkm::parallel_robot!(mod pointing_tool = "models/pointing_tool.robot");

type Rb = pointing_tool::Robot;
type V3 = Vector3<f64>;

/// `vee(m)` of a skew-symmetric `m`.
fn vee(m: &Matrix3<f64>) -> V3 {
    V3::new(m[(2, 1)], m[(0, 2)], m[(1, 0)])
}

fn pose(rng: &mut Rng) -> V3 {
    V3::new(
        rng.uniform(-0.15, 0.15),
        rng.uniform(-0.15, 0.15),
        rng.uniform(0.4, 0.8),
    )
}

#[test]
fn a_translational_pose_with_a_turning_tool_has_a_frame() {
    assert_eq!(<Rb as RobotFrame<f64, 3, 0>>::BODY, "tool");
    // Three pose rates move all six twist components (the tool turns about x, y and z of
    // the fixed frame as the platform translates).
    assert_eq!(<Rb as RobotFrame<f64, 3, 0>>::TWIST_ROWS, [true; 6]);
    let p = <Rb as ParallelRobot<f64, 3, 0>>::nominal();
    let mut rng = Rng::new(0x7091);
    let (mut axis, mut orthonormal, mut rates, mut back) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for _ in 0..1000 {
        let x = pose(&mut rng);
        let r = <Rb as RobotFrame<f64, 3, 0>>::rotation_matrix(&p, &x);
        axis = axis.max((r * V3::z() - x.normalize()).amax());
        orthonormal = orthonormal.max((r.transpose() * r - Matrix3::identity()).amax());
        // Column k of E(x) is vee(dR/dx_k R^T).
        let e = <Rb as RobotFrame<f64, 3, 0>>::euler_rates(&p, &x);
        let h = 1e-6;
        for k in 0..3 {
            let mut d = V3::zeros();
            d[k] = h;
            let dr = (<Rb as RobotFrame<f64, 3, 0>>::rotation_matrix(&p, &(x + d))
                - <Rb as RobotFrame<f64, 3, 0>>::rotation_matrix(&p, &(x - d)))
                / (2.0 * h);
            rates = rates.max((vee(&(dr * r.transpose())) - e.column(k)).amax());
        }
        // The pose back from the tool's position and rotation.
        let (t, _) = <Rb as RobotFrame<f64, 3, 0>>::frame_origin(&p, &x);
        let rotation = <Rb as RobotFrame<f64, 3, 0>>::rotation(&p, &x).expect("finite");
        let x_back = <Rb as RobotFrame<f64, 3, 0>>::pose_from_rotation(&p, &t, &rotation)
            .unwrap_or_else(|e| panic!("{x:?}: {e}"));
        back = back.max((x_back - x).amax());
    }
    println!(
        "pointing tool: |R ez - x/|x|| {axis:.1e}, |R^T R - I| {orthonormal:.1e}, E vs differences {rates:.1e}, pose back {back:.1e} m"
    );
    assert!(
        axis < 1e-14 && orthonormal < 1e-14,
        "{axis:e} {orthonormal:e}"
    );
    assert!(rates < 1e-8, "{rates:e}");
    assert!(back < 1e-12, "{back:e}");
}

#[test]
fn the_twist_of_a_joint_motion_is_the_tool_motion() {
    let p = <Rb as ParallelRobot<f64, 3, 0>>::nominal();
    let mut rng = Rng::new(0x7092);
    let mut worst = 0.0f64;
    for _ in 0..200 {
        let x = pose(&mut rng);
        let q = <Rb as ParallelRobot<f64, 3, 0>>::ikm(&p, &x).expect("reachable");
        let jt = <Rb as RobotFrame<f64, 3, 0>>::twist_jacobian(&p, &x, &q).expect("regular");
        // The pose rate of a joint rate (J, checked by the battery against differences of the
        // IKM), then the tool's motion along it by central differences.
        let qdot = SVector::<f64, 3>::new(rng.normal(), rng.normal(), rng.normal());
        let xdot = <Rb as ParallelRobot<f64, 3, 0>>::jacobians(&p, &x, &q)
            .expect("regular")
            .j
            * qdot;
        // A step of 10 um along the motion, whatever its speed.
        let h = 1e-5 / xdot.norm().max(1.0);
        let (ahead, behind) = (x + h * xdot, x - h * xdot);
        let frame = |x: &V3| {
            (
                <Rb as RobotFrame<f64, 3, 0>>::frame_origin(&p, x).0,
                <Rb as RobotFrame<f64, 3, 0>>::rotation_matrix(&p, x),
            )
        };
        let ((t1, r1), (t2, r2)) = (frame(&ahead), frame(&behind));
        let r = <Rb as RobotFrame<f64, 3, 0>>::rotation_matrix(&p, &x);
        let velocity = (t1 - t2) / (2.0 * h);
        let omega = vee(&((r1 - r2) / (2.0 * h) * r.transpose()));
        let twist = jt * qdot;
        let scale = twist.amax().max(1.0);
        worst = worst
            .max((velocity - twist.fixed_rows::<3>(0)).amax() / scale)
            .max((omega - twist.fixed_rows::<3>(3)).amax() / scale);
    }
    println!(
        "pointing tool: twist vs central differences along the joint motion, relative {worst:.1e}"
    );
    assert!(worst < 1e-8, "{worst:e}");
}
