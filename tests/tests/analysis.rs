//! The singularities of `pkm::analysis` against the analytic ones of the literature, at
//! configurations placed exactly there and on the way to them.
//!
//! Definitions (Gosselin and Angeles, "Singularity analysis of closed-loop kinematic chains",
//! IEEE Trans. Robotics and Automation 6(3), 1990): with the closures `f(x, q) = 0`, a
//! *serial* (type I) singularity is where `J_q = -df/dq` is singular, a *parallel* (type II)
//! one where `J_x = df/dx` is. For the closures of a Delta, `f_i = |P_i - E_i|^2 - l_i^2`, row
//! `i` of `J_x` is `2 (P_i - E_i)`, the forearm, and `-df_i/dq_i = 2 (P_i - E_i) . dE_i/dq_i`;
//! hence the results of Pierrot, Reynaud and Fournier ("DELTA: a simple and efficient
//! parallel robot", Robotica 8(2), 1990) checked here, for the rotary Delta and the linear one:
//! - **parallel**: the three forearms (rods) coplanar: the platform point lies in the plane of
//!   the three sphere centres, where the forward kinematics' two solutions merge;
//! - **serial**: an arm and its forearm aligned (rotary: `dE/dq` is normal to the arm), or a
//!   rod normal to its rail (linear: `dE/dq` is the rail direction).
//!
//! Each is checked at a configuration built here by its own formulas (no IKM of pkm): the
//! conditioning is zero to rounding there, and it goes to zero (the condition number to
//! infinity) along a path into it, at the rate the geometry gives (`sqrt(d)` at a reach limit,
//! `d` across a parallel singularity).

use nalgebra::Vector3;
use pkm::ParallelRobot;
use pkm::analysis::{
    FigureConfig, FigureWork, MapModel, PoseClass, PoseFigures, PoseJacobians,
    configuration_figures, pose_figures,
};
use pkm::calibration::RobotModel;
use pkm::robots::{delta, linear_delta};

type V3 = Vector3<f64>;
type DeltaModel = RobotModel<delta::Robot, 3, 1>;
type PrinterModel = RobotModel<linear_delta::Robot, 3, 1>;

/// The figures of `model` at the configuration `(x, q)` (its Jacobians, not its IKM).
fn at_configuration(model: &dyn MapModel, x: &V3, q: &V3) -> PoseFigures {
    let robot = model.robot();
    let mut work = PoseJacobians::zeros(3, robot.sensors.len());
    model
        .jacobians_at(x.as_slice(), q.as_slice(), &mut work)
        .expect("finite Jacobians");
    configuration_figures(
        &robot,
        &work,
        &FigureConfig::default(),
        &mut FigureWork::default(),
    )
}

/// The figures at pose `x` through the model's IKM.
fn at_pose(model: &dyn MapModel, x: &V3) -> PoseFigures {
    let robot = model.robot();
    let mut work = PoseJacobians::zeros(3, robot.sensors.len());
    pose_figures(
        model,
        &robot,
        x.as_slice(),
        &FigureConfig::default(),
        &mut work,
        &mut FigureWork::default(),
    )
}

/// Circumcentre and circumradius of a triangle in space.
fn circumcircle(a: &V3, b: &V3, c: &V3) -> (V3, f64) {
    let (u, v) = (b - a, c - a);
    let w = u.cross(&v);
    let centre = a
        + (w.cross(&u) * v.norm_squared() + v.cross(&w) * u.norm_squared())
            / (2.0 * w.norm_squared());
    (centre, (centre - a).norm())
}

