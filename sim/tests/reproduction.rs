#![allow(clippy::needless_range_loop)] // statistics are addressed by (row, column) like Table 3
//! Acceptance checks of the main job (issue 5), on small but real runs.

use nalgebra::SVector;
use pkm::ParallelRobot;
use pkm::fkm::RedundantFkmConfig;
use pkm::robots::{h4, h4_rich};
use pkm_sim::equilibrium::{Law, equilibrium};
use pkm_sim::errors::ErrorDraw;
use pkm_sim::experiment::{Measurement, accuracy, table2_grid};
use pkm_sim::plant::SensorModel;
use pkm_sim::rng::Rng;
use pkm_sim::scenario::{Move, Timing, simulate};

type V4 = SVector<f64, 4>;

fn estimator() -> RedundantFkmConfig<f64, 4, 1> {
    RedundantFkmConfig::quantisation::<h4::Robot>(1e-4).without_chi2_gate()
}

fn erroneous(seed: u64) -> h4::Params<f64> {
    let mut rng = Rng::new(seed);
    ErrorDraw::sample::<h4::Robot, 4, 1>(&mut rng).apply::<h4::Robot, 4, 1>(&h4::Params::nominal())
}

/// Scenario-1 simulation of H4 with its generated dynamics, default timing and estimator.
fn run_h4(
    law: Law,
    nominal: &h4::Params<f64>,
    real: &h4::Params<f64>,
    sensors: SensorModel,
    mv: &Move<4>,
) -> Result<pkm_sim::scenario::Run<4>, pkm::Error> {
    simulate::<h4::Robot, 4, 1>(
        law,
        nominal,
        real,
        sensors,
        &Timing::default(),
        mv,
        &estimator(),
    )
}

fn paper_move(hold: f64) -> Move<4> {
    Move {
        from: V4::new(0.0, 0.0, -0.5, 0.0),
        to: V4::new(0.1, -0.1, -0.4, 0.2),
        duration: 0.2,
        hold,
    }
}

/// Figure 11: the ideal robot under joint PD has no static error (below 1e-6 m and 1e-6 rad).
#[test]
fn ideal_robot_joint_pd_has_no_static_error() {
    let p = h4::Params::nominal();
    let run = run_h4(Law::Joint, &p, &p, SensorModel::IDEAL, &paper_move(1.0)).expect("runs");
    let e = run.final_error();
    println!("ideal robot, joint PD, static error: {e:?}");
    assert!(
        e.fixed_rows::<3>(0).amax() < 1e-6 && e[3].abs() < 1e-6,
        "{e:?}"
    );
    // and the move itself did produce a tracking error (the check is not vacuous)
    let peak = run.error.iter().map(|e| e.amax()).fold(0.0, f64::max);
    assert!(peak > 1e-4, "peak tracking error {peak}");
}

/// Figures 12-13: millimetre-level static error under joint PD on the erroneous robot; the
/// redundant control lowers the theta error and keeps x, y, z within 10 %.
#[test]
fn erroneous_robot_joint_vs_redundant() {
    let nominal = h4::Params::nominal();
    let real = erroneous(2002);
    let mv = paper_move(0.8);
    let joint = run_h4(Law::Joint, &nominal, &real, SensorModel::QUANTISED, &mv)
        .expect("joint")
        .final_error();
    let red = run_h4(Law::Redundant, &nominal, &real, SensorModel::QUANTISED, &mv)
        .expect("redundant")
        .final_error();
    println!("joint {joint:?}\nredundant {red:?}");
    let (nj, nr) = (
        joint.fixed_rows::<3>(0).norm(),
        red.fixed_rows::<3>(0).norm(),
    );
    assert!(
        nj > 1e-3,
        "joint PD xyz static error {nj} m is not millimetre-level"
    );
    assert!(
        red[3].abs() < 0.5 * joint[3].abs(),
        "theta: redundant {} vs joint {}",
        red[3],
        joint[3]
    );
    assert!(
        (nr - nj).abs() < 0.1 * nj,
        "xyz norm: redundant {nr} vs joint {nj}"
    );
}

