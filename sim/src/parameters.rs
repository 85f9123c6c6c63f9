//! The parameter lines of `pkm-sim summary`: each parameter's nominal value and declared
//! tolerance (`ParallelRobot::PARAM_TOLERANCES`), in mm. The generated constants carry no
//! units, so this is for robots whose parameters are all lengths (H4, Gough-Stewart).

use pkm::ParallelRobot;

/// One line per parameter of `Rb`, its slots grouped by name in `PARAM_NAMES` order:
/// ``param `R[4]`: nominal 260, 260, 200, 200 mm, tolerance +-0.5 mm`` (one value where every
/// slot has the same, `-` for no tolerance).
pub fn length_parameter_lines<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>()
-> Vec<String> {
    let nominal = Rb::nominal();
    // (name, its slots and their names), in slot order.
    let mut groups: Vec<(&str, Vec<usize>, Vec<&str>)> = Vec::new();
    for (slot, name) in Rb::PARAM_NAMES.iter().enumerate() {
        let base = name.split(['[', '.']).next().unwrap_or(name);
        match groups.last_mut() {
            Some((b, slots, names)) if *b == base => {
                slots.push(slot);
                names.push(name);
            }
            _ => groups.push((base, vec![slot], vec![name])),
        }
    }
    groups
        .into_iter()
        .map(|(base, slots, names)| {
            let is_point = names.iter().any(|n| n.ends_with(".x"));
            let per_element = if is_point { 3 } else { 1 };
            let shown = if names.iter().any(|n| n.contains('[')) {
                format!("{base}[{}]", slots.len() / per_element)
            } else {
                base.to_owned()
            };
            let values: Vec<f64> = slots
                .iter()
                .map(|&s| Rb::param(&nominal, s).unwrap_or(f64::NAN))
                .collect();
            let tolerances: Vec<Option<(f64, f64)>> = slots
                .iter()
                .map(|&s| Rb::PARAM_TOLERANCES.get(s).copied().flatten())
                .collect();
            format!(
                "param `{shown}`: nominal {} mm, tolerance {}",
                nominal_text(&values, per_element),
                tolerance_text(&tolerances, per_element)
            )
        })
        .collect()
}

/// One value if all are equal, else every element (a point as `(x, y, z)`), in mm.
fn nominal_text(values: &[f64], per_element: usize) -> String {
    if values.windows(2).all(|w| w[0] == w[1]) {
        return values.first().map_or_else(String::new, |&v| mm(v));
    }
    let elements: Vec<String> = values
        .chunks(per_element)
        .map(|c| {
            let coordinates: Vec<String> = c.iter().map(|&v| mm(v)).collect();
            if per_element == 1 {
                coordinates.join(", ")
            } else {
                format!("({})", coordinates.join(", "))
            }
        })
        .collect();
    elements.join(", ")
}

/// One tolerance if all are equal, else one per element (a point's coordinates share it).
fn tolerance_text(tolerances: &[Option<(f64, f64)>], per_element: usize) -> String {
    let one = |t: &Option<(f64, f64)>| match *t {
        None => "-".to_owned(),
        Some((lo, hi)) if lo == -hi => format!("+-{} mm", mm(hi)),
        Some((lo, hi)) => format!(
            "{} .. {}{} mm",
            mm(lo),
            if hi > 0.0 { "+" } else { "" },
            mm(hi)
        ),
    };
    if tolerances.windows(2).all(|w| w[0] == w[1]) {
        return tolerances.first().map_or_else(|| "-".to_owned(), one);
    }
    let elements: Vec<String> = tolerances.iter().step_by(per_element).map(one).collect();
    elements.join(", ")
}

/// `v` (m) in mm, at most 4 decimals, without trailing zeros.
fn mm(v: f64) -> String {
    let text = format!("{:.4}", v * 1e3);
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".to_owned()
    } else {
        text.to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pkm::robots::{gough_stewart, h4};

    #[test]
    fn h4_lists_its_parameters_with_the_papers_tolerances() {
        let lines = length_parameter_lines::<h4::Robot, 4, 1>();
        assert_eq!(
            lines,
            [
                "param `l[4]`: nominal 300 mm, tolerance -0.4 .. +0.6 mm",
                "param `L[4]`: nominal 550 mm, tolerance -3 .. +10 mm",
                "param `R[4]`: nominal 260, 260, 200, 200 mm, tolerance +-0.5 mm",
                "param `d[4]`: nominal 50 mm, tolerance +-0.1 mm",
                "param `h`: nominal 60 mm, tolerance -",
            ]
        );
    }

    #[test]
    fn points_are_listed_point_by_point() {
        let lines = length_parameter_lines::<gough_stewart::Robot, 6, 2>();
        assert_eq!(lines.len(), 3);
        assert!(
            lines[0].starts_with(
                "param `b[6]`: nominal (492.4039, -86.8241, 0), (492.4039, 86.8241, 0),"
            ),
            "{}",
            lines[0]
        );
        assert!(lines[0].ends_with(", tolerance +-1 mm"), "{}", lines[0]);
        assert_eq!(lines[2], "param `l0[6]`: nominal 0 mm, tolerance +-1 mm");
    }
}
