// A planar 3-dof stage (x, y, phi) driven through general closures rather than distances: two
// flat pushers, each a plane moved along its normal n_i by a linear motor, with a platform
// ball C_i held on it (a point on a moving plane: `dot(C_i - O_i, n_i) = q_i`), and a lever
// turning about a fixed pivot O_3 whose slot holds the platform pin C_3 (a point on a turning
// line: `dot(C_3 - O_3, [-sin q, cos q, 0]) = 0`). The compiler recognises both shapes: the
// pushers are linear in q, the lever a cos q + b sin q = 0, its root chosen by where the pin
// lies along the lever (tests/tests/constraints.rs).
robot planar_pushers "Planar stage: two flat pushers and a slotted lever (point-on-plane and point-on-line closures)";

pose {
    x: length in -50 mm .. 50 mm;
    y: length in -50 mm .. 50 mm;
    phi: angle in -20 deg .. 20 deg;
}

/// Ball and pin positions on the platform (the balls off the pushers' axes, so that they
/// feel the rotation at first order).
param c[3] = [[100 mm, 50 mm, 0 mm], [-50 mm, 100 mm, 0 mm], [-80 mm, -60 mm, 0 mm]];
/// Each pusher's face at q = 0 passes through O_i.
param O[2] = [[0 mm, 0 mm, 0 mm], [0 mm, 0 mm, 0 mm]];
/// The lever's pivot O_3.
param hinge = [-80 mm, -360 mm, 0 mm];

/// Pusher normals (unit): along x and along y.
const n = [[1, 0, 0], [0, 1, 0]];

body platform = frame([x, y, 0 m], rot_z(phi));

chain i in 1..2 {
    let C = platform * c[i];
    // The pusher's face, moved along n_i by q.
    actuator q prismatic in -200 mm .. 200 mm;
    closure dot(C - O[i], n[i]) = q;
    branch max;
}

chain 3 {
    let C = platform * c[3];
    // The lever's angle from +x (upright at 90 deg); its slot holds the pin, which then fixes
    // x with the first pusher: their difference fixes the rotation.
    actuator q revolute in 30 deg .. 150 deg;
    closure dot(C - hinge, [-sin(q), cos(q), 0]) = 0 m;
    branch where dot(C - hinge, [cos(q), sin(q), 0]) > 0 m;   // the pin ahead of the pivot
}

/// The platform's angle, read by an encoder on a passive reference arm.
sensor angle { measures phi; resolution 0.001 deg; }
