//! Calibrating a linear delta 3-D printer in its firmware's own parameters
//! (`robot/delta_printer.robot`: three endstop offsets, three tower angles, the delta radius and
//! three diagonal rods) from the data printer owners collect: the nozzle probed down to the bed
//! at 7 or 37 points, and distances measured with calipers on a printed object.
//!
//! A simulated printer ([`Printer`]) has its true geometry drawn in the model's declared
//! tolerances; its firmware moves by the nominal geometry (or a calibrated one). [`probe`]
//! gives what a probing routine records, [`printed_distances`] what calipers on a printed
//! hexagon give, [`mean_error`] judges a geometry by the true nozzle position at targets over
//! the print volume.
//!
//! ```
//! use printer_calibration::{Pattern, Printer, calibrate, mean_error, probe, targets};
//!
//! let printer = Printer::draw(3);
//! let probed = probe(&printer, Pattern::Seven, 3)?;
//! let fit = calibrate(&probed, &[])?;
//! let judge = targets(3);
//! assert!(mean_error(&printer, &fit.params, &judge)? < mean_error(&printer, &Printer::nominal(), &judge)?);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use pkm::ParallelRobot;
use pkm::calibration::{
    Calibration, CalibrationConfig, CalibrationError, CalibrationModel, CrossValidation, Distance,
    Measured, Measurements, Observation, RobotModel, cross_validate, identify,
};
use pkm::nalgebra::Vector3;
use pkm::rng::Rng;

pkm::parallel_robot!(pub mod printer = "robot/delta_printer.robot");

pub mod scenarios;

/// The printer as calibration sees it.
pub type Model = RobotModel<printer::Robot, 3, 0>;

/// Standard deviation of the probe's trigger height (m): 0.01 mm.
pub const PROBE_SIGMA: f64 = 1e-5;
/// Standard deviation of a caliper reading (m): 0.02 mm.
pub const CALIPER_SIGMA: f64 = 2e-5;
/// Radius of the 7-point pattern's outer points (m): near the centre.
pub const SEVEN_RADIUS: f64 = 0.05;
/// Radius of the 37-point grid's outer ring (m).
pub const GRID_RADIUS: f64 = 0.08;
/// Radius of the printed hexagon's corners (m): the edge of the 170 mm bed.
pub const HEXAGON_RADIUS: f64 = 0.085;
/// Radius and height of the print volume the geometry is judged over (m).
pub const VOLUME: (f64, f64) = (0.075, 0.1);
/// Targets the geometry is judged at.
pub const TARGETS: usize = 500;
/// Folds of the held-out check.
pub const FOLDS: usize = 10;

/// A simulated printer: its true parameter slots.
#[derive(Clone, Debug, PartialEq)]
pub struct Printer {
    /// The true slots (`printer::PARAM_NAMES` order, SI).
    pub truth: Vec<f64>,
}

impl Printer {
    /// The nominal slots of the model file: what an uncalibrated firmware uses.
    pub fn nominal() -> Vec<f64> {
        Model::new().nominal()
    }

    /// A printer whose every slot is off by a uniform draw in its declared tolerance.
    pub fn draw(seed: u64) -> Self {
        let mut rng = Rng::new(seed);
        let truth = Self::nominal()
            .iter()
            .zip(printer::PARAM_TOLERANCES)
            .map(|(v, t)| t.map_or(*v, |(lo, hi)| v + rng.uniform(lo, hi)))
            .collect();
        Self { truth }
    }

    /// Where the nozzle really is when the firmware, believing the slots `firmware`, commands
    /// `target` (m).
    ///
    /// # Errors
    /// The target is out of reach of the firmware's geometry, or the motors reach no pose of
    /// the true one.
    pub fn nozzle(&self, firmware: &[f64], target: [f64; 3]) -> pkm::Result<[f64; 3]> {
        let model = Model::new();
        let q = model.ikm(firmware, &target)?;
        let x = model.fkm(&self.truth, &q, &target)?;
        Ok([x[0], x[1], x[2]])
    }
}

/// A probing pattern.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pattern {
    /// The centre and six points on a circle of [`SEVEN_RADIUS`], towards and between the
    /// towers (the firmware routines' 7 points).
    Seven,
    /// A hexagonal grid of 37 points, spacing a third of [`GRID_RADIUS`].
    ThirtySeven,
}

