//! The joint and parameter lines of `pkmc check`: each joint's kind, declared range and encoder
//! resolution, each parameter's nominal value and declared tolerance, in display units (mm,
//! deg; other dimensions in SI).

use pkm_dsl::ir::{ActuatorKind, Chain, Model, Param, ParamElement};
use pkm_dsl::units::Dim;

/// One line per joint, in chain order:
/// ``joint `q1`: revolute, range -90 .. 90 deg, resolution 360 deg / 1048576 (1048576 counts/rev)``
/// (`-` where nothing is declared; a prismatic joint's resolution in mm).
pub fn joint_lines(model: &Model) -> Vec<String> {
    model.chains.iter().map(joint_line).collect()
}

fn joint_line(c: &Chain) -> String {
    let (kind, dim) = match c.actuator {
        ActuatorKind::Revolute => ("revolute", Dim::ANGLE),
        ActuatorKind::Prismatic => ("prismatic", Dim::LENGTH),
    };
    let (scale, unit) = display_unit(dim);
    let range = c.limits.map_or_else(
        || "-".to_owned(),
        |(lo, hi)| format!("{} .. {}{unit}", number(lo * scale), number(hi * scale)),
    );
    let resolution = match (c.joint_resolution, c.actuator) {
        (None, _) => "-".to_owned(),
        (Some(r), ActuatorKind::Revolute) => {
            // Encoders count per turn: a whole count is shown as the fraction of a turn.
            let counts = std::f64::consts::TAU / r;
            if counts >= 1.0 && (counts - counts.round()).abs() <= 1e-9 * counts {
                format!("360 deg / {0} ({0} counts/rev)", counts.round())
            } else {
                format!("{}{unit} ({} counts/rev)", fine(r * scale), fine(counts))
            }
        }
        (Some(r), ActuatorKind::Prismatic) => format!("{}{unit}", fine(r * scale)),
    };
    format!(
        "joint `{}`: {kind}, range {range}, resolution {resolution}",
        c.joint_name
    )
}

/// Up to 6 significant digits (an encoder count is small in display units), without trailing
/// zeros.
fn fine(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return v.to_string();
    }
    let decimals = (5 - v.abs().log10().floor() as i32).clamp(0, 15) as usize;
    let text = format!("{v:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        text
    }
}

/// One line per parameter, in declaration order:
/// ``param `R[4]`: nominal 260, 260, 200, 200 mm, tolerance +-0.5 mm`` (one value where every
/// element has the same; a point as `(x, y, z)`; `-` for no tolerance).
pub fn parameter_lines(model: &Model) -> Vec<String> {
    model.params.iter().map(parameter_line).collect()
}

fn parameter_line(p: &Param) -> String {
    let (scale, unit) = display_unit(p.dim);
    let shown = match p.len {
        Some(n) => format!("{}[{n}]", p.name),
        None => p.name.clone(),
    };
    let per_element = p.element.slots();
    let value = |v: f64| number(v * scale);
    let nominal = if all_equal(&p.nominal) {
        p.nominal.first().map_or_else(String::new, |&v| value(v))
    } else {
        let elements: Vec<String> = p
            .nominal
            .chunks(per_element)
            .map(|c| {
                let coordinates: Vec<String> = c.iter().map(|&v| value(v)).collect();
                match p.element {
                    ParamElement::Scalar => coordinates.join(", "),
                    ParamElement::Point => format!("({})", coordinates.join(", ")),
                }
            })
            .collect();
        elements.join(", ")
    };
    let one = |t: &Option<(f64, f64)>| match *t {
        None => "-".to_owned(),
        Some((lo, hi)) if lo == -hi => format!("+-{}{unit}", value(hi)),
        Some((lo, hi)) => {
            let plus = if hi > 0.0 { "+" } else { "" };
            format!("{} .. {plus}{}{unit}", value(lo), value(hi))
        }
    };
    // A point element's tolerance is that of each coordinate: one per element.
    let tolerance = if all_equal(&p.tolerance) {
        p.tolerance.first().map_or_else(|| "-".to_owned(), one)
    } else {
        let elements: Vec<String> = p.tolerance.iter().step_by(per_element).map(one).collect();
        elements.join(", ")
    };
    format!("param `{shown}`: nominal {nominal}{unit}, tolerance {tolerance}")
}

