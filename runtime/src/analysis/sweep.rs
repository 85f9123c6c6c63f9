//! The sampled poses: each coordinate fixed or swept over a range at cell centres, so that
//! `samples x cell volume` estimates a volume without bias.

use core::fmt;

use super::model::MapRobot;

/// One pose coordinate of a sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Axis {
    /// Held at a value (SI).
    Fixed(f64),
    /// `points` cell centres `lo + (k + 1/2) (hi - lo) / points` (SI, `lo < hi`).
    Swept {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
        /// Samples along it.
        points: usize,
    },
}

/// Why a sweep cannot be built. The messages name the coordinate.
#[derive(Clone, Debug, PartialEq)]
pub enum SweepError {
    /// No pose coordinate of that name.
    UnknownCoordinate(String),
    /// A swept coordinate with no declared range and none given.
    NoRange(String),
    /// A range with `lo >= hi` (or not finite).
    EmptyRange {
        /// The coordinate.
        name: String,
        /// The range given.
        lo: f64,
        /// Its upper end.
        hi: f64,
    },
    /// A fixed value or range outside the declared range.
    OutsideDeclared {
        /// The coordinate.
        name: String,
    },
    /// Fewer than one point per axis, or more than `MAX_SAMPLES` poses in all.
    Size(usize),
}

impl fmt::Display for SweepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SweepError::UnknownCoordinate(name) => {
                write!(f, "the model has no pose coordinate `{name}`")
            }
            SweepError::NoRange(name) => write!(
                f,
                "pose coordinate `{name}` has no declared range: declare one (`{name}: length in LO .. HI`) or give it (`{name}=LO..HI`)"
            ),
            SweepError::EmptyRange { name, lo, hi } => write!(
                f,
                "the range of `{name}` is empty or reversed ({lo:e} .. {hi:e}): give LO < HI"
            ),
            SweepError::OutsideDeclared { name } => {
                write!(f, "`{name}` is asked outside its declared range")
            }
            SweepError::Size(points) => write!(
                f,
                "{points} points per axis: give between 1 and a total of {MAX_SAMPLES} poses"
            ),
        }
    }
}

impl std::error::Error for SweepError {}

/// The largest number of poses a sweep may have.
pub const MAX_SAMPLES: usize = 100_000_000;

/// A grid of poses: one [`Axis`] per pose coordinate; the first coordinate varies fastest.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// One per pose coordinate.
    pub axes: Vec<Axis>,
}

impl Sweep {
    /// Every coordinate of `robot` swept over its declared range at `points` per axis, except
    /// those of `fixed` (`(name, value)`) and with the ranges of `ranges` (`(name, lo, hi)`)
    /// in place of the declared ones (within them).
    ///
    /// # Errors
    /// [`SweepError`] naming the coordinate.
    pub fn new(
        robot: &MapRobot,
        fixed: &[(String, f64)],
        ranges: &[(String, f64, f64)],
        points: usize,
    ) -> Result<Self, SweepError> {
        let index = |name: &str| {
            robot
                .pose_names
                .iter()
                .position(|p| p == name)
                .ok_or_else(|| SweepError::UnknownCoordinate(name.to_string()))
        };
        let mut axes: Vec<Option<Axis>> = vec![None; robot.n()];
        let declared = |i: usize| robot.pose_ranges.get(i).copied().flatten();
        let within = |i: usize, lo: f64, hi: f64| {
            declared(i).is_none_or(|(dlo, dhi)| dlo <= lo && hi <= dhi)
        };
        for (name, value) in fixed {
            let i = index(name)?;
            if !value.is_finite() || !within(i, *value, *value) {
                return Err(SweepError::OutsideDeclared { name: name.clone() });
            }
            axes[i] = Some(Axis::Fixed(*value));
        }
        if points == 0 {
            return Err(SweepError::Size(points));
        }
        for (name, lo, hi) in ranges {
            let i = index(name)?;
            if lo >= hi || !lo.is_finite() || !hi.is_finite() {
                return Err(SweepError::EmptyRange {
                    name: name.clone(),
                    lo: *lo,
                    hi: *hi,
                });
            }
            if !within(i, *lo, *hi) {
                return Err(SweepError::OutsideDeclared { name: name.clone() });
            }
            axes[i] = Some(Axis::Swept {
                lo: *lo,
                hi: *hi,
                points,
            });
        }
        let mut out = Vec::with_capacity(robot.n());
        for (i, axis) in axes.into_iter().enumerate() {
            let name = robot.pose_names.get(i).cloned().unwrap_or_default();
            out.push(match axis {
                Some(a) => a,
                None => {
                    let (lo, hi) = declared(i).ok_or(SweepError::NoRange(name))?;
                    Axis::Swept { lo, hi, points }
                }
            });
        }
        let sweep = Self { axes: out };
        if sweep.len().is_none_or(|n| n > MAX_SAMPLES) {
            return Err(SweepError::Size(points));
        }
        Ok(sweep)
    }

    /// Number of poses (`None` on overflow).
    pub fn len(&self) -> Option<usize> {
        self.axes.iter().try_fold(1usize, |acc, a| match a {
            Axis::Fixed(_) => Some(acc),
            Axis::Swept { points, .. } => acc.checked_mul(*points),
        })
    }

    /// Whether it has no pose.
    pub fn is_empty(&self) -> bool {
        self.len() == Some(0)
    }

    /// The swept coordinates, in order.
    pub fn swept(&self) -> Vec<usize> {
        (0..self.axes.len())
            .filter(|&i| matches!(self.axes.get(i), Some(Axis::Swept { .. })))
            .collect()
    }

    /// Pose number `index` into `x` (`N`).
    pub fn pose(&self, mut index: usize, x: &mut [f64]) {
        for (a, xi) in self.axes.iter().zip(x.iter_mut()) {
            *xi = match *a {
                Axis::Fixed(v) => v,
                Axis::Swept { lo, hi, points } => {
                    let k = index % points;
                    index /= points;
                    lo + (k as f64 + 0.5) * (hi - lo) / points as f64
                }
            };
        }
    }

    /// The volume of one cell (SI: m^k rad^j over the swept coordinates).
    pub fn cell_volume(&self) -> f64 {
        self.axes
            .iter()
            .map(|a| match *a {
                Axis::Fixed(_) => 1.0,
                Axis::Swept { lo, hi, points } => (hi - lo) / points as f64,
            })
            .product()
    }

    /// The region swept: `(lo, hi)` per coordinate (`(v, v)` for a fixed one).
    pub fn region(&self) -> (Vec<f64>, Vec<f64>) {
        self.axes
            .iter()
            .map(|a| match *a {
                Axis::Fixed(v) => (v, v),
                Axis::Swept { lo, hi, .. } => (lo, hi),
            })
            .unzip()
    }
}
