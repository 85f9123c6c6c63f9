//! The error type shared by the runtime and every generated robot.

use core::fmt;

/// Everything that can go wrong when evaluating a kinematic model.
///
/// No function of this crate panics on bad numbers: each failure is reported
/// as one of these variants. Numbers are carried as `f64` whatever the scalar
/// type of the model, so the error type does not depend on it.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Error {
    /// The pose is outside the workspace of chain `chain` (1-based): its
    /// closure equation has no real root, or its root lies outside the joint's
    /// declared range. `discriminant` < 0 says by how much: the equation's
    /// discriminant (in the solver's units), or minus the joint's distance
    /// outside its range (m or rad).
    Unreachable {
        /// The kinematic chain (1-based) that cannot reach the pose.
        chain: usize,
        /// The (negative) discriminant of its equation, or minus the joint's
        /// distance outside its range.
        discriminant: f64,
    },
    /// A matrix that must be inverted is (near) singular. `condition` is the
    /// row-equilibrated 1-norm condition estimate (`f64::INFINITY` when a
    /// column or pivot is exactly zero, or when a matrix that must be positive
    /// definite is not).
    Singular {
        /// Row-equilibrated 1-norm condition number of the refused matrix.
        condition: f64,
    },
    /// A non-finite value appeared in `what` (e.g. "pose", "params", "joints",
    /// "readings", "jacobian", "result").
    NonFinite {
        /// Which quantity held the NaN or infinity.
        what: &'static str,
    },
    /// An iterative solver stopped after `iterations` with residual norm
    /// `residual`.
    NotConverged {
        /// Number of iterations performed before giving up.
        iterations: usize,
        /// Norm of the residual at the last iterate.
        residual: f64,
    },
    /// Pose variable `variable` is `value` (m or rad), outside its declared range (the
    /// model's `theta: angle in LO .. HI`, the generated `POSE_RANGES`): the IKM refuses it.
    OutOfRange {
        /// The pose variable's name (one of the robot's `POSE_NAMES`).
        variable: &'static str,
        /// Its value, SI units.
        value: f64,
    },
    /// The FKM converged (the loops close within the tolerances after `iterations`) to a
    /// pose of another assembly or working mode than the model's, so the pose is refused:
    /// either a pose variable is outside its declared range (`outside`), or every variable
    /// is in range but `IKM(pose)` does not give back the joints (`joint_mismatch`).
    OtherAssemblyMode {
        /// Iterations the solver used to converge.
        iterations: usize,
        /// The first pose variable outside its declared range and its value (m or rad);
        /// `None` when the pose is within every declared range.
        outside: Option<(&'static str, f64)>,
        /// `|IKM(pose) - q|_inf`, joint units (rad or m): above the FKM's `branch_tolerance`;
        /// infinite when the IKM refuses the pose, as it does any pose outside a range.
        joint_mismatch: f64,
    },
    /// The closure equation of chain `chain` (1-based) is too small for the
    /// scalar type: its terms (`scale`, in the solver's units) are zero or
    /// below the normal range (about `2.2e-308` for `f64`, `1.2e-38` for
    /// `f32`), so they have lost their precision and the solve cannot tell a
    /// reachable pose from an unreachable one (a geometry or pose scaled
    /// towards the float limits).
    Underflow {
        /// The kinematic chain (1-based) whose equation underflows.
        chain: usize,
        /// The larger of the discriminant's two terms.
        scale: f64,
    },
    /// The redundant FKM's estimate does not explain the readings
    /// ([`fkm_redundant`](crate::fkm::fkm_redundant)): the statistic `what`
    /// is `value`, above its `bound`. `what` is `"chi2"` (the weighted
    /// residual sum of squares, against the chi-square bound of the
    /// configuration) or `"motors"` (the largest `|IKM(x) - q| / motor_sigma`
    /// at the estimate, infinite when the IKM of the estimate fails: an
    /// estimate outside the workspace).
    Inconsistent {
        /// Which test failed: `"chi2"` or `"motors"`.
        what: &'static str,
        /// The statistic (dimensionless).
        value: f64,
        /// Its largest accepted value.
        bound: f64,
    },
    /// Neither root of the closure of chain `chain` (1-based) satisfies the chain's
    /// `branch where` condition at this pose, so the model's assembly mode cannot reach it.
    /// Only a chain whose root is selected at run time reports it (a condition that picks
    /// the same root at every reference and probe pose is decided at build time).
    BranchCondition {
        /// The kinematic chain (1-based) whose condition no root satisfies.
        chain: usize,
    },
    /// A rotation (or position) that the model's pose cannot make
    /// ([`RobotFrame::pose_from_rotation`](crate::rotation::RobotFrame::pose_from_rotation)):
    /// the closest pose misses it by `residual` (rad for the rotation's angle, m for the
    /// position), e.g. a tilt given to a robot that only turns about `z`.
    Unrepresentable {
        /// Norm of the residual `(position - t(x), log(rotation R(x)^T))` at the closest pose.
        residual: f64,
    },
    /// A slice argument `what` has `found` entries where `expected` are needed.
    Length {
        /// Which argument has the wrong length.
        what: &'static str,
        /// The length required.
        expected: usize,
        /// The length given.
        found: usize,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::Unreachable {
                chain,
                discriminant,
            } => write!(
                f,
                "pose is outside the workspace: chain {chain} cannot reach it (its closure \
                 equation has no real root, or the root is outside the joint's declared range; \
                 discriminant {discriminant:e})"
            ),
            Error::Singular { condition } => write!(
                f,
                "matrix is singular or too ill-conditioned to invert \
                 (equilibrated condition number {condition:e})"
            ),
            Error::NonFinite { what } => write!(f, "non-finite value (NaN or infinity) in {what}"),
            Error::NotConverged {
                iterations,
                residual,
            } => write!(
                f,
                "iterative solver did not converge after {iterations} iterations \
                 (residual norm {residual:e})"
            ),
            Error::OutOfRange { variable, value } => write!(
                f,
                "pose variable `{variable}` = {value:e} is outside its declared range"
            ),
            Error::OtherAssemblyMode {
                iterations,
                outside,
                joint_mismatch,
            } => {
                write!(
                    f,
                    "forward kinematics converged after {iterations} iterations to a pose of \
                     another assembly mode: "
                )?;
                match outside {
                    Some((variable, value)) => write!(
                        f,
                        "pose variable `{variable}` = {value:e} is outside its declared range"
                    ),
                    None if joint_mismatch.is_finite() => write!(
                        f,
                        "the IKM of that pose differs from the joints by {joint_mismatch:e}"
                    ),
                    None => write!(f, "the IKM refuses that pose"),
                }
            }
            Error::Underflow { chain, scale } => write!(
                f,
                "the closure equation of chain {chain} underflows the scalar type \
                 (terms of size {scale:e}): reachability cannot be decided at this scale"
            ),
            Error::Inconsistent { what, value, bound } => write!(
                f,
                "the readings are inconsistent with the model: {what} = {value:e} \
                 exceeds its bound {bound:e}"
            ),
            Error::BranchCondition { chain } => write!(
                f,
                "no root of the closure equation of chain {chain} satisfies its branch \
                 condition: the pose needs another assembly mode"
            ),
            Error::Length {
                what,
                expected,
                found,
            } => write!(f, "{what} has {found} entries, expected {expected}"),
            Error::Unrepresentable { residual } => write!(
                f,
                "the model's pose cannot make this rotation or position: the closest pose \
                 misses it by {residual:e} (rad or m)"
            ),
        }
    }
}