impl Pattern {
    /// The probed (x, y) points (m).
    pub fn points(self) -> Vec<[f64; 2]> {
        let (rings, radius) = match self {
            Pattern::Seven => (1, SEVEN_RADIUS),
            Pattern::ThirtySeven => (3, GRID_RADIUS),
        };
        let spacing = radius / f64::from(rings);
        let mut points = vec![[0.0, 0.0]];
        for ring in 1..=rings {
            // Ring `ring` of a hexagonal grid: 6 corners at ring * spacing, ring - 1 points
            // between each two.
            for side in 0..6 {
                let corner = |k: i32| {
                    let a = (90.0 + 60.0 * f64::from(k)).to_radians();
                    [a.cos(), a.sin()]
                };
                let (c0, c1) = (corner(side), corner(side + 1));
                for step in 0..ring {
                    let t = f64::from(step) / f64::from(ring);
                    let r = f64::from(ring) * spacing;
                    points.push([
                        r * (c0[0] + t * (c1[0] - c0[0])),
                        r * (c0[1] + t * (c1[1] - c0[1])),
                    ]);
                }
            }
        }
        points
    }
}

/// A probing campaign: the firmware (nominal geometry) moves down at each point of `pattern`
/// until the probe triggers on the bed (true z = 0, trigger noise [`PROBE_SIGMA`]); each
/// observation is the firmware's carriage heights there and z = 0 measured.
///
/// Moving all carriages together moves the nozzle straight down by the same amount, so the
/// trigger height follows from the true nozzle at commanded z = 0.
///
/// # Errors
/// A point the printer cannot reach.
pub fn probe(printer: &Printer, pattern: Pattern, seed: u64) -> pkm::Result<Vec<Observation>> {
    let model = Model::new();
    let firmware = Printer::nominal();
    let mut rng = Rng::new(seed ^ 0x9e37_79b9_7f4a_7c15);
    pattern
        .points()
        .into_iter()
        .map(|[x, y]| {
            let at_zero = printer.nozzle(&firmware, [x, y, 0.0])?;
            let trigger = PROBE_SIGMA * rng.normal();
            let q = model.ikm(&firmware, &[x, y, trigger - at_zero[2]])?;
            let mut observation = Observation::motors(q, 3, 0);
            observation.pose[2] = Some(Measured::with_sigma(0.0, PROBE_SIGMA));
            Ok(observation)
        })
        .collect()
}

/// A printed hexagon: the firmware (nominal geometry) prints a mark at the centre and at each
/// corner (radius [`HEXAGON_RADIUS`], first layer), and calipers measure the three diameters,
/// the six sides and the six centre-to-corner distances (noise [`CALIPER_SIGMA`]). Returns the
/// marks as observations (motors only, appended after `first` observations already in the
/// data; corners first, the centre last) and the distances between them.
///
/// # Errors
/// A corner the printer cannot reach.
pub fn printed_distances(
    printer: &Printer,
    first: usize,
    seed: u64,
) -> pkm::Result<(Vec<Observation>, Vec<Distance>)> {
    let model = Model::new();
    let firmware = Printer::nominal();
    let mut rng = Rng::new(seed ^ 0x5851_f42d_4c95_7f2d);
    let mut marks = Vec::new();
    let mut truth = Vec::new();
    for k in 0..7 {
        let a = (90.0 + 60.0 * f64::from(k)).to_radians();
        let r = if k < 6 { HEXAGON_RADIUS } else { 0.0 };
        let target = [r * a.cos(), r * a.sin(), 2e-4];
        marks.push(Observation::motors(model.ikm(&firmware, &target)?, 3, 0));
        truth.push(Vector3::from(printer.nozzle(&firmware, target)?));
    }
    let pairs = [
        (0, 3),
        (1, 4),
        (2, 5),
        (0, 1),
        (1, 2),
        (2, 3),
        (3, 4),
        (4, 5),
        (5, 0),
        (6, 0),
        (6, 1),
        (6, 2),
        (6, 3),
        (6, 4),
        (6, 5),
    ];
    let distances = pairs
        .iter()
        .map(|&(a, b)| Distance {
            a: first + a,
            b: first + b,
            value: (truth[a] - truth[b]).norm() + CALIPER_SIGMA * rng.normal(),
            sigma: Some(CALIPER_SIGMA),
        })
        .collect();
    Ok((marks, distances))
}

/// [`TARGETS`] targets uniform over the print volume (a cylinder of [`VOLUME`]).
pub fn targets(seed: u64) -> Vec<[f64; 3]> {
    let mut rng = Rng::new(seed ^ 0x2545_f491_4f6c_dd1d);
    let (radius, height) = VOLUME;
    let mut out = Vec::with_capacity(TARGETS);
    while out.len() < TARGETS {
        let (x, y) = (rng.uniform(-radius, radius), rng.uniform(-radius, radius));
        if x * x + y * y <= radius * radius {
            out.push([x, y, rng.uniform(0.0, height)]);
        }
    }
    out
}

