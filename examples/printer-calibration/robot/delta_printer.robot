// A linear delta 3-D printer in its firmware's own calibration parameters (the set Klipper's
// and Marlin's delta calibration routines fit): three endstop offsets, three tower angles, one
// delta radius and three diagonal rods, 10 slots. Geometry of a Kossel Mini class printer:
// delta radius 105 mm, rods 215 mm, towers at 210 deg (A), 330 deg (B) and 90 deg (C).
//
// The firmware believes carriage i is at height q_i (its stepper position, counted from the
// endstop it homes to); the carriage really is at q_i + endstop[i], the endstop switch being
// off by that much. The tolerances are what a builder can expect of a kit, and calibration
// reads them as its priors.
robot delta_printer "Linear delta 3-D printer in the firmware's calibration parameters: endstops, tower angles, delta radius, diagonal rods";

/// Nozzle position (z up, z = 0 on the bed). The range reaches under the bed so that a
/// wrong geometry's prediction of a probed point stays a pose.
pose {
    x: length;
    y: length;
    z: length in -20 mm .. 300 mm;
}

/// Endstop offset of tower i: the carriage's true height minus the firmware's.
param endstop[3] = 0 mm tolerance 1 mm;
/// Angle of tower i about z, from +x (Klipper's `angle` of stepper_a, _b, _c).
param angle[3] = [210 deg, 330 deg, 90 deg] tolerance 0.5 deg;
/// Delta radius: horizontal distance from a rail's rod joints to the nozzle on the axis
/// (Klipper's `delta_radius`).
param radius = 105 mm tolerance 0.5 mm;
/// Diagonal rod length of tower i (Klipper's `arm_length`).
param rod[3] = 215 mm tolerance 0.2 mm;

let N = [x, y, z];

chain i in 1..3 {
    let t = radius * [cos(angle[i]), sin(angle[i]), 0];
    // One microstep of the carriage: 80 steps per mm (20-tooth GT2 pulley, 200-step motor,
    // 1/16 microstepping), the usual figure of a Kossel Mini.
    actuator q prismatic resolution 0.0125 mm;   // the firmware's carriage height (m)
    let C = t + (q + endstop[i]) * ez;           // the carriage's rod joint
    closure distance(C, N) = rod[i];
    branch max;                                  // carriage above the nozzle
}
