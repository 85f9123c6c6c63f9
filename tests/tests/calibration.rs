//! Issue 11, item 2: `pkm::calibration` on the H4 with the paper's error draws (in the
//! tolerances of robots/h4.robot, `pkm_sim::errors::ErrorDraw`): noise-free recovery, 3-sigma
//! coverage over 100 noisy draws, static accuracy over the Table 2 grid after calibration, the
//! named unidentifiable combinations (H4's `R[i] - d[i]`, a test model's sum), pose selection,
//! and typed errors.

use pkm::ParallelRobot;
use pkm::calibration::{
    Calibration, CalibrationConfig, CalibrationError, CalibrationModel, Measured, Observation,
    RobotModel, identify, observability, select_poses,
};
use pkm::robots::h4;
use pkm_sim::errors::ErrorDraw;
use pkm_sim::plant::quantise;
use pkm_sim::rng::Rng;

type H4 = h4::Robot;
type Model = RobotModel<H4, 4, 1>;

/// Motor encoders: 2^20 counts per revolution (the simulation's quantised plant).
const MOTOR_COUNT: f64 = std::f64::consts::TAU / 1_048_576.0;
/// Laser tracker noise: 0.02 mm on x, y, z and 0.005 deg on theta.
const TRACKER_XYZ: f64 = 2e-5;
const TRACKER_THETA: f64 = 0.005 * std::f64::consts::PI / 180.0;

/// The Table 2 grid of the simulation: x, y in -100..100 mm step 50, z -450..-350 mm step 25,
/// the gripper angle 4 theta in -2pi/3..2pi/3 step pi/3 (theta -30..30 deg step 15): 625
/// locations.
fn table2_grid() -> Vec<[f64; 4]> {
    pkm_sim::experiment::table2_grid()
        .iter()
        .map(|x| [x[0], x[1], x[2], x[3]])
        .collect()
}

/// True parameter slots of draw `seed`: nominal plus the paper's uniform errors.
fn true_slots(seed: u64) -> Vec<f64> {
    let draw = ErrorDraw::sample::<H4, 4, 1>(&mut Rng::new(seed));
    Model::slots(&draw.apply::<H4, 4, 1>(&H4::nominal()))
}

/// Noise of a simulated measurement campaign.
#[derive(Clone, Copy)]
struct Noise {
    tracker: bool,
    quantised: bool,
}

/// Exact motors, tracker and gripper readings.
const NOISE_FREE: Noise = Noise {
    tracker: false,
    quantised: false,
};

/// The robot (true slots `truth`) commanded to each pose of `poses`: its quantised motors,
/// the tracker's x, y, z, theta and the gripper reading, with noise from `rng`.
fn campaign(truth: &[f64], poses: &[[f64; 4]], noise: Noise, rng: &mut Rng) -> Vec<Observation> {
    let p = Model::params(truth).unwrap();
    poses
        .iter()
        .map(|x| {
            let xv = pkm::nalgebra::Vector4::from(*x);
            let q_true = H4::ikm(&p, &xv).unwrap();
            let q: Vec<f64> = q_true
                .iter()
                .map(|v| {
                    if noise.quantised {
                        quantise(*v, MOTOR_COUNT)
                    } else {
                        *v
                    }
                })
                .collect();
            // The robot sits where its true motors put it; the encoders read them quantised.
            let pose = x
                .iter()
                .enumerate()
                .map(|(j, v)| {
                    let sigma = if j == 3 { TRACKER_THETA } else { TRACKER_XYZ };
                    let e = if noise.tracker {
                        sigma * rng.normal()
                    } else {
                        0.0
                    };
                    Some(Measured::with_sigma(v + e, sigma))
                })
                .collect();
            let reading = H4::rkm(&p, &xv, &q_true)[0];
            let resolution = h4::SENSORS[0].resolution;
            let reading = if noise.quantised {
                quantise(reading, resolution)
            } else {
                reading
            };
            Observation {
                q,
                pose,
                readings: vec![Some(Measured::new(reading))],
            }
        })
        .collect()
}

