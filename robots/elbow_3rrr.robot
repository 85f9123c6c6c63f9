// Elbow-actuated planar 3-RRR: three legs from a fixed triangle to a moving one, each a passive
// pivot at the base A_i, a link l1, the **actuated** elbow, a link l2 and a passive pivot at the
// platform C_i. Written directly, as a user would: the elbow angle q (0 when the two links are
// aligned) fixes the distance from A_i to C_i by the law of cosines,
//     |A_i C_i| = sqrt(l1^2 + l2^2 + 2 l1 l2 cos q),
// and the compiler squares the closure back to a form linear in cos q and solves it in closed
// form (the root q > 0, the elbow turned counter-clockwise, stated as `branch where q > 0`). The geometry is a
// symmetric one chosen by the project (base circle 300 mm, platform circle 100 mm turned
// 60 deg, links 180 and 220 mm); the passive base pivot of leg 1 carries the redundant encoder.
robot elbow_3rrr "Elbow-actuated planar 3-RRR: 3-dof (x, y, phi) parallel robot, motors at the elbows";

/// Platform centre and orientation in the plane of the robot (z = 0).
/// Range: the reach of the legs around the centre (each leg spans 0 to 400 mm).
pose {
    x: length in -150 mm .. 150 mm;
    y: length in -150 mm .. 150 mm;
    phi: angle in -60 deg .. 60 deg;
}

/// Angle of leg i's base pivot about z, from +x.
const beta = [90 deg, 210 deg, 330 deg];
/// Platform pivot i lies gamma further round (at phi = 0): the three legs' lines then miss the
/// centre (concurrent lines, as with gamma = 0 at the centre pose, are a parallel singularity).
const gamma = 60 deg;
/// Base circle radius (axis to base pivot A_i).
param Rb[3] = 300 mm;
/// Platform circle radius (platform centre to pivot C_i).
param Rp = 100 mm;
/// Proximal link length (base pivot to elbow).
param l1[3] = 180 mm;
/// Distal link length (elbow to platform pivot). Unequal to l1: with equal links their
/// difference would enter the closure only at second order (l1^2 + l2^2 and l1 l2 are both
/// stationary along dl1 = -dl2 there), and a calibration could not tell them apart.
param l2[3] = 220 mm;

body platform = frame([x, y, 0 m], rot_z(phi));

// Inertial data (docs/dynamics.md), orders of magnitude of a small planar robot: the platform,
// the links lumped at their ends (the distal link half at the elbow's side, half at C_i).
gravity [0 m/s^2, 0 m/s^2, -9.81 m/s^2];
mass at [x, y, 0 m]: 0.5 kg;

chain i in 1..3 {
    let A = Rb[i] * [cos(beta[i]), sin(beta[i]), 0];                   // base pivot (passive)
    let C = platform * (Rp * [cos(beta[i] + gamma), sin(beta[i] + gamma), 0]);   // platform pivot
    // Elbow motor, a 16-bit encoder.
    actuator q revolute in 10 deg .. 170 deg resolution 360 deg / 65536;
    closure distance(A, C) = sqrt(l1[i]^2 + l2[i]^2 + 2 * l1[i] * l2[i] * cos(q));
    branch where q > 0 deg;                              // the elbow turned counter-clockwise
    mass at C: 0.1 kg;                                   // half the distal link and the pivot
    link inertia: 0.004 kg m^2 mass 0.3 kg at A;         // proximal link and elbow motor
    friction viscous 0.01 N m s/rad;
}

// Leg 1's pivots, for its base encoder.
let A1 = Rb[1] * [cos(beta[1]), sin(beta[1]), 0];
let C1 = platform * (Rp * [cos(beta[1] + gamma), sin(beta[1] + gamma), 0]);
let d1 = distance(A1, C1);

/// Encoder on the passive base pivot of leg 1: the angle of link 1 from +x. The link lies at
/// the interior angle acos((l1^2 + d^2 - l2^2) / (2 l1 d)) clockwise of A_1 C_1 (d = |A_1 C_1|;
/// the elbow turned counter-clockwise).
sensor base_pivot {
    measures atan2(dot(C1 - A1, ey), dot(C1 - A1, ex)) - acos((l1[1]^2 + d1^2 - l2[1]^2) / (2 * l1[1] * d1));
    resolution 360 deg / 65536;
}
