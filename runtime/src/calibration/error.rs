//! Why an identification failed: [`CalibrationError`].

use core::fmt;

use crate::error::Error;

/// Why an identification failed. `observation` is the 0-based index into the observations.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum CalibrationError {
    /// Fewer measured values than slots to identify (or no observation at all).
    TooFewObservations {
        /// Observations given.
        observations: usize,
        /// Measured values (pose coordinates and readings) in them.
        measured: usize,
        /// Slots to identify.
        parameters: usize,
    },
    /// A vector of the wrong length: `what` is `"q"`, `"pose"`, `"readings"`, `"start"`,
    /// `"motor_sigma"` or `"start_pose"` (`observation` is `None` for the last three).
    Length {
        /// The observation, if the vector belongs to one.
        observation: Option<usize>,
        /// Which vector.
        what: &'static str,
        /// Required length.
        expected: usize,
        /// Given length.
        found: usize,
    },
    /// A NaN or infinity in `what` (e.g. `"q2"`, `"pose x"`, `"reading gripper"`, `"start l[1]"`).
    NonFinite {
        /// The observation, if the value belongs to one.
        observation: Option<usize>,
        /// The quantity.
        what: String,
    },
    /// A standard deviation that is not finite and positive.
    BadSigma {
        /// The observation, if the sigma belongs to one.
        observation: Option<usize>,
        /// The quantity whose sigma it is.
        what: String,
        /// The value given.
        sigma: f64,
    },
    /// A slot name in [`CalibrationConfig::fixed`](super::CalibrationConfig::fixed) that the model does not have.
    UnknownParameter {
        /// The name given.
        name: String,
    },
    /// A distance names an observation that does not exist.
    UnknownObservation {
        /// The distance (0-based index into the distances).
        distance: usize,
        /// The index it names.
        observation: usize,
        /// How many observations there are.
        observations: usize,
    },
    /// A distance that cannot be a measurement (the same observation twice, a negative or
    /// non-finite value).
    BadDistance {
        /// The distance (0-based index into the distances).
        distance: usize,
        /// What is wrong.
        reason: String,
    },
    /// The held-out check refused the fit: on the measurements left out of each fold's fit,
    /// the fitted parameters predict no better than the starting ones (the fit follows the
    /// noise, or the model cannot represent the robot).
    NoHeldOutImprovement {
        /// Weighted rms of the held-out residuals at the starting parameters.
        start: f64,
        /// Weighted rms of the held-out residuals at each fold's fitted parameters.
        fitted: f64,
        /// Folds.
        folds: usize,
    },
    /// The FKM finds no pose for these motors in the working mode (with the current
    /// parameters): the motors cannot reach a pose, or a singularity is in the way.
    Unreachable {
        /// The observation.
        observation: usize,
        /// What the FKM reported.
        cause: Error,
    },
    /// The model failed at an observation's pose for another reason.
    Model {
        /// The observation.
        observation: usize,
        /// What the model reported.
        cause: Error,
    },
    /// The data leave more slots unidentifiable than allowed (`max_held`), or none is
    /// identifiable.
    RankDeficient {
        /// Numerical rank.
        rank: usize,
        /// Slots considered.
        parameters: usize,
        /// The slots that would have to be held.
        held: Vec<String>,
    },
    /// Levenberg-Marquardt stopped at the iteration limit.
    NotConverged {
        /// Iterations done.
        iterations: usize,
        /// Weighted cost (sum of squared whitened residuals) at the last iterate.
        cost: f64,
    },
}

impl fmt::Display for CalibrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let at = |o: &Option<usize>| match o {
            Some(o) => format!("observation {o}: "),
            None => String::new(),
        };
        match self {
            Self::TooFewObservations {
                observations,
                measured,
                parameters,
            } => write!(
                f,
                "too few observations: {observations} observations with {measured} measured values \
                 cannot identify {parameters} parameters (at least {parameters} values are needed)"
            ),
            Self::Length {
                observation,
                what,
                expected,
                found,
            } => write!(
                f,
                "{}{what} has {found} entries, expected {expected}",
                at(observation)
            ),
            Self::NonFinite { observation, what } => {
                write!(
                    f,
                    "{}non-finite value (NaN or infinity) in {what}",
                    at(observation)
                )
            }
            Self::BadSigma {
                observation,
                what,
                sigma,
            } => write!(
                f,
                "{}standard deviation of {what} must be finite and positive, got {sigma}",
                at(observation)
            ),
            Self::UnknownParameter { name } => {
                write!(f, "unknown parameter `{name}` in the fixed set")
            }
            Self::UnknownObservation {
                distance,
                observation,
                observations,
            } => write!(
                f,
                "distance {distance}: observation {observation} does not exist (there are {observations} observations, 0-based)"
            ),
            Self::BadDistance { distance, reason } => {
                write!(f, "distance {distance}: {reason}")
            }
            Self::NoHeldOutImprovement {
                start,
                fitted,
                folds,
            } => write!(
                f,
                "the fit does not improve the held-out residuals ({folds}-fold cross-validation: \
                 weighted rms {fitted:.4} with the fitted parameters against {start:.4} with the \
                 starting ones): the start predicts the measurements left out as well, so the fit \
                 follows the noise or there is nothing to correct; add measurements, or declare \
                 tolerances (priors) for the weakly seen parameters"
            ),
            Self::Unreachable { observation, cause } => write!(
                f,
                "observation {observation}: the motors do not reach a pose of the working mode ({cause})"
            ),
            Self::Model { observation, cause } => {
                write!(f, "observation {observation}: {cause}")
            }
            Self::RankDeficient {
                rank,
                parameters,
                held,
            } => write!(
                f,
                "rank deficient: these data identify only {rank} of {parameters} parameters \
                 (unidentifiable: {}); measure more, or more varied, poses, or fix parameters, \
                 or declare their tolerances (priors)",
                held.join(", ")
            ),
            Self::NotConverged { iterations, cost } => write!(
                f,
                "identification did not converge after {iterations} iterations (weighted cost {cost:e})"
            ),
        }
    }
}

impl std::error::Error for CalibrationError {}
