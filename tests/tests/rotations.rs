//! Rotation inputs and twist Jacobians (`pkm::RobotFrame`) on the robots with an orientation,
//! Gough-Stewart (Z-Y-X angles) and H4 (one rotation about z):
//!
//! - `R(x)` against nalgebra's own construction of the model's convention;
//! - `E(x)` against central differences of `R` on the rotation group, `vee(dR/dx_k R^T)`;
//! - the twist Jacobian against finite differences of the pose on the rotation group: the
//!   FKM at `q +- h e_k`, `omega = log(R(q + h) R(q - h)^T) / (2h)` (not differences of the
//!   angles), 200 poses each;
//! - the twist inverse map, the pose helpers' round trips (matrix and quaternion, 200 random
//!   rotations in the declared ranges) and their typed errors;
//! - which models get an orientation at all.
//!
//! - no allocation in any of them (the counting allocator of `pkm_tests::alloc_counter`).

use nalgebra::{Rotation3, SMatrix, SVector, UnitQuaternion, Vector3};
use pkm::fkm::{FkmConfig, fkm};
use pkm::robots::{gough_stewart, h4};
use pkm::rotation::rotation_vector;
use pkm::{Error, ParallelRobot, RobotFrame};
use pkm_tests::Rng;
use pkm_tests::alloc_counter::{Counting, allocations_in};

#[global_allocator]
static GLOBAL: Counting = Counting;

type Gs = gough_stewart::Robot;
type H4 = h4::Robot;

/// The model's convention written with nalgebra: `rot_z(yaw) rot_y(pitch) rot_x(roll)`.
fn gs_reference(x: &SVector<f64, 6>) -> Rotation3<f64> {
    Rotation3::from_euler_angles(x[3], x[4], x[5])
}

/// `rot_z(theta)`.
fn h4_reference(x: &SVector<f64, 4>) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), x[3])
}

fn gs_poses(seed: u64) -> impl Iterator<Item = SVector<f64, 6>> {
    pkm_tests::draw(seed, 200, pkm_tests::registry::gough_stewart_pose)
}

fn h4_poses(seed: u64) -> impl Iterator<Item = SVector<f64, 4>> {
    pkm_tests::draw(seed, 200, pkm_tests::registry::h4_pose)
}

/// The log map: the rotation vector of `a b^T` (rad), accurate at small angles.
fn log_of(a: &Rotation3<f64>, b: &Rotation3<f64>) -> Vector3<f64> {
    rotation_vector(&(a * b.inverse()).into_inner())
}

/// `pkm::rotation::rotation_vector` is the log map: exact at small angles (where nalgebra's
/// `scaled_axis`, through `acos`, keeps about half the digits), nalgebra's beyond.
#[test]
fn rotation_vector_is_the_log_map() {
    let mut rng = Rng::new(13);
    let (mut small, mut large) = (0.0f64, 0.0f64);
    for k in 0..200 {
        let axis = Vector3::from_fn(|_, _| rng.uniform(-1.0, 1.0)).normalize();
        let angle = if k % 2 == 0 {
            rng.uniform(1e-9, 1e-4)
        } else {
            rng.uniform(0.1, 3.1)
        };
        let w = axis * angle;
        let error = (rotation_vector(Rotation3::new(w).matrix()) - w).amax() / angle;
        if k % 2 == 0 {
            small = small.max(error);
        } else {
            large = large.max(error);
        }
    }
    println!("rotation_vector relative error: small angles {small:.2e}, large {large:.2e}");
    assert!(small < 1e-12 && large < 1e-12, "{small:e} {large:e}");
}

/// The largest `error` over `poses`.
fn worst<const N: usize>(
    poses: impl Iterator<Item = SVector<f64, N>>,
    mut error: impl FnMut(&SVector<f64, N>) -> f64,
) -> f64 {
    poses.map(|x| error(&x)).fold(0.0, f64::max)
}