impl core::error::Error for Error {}

/// `Result` with this crate's [`Error`] as the default error type.
pub type Result<T, E = Error> = core::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_mentions_the_numbers() {
        let cases: [(Error, &[&str]); 12] = [
            (
                Error::Unreachable {
                    chain: 3,
                    discriminant: -0.25,
                },
                &["chain 3", "-2.5e-1"],
            ),
            (Error::Singular { condition: 1.0e9 }, &["1e9"]),
            (Error::NonFinite { what: "pose" }, &["pose"]),
            (
                Error::NotConverged {
                    iterations: 20,
                    residual: 1.5e-3,
                },
                &["20 iterations", "1.5e-3"],
            ),
            (
                Error::OutOfRange {
                    variable: "theta",
                    value: 2.5,
                },
                &["`theta` = 2.5e0", "range"],
            ),
            (
                Error::OtherAssemblyMode {
                    iterations: 4,
                    outside: Some(("theta", 2.97)),
                    joint_mismatch: f64::INFINITY,
                },
                &["converged after 4", "`theta` = 2.97e0"],
            ),
            (
                Error::OtherAssemblyMode {
                    iterations: 6,
                    outside: None,
                    joint_mismatch: 0.25,
                },
                &["another assembly mode", "2.5e-1"],
            ),
            (
                Error::Underflow {
                    chain: 2,
                    scale: 1e-320,
                },
                &["chain 2", "1e-320"],
            ),
            (
                Error::Inconsistent {
                    what: "chi2",
                    value: 1.5e6,
                    bound: 37.3,
                },
                &["chi2 = 1.5e6", "3.73e1"],
            ),
            (
                Error::Length {
                    what: "df_dp",
                    expected: 12,
                    found: 3,
                },
                &["df_dp has 3 entries, expected 12"],
            ),
            (
                Error::BranchCondition { chain: 2 },
                &["chain 2", "branch condition"],
            ),
            (
                Error::Unrepresentable { residual: 0.25 },
                &["cannot make", "2.5e-1"],
            ),
        ];
        for (error, needles) in cases {
            let s = error.to_string();
            for needle in needles {
                assert!(s.contains(needle), "{needle:?} not in {s:?}");
            }
        }
    }

    #[test]
    fn is_std_error() {
        fn takes(_: &dyn std::error::Error) {}
        takes(&Error::Singular {
            condition: f64::INFINITY,
        });
    }
}
