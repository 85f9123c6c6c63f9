//! Tests of the provided methods of [`ParallelRobot`](super::ParallelRobot) on a toy robot.

use super::*;
use approx::assert_abs_diff_eq;
use nalgebra::{Matrix2, Vector2};

/// Toy planar robot: pose (x, y), two prismatic legs from anchors (±a, 0)
/// with q_i = |x - anchor_i|^2 / 2 (squared so the closure is polynomial),
/// and R sensors measuring x + k y.
struct Toy<const R: usize>;

#[derive(Clone, Debug)]
struct ToyParams {
    a: f64,
}

impl<const R: usize> ParallelRobot<f64, 2, R> for Toy<R> {
    type Params = ToyParams;
    const NAME: &'static str = "toy";
    const POSE_NAMES: [&'static str; 2] = ["x", "y"];
    const JOINT_NAMES: [&'static str; 2] = ["q1", "q2"];
    const SENSORS: [SensorInfo; R] = [SensorInfo {
        name: "s",
        ratio: 2.0,
        resolution: 1e-6,
        weight: 1.0,
        unit: "m",
    }; R];

    fn nominal() -> ToyParams {
        ToyParams { a: 1.0 }
    }

    fn ikm(p: &ToyParams, x: &Vector2<f64>) -> Result<Vector2<f64>> {
        let q1 = ((x[0] + p.a).powi(2) + x[1].powi(2)) / 2.0;
        let q2 = ((x[0] - p.a).powi(2) + x[1].powi(2)) / 2.0;
        Ok(Vector2::new(q1, q2))
    }

    fn constraints(p: &ToyParams, x: &Vector2<f64>, q: &Vector2<f64>) -> Vector2<f64> {
        Self::ikm(p, x).unwrap_or_default() - q
    }

    fn constraint_jacobians(
        p: &ToyParams,
        x: &Vector2<f64>,
        _q: &Vector2<f64>,
    ) -> (Matrix2<f64>, Matrix2<f64>) {
        let jx = Matrix2::new(x[0] + p.a, x[1], x[0] - p.a, x[1]);
        (jx, Matrix2::identity())
    }

    fn rkm(_p: &ToyParams, x: &Vector2<f64>, _q: &Vector2<f64>) -> SVector<f64, R> {
        SVector::from_fn(|k, _| 2.0 * (x[0] + (k as f64 + 1.0) * x[1]))
    }

    fn sensor_jacobians(
        _p: &ToyParams,
        _x: &Vector2<f64>,
        _q: &Vector2<f64>,
    ) -> (SMatrix<f64, R, 2>, SMatrix<f64, R, 2>) {
        let hx = SMatrix::from_fn(|k, j| if j == 0 { 1.0 } else { k as f64 + 1.0 });
        (hx, SMatrix::zeros())
    }
}

/// The toy's nominal parameters, a regular pose and its IKM joints.
fn regular_pose() -> (ToyParams, Vector2<f64>, Vector2<f64>) {
    let p = Toy::<1>::nominal();
    let x = Vector2::new(0.2, 0.9);
    let q = Toy::<1>::ikm(&p, &x).unwrap();
    (p, x, q)
}

/// A pose on the base line `y = 0` (both legs collinear, `jx` loses rank) and its IKM
/// joints (the same for every sensor count).
fn base_line_pose() -> (ToyParams, Vector2<f64>, Vector2<f64>) {
    let p = Toy::<1>::nominal();
    let x = Vector2::new(0.3, 0.0);
    let q = Toy::<1>::ikm(&p, &x).unwrap();
    (p, x, q)
}

/// `evaluate` is `Singular` on the base line and reports a NaN pose as `"pose"`.
fn assert_singular_on_base_line_and_checks_pose<V: core::fmt::Debug + PartialEq>(
    evaluate: impl Fn(&ToyParams, &Vector2<f64>, &Vector2<f64>) -> Result<V>,
) {
    let (p, x, q) = base_line_pose();
    assert!(matches!(evaluate(&p, &x, &q), Err(Error::Singular { .. })));
    assert_eq!(
        evaluate(&p, &Vector2::new(f64::NAN, 1.0), &q),
        Err(Error::NonFinite { what: "pose" })
    );
}

#[test]
fn jacobians_invert_the_closure() {
    let (p, x, q) = regular_pose();
    let jac = Toy::<1>::jacobians(&p, &x, &q).unwrap();
    assert_abs_diff_eq!(jac.jx * jac.j, jac.jq, epsilon = 1e-14);
    // Finite-difference check of xdot = J qdot through the IKM.
    let dx = Vector2::new(1e-6, -2e-6);
    let dq = Toy::<1>::ikm(&p, &(x + dx)).unwrap() - q;
    assert_abs_diff_eq!(jac.j * dq, dx, epsilon = 1e-11);
}

#[test]
fn jacobians_singular_on_the_base_line() {
    assert_singular_on_base_line_and_checks_pose(Toy::<1>::jacobians);
    let (p, x, _) = base_line_pose();
    assert_eq!(
        Toy::<1>::jacobians(&p, &x, &Vector2::new(0.0, f64::INFINITY)),
        Err(Error::NonFinite { what: "joints" })
    );
}

#[test]
fn tej_one_sensor_uses_closed_form_and_matches_general() {
    let (p, x, q) = regular_pose();
    let h = Toy::<1>::sensor_jacobian(&p, &x, &q).unwrap();
    let t = Toy::<1>::tej(&p, &x, &q).unwrap();
    let (motor, sensor) = linalg::tej(&h, &SVector::<f64, 1>::new(1.0)).unwrap();
    assert_abs_diff_eq!(t.motor, motor, epsilon = 1e-13);
    assert_abs_diff_eq!(t.sensor, sensor, epsilon = 1e-13);
    // A consistent error (e_r = H e_q) passes through unchanged.
    let eq = Vector2::new(1e-3, -2e-3);
    assert_abs_diff_eq!(t.apply(&eq, &(h * eq)), eq, epsilon = 1e-15);
}

#[test]
fn kinematics_equals_jacobians_and_tej() {
    let (p, x, q) = regular_pose();
    let (jac, t) = Toy::<1>::kinematics(&p, &x, &q).unwrap();
    assert_eq!(jac, Toy::<1>::jacobians(&p, &x, &q).unwrap());
    assert_eq!(t, Toy::<1>::tej(&p, &x, &q).unwrap());
    let (q2, jac2, t2) = Toy::<1>::ikm_kinematics(&p, &x).unwrap();
    assert_eq!((q2, jac2, t2), (q, jac, t));
    let (jac0, t0) = Toy::<0>::kinematics(&p, &x, &q).unwrap();
    assert_eq!(jac0, jac);
    assert_eq!(t0, Tej::identity());
    // Errors in the order of jacobians, then tej.
    assert_singular_on_base_line_and_checks_pose(Toy::<1>::kinematics);
}

#[test]
fn tej_two_sensors() {
    let p = Toy::<2>::nominal();
    let x = Vector2::new(-0.1, 0.7);
    let q = Toy::<2>::ikm(&p, &x).unwrap();
    let h = Toy::<2>::sensor_jacobian(&p, &x, &q).unwrap();
    let t = Toy::<2>::tej(&p, &x, &q).unwrap();
    assert_abs_diff_eq!(t.motor + t.sensor * h, Matrix2::identity(), epsilon = 1e-13);
}

#[test]
fn tej_without_sensors_is_identity_even_when_singular() {
    let (p, x, q) = base_line_pose();
    let t = Toy::<0>::tej(&p, &x, &q).unwrap();
    assert_eq!(t, Tej::identity());
    assert_eq!(t.apply(&q, &SVector::zeros()), q);
    assert_eq!(
        Toy::<0>::tej(&p, &Vector2::new(f64::NAN, 0.0), &q),
        Err(Error::NonFinite { what: "pose" })
    );
}