fn all_equal<T: PartialEq>(values: &[T]) -> bool {
    values.windows(2).all(|w| w[0] == w[1])
}

/// The factor from SI and the unit suffix (with its leading space) a dimension is shown in.
fn display_unit(d: Dim) -> (f64, String) {
    match d {
        Dim::LENGTH => (1e3, " mm".to_owned()),
        Dim::ANGLE => (180.0 / std::f64::consts::PI, " deg".to_owned()),
        Dim::NONE => (1.0, String::new()),
        other => (1.0, format!(" {}", other.si_unit())),
    }
}

/// At most 4 decimals, without trailing zeros.
fn number(v: f64) -> String {
    let text = format!("{v:.4}");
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

    fn lines(src: &str) -> Vec<String> {
        let m = pkm_dsl::compile(src).unwrap_or_else(|d| panic!("{}", d.render("t.robot", src)));
        parameter_lines(&m)
    }

    #[test]
    fn joints_show_their_range_and_encoder_resolution() {
        let gs = include_str!("../../robots/gough_stewart.robot");
        let m = pkm_dsl::compile(gs).unwrap_or_else(|d| panic!("{}", d.render("gs", gs)));
        assert_eq!(
            joint_lines(&m)[0],
            "joint `leg1`: prismatic, range 550 .. 1050 mm, resolution 0.001 mm"
        );
        let src = "robot r;\npose { x: length; z: length; }\nchain i in 1..2 {\n    let P = [(2 * i - 3) * 150 mm, 0 mm, 0 mm];\n    actuator q revolute in -90 deg .. 90 deg resolution 0.007 deg;\n    let B = P + 200 mm * [cos(q), 0, -sin(q)];\n    closure distance([x, 0 mm, z], B) = 400 mm;\n    branch +;\n}\n";
        let m = pkm_dsl::compile(src).unwrap_or_else(|d| panic!("{}", d.render("t", src)));
        assert_eq!(
            joint_lines(&m)[1],
            "joint `q2`: revolute, range -90 .. 90 deg, resolution 0.007 deg (51428.6 counts/rev)"
        );
        let m = pkm_dsl::compile(&src.replace(" resolution 0.007 deg", ""))
            .unwrap_or_else(|d| panic!("{}", d.render("t", src)));
        assert_eq!(
            joint_lines(&m)[0],
            "joint `q1`: revolute, range -90 .. 90 deg, resolution -"
        );
        assert_eq!(fine(0.0125), "0.0125");
        assert_eq!(fine(0.000343323), "0.000343323");
        assert_eq!(fine(29268.34), "29268.3");
    }

    #[test]
    fn h4_shows_the_papers_tolerances_in_mm() {
        let src = include_str!("../../robots/h4.robot");
        assert_eq!(
            lines(src),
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
    fn angles_points_and_per_element_tolerances() {
        let src = "robot r;\npose { x: length; z: length; }\nparam tilt = 0 deg tolerance 0.5 deg;\nparam l = 200 mm;\nparam b[2] = [[-150 mm, 0 mm, 0 mm], [150 mm, 0 mm, 0 mm]] tolerance [1 mm, -1 mm .. 2 mm];\nchain i in 1..2 {\n    let P = rot_y(tilt) * b[i];\n    actuator q revolute;\n    let B = P + l * [cos(q), 0, -sin(q)];\n    closure distance([x, 0 mm, z], B) = 400 mm;\n    branch +;\n}\n";
        assert_eq!(
            lines(src),
            [
                "param `tilt`: nominal 0 deg, tolerance +-0.5 deg",
                "param `l`: nominal 200 mm, tolerance -",
                "param `b[2]`: nominal (-150, 0, 0), (150, 0, 0) mm, tolerance +-1 mm, -1 .. +2 mm",
            ]
        );
    }
}