/// Prints the Gough-Stewart and H4 figures of `what` and checks both below `bound`.
fn both_below(what: &str, [gs, h4]: [f64; 2], bound: f64) {
    println!("{what}: gough_stewart {gs:.2e}, h4 {h4:.2e}");
    assert!(gs < bound && h4 < bound, "{what}: {gs:e} {h4:e}");
}

/// Largest `|R(x) - reference(x)|` over `poses`.
fn rotation_error<Rb: RobotFrame<f64, N, R>, const N: usize, const R: usize>(
    poses: impl Iterator<Item = SVector<f64, N>>,
    reference: fn(&SVector<f64, N>) -> Rotation3<f64>,
) -> f64 {
    let p = Rb::nominal();
    worst(poses, |x| {
        (Rb::rotation_matrix(&p, x) - reference(x).matrix()).amax()
    })
}

#[test]
fn rotation_matches_the_models_convention() {
    let gs = rotation_error::<Gs, 6, 2>(gs_poses(1), gs_reference);
    let h4 = rotation_error::<H4, 4, 1>(h4_poses(1), h4_reference);
    both_below("R(x) against nalgebra", [gs, h4], 1e-15);
}

/// Largest `|E(x) - vee(dR/dx_k R^T)|` over `poses`, the derivative by central differences
/// of the generated `R` on the rotation group (step 1e-6 rad: truncation `h^2/6 ~ 2e-13`,
/// rounding `eps / h ~ 1e-10`).
fn euler_rate_error<Rb: RobotFrame<f64, N, R>, const N: usize, const R: usize>(
    poses: impl Iterator<Item = SVector<f64, N>>,
) -> f64 {
    let (p, h) = (Rb::nominal(), 1e-6);
    let rot = |x: &SVector<f64, N>| Rotation3::from_matrix_unchecked(Rb::rotation_matrix(&p, x));
    worst(poses, |x| {
        let e = Rb::euler_rates(&p, x);
        let column_error = |k: usize| {
            let dx = SVector::<f64, N>::from_fn(|i, _| if i == k { h } else { 0.0 });
            let fd = log_of(&rot(&(x + dx)), &rot(&(x - dx))) / (2.0 * h);
            (e.column(k) - fd).amax()
        };
        (0..N).map(column_error).fold(0.0, f64::max)
    })
}

#[test]
fn euler_rates_are_the_angular_velocity_of_the_rotation() {
    let gs = euler_rate_error::<Gs, 6, 2>(gs_poses(2));
    let h4 = euler_rate_error::<H4, 4, 1>(h4_poses(2));
    both_below(
        "E(x) against vee(dR/dx_k R^T) by differences",
        [gs, h4],
        1e-8,
    );
}

/// Over `poses`: the largest `|J_twist column k - (tdot, omega)|`, the twist by central
/// differences of the FKM at `q +- h e_k` on the rotation group, and the largest difference
/// between the angular rows of `J_twist` and the angle-rate rows of `J` (which must not be
/// small, or the test could not tell omega from the angle rates).
fn twist_errors<Rb: RobotFrame<f64, N, R>, const N: usize, const R: usize>(
    poses: impl Iterator<Item = SVector<f64, N>>,
    h: f64,
) -> (f64, f64, usize) {
    let p = Rb::nominal();
    let cfg = FkmConfig::default();
    let solve = |q: &SVector<f64, N>, x0: &SVector<f64, N>| {
        fkm::<Rb, f64, N, R>(&p, q, x0, &cfg)
            .map(|s| s.pose)
            .unwrap()
    };
    let rot = |x: &SVector<f64, N>| Rb::rotation(&p, x).unwrap();
    let (mut worst, mut omega_vs_rates, mut count) = (0.0f64, 0.0f64, 0);
    for x in poses {
        let q = Rb::ikm(&p, &x).unwrap();
        let jt = Rb::twist_jacobian(&p, &x, &q).unwrap();
        let j = Rb::jacobians(&p, &x, &q).unwrap().j;
        for k in 0..N {
            let mut dq = SVector::<f64, N>::zeros();
            dq[k] = h;
            let (xp, xm) = (solve(&(q + dq), &x), solve(&(q - dq), &x));
            let (tp, _) = Rb::frame_origin(&p, &xp);
            let (tm, _) = Rb::frame_origin(&p, &xm);
            let v = (tp - tm) / (2.0 * h);
            let w = log_of(&rot(&xp), &rot(&xm)) / (2.0 * h);
            let fd = SVector::<f64, 6>::from([v[0], v[1], v[2], w[0], w[1], w[2]]);
            worst = worst.max((jt.column(k) - fd).amax());
            let angle_rows: Vec<usize> = (0..N).filter(|&i| Rb::POSE_IS_ANGLE[i]).collect();
            // With one angle (H4's theta about z) omega_z is its rate; with three, omega
            // differs from the angle rates away from the identity.
            if angle_rows.len() == 3 {
                for (r, &i) in angle_rows.iter().enumerate() {
                    omega_vs_rates = omega_vs_rates.max((jt[(3 + r, k)] - j[(i, k)]).abs());
                }
            }
        }
        count += 1;
    }
    (worst, omega_vs_rates, count)
}

