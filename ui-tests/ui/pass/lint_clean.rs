//! A user crate compiled with every warning denied: the generated code is lint-clean.
#![deny(warnings, missing_docs, clippy::all)]
pkm::parallel_robot!(
    /// A one-dof test robot.
    pub mod lift = inline "robot lift;
pose { z: length; }
param L = 500 mm;
chain 1 {
    actuator q prismatic;
    closure distance([0 m, 0 m, z], [0 m, 0.3 m, q]) = L;
    branch max;
}
sensor height { measures z; resolution 0.01 mm; }"
);
fn main() {
    let p = lift::Params::<f64>::nominal();
    let x = lift::Pose::new(-0.2);
    let q = lift::ikm(&p, &x).expect("reachable");
    assert!((q.q1 - (-0.2 + 0.4)).abs() < 1e-12);
}
