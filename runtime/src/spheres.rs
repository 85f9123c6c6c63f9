//! The closed-form FKM of the translational platforms (Delta, linear Delta, Orthoglide, 3-UPU,
//! ...): once the joints are known, each closure is a sphere in the pose, `|x - c_i| = L_i`,
//! which the compiler recognises (the closure's difference vector is the pose, up to signs,
//! plus terms without it; the length does not depend on the pose) and emits as
//! [`crate::ParallelRobot::fkm_spheres`]; [`crate::fkm::fkm`] takes it from there. The pose is
//! where the three spheres meet ([`intersect`]): at most two points, mirror images through the
//! plane of the centres.

use nalgebra::{RealField, SVector};

use crate::error::{Error, Result};
use crate::linalg;

/// One closure with the joints known: `|x - centre|^2 = radius_squared` in the pose
/// coordinates (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere<T> {
    /// The centre `c` (m).
    pub centre: SVector<T, 3>,
    /// The radius squared (m^2).
    pub radius_squared: T,
}

/// One chain's working-mode margin at a pose `x` on its sphere:
/// `gradient . (x - centre) + offset`, which is `s df/dq` with the sign `s` of the chain's
/// fixed root (see [`ClosureSpheres`]): `>= 0` exactly when the joint is the root the IKM
/// takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeMargin<T> {
    /// `2 s dc/dq` (m per joint unit).
    pub gradient: SVector<T, 3>,
    /// `s d(rho^2)/dq` (m^2 per joint unit).
    pub offset: T,
}

/// What a generated robot's `fkm_spheres` gives at the joints `q`: its `M` closures as spheres
/// and, when every chain's root is fixed at build time, their working-mode margins (so a root
/// can be checked without the IKM).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosureSpheres<T, const M: usize> {
    /// Chain i's closure as a sphere.
    pub spheres: [Sphere<T>; M],
    /// Chain i's margin, `None` when a chain's root is chosen at run time.
    pub margins: Option<[ModeMargin<T>; M]>,
}

impl<T: RealField + Copy, const M: usize> ClosureSpheres<T, M> {
    /// Whether every chain's margin is `>= 0` at `x` (the joints are the IKM's there), `None`
    /// without margins.
    pub fn margins_hold(&self, x: &SVector<T, 3>) -> Option<bool> {
        Some(margins_hold(&self.spheres, self.margins.as_ref()?, x))
    }
}

/// Whether chain i's margin `margins[i]` is `>= 0` at `x` for every chain of `spheres`.
#[inline(always)]
pub fn margins_hold<T: RealField + Copy>(
    spheres: &[Sphere<T>],
    margins: &[ModeMargin<T>],
    x: &SVector<T, 3>,
) -> bool {
    margins
        .iter()
        .zip(spheres)
        .all(|(m, s)| m.gradient.dot(&(x - s.centre)) + m.offset >= T::zero())
}

/// The points where the three spheres meet: `[c - t n, c + t n]` with `n` the normal
/// `(c_2 - c_1) x (c_3 - c_1)` of the plane of the centres and `c` the foot of the two points
/// in that plane (equal points where the spheres touch).
///
/// With `u = x - c_1` and `a_k = c_k - c_1`, spheres 1 and k give the planes
/// `a_k . u = beta_k = (rho_1^2 - rho_k^2 + |a_k|^2) / 2` (k = 2, 3), whose intersection line
/// is `u_0 + t n` with `u_0` the point of the plane of `a_2`, `a_3` on both (the 2 x 2 Gram
/// system, determinant `|n|^2`), and sphere 1 gives `t^2 |n|^2 = rho_1^2 - |u_0|^2`: one
/// division, one square root.
///
/// # Errors
/// - [`Error::NonFinite`] `{ what: "result" }` for a non-finite centre or radius;
/// - [`Error::Singular`] `{ condition }` when the centres are (near) collinear or coincide:
///   `condition = |a_2| |a_3| / |n|` (`1 / sin` of the angle at `c_1`; infinite for
///   coincident centres), refused above [`linalg::singularity_limit`];
/// - [`Error::Unreachable`] `{ chain: 2, discriminant }` when spheres 1 and 2 do not meet
///   (`discriminant` = their circle's radius^2 < 0, m^2), else `{ chain: 3, .. }` when their
///   circle misses sphere 3 (`discriminant = t^2 |n|^2 < 0`, m^2).
pub fn intersect<T: RealField + Copy>(spheres: &[Sphere<T>; 3]) -> Result<[SVector<T, 3>; 2]> {
    let [s1, s2, s3] = spheres;
    let (foot, tn) = intersect_three(s1, s2, s3)?;
    Ok([foot - tn, foot + tn])
}