/// Step 1e-5 (m for the legs, rad for H4's motors): truncation `h^2 |x'''| / 6` is about
/// 1e-9 for these geometries (third derivatives below 100 in m and rad), rounding
/// `eps |x| / h` about 1e-11, and the FKM's converged error (quadratic Newton, stopped at a
/// step of 1e-12, so its error is far below that step) negligible; 1e-8 bounds them while
/// the confusion of omega with the angle rates (the second figure) is 1e-3 or more.
#[test]
fn twist_jacobian_matches_finite_differences_on_the_rotation_group() {
    let (gs, gs_rates, gs_n) = twist_errors::<Gs, 6, 2>(gs_poses(3), 1e-5);
    let (h4, _, h4_n) = twist_errors::<H4, 4, 1>(h4_poses(3), 1e-5);
    println!(
        "twist Jacobian against FKM differences: gough_stewart {gs:.2e} over {gs_n} poses \
         (omega vs angle rates up to {gs_rates:.2e}), h4 {h4:.2e} over {h4_n} poses"
    );
    assert_eq!((gs_n, h4_n), (200, 200));
    assert!(gs < 1e-8 && h4 < 1e-8, "{gs:e} {h4:e}");
    assert!(gs_rates > 1e-3, "{gs_rates:e}");
}

#[test]
fn h4_twist_has_no_tilt_rows() {
    assert_eq!(H4::TWIST_ROWS, [true, true, true, false, false, true]);
    assert_eq!(Gs::TWIST_ROWS, [true; 6]);
    assert_eq!((H4::BODY, Gs::BODY), ("bar", "platform"));
    let p = H4::nominal();
    for x in h4_poses(4).take(20) {
        let q = H4::ikm(&p, &x).unwrap();
        let jt = H4::twist_jacobian(&p, &x, &q).unwrap();
        assert_eq!(jt.row(3).amax() + jt.row(4).amax(), 0.0);
    }
}

/// Largest `|qdot - joint_rates_from_twist(J_twist qdot)|` over `poses`, for random `qdot`.
fn twist_inverse_error<Rb: RobotFrame<f64, N, R>, const N: usize, const R: usize>(
    poses: impl Iterator<Item = SVector<f64, N>>,
) -> f64 {
    let p = Rb::nominal();
    let mut rng = Rng::new(7);
    worst(poses, |x| {
        let q = Rb::ikm(&p, x).unwrap();
        let qdot = SVector::<f64, N>::from_fn(|_, _| rng.uniform(-1.0, 1.0));
        let twist = Rb::twist_jacobian(&p, x, &q).unwrap() * qdot;
        let back = Rb::joint_rates_from_twist(&p, x, &q, &twist).unwrap();
        (back - qdot).amax()
    })
}

#[test]
fn joint_rates_from_twist_inverts_the_twist_jacobian() {
    let gs = twist_inverse_error::<Gs, 6, 2>(gs_poses(5));
    let h4 = twist_inverse_error::<H4, 4, 1>(h4_poses(5));
    both_below("qdot -> twist -> qdot", [gs, h4], 1e-10);
}