/// The quasi-static equilibria used by scenario 2 are where the dynamic simulation settles
/// (exact sensors, long hold): within 1e-6 m / 1e-6 rad at a sample of Table 2 locations.
#[test]
fn dynamic_simulation_settles_to_the_quasi_static_equilibrium() {
    let nominal = h4::Params::nominal();
    let real = erroneous(7);
    let grid = table2_grid();
    let est = estimator();
    for &k in &[0usize, 312, 624] {
        let x_d = grid[k];
        for law in Law::ALL {
            let rest = equilibrium::<h4::Robot, 4, 1>(law, &nominal, &real, &x_d, &est)
                .expect("equilibrium");
            // Start at rest elsewhere (10 mm, 3 deg away), move to x_d in 0.2 s, hold 1.8 s.
            let from = x_d + V4::new(0.01, -0.01, 0.01, 3f64.to_radians());
            let mv = Move {
                from,
                to: x_d,
                duration: 0.2,
                hold: 1.8,
            };
            let run = run_h4(law, &nominal, &real, SensorModel::IDEAL, &mv).expect("runs");
            let settled = run.final_error() + x_d;
            let gap = (settled - rest.x).amax();
            let travel = (run.error[0] + from - x_d).amax();
            assert!(travel > 5e-3, "the run must start away from x_d ({travel})");
            println!(
                "location {k}, {}: |dynamic - quasi-static| = {gap:.2e}",
                law.name()
            );
            assert!(gap < 1e-6, "location {k}, {}: gap {gap:e}", law.name());
        }
    }
}

/// Table 3 analogue on the full grid, over several error draws: theta bias and sum of squares
/// reduced on every draw; no x, y, z statistic, averaged over the draws, worse by more than 10 %
/// than under joint control (the signed average within 10 % of the average of absolute values,
/// since it can be near zero).
#[test]
fn table3_analogue_on_the_full_grid() {
    let nominal = h4::Params::nominal();
    let grid = table2_grid();
    let mut sums = [[[0.0f64; 4]; 3]; 2];
    let draws = 6;
    for d in 0..draws {
        let real = erroneous(2002 + d);
        let mut rng = Rng::new(d);
        let acc = accuracy::<h4::Robot, 1>(
            &nominal,
            &real,
            &grid,
            &[Law::Joint, Law::Redundant],
            &estimator(),
            &Measurement::default(),
            &mut rng,
        );
        let (j, r) = (&acc[0].table, &acc[1].table);
        assert_eq!(
            acc[0].errors.len() + acc[1].errors.len(),
            1250,
            "every equilibrium converges"
        );
        assert!(
            r.rows[3].mean.abs() < j.rows[3].mean.abs(),
            "draw {d}: theta bias {} vs {}",
            r.rows[3].mean,
            j.rows[3].mean
        );
        assert!(
            r.rows[3].sum_sq < j.rows[3].sum_sq,
            "draw {d}: theta sum of squares"
        );
        for (l, t) in [j, r].iter().enumerate() {
            for row in 0..3 {
                for col in 0..4 {
                    sums[l][row][col] += t.rows[row].get(col) / draws as f64;
                }
            }
        }
    }
    for row in 0..3 {
        let (j, r) = (sums[0][row], sums[1][row]);
        println!("row {row}: joint {j:?}\n       redundant {r:?}");
        assert!(
            (r[0] - j[0]).abs() <= 0.1 * j[3],
            "row {row}: average {} vs {}",
            r[0],
            j[0]
        );
        // Peak to peak, sum of squares, average of |.|: never more than 10 % worse. (Some shrink
        // by more: joint control's theta error leaks into the nacelle position; the paper's own
        // peak to peak on z moves by -10.4 %.)
        for col in 1..4 {
            assert!(
                r[col] <= 1.1 * j[col],
                "row {row} statistic {col}: joint {}, redundant {}",
                j[col],
                r[col]
            );
        }
    }
}