/// Weighted least squares without the priors of the declared tolerances: what these tests
/// examine is what the data alone identify (the priors are tested in `with_the_priors_...`).
fn least_squares() -> CalibrationConfig {
    CalibrationConfig {
        priors: false,
        ..CalibrationConfig::default()
    }
}

fn config(noise: Noise) -> CalibrationConfig {
    CalibrationConfig {
        motor_sigma: if noise.quantised {
            vec![MOTOR_COUNT / 12f64.sqrt(); 4]
        } else {
            Vec::new()
        },
        ..least_squares()
    }
}

/// The true slots expressed in the identified parametrisation: moved along each invisible
/// direction until its held slot has its starting (nominal) value, so they predict exactly
/// what the true geometry predicts.
fn equivalent_truth(truth: &[f64], start: &[f64], cal: &Calibration) -> Vec<f64> {
    let names = Model::new().param_names();
    let slot = |n: &str| names.iter().position(|m| m == n).unwrap();
    let mut out = truth.to_vec();
    for d in &cal.identifiability.null_directions {
        let (held, coef) = d
            .terms
            .iter()
            .find(|(n, _)| cal.identifiability.held.contains(n))
            .unwrap();
        let c = (start[slot(held)] - truth[slot(held)]) / coef;
        for (n, k) in &d.terms {
            out[slot(n)] += c * k;
        }
    }
    out
}

/// Static accuracy of slots `used` of `model` on the robot `truth` over `grid`: for each
/// location x_d, q = IKM(used, x_d), actual = FKM(truth, q); (mean |xyz error|, theta rms).
fn static_accuracy(
    model: &impl CalibrationModel,
    grid: &[[f64; 4]],
    used: &[f64],
    truth: &[f64],
) -> (f64, f64) {
    let (mut xyz, mut theta2) = (0.0, 0.0);
    for x in grid {
        let q = model.ikm(used, x).unwrap();
        let actual = model.fkm(truth, &q, x).unwrap();
        xyz += (0..3)
            .map(|j| (actual[j] - x[j]).powi(2))
            .sum::<f64>()
            .sqrt();
        theta2 += (actual[3] - x[3]).powi(2);
    }
    let n = grid.len() as f64;
    (xyz / n, (theta2 / n).sqrt())
}

/// Noise-free observations of the robot `truth` at every location of `grid`: the
/// candidates of pose selection.
fn grid_candidates(truth: &[f64], grid: &[[f64; 4]]) -> Vec<Observation> {
    campaign(truth, grid, NOISE_FREE, &mut Rng::new(0))
}

/// 50 calibration poses chosen by greedy D-optimal selection from the Table 2 grid, at the
/// nominal geometry.
fn selected_poses(k: usize) -> Vec<[f64; 4]> {
    let model = Model::new();
    let nominal = model.nominal();
    let grid = table2_grid();
    let candidates = grid_candidates(&nominal, &grid);
    let chosen = select_poses(&model, &nominal, &candidates, k, &least_squares()).unwrap();
    chosen.iter().map(|&i| grid[i]).collect()
}