/// A pose uniform in the declared ranges of the angles (none is wider than a turn here),
/// with the position of `position`.
fn in_ranges<Rb: RobotFrame<f64, N, R>, const N: usize, const R: usize>(
    rng: &mut Rng,
    position: &SVector<f64, N>,
) -> SVector<f64, N> {
    SVector::from_fn(|k, _| match Rb::POSE_RANGES[k] {
        Some((lo, hi)) if Rb::POSE_IS_ANGLE[k] => rng.uniform(lo, hi),
        _ => position[k],
    })
}

/// Largest pose error of matrix -> pose and quaternion -> pose, and rotation error of
/// pose -> matrix -> pose -> matrix, over 200 random rotations in the declared ranges.
fn round_trip_errors<Rb: RobotFrame<f64, N, R>, const N: usize, const R: usize>(
    position: SVector<f64, N>,
    reference: fn(&SVector<f64, N>) -> Rotation3<f64>,
) -> [f64; 3] {
    let p = Rb::nominal();
    let mut rng = Rng::new(11);
    let mut worst = [0.0f64; 3];
    for _ in 0..200 {
        let x = in_ranges::<Rb, N, R>(&mut rng, &position);
        let (t, _) = Rb::frame_origin(&p, &x);
        let rotation = reference(&x);
        let from_matrix = Rb::pose_from_rotation(&p, &t, &rotation).unwrap();
        let quaternion = UnitQuaternion::from_rotation_matrix(&rotation);
        let from_quaternion = Rb::pose_from_quaternion(&p, &t, &quaternion).unwrap();
        let back = Rb::rotation(&p, &from_matrix).unwrap();
        let back_q = Rb::quaternion(&p, &from_quaternion).unwrap();
        worst[0] = worst[0].max((from_matrix - x).amax());
        worst[1] = worst[1].max((from_quaternion - x).amax());
        worst[2] = worst[2]
            .max((back.matrix() - rotation.matrix()).amax())
            .max(back_q.angle_to(&quaternion));
    }
    worst
}

#[test]
fn pose_helpers_round_trip() {
    let gs_home = SVector::<f64, 6>::from([0.01, -0.02, 0.7, 0.0, 0.0, 0.0]);
    let h4_home = SVector::<f64, 4>::from([0.05, 0.0, -0.4, 0.0]);
    let gs = round_trip_errors::<Gs, 6, 2>(gs_home, gs_reference);
    let h4 = round_trip_errors::<H4, 4, 1>(h4_home, h4_reference);
    println!(
        "pose helpers (matrix -> pose, quaternion -> pose, rotation back): \
         gough_stewart {gs:?}, h4 {h4:?}"
    );
    assert!(gs.iter().chain(&h4).all(|&e| e < 1e-12), "{gs:?} {h4:?}");
}

