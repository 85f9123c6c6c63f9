//! Identifiability of the parameters from one data set, before solving: the SVD of the
//! column-scaled identification Jacobian (rank, condition number, observability index), the
//! identified set by QR with column pivoting, and the parameter combinations the data cannot
//! see, named from the null-space vectors.

use core::fmt;
use core::fmt::Write as _;

use nalgebra::DMatrix;

pub use super::terms::COEFFICIENT_CUTOFF;
use super::terms::linear_combination;

/// One direction in parameter space that the data cannot see: moving the parameters along it
/// leaves every residual unchanged (to first order).
#[derive(Clone, Debug, PartialEq)]
pub struct NullDirection {
    /// `(slot name, coefficient)` in parameter units, the largest coefficient `1`, the small
    /// ones dropped (see [`COEFFICIENT_CUTOFF`]).
    pub terms: Vec<(String, f64)>,
    /// For a two-parameter direction `a dp_i + b dp_j`, the only combination the data sees,
    /// `b p_i - a p_j` scaled so its first coefficient is 1 (e.g. `"R[1] - d[1]"` for the
    /// direction `dR[1] = dd[1]`); `None` for directions with more terms.
    pub seen: Option<String>,
    /// The whole-frame motion it is, if it is one (a gauge freedom: e.g. `"a rotation of the
    /// whole frame about z"`).
    pub gauge: Option<String>,
}

impl NullDirection {
    /// The direction as text, e.g. `"dR[1] + dd[1]"`.
    pub fn direction(&self) -> String {
        linear_combination(self.terms.iter().map(|(n, c)| (format!("d{n}"), *c)))
    }
}

impl fmt::Display for NullDirection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<&str> = self.terms.iter().map(|(n, _)| n.as_str()).collect();
        match &self.seen {
            Some(seen) => write!(
                f,
                "{} enter only through {seen}: changing them together along {} is invisible",
                names.join(" and "),
                self.direction()
            ),
            None => write!(
                f,
                "{} move together invisibly along {}",
                names.join(", "),
                self.direction()
            ),
        }
    }
}

/// One parameter combination the data determine no better than the prior.
#[derive(Clone, Debug, PartialEq)]
pub struct WeakDirection {
    /// `(slot name, coefficient)` in parameter units, relative to [`slot`](Self::slot)'s (the
    /// slot moving most in prior units); terms moving less than
    /// [`TERM_CUTOFF`](super::weak::TERM_CUTOFF) of it are left out.
    pub terms: Vec<(String, f64)>,
    /// The slot of the largest coefficient, in whose units the spreads are given.
    pub slot: String,
    /// Standard deviation of that slot's move along the direction under the prior alone (SI).
    pub prior_spread: f64,
    /// The same after the data (SI): `prior_spread / sqrt(1 + information)`.
    pub posterior_spread: f64,
    /// The data's information along the direction relative to the prior's (`lambda`).
    pub information: f64,
    /// The extra measurement that would see it best, if one would take at least a tenth off
    /// its spread.
    pub recommendation: Option<Recommendation>,
}

impl WeakDirection {
    /// The direction as text, e.g. `"darm[1] + darm[2] - 0.93 dradius"`.
    pub fn direction(&self) -> String {
        linear_combination(self.terms.iter().map(|(n, c)| (format!("d{n}"), *c)))
    }
}

/// A measurement that would resolve a weak direction.
#[derive(Clone, Debug, PartialEq)]
pub struct Recommendation {
    /// What to measure, e.g. `"a distance between observations 2 and 5 (140.0 mm apart)"`.
    pub measurement: String,
    /// The posterior spread of the direction's slot with it added (SI).
    pub posterior_spread: f64,
}

/// A whole-frame motion that the parameters can make and no measurement sees.
#[derive(Clone, Debug, PartialEq)]
pub struct Gauge {
    /// The motion, e.g. `"a rotation of the whole frame about z"`.
    pub motion: String,
    /// The parameter move that makes it, `(slot name, coefficient)` in parameter units, the
    /// largest (in prior units) 1.
    pub terms: Vec<(String, f64)>,
}

impl Gauge {
    /// The parameter move as text, e.g. `"dangle[1] + dangle[2] + dangle[3]"`.
    pub fn direction(&self) -> String {
        linear_combination(self.terms.iter().map(|(n, c)| (format!("d{n}"), *c)))
    }
}

