//! A simulated calibration campaign: an erroneous robot drawn as in [`errors`](crate::errors),
//! poses picked from a candidate set, the motors it needs there (quantised encoders) and the
//! pose as an external tracker measures it (Gaussian noise). Written as the CSV that
//! `pkmc calibrate` reads (`pkm::calibration::data`), with the true parameters beside it in a
//! `pkm::params_file` TOML file.
//!
//! `pkm-sim campaign [--seed N] [--poses K] [--out FILE.csv]` makes
//! `examples/calibration/h4_tracker.csv` and `h4_tracker_true.toml` for H4;
//! `--robot gough_stewart` makes the same for the Gough-Stewart platform, its 36 joint
//! coordinates and 6 leg offsets off by up to 1 mm (the tolerances of
//! robots/gough_stewart.robot).

use nalgebra::SVector;
use pkm::ParallelRobot;
use pkm::calibration::data::{Columns, write_observations};
use pkm::calibration::{Measured, Observation, RobotModel};
use pkm::params_file::format_slots;

use crate::errors::ErrorDraw;
use crate::plant::quantise;
use crate::rng::Rng;

/// Noise and quantisation of a campaign.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CampaignConfig {
    /// Seed of the error draw, the pose choice and the noise.
    pub seed: u64,
    /// How many poses.
    pub poses: usize,
    /// Tracker noise on translations (m, standard deviation).
    pub position_sigma: f64,
    /// Tracker noise on rotations (rad, standard deviation).
    pub angle_sigma: f64,
    /// Motor encoder resolution (rad or m; 0: exact).
    pub motor_resolution: f64,
}

impl CampaignConfig {
    /// Seed 7, 50 poses, a laser tracker (0.02 mm, 0.005 deg), encoders of 2^20 counts per
    /// revolution (the plant's [`SensorModel::QUANTISED`](crate::plant::SensorModel::QUANTISED)).
    pub fn tracker(seed: u64, poses: usize) -> Self {
        Self {
            seed,
            poses,
            position_sigma: 2e-5,
            angle_sigma: 0.005f64.to_radians(),
            motor_resolution: crate::plant::SensorModel::QUANTISED.motor_resolution,
        }
    }
}

/// The campaign's result.
#[derive(Clone, Debug, PartialEq)]
pub struct Campaign {
    /// The geometric errors drawn.
    pub draw: ErrorDraw,
    /// The true parameter slots (`PARAM_NAMES` order).
    pub true_params: Vec<f64>,
    /// The true poses (`N` each).
    pub true_poses: Vec<Vec<f64>>,
    /// What was measured: quantised motors, noisy pose, no readings.
    pub observations: Vec<Observation>,
}