/// Bisection of `f` on `[lo, hi]` (a sign change) to the last bit.
fn root(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let positive_at_lo = f(lo) > 0.0;
    assert_ne!(positive_at_lo, f(hi) > 0.0, "no sign change");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid == lo || mid == hi {
            break;
        }
        if (f(mid) > 0.0) == positive_at_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Ratios `g(d_k) / rate(d_k)` along `distances` are constant within 10 % (the figure goes
/// to zero at that rate), and the figure shrinks with `d`.
fn assert_rate(values: &[(f64, f64)], rate: impl Fn(f64) -> f64, what: &str) {
    let ratios: Vec<f64> = values.iter().map(|(d, g)| g / rate(*d)).collect();
    let shown: Vec<String> = values
        .iter()
        .map(|(d, g)| format!("({d:.0e}, {g:.4e})"))
        .collect();
    println!(
        "{what}: (distance, figure) {}, figure / rate {ratios:.4?}",
        shown.join(" ")
    );
    for pair in values.windows(2) {
        assert!(pair[1].1 < pair[0].1, "{what}: not decreasing: {values:?}");
    }
    let (lo, hi) = ratios.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), r| {
        (lo.min(*r), hi.max(*r))
    });
    assert!(hi / lo < 1.1, "{what}: rate not held: {ratios:?}");
}

// --- The rotary Delta (robots/delta.robot, Williams' IRB 360 geometry) ---

const SB: f64 = 0.567;
const SP: f64 = 0.076;
const ARM: f64 = 0.524;
const FOREARM: f64 = 1.244;
const ALPHA_DEG: [f64; 3] = [-90.0, 30.0, 150.0];

fn arm_direction(i: usize) -> V3 {
    let a = ALPHA_DEG[i].to_radians();
    V3::new(a.cos(), a.sin(), 0.0)
}

/// `wB - uP`: the horizontal offset of the sphere centres from the elbow circles' axes.
fn radial_offset() -> f64 {
    SB / (2.0 * 3f64.sqrt()) - SP / 3f64.sqrt()
}

/// Centre of chain `i`'s sphere for the platform centre at arm angle `theta`: `E_i - uP a_i`.
fn delta_sphere_centre(i: usize, theta: f64) -> V3 {
    let a = arm_direction(i);
    a * (radial_offset() + ARM * theta.cos()) - V3::z() * (ARM * theta.sin())
}