/// A spread with four significant digits: fixed-point from 0.001, else scientific.
fn readable(v: f64) -> String {
    if v.abs() >= 1e-3 && v.abs() < 1e4 {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

/// What one data set can identify (computed before solving, at the starting parameters).
#[derive(Clone, Debug, PartialEq)]
pub struct IdentifiabilityReport {
    /// Parameter slots considered (all slots minus the ones fixed by the configuration).
    pub parameters: usize,
    /// Weighted residuals of the measurements (the priors add one row per slot with one).
    pub residuals: usize,
    /// Singular values of the column-scaled, weighted Jacobian of the considered slots,
    /// largest first.
    pub singular_values: Vec<f64>,
    /// Relative tolerance: a singular value counts when `> rank_tolerance * largest`.
    pub rank_tolerance: f64,
    /// Numerical rank (= the number of identified slots).
    pub rank: usize,
    /// Condition number (largest / smallest singular value) of the column-scaled Jacobian of
    /// the identified slots.
    pub condition: f64,
    /// Observability index O1 (Borm and Menq, 1991) of the identified slots:
    /// `(s_1 s_2 ... s_k)^(1/k) / sqrt(m)` of the column-scaled weighted Jacobian
    /// (`k` slots, `m` residuals); larger is better.
    pub observability: f64,
    /// Slots identified from the data, in slot order.
    pub identified: Vec<String>,
    /// Slots the data cannot separate, held at their starting values (chosen by the QR with
    /// column pivoting), in slot order.
    pub held: Vec<String>,
    /// Slots held by the configuration, in slot order.
    pub fixed: Vec<String>,
    /// The invisible directions (one per held slot), sparse after row reduction.
    pub null_directions: Vec<NullDirection>,
    /// Slots with a prior (a declared tolerance, see
    /// [`CalibrationConfig::priors`](super::CalibrationConfig::priors)): the rank, condition
    /// and held set above are those of the data and the priors together.
    pub priors: Vec<String>,
    /// Directions among the slots with a prior that the data determine no better than the
    /// prior (they stay near the tolerance centres), weakest first.
    pub weak_directions: Vec<WeakDirection>,
    /// Whole-frame motions the slots with a prior can make and no measurement sees (gauge
    /// freedoms); the priors fix each at their centre.
    pub gauges: Vec<Gauge>,
}

impl IdentifiabilityReport {
    /// The report as text, each spread in the display unit of its slot: `unit(slot)` gives
    /// the unit's name and the factor from SI (the [`Display`](fmt::Display) form is SI).
    pub fn render(&self, unit: &dyn Fn(&str) -> (String, f64)) -> String {
        let mut out = String::new();
        let _ = self.write_core(&mut out);
        let _ = self.write_weak(&mut out, unit);
        let _ = write!(out, "  identified: {}", self.identified.join(", "));
        out
    }

    fn write_weak(&self, f: &mut String, unit: &dyn Fn(&str) -> (String, f64)) -> fmt::Result {
        if self.priors.is_empty() {
            return Ok(());
        }
        writeln!(
            f,
            "  priors (declared tolerances) on {} slots: {}",
            self.priors.len(),
            self.priors.join(", ")
        )?;
        // Coefficients in display units: d(slot) per d(reference slot).
        let shown = |terms: &[(String, f64)]| {
            let k_ref = terms
                .iter()
                .find(|(_, c)| (*c - 1.0).abs() < 1e-12)
                .map_or(1.0, |(n, _)| unit(n).1);
            linear_combination(
                terms
                    .iter()
                    .map(|(n, c)| (format!("d{n}"), c * unit(n).1 / k_ref)),
            )
        };
        for g in &self.gauges {
            writeln!(
                f,
                "  no measurement sees {} ({}): a gauge freedom, fixed by the convention that \
                 the estimate does not move along it from the priors' centre",
                g.motion,
                shown(&g.terms)
            )?;
        }
        if self.weak_directions.is_empty() {
            return writeln!(
                f,
                "  the data see every other direction better than the priors do"
            );
        }
        writeln!(
            f,
            "  {} direction{} the data see no better than the priors (they stay near the tolerance centres):",
            self.weak_directions.len(),
            if self.weak_directions.len() == 1 {
                ""
            } else {
                "s"
            }
        )?;
        for w in &self.weak_directions {
            let (name, k) = unit(&w.slot);
            writeln!(
                f,
                "    {}: spread of {} along it {} {name} by the prior, {} {name} with the data",
                shown(&w.terms),
                w.slot,
                readable(w.prior_spread * k),
                readable(w.posterior_spread * k)
            )?;
            match &w.recommendation {
                Some(r) => writeln!(
                    f,
                    "      to resolve it, measure {}: spread {} {name}",
                    r.measurement,
                    readable(r.posterior_spread * k)
                )?,
                None => writeln!(
                    f,
                    "      no extra pose coordinate or distance at these observations would see it much better (other poses may)"
                )?,
            }
        }
        Ok(())
    }
}

impl fmt::Display for IdentifiabilityReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render(&|_| ("(SI: m or rad)".to_owned(), 1.0)))
    }
}