#[test]
fn pose_helpers_refuse_what_the_model_cannot_represent() {
    let (p, t) = (H4::nominal(), Vector3::new(0.0, 0.0, -0.4));
    // H4 turns about z only: a tilt is not one of its rotations.
    let tilt = Rotation3::from_euler_angles(0.01, 0.0, 0.2);
    match H4::pose_from_rotation(&p, &t, &tilt) {
        Err(Error::Unrepresentable { residual }) => assert!((residual - 0.01).abs() < 1e-6),
        other => panic!("{other:?}"),
    }
    // Within a tolerance larger than the tilt it is accepted, with the yaw.
    let x = H4::pose_from_rotation_within(&p, &t, &tilt, 0.02).unwrap();
    assert!((x[3] - 0.2).abs() < 1e-4, "{x}");
    // Outside theta's declared +-45 deg.
    let turned = Rotation3::from_axis_angle(&Vector3::z_axis(), 1.0);
    assert!(matches!(
        H4::pose_from_rotation(&p, &t, &turned),
        Err(Error::OutOfRange {
            variable: "theta",
            ..
        })
    ));
    let nan = Rotation3::from_matrix_unchecked(SMatrix::<f64, 3, 3>::repeat(f64::NAN));
    assert!(matches!(
        H4::pose_from_rotation(&p, &t, &nan),
        Err(Error::NonFinite { what: "rotation" })
    ));
    let (p, t) = (Gs::nominal(), Vector3::new(0.0, 0.0, 0.7));
    // The Euler singularity: pitch = 90 deg, where roll and yaw turn about one axis.
    let gimbal = Rotation3::from_euler_angles(0.1, core::f64::consts::FRAC_PI_2, 0.2);
    assert!(
        matches!(
            Gs::pose_from_rotation(&p, &t, &gimbal),
            Err(Error::Singular { .. })
        ),
        "{:?}",
        Gs::pose_from_rotation(&p, &t, &gimbal)
    );
    // Representable, but with pitch outside its declared +-45 deg.
    let steep = Rotation3::from_euler_angles(0.1, 1.0, 0.2);
    assert!(matches!(
        Gs::pose_from_rotation(&p, &t, &steep),
        Err(Error::OutOfRange {
            variable: "pitch",
            ..
        })
    ));
}

#[test]
fn euler_singularity_refuses_the_twist_inverse() {
    let p = Gs::nominal();
    let x = SVector::<f64, 6>::from([0.0, 0.0, 0.7, 0.1, core::f64::consts::FRAC_PI_2, 0.2]);
    let twist = SVector::<f64, 6>::from([0.0, 0.0, 0.0, 0.1, 0.0, 0.0]);
    let e = Gs::euler_rates(&p, &x);
    println!(
        "det E at pitch = 90 deg: {:.2e}",
        e.fixed_columns::<3>(3).determinant()
    );
    assert!(matches!(
        Gs::pose_rates_from_twist(&p, &x, &twist),
        Err(Error::Singular { .. })
    ));
    // One degree away it is regular.
    let mut near = x;
    near[4] -= 1f64.to_radians();
    assert!(Gs::pose_rates_from_twist(&p, &near, &twist).is_ok());
}

#[test]
fn which_models_have_an_orientation() {
    let load = |name: &str| {
        let path = format!("{}/../robots/{name}.robot", env!("CARGO_MANIFEST_DIR"));
        std::fs::read_to_string(path).unwrap()
    };
    let body = |source: &str| {
        let model = pkm_dsl::compile(source).unwrap();
        model
            .orientation()
            .map(|f| (f.body.clone(), f.factors.len()))
    };
    assert_eq!(body(&load("gough_stewart")), Some(("platform".into(), 3)));
    assert_eq!(body(&load("h4")), Some(("bar".into(), 1)));
    assert_eq!(body(&load("h4_rich")), Some(("bar".into(), 1)));
    assert_eq!(body(&load("delta")), None);
    assert_eq!(body(&load("linear_delta")), None);
    assert_eq!(body(&load("elbow_3rrr")), Some(("platform".into(), 1)));
    // Turned by the passive leg's angles, a translational pose's body still has a frame.
    assert_eq!(body(&load("tricept")), Some(("platform".into(), 2)));
    assert_eq!(body(&load("three_prs")), Some(("platform".into(), 3)));
    // H4 builds two bodies from the pose (`bar`, and `tool` turning by 4 theta for its
    // inertia): the one whose angles are the pose variables themselves is the pose body.
    assert_eq!(pkm_dsl::compile(&load("h4")).unwrap().pose_frames.len(), 2);
    // Two such bodies: ambiguous, so none rather than a guess.
    let two = load("h4").replace(
        "body side1",
        "body twin = frame([x, y, z], rot_z(theta));\nbody side1",
    );
    assert_eq!(pkm_dsl::compile(&two).unwrap().pose_frames.len(), 3);
    assert_eq!(body(&two), None);
}

