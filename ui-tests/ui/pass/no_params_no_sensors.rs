//! The smallest model: no parameters and no sensors still gives lint-clean code.
#![deny(warnings, missing_docs)]
pkm::parallel_robot!(
    /// A one-dof robot with nothing to calibrate.
    pub mod bare = inline "robot bare;
pose { z: length; }
chain 1 {
    actuator q prismatic;
    closure distance([0 m, 0 m, z], [0 m, 0.3 m, q]) = 0.5 m;
    branch max;
}"
);
fn main() {
    let p = bare::Params::<f64>::nominal();
    let q = bare::ikm(&p, &bare::Pose::new(-0.2)).expect("reachable");
    assert!((q.q1 - 0.2).abs() < 1e-12);
    let t = bare::tej(&p, &bare::Pose::new(-0.2), &q).expect("regular");
    assert_eq!(t.ncols(), 1);
    assert_eq!(bare::Params::<f64>::from_array(&[]), p);
}