impl IdentifiabilityReport {
    fn write_core(&self, f: &mut String) -> fmt::Result {
        writeln!(
            f,
            "identifiability: {} parameters, {} weighted residuals",
            self.parameters, self.residuals
        )?;
        writeln!(
            f,
            "  numerical rank {} (singular values > {:.1e} x the largest, column-scaled)",
            self.rank, self.rank_tolerance
        )?;
        writeln!(
            f,
            "  condition number {:.3e}, observability index O1 {:.3e}",
            self.condition, self.observability
        )?;
        if !self.fixed.is_empty() {
            writeln!(f, "  fixed by the configuration: {}", self.fixed.join(", "))?;
        }
        if self.held.is_empty() {
            writeln!(f, "  every parameter is identifiable from these data")?;
        } else {
            writeln!(
                f,
                "  {} combination{} cannot be identified from these data:",
                self.null_directions.len(),
                if self.null_directions.len() == 1 {
                    ""
                } else {
                    "s"
                }
            )?;
            for d in &self.null_directions {
                writeln!(f, "    {d}")?;
                if let Some(g) = &d.gauge {
                    writeln!(
                        f,
                        "      no measurement sees it: it is {g} (a gauge freedom); fixed by the convention that the held slot keeps its value"
                    )?;
                }
            }
            writeln!(
                f,
                "  held at their current values: {} (the identified values of the others absorb them)",
                self.held.join(", ")
            )?;
        }
        Ok(())
    }
}

/// The analysis of one column-scaled weighted Jacobian `a` (`m x k`, columns = the
/// considered slots named `names`, scaled to unit norm by `scales`: column `j` of the
/// unscaled Jacobian is `scales[j]` times column `j` of `a`).
///
/// Returns the report and the indices (into `names`) of the identified columns. The rank
/// counts singular values above `tolerance` times the largest; the identified columns are the
/// first `rank` pivots of a QR with column pivoting (the most independent columns first, see
/// `pivoted_columns`); the
/// null-space vectors of the SVD, mapped back to parameter units (`dp_j = v_j / scales[j]`)
/// and row-reduced so each has one held slot with coefficient 1, name the invisible
/// directions.
pub fn analyse(
    a: &DMatrix<f64>,
    scales: &[f64],
    names: &[String],
    tolerance: f64,
) -> (IdentifiabilityReport, Vec<usize>) {
    let (m, k) = a.shape();
    let svd = a.clone().svd(false, true);
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&i, &j| svd.singular_values[j].total_cmp(&svd.singular_values[i]));
    let singular: Vec<f64> = order.iter().map(|&i| svd.singular_values[i]).collect();
    let largest = singular.first().copied().unwrap_or(0.0);
    let rank = singular
        .iter()
        .filter(|&&s| largest > 0.0 && s > tolerance * largest)
        .count();
    let identified = pivoted_columns(a, rank);
    let (condition, observability) = conditioning(a, &identified);
    // Null space: the right singular vectors beyond the rank, plus, when m < k, the
    // directions the thin SVD does not return (found as the orthogonal complement).
    let mut null_rows: Vec<Vec<f64>> = Vec::new();
    if let Some(vt) = &svd.v_t {
        for &i in order.iter().skip(rank) {
            null_rows.push(vt.row(i).iter().copied().collect());
        }
    }
    complete_null_space(&mut null_rows, svd.v_t.as_ref(), k, rank);
    for row in &mut null_rows {
        for (j, v) in row.iter_mut().enumerate() {
            *v /= scales.get(j).copied().filter(|s| *s > 0.0).unwrap_or(1.0);
        }
    }
    let held: Vec<usize> = (0..k).filter(|j| !identified.contains(j)).collect();
    let directions = reduce(&mut null_rows, &held)
        .into_iter()
        .map(|row| name_direction(&row, names))
        .collect();
    let pick = |cols: &[usize]| cols.iter().filter_map(|&j| names.get(j).cloned()).collect();
    let mut identified_sorted = identified.clone();
    identified_sorted.sort_unstable();
    let report = IdentifiabilityReport {
        parameters: k,
        residuals: m,
        singular_values: singular,
        rank_tolerance: tolerance,
        rank,
        condition,
        observability,
        identified: pick(&identified_sorted),
        held: pick(&held),
        fixed: Vec::new(),
        null_directions: directions,
        priors: Vec::new(),
        weak_directions: Vec::new(),
        gauges: Vec::new(),
    };
    (report, identified_sorted)
}

