// A 6-dof model whose sensor is wrong, and user code written for it: only the model error.
use pkm::ParallelRobot;

pkm::parallel_robot!(mod hexa = inline "robot hexa;
pose { x: length; y: length; z: length; rx: angle; ry: angle; rz: angle; }
param b[6] = 500 mm;
body platform = frame([x, y, z], rot_z(rz) * rot_y(ry) * rot_x(rx));
chain i in 1..6 {
    let a = [cos(60 deg * i), sin(60 deg * i), 0];
    actuator s prismatic in 0.6 m .. 1.2 m;
    closure distance(b[i] * a, platform * (300 mm * a)) = s;
    branch max;
}
sensor leg { measures s; resolution 1 um; }");

fn main() {
    let p = hexa::Params::<f64>::nominal();
    let x = hexa::Pose::new(0.0, 0.0, 0.9, 0.0, 0.0, 0.1);
    let q = <hexa::Robot as ParallelRobot<f64, 6, 1>>::ikm(&p, &x.to_vector());
    let _ = q.map(|q| hexa::Joints::from_vector(&q).s6);
    let _ = hexa::Readings::<f64>::from_vector(&nalgebra::SVector::<f64, 1>::zeros()).leg;
    let _ = (hexa::N, hexa::R, hexa::PARAM_NAMES, p.b[5]);
}