#[test]
fn noise_free_data_recover_the_identifiable_set_to_1e_9_and_name_r_minus_d() {
    let model = Model::new();
    let nominal = model.nominal();
    let names = model.param_names();
    let poses = selected_poses(50);
    for seed in [1, 2, 3] {
        let truth = true_slots(seed);
        let obs = campaign(&truth, &poses, NOISE_FREE, &mut Rng::new(seed));
        let cal = identify(&model, &nominal, &obs, &least_squares()).unwrap();
        let report = &cal.identifiability;
        assert_eq!(report.rank, 13, "{report}");
        assert_eq!(report.null_directions.len(), 4, "{report}");
        for i in 1..=4 {
            let seen = format!("R[{i}] - d[{i}]");
            assert!(
                report
                    .null_directions
                    .iter()
                    .any(|d| d.seen.as_deref() == Some(seen.as_str())),
                "{seen} missing from\n{report}"
            );
            assert!(report.to_string().contains(&seen));
        }
        let equivalent = equivalent_truth(&truth, &nominal, &cal);
        let worst = (0..names.len())
            .map(|s| (cal.params[s] - equivalent[s]).abs())
            .fold(0.0f64, f64::max);
        // R[i] - d[i] directly, whichever of the pair was held.
        let slot = |n: String| names.iter().position(|m| *m == n).unwrap();
        let worst_difference = (1..=4)
            .map(|i| {
                let (r, d) = (slot(format!("R[{i}]")), slot(format!("d[{i}]")));
                ((cal.params[r] - cal.params[d]) - (truth[r] - truth[d])).abs()
            })
            .fold(0.0f64, f64::max);
        println!(
            "draw {seed}: {} iterations, worst slot error {worst:.2e} m, worst R-d error \
             {worst_difference:.2e} m, residual rms before {:.3e} m after {:.3e} m",
            cal.iterations,
            cal.residuals_before.rms("pose translation").unwrap(),
            cal.residuals_after.rms("pose translation").unwrap(),
        );
        assert!(worst <= 1e-9 && worst_difference <= 1e-9);
        // Held slots keep their start values and have no sigma.
        for h in &report.held {
            let s = slot(h.clone());
            assert_eq!(cal.params[s], nominal[s]);
            assert!(cal.sigma[s].is_nan());
        }
    }
    println!(
        "{}",
        identify(
            &model,
            &nominal,
            &campaign(&true_slots(1), &poses, NOISE_FREE, &mut Rng::new(1)),
            &least_squares()
        )
        .unwrap()
        .identifiability
    );
}

#[test]
fn hundred_noisy_draws_cover_3_sigma_and_reach_the_static_accuracy_targets() {
    const DRAWS: u64 = 100;
    let started = std::time::Instant::now();
    let model = Model::new();
    let nominal = model.nominal();
    let names = model.param_names();
    let grid = table2_grid();
    let poses = selected_poses(50);
    let noise = Noise {
        tracker: true,
        quantised: true,
    };
    let cfg = config(noise);
    let mut inside = vec![0usize; names.len()];
    let mut identified_count = vec![0usize; names.len()];
    let (mut xyz, mut theta, mut xyz_nominal, mut theta_nominal) = (0.0, 0.0, 0.0, 0.0);
    let mut weighted = 0.0;
    for seed in 0..DRAWS {
        let truth = true_slots(1000 + seed);
        let obs = campaign(&truth, &poses, noise, &mut Rng::new(2000 + seed));
        let cal = identify(&model, &nominal, &obs, &cfg).unwrap();
        assert_eq!(cal.identifiability.rank, 13);
        assert_eq!(cal.identifiability.held, ["d[1]", "d[2]", "d[3]", "d[4]"]);
        let equivalent = equivalent_truth(&truth, &nominal, &cal);
        for s in 0..names.len() {
            if cal.sigma[s].is_finite() {
                identified_count[s] += 1;
                if (cal.params[s] - equivalent[s]).abs() <= 3.0 * cal.sigma[s] {
                    inside[s] += 1;
                }
            }
        }
        weighted += cal.residuals_after.weighted_rms;
        let (a, b) = static_accuracy(&model, &grid, &cal.params, &truth);
        let (c, d) = static_accuracy(&model, &grid, &nominal, &truth);
        xyz += a;
        theta += b;
        xyz_nominal += c;
        theta_nominal += d;
    }
    let n = DRAWS as f64;
    let (xyz, theta, xyz_nominal, theta_nominal) =
        (xyz / n, theta / n, xyz_nominal / n, theta_nominal / n);
    println!(
        "{DRAWS} draws, 50 poses each (x, y, z, theta + gripper): mean xyz error {:.4} mm \
         (nominal {:.3} mm), theta rms {:.5} deg (nominal {:.4} deg), mean weighted rms {:.3}, {:.1} s",
        xyz * 1e3,
        xyz_nominal * 1e3,
        theta.to_degrees(),
        theta_nominal.to_degrees(),
        weighted / n,
        started.elapsed().as_secs_f64()
    );
    for s in 0..names.len() {
        if identified_count[s] > 0 {
            let fraction = inside[s] as f64 / identified_count[s] as f64;
            println!(
                "  {:<6} within 3 sigma in {}/{}",
                names[s], inside[s], identified_count[s]
            );
            assert!(fraction >= 0.95, "{}: {fraction}", names[s]);
        }
    }
    assert!(
        identified_count
            .iter()
            .filter(|&&c| c == DRAWS as usize)
            .count()
            >= 13
    );
    assert!(xyz <= 1e-4, "mean xyz error {xyz}");
    assert!(theta.to_degrees() <= 0.01, "theta rms {theta}");
    assert!(
        xyz_nominal > 1e-3,
        "the draws must make the nominal model inaccurate"
    );
}

