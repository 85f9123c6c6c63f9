// 6-6 Gough-Stewart platform (hexapod) with prismatic legs: the joint of leg i is its length,
// the distance from its base joint b_i to its platform joint p_i.
//
// Symmetric geometry (a mid-size motion / positioning hexapod):
// - base joints on a circle of radius 500 mm, in pairs centred on 0, 120 and 240 deg, 20 deg
//   apart: at 350, 10, 110, 130, 230 and 250 deg;
// - platform joints on a circle of radius 300 mm, in pairs centred on 60, 180 and 300 deg,
//   20 deg apart: at 310, 50, 70, 170, 190 and 290 deg;
// - leg i joins base joint i to platform joint i, so each base pair feeds the two
//   neighbouring platform pairs and the legs alternate in inclination;
// - base joints at z = 0 and platform joints in the platform plane; home pose
//   (0, 0, 700 mm, 0, 0, 0), where every leg is about 775 mm long.
// Orientation: R = rot_z(yaw) * rot_y(pitch) * rot_x(roll) (roll about x first, then pitch
// about y, then yaw about z, all about fixed axes), platform point = t + R p_i.
robot gough_stewart "Gough-Stewart: 6-dof hexapod with six prismatic legs (6-6, symmetric)";

/// Platform pose: centre t = (x, y, z) of the platform joint circle and the fixed-axis
/// angles roll (x), pitch (y), yaw (z), R = rot_z(yaw) rot_y(pitch) rot_x(roll).
/// Ranges: the platform above the base, within the 1050 mm legs, and tilted or turned by at
/// most 45 deg (beyond it the legs cross and the joints leave their cones).
pose {
    x: length;
    y: length;
    z: length in 0 m .. 1.05 m;
    roll: angle in -45 deg .. 45 deg;
    pitch: angle in -45 deg .. 45 deg;
    yaw: angle in -45 deg .. 45 deg;
}

// The joint coordinates are parameters, so that a calibration reaches each of them. Their
// nominal values are the symmetric geometry above, written out: b_i = 500 mm (cos a_i,
// sin a_i, 0) with a_i = 350, 10, 110, 130, 230, 250 deg, and p_i = 300 mm (cos c_i, sin c_i, 0)
// with c_i = 310, 50, 70, 170, 190, 290 deg, each coordinate the f64 that the model computed
// before (0.5 and 0.3 times the f64 cosine and sine of the angle in rad, deg = pi / 180),
// printed with the shortest representation that reads back as the same f64.
// Tolerances: every joint coordinate and leg offset off by up to 1 mm. The range is this
// project's choice for its simulations: the paper's simulation ranges (section 4 of Marquet et
// al., ICRA 2002) are for H4 (robots/h4.robot). pkm-sim draws the real robot's errors in them;
// calibration reads them as priors (docs/calibration.md).

/// Base joint b_i, in the base frame.
param b[6] = [
    [0.492403876506104 m,    -0.0868240888334652 m,  0 m],   // 350 deg
    [0.492403876506104 m,    0.08682408883346517 m,  0 m],   // 10 deg
    [-0.17101007166283436 m, 0.4698463103929542 m,   0 m],   // 110 deg
    [-0.3213938048432697 m,  0.383022221559489 m,    0 m],   // 130 deg
    [-0.32139380484326974 m, -0.38302222155948895 m, 0 m],   // 230 deg
    [-0.17101007166283427 m, -0.4698463103929542 m,  0 m]    // 250 deg
] tolerance 1 mm;
/// Platform joint p_i, in the platform frame.
param p[6] = [
    [0.19283628290596178 m, -0.22981333293569342 m, 0 m],   // 310 deg
    [0.1928362829059618 m,  0.2298133329356934 m,   0 m],   // 50 deg
    [0.10260604299770064 m, 0.2819077862357725 m,   0 m],   // 70 deg
    [-0.2954423259036624 m, 0.05209445330007908 m,  0 m],   // 170 deg
    [-0.2954423259036624 m, -0.05209445330007914 m, 0 m],   // 190 deg
    [0.1026060429977007 m,  -0.2819077862357725 m,  0 m]    // 290 deg
] tolerance 1 mm;
/// Leg length offset: the leg's length between its joints is its joint value plus this
/// (the encoder's zero).
param l0[6] = 0 mm tolerance 1 mm;

body platform = frame([x, y, z], rot_z(yaw) * rot_y(pitch) * rot_x(roll));

// Inertial data (docs/dynamics.md): the platform a rigid body (centre of mass above its joint
// plane), each leg's moving tube lumped at its platform joint, the screws as the actuators'
// moving mass.
gravity [0 m/s^2, 0 m/s^2, -9.81 m/s^2];
mass platform: 12 kg at [0 mm, 0 mm, 40 mm] inertia [0.35 kg m^2, 0.35 kg m^2, 0.6 kg m^2, 0.01 kg m^2, 0 kg m^2, 0 kg m^2];

chain i in 1..6 {
    // Linear leg encoders of 1 um, those of its simulated calibration (docs/calibration.md).
    actuator leg prismatic in 550 mm .. 1050 mm resolution 1 um;             // leg length, 500 mm stroke
    let top = platform * p[i];                                               // platform joint
    closure distance(top, b[i]) = leg + l0[i];
    branch max;                                                              // the positive length
    mass at top: 1.5 kg;                                                     // moving leg tube
    link inertia: 2 kg;                                                      // screw + rotor, reflected
    friction viscous 40 N s/m coulomb 5 N;
}

/// Seventh, unactuated leg with a linear encoder (a telemeter), from the base centre to a
/// platform point off its centre.
sensor leg7 {
    measures distance(platform * [0 mm, 100 mm, 0 mm], [0 mm, 0 mm, 0 mm]);
    resolution 1 um;
}

/// Eighth instrumented leg, from a base point outside the joint circle to the platform
/// rim (300 mm from its centre, on x): with two sensors the TEJ takes its general (non rank-one) form.
sensor leg8 {
    measures distance(platform * [300 mm, 0 mm, 0 mm], [700 mm, 200 mm, 0 mm]);
    resolution 1 um;
}
