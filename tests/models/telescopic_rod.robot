// Tsai's 3-UPU (three_upu.robot) with a passive telescopic rod from the base centre to the
// platform centre, whose slide carries a linear scale: the rod's length s is a passive
// variable, fixed by `constraint distance(O, P) = s`, an equation linear in s, so the compiler
// solves it in closed form (s = |P - O|, no Newton iteration) and differentiates through it
// (tests/tests/constraints.rs).
robot telescopic_rod "3-UPU with a passive telescopic rod whose scale is the redundant sensor";

pose {
    x: length in -200 mm .. 200 mm;
    y: length in -200 mm .. 200 mm;
    z: length in 100 mm .. 900 mm;
}

param rb = 300 mm;
param rp = 120 mm;
/// The rod's base joint, under the base centre.
param O = [0 mm, 0 mm, -50 mm];

const angle = [90 deg, 210 deg, 330 deg];

/// The rod's slide: its length, within the rod's travel.
passive s: length in 100 mm .. 950 mm;
constraint distance(O, [x, y, z]) = s;

chain i in 1..3 {
    let u = [cos(angle[i]), sin(angle[i]), 0];
    let B = rb * u;
    let P = [x, y, z] + rp * u;
    actuator q prismatic in 150 mm .. 1200 mm;
    closure distance(P, B) = q;
    branch max;
}

/// The rod's scale.
sensor rod { measures s; resolution 1 um; }