pkm::parallel_robot!(
    /// A planar two-rail robot whose rail offset `a` and carriage offset `b` act only through
    /// their sum `a + b`.
    mod two_rails = inline "robot two_rails;
pose { x: length; y: length; }
/// Rail 1 offset from the origin.
param a = 100 mm;
/// Carriage 1 offset on its rail, along x like the rail offset.
param b = 20 mm;
/// Rail 2 position.
param c = 150 mm;
/// Rod lengths.
param L[2] = [200 mm, 220 mm];
chain 1 {
    actuator q prismatic;
    closure distance([x, y, 0 m], [-(a + b), q, 0 m]) = L[1];
    branch max;
}
chain 2 {
    actuator q prismatic;
    closure distance([x, y, 0 m], [c, q, 0 m]) = L[2];
    branch max;
}"
);

#[test]
fn a_sum_only_pair_is_named_and_the_rest_is_identified() {
    type Rails = RobotModel<two_rails::Robot, 2, 0>;
    let model = Rails::new();
    let nominal = model.nominal();
    let truth: Vec<f64> = nominal
        .iter()
        .zip([1e-3, -4e-4, 7e-4, -2e-3, 1.5e-3])
        .map(|(v, e)| v + e)
        .collect();
    let mut obs = Vec::new();
    for i in 0..6 {
        for j in 0..4 {
            let x = [-0.04 + 0.016 * f64::from(i), -0.03 + 0.02 * f64::from(j)];
            let q = model.ikm(&truth, &x).unwrap();
            obs.push(Observation {
                q,
                pose: x.iter().map(|v| Some(Measured::new(*v))).collect(),
                readings: vec![],
            });
        }
    }
    let cal = identify(&model, &nominal, &obs, &least_squares()).unwrap();
    let report = &cal.identifiability;
    println!("{report}");
    assert_eq!(report.rank, 4);
    assert_eq!(report.null_directions.len(), 1);
    assert_eq!(report.null_directions[0].seen.as_deref(), Some("a + b"));
    assert!(
        report
            .to_string()
            .contains("a and b enter only through a + b")
    );
    let names = model.param_names();
    let slot = |n: &str| names.iter().position(|m| m == n).unwrap();
    let sum = cal.params[slot("a")] + cal.params[slot("b")];
    assert!((sum - (truth[slot("a")] + truth[slot("b")])).abs() <= 1e-9);
    for n in ["c", "L[1]", "L[2]"] {
        assert!((cal.params[slot(n)] - truth[slot(n)]).abs() <= 1e-9, "{n}");
    }
}

#[test]
fn selected_poses_are_more_observable_than_random_ones() {
    const K: usize = 20;
    let model = Model::new();
    let nominal = model.nominal();
    let grid = table2_grid();
    let candidates = grid_candidates(&nominal, &grid);
    let cfg = least_squares();
    let chosen = select_poses(&model, &nominal, &candidates, K, &cfg).unwrap();
    assert_eq!(chosen.len(), K);
    let selected = observability(&model, &nominal, &candidates, &chosen, &cfg).unwrap();
    let mut rng = Rng::new(9);
    let mut best_random = 0.0f64;
    for _ in 0..10 {
        let mut pick: Vec<usize> = Vec::new();
        while pick.len() < K {
            let i = (rng.uniform(0.0, grid.len() as f64) as usize).min(grid.len() - 1);
            if !pick.contains(&i) {
                pick.push(i);
            }
        }
        best_random =
            best_random.max(observability(&model, &nominal, &candidates, &pick, &cfg).unwrap());
    }
    println!("O1 of {K} selected poses {selected:.4e}, best of 10 random sets {best_random:.4e}");
    assert!(selected > best_random);
}

