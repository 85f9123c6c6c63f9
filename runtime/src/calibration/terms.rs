//! Parameter directions as text: which coefficients are kept and how a combination is
//! written (shared by the null directions, the weak directions and the gauges).

/// Coefficients below this fraction of a null vector's largest coefficient (in parameter
/// units) are dropped when naming it: they are rounding, not structure.
pub const COEFFICIENT_CUTOFF: f64 = 1e-3;

/// `c1 n1 + c2 n2 ...` with unit coefficients shown as signs only, e.g. `R[1] - d[1]`.
pub(crate) fn linear_combination(terms: impl IntoIterator<Item = (String, f64)>) -> String {
    let mut out = String::new();
    for (i, (name, c)) in terms.into_iter().enumerate() {
        let magnitude = c.abs();
        let sign = if c < 0.0 { "-" } else { "+" };
        if i == 0 {
            if c < 0.0 {
                out.push('-');
            }
        } else {
            out.push_str(&format!(" {sign} "));
        }
        if (magnitude - 1.0).abs() > 1e-9 {
            out.push_str(&format!("{magnitude:.4} "));
        }
        out.push_str(&name);
    }
    out
}
