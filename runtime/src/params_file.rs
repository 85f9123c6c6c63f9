//! Parameter files: a robot's parameter slots to and from a human-readable TOML file, so
//! calibrated geometry can be stored once and loaded by controllers and the FKM at run time.
//!
//! # Format
//!
//! ```toml
//! # Calibrated parameters of robot `h4` (SI units: m, rad).
//! robot = "h4"
//!
//! [params]
//! "l[1]" = 0.3001
//! "l[2]" = 0.29993
//! h = 0.06
//! ```
//!
//! - `robot` (optional when reading) is the model's robot name; a file of another robot is
//!   refused.
//! - `[params]` holds one entry per parameter slot, keyed by its name in `PARAM_NAMES`
//!   (arrays 1-based, one entry per coordinate of a point parameter: `"b[1].x"`). A name with
//!   brackets or a dot is not a bare TOML key, so it is quoted; plain names may be bare or
//!   quoted. Values are SI numbers (m, rad); integers are accepted.
//! - Every slot must be present exactly once; unknown, missing, duplicate, non-numeric and
//!   non-finite entries are errors that name the key and, except for a missing one, its line.
//! - [`format_slots`] writes each value with Rust's shortest round-trip representation, so
//!   reading a written file gives back the same `f64` bit for bit.
//!
//! Two forms: generic over a compiled robot ([`to_toml`], [`from_toml`]) through
//! `PARAM_NAMES`, [`ParallelRobot::param`] and [`ParallelRobot::set_param`], and on slot
//! vectors ([`format_slots`], [`parse_slots`]) for models known only at run time.

use core::fmt;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde::Deserialize;
use toml::Spanned;

use crate::ParallelRobot;

/// Why a parameter file could not be written or read. Lines are 1-based.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum ParamsFileError {
    /// The text is not valid TOML, or not of the expected shape.
    Syntax {
        /// Line of the problem, when the parser knows it.
        line: Option<usize>,
        /// The parser's message.
        message: String,
    },
    /// The file names another robot.
    WrongRobot {
        /// The robot the parameters are read for.
        expected: String,
        /// The robot the file names.
        found: String,
        /// Line of the `robot` entry.
        line: usize,
    },
    /// The file has no `[params]` table.
    NoParamsTable,
    /// A key of `[params]` that is not a parameter slot of the robot.
    Unknown {
        /// The key as written.
        key: String,
        /// Its line.
        line: usize,
        /// The robot's slot names, for the message.
        known: Vec<String>,
    },
    /// A parameter slot with no entry.
    Missing {
        /// The slot name.
        key: String,
    },
    /// A key given twice.
    Duplicate {
        /// The key.
        key: String,
        /// Line of the second occurrence.
        line: usize,
    },
    /// A value that is not a number.
    NotANumber {
        /// The key.
        key: String,
        /// Its line.
        line: usize,
    },
    /// A NaN or infinite value (read or to be written).
    NonFinite {
        /// The key.
        key: String,
        /// Its line (`None` when writing).
        line: Option<usize>,
    },
    /// Slot names and values of different lengths were given to the writer, or the robot's
    /// `param` accessor does not cover `PARAM_NAMES`.
    SlotCount {
        /// Number of slot names.
        names: usize,
        /// Number of values.
        values: usize,
    },
    /// The file could not be read or written.
    Io {
        /// The path.
        path: String,
        /// The system's message.
        message: String,
    },
}

impl fmt::Display for ParamsFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Syntax {
                line: Some(line),
                message,
            } => write!(f, "line {line}: {message}"),
            Self::Syntax {
                line: None,
                message,
            } => write!(f, "{message}"),
            Self::WrongRobot {
                expected,
                found,
                line,
            } => write!(
                f,
                "line {line}: the file holds parameters of robot `{found}`, not `{expected}`"
            ),
            Self::NoParamsTable => write!(f, "no `[params]` table"),
            Self::Unknown { key, line, known } => write!(
                f,
                "line {line}: unknown parameter `{key}` (the parameters are {})",
                known.join(", ")
            ),
            Self::Missing { key } => write!(f, "missing parameter `{key}` in `[params]`"),
            Self::Duplicate { key, line } => {
                write!(f, "line {line}: parameter `{key}` given twice")
            }
            Self::NotANumber { key, line } => {
                write!(f, "line {line}: parameter `{key}` is not a number")
            }
            Self::NonFinite {
                key,
                line: Some(line),
            } => write!(f, "line {line}: parameter `{key}` is not finite"),
            Self::NonFinite { key, line: None } => {
                write!(f, "parameter `{key}` is not finite and cannot be written")
            }
            Self::SlotCount { names, values } => {
                write!(f, "{names} parameter names but {values} values")
            }
            Self::Io { path, message } => write!(f, "`{path}`: {message}"),
        }
    }
}

