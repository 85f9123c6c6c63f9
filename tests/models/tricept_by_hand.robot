// The Tricept of robots/tricept.robot with its passive centre leg solved by hand: the leg points
// at the platform centre, so its universal joint's angles are a = atan2(-y, z) and
// b = atan2(x, sqrt(y^2 + z^2)), written into the model instead of passive variables and a
// constraint. The reference of tests/tests/tricept.rs and the peer of the `implicit` bench.
robot tricept_by_hand "the Tricept with its passive leg solved by hand";
pose {
    x: length in -200 mm .. 200 mm;
    y: length in -200 mm .. 200 mm;
    z: length in 600 mm .. 1000 mm;
}
// The centre leg points at the platform centre: its universal joint's angles, in closed form.
let a = atan2(-y, z);
let b = atan2(x, sqrt(y^2 + z^2));
body platform = frame([x, y, z], rot_x(a) * rot_y(b));
const beta = [90 deg, 210 deg, 330 deg];
param Rb[3] = 400 mm;
param Rp[3] = 150 mm;
chain i in 1..3 {
    let A = Rb[i] * [cos(beta[i]), sin(beta[i]), 0];
    let B = platform * (Rp[i] * [cos(beta[i]), sin(beta[i]), 0]);
    actuator q prismatic in 500 mm .. 1400 mm;
    closure distance(A, B) = q;
    branch max;
}
sensor centre_leg { measures sqrt(x^2 + y^2 + z^2); resolution 1 um; }
