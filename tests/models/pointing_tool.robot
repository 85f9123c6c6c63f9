// Tsai's 3-UPU (three_upu.robot) carrying a tool whose axis always points away from the base
// centre, along the platform's position vector: the orientation a Tricept's passive centre leg
// (through a fixed base point) imposes on a translational pose, written here by hand with
// R = rot_x(alpha) rot_y(beta), R ez = (x, y, z) / |(x, y, z)| (robots/tricept.robot writes
// the same orientation with a passive leg instead). The pose has no angle, yet the tool turns:
// the model has a RobotFrame (tests/tests/pointing_tool.rs).
robot pointing_tool "3-UPU whose tool points along its position vector (a Tricept's orientation, by hand)";

/// Platform centre, z up; the platform stays above the base.
pose {
    x: length in -200 mm .. 200 mm;
    y: length in -200 mm .. 200 mm;
    z: length in 100 mm .. 900 mm;
}

/// Base joint B_i at radius rb, at 90, 210 and 330 deg.
param rb = 300 mm;
/// Platform joint P_i at radius rp from the platform centre, same angles.
param rp = 120 mm;

const angle = [90 deg, 210 deg, 330 deg];

/// The tool: its z axis along (x, y, z).
body tool = frame([x, y, z], rot_x(atan2(-y, z)) * rot_y(atan2(x, sqrt(y^2 + z^2))));

chain i in 1..3 {
    let u = [cos(angle[i]), sin(angle[i]), 0];
    let B = rb * u;
    let P = [x, y, z] + rp * u;
    actuator q prismatic in 150 mm .. 1200 mm;   // leg length
    closure distance(P, B) = q;
    branch max;                                   // the positive length
}
