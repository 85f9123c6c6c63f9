//! Poses in the workspace of any compiled robot, for the experiments on it: the middle of its
//! reach ([`home`]) and a grid around that.

use nalgebra::SVector;
use pkm::ParallelRobot;

/// A reachable, non-singular pose in the middle of the robot's reach along its vertical pose
/// variable (the one named `z`, else the third, else the first) within its declared range:
/// all other variables 0.
pub fn home<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    p: &Rb::Params,
) -> Option<SVector<f64, N>> {
    let axis = Rb::POSE_NAMES
        .iter()
        .position(|n| *n == "z")
        .unwrap_or(if N > 2 { 2 } else { 0 });
    let ok = |z: f64| {
        let mut x = SVector::<f64, N>::zeros();
        x[axis] = z;
        Rb::ikm(p, &x)
            .and_then(|q| Rb::jacobians(p, &x, &q))
            .is_ok()
    };
    // The longest reachable interval of a scan in 1 mm steps over the axis's declared range
    // (else from -3 m to 3 m), then its middle.
    let (lo, hi) = Rb::POSE_RANGES[axis].unwrap_or((-3.0, 3.0));
    let (first, last) = ((lo * 1e3).ceil() as i64, (hi * 1e3).floor() as i64);
    let (mut best, mut run_start) = (None::<(f64, f64)>, None::<f64>);
    for k in first..=last {
        let z = k as f64 * 1e-3;
        match (ok(z), run_start) {
            (true, None) => run_start = Some(z),
            (false, Some(s)) => {
                if best.is_none_or(|(a, b)| z - s > b - a) {
                    best = Some((s, z));
                }
                run_start = None;
            }
            _ => {}
        }
    }
    let end = last as f64 * 1e-3;
    if let Some(s) = run_start
        && best.is_none_or(|(a, b)| end - s > b - a)
    {
        best = Some((s, end));
    }
    let (a, b) = best?;
    let mut x = SVector::<f64, N>::zeros();
    x[axis] = 0.5 * (a + b);
    Some(x)
}

/// `per_axis` values per pose variable in [-span, span] around `home` (span: 50 mm for
/// translations, 10 deg for rotations), keeping the reachable, non-singular poses, at most
/// `max` of them (evenly subsampled).
pub fn grid<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    p: &Rb::Params,
    home: &SVector<f64, N>,
    per_axis: usize,
    max: usize,
) -> Vec<SVector<f64, N>> {
    let per_axis = per_axis.max(2);
    let total = per_axis.checked_pow(N as u32).unwrap_or(usize::MAX);
    let step = (total / max.max(1)).max(1);
    let mut out = Vec::new();
    let mut k = 0;
    while k < total && out.len() < max {
        let mut idx = k;
        let x = SVector::<f64, N>::from_fn(|i, _| {
            let j = idx % per_axis;
            idx /= per_axis;
            let span = if Rb::POSE_IS_ANGLE[i] {
                10f64.to_radians()
            } else {
                0.05
            };
            home[i] + span * (2.0 * j as f64 / (per_axis - 1) as f64 - 1.0)
        });
        if Rb::ikm(p, &x)
            .and_then(|q| Rb::jacobians(p, &x, &q))
            .is_ok()
        {
            out.push(x);
        }
        k += step;
    }
    out
}