/// The helpers are generic over the scalar: in f32 the round trip holds to f32 rounding, with
/// the default tolerance sqrt(eps_f32) ~ 3.5e-4.
#[test]
fn pose_helpers_in_f32() {
    let p = <Gs as ParallelRobot<f32, 6, 2>>::nominal();
    let x = SVector::<f32, 6>::from([0.01, -0.02, 0.7, 0.3, -0.2, 0.4]);
    let (t, _) = <Gs as RobotFrame<f32, 6, 2>>::frame_origin(&p, &x);
    let rotation = <Gs as RobotFrame<f32, 6, 2>>::rotation(&p, &x).unwrap();
    let back = <Gs as RobotFrame<f32, 6, 2>>::pose_from_rotation(&p, &t, &rotation).unwrap();
    let error = (back - x).amax();
    println!("f32 round trip: {error:.2e}");
    assert!(error < 1e-5, "{error:e}");
}

/// Every frame function and helper of `Rb`, on poses near `x0`, errors included.
fn exercise_frame<Rb: RobotFrame<f64, N, R>, const N: usize, const R: usize>(
    x0: SVector<f64, N>,
    sink: &mut f64,
) {
    let p = Rb::nominal();
    for k in 0..50 {
        let mut x = x0;
        x[N - 1] += 1e-3 * k as f64;
        let Ok(q) = Rb::ikm(&p, &x) else { continue };
        let (t, dt) = Rb::frame_origin(&p, &x);
        *sink += t[0] + dt[(0, 0)] + Rb::rotation_matrix(&p, &x)[(0, 0)];
        *sink += Rb::euler_rates(&p, &x).sum() + Rb::pose_map(&p, &x).sum();
        let rotation = Rb::rotation(&p, &x).unwrap();
        *sink += Rb::quaternion(&p, &x).map_or(0.0, |u| u.w);
        let twist = Rb::twist_jacobian(&p, &x, &q).map_or(SVector::zeros(), |j| j.column(0).into());
        *sink += Rb::pose_rates_from_twist(&p, &x, &twist).map_or(0.0, |v| v[0]);
        *sink += Rb::joint_rates_from_twist(&p, &x, &q, &twist).map_or(0.0, |v| v[0]);
        *sink += Rb::pose_from_rotation(&p, &t, &rotation).map_or(0.0, |v| v[0]);
        let u = UnitQuaternion::from_rotation_matrix(&rotation);
        *sink += Rb::pose_from_quaternion(&p, &t, &u).map_or(0.0, |v| v[0]);
        // Errors allocate nothing either.
        let tilt = Rotation3::from_euler_angles(0.3, 1.4, 0.0);
        *sink += Rb::pose_from_rotation(&p, &t, &tilt).map_or(1.0, |v| v[0]);
        *sink +=
            Rb::pose_rates_from_twist(&p, &x, &SVector::repeat(f64::NAN)).map_or(1.0, |v| v[0]);
    }
}

#[test]
fn frame_functions_allocate_nothing() {
    let mut sink = 0.0;
    let count = allocations_in(|| {
        exercise_frame::<Gs, 6, 2>(SVector::from([0.0, 0.0, 0.7, 0.1, -0.1, 0.0]), &mut sink);
        exercise_frame::<H4, 4, 1>(SVector::from([0.0, 0.0, -0.4, 0.0]), &mut sink);
    });
    println!("allocations in the frame functions: {count} ({sink:.3})");
    assert_eq!(count, 0);
    // The counter works: a Vec allocates.
    assert_eq!(
        allocations_in(|| drop(std::hint::black_box(vec![1u8; 16]))),
        1
    );
}

