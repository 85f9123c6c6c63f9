// H4 parallel robot (Pierrot, Company), as used by Marquet, Company, Krut and Pierrot,
// "Enhancing Parallel Robots Accuracy with Redundant Sensors", ICRA 2002.
// Geometry, numbering and sign conventions: docs/h4.md (sections 2 and 3.2).
robot h4 "H4: 4-dof (3T-1R) parallel robot with an articulated nacelle and a x4 gripper amplification";

/// Nacelle pose: the centre D of the bar C1-C2 and its yaw theta about z (z up, workspace z < 0).
/// Ranges: the nacelle hangs below the motor plane, within arm + forearm reach (850 mm from
/// motors 200-260 mm off the axis, so within 600 mm of it horizontally), and turns at most
/// +-45 deg, the +-180 deg of tool rotation of docs/h4.md section 2.4.
pose {
    x: length in -600 mm .. 600 mm;
    y: length in -600 mm .. 600 mm;
    z: length in -1 m .. 0 m;
    theta: angle in -45 deg .. 45 deg;
}

// Tolerances: the paper's simulation ranges of the geometric errors (section 4 of Marquet et
// al., ICRA 2002), per chain; none on h. The paper calls the 550 mm parallelograms L_i "arms"
// and the 300 mm motor links l_i "fore arms" (docs/h4.md section 2.7, item 7). pkm-sim draws
// the real robot's errors in them; calibration reads them as priors (docs/calibration.md).
/// Arm length l_i: the motor-driven link P_i -> B_i.
param l[4] = 300 mm tolerance -0.4 mm .. 0.6 mm;
/// Forearm length L_i: the parallelogram A_i -> B_i.
param L[4] = 550 mm tolerance -3 mm .. 10 mm;
/// Motor radius R_i: distance of motor i from the z axis along a_i (R_1,2 = R + h, R_3,4 = R).
param R[4] = [260 mm, 260 mm, 200 mm, 200 mm] tolerance 0.5 mm;
/// Pivot-to-attachment distance d_i: from C_k to A_i along a_i.
param d[4] = 50 mm tolerance 0.1 mm;
/// Nacelle half-length h: from D to C1 and to C2.
param h = 60 mm;

// Structural constants, folded at compile time: motor placement angles alpha_i and axial
// offsets s_i of the motors along their axes (docs/h4.md 2.1, 2.2).
const alpha = [0 deg, 180 deg, 270 deg, 270 deg];
const s = [0 mm, 0 mm, 60 mm, -60 mm];

// The articulated nacelle: a bar of yaw theta, and two lateral parts pivoted on it about
// vertical axes at C1 = D + h (cos theta, sin theta, 0) and C2 = D - h (cos theta, sin theta, 0).
// The parallelograms keep the lateral parts level, so each pivot turns by -theta on the bar.
body bar = frame([x, y, z], rot_z(theta));
body side1 = pivot(bar, [h, 0 mm, 0 mm], ez, -theta);
body side2 = pivot(bar, [-h, 0 mm, 0 mm], ez, -theta);
// Chains {1, 3} are carried by the part at C1, chains {2, 4} by the part at C2.
let carrier = [side1, side2, side1, side2];

// Inertial data (docs/dynamics.md), the placeholder figures of docs/h4.md section 5: each
// forearm's mass is lumped half at each end (A_i and B_i), its rotation neglected; the lateral
// parts are point masses at their pivots (they do not turn: the parallelograms keep them level);
// the bar is a rod of length 2h; the tool turns 4 theta through the amplification.
gravity [0 m/s^2, 0 m/s^2, -9.81 m/s^2];
const m_forearm = 0.15 kg;
const m_side = 0.10 kg;
const m_bar = 0.15 kg;
body tool = frame([x, y, z], rot_z(4 * theta));
mass bar: m_bar at [0 mm, 0 mm, 0 mm] inertia [0 kg m^2, m_bar * (2 * h)^2 / 12, m_bar * (2 * h)^2 / 12];
mass side1: m_side at [0 mm, 0 mm, 0 mm];
mass side2: m_side at [0 mm, 0 mm, 0 mm];
mass tool: 0 kg at [0 mm, 0 mm, 0 mm] inertia [0 kg m^2, 0 kg m^2, 2e-5 kg m^2];

chain i in 1..4 {
    let a = [cos(alpha[i]), sin(alpha[i]), 0];   // arm direction at q = 0
    let u = cross(ez, a);                        // motor axis u_i (a_i = u_i x ez)
    let P = R[i] * a + s[i] * u;                 // motor centre P_i
    // Motor encoders of 2^20 counts per turn: the simulation's (pkm-sim SensorModel::QUANTISED).
    actuator q revolute resolution 360 deg / 1048576;   // q > 0 turns the arm down
    let B = P + l[i] * (cos(q) * a - sin(q) * ez);
    let A = carrier[i] * (d[i] * a);             // attachment A_i = C_k + d_i a_i
    closure distance(A, B) = L[i];
    branch where dot(cross(B - P, A - P), u) > 0;   // knee out: (p_i x w_i) . u_i > 0
    mass at A: m_forearm / 2;                    // lumped forearm: half at each end
    mass at B: m_forearm / 2;
    // Arm + motor about the motor axis; the arm's 0.3 kg weighs at its middle.
    link inertia: 0.02 kg m^2 mass 0.3 kg at P + l[i] / 2 * (cos(q) * a - sin(q) * ez);
    friction viscous 0.01 N m s/rad;
}

// Reference values of docs/h4.md section 3.3 (independent implementation), checked at build
// time: home, x_i and x_f.
check ikm at [0 mm, 0 mm, -400 mm, 0 deg] = [13.8347 deg, 13.8347 deg, 13.8347 deg, 13.8347 deg] within 0.0001 deg;
check ikm at [0 mm, 0 mm, -500 mm, 0 deg] = [27.7434 deg, 27.7434 deg, 27.7434 deg, 27.7434 deg] within 0.0001 deg;
check ikm at [100 mm, -100 mm, -400 mm, 0.2 rad] = [-2.7317 deg, 36.8090 deg, -0.4184 deg, -4.3074 deg] within 0.0001 deg;

/// Gripper encoder: 14 400 counts per revolution on the tool axis, which turns 4 theta
/// through the nacelle's amplification.
sensor gripper {
    measures theta;
    ratio 4;
    resolution 360 deg / 14400;
}
