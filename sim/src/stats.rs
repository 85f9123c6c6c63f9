//! The statistics of the paper's Table 3, over a set of pose errors (x, y, z in mm, theta in
//! degrees): average, peak to peak, sum of squares and average of absolute values per axis, and
//! average, peak to peak and sum of squares of the x-y-z norm.

/// Statistics of one axis (or of the norm).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AxisStats {
    /// Average error.
    pub mean: f64,
    /// max - min.
    pub peak_to_peak: f64,
    /// Sum of squared errors.
    pub sum_sq: f64,
    /// Average of absolute errors.
    pub mean_abs: f64,
}

impl AxisStats {
    /// Statistics of `values`.
    pub fn of(values: &[f64]) -> Self {
        if values.is_empty() {
            return Self::default();
        }
        let n = values.len() as f64;
        let (lo, hi) = values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                (l.min(v), h.max(v))
            });
        AxisStats {
            mean: values.iter().sum::<f64>() / n,
            peak_to_peak: hi - lo,
            sum_sq: values.iter().map(|v| v * v).sum(),
            mean_abs: values.iter().map(|v| v.abs()).sum::<f64>() / n,
        }
    }

    /// The statistic by index: 0 mean, 1 peak to peak, 2 sum of squares, 3 mean of |.|.
    pub fn get(&self, k: usize) -> f64 {
        [self.mean, self.peak_to_peak, self.sum_sq, self.mean_abs]
            .get(k)
            .copied()
            .unwrap_or(f64::NAN)
    }
}

/// Table 3 for one controller: rows x, y, z (mm), theta (deg), norm(x, y, z) (mm).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Table3 {
    /// x, y, z, theta, norm.
    pub rows: [AxisStats; 5],
}

/// Row names of [`Table3`], with units.
pub const ROWS: [&str; 5] = [
    "Err. x (mm)",
    "Err. y (mm)",
    "Err. z (mm)",
    "Err. theta (deg)",
    "Norm(x,y,z) (mm)",
];
/// Column names of [`Table3`].
pub const COLUMNS: [&str; 4] = [
    "average",
    "peak to peak",
    "sum of squares",
    "average of |.|",
];

impl Table3 {
    /// From pose errors (m, m, m, rad) measured at each location.
    pub fn from_errors(errors: &[[f64; 4]]) -> Self {
        let axis =
            |k: usize, scale: f64| -> Vec<f64> { errors.iter().map(|e| e[k] * scale).collect() };
        let norm: Vec<f64> = errors
            .iter()
            .map(|e| 1e3 * (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt())
            .collect();
        Table3 {
            rows: [
                AxisStats::of(&axis(0, 1e3)),
                AxisStats::of(&axis(1, 1e3)),
                AxisStats::of(&axis(2, 1e3)),
                AxisStats::of(&axis(3, 180.0 / std::f64::consts::PI)),
                AxisStats::of(&norm),
            ],
        }
    }
}

/// The paper's Table 3 (experimental, 625 locations): (usual, redundant) per row and column;
/// `None` where the paper gives no value (the norm's average of absolute values).
pub const PAPER_TABLE3: [[Option<(f64, f64)>; 4]; 5] = [
    [
        Some((2.4, 2.6)),
        Some((14.1, 15.3)),
        Some((10300.0, 11700.0)),
        Some((3.3, 3.6)),
    ],
    [
        Some((-6.4, -5.7)),
        Some((12.2, 13.0)),
        Some((29000.0, 23100.0)),
        Some((6.4, 5.7)),
    ],
    [
        Some((-0.9, -1.1)),
        Some((18.2, 16.3)),
        Some((13100.0, 10900.0)),
        Some((3.9, 3.5)),
    ],
    [
        Some((-0.32, 0.02)),
        Some((3.31, 2.73)),
        Some((231.0, 128.0)),
        Some((0.5, 0.3)),
    ],
    [
        Some((8.8, 8.2)),
        Some((11.7, 11.4)),
        Some((52400.0, 45700.0)),
        None,
    ],
];

/// Mean and standard deviation of samples.
pub fn mean_std(values: &[f64]) -> (f64, f64) {
    if values.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = values.len() as f64;
    let m = values.iter().sum::<f64>() / n;
    let var = if values.len() > 1 {
        values.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, var.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_statistics() {
        let s = AxisStats::of(&[1.0, -3.0, 2.0]);
        assert_eq!(s.mean, 0.0);
        assert_eq!(s.peak_to_peak, 5.0);
        assert_eq!(s.sum_sq, 14.0);
        assert_eq!(s.mean_abs, 2.0);
    }

    #[test]
    fn table_units() {
        let t = Table3::from_errors(&[[0.003, 0.004, 0.0, 0.01]]);
        assert!((t.rows[4].mean - 5.0).abs() < 1e-12);
        assert!((t.rows[3].mean - 0.5729577951308232).abs() < 1e-12);
    }
}
