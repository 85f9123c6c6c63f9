// Tsai's translational 3-UPU (L.-W. Tsai, "Kinematics of a three-dof platform with three
// extensible limbs", Recent Advances in Robot Kinematics, 1996): three legs of variable length
// from universal joints B_i on the base to universal joints P_i on the platform, the
// universal joints' axes arranged so that the platform only translates. The joint is the leg
// length, so its closure is the sphere |x + p_i - b_i| = q_i: a second translational family
// for the closed-form FKM (tests/tests/closed_form_fkm.rs), beside the rotary and linear
// Deltas, whose joint is not in the closure's length.
robot three_upu "3-UPU: Tsai's 3-dof translational platform on three prismatic legs";

/// Platform centre, z up; the platform stays above the base.
pose {
    x: length;
    y: length;
    z: length in 100 mm .. 900 mm;
}

/// Base joint B_i at radius rb, at 90, 210 and 330 deg.
param rb = 300 mm;
/// Platform joint P_i at radius rp from the platform centre, same angles.
param rp = 120 mm;
/// Base joint height of each leg (a slightly uneven base, so no symmetry hides an error).
param hb[3] = [0 mm, 10 mm, -5 mm];

const angle = [90 deg, 210 deg, 330 deg];

chain i in 1..3 {
    let u = [cos(angle[i]), sin(angle[i]), 0];
    let B = rb * u + hb[i] * ez;
    let P = [x, y, z] + rp * u;
    actuator q prismatic in 150 mm .. 1200 mm;   // leg length
    closure distance(P, B) = q;
    branch max;                                   // the positive length
}