/// [`intersect`] of three spheres given apart (chosen from more, not copied into an array), as
/// the foot `c` and the half chord `t n`: the roots are `c -+ t n`.
#[inline(always)]
fn intersect_three<T: RealField + Copy>(
    s1: &Sphere<T>,
    s2: &Sphere<T>,
    s3: &Sphere<T>,
) -> Result<(SVector<T, 3>, SVector<T, 3>)> {
    let c1 = s1.centre;
    let (a2, a3) = (s2.centre - c1, s3.centre - c1);
    let n = a2.cross(&a3);
    let (n2, a22, a33) = (n.norm_squared(), a2.norm_squared(), a3.norm_squared());
    let half: T = nalgebra::convert(0.5);
    let r1 = s1.radius_squared;
    let beta2 = (r1 - s2.radius_squared + a22) * half;
    let beta3 = (r1 - s3.radius_squared + a33) * half;
    let finite =
        linalg::all_finite(&n) & linalg::all_finite(&SVector::<T, 3>::new(beta2, beta3, r1));
    if !finite {
        return Err(Error::NonFinite { what: "result" });
    }
    // sin^2 of the angle at c_1 is n2 / (a22 a33): refused when 1 / sin exceeds the limit.
    let limit: T = nalgebra::convert(linalg::singularity_limit::<T>());
    // All finite here, so no NaN below (an overflow to infinity is refused).
    if n2 * limit * limit <= a22 * a33 {
        let condition = if n2 > T::zero() {
            linalg::to_f64((a22 * a33 / n2).sqrt())
        } else {
            f64::INFINITY
        };
        return Err(Error::Singular { condition });
    }
    // u_0 = l_2 a_2 + l_3 a_3 from the Gram system, whose determinant is |n|^2 (Lagrange).
    let (inv, a23) = (T::one() / n2, a2.dot(&a3));
    let (l2, l3) = (
        (beta2 * a33 - beta3 * a23) * inv,
        (beta3 * a22 - beta2 * a23) * inv,
    );
    let u0 = a2 * l2 + a3 * l3;
    let t2n2 = r1 - u0.norm_squared();
    if t2n2 < T::zero() {
        return Err(unreachable(r1, beta2, a22, t2n2));
    }
    Ok((c1 + u0, n * (t2n2 * inv).sqrt()))
}

/// Which sphere the others miss: spheres 1 and 2 meet iff their circle's radius^2
/// `rho_1^2 - beta_2^2 / |a_2|^2 >= 0`, else sphere 3 misses their circle (`t^2 |n|^2 < 0`).
#[cold]
fn unreachable<T: RealField + Copy>(r1: T, beta2: T, a22: T, t2n2: T) -> Error {
    let circle = r1 - beta2 * beta2 / a22;
    let (chain, discriminant) = if circle < T::zero() {
        (2, circle)
    } else {
        (3, t2n2)
    };
    Error::Unreachable {
        chain,
        discriminant: linalg::to_f64(discriminant),
    }
}

