//! Scenario 2, the paper's Tables 2 and 3: every location of the grid reached and held by each
//! controller on the erroneous robot (quasi-static equilibria), the pose measured by an external
//! system with noise, and the Table 3 statistics; repeated over many error draws (Monte Carlo)
//! and for several sensor sets of one geometry.

use crate::equilibrium::{Law, equilibrium};
use crate::errors::ErrorDraw;
use crate::progress::Progress;
use crate::rng::Rng;
use crate::stats::Table3;
use nalgebra::SVector;
use pkm::ParallelRobot;
use pkm::fkm::RedundantFkmConfig;
use pkm::robots::{h4, h4_rich};
use rayon::prelude::*;

/// The paper's Table 2: x, y in [-100, 100] mm step 50, z in [-450, -350] mm step 25, nacelle
/// theta in [-30, 30] deg step 15 (the "(pi/6)*4" row read as the gripper angle, 4 theta; see
/// docs/h4.md section 2.7 item 10): 5^4 = 625 locations.
pub fn table2_grid() -> Vec<SVector<f64, 4>> {
    let mut g = Vec::with_capacity(625);
    for i in 0..5 {
        for j in 0..5 {
            for k in 0..5 {
                for m in 0..5 {
                    let x = -0.1 + 0.05 * i as f64;
                    let y = -0.1 + 0.05 * j as f64;
                    let z = -0.45 + 0.025 * k as f64;
                    let th = (-30.0 + 15.0 * m as f64).to_radians();
                    g.push(SVector::<f64, 4>::new(x, y, z, th));
                }
            }
        }
    }
    g
}

/// The main job's Cartesian estimators of `h4` and `h4_rich`: motor-side uncertainty 1e-4 rad
/// (model error dominates the encoders' noise), the redundant sensors at their quantisation,
/// without the chi-square gate: the controllers run the nominal model on robots with
/// millimetre errors, hundreds of these sigmas away, on purpose.
pub fn h4_estimators() -> (RedundantFkmConfig<f64, 4, 1>, RedundantFkmConfig<f64, 4, 4>) {
    (
        RedundantFkmConfig::quantisation::<h4::Robot>(1e-4).without_chi2_gate(),
        RedundantFkmConfig::quantisation::<h4_rich::Robot>(1e-4).without_chi2_gate(),
    )
}

/// External measurement system (the paper's SAGEIS SM3D): zero-mean Gaussian noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// Standard deviation on x, y and z (m).
    pub position_sigma: f64,
    /// Standard deviation on theta (rad).
    pub angle_sigma: f64,
}

impl Default for Measurement {
    /// 0.02 mm and 0.005 deg: well below the errors being measured (the paper does not state
    /// its system's accuracy).
    fn default() -> Self {
        Measurement {
            position_sigma: 2e-5,
            angle_sigma: 0.005f64.to_radians(),
        }
    }
}

/// Result of one law on one robot over the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct LawAccuracy {
    /// The law.
    pub law: Law,
    /// Measured pose errors (m, m, m, rad), one per location that converged.
    pub errors: Vec<[f64; 4]>,
    /// Table 3 of those errors.
    pub table: Table3,
    /// Locations whose equilibrium could not be computed.
    pub failures: usize,
}

/// Hold every location of `grid` with each law on `real` (controllers computing with `nominal`).
pub fn accuracy<Rb: ParallelRobot<f64, 4, R>, const R: usize>(
    nominal: &Rb::Params,
    real: &Rb::Params,
    grid: &[SVector<f64, 4>],
    laws: &[Law],
    estimator: &RedundantFkmConfig<f64, 4, R>,
    measurement: &Measurement,
    rng: &mut Rng,
) -> Vec<LawAccuracy>
where
    Rb::Params: Sync,
{
    laws.iter()
        .map(|&law| {
            // The equilibria in parallel, the measurement noise drawn after them in grid order,
            // so the numbers do not depend on the thread count.
            let rests: Vec<_> = grid
                .par_iter()
                .map(|x_d| equilibrium::<Rb, 4, R>(law, nominal, real, x_d, estimator))
                .collect();
            let mut errors = Vec::with_capacity(grid.len());
            let mut failures = 0;
            for (rest, x_d) in rests.into_iter().zip(grid) {
                match rest {
                    Ok(rest) => {
                        let e = rest.x - x_d;
                        let n = [rng.normal(), rng.normal(), rng.normal(), rng.normal()];
                        let (ps, as_) = (measurement.position_sigma, measurement.angle_sigma);
                        errors.push([
                            e[0] + ps * n[0],
                            e[1] + ps * n[1],
                            e[2] + ps * n[2],
                            e[3] + as_ * n[3],
                        ]);
                    }
                    Err(_) => failures += 1,
                }
            }
            let table = Table3::from_errors(&errors);
            LawAccuracy {
                law,
                errors,
                table,
                failures,
            }
        })
        .collect()
}

/// Monte Carlo over error draws: the Table 3 of each law for each draw.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MonteCarlo {
    /// Per draw, per law (in [`Law::ALL`] order).
    pub tables: Vec<Vec<Table3>>,
    /// Equilibria that failed, over all draws and laws.
    pub failures: usize,
}

/// Run `draws` error draws on robot `Rb` in parallel, ticking `progress` after each.
pub fn monte_carlo<Rb: ParallelRobot<f64, 4, R>, const R: usize>(
    draws: &[ErrorDraw],
    grid: &[SVector<f64, 4>],
    estimator: &RedundantFkmConfig<f64, 4, R>,
    measurement: &Measurement,
    seed: u64,
    progress: &Progress,
) -> MonteCarlo
where
    Rb::Params: Sync,
{
    let nominal = Rb::nominal();
    // One seed per draw: the draws are independent, whatever thread runs them.
    let per_draw: Vec<Vec<LawAccuracy>> = draws
        .par_iter()
        .enumerate()
        .map(|(k, draw)| {
            let real = draw.apply::<Rb, 4, R>(&nominal);
            let mut rng = Rng::new(seed ^ (0x9e37_79b9 * (k as u64 + 1)));
            let res = accuracy::<Rb, R>(
                &nominal,
                &real,
                grid,
                &Law::ALL,
                estimator,
                measurement,
                &mut rng,
            );
            progress.tick();
            res
        })
        .collect();
    let mut mc = MonteCarlo::default();
    for res in per_draw {
        mc.failures += res.iter().map(|r| r.failures).sum::<usize>();
        mc.tables.push(res.into_iter().map(|r| r.table).collect());
    }
    mc
}
