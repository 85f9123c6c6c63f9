//! Weak directions: the parameter combinations the data determine no better than the priors
//! (the declared tolerances), the whole-frame motions no measurement sees (gauge freedoms), and
//! which extra measurement would resolve each weak direction.
//!
//! In prior-scaled coordinates `u = (p - mean) / sigma` the prior has unit information in
//! every direction; the data add `B^T B`, `B = A_S diag(sigma)` (the whitened data Jacobian of
//! the slots with a prior, the identified slots without one projected out). Along an
//! eigenvector `v` of `B^T B` with eigenvalue `lambda`, the posterior standard deviation is
//! `1 / sqrt(1 + lambda)` of the prior's: `lambda < 1` means the data see the direction less
//! than the prior does.

use nalgebra::{DMatrix, DVector, SymmetricEigen};

use super::identifiability::{Gauge, Recommendation, WeakDirection};
use super::problem::{Evaluation, Problem};

/// The data's information relative to the prior's below which a direction is weak.
pub const WEAK_INFORMATION: f64 = 1.0;

/// The gauge freedoms among the slots with a prior, then the weak directions orthogonal to
/// them (in prior units), weakest first.
pub(crate) fn weak_directions(
    problem: &Problem<'_>,
    first: &Evaluation,
    identified: &[usize],
) -> (Vec<Gauge>, Vec<WeakDirection>) {
    let with_prior: Vec<usize> = problem
        .free
        .iter()
        .copied()
        .filter(|&s| problem.prior[s].is_some())
        .collect();
    if with_prior.is_empty() {
        return (Vec::new(), Vec::new());
    }
    let sigma: Vec<f64> = with_prior
        .iter()
        .map(|&s| problem.prior[s].map_or(1.0, |(_, sd)| sd))
        .collect();
    let data = first.data_jacobian();
    let others: Vec<usize> = identified
        .iter()
        .copied()
        .filter(|s| !with_prior.contains(s))
        .collect();
    let mut b = project_out(&data, &others, &with_prior);
    for (c, mut column) in b.column_iter_mut().enumerate() {
        column *= sigma[c];
    }
    let information = b.transpose() * &b;

    let slots = problem.param_names.len();
    let to_slots = |u: &DVector<f64>| {
        let mut dp = vec![0.0; slots];
        for (c, &s) in with_prior.iter().enumerate() {
            dp[s] = sigma[c] * u[c];
        }
        dp
    };
    let weights = |u: &DVector<f64>| {
        let mut w = vec![0.0; slots];
        for (c, &s) in with_prior.iter().enumerate() {
            w[s] = u[c].abs();
        }
        w
    };
    // Gauges: rigid motions the slots with a prior make and the data do not see.
    let mut gauge_basis: Vec<DVector<f64>> = Vec::new();
    let mut gauges = Vec::new();
    for (motion, u) in unseen_rigid_moves(problem, first, &with_prior, &sigma, &b) {
        let mut v = u.clone();
        for g in &gauge_basis {
            v -= g * g.dot(&v);
        }
        if v.norm() < 1e-6 * u.norm() {
            continue;
        }
        gauge_basis.push(&v / v.norm());
        gauges.push(Gauge {
            motion,
            terms: terms(&to_slots(&u), &weights(&u), &problem.param_names),
        });
    }
    // Weak directions: the eigenvectors of the information off the gauges.
    let k = with_prior.len();
    let mut projector = DMatrix::<f64>::identity(k, k);
    for g in &gauge_basis {
        projector -= g * g.transpose();
    }
    let eigen = SymmetricEigen::new(&projector * &information * &projector);
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&i, &j| eigen.eigenvalues[i].total_cmp(&eigen.eigenvalues[j]));
    let largest = eigen.eigenvalues.iter().fold(1.0f64, |m, v| m.max(*v));
    let (mut unseen, mut seen) = (Vec::new(), Vec::new());
    for i in order {
        let lambda = eigen.eigenvalues[i].max(0.0);
        if lambda >= WEAK_INFORMATION {
            break;
        }
        let v = eigen.eigenvectors.column(i).into_owned();
        if gauge_basis.iter().any(|g| g.dot(&v).abs() > 0.5) {
            continue;
        }
        if lambda <= UNSEEN * largest {
            unseen.push(v);
        } else {
            seen.push((lambda, v));
        }
    }
    // The directions the data do not see at all are any basis of that space: the sparsest
    // one names them best (H4's four R[i] + d[i] pairs, not mixtures of them).
    let mut unseen = sparse_basis(unseen);
    unseen.sort_by_key(largest_entry);
    let directions = unseen.into_iter().map(|v| (0.0, v)).chain(seen);
    let mut weak = Vec::new();
    for (lambda, v) in directions {
        let Some(reference) = largest_entry(&v) else {
            continue;
        };
        let prior_spread = sigma[reference] * v[reference].abs();
        let dp = to_slots(&v);
        weak.push(WeakDirection {
            terms: terms(&dp, &weights(&v), &problem.param_names),
            slot: problem.param_names[with_prior[reference]].clone(),
            prior_spread,
            posterior_spread: prior_spread / (1.0 + lambda).sqrt(),
            information: lambda,
            recommendation: recommend(problem, first, &dp, lambda, prior_spread),
        });
    }
    (gauges, weak)
}

