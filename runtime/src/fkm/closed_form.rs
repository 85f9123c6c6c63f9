//! [`fkm`](crate::fkm::fkm) and [`fkm_measured`] by the closed form, where the model has one:
//! the roots of the sphere intersection ([`crate::spheres`]), then the one that is a pose of
//! the model.

use nalgebra::{RealField, SVector};

use crate::error::{Error, Result};
use crate::fkm::{
    FkmConfig, FkmSolution, check_assembly_mode, check_inputs, check_pose_ranges, snap_to_ranges,
};
use crate::linalg;
use crate::robot::ParallelRobot;
use crate::spheres::{ClosureSpheres, intersect_triple};

/// Both roots of the closed-form FKM of `Rb` at `q` (see [`intersect`](crate::spheres::intersect)), `None` when the model
/// has no closed form from the joints alone ([`ParallelRobot::fkm_spheres`] with no measured
/// coordinate), each as a pose vector; neither is checked against the declared ranges or the
/// IKM's working mode.
///
/// # Errors
/// [`Error::NonFinite`] `{ what: "joints" }` for non-finite `q`, else those of [`intersect`](crate::spheres::intersect).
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
    if !Rb::FKM_MEASURED.is_empty() {
        return Ok(None);
    }
    let (Some(free), Some(closure)) = (
        Rb::FKM_SPHERE_COORDINATES,
        Rb::fkm_spheres(p, &SVector::zeros(), q),
    ) else {
        return Ok(None);
    };
    let x0 = SVector::<T, N>::zeros();
    let (foot, tn) = intersect_triple(&closure.spheres)?;
    let (r0, r1) = (foot - tn, foot + tn);
    Ok(Some([
        with_translation(&x0, free, &r0),
        with_translation(&x0, free, &r1),
    ]))
}

/// `x` with its coordinates `free` set to `t`.
fn with_translation<T: RealField + Copy, const N: usize>(
    x: &SVector<T, N>,
    free: [usize; 3],
    t: &SVector<T, 3>,
) -> SVector<T, N> {
    let mut out = *x;
    for (k, v) in free.iter().zip(t.iter()) {
        if let Some(slot) = out.get_mut(*k) {
            *slot = *v;
        }
    }
    out
}

/// The coordinates `free` of `x`.
fn translation<T: RealField + Copy, const N: usize>(
    x: &SVector<T, N>,
    free: [usize; 3],
) -> SVector<T, 3> {
    SVector::<T, 3>::from_fn(|k, _| x.get(free[k]).copied().unwrap_or_else(T::zero))
}

/// The root of the spheres of `closure` that is a pose of the model (every pose variable
/// within its declared range and the IKM's working mode), the one nearer `start` when both
/// are; the pose's other coordinates those of `x0`. The residual is `|f|_inf` over every chain.
fn solve<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    q: &SVector<T, N>,
    (x0, free, closure): (&SVector<T, N>, [usize; 3], &ClosureSpheres<T, N>),
    start: &SVector<T, N>,
    config: &FkmConfig<T>,
) -> Result<FkmSolution<T, N>>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    let (foot, tn) = intersect_triple(&closure.spheres)?;
    // |start - foot -+ tn|^2 differ by -+ 4 tn . (start - foot): the sign picks the nearer.
    let toward = tn.dot(&(translation(start, free) - foot)) > T::zero();
    let (near, far) = if toward {
        (foot + tn, foot - tn)
    } else {
        (foot - tn, foot + tn)
    };
    let joints_in_range = joints_in_range::<Rb, T, N, R>(q);
    // The generated sign test accepts without the IKM.
    let fast = |x: &SVector<T, N>| {
        closure.margins_hold(&translation(x, free)) == Some(true)
            && joints_in_range
            && check_pose_ranges::<Rb, T, N, R>(x, 0).is_ok()
    };
    let near = with_translation(x0, free, &near);
    let pose = if fast(&near) {
        Ok(near)
    } else {
        choose_slowly::<Rb, T, N, R>(
            p,
            q,
            [near, with_translation(x0, free, &far)],
            &fast,
            config,
        )
    }?;
    // |f(x, q)|_inf from the spheres: f_i = |x - c_i|^2 - rho_i^2 is the closure itself.
    let t = translation(&pose, free);
    let residual = closure.spheres.iter().fold(T::zero(), |m, s| {
        m.max(((t - s.centre).norm_squared() - s.radius_squared).abs())
    });
    Ok(FkmSolution {
        pose,
        iterations: 0,
        residual,
    })
}

