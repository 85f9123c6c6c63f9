// Helical Delta: a translational Delta whose three cranks ride on lead screws. Each motor
// turns a nut on a vertical screw; the nut carries a crank, so the crank's end both swings
// about the screw and climbs it (a helical joint: 40 mm of lead per turn). A rod joins each
// crank end to the effector. The crank end at joint q is
//     B_i = R a_i + r (cos q a_i + sin q u_i) + lead q / (360 deg) ez,
// so the closure |B_i - P_i| = rod mixes q with cos q and sin q: it has no closed form, and
// the IKM solves each chain numerically inside the joint's declared range (the highest root:
// `branch +`). The geometry is a project's test case, not a commercial machine.
robot helical_delta "Helical Delta: 3-dof translational parallel robot whose cranks ride on lead screws (no closed-form IKM)";

/// Effector centre (z up; the effector hangs below the screws' nuts).
/// Range: a box around the test workspace (a cylinder of 30 mm radius, z from -280 mm to
/// -240 mm, where every chain has two roots in its range).
pose {
    x: length in -100 mm .. 100 mm;
    y: length in -100 mm .. 100 mm;
    z: length in -400 mm .. -150 mm;
}

/// Angle of screw i about z, from +x.
const alpha = [90 deg, 210 deg, 330 deg];
/// Distance of screw i from the axis.
param R[3] = 200 mm;
/// Crank radius i (screw axis to rod joint).
param r[3] = 100 mm;
/// Lead of screw i (rise per turn of the nut).
param lead[3] = 40 mm;
/// Rod length i.
param rod[3] = 320 mm;
/// Effector radius (centre to rod joint).
param e = 40 mm;

let D = [x, y, z];

// Inertial data (docs/dynamics.md), orders of magnitude of a small machine: the effector, the
// rods lumped half at each end, the nut and crank as a link inertia about the screw (its climb,
// 6.4 mm per rad, adds m h^2 = 2e-5 kg m^2, inside the figure) with its weight at the crank end.
gravity [0 m/s^2, 0 m/s^2, -9.81 m/s^2];
const m_rod = 0.05 kg;
mass at D: 0.3 kg;

chain i in 1..3 {
    let a = [cos(alpha[i]), sin(alpha[i]), 0];   // radial direction of screw i
    let u = cross(ez, a);                        // tangential direction
    // A 16-bit encoder per motor.
    actuator q revolute in -170 deg .. 170 deg resolution 360 deg / 65536;
    let B = R[i] * a + r[i] * (cos(q) * a + sin(q) * u) + lead[i] * q / (360 deg) * ez;
    let P = D + e * a;
    closure distance(B, P) = rod[i];
    branch +;                                    // the highest root of the range
    mass at B: m_rod / 2;                        // lumped rod: half at each end
    mass at P: m_rod / 2;
    link inertia: 0.004 kg m^2 mass 0.4 kg at B;  // nut + crank about the screw axis
    friction viscous 0.02 N m s/rad;
}

/// Draw-wire encoder from the base centre to the effector centre.
sensor wire {
    measures distance(D, [0 mm, 0 mm, 0 mm]);
    resolution 0.01 mm;
}
