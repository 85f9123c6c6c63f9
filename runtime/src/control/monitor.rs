//! Plausibility checks of the redundant readings: what makes a sensor law
//! fall back to the joint law for one step.

use nalgebra::{RealField, SVector};

use crate::error::Error;
use crate::linalg;
#[cfg(doc)]
use crate::robot::ParallelRobot;

/// Why a redundant controller fell back to joint control for one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// No reading this step (`r` was `None`).
    Missing,
    /// Reading `sensor` (0-based) is NaN or infinite.
    NonFinite {
        /// Index of the sensor in [`ParallelRobot::SENSORS`].
        sensor: usize,
    },
    /// Reading `sensor` is bit-identical for `steps` steps while the
    /// expected reading moved by more than [`FaultConfig::frozen_motion`].
    Frozen {
        /// Index of the sensor in [`ParallelRobot::SENSORS`].
        sensor: usize,
        /// Consecutive steps with an unchanged value.
        steps: usize,
    },
    /// Reading `sensor` disagrees with the expected one by
    /// `innovation = |r - r_d| / |ratio|` (measured units), more than
    /// [`FaultConfig::max_innovation`].
    Implausible {
        /// Index of the sensor in [`ParallelRobot::SENSORS`].
        sensor: usize,
        /// `|r - r_d| / |ratio|` (measured units: m or rad).
        innovation: f64,
    },
    /// The redundant law could not be evaluated (TEJ, redundant FKM or
    /// Jacobian failure at the estimate).
    Estimator(Error),
}

/// Thresholds of the [`SensorMonitor`] (`R` sensors).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultConfig<T, const R: usize> {
    /// Largest plausible innovation `|r - r_d| / |ratio|` per sensor (`R`,
    /// measured units; default 0.2 m or rad). It must exceed the tracking
    /// error plus the geometric error the sensor is there to correct.
    pub max_innovation: SVector<T, R>,
    /// A reading unchanged (bit-identical) for this many consecutive steps
    /// may be frozen (default 50).
    pub frozen_steps: usize,
    /// ... and is declared frozen when the expected measured quantity
    /// `r_d / ratio` moved by more than this since the value froze (`R`,
    /// measured units; default 1e-3 m or rad, about 10 counts of the H4
    /// gripper encoder).
    pub frozen_motion: SVector<T, R>,
}

impl<T: RealField + Copy, const R: usize> Default for FaultConfig<T, R> {
    fn default() -> Self {
        Self {
            max_innovation: SVector::repeat(nalgebra::convert(0.2)),
            frozen_steps: 50,
            frozen_motion: SVector::repeat(nalgebra::convert(1e-3)),
        }
    }
}

/// Whether `a` and `b` have the same bits as `f64` (`+0.0` and `-0.0` differ; f32 widens to
/// f64 exactly, so the test is the bit test of either type). Callers pass finite values.
fn same_bits<T: RealField + Copy>(a: T, b: T) -> bool {
    linalg::to_f64(a).to_bits() == linalg::to_f64(b).to_bits()
}

/// Plausibility checks of the `R` redundant readings, with the little state
/// the frozen-reading detector needs (fixed size, `Copy`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorMonitor<T, const R: usize> {
    last: SVector<T, R>,
    have_last: bool,
    count: [usize; R],
    anchor: SVector<T, R>,
}

impl<T: RealField + Copy, const R: usize> Default for SensorMonitor<T, R> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: RealField + Copy, const R: usize> SensorMonitor<T, R> {
    /// A monitor with no history.
    pub fn new() -> Self {
        Self {
            last: SVector::zeros(),
            have_last: false,
            count: [0; R],
            anchor: SVector::zeros(),
        }
    }

    /// Checks the readings `r` (`R`, reading units) against the expected
    /// readings `r_d` (`R`) with the sensor ratios `ratio` (`R`), and updates
    /// the frozen-reading history. Returns the first fault found, in the
    /// order: missing, non-finite, frozen, implausible; `None` when sound.
    ///
    /// Frozen detection: for each sensor, the number of consecutive steps
    /// with a bit-identical value and the expected measured value `r_d / ratio`
    /// at the start of that run are kept; the sensor is frozen when the run
    /// is at least `frozen_steps` long and `|r_d - r_d(start)| / |ratio| >
    /// frozen_motion`. Missing or non-finite samples leave the history as is.
    pub fn check(
        &mut self,
        config: &FaultConfig<T, R>,
        r: Option<&SVector<T, R>>,
        r_d: &SVector<T, R>,
        ratio: &SVector<T, R>,
    ) -> Option<Fault> {
        let r = match r {
            None => return Some(Fault::Missing),
            Some(r) => r,
        };
        if let Some(k) = r.iter().position(|v| !v.is_finite()) {
            return Some(Fault::NonFinite { sensor: k });
        }
        let mut fault = None;
        for k in 0..R {
            if self.have_last && same_bits(r[k], self.last[k]) {
                self.count[k] = self.count[k].saturating_add(1);
            } else {
                self.count[k] = 0;
                self.anchor[k] = r_d[k];
            }
            self.last[k] = r[k];
            let moved = ((r_d[k] - self.anchor[k]) / ratio[k]).abs();
            if fault.is_none()
                && self.count[k] >= config.frozen_steps
                && moved > config.frozen_motion[k]
            {
                fault = Some(Fault::Frozen {
                    sensor: k,
                    steps: self.count[k],
                });
            }
        }
        self.have_last = true;
        if fault.is_some() {
            return fault;
        }
        for k in 0..R {
            let innovation = ((r[k] - r_d[k]) / ratio[k]).abs();
            // A NaN innovation (zero ratio) or bound is implausible too.
            let plausible = innovation
                .partial_cmp(&config.max_innovation[k])
                .is_some_and(|o| o != core::cmp::Ordering::Greater);
            if !plausible {
                return Some(Fault::Implausible {
                    sensor: k,
                    innovation: linalg::to_f64(innovation),
                });
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A reading that alternates between +0.0 and -0.0 is not bit-identical from one step to
    /// the next, so it is never frozen, while an exactly repeated +0.0 is (the expected reading
    /// moves in both runs).
    #[test]
    fn signed_zeros_are_different_readings() {
        let config = FaultConfig::<f64, 1> {
            max_innovation: SVector::repeat(1e9),
            ..FaultConfig::default()
        };
        let ratio = SVector::<f64, 1>::repeat(1.0);
        let frozen_after = |alternate: bool| {
            let mut m = SensorMonitor::<f64, 1>::new();
            (0..200).position(|k| {
                let v = if alternate && k % 2 == 1 { -0.0 } else { 0.0 };
                let r_d = SVector::<f64, 1>::repeat(1e-3 * k as f64);
                matches!(
                    m.check(&config, Some(&SVector::repeat(v)), &r_d, &ratio),
                    Some(Fault::Frozen { .. })
                )
            })
        };
        assert_eq!(frozen_after(true), None);
        assert!(frozen_after(false).is_some());
    }
}
