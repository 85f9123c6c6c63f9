//! Models with implicit unknowns, compiled with every warning denied: a passive variable in
//! closed form (no Newton block), and a dependent coordinate solved by Newton with a passive
//! angle beside it.
#![deny(warnings, missing_docs, clippy::all)]
pkm::parallel_robot!(
    /// A slide with a passive rod whose length is in closed form.
    pub mod rod = inline "robot rod;
pose { z: length in 100 mm .. 900 mm; }
passive s: length in 0 mm .. 1 m;
constraint distance([0 m, 0 m, 0 m], [0 m, 0.1 m, z]) = s;
chain 1 {
    actuator q prismatic;
    closure distance([0 m, 0 m, z], [0 m, 0.3 m, q]) = 500 mm;
    branch max;
}
sensor rod { measures s; resolution 0.01 mm; }"
);
pkm::parallel_robot!(
    /// A slide whose tilt follows it: a dependent angle and a passive one, tied by Newton.
    pub mod tilted = inline "robot tilted;
pose { z: length in 100 mm .. 900 mm; }
depends { t: angle in -1 rad .. 1 rad; }
passive a: angle in -1 rad .. 1 rad;
constraint sin(t) + a * a / 1 rad^2 = z / 1 m - 0.5;
constraint a * 1 m = t * 1 m * 0.5;
chain 1 {
    actuator q prismatic;
    closure distance([0 m, 0 m, z], [0.1 m * cos(t), 0.3 m, q]) = 500 mm;
    branch max;
}
sensor tilt { measures t; resolution 0.01 deg; }"
);
fn main() {
    let p = rod::Params::<f64>::nominal();
    let q = rod::ikm(&p, &rod::Pose::new(0.5)).expect("reachable");
    assert!(q.q1.is_finite());
    let p = tilted::Params::<f64>::nominal();
    let x = tilted::Pose::new(0.6);
    let d = tilted::dependent_coordinates(&p, &x).expect("solved");
    let a = d[0] * 0.5;
    assert!((d[0].sin() + a * a - 0.1).abs() < 1e-12);
}
