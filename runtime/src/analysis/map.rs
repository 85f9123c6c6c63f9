//! The sampled map: every pose of a [`Sweep`] classified and measured, in parallel, with the
//! same numbers for any thread count (each pose is computed alone; results keep the sweep's
//! order).

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::figures::{FigureConfig, FigureWork, PoseFigures, figures};
use super::model::{MapModel, MapRobot, PoseJacobians, Refusal};
use super::sweep::Sweep;

/// Poses per parallel task (and between two progress reports).
const CHUNK: usize = 4096;

/// A sampled map.
#[derive(Clone, Debug, PartialEq)]
pub struct WorkspaceMap {
    /// The robot.
    pub robot: MapRobot,
    /// The poses.
    pub sweep: Sweep,
    /// The settings.
    pub config: FigureConfig,
    /// The figures of each pose, in the sweep's order.
    pub poses: Vec<PoseFigures>,
}

/// The figures at pose `x`: the IKM and Jacobians of `model` (into `jacobians`), the joint
/// ranges, then [`figures`] (with `work`'s buffers).
pub fn pose_figures(
    model: &dyn MapModel,
    robot: &MapRobot,
    x: &[f64],
    config: &FigureConfig,
    jacobians: &mut PoseJacobians,
    work: &mut FigureWork,
) -> PoseFigures {
    if let Err(r) = model.linearise_at(x, jacobians) {
        return PoseFigures::from_refusal(r);
    }
    configuration_figures(robot, jacobians, config, work)
}

/// The figures of a configuration whose Jacobians are `jacobians` (the joint ranges checked).
pub fn configuration_figures(
    robot: &MapRobot,
    jacobians: &PoseJacobians,
    config: &FigureConfig,
    work: &mut FigureWork,
) -> PoseFigures {
    for (j, (q, limit)) in jacobians.q.iter().zip(&robot.joint_limits).enumerate() {
        if let Some((lo, hi)) = limit
            && !(lo <= q && q <= hi)
        {
            return PoseFigures::from_refusal(Refusal::JointOutOfRange {
                joint: j + 1,
                value: *q,
            });
        }
    }
    figures(robot, jacobians, config, work)
}

/// Samples `sweep` on `model`, on rayon's current pool; `progress(done)` after each chunk.
pub fn sample_map(
    model: &dyn MapModel,
    sweep: &Sweep,
    config: &FigureConfig,
    progress: &(dyn Fn(usize) + Sync),
) -> WorkspaceMap {
    let robot = model.robot();
    let total = sweep.len().unwrap_or(0);
    let (n, r) = (robot.n(), robot.sensors.len());
    let done = AtomicUsize::new(0);
    let chunks: Vec<Vec<PoseFigures>> = (0..total.div_ceil(CHUNK))
        .into_par_iter()
        .map_init(
            || {
                (
                    PoseJacobians::zeros(n, r),
                    FigureWork::default(),
                    vec![0.0; n],
                )
            },
            |(jacobians, work, x), c| {
                let range = c * CHUNK..((c + 1) * CHUNK).min(total);
                let out: Vec<PoseFigures> = range
                    .map(|i| {
                        sweep.pose(i, x);
                        pose_figures(model, &robot, x, config, jacobians, work)
                    })
                    .collect();
                progress(done.fetch_add(out.len(), Ordering::Relaxed) + out.len());
                out
            },
        )
        .collect();
    WorkspaceMap {
        robot: robot.clone(),
        sweep: sweep.clone(),
        config: *config,
        poses: chunks.into_iter().flatten().collect(),
    }
}