#[test]
fn bad_inputs_are_typed_errors() {
    let model = Model::new();
    let nominal = model.nominal();
    let poses = selected_poses(20);
    let good = campaign(&nominal, &poses, NOISE_FREE, &mut Rng::new(3));
    let cfg = least_squares();
    let run = |obs: &[Observation], cfg: &CalibrationConfig| identify(&model, &nominal, obs, cfg);

    let e = run(&good[..2], &cfg).unwrap_err();
    assert!(
        matches!(
            e,
            CalibrationError::TooFewObservations {
                observations: 2,
                measured: 10,
                parameters: 17
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("too few observations"));

    let mut nan = good.clone();
    nan[5].pose[1] = Some(Measured::new(f64::NAN));
    let e = run(&nan, &cfg).unwrap_err();
    assert_eq!(
        e,
        CalibrationError::NonFinite {
            observation: Some(5),
            what: "pose y".into()
        }
    );
    assert!(e.to_string().contains("observation 5") && e.to_string().contains("pose y"));

    let mut far = good.clone();
    far[7].q = vec![3.0, 3.0, 3.0, 3.0];
    let e = run(&far, &cfg).unwrap_err();
    assert!(
        matches!(e, CalibrationError::Unreachable { observation: 7, .. }),
        "{e}"
    );

    let same: Vec<Observation> = (0..20).map(|_| good[0].clone()).collect();
    let e = run(&same, &cfg).unwrap_err();
    assert!(
        matches!(e, CalibrationError::RankDeficient { rank, parameters: 17, .. } if rank <= 5),
        "{e}"
    );
    assert!(e.to_string().contains("rank deficient"));

    let mut short = good.clone();
    short[1].q.pop();
    assert_eq!(
        run(&short, &cfg).unwrap_err(),
        CalibrationError::Length {
            observation: Some(1),
            what: "q",
            expected: 4,
            found: 3
        }
    );

    let mut bad_sigma = good.clone();
    bad_sigma[2].readings[0] = Some(Measured::with_sigma(0.1, -1.0));
    assert!(matches!(
        run(&bad_sigma, &cfg).unwrap_err(),
        CalibrationError::BadSigma {
            observation: Some(2),
            ..
        }
    ));

    let unknown = CalibrationConfig {
        fixed: vec!["Q[9]".into()],
        ..cfg.clone()
    };
    assert_eq!(
        run(&good, &unknown).unwrap_err(),
        CalibrationError::UnknownParameter {
            name: "Q[9]".into()
        }
    );

    let truth = true_slots(4);
    let off = campaign(&truth, &poses, NOISE_FREE, &mut Rng::new(4));
    let one = CalibrationConfig {
        max_iterations: 1,
        ..cfg.clone()
    };
    assert!(matches!(
        run(&off, &one).unwrap_err(),
        CalibrationError::NotConverged { iterations: 1, .. }
    ));

    let e = identify(&model, &nominal[..3], &good, &cfg).unwrap_err();
    assert!(matches!(
        e,
        CalibrationError::Length {
            observation: None,
            what: "start",
            ..
        }
    ));
}

#[test]
fn fixed_slots_stay_and_partial_pose_measurements_work() {
    // A tracker giving x, y, z only, with theta from the gripper; the arm lengths fixed.
    let model = Model::new();
    let nominal = model.nominal();
    let truth = true_slots(7);
    let mut obs = campaign(&truth, &selected_poses(50), NOISE_FREE, &mut Rng::new(7));
    for o in &mut obs {
        o.pose[3] = None;
    }
    let cfg = CalibrationConfig {
        fixed: vec!["l[1]".into()],
        ..least_squares()
    };
    let cal = identify(&model, &nominal, &obs, &cfg).unwrap();
    println!(
        "{}\nbefore\n{}\nafter\n{}",
        cal.identifiability, cal.residuals_before, cal.residuals_after
    );
    let names = model.param_names();
    let l1 = names.iter().position(|n| n == "l[1]").unwrap();
    assert_eq!(cal.params[l1], nominal[l1]);
    assert!(cal.sigma[l1].is_nan());
    assert_eq!(cal.identifiability.fixed, vec!["l[1]".to_string()]);
    assert!(cal.residuals_after.rms("pose rotation").is_none());
    assert!(
        cal.residuals_after.rms("pose translation").unwrap()
            < cal.residuals_before.rms("pose translation").unwrap()
    );
}

#[test]
fn self_calibration_from_the_redundant_readings_of_h4_rich() {
    // No external measurement: the motors, the gripper encoder and three telemeters (1 um
    // resolution) at 50 selected poses, all quantised. Figures reported as they come out.
    use pkm::robots::h4_rich;
    type Rich = RobotModel<h4_rich::Robot, 4, 4>;
    let model = Rich::new();
    let nominal = model.nominal();
    let grid = table2_grid();
    let observe = |slots: &[f64], x: &[f64; 4]| -> Observation {
        let q = model.ikm(slots, x).unwrap();
        let p = Rich::params(slots).unwrap();
        let r = <h4_rich::Robot as ParallelRobot<f64, 4, 4>>::rkm(
            &p,
            &pkm::nalgebra::Vector4::from(*x),
            &pkm::nalgebra::Vector4::from_column_slice(&q),
        );
        Observation {
            q: q.iter().map(|v| quantise(*v, MOTOR_COUNT)).collect(),
            pose: vec![None; 4],
            readings: (0..4)
                .map(|k| {
                    Some(Measured::new(quantise(
                        r[k],
                        h4_rich::SENSORS[k].resolution,
                    )))
                })
                .collect(),
        }
    };
    let candidates: Vec<Observation> = grid.iter().map(|x| observe(&nominal, x)).collect();
    let cfg = CalibrationConfig {
        motor_sigma: vec![MOTOR_COUNT / 12f64.sqrt(); 4],
        start_pose: grid[312].to_vec(),
        ..least_squares()
    };
    let chosen = select_poses(&model, &nominal, &candidates, 50, &cfg).unwrap();
    let draw = ErrorDraw::sample::<h4_rich::Robot, 4, 4>(&mut Rng::new(77));
    let truth = Rich::slots(&draw.apply::<h4_rich::Robot, 4, 4>(&h4_rich::Robot::nominal()));
    // Measured along a path: each FKM starts at the previous pose.
    let mut poses: Vec<[f64; 4]> = chosen.iter().map(|&i| grid[i]).collect();
    poses.sort_by(|a, b| {
        a.iter()
            .zip(b)
            .map(|(x, y)| x.total_cmp(y))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let obs: Vec<Observation> = poses.iter().map(|x| observe(&truth, x)).collect();
    let cal = identify(&model, &nominal, &obs, &cfg).unwrap();
    let accuracy = |used: &[f64]| static_accuracy(&model, &grid, used, &truth);
    let (after_xyz, after_theta) = accuracy(&cal.params);
    let (before_xyz, before_theta) = accuracy(&nominal);
    println!(
        "{}\nself-calibration (h4_rich readings only, 50 poses): mean xyz error {:.4} mm (nominal {:.3} mm), \
         theta rms {:.5} deg (nominal {:.4} deg), {} iterations\nbefore\n{}\nafter\n{}",
        cal.identifiability,
        after_xyz * 1e3,
        before_xyz * 1e3,
        after_theta.to_degrees(),
        before_theta.to_degrees(),
        cal.iterations,
        cal.residuals_before,
        cal.residuals_after
    );
    assert!(after_xyz < 0.1 * before_xyz && after_theta < 0.1 * before_theta);
}