/// The foot and half chord ([`intersect`]) of the best-conditioned three of `spheres`
/// ([`best_triple`]): the roots are `foot -+ tn`.
///
/// # Errors
/// Those of [`best_triple`] and [`intersect`].
#[inline(always)]
pub fn intersect_triple<T: RealField + Copy>(
    spheres: &[Sphere<T>],
) -> Result<(SVector<T, 3>, SVector<T, 3>)> {
    let [i, j, k] = best_triple(spheres)?;
    match (spheres.get(i), spheres.get(j), spheres.get(k)) {
        (Some(a), Some(b), Some(c)) => intersect_three(a, b, c),
        _ => Err(Error::Singular {
            condition: f64::INFINITY,
        }),
    }
}

/// Three spheres whose centres are far from collinear: all of them for three chains; else the
/// first triple (in chain order) whose angle at its first centre has a sine of at least 1/2
/// (the intersection's condition at most 2), or the best triple when none has.
///
/// # Errors
/// [`Error::Singular`] `{ condition: inf }` for fewer than three spheres.
#[inline]
pub fn best_triple<T: RealField + Copy>(spheres: &[Sphere<T>]) -> Result<[usize; 3]> {
    let m = spheres.len();
    if m == 3 {
        return Ok([0, 1, 2]);
    }
    // (triple, |n|^2, |a_2|^2 |a_3|^2): sin^2 = |n|^2 / (|a_2|^2 |a_3|^2), compared without
    // dividing.
    let mut best: Option<([usize; 3], T, T)> = None;
    let four: T = nalgebra::convert(4.0);
    for i in 0..m {
        for j in (i + 1)..m {
            for k in (j + 1)..m {
                let (a2, a3) = (
                    spheres[j].centre - spheres[i].centre,
                    spheres[k].centre - spheres[i].centre,
                );
                let (n2, d2) = (
                    a2.cross(&a3).norm_squared(),
                    a2.norm_squared() * a3.norm_squared(),
                );
                if four * n2 >= d2 {
                    return Ok([i, j, k]);
                }
                if best.is_none_or(|(_, bn, bd)| n2 * bd > bn * d2) {
                    best = Some(([i, j, k], n2, d2));
                }
            }
        }
    }
    best.map(|(t, _, _)| t).ok_or(Error::Singular {
        condition: f64::INFINITY,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn sphere(c: [f64; 3], rho: f64) -> Sphere<f64> {
        Sphere {
            centre: Vector3::from(c),
            radius_squared: rho * rho,
        }
    }

    #[test]
    fn meets_where_the_spheres_meet() {
        let x = Vector3::new(0.12, -0.3, -0.8);
        let centres = [[0.2, 0.0, 0.1], [-0.1, 0.25, 0.05], [-0.1, -0.2, -0.02]];
        let s = centres.map(|c| sphere(c, (x - Vector3::from(c)).norm()));
        let roots = intersect(&s).unwrap_or([Vector3::zeros(); 2]);
        let found = roots
            .iter()
            .map(|r| (r - x).amax())
            .fold(f64::MAX, f64::min);
        assert!(found < 1e-14, "{found}");
        for r in roots {
            for sp in &s {
                let f = (r - sp.centre).norm_squared() - sp.radius_squared;
                assert!(f.abs() < 1e-14, "{f}");
            }
        }
    }

    #[test]
    fn refuses_collinear_centres_and_missing_spheres() {
        let line = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]].map(|c| sphere(c, 1.5));
        assert!(matches!(intersect(&line), Err(Error::Singular { .. })));
        let apart = [[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [0.0, 1.0, 0.0]].map(|c| sphere(c, 1.0));
        assert!(matches!(
            intersect(&apart),
            Err(Error::Unreachable { chain: 2, .. })
        ));
        let miss = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 5.0, 0.0]].map(|c| sphere(c, 1.0));
        assert!(matches!(
            intersect(&miss),
            Err(Error::Unreachable { chain: 3, .. })
        ));
        let mut nan = line;
        nan[1].radius_squared = f64::NAN;
        assert!(matches!(intersect(&nan), Err(Error::NonFinite { .. })));
    }
}
