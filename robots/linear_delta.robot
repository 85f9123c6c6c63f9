// Linear delta (the 3D-printer kinematics of Kossel-style machines, as in Klipper and Marlin):
// three vertical rails, one carriage per rail, each carriage joined to the effector by a pair
// of parallel diagonal rods. Geometry of a Kossel Mini class printer: delta radius 105 mm,
// diagonal rod 215 mm, towers at 210 deg (A / X), 330 deg (B / Y) and 90 deg (C / Z).
//
// The delta radius is the horizontal distance from a tower's rod joints to the effector's
// rod joints when the nozzle is on the axis (the rail offset minus the effector and carriage
// offsets), so the effector reduces to one point: the nozzle (x, y, z). The joint q_i is the
// height of carriage i in the same z, so q_i = z + sqrt(rod_i^2 - dx_i^2 - dy_i^2): Klipper's
// stepper position, and the larger root (`branch max`: carriage above the effector).
// Tower angles, radii and rods are per-tower parameters, the set a delta calibration fits.
robot linear_delta "Linear delta: 3-dof translational parallel robot on three vertical prismatic rails (3D-printer kinematics)";

/// Nozzle position (z up, z = 0 on the bed).
/// Range: on or above the bed, up to the 300 mm build height of a Kossel Mini class printer,
/// within 200 mm of the axis (the rods reach 215 mm from towers 105 mm off it).
pose {
    x: length in -200 mm .. 200 mm;
    y: length in -200 mm .. 200 mm;
    z: length in 0 mm .. 300 mm;
}

/// Angle of tower i about z, from +x (Klipper's tower angles).
param angle[3] = [210 deg, 330 deg, 90 deg];
/// Delta radius of tower i: horizontal distance from the rail's rod joints to the axis.
param radius[3] = 105 mm;
/// Diagonal rod length of tower i.
param rod[3] = 215 mm;

let N = [x, y, z];   // nozzle (effector rod joints, offsets folded into the radius)

// Inertial data (docs/dynamics.md), a desktop printer's orders of magnitude: the rods' mass
// lumped half at each end, the carriages as the actuators' moving mass (with the belt's and
// the motor's reflected inertia).
gravity [0 m/s^2, 0 m/s^2, -9.81 m/s^2];
const m_rod = 0.02 kg;
mass at N: 0.15 kg;               // effector and hot end

chain i in 1..3 {
    let t = radius[i] * [cos(angle[i]), sin(angle[i]), 0];   // rail i at height 0
    // One step of a printer's carriage: 80 steps per mm (a 20-tooth GT2 pulley, 200-step
    // motor, 1/16 microstepping).
    actuator q prismatic resolution 0.0125 mm;                // carriage height (m)
    let C = t + q * ez;                                       // carriage rod joint
    closure distance(C, N) = rod[i];
    branch max;                                               // carriage above the nozzle
    mass at C: m_rod / 2;                                     // lumped rods: half at each end
    mass at N: m_rod / 2;
    link inertia: 0.25 kg mass 0.2 kg at C;                    // carriage + reflected motor
    friction viscous 2 N s/m coulomb 0.5 N;
}

/// Draw-wire encoder anchored 40 mm under the bed and 150 mm from the axis on the side opposite
/// tower C, hooked to the effector: a redundant measurement of the nozzle position.
sensor wire {
    measures distance(N, [0 mm, -150 mm, -40 mm]);
    resolution 0.01 mm;
}
