//! The campaign of the worked example and of its acceptance test: for one simulated printer,
//! every scenario calibrated and judged.

use pkm::calibration::CalibrationError;

use crate::{
    Fit, Pattern, Printer, calibrate, calibrate_six, mean_error, printed_distances, probe, targets,
};

/// How one calibration scenario came out on one printer.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// The full fit, or why it was refused.
    pub fit: Result<Fit, CalibrationError>,
    /// Mean 3-D error (m) over the targets with the fit's slots (the nominal's if refused).
    pub error: f64,
}

/// Every scenario on one printer.
#[derive(Clone, Debug, PartialEq)]
pub struct Campaign {
    /// The printer.
    pub printer: Printer,
    /// Mean 3-D error (m) of the nominal geometry.
    pub nominal: f64,
    /// 7 probe points, the 10-slot fit with priors.
    pub seven: Outcome,
    /// 7 points, the firmware's six-slot fit with tower 1, 2 or 3's angle held (mean error, m).
    pub seven_six: [f64; 3],
    /// 37 probe points, the 10-slot fit.
    pub thirty_seven: Outcome,
    /// 37 points, the six-slot fits.
    pub thirty_seven_six: [f64; 3],
    /// 7 points and the printed hexagon's 9 distances.
    pub seven_distances: Outcome,
    /// 37 points and the distances.
    pub thirty_seven_distances: Outcome,
}

/// The campaign on printer `seed` (the probe and caliper noise and the targets seeded by it).
///
/// # Errors
/// A point or target out of reach (a simulation error, not a calibration one).
pub fn run(seed: u64) -> pkm::Result<Campaign> {
    let printer = Printer::draw(seed);
    let judge = targets(seed);
    let nominal = mean_error(&printer, &Printer::nominal(), &judge)?;
    let outcome = |fit: Result<Fit, CalibrationError>| -> pkm::Result<Outcome> {
        let error = match &fit {
            Ok(f) => mean_error(&printer, &f.params, &judge)?,
            Err(_) => nominal,
        };
        Ok(Outcome { fit, error })
    };
    let six = |obs: &[pkm::calibration::Observation]| -> pkm::Result<[f64; 3]> {
        let mut out = [f64::NAN; 3];
        for (k, slot) in out.iter_mut().enumerate() {
            *slot = match calibrate_six(obs, k + 1) {
                Ok(p) => mean_error(&printer, &p, &judge)?,
                Err(_) => nominal,
            };
        }
        Ok(out)
    };
    let seven = probe(&printer, Pattern::Seven, seed)?;
    let thirty_seven = probe(&printer, Pattern::ThirtySeven, seed)?;
    let with_distances = |probed: &[pkm::calibration::Observation]| -> pkm::Result<Outcome> {
        let (marks, distances) = printed_distances(&printer, probed.len(), seed)?;
        let mut all = probed.to_vec();
        all.extend(marks);
        outcome(calibrate(&all, &distances))
    };
    Ok(Campaign {
        nominal,
        seven: outcome(calibrate(&seven, &[]))?,
        seven_six: six(&seven)?,
        thirty_seven: outcome(calibrate(&thirty_seven, &[]))?,
        thirty_seven_six: six(&thirty_seven)?,
        seven_distances: with_distances(&seven)?,
        thirty_seven_distances: with_distances(&thirty_seven)?,
        printer,
    })
}
