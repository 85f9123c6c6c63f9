//! What generated code calls. Not a stable API: it changes with the code
//! generator, which is why it is `#[doc(hidden)]`.

pub use nalgebra::{self, ComplexField, RealField, SMatrix, SVector};

pub use crate::dynamics::{self, DynamicsTerms, RobotDynamics};
pub use crate::error::{Error, Result};
pub use crate::implicit_solve::{MAX_BLOCK, MAX_NEWTON_STEPS, solve_block};
pub use crate::joint_root::{MAX_REFINE_STEPS, RootSearch, RootSide, SCAN_POINTS, solve_in_range};
use crate::linalg::to_f64;
pub use crate::linalg::{self, check_finite};
pub use crate::robot::{
    ControlStep, Jacobians, ParallelRobot, SensorInfo, Tej, check_param_jacobian_lengths,
};
pub use crate::rotation::{Convention, RobotFrame};
pub use crate::spheres::{ClosureSpheres, ModeMargin, Sphere};
pub use crate::step::{StepJacobians, tej_error};

/// A model-file literal as the scalar type `T` (exact for f64, rounded for f32).
#[inline(always)]
pub fn lit<T: RealField>(v: f64) -> T {
    nalgebra::convert(v)
}

/// Whether every value of `a` is finite (no NaN, no infinity), by
/// [`linalg::all_finite_slice`], for the generated `Params::is_finite`.
#[inline(always)]
pub fn all_finite_array<T: RealField + Copy, const K: usize>(a: &[T; K]) -> bool {
    linalg::all_finite_slice(a)
}

/// `sqrt(d)` of the discriminant `d = plus - minus` of chain `chain`'s (1-based)
/// closure equation (`n2 - c^2` for a revolute chain, `k1^2 - 4 k2 k0` for a
/// quadratic one).
///
/// The sign of `d` is judged at the scale of its terms, `max(|plus|, |minus|)`:
/// when that is below the smallest normal number of `T` the terms have
/// underflowed (a geometry or pose near the float limits) and `d`, often
/// exactly `0 - 0`, would pass a false solution off as reachable. Above it, a
/// term's underflow error is at most one unit of the last place of the scale.
///
/// # Errors
/// [`Error::NonFinite`] `{ what: "discriminant" }` when `d` is NaN or
/// infinite, [`Error::Underflow`] `{ chain, scale }` when the scale is zero or
/// below the normal range, [`Error::Unreachable`] `{ chain, discriminant: d }`
/// when `d < 0` (the pose is outside that chain's workspace).
#[inline]
pub fn sqrt_discriminant<T: RealField + Copy>(chain: usize, plus: T, minus: T) -> Result<T> {
    let d = plus - minus;
    if !d.is_finite() {
        return Err(Error::NonFinite {
            what: "discriminant",
        });
    }
    let scale = plus.abs().max(minus.abs());
    if scale < smallest_normal::<T>() {
        return Err(Error::Underflow {
            chain,
            scale: to_f64(scale),
        });
    }
    if d < T::zero() {
        return Err(Error::Unreachable {
            chain,
            discriminant: to_f64(d),
        });
    }
    Ok(d.sqrt())
}

/// The smallest positive normal number of `T` (`f64::MIN_POSITIVE`,
/// `f32::MIN_POSITIVE`): `max_value = (2 - eps) 2^emax`, so `2^emax` and
/// `2^(1 - emax)` below are exact quotients (0 for a type without a largest value).
#[inline(always)]
fn smallest_normal<T: RealField + Copy>() -> T {
    let two = lit::<T>(2.0);
    T::max_value().map_or_else(T::zero, |m| two / (m / (two - T::default_epsilon())))
}

/// The angle `q = atan2(y, x)` of a revolute chain's closed-form solve, where
/// `r = sqrt(x^2 + y^2)` is known without a square root (`r = a^2 + b^2` for
/// `a cos q + b sin q = c`).
///
/// Uses the half-angle form `q = 2 atan(y / (r + x))` for `x >= 0` and
/// `q = 2 atan((r - x) / y)` for `x < 0` (both well conditioned there, one
/// `atan` instead of an `atan2`, which libm makes slower); `atan2` itself when
/// `r` is not positive or the inputs are not finite. Same value as
/// `atan2(y, x)` to a few ulp, in `[-pi, pi]` (`+-pi` for `y = +-0`, `x < 0`).
#[inline(always)]
#[allow(clippy::eq_op)] // x - x is the finiteness test
pub fn revolute_angle<T: RealField + Copy>(y: T, x: T, r: T) -> T {
    let two = T::one() + T::one();
    // x, y and r finite: (x - x) + (y - y) + (r - r) is 0, not NaN.
    let regular = r > T::zero() && (x - x) + (y - y) + (r - r) == T::zero();
    if !regular {
        y.atan2(x)
    } else if x >= T::zero() {
        two * (y / (r + x)).atan()
    } else {
        two * ((r - x) / y).atan()
    }
}

