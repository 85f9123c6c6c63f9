//! What was measured at one calibration pose.

/// One measured value (SI: m, rad; a reading in reading units) and its standard deviation
/// (`None`: the default for its kind: for a reading, the sensor's quantisation noise
/// `resolution / sqrt(12)` in reading units; for a pose coordinate, the
/// [`CalibrationConfig`](super::CalibrationConfig) default for translations or rotations).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measured {
    /// The measured value.
    pub value: f64,
    /// Its standard deviation (same units), or `None` for the default of its kind.
    pub sigma: Option<f64>,
}

impl Measured {
    /// A value with the default standard deviation of its kind.
    pub fn new(value: f64) -> Self {
        Self { value, sigma: None }
    }

    /// A value with an explicit standard deviation.
    pub fn with_sigma(value: f64, sigma: f64) -> Self {
        Self {
            value,
            sigma: Some(sigma),
        }
    }
}

/// One calibration pose: the motor positions (always) and whatever else was measured there.
#[derive(Clone, Debug, PartialEq)]
pub struct Observation {
    /// Motor positions (`N`, joint units: rad or m).
    pub q: Vec<f64>,
    /// External pose measurements (`N`, in `POSE_NAMES` order; `None` where not measured, e.g.
    /// a laser tracker gives x, y, z but not theta).
    pub pose: Vec<Option<Measured>>,
    /// Redundant readings (`R`, reading units, in sensor order; `None` where not read).
    pub readings: Vec<Option<Measured>>,
}

impl Observation {
    /// An observation of the motors only, with nothing else measured (`n` pose coordinates,
    /// `r` sensors); fill `pose` and `readings` afterwards.
    pub fn motors(q: Vec<f64>, n: usize, r: usize) -> Self {
        Self {
            q,
            pose: vec![None; n],
            readings: vec![None; r],
        }
    }

    /// Number of measured values (pose coordinates and readings) in this observation.
    pub fn measured_count(&self) -> usize {
        self.pose.iter().flatten().count() + self.readings.iter().flatten().count()
    }
}

/// A distance measured between the tool positions of two observations (calipers across a
/// printed artefact, a ballbar): the Euclidean distance over the pose's translation
/// coordinates (those that are not angles), so that it sees no whole-frame motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Distance {
    /// The first observation (0-based index into the observations).
    pub a: usize,
    /// The second observation.
    pub b: usize,
    /// The measured distance (m).
    pub value: f64,
    /// Its standard deviation (m), or `None` for
    /// [`CalibrationConfig::distance_sigma`](super::CalibrationConfig::distance_sigma).
    pub sigma: Option<f64>,
}

/// Everything measured in one campaign: the observations and the distances between them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measurements<'a> {
    /// One entry per calibration pose.
    pub observations: &'a [Observation],
    /// Distances between pairs of those poses.
    pub distances: &'a [Distance],
}

impl<'a> Measurements<'a> {
    /// Observations and distances.
    pub fn new(observations: &'a [Observation], distances: &'a [Distance]) -> Self {
        Self {
            observations,
            distances,
        }
    }

    /// Number of measured values: pose coordinates, readings and distances.
    pub fn measured_count(&self) -> usize {
        self.observations
            .iter()
            .map(Observation::measured_count)
            .sum::<usize>()
            + self.distances.len()
    }
}

impl<'a> From<&'a [Observation]> for Measurements<'a> {
    fn from(observations: &'a [Observation]) -> Self {
        Self::new(observations, &[])
    }
}

impl<'a> From<&'a Vec<Observation>> for Measurements<'a> {
    fn from(observations: &'a Vec<Observation>) -> Self {
        Self::new(observations, &[])
    }
}
