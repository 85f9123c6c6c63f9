// 3-PRS head with parasitic motion: three vertical actuated slides on a base circle, each with
// a revolute joint whose axis is tangent to the circle, a link of length l and a spherical
// joint at the platform. The platform has three degrees of freedom, chosen as the pose: its
// height z and two tilts (alpha about x, then beta about y). Its other three coordinates, x,
// y and the rotation psi about the platform's normal, are not free: each revolute joint keeps
// its link, hence its platform joint C_i, in the vertical plane through the slide and the
// centre, `dot(C_i, t_i) = 0` with t_i the joint's axis. They are declared as dependent
// coordinates, which the compiler solves from those three equations (numerically, with
// their derivatives by implicit differentiation) and gives with the pose. The geometry is
// one chosen by the project (base circle 250 mm, platform circle 100 mm, links 300 mm); leg
// 1's revolute joint carries the redundant encoder.
robot three_prs "3-PRS head: z and two tilts, with parasitic x, y and psi as dependent coordinates";

/// Platform height and tilts (the independent coordinates).
pose {
    z: length in -100 mm .. 100 mm;
    alpha: angle in -25 deg .. 25 deg;
    beta: angle in -25 deg .. 25 deg;
}

/// The parasitic motion: what the revolute joints leave the platform.
depends {
    x: length in -30 mm .. 30 mm;
    y: length in -30 mm .. 30 mm;
    psi: angle in -20 deg .. 20 deg;
}

/// Angle of leg i's slide about z, from +x.
const theta = [90 deg, 210 deg, 330 deg];
/// Base circle radius (axis to slide i).
param Rb[3] = 250 mm tolerance 0.1 mm;
/// Platform circle radius (platform centre to spherical joint C_i).
param Rp[3] = 100 mm tolerance 0.1 mm;
/// Link length (revolute joint to spherical joint).
param l[3] = 300 mm tolerance 0.1 mm;

body platform = frame([x, y, z], rot_x(alpha) * rot_y(beta) * rot_z(psi));

gravity [0 m/s^2, 0 m/s^2, -9.81 m/s^2];
mass platform: 2 kg at [0 m, 0 m, 0 m] inertia [0.005 kg m^2, 0.005 kg m^2, 0.01 kg m^2];

chain i in 1..3 {
    let u = [cos(theta[i]), sin(theta[i]), 0];     // radial direction of leg i
    let t = [-sin(theta[i]), cos(theta[i]), 0];    // its revolute joint's axis
    let C = platform * (Rp[i] * u);                // spherical joint on the platform
    // The revolute joint keeps C_i in the plane of the slide and the centre.
    constraint dot(C, t) = 0 m;
    // Slide height above the base plane, a linear motor with a 1 um scale.
    actuator q prismatic in 0 mm .. 600 mm resolution 1 um;
    let A = Rb[i] * u + q * ez;                    // revolute joint on the slide
    closure distance(A, C) = l[i];
    branch max;                                    // the slide above the platform joint
    link inertia: 1.5 kg;
    friction viscous 10 N s/m;
    /// Encoder on leg 1's revolute joint: the angle of the link (from C_1 up to the slide)
    /// from the vertical, positive outwards.
    sensor knee in 1 {
        measures atan2(dot(A - C, u), dot(A - C, ez));
        resolution 360 deg / 65536;
    }
}

check ikm at [0 mm, 0 deg, 0 deg] = [259.8076 mm, 259.8076 mm, 259.8076 mm] within 0.001 mm;
