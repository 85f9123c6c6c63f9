//! A closure length written as a square root (`distance(P, B) = sqrt(u)`) is closed as
//! `|P - B|^2 = u`, so the natural form of an elbow-actuated leg gets its closed-form IKM:
//! tests/models/elbow_upu.robot against the law of cosines at 1000 poses, its Jacobians
//! against central differences, and the FKM back to the pose.

use nalgebra::{SMatrix, Vector3};
use pkm::ParallelRobot;
use pkm::fkm::{FkmConfig, fkm};
use pkm_tests::Rng;

pkm::parallel_robot!(mod elbow_upu = "models/elbow_upu.robot");

type Rb = elbow_upu::Robot;

/// The elbow angles by hand: each leg's length from the pose, then the law of cosines.
fn by_hand(p: &elbow_upu::Params<f64>, x: &Vector3<f64>) -> Vector3<f64> {
    let angle = [90f64, 210.0, 330.0].map(f64::to_radians);
    Vector3::from_fn(|i, _| {
        let u = Vector3::new(angle[i].cos(), angle[i].sin(), 0.0);
        let leg = (x + p.rp * u - p.rb * u).norm();
        let (a, b) = (p.a[i], p.b[i]);
        ((leg * leg - a * a - b * b) / (2.0 * a * b)).acos()
    })
}

#[test]
fn the_elbow_upu_ikm_is_the_law_of_cosines() {
    let p = <Rb as ParallelRobot<f64, 3, 0>>::nominal();
    let mut rng = Rng::new(0xe1b);
    let (mut worst, mut worst_jx, mut worst_fkm) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..1000 {
        let x = Vector3::new(
            rng.uniform(-0.1, 0.1),
            rng.uniform(-0.1, 0.1),
            rng.uniform(0.4, 0.6),
        );
        let q =
            <Rb as ParallelRobot<f64, 3, 0>>::ikm(&p, &x).unwrap_or_else(|e| panic!("{x:?}: {e}"));
        worst = worst.max((q - by_hand(&p, &x)).amax());
        // J_x against central differences of the closures.
        let (jx, _) = <Rb as ParallelRobot<f64, 3, 0>>::constraint_jacobians(&p, &x, &q);
        let h = 1e-6;
        let fd = SMatrix::<f64, 3, 3>::from_fn(|i, j| {
            let mut e = Vector3::zeros();
            e[j] = h;
            let f = |x: Vector3<f64>| <Rb as ParallelRobot<f64, 3, 0>>::constraints(&p, &x, &q)[i];
            (f(x + e) - f(x - e)) / (2.0 * h)
        });
        worst_jx = worst_jx.max((jx - fd).amax());
        let start = x + Vector3::new(0.005, -0.005, 0.005);
        let back = fkm::<Rb, f64, 3, 0>(&p, &q, &start, &FkmConfig::default())
            .unwrap_or_else(|e| panic!("{x:?}: {e}"));
        worst_fkm = worst_fkm.max((back.pose - x).amax());
    }
    println!(
        "elbow_upu: IKM vs by hand {worst:.2e} rad, J_x vs differences {worst_jx:.2e}, FKM {worst_fkm:.2e} m"
    );
    assert!(worst <= 1e-12, "{worst:e}");
    assert!(worst_jx <= 1e-8, "{worst_jx:e}");
    assert!(worst_fkm <= 1e-12, "{worst_fkm:e}");
}