/// Mean 3-D distance (m) between each target and the true nozzle when the firmware believes
/// `firmware`.
///
/// # Errors
/// A target out of reach.
pub fn mean_error(printer: &Printer, firmware: &[f64], targets: &[[f64; 3]]) -> pkm::Result<f64> {
    let mut sum = 0.0;
    for t in targets {
        let x = printer.nozzle(firmware, *t)?;
        sum += (Vector3::from(x) - Vector3::from(*t)).norm();
    }
    Ok(sum / targets.len().max(1) as f64)
}

/// [`mean_error`] with the rotation about z that no probe height or distance sees taken out:
/// the firmware's tower angles turned together so that their mean change is the truth's (a
/// print then comes out turned on the bed by that mean, a printer's only effect of it).
///
/// # Errors
/// As [`mean_error`].
pub fn mean_error_unrotated(
    printer: &Printer,
    firmware: &[f64],
    targets: &[[f64; 3]],
) -> pkm::Result<f64> {
    let angles: Vec<usize> = printer::PARAM_NAMES
        .iter()
        .enumerate()
        .filter(|(_, n)| n.starts_with("angle"))
        .map(|(s, _)| s)
        .collect();
    let turn = angles
        .iter()
        .map(|&s| printer.truth[s] - firmware[s])
        .sum::<f64>()
        / angles.len().max(1) as f64;
    let mut turned = firmware.to_vec();
    for &s in &angles {
        turned[s] += turn;
    }
    mean_error(printer, &turned, targets)
}

/// A calibration that passed its held-out check.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    /// The identified slots.
    pub params: Vec<f64>,
    /// The identification (report, sigmas, residuals).
    pub calibration: Calibration,
    /// The held-out check.
    pub check: CrossValidation,
}

/// The full 10-slot calibration with the model's tolerances as priors, refused (with
/// [`CalibrationError::NoHeldOutImprovement`]) when it does not predict held-out measurements
/// better than the nominal geometry.
///
/// # Errors
/// Those of [`identify()`] and [`cross_validate()`], and the refusal.
pub fn calibrate(
    observations: &[Observation],
    distances: &[Distance],
) -> Result<Fit, CalibrationError> {
    let model = Model::new();
    let data = Measurements::new(observations, distances);
    let config = CalibrationConfig::default();
    let start = Printer::nominal();
    let calibration = identify(&model, &start, data, &config)?;
    let check = cross_validate(&model, &start, data, &config, FOLDS)?;
    if !check.improves() {
        return Err(CalibrationError::NoHeldOutImprovement {
            start: check.start_rms,
            fitted: check.fitted_rms,
            folds: check.folds,
        });
    }
    Ok(Fit {
        params: calibration.params.clone(),
        calibration,
        check,
    })
}

/// The firmware routines' fit: endstops, radius and two tower angles (tower `held_angle`'s,
/// 1-based, fixed: the rotation about z), rods at nominal, no priors.
///
/// # Errors
/// Those of [`identify()`].
pub fn calibrate_six(
    observations: &[Observation],
    held_angle: usize,
) -> Result<Vec<f64>, CalibrationError> {
    let model = Model::new();
    let mut fixed: Vec<String> = (1..=3).map(|i| format!("rod[{i}]")).collect();
    fixed.push(format!("angle[{held_angle}]"));
    let config = CalibrationConfig {
        fixed,
        priors: false,
        ..CalibrationConfig::default()
    };
    Ok(identify(&model, &Printer::nominal(), observations, &config)?.params)
}

/// The slots as a Klipper `printer.cfg` excerpt, for a firmware whose nominal endstop position
/// is `position_endstop` (m): lengths in mm, angles in deg.
pub fn klipper_config(params: &[f64], position_endstop: f64) -> String {
    let slot = |name: &str| {
        printer::PARAM_NAMES
            .iter()
            .position(|n| *n == name)
            .and_then(|s| params.get(s).copied())
            .unwrap_or(f64::NAN)
    };
    let mut out = format!("[printer]\ndelta_radius: {:.4}\n", slot("radius") * 1e3);
    for (i, tower) in ["a", "b", "c"].iter().enumerate() {
        let i = i + 1;
        out.push_str(&format!(
            "\n[stepper_{tower}]\nposition_endstop: {:.4}\narm_length: {:.4}\nangle: {:.4}\n",
            (position_endstop + slot(&format!("endstop[{i}]"))) * 1e3,
            slot(&format!("rod[{i}]")) * 1e3,
            slot(&format!("angle[{i}]")).to_degrees(),
        ));
    }
    out
}

/// The declared tolerance of slot `name` as `(lo, hi)` (SI), if any.
pub fn tolerance(name: &str) -> Option<(f64, f64)> {
    let s = printer::PARAM_NAMES.iter().position(|n| *n == name)?;
    <printer::Robot as ParallelRobot<f64, 3, 0>>::PARAM_TOLERANCES
        .get(s)
        .copied()
        .flatten()
}