/// The roots `[near, far]` where the near one failed the fast test: each put on the declared
/// bounds it misses by a rounding error, then the fast test or the IKM, near first; the
/// near one's refusal when neither is a pose of the model.
#[cold]
#[inline(never)]
fn choose_slowly<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    q: &SVector<T, N>,
    roots: [SVector<T, N>; 2],
    fast: &dyn Fn(&SVector<T, N>) -> bool,
    config: &FkmConfig<T>,
) -> Result<SVector<T, N>>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    let check = |root: &SVector<T, N>| {
        let x = snap_to_ranges::<Rb, T, N, R>(*root, config.step_tolerance);
        if fast(&x) {
            Ok(x)
        } else {
            check_assembly_mode::<Rb, T, N, R>(p, &x, q, 0, config.branch_tolerance).map(|()| x)
        }
    };
    let [near, far] = roots;
    check(&near).or_else(|refusal| check(&far).map_err(|_| refusal))
}

/// [`crate::fkm::fkm`] by the closed form from the joints alone; `None` without one.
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
    if !Rb::FKM_MEASURED.is_empty() {
        return None;
    }
    let free = Rb::FKM_SPHERE_COORDINATES?;
    let x0 = SVector::<T, N>::zeros();
    let closure = Rb::fkm_spheres(p, &x0, q)?;
    Some(solve::<Rb, T, N, R>(
        p,
        q,
        (&x0, free, &closure),
        start,
        config,
    ))
}

/// Forward kinematics with the pose coordinates the redundant sensors measure exactly
/// (`measures theta;`: the H4's gripper encoder), where the model has that closed form
/// ([`ParallelRobot::FKM_MEASURED`]): those coordinates from the readings
/// (`reading / ratio`), the other three from the intersection of three of the closures'
/// spheres (the best-conditioned three; the others' mismatch is in `residual`, `|f|_inf` over
/// every chain), the root chosen as [`crate::fkm::fkm`] chooses it. Without that closed form,
/// [`crate::fkm::fkm`] on the joints alone.
///
/// # Errors
/// [`Error::NonFinite`] `{ what: "readings" }` for non-finite readings, else those of
/// [`crate::fkm::fkm`].
pub fn fkm_measured<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    q: &SVector<T, N>,
    readings: &SVector<T, R>,
    start: &SVector<T, N>,
    config: &FkmConfig<T>,
) -> Result<FkmSolution<T, N>>
where
    Rb: ParallelRobot<T, N, R>,
    T: RealField + Copy,
{
    let (Some(free), false) = (Rb::FKM_SPHERE_COORDINATES, Rb::FKM_MEASURED.is_empty()) else {
        return crate::fkm::fkm::<Rb, T, N, R>(p, q, start, config);
    };
    check_inputs(q, start)?;
    if !linalg::all_finite(readings) {
        return Err(Error::NonFinite { what: "readings" });
    }
    let mut x0 = *start;
    for &(k, s) in Rb::FKM_MEASURED {
        let ratio: T = nalgebra::convert(Rb::SENSORS.get(s).map_or(1.0, |info| info.ratio));
        if let (Some(slot), Some(r)) = (x0.get_mut(k), readings.get(s)) {
            *slot = *r / ratio;
        }
    }
    let Some(closure) = Rb::fkm_spheres(p, &x0, q) else {
        return crate::fkm::fkm::<Rb, T, N, R>(p, q, start, config);
    };
    solve::<Rb, T, N, R>(p, q, (&x0, free, &closure), start, config)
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
    let free = Rb::FKM_SPHERE_COORDINATES?;
    let margins = Rb::fkm_spheres(p, x, q)?.margins_hold(&translation(x, free))?;
    Some(margins && joints_in_range::<Rb, T, N, R>(q))
}