/// Relative margin within which two remaining column norms count as tied in the pivoting.
const TIE: f64 = 1e-6;

/// The first `rank` pivot columns of the QR with column pivoting of `a` (Businger-Golub:
/// modified Gram-Schmidt, each step taking the column with the largest norm orthogonal to the
/// columns already taken). Ties within a relative `1e-6` go to the earlier column, so of a
/// pair the data see only together (same column up to sign after scaling, like H4's `R[i]`
/// and `d[i]`) the first in `PARAM_NAMES` order is identified and the second held, whatever
/// the rounding.
fn pivoted_columns(a: &DMatrix<f64>, rank: usize) -> Vec<usize> {
    let k = a.ncols();
    let mut remaining: Vec<nalgebra::DVector<f64>> =
        (0..k).map(|j| a.column(j).into_owned()).collect();
    let mut taken: Vec<usize> = Vec::with_capacity(rank);
    while taken.len() < rank.min(k) {
        let largest = (0..k)
            .filter(|j| !taken.contains(j))
            .map(|j| remaining[j].norm())
            .fold(0.0f64, f64::max);
        let Some(pivot) = (0..k)
            .filter(|j| !taken.contains(j))
            .find(|&j| remaining[j].norm() >= (1.0 - TIE) * largest)
        else {
            break;
        };
        if largest == 0.0 {
            break;
        }
        let q = &remaining[pivot] / remaining[pivot].norm();
        for (j, column) in remaining.iter_mut().enumerate() {
            if j != pivot && !taken.contains(&j) {
                let dot = q.dot(column);
                *column -= &q * dot;
            }
        }
        taken.push(pivot);
    }
    taken
}

/// Condition number and observability index O1 of the columns `cols` of `a`.
pub fn conditioning(a: &DMatrix<f64>, cols: &[usize]) -> (f64, f64) {
    if cols.is_empty() || a.nrows() == 0 {
        return (f64::INFINITY, 0.0);
    }
    let sub = a.select_columns(cols);
    let s = sub.singular_values();
    let (mut hi, mut lo, mut log_sum) = (0.0f64, f64::INFINITY, 0.0);
    for &v in s.iter() {
        hi = hi.max(v);
        lo = lo.min(v);
        log_sum += v.max(f64::MIN_POSITIVE).ln();
    }
    let k = cols.len().min(s.len()).max(1) as f64;
    let o1 = (log_sum / k).exp() / (a.nrows() as f64).sqrt();
    let condition = if lo > 0.0 { hi / lo } else { f64::INFINITY };
    (condition, o1)
}

/// When the SVD returned fewer than `k` right singular vectors (fewer rows than columns),
/// add an orthonormal basis of the rest of the space to `rows` (Gram-Schmidt on unit vectors
/// against the returned ones), so there are `k - rank` null vectors in all.
fn complete_null_space(rows: &mut Vec<Vec<f64>>, vt: Option<&DMatrix<f64>>, k: usize, rank: usize) {
    let mut basis: Vec<Vec<f64>> = vt
        .map(|v| {
            (0..v.nrows())
                .map(|i| v.row(i).iter().copied().collect())
                .collect()
        })
        .unwrap_or_default();
    let mut unit = 0;
    while rows.len() < k.saturating_sub(rank) && unit < k {
        let mut v = vec![0.0; k];
        v[unit] = 1.0;
        unit += 1;
        for _ in 0..2 {
            for b in &basis {
                let dot: f64 = v.iter().zip(b).map(|(x, y)| x * y).sum();
                for (x, y) in v.iter_mut().zip(b) {
                    *x -= dot * y;
                }
            }
        }
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm > 1e-6 {
            v.iter_mut().for_each(|x| *x /= norm);
            basis.push(v.clone());
            rows.push(v);
        }
    }
}

/// Row-reduce the null vectors so that row `r` has coefficient 1 on `held[r]` and 0 on the
/// other held slots (Gauss-Jordan with partial pivoting over the held columns); each row then
/// says how the identified slots must move with one held slot to stay invisible.
fn reduce(rows: &mut [Vec<f64>], held: &[usize]) -> Vec<Vec<f64>> {
    let count = rows.len().min(held.len());
    for r in 0..count {
        let col = held[r];
        let Some(pivot) =
            (r..rows.len()).max_by(|&i, &j| rows[i][col].abs().total_cmp(&rows[j][col].abs()))
        else {
            continue;
        };
        rows.swap(r, pivot);
        let p = rows[r][col];
        if p.abs() < 1e-300 {
            continue;
        }
        rows[r].iter_mut().for_each(|v| *v /= p);
        let pivot_row = rows[r].clone();
        for (i, row) in rows.iter_mut().enumerate() {
            if i != r {
                let factor = row[col];
                row.iter_mut()
                    .zip(&pivot_row)
                    .for_each(|(v, p)| *v -= factor * p);
            }
        }
    }
    rows.to_vec()
}

