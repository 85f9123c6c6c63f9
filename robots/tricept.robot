// Tricept-like robot: three actuated UPS legs from a fixed triangle to a platform, and a passive
// centre leg that constrains the platform to three degrees of freedom: a universal joint at
// the base centre (angles a about x, then b about y), a passive slide s along the leg, and the
// platform rigidly fixed to the leg's end, so the platform turns with the leg. The pose is the
// platform centre; the passive leg's a, b and s follow from it (the compiler solves its
// three equations numerically and differentiates them implicitly), and the platform's
// orientation, rot_x(a) rot_y(b), depends on the pose although every pose coordinate is a
// length. The geometry is one chosen by the project (base circle 400 mm, platform circle
// 150 mm), a scaled-down Tricept; the centre leg carries a linear scale (the redundant sensor).
robot tricept "Tricept-like 3-UPS + passive UP leg: 3-dof platform position, orientation from the passive leg";

/// Platform centre (the end of the passive leg), base frame at the universal joint, z up.
pose {
    x: length in -200 mm .. 200 mm;
    y: length in -200 mm .. 200 mm;
    z: length in 600 mm .. 1000 mm;
}

/// The passive centre leg: universal joint angles (the joint's limits) and slide.
passive a: angle in -15 deg .. 15 deg;
passive b: angle in -15 deg .. 15 deg;
passive s: length in 400 mm .. 1300 mm;

/// The leg ends at the platform centre: three equations for a, b, s.
constraint rot_x(a) * rot_y(b) * [0 m, 0 m, s] = [x, y, z];

/// The platform is welded to the leg's end.
body platform = frame([x, y, z], rot_x(a) * rot_y(b));

/// Angle of leg i's base joint about z, from +x.
const beta = [90 deg, 210 deg, 330 deg];
/// Base circle radius (axis to base joint A_i).
param Rb[3] = 400 mm tolerance 0.2 mm;
/// Platform circle radius (platform centre to joint B_i).
param Rp[3] = 150 mm tolerance 0.2 mm;

gravity [0 m/s^2, 0 m/s^2, -9.81 m/s^2];
mass platform: 4 kg at [0 m, 0 m, 0 m] inertia [0.03 kg m^2, 0.03 kg m^2, 0.05 kg m^2];

chain i in 1..3 {
    let A = Rb[i] * [cos(beta[i]), sin(beta[i]), 0];
    let B = platform * (Rp[i] * [cos(beta[i]), sin(beta[i]), 0]);
    // Leg length from A_i to B_i, a linear motor with a 1 um scale.
    actuator q prismatic in 500 mm .. 1400 mm resolution 1 um;
    closure distance(A, B) = q;
    branch max;
    link inertia: 2 kg;
    friction viscous 20 N s/m;
}

/// The centre leg's linear scale: its length s.
sensor centre_leg {
    measures s;
    resolution 1 um;
}

check ikm at [0 mm, 0 mm, 800 mm] = [838.1527 mm, 838.1527 mm, 838.1527 mm] within 0.001 mm;