/// The README's example ("Rotations and twists"), as written there.
#[test]
fn readme_example() -> pkm::Result<()> {
    use pkm::nalgebra::{UnitQuaternion, Vector3};
    use pkm::robots::gough_stewart::Robot as Gs;
    use pkm::{ParallelRobot, RobotFrame};

    let p = Gs::nominal();
    let u = UnitQuaternion::from_euler_angles(0.1, -0.05, 0.2); // from a tracker
    let x = Gs::pose_from_quaternion(&p, &Vector3::new(0.0, 0.0, 0.7), &u)?; // [x, y, z, roll, pitch, yaw]
    let q = Gs::ikm(&p, &x)?;
    let jt = Gs::twist_jacobian(&p, &x, &q)?; // (tdot, omega) = jt qdot, 6 x 6
    let twist = jt * pkm::nalgebra::Vector6::repeat(0.01); // legs at 10 mm/s
    let qdot = Gs::joint_rates_from_twist(&p, &x, &q, &twist)?; // and back: 0.01 each
    let x_back = Gs::pose_from_rotation(&p, &Vector3::new(0.0, 0.0, 0.7), &Gs::rotation(&p, &x)?)?;
    assert!((x.fixed_rows::<3>(3) - SVector::<f64, 3>::new(0.1, -0.05, 0.2)).amax() < 1e-12);
    assert!((qdot - SVector::<f64, 6>::repeat(0.01)).amax() < 1e-12);
    assert!((x_back - x).amax() < 1e-12);
    Ok(())
}

/// Arbitrary finite matrices (not rotations, some tiny or huge) with far positions: refused
/// as not rotations, never a panic nor a pose.
#[test]
fn pose_helpers_on_arbitrary_input() {
    let (p, mut rng) = (Gs::nominal(), Rng::new(17));
    let mut outcomes = std::collections::BTreeMap::<String, usize>::new();
    for k in 0..400 {
        let scale = [1.0, 1e-300, 1e300, 0.0][k % 4];
        let m = SMatrix::<f64, 3, 3>::from_fn(|_, _| rng.uniform(-1.0, 1.0) * scale);
        let t = Vector3::from_fn(|_, _| rng.uniform(-1e3, 1e3));
        let result = Gs::pose_from_rotation(&p, &t, &Rotation3::from_matrix_unchecked(m));
        if let Ok(x) = result {
            assert!(x.iter().all(|v| v.is_finite()), "{x}");
        }
        let name = result.map_or_else(|e| format!("{e:?}"), |_| "Ok".into());
        let name = name
            .split([' ', '{'])
            .next()
            .unwrap_or_default()
            .to_string();
        *outcomes.entry(name).or_default() += 1;
    }
    println!("arbitrary matrices: {outcomes:?}");
    // None of them is a rotation, and that is what each one is refused for.
    assert_eq!(outcomes.get("Unrepresentable"), Some(&400), "{outcomes:?}");
}

/// The compiler recognises the two conventions, and their closed forms give the angles back
/// (200 random Z-Y-X rotations with |pitch| < 90 deg, 200 about z), before any Newton step.
#[test]
fn conventions_are_recognised_and_solved_in_closed_form() {
    use pkm::rotation::Convention;
    let zyx = Convention::ZyxFixed {
        roll: 3,
        pitch: 4,
        yaw: 5,
    };
    assert_eq!(<Gs as RobotFrame<f64, 6, 2>>::CONVENTION, zyx);
    let about_z = Convention::Axis { axis: 2, angle: 3 };
    assert_eq!(<H4 as RobotFrame<f64, 4, 1>>::CONVENTION, about_z);
    let mut rng = Rng::new(19);
    let (mut gs, mut h4) = (0.0f64, 0.0f64);
    for _ in 0..200 {
        let half_turn = core::f64::consts::PI;
        let x = SVector::<f64, 6>::from_fn(|k, _| match k {
            4 => rng.uniform(-0.49 * half_turn, 0.49 * half_turn),
            3 | 5 => rng.uniform(-half_turn, half_turn),
            _ => 0.0,
        });
        let start = zyx.start(gs_reference(&x).matrix(), SVector::<f64, 6>::zeros());
        gs = gs.max((start - x).amax());
        let y = SVector::<f64, 4>::from([0.0, 0.0, 0.0, rng.uniform(-half_turn, half_turn)]);
        let start = about_z.start(h4_reference(&y).matrix(), SVector::<f64, 4>::zeros());
        h4 = h4.max((start - y).amax());
    }
    both_below("closed-form angles", [gs, h4], 1e-12);
}