/// One null vector (parameter units) as named terms: normalised to largest coefficient 1,
/// small terms dropped; two-term directions also get the combination the data sees.
fn name_direction(row: &[f64], names: &[String]) -> NullDirection {
    let largest = row.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut terms: Vec<(String, f64)> = Vec::new();
    if largest > 0.0 {
        // Sign: make the first kept coefficient positive.
        let mut sign = 0.0;
        for (j, v) in row.iter().enumerate() {
            let c = v / largest;
            if c.abs() >= COEFFICIENT_CUTOFF {
                if sign == 0.0 {
                    sign = c.signum();
                }
                terms.push((names.get(j).cloned().unwrap_or_default(), sign * c));
            }
        }
    }
    let seen = match terms.as_slice() {
        [(ni, a), (nj, b)] => Some(linear_combination([
            (ni.clone(), 1.0),
            (nj.clone(), -a / b),
        ])),
        _ => None,
    };
    NullDirection {
        terms,
        seen,
        gauge: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn a_difference_is_named_and_one_of_the_pair_held() {
        // Columns: a, b, c; the residuals see a - b and c only.
        let a = DMatrix::from_row_slice(
            4,
            3,
            &[
                1.0, -1.0, 0.0, 2.0, -2.0, 1.0, 0.5, -0.5, 3.0, 1.0, -1.0, -1.0,
            ],
        );
        let (scaled, scales) = scale(&a);
        let (report, identified) = analyse(&scaled, &scales, &names(&["a", "b", "c"]), 1e-8);
        assert_eq!(report.rank, 2);
        assert_eq!(identified.len(), 2);
        assert_eq!(report.held.len(), 1);
        assert_eq!(report.null_directions.len(), 1);
        assert_eq!(report.null_directions[0].seen.as_deref(), Some("a - b"));
        assert!(report.to_string().contains("a - b"), "{report}");
    }

    #[test]
    fn a_scaled_sum_is_named_in_parameter_units() {
        // Residuals see 2 a + b: the invisible direction is da = 1, db = -2 (unscaled).
        let a = DMatrix::from_row_slice(3, 2, &[2.0, 1.0, 4.0, 2.0, -2.0, -1.0]);
        let (scaled, scales) = scale(&a);
        let (report, _) = analyse(&scaled, &scales, &names(&["a", "b"]), 1e-8);
        assert_eq!(report.rank, 1);
        let d = &report.null_directions[0];
        assert_eq!(d.seen.as_deref(), Some("a + 0.5000 b"));
        // Whatever the held slot, the direction is (1, -2) up to scale.
        let (c0, c1) = (d.terms[0].1, d.terms[1].1);
        let ratio = if d.terms[0].0 == "a" {
            c1 / c0
        } else {
            c0 / c1
        };
        assert!((ratio + 2.0).abs() < 1e-9, "{d:?}");
    }

    #[test]
    fn full_rank_has_no_null_direction_and_finite_condition() {
        let a = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
        let (scaled, scales) = scale(&a);
        let (report, identified) = analyse(&scaled, &scales, &names(&["a", "b"]), 1e-8);
        assert_eq!(report.rank, 2);
        assert_eq!(identified, vec![0, 1]);
        assert!(report.null_directions.is_empty());
        assert!(report.condition.is_finite() && report.observability > 0.0);
    }

    #[test]
    fn fewer_rows_than_columns_still_gives_every_null_direction() {
        let a = DMatrix::from_row_slice(1, 3, &[1.0, 1.0, 0.0]);
        let (scaled, scales) = scale(&a);
        let (report, _) = analyse(&scaled, &scales, &names(&["a", "b", "c"]), 1e-8);
        assert_eq!(report.rank, 1);
        assert_eq!(report.null_directions.len(), 2);
        assert_eq!(report.held.len(), 2);
    }

    fn scale(a: &DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>) {
        let scales: Vec<f64> = a.column_iter().map(|c| c.norm()).collect();
        let mut s = a.clone();
        for (j, mut c) in s.column_iter_mut().enumerate() {
            if scales[j] > 0.0 {
                c /= scales[j];
            }
        }
        (s, scales)
    }
}
