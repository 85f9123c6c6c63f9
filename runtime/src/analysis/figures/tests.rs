//! The allocation-free figures against a direct computation of the definitions with
//! nalgebra's SVD, LU and Cholesky on dynamic matrices, over random robots and Jacobians.

use nalgebra::{DMatrix, DVector};
use pkm_rng::Rng;

use super::{Accuracy, FigureConfig, FigureWork, PoseClass, figures};
use crate::analysis::model::{MapRobot, MapSensor, PoseJacobians};

/// A robot with `n` coordinates and `r` sensors, kinds and resolutions drawn from `rng`.
fn robot(rng: &mut Rng, n: usize, r: usize) -> MapRobot {
    MapRobot {
        name: "random".into(),
        pose_names: (0..n).map(|i| format!("x{i}")).collect(),
        pose_is_angle: (0..n).map(|_| rng.below(2) == 0).collect(),
        pose_ranges: vec![None; n],
        joint_names: (0..n).map(|i| format!("q{i}")).collect(),
        joint_is_angle: (0..n).map(|_| rng.below(3) != 0).collect(),
        joint_limits: vec![None; n],
        joint_resolutions: (0..n).map(|_| Some(rng.uniform(1e-6, 1e-3))).collect(),
        sensors: (0..r)
            .map(|b| MapSensor {
                name: format!("s{b}"),
                ratio: rng.uniform(-5.0, 5.0),
                resolution: rng.uniform(1e-6, 1e-3),
                weight: rng.uniform(0.2, 3.0),
            })
            .collect(),
    }
}

fn matrix(rng: &mut Rng, rows: usize, cols: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |i, j| {
        rng.uniform(-1.0, 1.0) + if i == j { 0.8 } else { 0.0 }
    })
}

/// The extreme singular values by nalgebra.
fn range(a: &DMatrix<f64>) -> (f64, f64) {
    let s = a.singular_values();
    (s.min(), s.max())
}

/// `max |(a e)_rows|` over the vertices of `|e_j| <= res_j`, and the rms, by enumeration.
fn norms(a: &DMatrix<f64>, res: &[f64], rows: &[usize]) -> (f64, f64) {
    let m = res.len();
    let mut worst: f64 = 0.0;
    for vertex in 0u32..(1 << m) {
        let e = DVector::from_fn(m, |j, _| {
            res[j] * if vertex & (1 << j) == 0 { 1.0 } else { -1.0 }
        });
        let d = a * e;
        worst = worst.max(rows.iter().map(|&i| d[i] * d[i]).sum::<f64>().sqrt());
    }
    let rms = rows
        .iter()
        .map(|&i| (0..m).map(|j| (a[(i, j)] * res[j]).powi(2)).sum::<f64>())
        .sum::<f64>()
        .sqrt();
    (worst, rms)
}

fn accuracy_of(robot: &MapRobot, a: &DMatrix<f64>, res: &[f64]) -> Accuracy {
    let rows = |angle: bool| -> Vec<usize> {
        (0..robot.n())
            .filter(|&i| robot.pose_is_angle[i] == angle)
            .collect()
    };
    let (position_worst, position_rms) = norms(a, res, &rows(false));
    let (rotation_worst, rotation_rms) = norms(a, res, &rows(true));
    Accuracy {
        position_worst,
        position_rms,
        rotation_worst,
        rotation_rms,
    }
}

/// `diag(l for an angle, else 1)`.
fn scales(is_angle: &[bool], l: f64) -> DMatrix<f64> {
    DMatrix::from_diagonal(&DVector::from_iterator(
        is_angle.len(),
        is_angle.iter().map(|&a| if a { l } else { 1.0 }),
    ))
}

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300),
        "{what}: {a} vs {b}"
    );
}

fn close_accuracy(a: Option<Accuracy>, b: Accuracy, what: &str) {
    let a = a.unwrap_or_else(|| panic!("{what}: no accuracy"));
    close(a.position_worst, b.position_worst, what);
    close(a.position_rms, b.position_rms, what);
    close(a.rotation_worst, b.rotation_worst, what);
    close(a.rotation_rms, b.rotation_rms, what);
}

