//! The experiments give the same numbers whatever the number of threads (issue 15, item 2).

use pkm::robots::{delta, h4};
use pkm_sim::calibration_study::{StudyConfig, run_h4_study};
use pkm_sim::equilibrium::Law;
use pkm_sim::errors::ErrorDraw;
use pkm_sim::experiment::{Measurement, accuracy, h4_estimators, monte_carlo, table2_grid};
use pkm_sim::parallel::with_threads;
use pkm_sim::progress::Progress;
use pkm_sim::rng::Rng;

fn draws(n: usize) -> Vec<ErrorDraw> {
    let mut rng = Rng::new(2002);
    (0..n)
        .map(|_| ErrorDraw::sample::<h4::Robot, 4, 1>(&mut rng))
        .collect()
}

/// Runs `f` on one thread and on two, and checks that the two results print the same
/// (`{:?}` of an `f64` is exact: it round-trips).
fn same_on_one_and_two_threads<T: std::fmt::Debug + Send>(f: impl Fn() -> T + Sync) {
    let one = with_threads(Some(1), &f).expect("pool of 1");
    let two = with_threads(Some(2), &f).expect("pool of 2");
    assert_eq!(format!("{one:?}"), format!("{two:?}"));
}

#[test]
fn the_625_location_experiment_and_the_monte_carlo() {
    let grid: Vec<_> = table2_grid().into_iter().step_by(13).collect();
    let (est, _) = h4_estimators();
    let draws = draws(3);
    let nominal = h4::Params::<f64>::nominal();
    let real = draws[0].apply::<h4::Robot, 4, 1>(&nominal);
    same_on_one_and_two_threads(|| {
        let mut rng = Rng::new(7);
        let m = Measurement::default();
        accuracy::<h4::Robot, 1>(&nominal, &real, &grid, &Law::ALL, &est, &m, &mut rng)
    });
    same_on_one_and_two_threads(|| {
        let m = Measurement::default();
        monte_carlo::<h4::Robot, 1>(&draws, &grid, &est, &m, 2002, &Progress::hidden())
    });
}

#[test]
fn the_calibration_study() {
    let grid: Vec<_> = table2_grid().into_iter().step_by(25).collect();
    let study = StudyConfig {
        candidates: 60,
        poses: 12,
        ..StudyConfig::default()
    };
    let draws = draws(2);
    same_on_one_and_two_threads(|| run_h4_study(&draws, &grid, &study, 2002, &Progress::hidden()));
}

#[test]
fn the_experiment_of_another_robot() {
    let nominal = delta::Params::<f64>::nominal();
    let home = pkm_sim::workspace::home::<delta::Robot, 3, 1>(&nominal).expect("home pose");
    let grid = pkm_sim::workspace::grid::<delta::Robot, 3, 1>(&nominal, &home, 3, 27);
    let est = pkm::fkm::RedundantFkmConfig::quantisation::<delta::Robot>(1e-4).without_chi2_gate();
    let mut rng = Rng::new(3);
    let draw = pkm_sim::generic::relative_draw::<delta::Robot, 3, 1>(1e-3, &mut rng);
    let real = draw.apply::<delta::Robot, 3, 1>(&nominal);
    same_on_one_and_two_threads(|| {
        pkm_sim::generic::accuracy::<delta::Robot, 3, 1>(&real, &grid, &est)
    });
}
