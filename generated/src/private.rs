//! What generated code calls. Not a stable API: it changes with the code
//! generator, which is why it is `#[doc(hidden)]`.

pub use nalgebra::{self, ComplexField, RealField, SMatrix, SVector};

pub use crate::error::{Error, Result};
pub use crate::linalg;
pub use crate::robot::{Jacobians, ParallelRobot, SensorInfo, Tej};

/// A model-file literal as the scalar type `T` (exact for f64, rounded for f32).
#[inline(always)]
pub fn lit<T: RealField>(v: f64) -> T {
    nalgebra::convert(v)
}

/// `v` as an `f64`, for error reports (NaN if it has no f64 value).
#[inline]
pub fn to_f64<T: RealField + Copy>(v: T) -> f64 {
    linalg::to_f64(v)
}

/// `Err(NonFinite { what })` unless every entry of the `R x C` matrix `m` is
/// finite; generated functions call it on their inputs.
#[inline]
pub fn check_finite<T: RealField + Copy, const R: usize, const C: usize>(
    what: &'static str,
    m: &SMatrix<T, R, C>,
) -> Result<()> {
    if linalg::all_finite(m) {
        Ok(())
    } else {
        Err(Error::NonFinite { what })
    }
}

/// `sqrt(d)` of the discriminant `d` of chain `chain`'s (1-based) closure
/// equation.
///
/// # Errors
/// [`Error::Unreachable`] `{ chain, discriminant: d }` when `d < 0` (the pose is
/// outside that chain's workspace), [`Error::NonFinite`]
/// `{ what: "discriminant" }` when `d` is NaN or infinite.
#[inline]
pub fn sqrt_discriminant<T: RealField + Copy>(chain: usize, d: T) -> Result<T> {
    if !d.is_finite() {
        return Err(Error::NonFinite {
            what: "discriminant",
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

/// `asin(s)` for chain `chain` (1-based), refusing `|s| > 1`.
///
/// # Errors
/// [`Error::Unreachable`] with `discriminant = 1 - s^2` (< 0) when `|s| > 1`,
/// [`Error::NonFinite`] `{ what: "discriminant" }` for non-finite `s`.
#[inline]
pub fn asin_checked<T: RealField + Copy>(chain: usize, s: T) -> Result<T> {
    sqrt_discriminant(chain, T::one() - s * s)?;
    Ok(s.asin())
}

/// `acos(c)` for chain `chain` (1-based), refusing `|c| > 1`.
///
/// # Errors
/// [`Error::Unreachable`] with `discriminant = 1 - c^2` (< 0) when `|c| > 1`,
/// [`Error::NonFinite`] `{ what: "discriminant" }` for non-finite `c`.
#[inline]
pub fn acos_checked<T: RealField + Copy>(chain: usize, c: T) -> Result<T> {
    sqrt_discriminant(chain, T::one() - c * c)?;
    Ok(c.acos())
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
    let v = to_f64(value);
    if v >= lo && v <= hi {
        Ok(())
    } else {
        let outside = if v < lo { lo - v } else { v - hi };
        Err(Error::Unreachable {
            chain,
            discriminant: -outside,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn helpers() {
        assert_eq!(lit::<f32>(0.5), 0.5f32);
        assert_eq!(sqrt_discriminant(2, 4.0f64), Ok(2.0));
        assert_eq!(
            sqrt_discriminant(2, -0.5f64),
            Err(Error::Unreachable {
                chain: 2,
                discriminant: -0.5
            })
        );
        assert_eq!(
            sqrt_discriminant(1, f64::NAN),
            Err(Error::NonFinite {
                what: "discriminant"
            })
        );
        assert!(matches!(
            acos_checked(3, 1.5f32),
            Err(Error::Unreachable { chain: 3, .. })
        ));
        assert_eq!(asin_checked(1, 1.0f64), Ok(core::f64::consts::FRAC_PI_2));
        assert_eq!(
            check_finite("pose", &SVector::<f64, 2>::new(0.0, f64::INFINITY)),
            Err(Error::NonFinite { what: "pose" })
        );
    }
}
