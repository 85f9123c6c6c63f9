//! The settings of an identification: noise model, priors, held slots and stopping rules.

/// Noise model, held slots and stopping rules of [`identify`](super::identify()).
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationConfig {
    /// Default standard deviation of a measured pose translation (m); default `2e-5`
    /// (a laser tracker, 0.02 mm).
    pub translation_sigma: f64,
    /// Default standard deviation of a measured pose rotation (rad); default 0.005 deg.
    pub rotation_sigma: f64,
    /// Standard deviation of each motor reading (`N`, joint units), propagated into every
    /// residual of its observation (the residuals of one pose are then correlated and are
    /// whitened by a Cholesky factor); empty: the motors are exact.
    pub motor_sigma: Vec<f64>,
    /// Slot names held at their starting values whatever the data (e.g. a length known from
    /// a drawing).
    pub fixed: Vec<String>,
    /// Relative singular-value tolerance of the numerical rank; default `sqrt(eps)`
    /// (`1.5e-8`): a direction weaker than that, relative to the strongest, is not resolved
    /// in double precision.
    pub rank_tolerance: f64,
    /// Most slots the identifiability analysis may hold; `None`: half the considered slots.
    /// More means the poses are too few or too alike: [`CalibrationError::RankDeficient`](super::CalibrationError::RankDeficient).
    pub max_held: Option<usize>,
    /// Levenberg-Marquardt iteration limit (default 100).
    pub max_iterations: usize,
    /// Convergence: every parameter step `|dp_j| <= step_tolerance (1 + |p_j|)` (default
    /// `1e-12`), or no step can lower the cost by a relative `1e-14`.
    pub step_tolerance: f64,
    /// Default standard deviation of a measured [`Distance`](super::Distance) (m); default
    /// `2e-5` (calipers, 0.02 mm).
    pub distance_sigma: f64,
    /// Use the model's declared tolerances ([`CalibrationModel::tolerances`](super::CalibrationModel::tolerances))
    /// as the prior: maximum a posteriori instead of least squares (default `true`). A
    /// tolerance `(lo, hi)` about the nominal value is a range the true value lies in; its
    /// prior is the normal distribution with the mean and variance of the uniform one over it
    /// (mean at the centre, standard deviation the half-width over `sqrt(3)`).
    pub priors: bool,
    /// Starting pose for the FKM of the first observation where a pose coordinate is not
    /// measured (`N`; empty: zeros); later observations start from the previous solution.
    pub start_pose: Vec<f64>,
}

impl Default for CalibrationConfig {
    fn default() -> Self {
        Self {
            translation_sigma: 2e-5,
            rotation_sigma: 0.005f64.to_radians(),
            motor_sigma: Vec::new(),
            fixed: Vec::new(),
            rank_tolerance: f64::EPSILON.sqrt(),
            max_held: None,
            max_iterations: 100,
            step_tolerance: 1e-12,
            start_pose: Vec::new(),
            distance_sigma: 2e-5,
            priors: true,
        }
    }
}
