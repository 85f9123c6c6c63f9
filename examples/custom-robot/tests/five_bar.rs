//! The user crate's robot works end to end: IKM closure residuals against an independent
//! five-bar model, the elbows-out branch, Jacobian and TEJ shapes, the TEJ identity
//! `motor + sensor H = I`, and the generic FKM round trip.

use custom_robot::{corrected_motor_error, end_effector_velocity, fkm, motor_angles, my_robot};
use pkm::ParallelRobot;
use pkm::nalgebra::Vector2;

const D: f64 = 0.060;
const L1: f64 = 0.100;
const L2: f64 = 0.160;

/// A grid over the test workspace x in [-50, 50] mm, y in [120, 200] mm.
fn workspace() -> impl Iterator<Item = (f64, f64)> {
    (0..=20).flat_map(|i| {
        (0..=16).map(move |j| (-0.05 + 0.005 * f64::from(i), 0.12 + 0.005 * f64::from(j)))
    })
}

/// Elbow of chain `i` (0 left, 1 right) at motor angle `q`, from the description in the model
/// file: motor at s d ex, arm s ex at q = 0, turning towards +y.
fn elbow(i: usize, q: f64) -> [f64; 2] {
    let s = if i == 0 { -1.0 } else { 1.0 };
    [s * D + L1 * s * q.cos(), L1 * q.sin()]
}

#[test]
fn ikm_closes_both_chains_elbows_out() {
    let mut worst = 0.0f64;
    for (x, y) in workspace() {
        let q = motor_angles(x, y).unwrap();
        for (i, &qi) in q.iter().enumerate() {
            let e = elbow(i, qi);
            let residual = ((e[0] - x).hypot(e[1] - y) - L2).abs();
            worst = worst.max(residual);
            // Elbows out: the elbow lies outside the line from the motor to the effector.
            let s = if i == 0 { -1.0 } else { 1.0 };
            let (mx, dx, dy) = (s * D, x - s * D, y);
            let cross = dx * e[1] - dy * (e[0] - mx);
            assert!(
                s * cross < 0.0,
                "chain {} at ({x}, {y}): elbow inside",
                i + 1
            );
        }
    }
    println!("max closure residual: {worst:e} m");
    assert!(worst < 1e-12);
    assert!(matches!(
        motor_angles(0.0, 0.5),
        Err(pkm::Error::Unreachable { .. })
    ));
}

#[test]
fn jacobians_tej_and_fkm() {
    let p = my_robot::Params::<f64>::nominal();
    for (x, y) in workspace() {
        let pose = my_robot::Pose::new(x, y);
        let q = my_robot::ikm(&p, &pose).unwrap();
        // Velocity: moving motor 1 alone at 1 rad/s, then checked against the IKM.
        let v = end_effector_velocity(x, y, [1.0, 0.0]).unwrap();
        let h = 1e-7;
        let q_ahead = motor_angles(x + h * v[0], y + h * v[1]).unwrap();
        assert!((q_ahead[0] - q.q1 - h).abs() < 1e-11 && (q_ahead[1] - q.q2).abs() < 1e-11);
        // TEJ: 2 x (2 + 1), and a consistent error (e_r = H e_q) passes through unchanged.
        let tej = my_robot::tej(&p, &pose, &q).unwrap();
        assert_eq!(tej.shape(), (2, 3));
        let sens = my_robot::sensor_jacobian(&p, &pose, &q).unwrap();
        let eq = Vector2::new(1e-3, -2e-3);
        let er = (sens * eq)[0];
        let e = corrected_motor_error(x, y, [eq[0], eq[1]], er).unwrap();
        assert!((e[0] - eq[0]).abs() < 1e-15 && (e[1] - eq[1]).abs() < 1e-15);
        // FKM written against the trait recovers the pose from the motors.
        let back =
            fkm::<my_robot::Robot, 2, 1>(&p, &q.to_vector(), &Vector2::new(0.0, 0.16), 1e-13)
                .unwrap();
        assert!((back - pose.to_vector()).amax() < 1e-12);
    }
    assert_eq!(
        <my_robot::Robot as ParallelRobot<f64, 2, 1>>::SENSORS[0].name,
        "range"
    );
}
