//! General closures in actuated chains (tests/models/planar_pushers.robot): two flat pushers
//! (a point on a moving plane, `dot(C_i - O_i, n_i) = q_i`) and a slotted lever (a point on a
//! turning line, `dot(C_3 - O_3, [-sin q, cos q, 0]) = 0`), against the geometry written here:
//! `q_1 = C_1,x`, `q_2 = C_2,y`, `q_3 = atan2(C_3 - O_3)`; the inverse Jacobian against dual
//! numbers through the IKM, and the FKM back to the pose.

use nalgebra::{Rotation2, Vector2, Vector3};
use num_dual::Dual64;
use pkm::fkm::{FkmConfig, fkm};
use pkm::{Error, ParallelRobot};
use pkm_tests::Rng;

pkm::parallel_robot!(mod planar_pushers = "models/planar_pushers.robot");

type Rb = planar_pushers::Robot;
type V3 = Vector3<f64>;
const N: usize = 3;
const R: usize = 1;

const BALLS: [[f64; 2]; 3] = [[0.100, 0.050], [-0.050, 0.100], [-0.080, -0.060]];
const HINGE: [f64; 2] = [-0.080, -0.360];

fn pose(rng: &mut Rng) -> V3 {
    let t = 20f64.to_radians();
    V3::new(
        rng.uniform(-0.05, 0.05),
        rng.uniform(-0.05, 0.05),
        rng.uniform(-t, t),
    )
}

fn independent(x: &V3) -> V3 {
    let r = Rotation2::new(x[2]);
    let at = |i: usize| Vector2::new(x[0], x[1]) + r * Vector2::from(BALLS[i]);
    let lever = at(2) - Vector2::from(HINGE);
    V3::new(at(0)[0], at(1)[1], lever[1].atan2(lever[0]))
}

#[test]
fn ikm_matches_the_geometry_and_the_fkm_returns_the_pose_at_1000_poses() {
    let p = <Rb as ParallelRobot<f64, N, R>>::nominal();
    let mut rng = Rng::new(0x9a5);
    let (mut dq, mut dx) = (0.0f64, 0.0f64);
    for _ in 0..1000 {
        let x = pose(&mut rng);
        let q = <Rb as ParallelRobot<f64, N, R>>::ikm(&p, &x).expect("reachable");
        dq = dq.max((q - independent(&x)).amax());
        let start = x + V3::new(0.003, -0.002, 0.01);
        let back = fkm::<Rb, f64, N, R>(&p, &q, &start, &FkmConfig::default()).expect("fkm");
        dx = dx.max((back.pose - x).amax());
    }
    println!("max |q - geometry| = {dq:e}, max |FKM(IKM(x)) - x| = {dx:e}");
    assert!(dq < 1e-14, "{dq:e}");
    assert!(dx < 1e-12, "{dx:e}");
}

#[test]
fn the_inverse_jacobian_is_the_ikms_derivative_by_dual_numbers() {
    let p = <Rb as ParallelRobot<f64, N, R>>::nominal();
    let pd = <Rb as ParallelRobot<Dual64, N, R>>::nominal();
    let mut rng = Rng::new(0x9a6);
    let mut worst = 0.0f64;
    for _ in 0..500 {
        let x = pose(&mut rng);
        let q = <Rb as ParallelRobot<f64, N, R>>::ikm(&p, &x).expect("reachable");
        let jac = <Rb as ParallelRobot<f64, N, R>>::jacobians(&p, &x, &q).expect("regular");
        let inverse = jac.j.try_inverse().expect("invertible");
        let scale = inverse.amax();
        for j in 0..N {
            let mut xd = x.map(Dual64::from_re);
            xd[j] = Dual64::new(x[j], 1.0);
            let qd = <Rb as ParallelRobot<Dual64, N, R>>::ikm(&pd, &xd).expect("reachable");
            for i in 0..N {
                worst = worst.max((qd[i].eps - inverse[(i, j)]).abs() / scale);
            }
        }
    }
    println!("max |dq/dx (dual) - J^-1| / max |J^-1| = {worst:e}");
    assert!(worst < 1e-12, "{worst:e}");
}

#[test]
fn the_lever_stands_upright_at_the_centre_and_bad_input_is_typed() {
    let p = <Rb as ParallelRobot<f64, N, R>>::nominal();
    // In the pose box the pin is above the pivot everywhere: the branch condition is decided at
    // build time; at the centre pose the lever stands upright.
    let x = V3::new(0.0, 0.0, 0.0);
    let q = <Rb as ParallelRobot<f64, N, R>>::ikm(&p, &x).expect("reachable");
    assert!((q[2] - std::f64::consts::FRAC_PI_2).abs() < 1e-15, "{q}");
    let nan = V3::new(f64::NAN, 0.0, 0.0);
    assert!(matches!(
        <Rb as ParallelRobot<f64, N, R>>::ikm(&p, &nan),
        Err(Error::NonFinite { .. })
    ));
}
