//! The closed-form FKM of the translational platforms (Delta, linear Delta, Orthoglide, 3-UPU,
//! ...): once the joints are known, each closure is a sphere in the pose, `|x - c_i| = L_i`,
//! which the compiler recognises (the closure's difference vector is the pose, up to signs,
//! plus terms without it; the length does not depend on the pose) and emits as
//! [`crate::ParallelRobot::fkm_spheres`]; [`crate::fkm::fkm`] takes it from there. The pose is where the three spheres meet: trilateration,
//! at most two points, mirror images through the plane of the centres.
//!
//! The frame of the construction: `e_x` from `c_1` to `c_2`, `e_y` towards `c_3` in the plane
//! of the centres, `e_z = e_x x e_y`. Spheres 1 and 2 meet in a circle in the plane
//! `x . e_x = a` (from `c_1`), of radius^2 `rho_1^2 - a^2`; the circle meets sphere 3 at
//! `b` along `e_y` and `+-h` along `e_z`.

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

/// The points where the three spheres meet: `[c - h e_z, c + h e_z]` with `e_z` the unit
/// normal `(c_2 - c_1) x (c_3 - c_1) / |..|` of the plane of the centres and `c` the foot of
/// the two points in that plane (equal points where the spheres touch).
///
/// # Errors
/// - [`Error::NonFinite`] `{ what: "result" }` for a non-finite centre or radius;
/// - [`Error::Singular`] `{ condition }` when the centres are (near) collinear or coincide:
///   `condition = |c_3 - c_1| / dist(c_3, line c_1 c_2)` (`1 / sin` of the angle at `c_1`;
///   infinite for coincident centres), refused above [`linalg::singularity_limit`];
/// - [`Error::Unreachable`] `{ chain: 2, discriminant }` when spheres 1 and 2 do not meet
///   (`discriminant` = the circle's radius^2 < 0, m^2), `{ chain: 3, .. }` when their circle
///   misses sphere 3 (`discriminant = h^2 < 0`, m^2).
pub fn intersect<T: RealField + Copy>(spheres: &[Sphere<T>; 3]) -> Result<[SVector<T, 3>; 2]> {
    let finite = spheres
        .iter()
        .all(|s| linalg::all_finite(&s.centre) && s.radius_squared.is_finite());
    if !finite {
        return Err(Error::NonFinite { what: "result" });
    }
    let [s1, s2, s3] = spheres;
    let (c1, two) = (s1.centre, T::one() + T::one());
    let (e, w) = (s2.centre - c1, s3.centre - c1);
    let d = e.norm();
    let singular = |condition: f64| Error::Singular { condition };
    if d == T::zero() {
        return Err(singular(f64::INFINITY));
    }
    let ex = e / d;
    let i = ex.dot(&w);
    let v = w - ex * i;
    let j = v.norm();
    let condition = if j > T::zero() {
        linalg::to_f64(w.norm() / j)
    } else {
        f64::INFINITY
    };
    if condition > linalg::singularity_limit::<T>() {
        return Err(singular(condition));
    }
    let (ey, r1) = (v / j, s1.radius_squared);
    let ez = ex.cross(&ey);
    let a = (r1 - s2.radius_squared + d * d) / (two * d);
    let circle = r1 - a * a;
    if circle < T::zero() {
        return Err(Error::Unreachable {
            chain: 2,
            discriminant: linalg::to_f64(circle),
        });
    }
    let b = (r1 - s3.radius_squared + i * i + j * j) / (two * j) - i / j * a;
    let h2 = circle - b * b;
    if h2 < T::zero() {
        return Err(Error::Unreachable {
            chain: 3,
            discriminant: linalg::to_f64(h2),
        });
    }
    let foot = c1 + ex * a + ey * b;
    let h = h2.sqrt();
    Ok([foot - ez * h, foot + ez * h])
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