impl std::error::Error for ParamsFileError {}

/// A key as TOML needs it: bare when it can be, otherwise a quoted basic string.
fn toml_key(name: &str) -> String {
    let bare = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare {
        return name.to_owned();
    }
    let mut quoted = String::with_capacity(name.len() + 2);
    quoted.push('"');
    for c in name.chars() {
        match c {
            '"' => quoted.push_str("\\\""),
            '\\' => quoted.push_str("\\\\"),
            c if c.is_control() => {
                let _ = write!(quoted, "\\u{:04X}", u32::from(c));
            }
            c => quoted.push(c),
        }
    }
    quoted.push('"');
    quoted
}

/// The file text for parameter slots `values` named `names`, of robot `robot`. `comment` (may
/// be empty) goes first, each of its lines prefixed by `# `.
///
/// # Errors
/// [`ParamsFileError::SlotCount`] when the lengths differ, [`ParamsFileError::NonFinite`]
/// naming the first non-finite value.
pub fn format_slots<S: AsRef<str>>(
    robot: &str,
    names: &[S],
    values: &[f64],
    comment: &str,
) -> Result<String, ParamsFileError> {
    if names.len() != values.len() {
        return Err(ParamsFileError::SlotCount {
            names: names.len(),
            values: values.len(),
        });
    }
    let mut out = String::new();
    for line in comment.lines() {
        let _ = writeln!(out, "# {line}");
    }
    let _ = writeln!(out, "robot = {}", toml_key_string(robot));
    let _ = writeln!(out, "\n[params]");
    for (name, &value) in names.iter().zip(values) {
        if !value.is_finite() {
            return Err(ParamsFileError::NonFinite {
                key: name.as_ref().to_owned(),
                line: None,
            });
        }
        // `{:?}` is the shortest text that parses back to the same f64, and always has a `.`
        // or an exponent, so TOML reads it as a float.
        let _ = writeln!(out, "{} = {value:?}", toml_key(name.as_ref()));
    }
    Ok(out)
}

/// A TOML basic string.
fn toml_key_string(s: &str) -> String {
    let quoted = toml_key(s);
    if quoted.starts_with('"') {
        quoted
    } else {
        format!("\"{s}\"")
    }
}

/// The file's shape, as serde reads it (spans kept for the line numbers).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    robot: Option<Spanned<String>>,
    params: Option<BTreeMap<Spanned<String>, Spanned<toml::Value>>>,
}

/// 1-based line of byte `offset` of `text`.
fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()
        .get(..end)
        .map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count())
        + 1
}

/// A parser error, with its line, and recognised as a duplicate key when it is one.
fn syntax_error(text: &str, e: &toml::de::Error) -> ParamsFileError {
    let line = e.span().map(|s| line_of(text, s.start));
    let message = e.message().trim().to_owned();
    if let (Some(line), Some(rest)) = (line, message.strip_prefix("duplicate key")) {
        // The parser's span covers the repeated key.
        let key = e
            .span()
            .and_then(|s| text.get(s))
            .map(|k| k.trim().trim_matches('"').to_owned())
            .filter(|k| !k.is_empty())
            .unwrap_or_else(|| rest.trim().trim_matches('`').to_owned());
        return ParamsFileError::Duplicate { key, line };
    }
    ParamsFileError::Syntax { line, message }
}

/// The parameter slots named `names` of robot `robot` from file text (see the [module
/// docs](self) for the format).
///
/// # Errors
/// Every [`ParamsFileError`] but `SlotCount` and `Io`, naming the key and its line.
pub fn parse_slots<S: AsRef<str>>(
    text: &str,
    robot: &str,
    names: &[S],
) -> Result<Vec<f64>, ParamsFileError> {
    let raw: RawFile = toml::from_str(text).map_err(|e| syntax_error(text, &e))?;
    if let Some(found) = &raw.robot
        && found.get_ref() != robot
    {
        return Err(ParamsFileError::WrongRobot {
            expected: robot.to_owned(),
            found: found.get_ref().clone(),
            line: line_of(text, found.span().start),
        });
    }
    let entries = raw.params.ok_or(ParamsFileError::NoParamsTable)?;
    let mut values: Vec<Option<f64>> = vec![None; names.len()];
    // Report problems in file order, as a reader scans the file.
    let mut ordered: Vec<_> = entries.iter().collect();
    ordered.sort_by_key(|(k, _)| k.span().start);
    for (key, value) in ordered {
        let line = line_of(text, key.span().start);
        let name = key.get_ref();
        let Some(slot) = names.iter().position(|n| n.as_ref() == name) else {
            return Err(ParamsFileError::Unknown {
                key: name.clone(),
                line,
                known: names.iter().map(|n| n.as_ref().to_owned()).collect(),
            });
        };
        let number = match value.get_ref() {
            toml::Value::Float(v) => *v,
            // Integers are exact in f64 up to 2^53; beyond, the nearest f64 is taken.
            toml::Value::Integer(v) => *v as f64,
            _ => {
                return Err(ParamsFileError::NotANumber {
                    key: name.clone(),
                    line,
                });
            }
        };
        if !number.is_finite() {
            return Err(ParamsFileError::NonFinite {
                key: name.clone(),
                line: Some(line),
            });
        }
        if let Some(v) = values.get_mut(slot) {
            *v = Some(number);
        }
    }
    names
        .iter()
        .zip(values)
        .map(|(name, v)| {
            v.ok_or_else(|| ParamsFileError::Missing {
                key: name.as_ref().to_owned(),
            })
        })
        .collect()
}

