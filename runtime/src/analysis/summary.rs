//! Volumes and the distribution of each figure over a map's regular poses.

use super::figures::PoseClass;
use super::map::WorkspaceMap;

/// Order statistics of one figure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Distribution {
    /// Poses with the figure defined.
    pub count: usize,
    /// Smallest value.
    pub min: f64,
    /// 5th percentile.
    pub p5: f64,
    /// Median.
    pub median: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest value.
    pub max: f64,
}

impl Distribution {
    /// Of the finite `values` (`None` when there are none). Percentiles by nearest rank.
    pub fn of(mut values: Vec<f64>) -> Option<Self> {
        values.retain(|v| v.is_finite());
        values.sort_by(f64::total_cmp);
        let n = values.len();
        let at = |p: f64| -> f64 {
            let k = ((p * n as f64).ceil() as usize).clamp(1, n.max(1)) - 1;
            values.get(k).copied().unwrap_or(f64::NAN)
        };
        (n > 0).then(|| Self {
            count: n,
            min: at(0.0),
            p5: at(0.05),
            median: at(0.5),
            p95: at(0.95),
            max: values.last().copied().unwrap_or(f64::NAN),
        })
    }
}

/// A map's volumes (SI over the swept coordinates) and distributions.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Poses sampled.
    pub samples: usize,
    /// The volume of one cell.
    pub cell_volume: f64,
    /// The swept region's volume.
    pub region_volume: f64,
    /// Reachable (every joint in range), singular or not.
    pub reachable_volume: f64,
    /// Reachable and regular.
    pub regular_volume: f64,
    /// Near a parallel singularity.
    pub near_parallel_volume: f64,
    /// Near a serial singularity.
    pub near_serial_volume: f64,
    /// Unreachable poses per chain (index 0 is chain 1).
    pub unreachable_by_chain: Vec<usize>,
    /// Joints out of range per joint.
    pub out_of_range_by_joint: Vec<usize>,
    /// Degenerate poses.
    pub degenerate: usize,
    /// Over the regular poses, in order: parallel conditioning, serial conditioning,
    /// dexterity, smallest and largest velocity amplification, position worst, position rms,
    /// rotation worst, rotation rms, the same four with the sensors. `None` where undefined.
    pub distributions: Vec<(&'static str, Option<Distribution>)>,
}

/// The figure names of [`Summary::distributions`].
pub const FIGURES: [&str; 13] = [
    "parallel_conditioning",
    "serial_conditioning",
    "dexterity",
    "velocity_amplification_min",
    "velocity_amplification_max",
    "position_error_worst",
    "position_error_rms",
    "rotation_error_worst",
    "rotation_error_rms",
    "position_error_worst_with_sensors",
    "position_error_rms_with_sensors",
    "rotation_error_worst_with_sensors",
    "rotation_error_rms_with_sensors",
];

impl Summary {
    /// Of `map`.
    pub fn of(map: &WorkspaceMap) -> Self {
        let n = map.robot.n();
        let cell = map.sweep.cell_volume();
        let count = |f: &dyn Fn(PoseClass) -> bool| map.poses.iter().filter(|p| f(p.class)).count();
        let mut unreachable = vec![0; n];
        let mut out_of_range = vec![0; n];
        for p in &map.poses {
            match p.class {
                PoseClass::Unreachable(c) => {
                    if let Some(slot) = c.checked_sub(1).and_then(|k| unreachable.get_mut(k)) {
                        *slot += 1;
                    }
                }
                PoseClass::JointOutOfRange(j) => {
                    if let Some(slot) = j.checked_sub(1).and_then(|k| out_of_range.get_mut(k)) {
                        *slot += 1;
                    }
                }
                _ => {}
            }
        }
        let regular: Vec<_> = map.poses.iter().filter(|p| p.class.is_regular()).collect();
        let column = |f: &dyn Fn(&super::figures::PoseFigures) -> Option<f64>| {
            Distribution::of(regular.iter().filter_map(|p| f(p)).collect())
        };
        let figure = |k: usize, p: &super::figures::PoseFigures| -> Option<f64> {
            let acc = |a: Option<super::figures::Accuracy>, m: usize| {
                a.map(|a| {
                    [
                        a.position_worst,
                        a.position_rms,
                        a.rotation_worst,
                        a.rotation_rms,
                    ][m]
                })
            };
            match k {
                0 => Some(p.parallel_conditioning),
                1 => Some(p.serial_conditioning),
                2 => Some(p.dexterity),
                3 => Some(p.velocity_amplification.0),
                4 => Some(p.velocity_amplification.1),
                5..=8 => acc(p.accuracy, k - 5),
                _ => acc(p.accuracy_with_sensors, k - 9),
            }
        };
        let distributions = FIGURES
            .iter()
            .enumerate()
            .map(|(k, name)| (*name, column(&|p| figure(k, p))))
            .collect();
        let samples = map.poses.len();
        Self {
            samples,
            cell_volume: cell,
            region_volume: cell * samples as f64,
            reachable_volume: cell * count(&|c| c.is_reachable()) as f64,
            regular_volume: cell * count(&|c| c.is_regular()) as f64,
            near_parallel_volume: cell * count(&|c| c == PoseClass::NearParallelSingularity) as f64,
            near_serial_volume: cell * count(&|c| c == PoseClass::NearSerialSingularity) as f64,
            unreachable_by_chain: unreachable,
            out_of_range_by_joint: out_of_range,
            degenerate: count(&|c| c == PoseClass::Degenerate),
            distributions,
        }
    }
}