#[test]
fn figures_follow_their_definitions() {
    let mut rng = Rng::new(27);
    let config = FigureConfig::default();
    let l = config.characteristic_length;
    // One work buffer for every case: a bigger robot after a smaller one and back.
    let mut work = FigureWork::default();
    for case in 0..300 {
        let (n, r) = (1 + rng.below(6), rng.below(4));
        let robot = robot(&mut rng, n, r);
        let k = PoseJacobians {
            q: DVector::zeros(n),
            jx: matrix(&mut rng, n, n),
            jq: matrix(&mut rng, n, n),
            hx: matrix(&mut rng, r, n),
            hq: matrix(&mut rng, r, n),
        };
        let ours = figures(&robot, &k, &config, &mut work);
        let what = format!("case {case}, n = {n}, r = {r}");
        let (sx, sq) = (
            scales(&robot.pose_is_angle, l),
            scales(&robot.joint_is_angle, l),
        );
        let (sx_inv, sq_inv) = (
            sx.clone().try_inverse().unwrap(),
            sq.clone().try_inverse().unwrap(),
        );
        let scaled = &k.jx * &sx_inv;
        let dr = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                1.0 / scaled.row(i).norm()
            } else {
                0.0
            }
        });
        let (pmin, pmax) = range(&(&dr * &scaled));
        close(ours.parallel_conditioning, pmin / pmax, &what);
        close(
            ours.serial_conditioning,
            range(&(&dr * &k.jq * &sq_inv)).0,
            &what,
        );
        let j = k.jx.clone().lu().solve(&k.jq).unwrap();
        let (dmin, dmax) = range(&(&sx * &j * &sq_inv));
        close(ours.dexterity, dmin / dmax, &what);
        let (vmin, vmax) = range(&(&sx * &j));
        close(ours.velocity_amplification.0, vmin, &what);
        close(ours.velocity_amplification.1, vmax, &what);
        let res: Vec<f64> = robot.joint_resolutions.iter().map(|v| v.unwrap()).collect();
        close_accuracy(ours.accuracy, accuracy_of(&robot, &j, &res), &what);
        if r == 0 {
            assert_eq!(ours.accuracy_with_sensors, None, "{what}");
            continue;
        }
        // M+ of M = [I; H] with weights diag(1, W): (I + H^T W H)^-1 [I, H^T W].
        let h = &k.hx * &j + &k.hq;
        let w = DMatrix::from_diagonal(&DVector::from_iterator(
            r,
            robot.sensors.iter().map(|s| s.weight),
        ));
        let normal = DMatrix::identity(n, n) + h.transpose() * &w * &h;
        let inverse = normal.cholesky().unwrap().inverse();
        let mut m_plus = DMatrix::zeros(n, n + r);
        m_plus.columns_mut(0, n).copy_from(&inverse);
        m_plus
            .columns_mut(n, r)
            .copy_from(&(&inverse * h.transpose() * &w));
        let mut all = res.clone();
        all.extend(robot.sensors.iter().map(|s| s.resolution / s.ratio.abs()));
        close_accuracy(
            ours.accuracy_with_sensors,
            accuracy_of(&robot, &(&j * m_plus), &all),
            &what,
        );
    }
}

#[test]
fn wrong_shapes_and_singular_jacobians_are_refused_not_panics() {
    let mut rng = Rng::new(3);
    let robot = robot(&mut rng, 3, 1);
    let mut work = FigureWork::default();
    let config = FigureConfig::default();
    let mut k = PoseJacobians::zeros(2, 1);
    assert_eq!(
        figures(&robot, &k, &config, &mut work).class,
        PoseClass::Degenerate
    );
    k = PoseJacobians::zeros(3, 1);
    // A zero row of J_x: no constraint normal.
    k.jq = DMatrix::identity(3, 3);
    assert_eq!(
        figures(&robot, &k, &config, &mut work).class,
        PoseClass::Degenerate
    );
    // Rank 2: a parallel singularity, J undefined.
    k.jx = DMatrix::from_row_slice(3, 3, &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0]);
    let f = figures(&robot, &k, &config, &mut work);
    assert_eq!(f.class, PoseClass::NearParallelSingularity);
    assert!(f.parallel_conditioning < 1e-12, "{f:?}");
    assert!(f.dexterity.is_nan() && f.accuracy.is_none(), "{f:?}");
    k.jx[(0, 0)] = f64::NAN;
    assert_eq!(
        figures(&robot, &k, &config, &mut work).class,
        PoseClass::Degenerate
    );
}
