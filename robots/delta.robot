// Clavel's rotary Delta (3 translations), with the ABB IRB 360 geometry used by
// R. L. Williams II, "The Delta Parallel Robot: Kinematics Solutions", Ohio University,
// 2016 revision, www.ohio.edu/people/williar4/html/pdf/DeltaKin.pdf (see docs/robots.md).
//
// Frames and numbering follow Williams exactly:
// - base frame {B} at the centre of the base triangle, z up (the workspace is z < 0);
// - wB = sB / (2 sqrt 3) (base in-radius), uP = sP / sqrt 3 (platform circum-radius),
//   wP = sP / (2 sqrt 3) (platform in-radius);
// - arm i lies in the vertical plane through the base centre along the unit vector a_i at
//   alpha_i = -90 deg (arm 1, along -y), 30 deg (arm 2), 150 deg (arm 3). So
//   B_1 = (0, -wB, 0), B_2 = (sqrt3/2 wB, wB/2, 0), B_3 = (-sqrt3/2 wB, wB/2, 0), and the
//   platform points are P_1 = (0, -uP, 0), P_2 = (sP/2, wP, 0), P_3 = (-sP/2, wP, 0) in the
//   platform frame, i.e. P_i = uP a_i;
// - theta_i = 0 is a horizontal arm, theta_i > 0 turns the arm down:
//   L_i = L (cos theta_i a_i - sin theta_i ez), Williams' (0, -L c1, -L s1) for arm 1;
// - the joints are named theta1..theta3 = Williams' theta_1..theta_3.
// Williams' worked examples: (0, 0, -900) mm -> theta_i = -20.5 deg each;
// (300, 500, -1100) mm -> (theta_1, theta_2, theta_3) = (47.5, -11.6, 21.4) deg.
robot delta "Delta: Clavel's 3-dof translational parallel robot with rotary motors (ABB IRB 360 geometry)";

/// Centre of the travelling platform (z up, the workspace is below the base: z < 0).
/// Range: below the base, within upper arm + forearm reach (1768 mm from motors 164 mm off the
/// axis: within 1.2 m of it horizontally, the IRB 360's 1600 mm working diameter inside).
pose {
    x: length in -1.2 m .. 1.2 m;
    y: length in -1.2 m .. 1.2 m;
    z: length in -1.8 m .. 0 m;
}

/// Base triangle side sB (the motor axes lie on its sides).
param sB = 567 mm;
/// Platform triangle side sP.
param sP = 76 mm;
/// Upper arm length L_i (motor axis to elbow).
param L[3] = 524 mm;
/// Forearm (parallelogram) length l_i (elbow to platform).
param l[3] = 1244 mm;

// Williams' arm directions: arm 1 along -y, then counter-clockwise every 120 deg.
const alpha = [-90 deg, 30 deg, 150 deg];

let wB = sB / (2 * sqrt(3));     // base joint B_i at wB a_i
let uP = sP / sqrt(3);           // platform point P_i at uP a_i from the platform centre
let D = [x, y, z];               // platform centre

// Inertial data (docs/dynamics.md), orders of magnitude of an IRB 360-class robot: the
// forearms' mass lumped half at each end (elbow E_i and platform P_i), the arms as link
// inertias about the motor axes with their weight at mid-length.
gravity [0 m/s^2, 0 m/s^2, -9.81 m/s^2];
const m_forearm = 0.4 kg;
mass at D: 1.0 kg;                // travelling plate and tool

chain i in 1..3 {
    let a = [cos(alpha[i]), sin(alpha[i]), 0];   // arm direction at theta = 0
    let u = cross(ez, a);                        // motor (and elbow) axis
    let B = wB * a;                              // motor joint B_i
    // Motor encoders of 2^20 counts per turn, as the H4's in the simulation (pkm-sim
    // SensorModel::QUANTISED): a project choice, Williams gives no encoder.
    actuator theta revolute resolution 360 deg / 1048576;   // theta > 0 turns the arm down
    let arm = L[i] * (cos(theta) * a - sin(theta) * ez);
    let E = B + arm;                             // elbow
    let P = D + uP * a;                          // platform attachment P_i
    closure distance(E, P) = l[i];
    // Knee out (Williams' published solutions): the elbow lies outside the line from the
    // motor joint to the platform point, i.e. (arm x (P - E)) . u > 0.
    branch where dot(cross(arm, P - E), u) > 0;
    mass at E: m_forearm / 2;                    // lumped forearm: half at each end
    mass at P: m_forearm / 2;
    link inertia: 0.12 kg m^2 mass 1.2 kg at B + arm / 2;   // arm + motor rotor (reflected)
    friction viscous 0.05 N m s/rad coulomb 0.2 N m;

    /// Elbow encoder on arm 1 only: the angle of the parallelogram about the elbow axis u,
    /// from the upper arm to the forearm (0 when the forearm prolongs the arm).
    sensor elbow in 1 {
        measures atan2(dot(cross(arm, P - E), u), dot(arm, P - E));
        resolution 360 deg / 16384;
    }
}

// Williams' worked examples (published to 0.1 deg), checked at build time.
check ikm at [0 mm, 0 mm, -900 mm] = [-20.5 deg, -20.5 deg, -20.5 deg] within 0.05 deg;
check ikm at [300 mm, 500 mm, -1100 mm] = [47.5 deg, -11.6 deg, 21.4 deg] within 0.05 deg;
