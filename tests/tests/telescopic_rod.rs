//! A passive variable solved in closed form (tests/models/telescopic_rod.robot): Tsai's 3-UPU
//! with a passive telescopic rod from `O` to the platform centre, its length `s` fixed by
//! `distance(O, P) = s` (linear in `s`: no Newton iteration in the generated code). The rod's
//! scale against `|P - O|`, its derivatives (the sensor Jacobian) against the unit vector
//! along the rod, and a pose that pulls the rod past its travel refused with its name.

use nalgebra::Vector3;
use pkm::{Error, ParallelRobot};
use pkm_tests::Rng;

pkm::parallel_robot!(mod telescopic_rod = "models/telescopic_rod.robot");

type Rb = telescopic_rod::Robot;
type V3 = Vector3<f64>;
const O: [f64; 3] = [0.0, 0.0, -0.050];

#[test]
fn the_rods_scale_is_its_length_and_its_jacobian_the_rods_direction() {
    let p = <Rb as ParallelRobot<f64, 3, 1>>::nominal();
    let mut rng = Rng::new(0x7e1e);
    let (mut reading, mut slope) = (0.0f64, 0.0f64);
    for _ in 0..1000 {
        let x = V3::new(
            rng.uniform(-0.15, 0.15),
            rng.uniform(-0.15, 0.15),
            rng.uniform(0.3, 0.8),
        );
        let q = <Rb as ParallelRobot<f64, 3, 1>>::ikm(&p, &x).expect("reachable");
        let rod = x - V3::from(O);
        let r = <Rb as ParallelRobot<f64, 3, 1>>::rkm(&p, &x, &q)[0];
        reading = reading.max((r - rod.norm()).abs());
        let (hx, hq) = <Rb as ParallelRobot<f64, 3, 1>>::sensor_jacobians(&p, &x, &q);
        let direction = rod / rod.norm();
        for j in 0..3 {
            slope = slope
                .max((hx[(0, j)] - direction[j]).abs())
                .max(hq[(0, j)].abs());
        }
    }
    println!("rod scale: max |s - |P - O|| = {reading:e}, max |dh/dx - unit rod| = {slope:e}");
    assert!(reading < 1e-15, "{reading:e}");
    assert!(slope < 1e-15, "{slope:e}");
}

#[test]
fn a_pose_past_the_rods_travel_is_refused_with_its_name() {
    let p = <Rb as ParallelRobot<f64, 3, 1>>::nominal();
    // |P - O| = 991 mm: past the rod's 950 mm, within the pose box and the legs' range.
    let x = V3::new(0.0, 0.0, 0.85);
    let far = V3::new(0.2, 0.2, 0.9);
    assert!(<Rb as ParallelRobot<f64, 3, 1>>::ikm(&p, &x).is_ok());
    match <Rb as ParallelRobot<f64, 3, 1>>::ikm(&p, &far) {
        Err(Error::OutOfRange { variable, value }) => {
            assert_eq!(variable, "s");
            assert!(
                (value - (far - V3::from(O)).norm()).abs() < 1e-15,
                "{value}"
            );
        }
        other => panic!("{other:?}"),
    }
}
