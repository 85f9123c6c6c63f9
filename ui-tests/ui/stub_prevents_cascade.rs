// One model error, and user code that uses the module: only the model error is reported.
pkm::parallel_robot!(mod r = inline "robot r;
pose { z: length; }
chain 1 {
    actuator q prismatic;
    closure distance([0 m, 0 m, z], [0 m, 0.3 m, q]) = 1 deg;
    branch max;
}");
fn main() {
    let p = r::Params::<f64>::nominal();
    let x = r::Pose::new(-0.4);
    let _ = r::ikm(&p, &x);
}
