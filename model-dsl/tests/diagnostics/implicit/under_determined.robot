robot leg "a passive leg";
pose { x: length; y: length; z: length in 600 mm .. 1000 mm; }
param Rb[3] = 400 mm;
const beta = [90 deg, 210 deg, 330 deg];
passive a: angle;
passive b: angle;
passive s: length in 400 mm .. 1300 mm;
// Only two of the leg's three equations.
constraint s * sin(b) = x;
constraint s * cos(b) * sin(a) = -y;
body platform = frame([x, y, z], rot_x(a) * rot_y(b));
chain i in 1..3 {
    let A = Rb[i] * [cos(beta[i]), sin(beta[i]), 0];
    let B = platform * (100 mm * [cos(beta[i]), sin(beta[i]), 0]);
    actuator q prismatic in 500 mm .. 1400 mm;
    closure distance(A, B) = q;
    branch max;
}
sensor scale { measures s; resolution 1 um; }