/// The parameter slots of `p`, in `PARAM_NAMES` order.
///
/// # Errors
/// [`ParamsFileError::SlotCount`] when `Rb::param` does not answer for every name.
pub fn slots<Rb, const N: usize, const R: usize>(
    p: &Rb::Params,
) -> Result<Vec<f64>, ParamsFileError>
where
    Rb: ParallelRobot<f64, N, R>,
{
    let values: Vec<f64> = (0..Rb::PARAM_NAMES.len())
        .map_while(|slot| Rb::param(p, slot))
        .collect();
    if values.len() != Rb::PARAM_NAMES.len() {
        return Err(ParamsFileError::SlotCount {
            names: Rb::PARAM_NAMES.len(),
            values: values.len(),
        });
    }
    Ok(values)
}

/// `Rb`'s parameters with slot values `values` (in `PARAM_NAMES` order), starting from the
/// nominal ones so that anything outside the slots keeps its model value.
///
/// # Errors
/// [`ParamsFileError::SlotCount`] when `values` does not have one value per slot, or the
/// robot refuses a slot.
pub fn params_from_slots<Rb, const N: usize, const R: usize>(
    values: &[f64],
) -> Result<Rb::Params, ParamsFileError>
where
    Rb: ParallelRobot<f64, N, R>,
{
    let mut p = Rb::nominal();
    let all_set = values.len() == Rb::PARAM_NAMES.len()
        && values
            .iter()
            .enumerate()
            .all(|(slot, &v)| Rb::set_param(&mut p, slot, v));
    if !all_set {
        return Err(ParamsFileError::SlotCount {
            names: Rb::PARAM_NAMES.len(),
            values: values.len(),
        });
    }
    Ok(p)
}

/// The file text for `p`, parameters of robot `Rb`; `comment` as in [`format_slots`].
///
/// # Errors
/// As [`format_slots`] and [`slots`].
pub fn to_toml<Rb, const N: usize, const R: usize>(
    p: &Rb::Params,
    comment: &str,
) -> Result<String, ParamsFileError>
where
    Rb: ParallelRobot<f64, N, R>,
{
    format_slots(Rb::NAME, Rb::PARAM_NAMES, &slots::<Rb, N, R>(p)?, comment)
}

/// `Rb`'s parameters from file text.
///
/// # Errors
/// As [`parse_slots`].
pub fn from_toml<Rb, const N: usize, const R: usize>(
    text: &str,
) -> Result<Rb::Params, ParamsFileError>
where
    Rb: ParallelRobot<f64, N, R>,
{
    params_from_slots::<Rb, N, R>(&parse_slots(text, Rb::NAME, Rb::PARAM_NAMES)?)
}

