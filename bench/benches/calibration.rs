//! One H4 identification from 50 poses (`pkm::calibration::identify`): the paper's error draw,
//! a laser tracker (x, y, z at 0.02 mm, theta at 0.005 deg), quantised encoders and the
//! gripper reading, at 50 poses chosen by `select_poses` from the Table 2 grid. Data
//! generation and pose selection are not timed.
//!
//! `cargo bench -p pkm-bench --bench calibration` runs criterion; without `--bench`
//! (`cargo test --benches`) it identifies once and checks the result, as a test.

use std::hint::black_box;
use std::time::Duration;

use pkm::ParallelRobot;
use pkm::calibration::{
    CalibrationConfig, CalibrationModel, Measured, Observation, RobotModel, identify, select_poses,
};
use pkm::robots::h4;
use pkm_sim::errors::ErrorDraw;
use pkm_sim::plant::quantise;
use pkm_sim::rng::Rng;

mod common;

type H4 = h4::Robot;
type Model = RobotModel<H4, 4, 1>;

/// Encoder count: 2^20 per revolution.
const MOTOR_COUNT: f64 = std::f64::consts::TAU / 1_048_576.0;
const TRACKER_XYZ: f64 = 2e-5;
const TRACKER_THETA: f64 = 0.005 * std::f64::consts::PI / 180.0;

/// Observations of the robot with slots `truth` at `poses` (noise from `rng`).
fn campaign(truth: &[f64], poses: &[[f64; 4]], noisy: bool, rng: &mut Rng) -> Vec<Observation> {
    let p = Model::params(truth).expect("finite slots");
    poses
        .iter()
        .map(|x| {
            let xv = pkm::nalgebra::Vector4::from(*x);
            let q_true = H4::ikm(&p, &xv).expect("reachable grid pose");
            let reading = H4::rkm(&p, &xv, &q_true)[0];
            let pose = x
                .iter()
                .enumerate()
                .map(|(j, v)| {
                    let sigma = if j == 3 { TRACKER_THETA } else { TRACKER_XYZ };
                    let e = if noisy { sigma * rng.normal() } else { 0.0 };
                    Some(Measured::with_sigma(v + e, sigma))
                })
                .collect();
            Observation {
                q: q_true.iter().map(|v| quantise(*v, MOTOR_COUNT)).collect(),
                pose,
                readings: vec![Some(Measured::new(quantise(
                    reading,
                    h4::SENSORS[0].resolution,
                )))],
            }
        })
        .collect()
}

fn main() {
    let quick = common::quick();
    let model = Model::new();
    let nominal = model.nominal();
    let grid: Vec<[f64; 4]> = pkm_sim::experiment::table2_grid()
        .iter()
        .map(|x| [x[0], x[1], x[2], x[3]])
        .collect();
    let candidates = campaign(&nominal, &grid, false, &mut Rng::new(0));
    let chosen = select_poses(
        &model,
        &nominal,
        &candidates,
        50,
        &CalibrationConfig::default(),
    )
    .expect("selection");
    let poses: Vec<[f64; 4]> = chosen.iter().map(|&i| grid[i]).collect();
    let draw = ErrorDraw::sample::<H4, 4, 1>(&mut Rng::new(1));
    let truth = Model::slots(&draw.apply::<H4, 4, 1>(&H4::nominal()));
    let observations = campaign(&truth, &poses, true, &mut Rng::new(2));
    // Least squares, as the figures in docs/calibration.md were measured (no priors).
    let config = CalibrationConfig {
        motor_sigma: vec![MOTOR_COUNT / 12f64.sqrt(); 4],
        priors: false,
        ..CalibrationConfig::default()
    };
    let once = identify(&model, &nominal, &observations, &config).expect("identification");
    println!(
        "H4 identification from 50 poses: {} iterations, rank {}, translation rms {:.3e} m -> {:.3e} m",
        once.iterations,
        once.identifiability.rank,
        once.residuals_before
            .rms("pose translation")
            .unwrap_or(f64::NAN),
        once.residuals_after
            .rms("pose translation")
            .unwrap_or(f64::NAN),
    );
    assert_eq!(once.identifiability.rank, 13);
    if quick {
        return;
    }
    let mut c = common::criterion_for(Duration::from_millis(500), Duration::from_secs(3), 30);
    c.bench_function("calibration/h4_identify_50_poses", |b| {
        b.iter(|| identify(&model, &nominal, black_box(&observations), &config))
    });
    c.final_summary();
}