/// The index of the largest entry of `v` in magnitude.
fn largest_entry(v: &DVector<f64>) -> Option<usize> {
    (0..v.len()).max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()))
}

/// Relative information at or below which the data do not see a direction at all (rounding).
const UNSEEN: f64 = 1e-9;

/// A sparse basis of the space the unit vectors `vectors` span (reduced row echelon form,
/// each pivot the largest remaining entry), each vector of unit norm.
fn sparse_basis(vectors: Vec<DVector<f64>>) -> Vec<DVector<f64>> {
    let mut rows = vectors;
    let Some(k) = rows.first().map(DVector::len) else {
        return rows;
    };
    let mut pivots: Vec<usize> = Vec::new();
    for r in 0..rows.len() {
        let best = (r..rows.len())
            .flat_map(|i| (0..k).filter(|c| !pivots.contains(c)).map(move |c| (i, c)))
            .max_by(|a, b| rows[a.0][a.1].abs().total_cmp(&rows[b.0][b.1].abs()));
        let Some((i, c)) = best else { break };
        if rows[i][c].abs() < 1e-12 {
            break;
        }
        rows.swap(r, i);
        let pivot = rows[r].clone() / rows[r][c];
        for (j, row) in rows.iter_mut().enumerate() {
            if j != r {
                let factor = row[c];
                *row -= &pivot * factor;
            }
        }
        rows[r] = pivot;
        pivots.push(c);
    }
    rows.into_iter()
        .filter(|v| v.norm() > 0.0)
        .map(|v| v.normalize())
        .collect()
}

/// The moves `u` of the slots with a prior (prior units) that move every predicted position
/// as one rigid motion of the frame (`D u = a + w x t`) and that no measurement sees
/// (`B u = 0`, `B` the data in prior units): the null space of `[[D, -G], [B, 0]]`, each block
/// scaled to unit norm, `G` the six rigid motions (three for a planar pose).
fn unseen_rigid_moves(
    problem: &Problem<'_>,
    first: &Evaluation,
    with_prior: &[usize],
    sigma: &[f64],
    data: &DMatrix<f64>,
) -> Vec<(String, DVector<f64>)> {
    let Some((t, points)) = positions(problem, first) else {
        return Vec::new();
    };
    let (k, motions) = (with_prior.len(), 6);
    let rows = 3 * points.len();
    let mut d = DMatrix::zeros(rows, k);
    for (o, sens) in first.sensitivities.iter().enumerate() {
        for (c, &j) in t.iter().enumerate() {
            for (col, &s) in with_prior.iter().enumerate() {
                d[(3 * o + c, col)] = sens[(j, s)] * sigma[col];
            }
        }
    }
    let planar = t.len() == 2;
    let g = DMatrix::from_fn(rows, motions, |r, m| {
        let p = nalgebra::Vector3::from(points[r / 3]);
        let mut e = nalgebra::Vector3::zeros();
        if m < 3 {
            e[m] = 1.0;
        } else {
            e[m - 3] = 1.0;
            e = e.cross(&p);
        }
        // A planar pose has no z and no tilts.
        let out_of_plane = planar && (m == 2 || m == 3 || m == 4);
        if out_of_plane { 0.0 } else { e[r % 3] }
    });
    // Too few or aligned points do not tell the frame's motions apart: no gauge is named.
    let active: Vec<usize> = (0..motions)
        .filter(|&m| !(planar && (m == 2 || m == 3 || m == 4)))
        .collect();
    let spread = g.select_columns(&active).singular_values();
    if spread.min() <= 1e-6 * spread.max() {
        return Vec::new();
    }
    let scale = |m: &DMatrix<f64>| m.norm().max(f64::MIN_POSITIVE);
    let (sd, sg, sb) = (scale(&d), scale(&g), scale(data));
    let mut m = DMatrix::zeros(rows + data.nrows(), k + motions);
    m.view_mut((0, 0), (rows, k)).copy_from(&(&d / sd));
    m.view_mut((0, k), (rows, motions)).copy_from(&(-&g / sg));
    m.view_mut((rows, 0), (data.nrows(), k))
        .copy_from(&(data / sb));
    let eigen = SymmetricEigen::new(m.transpose() * &m);
    let largest = eigen.eigenvalues.iter().fold(0.0f64, |a, v| a.max(*v));
    let mut out = Vec::new();
    for i in 0..k + motions {
        if eigen.eigenvalues[i] > 1e-12 * largest.max(f64::MIN_POSITIVE) {
            continue;
        }
        let v = eigen.eigenvectors.column(i);
        let u = v.rows(0, k).into_owned();
        let w = v.rows(k, motions) / sg;
        if w.norm() < 1e-6 || u.norm() < 1e-6 {
            continue;
        }
        let shift = nalgebra::Vector3::new(w[0], w[1], w[2]);
        let turn = nalgebra::Vector3::new(w[3], w[4], w[5]);
        let translation = turn.norm() < 1e-9 * shift.norm().max(f64::MIN_POSITIVE);
        out.push((motion_name(&shift, &turn, translation), u / sd));
    }
    out
}