/// [`from_toml`] on the file at `path`.
///
/// # Errors
/// [`ParamsFileError::Io`] when it cannot be read, then as [`from_toml`].
pub fn load<Rb, const N: usize, const R: usize>(path: &Path) -> Result<Rb::Params, ParamsFileError>
where
    Rb: ParallelRobot<f64, N, R>,
{
    let text = std::fs::read_to_string(path).map_err(|e| ParamsFileError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    from_toml::<Rb, N, R>(&text)
}

/// [`to_toml`] written to `path` (nothing is written when formatting fails).
///
/// # Errors
/// As [`to_toml`], then [`ParamsFileError::Io`].
pub fn save<Rb, const N: usize, const R: usize>(
    p: &Rb::Params,
    path: &Path,
    comment: &str,
) -> Result<(), ParamsFileError>
where
    Rb: ParallelRobot<f64, N, R>,
{
    let text = to_toml::<Rb, N, R>(p, comment)?;
    std::fs::write(path, text).map_err(|e| ParamsFileError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const NAMES: [&str; 3] = ["l[1]", "l[2]", "h"];

    fn parse(text: &str) -> Result<Vec<f64>, ParamsFileError> {
        parse_slots(text, "toy", &NAMES)
    }

    #[test]
    fn written_file_reads_back() {
        let text = format_slots("toy", &NAMES, &[0.3001, -2.5e-7, 60.0], "made by a test")
            .expect("finite values");
        assert!(
            text.starts_with("# made by a test\nrobot = \"toy\"\n"),
            "{text}"
        );
        assert!(text.contains("\"l[1]\" = 0.3001\n") && text.contains("\nh = 60.0\n"));
        assert_eq!(parse(&text), Ok(vec![0.3001, -2.5e-7, 60.0]));
    }

    #[test]
    fn point_coordinates_are_quoted_keys() {
        let names = ["c.x", "b[1].z", "h"];
        let text = format_slots("toy", &names, &[1.0, -0.5, 2.0], "").expect("finite values");
        assert!(
            text.contains("\n\"c.x\" = 1.0\n\"b[1].z\" = -0.5\nh = 2.0\n"),
            "{text}"
        );
        assert_eq!(parse_slots(&text, "toy", &names), Ok(vec![1.0, -0.5, 2.0]));
    }

    #[test]
    fn quoted_and_bare_keys_integers_and_no_robot_line() {
        let text = "[params]\n\"h\" = 1\n'l[2]' = 2.0\n\"l[1]\" = 3e-3\n";
        assert_eq!(parse(text), Ok(vec![3e-3, 2.0, 1.0]));
    }

    #[test]
    fn errors_name_the_key_and_its_line() {
        let unknown = "robot = \"toy\"\n[params]\n\"l[1]\" = 1.0\n\"l[3]\" = 1.0\n";
        assert!(matches!(parse(unknown),
            Err(ParamsFileError::Unknown { key, line: 4, .. }) if key == "l[3]"));
        let missing = "[params]\n\"l[1]\" = 1.0\nh = 2.0\n";
        assert_eq!(
            parse(missing),
            Err(ParamsFileError::Missing { key: "l[2]".into() })
        );
        let duplicate = "[params]\n\"l[1]\" = 1.0\n\"l[2]\" = 1.0\nh = 1.0\n\"l[1]\" = 2.0\n";
        assert_eq!(
            parse(duplicate),
            Err(ParamsFileError::Duplicate {
                key: "l[1]".into(),
                line: 5
            })
        );
        let nan = "[params]\n\"l[1]\" = 1.0\n\"l[2]\" = nan\nh = 1.0\n";
        assert_eq!(
            parse(nan),
            Err(ParamsFileError::NonFinite {
                key: "l[2]".into(),
                line: Some(3)
            })
        );
        let inf = "[params]\n\"l[1]\" = -inf\n\"l[2]\" = 1.0\nh = 1.0\n";
        assert!(matches!(
            parse(inf),
            Err(ParamsFileError::NonFinite { line: Some(2), .. })
        ));
        let text = "[params]\n\"l[1]\" = 1.0\n\"l[2]\" = \"a\"\nh = 1.0\n";
        assert_eq!(
            parse(text),
            Err(ParamsFileError::NotANumber {
                key: "l[2]".into(),
                line: 3
            })
        );
        let other = "\nrobot = \"delta\"\n[params]\n";
        assert!(matches!(
            parse(other),
            Err(ParamsFileError::WrongRobot { line: 2, .. })
        ));
        assert_eq!(
            parse("robot = \"toy\"\n"),
            Err(ParamsFileError::NoParamsTable)
        );
        let broken = "[params]\n\"l[1]\" = 1.0\nh = = 2\n";
        assert!(matches!(
            parse(broken),
            Err(ParamsFileError::Syntax { line: Some(3), .. })
        ));
        let stray = "colour = \"red\"\n[params]\n";
        assert!(matches!(
            parse(stray),
            Err(ParamsFileError::Syntax { line: Some(1), .. })
        ));
    }

    #[test]
    fn writer_refuses_what_it_cannot_read_back() {
        assert!(matches!(
            format_slots("toy", &NAMES, &[1.0, f64::NAN, 1.0], ""),
            Err(ParamsFileError::NonFinite { key, line: None }) if key == "l[2]"
        ));
        assert_eq!(
            format_slots("toy", &NAMES, &[1.0], ""),
            Err(ParamsFileError::SlotCount {
                names: 3,
                values: 1
            })
        );
    }

    #[test]
    fn odd_keys_are_escaped() {
        assert_eq!(toml_key("h"), "h");
        assert_eq!(toml_key("l[1]"), "\"l[1]\"");
        assert_eq!(toml_key("a\"b"), "\"a\\\"b\"");
        let names = ["a\"b", "c\\d"];
        let text = format_slots("toy", &names, &[1.0, 2.0], "").expect("finite");
        assert_eq!(parse_slots(&text, "toy", &names), Ok(vec![1.0, 2.0]));
    }
}
