//! The measurement kinds and priors of an identification on a toy planar model: the distance
//! and prior rows against central differences, the maximum a posteriori fit, the weak
//! directions, the gauge, and the held-out check.

use nalgebra::{DMatrix, DVector};

use super::analysis::analysed_at;
use super::problem::Problem;
use super::*;
use crate::error::Error;

/// `f = [x0 p0 - q0 - p2, x1 + p1 x0 - q1]`: a planar tool; `p2` shifts the whole frame
/// along x (a gauge for distances), `p1` couples the two coordinates.
struct Toy {
    tolerances: Vec<Option<(f64, f64)>>,
}

impl CalibrationModel for Toy {
    fn name(&self) -> String {
        "toy".into()
    }
    fn pose_names(&self) -> Vec<String> {
        vec!["x".into(), "y".into()]
    }
    fn joint_names(&self) -> Vec<String> {
        vec!["q1".into(), "q2".into()]
    }
    fn param_names(&self) -> Vec<String> {
        vec!["a".into(), "b".into(), "c".into()]
    }
    fn pose_is_angle(&self) -> Vec<bool> {
        vec![false, false]
    }
    fn sensors(&self) -> Vec<SensorSpec> {
        Vec::new()
    }
    fn nominal(&self) -> Vec<f64> {
        vec![2.0, 0.1, 0.0]
    }
    fn tolerances(&self) -> Vec<Option<(f64, f64)>> {
        self.tolerances.clone()
    }
    fn ikm(&self, p: &[f64], x: &[f64]) -> Result<Vec<f64>, Error> {
        Ok(vec![x[0] * p[0] - p[2], x[1] + p[1] * x[0]])
    }
    fn linearise(&self, p: &[f64], x: &[f64], q: &[f64]) -> Result<Linearisation, Error> {
        Ok(Linearisation {
            f: DVector::from_vec(vec![x[0] * p[0] - q[0] - p[2], x[1] + p[1] * x[0] - q[1]]),
            jx: DMatrix::from_row_slice(2, 2, &[p[0], 0.0, p[1], 1.0]),
            jq: DMatrix::identity(2, 2),
            fp: DMatrix::from_row_slice(2, 3, &[x[0], 0.0, -1.0, 0.0, x[0], 0.0]),
            h: DVector::zeros(0),
            hx: DMatrix::zeros(0, 2),
            hq: DMatrix::zeros(0, 2),
            hp: DMatrix::zeros(0, 3),
        })
    }
}

fn toy() -> Toy {
    Toy {
        tolerances: vec![Some((-0.1, 0.1)), Some((-0.02, 0.04)), Some((-0.01, 0.01))],
    }
}

/// Observations of the robot `truth` at `poses`, with the coordinates `measured` given.
fn observations(truth: &[f64], poses: &[[f64; 2]], measured: [bool; 2]) -> Vec<Observation> {
    let model = toy();
    poses
        .iter()
        .map(|x| {
            let mut o = Observation::motors(model.ikm(truth, x).unwrap_or_default(), 2, 0);
            for j in 0..2 {
                if measured[j] {
                    o.pose[j] = Some(Measured::new(x[j]));
                }
            }
            o
        })
        .collect()
}

const POSES: [[f64; 2]; 4] = [[0.1, 0.2], [0.4, -0.1], [-0.3, 0.3], [0.2, 0.5]];

fn distances(truth: &[f64]) -> Vec<Distance> {
    let model = toy();
    let at = |x: [f64; 2]| model.fkm(truth, &model.ikm(truth, &x).unwrap_or_default(), &x);
    let mut out = Vec::new();
    for (a, b) in [(0, 1), (1, 2), (2, 3), (0, 3)] {
        let (xa, xb) = (at(POSES[a]).unwrap(), at(POSES[b]).unwrap());
        let value = ((xa[0] - xb[0]).powi(2) + (xa[1] - xb[1]).powi(2)).sqrt();
        out.push(Distance {
            a,
            b,
            value,
            sigma: None,
        });
    }
    out
}

#[test]
fn distance_and_prior_rows_match_central_differences() {
    let model = toy();
    let truth = [2.05, 0.12, 0.004];
    let obs = observations(&truth, &POSES, [false, true]);
    let dist = distances(&truth);
    let config = CalibrationConfig::default();
    let problem =
        Problem::unchecked_count(&model, Measurements::new(&obs, &dist), &config).unwrap();
    let p = [2.01, 0.11, 0.002];
    let at = problem.evaluate_first(&p).unwrap();
    assert_eq!((at.data_rows, at.residual.len()), (8, 11));
    let h = 1e-6;
    for c in 0..3 {
        let (mut up, mut down) = (p, p);
        up[c] += h;
        down[c] -= h;
        let (ru, rd) = (
            problem.evaluate_first(&up).unwrap().residual,
            problem.evaluate_first(&down).unwrap().residual,
        );
        for r in 0..at.residual.len() {
            let numeric = (ru[r] - rd[r]) / (2.0 * h);
            let analytic = at.jacobian[(r, c)];
            let row = at.jacobian.row(r).amax();
            assert!(
                (numeric - analytic).abs() <= 1e-6 * (1.0 + row),
                "row {r}, slot {c}: {analytic} against {numeric}"
            );
        }
    }
}

