//! `pkmc workspace`'s options: the slice (`z=-400mm,theta=0deg,x=-100mm..100mm`) and the
//! quantities with units (`--length 100mm`). Every error is one line naming the option.

use pkm::analysis::MapRobot;
use pkm_dsl::units::{Dim, lookup};

/// What the slice says of one coordinate.
#[derive(Clone, Debug, PartialEq)]
pub enum SliceEntry {
    /// `name=value`: held there (SI).
    Fixed(String, f64),
    /// `name=lo..hi`: swept over that range instead of the declared one (SI).
    Range(String, f64, f64),
}

/// A number with an optional unit (`-400mm`, `0.2 rad`, `30deg`, `0.1`) in SI, checked against
/// `dim` (a bare number is already SI).
///
/// # Errors
/// A one-line message for an unparsable number, an unknown unit or a unit of another dimension.
pub fn quantity(text: &str, dim: Dim, option: &str) -> Result<f64, String> {
    let text = text.trim();
    let split = (1..=text.len())
        .rev()
        .filter(|&k| text.is_char_boundary(k))
        .find(|&k| text[..k].trim().parse::<f64>().is_ok());
    let Some(k) = split else {
        return Err(format!(
            "{option}: `{text}` is not a number (with a unit, as `-400mm`)"
        ));
    };
    let value: f64 = text[..k]
        .trim()
        .parse()
        .map_err(|_| format!("{option}: `{text}`"))?;
    let unit = text[k..].trim();
    if !value.is_finite() {
        return Err(format!("{option}: `{text}` is not finite"));
    }
    if unit.is_empty() {
        return Ok(value);
    }
    let (scale, unit_dim) =
        lookup(unit).ok_or_else(|| format!("{option}: unknown unit `{unit}` in `{text}`"))?;
    if unit_dim != dim {
        return Err(format!(
            "{option}: `{text}` is {} but a {} is expected",
            unit_dim.si_unit(),
            dim.si_unit()
        ));
    }
    Ok(value * scale)
}

/// The entries of `--slice` for `robot` (`NAME=VALUE` or `NAME=LO..HI`, comma-separated).
///
/// # Errors
/// One line naming `--slice`: an empty slice or entry, a coordinate the model lacks, a
/// coordinate given twice, a bad quantity, an empty or reversed range.
pub fn parse_slice(text: &str, robot: &MapRobot) -> Result<Vec<SliceEntry>, String> {
    if text.trim().is_empty() {
        return Err(
            "--slice: empty; give NAME=VALUE or NAME=LO..HI entries, comma-separated".into(),
        );
    }
    let mut entries = Vec::new();
    for part in text.split(',') {
        let Some((name, value)) = part.split_once('=') else {
            return Err(format!(
                "--slice: `{}` is not NAME=VALUE or NAME=LO..HI",
                part.trim()
            ));
        };
        let name = name.trim();
        let Some(i) = robot.pose_names.iter().position(|n| n == name) else {
            return Err(format!(
                "--slice: the model has no pose coordinate `{name}` (it has {})",
                robot.pose_names.join(", ")
            ));
        };
        if entries.iter().any(|e| match e {
            SliceEntry::Fixed(n, _) | SliceEntry::Range(n, _, _) => n == name,
        }) {
            return Err(format!("--slice: `{name}` is given twice"));
        }
        let dim = if robot.pose_is_angle.get(i) == Some(&true) {
            Dim::ANGLE
        } else {
            Dim::LENGTH
        };
        let entry = match value.split_once("..") {
            Some((lo, hi)) => {
                let (lo, hi) = (quantity(lo, dim, "--slice")?, quantity(hi, dim, "--slice")?);
                if lo >= hi {
                    return Err(format!(
                        "--slice: the range of `{name}` is empty or reversed (`{}`): give LO < HI",
                        value.trim()
                    ));
                }
                SliceEntry::Range(name.to_string(), lo, hi)
            }
            None => SliceEntry::Fixed(name.to_string(), quantity(value, dim, "--slice")?),
        };
        entries.push(entry);
    }
    Ok(entries)
}

/// The fixed coordinates `(name, value)` and the given ranges `(name, lo, hi)`, as
/// [`pkm::analysis::Sweep::new`] takes them.
pub type SplitSlice = (Vec<(String, f64)>, Vec<(String, f64, f64)>);

/// `(fixed, ranges)` of the entries.
pub fn split_entries(entries: &[SliceEntry]) -> SplitSlice {
    let mut fixed = Vec::new();
    let mut ranges = Vec::new();
    for e in entries {
        match e {
            SliceEntry::Fixed(n, v) => fixed.push((n.clone(), *v)),
            SliceEntry::Range(n, lo, hi) => ranges.push((n.clone(), *lo, *hi)),
        }
    }
    (fixed, ranges)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot() -> MapRobot {
        MapRobot {
            name: "r".into(),
            pose_names: vec!["x".into(), "z".into(), "theta".into()],
            pose_is_angle: vec![false, false, true],
            pose_ranges: vec![None, Some((-1.0, 0.0)), None],
            joint_names: vec![],
            joint_is_angle: vec![],
            joint_limits: vec![],
            joint_resolutions: vec![],
            sensors: vec![],
        }
    }

    #[test]
    fn quantities_with_units() {
        assert_eq!(quantity("-400mm", Dim::LENGTH, "o"), Ok(-0.4));
        assert_eq!(quantity(" 0.5 ", Dim::LENGTH, "o"), Ok(0.5));
        assert!(
            (quantity("30deg", Dim::ANGLE, "o").unwrap_or(0.0) - 30f64.to_radians()).abs() < 1e-15
        );
        assert!(quantity("30deg", Dim::LENGTH, "o").is_err_and(|e| e.contains("expected")));
        assert!(quantity("3 furlong", Dim::LENGTH, "o").is_err_and(|e| e.contains("unknown unit")));
        assert!(quantity("mm", Dim::LENGTH, "o").is_err_and(|e| e.contains("not a number")));
    }

    #[test]
    fn slices_and_their_errors() {
        let r = robot();
        assert_eq!(
            parse_slice("z=-400mm, x=-100mm..100mm", &r),
            Ok(vec![
                SliceEntry::Fixed("z".into(), -0.4),
                SliceEntry::Range("x".into(), -0.1, 0.1)
            ])
        );
        for (text, needle) in [
            ("", "empty"),
            ("y=1mm", "no pose coordinate `y`"),
            ("x=2mm..1mm", "empty or reversed"),
            ("x=1mm..1mm", "empty or reversed"),
            ("z=1mm,z=2mm", "twice"),
            ("x", "not NAME=VALUE"),
            ("theta=3mm", "expected"),
        ] {
            let e = parse_slice(text, &r).err().unwrap_or_default();
            assert!(
                e.starts_with("--slice") && e.contains(needle),
                "{text}: {e}"
            );
        }
    }
}
