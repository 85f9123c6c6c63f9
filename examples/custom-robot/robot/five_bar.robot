// A planar five-bar (2-dof) parallel robot: two motors on the base line y = 0, each turning a
// proximal link; the two distal links meet at the end effector E = (x, y). A pick-and-place
// or plotting mechanism; here the example model of the `custom-robot` crate.
//
// Motor i sits at s_i d ex with s = (-1, +1) (chain 1 on the left, chain 2 on the right).
// Its arm points outward (along s_i ex) at q_i = 0 and turns up (towards +y) for q_i > 0,
// so the two chains are mirror images and one branch describes both: `branch +` is the
// "elbows out" working mode (each elbow outside the line from its motor to E).
robot five_bar "Five-bar: planar 2-dof parallel robot with two base motors";

/// End-effector position in the plane of the mechanism.
pose {
    x: length;
    y: length;
}

/// Half the distance between the two motors.
param d = 60 mm;
/// Proximal (motor) link length of chain i.
param l1[2] = 100 mm;
/// Distal link length of chain i.
param l2[2] = 160 mm;

const side = [-1, 1];

let E = [x, y, 0 mm];

chain i in 1..2 {
    let a = side[i] * ex;                          // arm direction at q = 0 (outward)
    let M = d * a;                                 // motor axis (along ez) on the base line
    actuator q revolute;                           // q > 0 turns the arm up (towards +y)
    let elbow = M + l1[i] * (cos(q) * a + sin(q) * ey);
    closure distance(elbow, E) = l2[i];
    branch +;                                      // elbows out
}

/// A laser telemeter on the base, 50 mm below the motor line, aimed at the end effector:
/// one redundant measurement for the TEJ.
sensor range {
    measures distance(E, [0 mm, -50 mm, 0 mm]);
    resolution 0.01 mm;
}