#[test]
fn priors_let_fewer_values_than_slots_calibrate_and_name_the_unseen_directions() {
    let model = toy();
    let truth = [2.05, 0.12, 0.004];
    // Only the distances: three slots, four values, and c (a shift of the frame) unseen.
    let obs = observations(&truth, &POSES, [false, false]);
    let dist = distances(&truth);
    let data = Measurements::new(&obs, &dist);
    let cal = identify(
        &model,
        &model.nominal(),
        data,
        &CalibrationConfig::default(),
    )
    .unwrap();
    let report = &cal.identifiability;
    assert_eq!(report.priors, ["a", "b", "c"]);
    assert_eq!(report.gauges.len(), 1, "{report}");
    // c moves x by dc / a and y by -b dc / a: along (0.995, -0.100).
    assert_eq!(
        report.gauges[0].motion,
        "a translation of the whole frame along the axis (0.995, -0.100, 0.000)"
    );
    assert_eq!(report.gauges[0].terms, [("c".to_owned(), 1.0)]);
    assert!(
        report
            .to_string()
            .contains("no measurement sees a translation"),
        "{report}"
    );
    // c stays at its prior's centre; a is seen by the distances.
    assert!((cal.params[2] - 0.0).abs() < 1e-12, "{:?}", cal.params);
    assert!((cal.params[0] - truth[0]).abs() < 1e-6, "{:?}", cal.params);
    // Without priors the same data are too few.
    let least_squares = CalibrationConfig {
        priors: false,
        ..CalibrationConfig::default()
    };
    let e = identify(
        &model,
        &model.nominal(),
        Measurements::new(&obs[..2], &dist[..1]),
        &least_squares,
    )
    .unwrap_err();
    assert!(
        matches!(e, CalibrationError::TooFewObservations { .. }),
        "{e}"
    );
    // A weak direction: b seen only by one y measurement of a pose near x = 0.
    let few = observations(&truth, &[[1e-3, 0.2]], [false, true]);
    let (_, _, analysis) = analysed_at(
        &model,
        Measurements::new(&few, &[]),
        &CalibrationConfig::default(),
        &model.nominal(),
    )
    .unwrap();
    let weak = &analysis.report.weak_directions;
    assert!(
        weak.iter()
            .any(|w| w.slot == "b" && w.posterior_spread > 0.99 * w.prior_spread),
        "{}",
        analysis.report
    );
}

#[test]
fn the_held_out_check_sees_a_real_correction_and_refuses_noise() {
    let model = toy();
    let nominal = model.nominal();
    let grid: Vec<[f64; 2]> = (0..12)
        .map(|k| {
            let t = f64::from(k);
            [0.5 * (0.7 * t).sin(), 0.5 * (1.3 * t).cos()]
        })
        .collect();
    let config = CalibrationConfig {
        priors: false,
        ..CalibrationConfig::default()
    };
    let wrong = [2.05, 0.12, 0.004];
    let obs = observations(&wrong, &grid, [true, true]);
    let check = cross_validate(&model, &nominal, &obs, &config, 4).unwrap();
    assert!(
        check.improves() && check.fitted_rms < 1e-6 * check.start_rms,
        "{check:?}"
    );
    assert_eq!((check.folds, check.held_out), (4, 24));
    // At the nominal geometry with noise on every value: nothing to correct.
    let mut noisy = observations(&nominal, &grid, [true, true]);
    let mut rng = pkm_rng::Rng::new(3);
    for o in &mut noisy {
        for m in o.pose.iter_mut().flatten() {
            m.value += 2e-5 * rng.normal();
        }
    }
    let check = cross_validate(&model, &nominal, &noisy, &config, 4).unwrap();
    assert!(!check.improves(), "{check:?}");
}

#[test]
fn bad_distances_are_typed_errors() {
    let model = toy();
    let obs = observations(&model.nominal(), &POSES, [true, true]);
    let config = CalibrationConfig::default();
    let run = |d: Distance| {
        identify(
            &model,
            &model.nominal(),
            Measurements::new(&obs, &[d]),
            &config,
        )
    };
    let d = Distance {
        a: 0,
        b: 7,
        value: 0.1,
        sigma: None,
    };
    assert!(matches!(
        run(d),
        Err(CalibrationError::UnknownObservation {
            distance: 0,
            observation: 7,
            observations: 4
        })
    ));
    assert!(matches!(
        run(Distance { b: 0, ..d }),
        Err(CalibrationError::BadDistance { .. })
    ));
    assert!(matches!(
        run(Distance {
            b: 1,
            value: -1.0,
            ..d
        }),
        Err(CalibrationError::BadDistance { .. })
    ));
    assert!(matches!(
        run(Distance {
            b: 1,
            sigma: Some(0.0),
            ..d
        }),
        Err(CalibrationError::BadSigma { .. })
    ));
}
