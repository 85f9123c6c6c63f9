//! Residual summaries: the rms of each kind of measurement before and after an identification.

use core::fmt;

/// The rms residual of one kind of measurement.
#[derive(Clone, Debug, PartialEq)]
pub struct ResidualKind {
    /// `"pose translation"`, `"pose rotation"` or `"sensor NAME"`.
    pub name: String,
    /// Unit of `rms` (`"m"`, `"rad"`, or the sensor's measured unit: readings are divided by
    /// their ratio).
    pub unit: String,
    /// Root mean square of the residuals (measured minus predicted).
    pub rms: f64,
    /// How many residuals.
    pub count: usize,
}

/// Residuals of one parameter set over all observations, by kind.
#[derive(Clone, Debug, PartialEq)]
pub struct ResidualSummary {
    /// One entry per kind present in the data (translation, rotation, each sensor).
    pub kinds: Vec<ResidualKind>,
    /// Root mean square of the whitened residuals (1 when the residuals match their sigmas).
    pub weighted_rms: f64,
    /// Number of residuals.
    pub count: usize,
}

impl ResidualSummary {
    /// The rms of kind `name` (see [`ResidualKind::name`]), if present.
    pub fn rms(&self, name: &str) -> Option<f64> {
        self.kinds.iter().find(|k| k.name == name).map(|k| k.rms)
    }
}

impl fmt::Display for ResidualSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for k in &self.kinds {
            let unit = if k.unit.is_empty() { "-" } else { &k.unit };
            writeln!(
                f,
                "  {:<24} rms {:.4e} {unit} over {} values",
                k.name, k.rms, k.count
            )?;
        }
        write!(
            f,
            "  {:<24} rms {:.4} over {} values",
            "weighted (1 = noise)", self.weighted_rms, self.count
        )
    }
}