/// The columns `cols` of `a` with their components along the columns `others` removed (the
/// slots without a prior are free to absorb what they can).
fn project_out(a: &DMatrix<f64>, others: &[usize], cols: &[usize]) -> DMatrix<f64> {
    let target = a.select_columns(cols);
    if others.is_empty() || a.nrows() == 0 {
        return target;
    }
    let basis = a.select_columns(others);
    let svd = basis.svd(true, false);
    let Some(u) = svd.u else { return target };
    let largest = svd.singular_values.max();
    let kept: Vec<usize> = (0..svd.singular_values.len())
        .filter(|&i| svd.singular_values[i] > 1e-10 * largest)
        .collect();
    let q = u.select_columns(&kept);
    &target - &q * (q.transpose() * &target)
}

/// Terms of a weak direction or gauge moving less than this fraction of the largest (in prior
/// units) are left out of its name: a dense direction stays readable.
pub const TERM_CUTOFF: f64 = 0.05;

/// A direction `dp` (parameter units) as named terms: the coefficients relative to the slot
/// whose `weight` (its move in prior units) is largest, those of weight below
/// [`TERM_CUTOFF`] of it dropped.
fn terms(dp: &[f64], weight: &[f64], names: &[String]) -> Vec<(String, f64)> {
    let Some(reference) = (0..dp.len()).max_by(|&a, &b| weight[a].total_cmp(&weight[b])) else {
        return Vec::new();
    };
    let (scale, top) = (dp[reference], weight[reference]);
    if scale == 0.0 {
        return Vec::new();
    }
    (0..dp.len())
        .filter(|&s| weight[s] >= TERM_CUTOFF * top)
        .map(|s| (names[s].clone(), dp[s] / scale))
        .collect()
}

/// Positions (x, y, z; z = 0 for a planar pose) of every observation, with their rows in the
/// pose, when the pose has two or three translation coordinates.
fn positions<'p>(
    problem: &'p Problem<'_>,
    first: &Evaluation,
) -> Option<(&'p [usize], Vec<[f64; 3]>)> {
    let t = problem.translations();
    if !(2..=3).contains(&t.len()) {
        return None;
    }
    let points = first
        .poses
        .iter()
        .map(|x| {
            let mut p = [0.0; 3];
            for (k, &j) in t.iter().enumerate() {
                p[k] = x[j];
            }
            p
        })
        .collect();
    Some((t, points))
}

/// The whole-frame motion that moving the parameters by `dp` is, if it is one: the predicted
/// positions move as `a + w x t` (least squares over the observations, residual below 1e-6 of
/// the motion).
pub(crate) fn rigid_motion(
    problem: &Problem<'_>,
    first: &Evaluation,
    dp: &[f64],
) -> Option<String> {
    let (t, points) = positions(problem, first)?;
    let dp = DVector::from_column_slice(dp);
    let mut rows = Vec::new();
    let mut motion = Vec::new();
    for (o, sens) in first.sensitivities.iter().enumerate() {
        let moved = sens * &dp;
        let [x, y, z] = points[o];
        for k in 0..3 {
            let value = t.get(k).map_or(0.0, |&j| moved[j]);
            // Row of [a | w] for component k of a + w x t.
            let row: [f64; 6] = match k {
                0 => [1.0, 0.0, 0.0, 0.0, z, -y],
                1 => [0.0, 1.0, 0.0, -z, 0.0, x],
                _ => [0.0, 0.0, 1.0, y, -x, 0.0],
            };
            rows.extend_from_slice(&row);
            motion.push(value);
        }
    }
    let m = motion.len();
    let a = DMatrix::from_row_slice(m, 6, &rows);
    let b = DVector::from_vec(motion);
    let size = b.norm();
    if size == 0.0 {
        return None;
    }
    let fit = a.clone().svd(true, true).solve(&b, 1e-12).ok()?;
    if (&a * &fit - &b).norm() > 1e-6 * size {
        return None;
    }
    let w = nalgebra::Vector3::new(fit[3], fit[4], fit[5]);
    let shift = nalgebra::Vector3::new(fit[0], fit[1], fit[2]);
    let extent = points
        .iter()
        .map(|p| nalgebra::Vector3::new(p[0], p[1], p[2]).norm())
        .fold(0.0f64, f64::max)
        .max(1e-3);
    let translation = w.norm() * extent < 1e-6 * shift.norm();
    Some(motion_name(&shift, &w, translation))
}

