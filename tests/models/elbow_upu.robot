// The 3-UPU of three_upu.robot with each leg's length made by an actuated elbow instead of a
// prismatic joint: two links of lengths a and b meet at a revolute joint q (q = 0 stretched
// out), so the leg's length is sqrt(a^2 + b^2 + 2 a b cos q), written as it is. The compiler
// closes the chain as |P - B|^2 = a^2 + b^2 + 2 a b cos q, linear in cos q, and solves it in
// closed form (tests/tests/sqrt_closure.rs).
robot elbow_upu "3-UPU with elbow-actuated legs";

/// Platform centre, z up.
pose {
    x: length;
    y: length;
    z: length in 100 mm .. 900 mm;
}

/// Base joint B_i at radius rb, at 90, 210 and 330 deg.
param rb = 300 mm;
/// Platform joint P_i at radius rp from the platform centre, same angles.
param rp = 120 mm;
/// The two links of each leg.
param a[3] = 400 mm;
param b[3] = [350 mm, 360 mm, 340 mm];

const angle = [90 deg, 210 deg, 330 deg];

chain i in 1..3 {
    let u = [cos(angle[i]), sin(angle[i]), 0];
    let B = rb * u;
    let P = [x, y, z] + rp * u;
    actuator q revolute;
    closure distance(P, B) = sqrt(a[i]^2 + b[i]^2 + 2 * a[i] * b[i] * cos(q));
    branch -;                                     // the elbow bent one way: q in [0, pi]
}
