//! The model language's constraints in the tests' models: general closures in actuated chains
//! (`planar_pushers`) and a passive variable solved in closed form (`telescopic_rod`), one
//! binary.

mod planar_pushers {
    //! General closures in actuated chains (tests/models/planar_pushers.robot): two flat pushers
    //! (a point on a moving plane, `dot(C_i - O_i, n_i) = q_i`) and a slotted lever (a point on a
    //! turning line, `dot(C_3 - O_3, [-sin q, cos q, 0]) = 0`), against the geometry written here:
    //! `q_1 = C_1,x`, `q_2 = C_2,y`, `q_3 = atan2(C_3 - O_3)`; the inverse Jacobian against dual
    //! numbers through the IKM, and the FKM back to the pose.

    use nalgebra::{Rotation2, Vector2, Vector3};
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
        let mut rng = Rng::new(0x9a6);
        let poses: Vec<V3> = (0..500).map(|_| pose(&mut rng)).collect();
        let worst = pkm_tests::ikm_dual_derivative_vs_inverse_jacobian::<Rb, N, R>(poses);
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
}

mod telescopic_rod {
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
}