/// "a translation of the whole frame along x" or "a rotation of the whole frame about z".
fn motion_name(
    shift: &nalgebra::Vector3<f64>,
    turn: &nalgebra::Vector3<f64>,
    translation: bool,
) -> String {
    if translation {
        format!(
            "a translation of the whole frame {}",
            axis_text(shift, "along")
        )
    } else {
        format!("a rotation of the whole frame {}", axis_text(turn, "about"))
    }
}

/// `along x` for a vector along an axis, else its unit components.
fn axis_text(v: &nalgebra::Vector3<f64>, word: &str) -> String {
    let unit = v / v.norm();
    for (k, name) in ["x", "y", "z"].iter().enumerate() {
        if unit[k].abs() > 0.999 {
            return format!("{word} {name}");
        }
    }
    format!(
        "{word} the axis ({:.3}, {:.3}, {:.3})",
        unit[0], unit[1], unit[2]
    )
}

/// The extra measurement (a pose coordinate at every observation, or one distance between two
/// of them) that adds the most information along `dp`.
fn recommend(
    problem: &Problem<'_>,
    first: &Evaluation,
    dp: &[f64],
    lambda: f64,
    prior_spread: f64,
) -> Option<Recommendation> {
    let dp = DVector::from_column_slice(dp);
    let moved: Vec<DVector<f64>> = first.sensitivities.iter().map(|s| s * &dp).collect();
    let mut best: Option<(f64, String)> = None;
    let mut consider = |gain: f64, text: String| {
        if gain > 0.0 && best.as_ref().is_none_or(|(g, _)| gain > *g) {
            best = Some((gain, text));
        }
    };
    let names = problem.pose_names();
    let angles = problem.pose_angles();
    for (j, name) in names.iter().enumerate() {
        let unmeasured: Vec<usize> = (0..problem.observations.len())
            .filter(|&o| {
                problem.observations[o]
                    .pose
                    .get(j)
                    .copied()
                    .flatten()
                    .is_none()
            })
            .collect();
        if unmeasured.is_empty() {
            continue;
        }
        let sigma = if angles[j] {
            problem.config.rotation_sigma
        } else {
            problem.config.translation_sigma
        };
        let gain: f64 = unmeasured
            .iter()
            .map(|&o| (moved[o][j] / sigma).powi(2))
            .sum();
        consider(
            gain,
            format!(
                "{name} at the {} observations where it is not measured",
                unmeasured.len()
            ),
        );
    }
    if let Some((t, points)) = positions(problem, first) {
        let n = points.len().min(200);
        // The best pair first, its text once.
        let mut pair: Option<(f64, usize, usize, f64)> = None;
        for a in 0..n {
            for b in a + 1..n {
                let delta: Vec<f64> = (0..3).map(|k| points[a][k] - points[b][k]).collect();
                let length = delta.iter().map(|v| v * v).sum::<f64>().sqrt();
                if length == 0.0 {
                    continue;
                }
                let rate: f64 = t
                    .iter()
                    .enumerate()
                    .map(|(k, &j)| delta[k] / length * (moved[a][j] - moved[b][j]))
                    .sum();
                let gain = (rate / problem.config.distance_sigma).powi(2);
                if pair.is_none_or(|(g, ..)| gain > g) {
                    pair = Some((gain, a, b, length));
                }
            }
        }
        if let Some((gain, a, b, length)) = pair {
            consider(
                gain,
                format!(
                    "a distance between observations {a} and {b} ({:.1} mm apart)",
                    length * 1e3
                ),
            );
        }
    }
    // `dp` is one prior standard deviation: the gain is information in prior units. A
    // measurement that would not take a tenth off the spread resolves nothing.
    best.filter(|(gain, _)| (1.0 + lambda) / (1.0 + lambda + gain) < 0.81)
        .map(|(gain, measurement)| Recommendation {
            measurement,
            posterior_spread: prior_spread / (1.0 + lambda + gain).sqrt(),
        })
}