/// Why a campaign or `pkm-sim campaign` failed.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// More poses asked than there are candidates.
    #[error("{asked} poses asked, only {candidates} candidate poses")]
    TooFewCandidates {
        /// Poses asked.
        asked: usize,
        /// Candidate poses.
        candidates: usize,
    },
    /// The erroneous robot cannot reach a candidate.
    #[error("candidate pose {index}: {source}")]
    Unreachable {
        /// Index into the candidates.
        index: usize,
        /// The IKM's error.
        source: pkm::Error,
    },
    /// The true parameters' file.
    #[error(transparent)]
    TrueParams(#[from] pkm::params_file::ParamsFileError),
    /// The robot has no home pose.
    #[error("no home pose")]
    NoHome,
    /// An option without its value.
    #[error("{0} needs a value")]
    MissingValue(&'static str),
    /// An option's value is not a number.
    #[error("{option}: {source}")]
    NotANumber {
        /// The option.
        option: &'static str,
        /// The parse error.
        source: std::num::ParseIntError,
    },
    /// An unknown option.
    #[error("unknown option `{0}`")]
    UnknownOption(String),
    /// No campaign for this robot.
    #[error("no campaign for robot `{0}` (h4, gough_stewart)")]
    UnknownRobot(String),
    /// An output file.
    #[error("cannot write `{}`: {source}", path.display())]
    Write {
        /// The file.
        path: std::path::PathBuf,
        /// The file system's error.
        source: std::io::Error,
    },
}

/// Run a campaign on robot `Rb`: its geometric errors drawn in its declared tolerances
/// ([`ErrorDraw::sample`]), the poses drawn without replacement from `candidates`.
///
/// # Errors
/// [`CampaignError::TooFewCandidates`], or [`CampaignError::Unreachable`] when the erroneous
/// robot cannot reach a candidate.
pub fn run<Rb, const N: usize, const R: usize>(
    config: &CampaignConfig,
    candidates: &[SVector<f64, N>],
) -> Result<Campaign, CampaignError>
where
    Rb: ParallelRobot<f64, N, R>,
{
    if config.poses > candidates.len() {
        return Err(CampaignError::TooFewCandidates {
            asked: config.poses,
            candidates: candidates.len(),
        });
    }
    let mut rng = Rng::new(config.seed);
    let draw = ErrorDraw::sample::<Rb, N, R>(&mut rng);
    let real = draw.apply::<Rb, N, R>(&Rb::nominal());
    // Partial Fisher-Yates: the first `poses` entries of a random permutation.
    let mut order: Vec<usize> = (0..candidates.len()).collect();
    for k in 0..config.poses {
        let pick = k + (rng.next_u64() % (order.len() - k) as u64) as usize;
        order.swap(k, pick);
    }
    let mut observations = Vec::with_capacity(config.poses);
    let mut true_poses = Vec::with_capacity(config.poses);
    for &c in order.iter().take(config.poses) {
        let x = candidates[c];
        let q =
            Rb::ikm(&real, &x).map_err(|source| CampaignError::Unreachable { index: c, source })?;
        let mut obs = Observation::motors(
            q.iter()
                .map(|&v| quantise(v, config.motor_resolution))
                .collect(),
            N,
            R,
        );
        for (j, m) in obs.pose.iter_mut().enumerate() {
            let sigma = if Rb::POSE_IS_ANGLE[j] {
                config.angle_sigma
            } else {
                config.position_sigma
            };
            *m = Some(Measured::new(x[j] + sigma * rng.normal()));
        }
        observations.push(obs);
        true_poses.push(x.as_slice().to_vec());
    }
    Ok(Campaign {
        draw,
        true_params: RobotModel::<Rb, N, R>::slots(&real),
        true_poses,
        observations,
    })
}

impl Campaign {
    /// The CSV text, with a comment header saying how it was made.
    pub fn csv<Rb, const N: usize, const R: usize>(&self, config: &CampaignConfig) -> String
    where
        Rb: ParallelRobot<f64, N, R>,
    {
        let setup = "Geometric errors drawn in the paper's ranges (the tolerances of robots/h4.robot), true parameters in the _true.toml file beside this one.\n\
                     Poses from the Table 2 grid; motors q = ikm(true, x) quantised to";
        self.csv_described::<Rb, N, R>(config, "", setup, "rad")
    }

    /// The CSV text, its header saying how it was made: `options` (after `--seed`, `--poses`),
    /// `setup` (the errors and the poses) and the unit of the motors' quantisation.
    pub fn csv_described<Rb, const N: usize, const R: usize>(
        &self,
        config: &CampaignConfig,
        options: &str,
        setup: &str,
        motor_unit: &str,
    ) -> String
    where
        Rb: ParallelRobot<f64, N, R>,
    {
        let model = RobotModel::<Rb, N, R>::new();
        let comment = format!(
            "Simulated calibration campaign of robot `{}`: pkm-sim campaign{options} --seed {} --poses {}\n\
             {setup} {:e} {motor_unit};\n\
             pose measured by a tracker with noise {} mm on x, y, z and {} deg on rotations. SI units (m, rad).",
            Rb::NAME,
            config.seed,
            config.poses,
            config.motor_resolution,
            config.position_sigma * 1e3,
            config.angle_sigma.to_degrees()
        );
        write_observations(&Columns::of(&model), &self.observations, &comment)
    }

    /// The true parameters as a `pkm::params_file` TOML file.
    ///
    /// # Errors
    /// The file's error if a true parameter is not finite (it cannot be: they are nominal +
    /// error).
    pub fn true_params_toml<Rb, const N: usize, const R: usize>(
        &self,
        config: &CampaignConfig,
    ) -> Result<String, pkm::params_file::ParamsFileError>
    where
        Rb: ParallelRobot<f64, N, R>,
    {
        let comment = format!(
            "True parameters of the simulated campaign pkm-sim campaign --seed {} --poses {}\nerrors: {}",
            config.seed,
            config.poses,
            self.draw.describe().join(", ")
        );
        format_slots(Rb::NAME, Rb::PARAM_NAMES, &self.true_params, &comment)
    }
}

/// `pkm-sim campaign [--seed N] [--poses K] [--out FILE.csv]` on H4: writes FILE.csv and
/// FILE_true.toml.
///
/// # Errors
/// A bad argument, a failed campaign or an unwritable file.
pub fn main(args: &[String]) -> Result<(), CampaignError> {
    let mut config = CampaignConfig::tracker(7, 50);
    let mut out = None;
    let mut robot = "h4".to_owned();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |name| it.next().cloned().ok_or(CampaignError::MissingValue(name));
        let number = |option| move |source| CampaignError::NotANumber { option, source };
        match a.as_str() {
            "--seed" => config.seed = value("--seed")?.parse().map_err(number("--seed"))?,
            "--poses" => config.poses = value("--poses")?.parse().map_err(number("--poses"))?,
            "--out" => out = Some(std::path::PathBuf::from(value("--out")?)),
            "--robot" => robot = value("--robot")?,
            other => return Err(CampaignError::UnknownOption(other.to_owned())),
        }
    }
    let out = out.unwrap_or_else(|| format!("examples/calibration/{robot}_tracker.csv").into());
    let (csv, truth) = match robot.as_str() {
        "h4" => {
            type H4 = pkm::robots::h4::Robot;
            let campaign = run::<H4, 4, 1>(&config, &crate::experiment::table2_grid())?;
            let csv = campaign.csv::<H4, 4, 1>(&config);
            (csv, campaign.true_params_toml::<H4, 4, 1>(&config)?)
        }
        "gough_stewart" => gough_stewart_campaign(&mut config)?,
        other => return Err(CampaignError::UnknownRobot(other.to_owned())),
    };
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let truth_path = out.with_file_name(format!("{stem}_true.toml"));
    for (path, text) in [(&out, &csv), (&truth_path, &truth)] {
        std::fs::write(path, text).map_err(|source| CampaignError::Write {
            path: path.clone(),
            source,
        })?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// The Gough-Stewart campaign: joint errors of up to 1 mm (its tolerances), poses from the
/// 729-pose grid around its home pose (3 values per pose variable: +-50 mm, +-10 deg), linear
/// encoders of 1 um. The CSV and the true parameters' TOML text.
fn gough_stewart_campaign(config: &mut CampaignConfig) -> Result<(String, String), CampaignError> {
    type Gs = pkm::robots::gough_stewart::Robot;
    config.motor_resolution = 1e-6;
    let nominal = Gs::nominal();
    let home = crate::workspace::home::<Gs, 6, 2>(&nominal).ok_or(CampaignError::NoHome)?;
    let grid = crate::workspace::grid::<Gs, 6, 2>(&nominal, &home, 3, 729);
    let campaign = run::<Gs, 6, 2>(config, &grid)?;
    let setup = "Joint coordinates and leg offsets off by up to 1 mm (the tolerances of robots/gough_stewart.robot), true parameters in the _true.toml file beside this one.\n\
                 Poses from the 729-pose grid around the home pose (+-50 mm, +-10 deg); motors q = ikm(true, x) quantised to";
    let csv = campaign.csv_described::<Gs, 6, 2>(config, " --robot gough_stewart", setup, "m");
    Ok((csv, campaign.true_params_toml::<Gs, 6, 2>(config)?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use pkm::calibration::CalibrationModel;
    use pkm::calibration::data::read_for_model;
    use pkm::robots::h4;

    #[test]
    fn campaign_is_reproducible_and_reads_back() {
        let config = CampaignConfig::tracker(7, 10);
        let grid = crate::experiment::table2_grid();
        let a = run::<h4::Robot, 4, 1>(&config, &grid).expect("reachable grid");
        let b = run::<h4::Robot, 4, 1>(&config, &grid).expect("reachable grid");
        assert_eq!(a, b);
        let model = RobotModel::<h4::Robot, 4, 1>::new();
        let csv = a.csv::<h4::Robot, 4, 1>(&config);
        assert!(csv.contains("\nq1,q2,q3,q4,x,y,z,theta\n"), "{csv}");
        assert_eq!(read_for_model(&model, &csv), Ok(a.observations.clone()));
        // The true robot differs from the nominal one in the paper's ranges.
        let nominal = model.nominal();
        let largest = a
            .true_params
            .iter()
            .zip(&nominal)
            .map(|(t, n)| (t - n).abs())
            .fold(0.0, f64::max);
        assert!(largest > 1e-4 && largest <= 10e-3, "{largest}");
        // Motors at the true poses, to the encoder resolution; the tracker noise is small.
        for (o, x) in a.observations.iter().zip(&a.true_poses) {
            let q = model.ikm(&a.true_params, x).expect("reachable");
            for (qm, qt) in o.q.iter().zip(&q) {
                assert!((qm - qt).abs() <= config.motor_resolution / 2.0 + 1e-15);
            }
            for (m, xt) in o.pose.iter().zip(x) {
                let m = m.expect("every coordinate measured");
                assert!((m.value - xt).abs() < 1e-3);
            }
        }
        assert!(run::<h4::Robot, 4, 1>(&CampaignConfig::tracker(7, 626), &grid).is_err());
    }

    #[test]
    fn gough_stewart_campaign_moves_the_joint_coordinates_and_reads_back() {
        use pkm::robots::gough_stewart as gs;
        let mut config = CampaignConfig::tracker(7, 20);
        let (csv, truth) = gough_stewart_campaign(&mut config).expect("reachable grid");
        assert!(
            csv.contains("\nleg1,leg2,leg3,leg4,leg5,leg6,x,y,z,roll,pitch,yaw\n"),
            "{csv}"
        );
        let model = RobotModel::<gs::Robot, 6, 2>::new();
        assert_eq!(read_for_model(&model, &csv).map(|o| o.len()), Ok(20));
        let p = pkm::params_file::from_toml::<gs::Robot, 6, 2>(&truth).expect("its own file");
        let moved =
            (0..6).all(|i| (0..3).all(|c| p.b[i][c] != gs::Params::<f64>::nominal().b[i][c]));
        assert!(
            moved && p.l0.iter().all(|e| e.abs() <= 1e-3 && *e != 0.0),
            "{truth}"
        );
    }
}
