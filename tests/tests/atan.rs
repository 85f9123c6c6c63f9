//! `atan` in a model file (the worked example of docs/architecture.md, "How to add an
//! operation"): lowered, emitted and differentiated like the other operations.
//!
//! A planar two-arm robot whose motor base is `px cos(atan(k))` from the centre, against the
//! same robot with that factor written as the number `0.8` (`cos(atan(0.75)) = 4 / 5`).

use nalgebra::Vector2;
use pkm::ParallelRobot;

pkm::parallel_robot!(
    mod tilted = inline "robot tilted;
pose { x: length; z: length; }
param L[2] = 400 mm;
param l = 200 mm;
/// The slope whose cosine scales the base.
param k = 0.75;
const px = [-150 mm, 150 mm];
chain i in 1..2 {
    let P = [px[i] * cos(atan(k)), 0 mm, 0 mm];
    actuator q revolute;
    let B = P + l * [cos(q), 0, -sin(q)];
    closure distance([x, 0 mm, z], B) = L[i];
    branch +;
}"
);

pkm::parallel_robot!(
    mod straight = inline "robot straight;
pose { x: length; z: length; }
param L[2] = 400 mm;
param l = 200 mm;
const px = [-150 mm, 150 mm];
chain i in 1..2 {
    let P = [px[i] * 0.8, 0 mm, 0 mm];
    actuator q revolute;
    let B = P + l * [cos(q), 0, -sin(q)];
    closure distance([x, 0 mm, z], B) = L[i];
    branch +;
}"
);

const POSES: [[f64; 2]; 4] = [[0.0, -0.45], [0.05, -0.4], [-0.08, -0.5], [0.1, -0.35]];

#[test]
fn atan_in_the_geometry_gives_the_written_out_robot() {
    let (pt, ps) = (tilted::Robot::nominal(), straight::Robot::nominal());
    for x in POSES.map(Vector2::from) {
        let qt = tilted::Robot::ikm(&pt, &x).expect("reachable");
        let qs = straight::Robot::ikm(&ps, &x).expect("reachable");
        assert!((qt - qs).amax() < 1e-14, "{qt} against {qs}");
    }
}

/// The motors' sensitivity to `k` through the generated `df/dk` (the derivative rule of
/// `atan`) against central differences of the IKM.
#[test]
fn the_parameter_jacobian_differentiates_atan() {
    let p = tilted::Robot::nominal();
    let k = tilted::PARAM_NAMES
        .iter()
        .position(|n| *n == "k")
        .expect("slot k");
    for x in POSES.map(Vector2::from) {
        let q = tilted::Robot::ikm(&p, &x).expect("reachable");
        let pose = tilted::Pose::from_vector(&x);
        let joints = tilted::Joints::from_vector(&q);
        let (dfdp, _) = tilted::param_jacobians(&p, &pose, &joints);
        let jac = tilted::jacobians(&p, &pose, &joints).expect("regular");
        // f(x, q, p) = 0 at fixed x: dq/dk = -(df/dq)^-1 df/dk, and `jq` is -df/dq (so that
        // xdot = jx^-1 jq qdot).
        let jq_inv = jac.jq.try_inverse().expect("J_q invertible");
        let analytic = jq_inv * dfdp.column(k);
        let h = 1e-6;
        let at = |dk: f64| {
            let mut pk = p;
            pk.k += dk;
            tilted::Robot::ikm(&pk, &x).expect("reachable")
        };
        let numeric = (at(h) - at(-h)) / (2.0 * h);
        let err = (analytic - numeric).amax();
        assert!(
            err < 1e-7 * numeric.amax().max(1.0),
            "{analytic} against {numeric}"
        );
        assert!(numeric.amax() > 1e-3, "k must move the motors");
    }
}
