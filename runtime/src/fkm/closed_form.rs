//! [`fkm`](crate::fkm::fkm) by the closed form, where the model has one: both roots of the
//! sphere intersection ([`crate::spheres`]), then the one that is a pose of the model.

use nalgebra::{RealField, SVector};

use crate::error::{Error, Result};
use crate::fkm::{FkmConfig, FkmSolution, check_assembly_mode, check_pose_ranges};
use crate::linalg;
use crate::robot::ParallelRobot;
use crate::spheres::{ClosureSpheres, intersect};

/// Both roots of the closed-form FKM of `Rb` at `q` (see [`intersect`]), `None` when the model
/// has no closed form ([`ParallelRobot::fkm_spheres`]), each as a pose vector; neither is
/// checked against the declared ranges or the IKM's working mode.
///
/// # Errors
/// [`Error::NonFinite`] `{ what: "joints" }` for non-finite `q`, else those of [`intersect`].
pub fn fkm_roots<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    q: &SVector<T, N>,
) -> Result<Option<[SVector<T, N>; 2]>>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    if !linalg::all_finite(q) {
        return Err(Error::NonFinite { what: "joints" });
    }
    let Some(ClosureSpheres { spheres, .. }) = Rb::fkm_spheres(p, q) else {
        return Ok(None);
    };
    Ok(Some(intersect(&spheres)?.map(|r| pose_of::<T, N>(&r))))
}

/// `x` with each coordinate within `tol (1 + |bound|)` outside a declared bound put on it: a
/// root computed a rounding error past a bound (the nozzle on the bed, z = 0) is the pose on
/// the bound, which the IKM takes.
fn snap_to_ranges<Rb, T, const N: usize, const R: usize>(
    mut x: SVector<T, N>,
    tol: T,
) -> SVector<T, N>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    let tol = linalg::to_f64(tol);
    for (v, range) in x.iter_mut().zip(Rb::POSE_RANGES.iter()) {
        if let Some((lo, hi)) = *range {
            let f = linalg::to_f64(*v);
            if f < lo && lo - f <= tol * (1.0 + lo.abs()) {
                *v = nalgebra::convert(lo);
            } else if f > hi && f - hi <= tol * (1.0 + hi.abs()) {
                *v = nalgebra::convert(hi);
            }
        }
    }
    x
}

/// A root as a pose vector (`fkm_spheres` is only generated for N = 3; total anyway).
fn pose_of<T: RealField + Copy, const N: usize>(r: &SVector<T, 3>) -> SVector<T, N> {
    SVector::<T, N>::from_fn(|k, _| r.get(k).copied().unwrap_or_else(T::zero))
}

/// [`crate::fkm::fkm`] by the closed form: the root that is a pose of the model (every pose
/// variable within its declared range and `IKM(root) = q` within `branch_tolerance`), the
/// one nearer `start` (max-norm) when both are; `None` without a closed form.
pub(crate) fn closed_form<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    q: &SVector<T, N>,
    start: &SVector<T, N>,
    config: &FkmConfig<T>,
) -> Option<Result<FkmSolution<T, N>>>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    let closure = Rb::fkm_spheres(p, q)?;
    let spheres = closure.spheres;
    let roots = match intersect(&spheres) {
        Ok(roots) => {
            roots.map(|r| snap_to_ranges::<Rb, T, N, R>(pose_of(&r), config.step_tolerance))
        }
        Err(e) => return Some(Err(e)),
    };
    let [near, far] = if (roots[0] - start).amax() <= (roots[1] - start).amax() {
        roots
    } else {
        [roots[1], roots[0]]
    };
    // |f(x, q)|_inf from the spheres: f_i = |x - c_i|^2 - rho_i^2 is the closure itself.
    let solution = |pose: SVector<T, N>| {
        let t = translation(&pose);
        let residual = spheres.iter().fold(T::zero(), |m, s| {
            m.max(((t - s.centre).norm_squared() - s.radius_squared).abs())
        });
        FkmSolution {
            pose,
            iterations: 0,
            residual,
        }
    };
    let tol = config.branch_tolerance;
    // The generated sign test accepts without the IKM; the IKM decides everything else.
    let joints_in_range = joints_in_range::<Rb, T, N, R>(q);
    let check = |x: &SVector<T, N>| {
        let margins = closure.margins_hold(&translation(x)) == Some(true);
        if margins && joints_in_range && check_pose_ranges::<Rb, T, N, R>(x, 0).is_ok() {
            Ok(())
        } else {
            check_assembly_mode::<Rb, T, N, R>(p, x, q, 0, tol)
        }
    };
    Some(match check(&near) {
        Ok(()) => Ok(solution(near)),
        Err(refusal) => check(&far).map(|()| solution(far)).map_err(|_| refusal),
    })
}

/// The first three coordinates of `x` (the translation of a model with spheres, N = 3).
fn translation<T: RealField + Copy, const N: usize>(x: &SVector<T, N>) -> SVector<T, 3> {
    SVector::<T, 3>::from_fn(|k, _| x.get(k).copied().unwrap_or_else(T::zero))
}

/// Whether every joint of `q` lies within its declared range (`JOINT_LIMITS`).
fn joints_in_range<Rb, T, const N: usize, const R: usize>(q: &SVector<T, N>) -> bool
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    Rb::JOINT_LIMITS.iter().zip(q.iter()).all(|(limit, v)| {
        let v = linalg::to_f64(*v);
        limit.is_none_or(|(lo, hi)| v >= lo && v <= hi)
    })
}

/// The closed form's working-mode test at a pose `x` where the loops close with `q`: the
/// generated margins (the sign of each chain's `df_i/dq_i` that its fixed root has) and the
/// joint ranges, `None` when the model has no such test (no spheres, or a root chosen at run
/// time); `Some(true)` exactly when the IKM gives back `q` at `x`.
pub fn working_mode_test<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    x: &SVector<T, N>,
    q: &SVector<T, N>,
) -> Option<bool>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    let margins = Rb::fkm_spheres(p, q)?.margins_hold(&translation(x))?;
    Some(margins && joints_in_range::<Rb, T, N, R>(q))
}
