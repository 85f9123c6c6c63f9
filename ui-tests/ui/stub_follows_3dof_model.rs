// A 3-dof model with a mistake in its closure, and user code written for it: the stand-in
// module has the model's pose, joints, sensors and parameters, so only the model error is
// reported.
use pkm::ParallelRobot;

pkm::parallel_robot!(mod tri = inline "robot tri;
pose { x: length; y: length; z: length; }
param l[3] = 300 mm;
param h = 20 mm;
const alpha = [0 deg, 120 deg, 240 deg];
chain i in 1..3 {
    let a = [cos(alpha[i]), sin(alpha[i]), 0];
    actuator theta revolute;
    let B = 200 mm * a + l[i] * (cos(theta) * a - sin(theta) * ez);
    closure distance([x, y, z] + h * a, B) = 1 deg;
    branch -;
    sensor elbow in 1 { measures theta; resolution 1 deg; }
}");

fn main() {
    let p = tri::Params::<f64>::nominal();
    let _ = (p.l[2], p.h, tri::Robot::NAME, tri::POSE_NAMES, tri::JOINT_NAMES, tri::SENSORS);
    let x = tri::Pose::new(0.0, 0.0, -0.5);
    let q: pkm::Result<tri::Joints<f64>> = tri::ikm(&p, &x);
    if let Ok(q) = q {
        let _ = (q.theta1, q.theta2, q.theta3);
        let r: tri::Readings<f64> = tri::rkm(&p, &x, &q);
        let _ = r.elbow1;
        let v = <tri::Robot as ParallelRobot<f64, 3, 1>>::ikm(&p, &x.to_vector());
        let _ = v.map(|q| pkm::fkm::fkm::<tri::Robot, f64, 3, 1>(&p, &q, &x.to_vector(), &Default::default()));
    }
    let gains = pkm::control::PidGains::uniform(100.0, 10.0, 1.0);
    let _ctrl = pkm::control::RedundantPd::<tri::Robot, f64, 3, 1>::new(p, gains);
}