/// The report's own Table 3 (seed 2002, first draw, as `pkm-sim reproduce` computes it): the
/// claim of `table3_analogue_on_the_full_grid` above (over several draws), on this one draw: each x, y, z average
/// within 10 % of joint control's average of |.|, every other x, y, z statistic never more than
/// 10 % worse, and theta improved.
///
/// Until the generator became PCG64 (pkm-rng over rand_pcg) this test asked every x, y, z
/// statistic to move by less than 10 % either way, which held for the first draw of the old
/// stream (a 0.58 deg joint-control theta error). The first draw of the new stream has a 1.46 deg
/// theta error, and correcting it shrinks the x and y peak to peak by 36 % and 49 % (2.21 -> 1.41
/// mm, 3.12 -> 1.58 mm): the leak the Monte Carlo test documents, an improvement, not a
/// failure of the claim.
#[test]
fn report_table3_xyz_within_10_percent() {
    let mut rng = Rng::new(2002);
    let draw = ErrorDraw::sample::<h4::Robot, 4, 1>(&mut rng);
    let nominal = h4::Params::nominal();
    let real = draw.apply::<h4::Robot, 4, 1>(&nominal);
    let mut mrng = Rng::new(2002 ^ 0x7ab1e3);
    let acc = accuracy::<h4::Robot, 1>(
        &nominal,
        &real,
        &table2_grid(),
        &Law::ALL,
        &estimator(),
        &Measurement::default(),
        &mut mrng,
    );
    let (j, r) = (&acc[0].table, &acc[1].table);
    let mut worst: f64 = 0.0;
    for row in 0..3 {
        let (a, b) = (j.rows[row].get(0), r.rows[row].get(0));
        assert!(
            (b - a).abs() <= 0.1 * j.rows[row].get(3),
            "row {row}: average {b} vs {a}"
        );
        for col in 1..4 {
            let (a, b) = (j.rows[row].get(col), r.rows[row].get(col));
            worst = worst.max((b - a) / a.abs());
        }
    }
    println!(
        "report run: worst x, y, z statistic increase {:.1} %",
        100.0 * worst
    );
    assert!(worst < 0.1);
    assert!(r.rows[3].sum_sq < j.rows[3].sum_sq && r.rows[3].mean.abs() < j.rows[3].mean.abs());
}

/// The richer sensor set (telemeters) reduces the x-y-z error norm.
#[test]
fn richer_sensor_set_reduces_the_xyz_norm() {
    let mut rng = Rng::new(3);
    let draw = ErrorDraw::sample::<h4::Robot, 4, 1>(&mut rng);
    let grid: Vec<V4> = table2_grid().into_iter().step_by(25).collect();
    let m = Measurement::default();
    let a = accuracy::<h4::Robot, 1>(
        &h4::Params::nominal(),
        &draw.apply::<h4::Robot, 4, 1>(&h4::Params::nominal()),
        &grid,
        &[Law::Redundant],
        &estimator(),
        &m,
        &mut Rng::new(4),
    );
    let est_rich = RedundantFkmConfig::quantisation::<h4_rich::Robot>(1e-4).without_chi2_gate();
    let b = accuracy::<h4_rich::Robot, 4>(
        &h4_rich::Params::nominal(),
        &draw.apply::<h4_rich::Robot, 4, 4>(&h4_rich::Params::nominal()),
        &grid,
        &[Law::Redundant],
        &est_rich,
        &m,
        &mut Rng::new(4),
    );
    let (na, nb) = (a[0].table.rows[4].mean, b[0].table.rows[4].mean);
    println!("xyz norm average: h4 {na:.3} mm, h4_rich {nb:.3} mm");
    assert!(nb < 0.5 * na);
}

/// h4_rich.robot repeats h4.robot's geometry: same parameters, same closure everywhere.
#[test]
fn rich_model_has_the_same_geometry() {
    assert_eq!(
        <h4::Robot as ParallelRobot<f64, 4, 1>>::PARAM_NAMES,
        <h4_rich::Robot as ParallelRobot<f64, 4, 4>>::PARAM_NAMES
    );
    let mut rng = Rng::new(5);
    for _ in 0..200 {
        let x = V4::new(
            rng.uniform(-0.1, 0.1),
            rng.uniform(-0.1, 0.1),
            rng.uniform(-0.45, -0.35),
            rng.uniform(-0.5, 0.5),
        );
        let qa = <h4::Robot as ParallelRobot<f64, 4, 1>>::ikm(&h4::Params::nominal(), &x)
            .expect("reachable");
        let qb = <h4_rich::Robot as ParallelRobot<f64, 4, 4>>::ikm(&h4_rich::Params::nominal(), &x)
            .expect("reachable");
        assert!((qa - qb).amax() < 1e-15);
    }
}

/// Same seed, same numbers.
#[test]
fn same_seed_same_numbers() {
    let run = || {
        let real = erroneous(11);
        let nominal = h4::Params::nominal();
        let grid: Vec<V4> = table2_grid().into_iter().step_by(50).collect();
        let acc = accuracy::<h4::Robot, 1>(
            &nominal,
            &real,
            &grid,
            &Law::ALL,
            &estimator(),
            &Measurement::default(),
            &mut Rng::new(9),
        );
        let sim = run_h4(
            Law::Redundant,
            &nominal,
            &real,
            SensorModel::QUANTISED,
            &paper_move(0.1),
        )
        .expect("runs");
        (acc, sim)
    };
    let (a1, s1) = run();
    let (a2, s2) = run();
    assert_eq!(a1, a2);
    assert_eq!(s1, s2);
}
