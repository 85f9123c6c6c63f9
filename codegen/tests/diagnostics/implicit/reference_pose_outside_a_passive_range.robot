robot tricept "Tricept-like 3-UPS + passive UP leg: 3-dof platform position, orientation from the passive leg";

pose {
    x: length in -200 mm .. 200 mm;
    y: length in -200 mm .. 200 mm;
    z: length in 600 mm .. 1000 mm;
}

passive a: angle in -15 deg .. 15 deg;
passive b: angle in -15 deg .. 15 deg;
passive s: length in 400 mm .. 1300 mm;

constraint rot_x(a) * rot_y(b) * [0 m, 0 m, s] = [x, y, z];

body platform = frame([x, y, z], rot_x(a) * rot_y(b));

const beta = [90 deg, 210 deg, 330 deg];
param Rb[3] = 400 mm tolerance 0.2 mm;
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

sensor centre_leg {
    measures s;
    resolution 1 um;
}

check ikm at [0 mm, -190 mm, 620 mm] = [838.1527 mm, 838.1527 mm, 838.1527 mm] within 0.001 mm;