/// The arm angle of chain `i` at platform centre `d` nearest to `near` (the two roots of
/// `A cos t + B sin t = C`).
fn delta_joint(i: usize, d: &V3, near: f64) -> f64 {
    let a = arm_direction(i);
    let v = d + a * (-radial_offset());
    let (ca, cb) = (v.dot(&a), -v.z);
    let c = (v.norm_squared() + ARM * ARM - FOREARM * FOREARM) / (2.0 * ARM);
    let base = cb.atan2(ca);
    let spread = (c / ca.hypot(cb)).clamp(-1.0, 1.0).acos();
    let wrap = |t: f64| {
        (t - near + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
            + near
    };
    let (r1, r2) = (wrap(base + spread), wrap(base - spread));
    if (r1 - near).abs() <= (r2 - near).abs() {
        r1
    } else {
        r2
    }
}

#[test]
fn delta_geometry_is_the_model_files() {
    let p = delta::Params::<f64>::nominal();
    let slots: Vec<f64> = (0..delta::Robot::PARAM_NAMES.len())
        .map(|s| <delta::Robot as ParallelRobot<f64, 3, 1>>::param(&p, s).unwrap_or(f64::NAN))
        .collect();
    let expected = [SB, SP, ARM, ARM, ARM, FOREARM, FOREARM, FOREARM];
    assert_eq!(slots.len(), expected.len());
    for (a, b) in slots.iter().zip(expected) {
        assert!((a - b).abs() < 1e-15, "{slots:?}");
    }
}

/// Arms and forearms aligned at full stretch below the base centre: the reach limit, where
/// `dE_i/dtheta_i` is normal to the forearm for every chain.
#[test]
fn delta_serial_singularity_where_arm_and_forearm_align() {
    let model = DeltaModel::new();
    // The platform point P_i = uP a_i on the line of the arm, at distance arm + forearm.
    let theta = (-radial_offset() / (ARM + FOREARM)).acos();
    let z = -(ARM + FOREARM) * theta.sin();
    let at = at_configuration(&model, &V3::new(0.0, 0.0, z), &V3::repeat(theta));
    println!("at the stretched pose z = {z:.6} m: {at:?}");
    assert_eq!(at.class, PoseClass::NearSerialSingularity);
    assert!(at.serial_conditioning < 1e-12, "{}", at.serial_conditioning);
    // The stretched forearms converge, far from coplanar.
    assert!(
        at.parallel_conditioning > 0.04,
        "{}",
        at.parallel_conditioning
    );
    // Up the axis by d, through the IKM: the angle between arm and forearm grows as sqrt(d).
    let values: Vec<(f64, f64)> = [1e-2, 1e-4, 1e-6, 1e-8]
        .iter()
        .map(|d| {
            let f = at_pose(&model, &V3::new(0.0, 0.0, z + d));
            assert!(f.class.is_reachable(), "{d}: {:?}", f.class);
            (*d, f.serial_conditioning)
        })
        .collect();
    assert_rate(&values, f64::sqrt, "delta serial conditioning");
    // All three chains at once: J shrinks as a whole (the tool stops moving with the motors).
    let speed = |d: f64| {
        at_pose(&model, &V3::new(0.0, 0.0, z + d))
            .velocity_amplification
            .1
    };
    let ratio = speed(1e-8) / speed(1e-6);
    assert!(
        (0.09..0.11).contains(&ratio),
        "speed ratio {ratio} (sqrt: 0.1)"
    );
}

/// Arms 1 and 2 horizontal and arm 3 turned up behind its motor until the triangle of sphere
/// centres has the forearm's length as circumradius: the platform centre (below the base, in
/// the declared range) is the circumcentre, in the plane of the centres, and the three
/// forearms lie in it.
#[test]
fn delta_parallel_singularity_where_the_forearms_are_coplanar() {
    let model = DeltaModel::new();
    let circumradius = |t: f64| {
        circumcircle(
            &delta_sphere_centre(0, 0.0),
            &delta_sphere_centre(1, 0.0),
            &delta_sphere_centre(2, t),
        )
        .1
    };
    let theta3 = root(
        |t| circumradius(t) - FOREARM,
        -180f64.to_radians(),
        -150f64.to_radians(),
    );
    let (d, _) = circumcircle(
        &delta_sphere_centre(0, 0.0),
        &delta_sphere_centre(1, 0.0),
        &delta_sphere_centre(2, theta3),
    );
    let q = V3::new(0.0, 0.0, theta3);
    let closure = (0..3)
        .map(|i| ((d - delta_sphere_centre(i, q[i])).norm() - FOREARM).abs())
        .fold(0.0, f64::max);
    assert!(closure < 1e-12, "closure {closure:e}");
    assert!((-1.8..0.0).contains(&d.z), "{d:?}");
    let at = at_configuration(&model, &d, &q);
    println!(
        "theta3 = {:.4} deg, platform {d:?}: {at:?}",
        theta3.to_degrees()
    );
    assert_eq!(at.class, PoseClass::NearParallelSingularity);
    assert!(
        at.parallel_conditioning < 1e-9,
        "{}",
        at.parallel_conditioning
    );
    // Off the plane of the centres by d: the forearms tilt out of it by about d / l.
    let normal = (delta_sphere_centre(1, 0.0) - delta_sphere_centre(0, 0.0))
        .cross(&(delta_sphere_centre(2, theta3) - delta_sphere_centre(0, 0.0)))
        .normalize();
    let values: Vec<(f64, f64)> = [1e-3, 1e-5, 1e-7]
        .iter()
        .map(|s| {
            let x = d + normal * *s;
            let q = V3::from_fn(|i, _| delta_joint(i, &x, q[i]));
            (*s, at_configuration(&model, &x, &q).parallel_conditioning)
        })
        .collect();
    assert_rate(&values, |d| d, "delta parallel conditioning");
}

// --- The linear Delta (robots/linear_delta.robot: towers at 210, 330, 90 deg) ---

const TOWER_DEG: [f64; 3] = [210.0, 330.0, 90.0];
const DELTA_RADIUS: f64 = 0.105;
const ROD: f64 = 0.215;

fn tower(i: usize) -> V3 {
    let a = TOWER_DEG[i].to_radians();
    V3::new(DELTA_RADIUS * a.cos(), DELTA_RADIUS * a.sin(), 0.0)
}

/// Carriage height of tower `i` for the nozzle at `n`, the root on the side `sign`.
fn carriage(i: usize, n: &V3, sign: f64) -> f64 {
    let h = n - tower(i);
    n.z + sign * (ROD * ROD - h.x * h.x - h.y * h.y).sqrt()
}

/// Rod 1 horizontal (the nozzle at the rod's length from tower 1, at the carriage's height):
/// `dE/dq` is the rail, normal to the rod.
#[test]
fn linear_delta_serial_singularity_where_a_rod_is_normal_to_its_rail() {
    let model = PrinterModel::new();
    let out = -tower(0).normalize();
    let at_distance = |reach: f64| {
        let mut n = tower(0) + out * reach;
        n.z = 0.1;
        n
    };
    let n = at_distance(ROD);
    let q = V3::new(n.z, carriage(1, &n, 1.0), carriage(2, &n, 1.0));
    let at = at_configuration(&model, &n, &q);
    println!("nozzle {n:?}: {at:?}");
    assert_eq!(at.class, PoseClass::NearSerialSingularity);
    assert!(at.serial_conditioning < 1e-12, "{}", at.serial_conditioning);
    assert!(
        at.parallel_conditioning > 0.1,
        "{}",
        at.parallel_conditioning
    );
    let values: Vec<(f64, f64)> = [1e-3, 1e-5, 1e-7, 1e-9]
        .iter()
        .map(|d| {
            let f = at_pose(&model, &at_distance(ROD - d));
            assert!(f.class.is_reachable(), "{d}: {:?}", f.class);
            (*d, f.serial_conditioning)
        })
        .collect();
    assert_rate(&values, f64::sqrt, "linear delta serial conditioning");
}

/// Carriages 1 and 2 at height 0 and carriage 3 raised until the carriages' circumradius is
/// the rod length: the nozzle at the circumcentre, the rods coplanar.
#[test]
fn linear_delta_parallel_singularity_where_the_rods_are_coplanar() {
    let model = PrinterModel::new();
    let carriages = |h: f64| [tower(0), tower(1), tower(2) + V3::z() * h];
    let radius = |h: f64| {
        let [a, b, c] = carriages(h);
        circumcircle(&a, &b, &c).1
    };
    let h = root(|h| radius(h) - ROD, 0.0, 2.0);
    let [a, b, c] = carriages(h);
    let (n, _) = circumcircle(&a, &b, &c);
    let q = V3::new(0.0, 0.0, h);
    let at = at_configuration(&model, &n, &q);
    println!("carriage 3 at {h:.6} m, nozzle {n:?}: {at:?}");
    assert_eq!(at.class, PoseClass::NearParallelSingularity);
    assert!(
        at.parallel_conditioning < 1e-9,
        "{}",
        at.parallel_conditioning
    );
    let normal = (b - a).cross(&(c - a)).normalize();
    let signs = V3::from_fn(|i, _| (q[i] - n.z).signum());
    let values: Vec<(f64, f64)> = [1e-3, 1e-5, 1e-7]
        .iter()
        .map(|s| {
            let x = n + normal * *s;
            let q = V3::from_fn(|i, _| carriage(i, &x, signs[i]));
            (*s, at_configuration(&model, &x, &q).parallel_conditioning)
        })
        .collect();
    assert_rate(&values, |d| d, "linear delta parallel conditioning");
}