/// `Ok` when joint `value` of chain `chain` (1-based) lies in `[lo, hi]` (its declared range).
///
/// # Errors
/// [`Error::Unreachable`] with `discriminant = -(distance outside the range)` (< 0), so a pose
/// needing a leg longer than its stroke is reported like one outside the closure's reach.
#[inline]
pub fn check_joint_range<T: RealField + Copy>(
    chain: usize,
    value: T,
    lo: f64,
    hi: f64,
) -> Result<()> {
    match distance_outside(to_f64(value), lo, hi) {
        None => Ok(()),
        Some(outside) => Err(Error::Unreachable {
            chain,
            discriminant: -outside,
        }),
    }
}

/// `Ok` when pose variable `variable` lies in `[lo, hi]` (its declared range).
///
/// # Errors
/// [`Error::OutOfRange`] with the variable's name and value otherwise.
#[inline]
pub fn check_pose_range<T: RealField + Copy>(
    variable: &'static str,
    value: T,
    lo: f64,
    hi: f64,
) -> Result<()> {
    let value = to_f64(value);
    match distance_outside(value, lo, hi) {
        None => Ok(()),
        Some(_) => Err(Error::OutOfRange { variable, value }),
    }
}

/// How far `v` lies outside `[lo, hi]`; `None` inside (NaN is outside, by NaN).
fn distance_outside(v: f64, lo: f64, hi: f64) -> Option<f64> {
    if v >= lo && v <= hi {
        None
    } else if v < lo {
        Some(lo - v)
    } else {
        Some(v - hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn revolute_angle_is_atan2() {
        let mut worst = 0.0f64;
        for i in 0..2000 {
            let t = -3.2 + 6.4 * i as f64 / 1999.0;
            for r in [1e-3, 0.7, 2.0, 5e3] {
                let (y, x) = (r * t.sin(), r * t.cos());
                let e = (revolute_angle(y, x, r) - y.atan2(x)).abs();
                worst = worst.max(e);
            }
        }
        assert!(worst < 1e-14, "{worst}");
        let pi = core::f64::consts::PI;
        assert_eq!(revolute_angle(0.0, -1.0, 1.0), pi);
        assert_eq!(revolute_angle(-0.0, -1.0, 1.0), -pi);
        assert_eq!(revolute_angle(0.0, 0.0, 0.0), 0.0);
        assert_eq!(revolute_angle(0.0f64, 1.0, 1.0), 0.0);
        assert!(revolute_angle(f64::NAN, 1.0, 1.0).is_nan());
    }

    #[test]
    fn helpers() {
        assert_eq!(lit::<f32>(0.5), 0.5f32);
        assert_eq!(sqrt_discriminant(2, 5.0f64, 1.0), Ok(2.0));
        assert_eq!(
            sqrt_discriminant(2, 0.5f64, 1.0),
            Err(Error::Unreachable {
                chain: 2,
                discriminant: -0.5
            })
        );
        assert_eq!(
            sqrt_discriminant(1, f64::NAN, 1.0),
            Err(Error::NonFinite {
                what: "discriminant"
            })
        );
        // Terms that underflowed: d = 0 - 0 is no solution.
        assert_eq!(
            sqrt_discriminant(3, 0.0f64, 0.0),
            Err(Error::Underflow {
                chain: 3,
                scale: 0.0
            })
        );
        assert_eq!(
            sqrt_discriminant(1, 1e-310f64, 0.0),
            Err(Error::Underflow {
                chain: 1,
                scale: 1e-310
            })
        );
        assert_eq!(smallest_normal::<f64>(), f64::MIN_POSITIVE);
        assert_eq!(smallest_normal::<f32>(), f32::MIN_POSITIVE);
        assert!(sqrt_discriminant(1, f64::MIN_POSITIVE, 0.0).is_ok());
        assert!(sqrt_discriminant(1, 2e-38f32, 0.0).is_ok());
        assert!(all_finite_array(&[1.0f64, -2.0, 0.0, 1e300]));
        assert!(all_finite_array::<f32, 0>(&[]));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for k in 0..3 {
                let mut a = [1.0f64, 2.0, 3.0];
                a[k] = bad;
                assert!(!all_finite_array(&a), "{a:?}");
            }
        }
        assert_eq!(
            revolute_angle(0.5, f64::INFINITY, 1.0),
            0.5f64.atan2(f64::INFINITY)
        );
        // Non-finite r or y: atan2 as before.
        assert_eq!(revolute_angle(0.5, 1.0, f64::NAN), 0.5f64.atan2(1.0));
        assert_eq!(
            revolute_angle(f64::INFINITY, 1.0, 1.0),
            f64::INFINITY.atan2(1.0)
        );
        assert_eq!(
            check_finite("pose", &SVector::<f64, 2>::new(0.0, f64::INFINITY)),
            Err(Error::NonFinite { what: "pose" })
        );
    }
}
