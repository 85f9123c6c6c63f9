//! [`fkm`](crate::fkm::fkm) by the closed form, where the model has one: both roots of the
//! sphere intersection ([`crate::spheres`]), then the one that is a pose of the model.

use nalgebra::{RealField, SVector};

use crate::error::{Error, Result};
use crate::fkm::{FkmConfig, FkmSolution, check_assembly_mode};
use crate::linalg;
use crate::robot::ParallelRobot;
use crate::spheres::intersect;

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
    let Some(spheres) = Rb::fkm_spheres(p, q) else {
        return Ok(None);
    };
    let roots = intersect(&spheres)?;
    // fkm_spheres is only generated for N = 3; the copy below is total anyway.
    Ok(Some(roots.map(|r| {
        SVector::<T, N>::from_fn(|k, _| r.get(k).copied().unwrap_or_else(T::zero))
    })))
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
    let roots = match fkm_roots::<Rb, T, N, R>(p, q) {
        Ok(Some(roots)) => roots,
        Ok(None) => return None,
        Err(e) => return Some(Err(e)),
    };
    let [near, far] = if (roots[0] - start).amax() <= (roots[1] - start).amax() {
        roots
    } else {
        [roots[1], roots[0]]
    };
    let solution = |pose: SVector<T, N>| FkmSolution {
        pose,
        iterations: 0,
        residual: Rb::constraints(p, &pose, q).amax(),
    };
    let tol = config.branch_tolerance;
    Some(
        match check_assembly_mode::<Rb, T, N, R>(p, &near, q, 0, tol) {
            Ok(()) => Ok(solution(near)),
            Err(refusal) => check_assembly_mode::<Rb, T, N, R>(p, &far, q, 0, tol)
                .map(|()| solution(far))
                .map_err(|_| refusal),
        },
    )
}
