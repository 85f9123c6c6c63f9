//! Calibration measurements from CSV text: one row per calibration pose.
//!
//! # Format
//!
//! ```text
//! # seed 7: comment lines start with '#'; blank lines are skipped
//! q1,q2,q3,q4,x,y,z,theta
//! 0.6435,0.5820,0.7203,0.6911,0.05,-0.02,-0.41,0.26
//! ```
//!
//! - The header names each column by the model's names: every joint (`JOINT_NAMES`, all
//!   required), any subset of the pose coordinates (`POSE_NAMES`) and of the sensors, in any
//!   order.
//! - A column `sigma_NAME` gives the standard deviation of column `NAME` (a pose coordinate or
//!   a sensor) row by row; without it, or where its field is empty, the default of its kind
//!   applies (see [`Measured`]).
//! - Values in SI units (m, rad; joints in rad or m; readings in reading units), as everywhere
//!   in the API. Fields are trimmed and may be quoted (RFC 4180, read by the `csv` crate).
//! - An empty pose or sensor field means "not measured at this pose"; joint fields are
//!   always required.
//! - An optional column `id` names each observation (for the distances file, see
//!   [`distances`]); without it, an observation's id is its 1-based data row number.
//! - Fields are separated by commas; a header written with `;` (a spreadsheet's export in
//!   some locales) is named as such.
//!
//! Every error carries the 1-based line and, where there is one, the column name.

use core::fmt;
use std::fmt::Write as _;

use super::model::CalibrationModel;
use super::observation::{Measured, Observation};

pub mod distances;

/// Prefix of a standard-deviation column: `sigma_x` is the sigma of column `x`.
pub const SIGMA_PREFIX: &str = "sigma_";

/// The column that names observations.
pub const ID_COLUMN: &str = "id";

/// The column names a data file may use, from the model.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Columns {
    /// Joint names (`N`), all required.
    pub joints: Vec<String>,
    /// Pose coordinate names (`N`).
    pub pose: Vec<String>,
    /// Sensor names (`R`).
    pub sensors: Vec<String>,
}

impl Columns {
    /// The names of `model`.
    pub fn of(model: &dyn CalibrationModel) -> Self {
        Self {
            joints: model.joint_names(),
            pose: model.pose_names(),
            sensors: model.sensors().into_iter().map(|s| s.name).collect(),
        }
    }

    /// Every name a header may hold, in model order (joints, pose, sensors, sigmas, then id).
    fn all(&self) -> Vec<String> {
        let measured = self.pose.iter().chain(&self.sensors);
        self.joints
            .iter()
            .chain(measured.clone())
            .cloned()
            .chain(measured.map(|n| format!("{SIGMA_PREFIX}{n}")))
            .chain(core::iter::once(ID_COLUMN.to_owned()))
            .collect()
    }
}

/// What is wrong with a data file.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum DataErrorKind {
    /// No header line (the file is empty or holds only comments).
    EmptyFile,
    /// A header but no data row.
    NoDataRows,
    /// A header name the model does not have.
    UnknownColumn {
        /// The names the model accepts.
        known: Vec<String>,
    },
    /// A header name given twice.
    DuplicateColumn {
        /// 1-based position of its first occurrence.
        first: usize,
    },
    /// An empty header name.
    EmptyColumnName {
        /// 1-based position in the header.
        position: usize,
    },
    /// A joint with no column: motors are measured at every pose.
    MissingJointColumn,
    /// `sigma_NAME` without a column `NAME`.
    SigmaWithoutColumn,
    /// A row with another number of fields than the header.
    FieldCount {
        /// Header fields.
        expected: usize,
        /// Row fields.
        found: usize,
    },
    /// A field that is not a number.
    NotANumber {
        /// The field as written.
        text: String,
    },
    /// NaN or infinity.
    NonFinite,
    /// An empty joint field.
    MissingJointValue,
    /// A sigma that is not positive.
    BadSigma {
        /// The value.
        value: f64,
    },
    /// A sigma given where its value is not measured.
    SigmaWithoutValue,
    /// The header is one field holding semicolons: the file is separated by `;`.
    Semicolons,
    /// A required column of the distances file is missing.
    MissingColumn,
    /// A required field of the distances file is empty.
    MissingValue,
    /// Two observations with the same id.
    DuplicateId {
        /// The id.
        id: String,
        /// 1-based line of its first use.
        first: usize,
    },
    /// A distance row names an observation id that no data row has.
    UnknownObservation {
        /// The id given.
        id: String,
    },
    /// A distance row names the same observation twice.
    SameObservation,
    /// A negative distance.
    NegativeDistance {
        /// The value.
        value: f64,
    },
    /// Text the CSV reader rejects (not expected: the input is UTF-8 and rows may have any
    /// length, which [`FieldCount`](Self::FieldCount) checks; kept so no reader error is lost).
    Malformed {
        /// The reader's message.
        message: String,
    },
}

/// A data-file error at `line` (1-based), in column `column` when there is one.
#[derive(Clone, Debug, PartialEq)]
pub struct DataError {
    /// 1-based line of the file.
    pub line: usize,
    /// Column name, when the error belongs to one.
    pub column: Option<String>,
    /// What is wrong.
    pub kind: DataErrorKind,
}

impl fmt::Display for DataError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}", self.line)?;
        if let Some(c) = &self.column {
            write!(f, ", column `{c}`")?;
        }
        f.write_str(": ")?;
        match &self.kind {
            DataErrorKind::EmptyFile => f.write_str("the file is empty (a header line is needed)"),
            DataErrorKind::NoDataRows => f.write_str("no data rows after the header"),
            DataErrorKind::UnknownColumn { known } => {
                write!(f, "unknown column name (known: {})", known.join(", "))
            }
            DataErrorKind::DuplicateColumn { first } => {
                write!(f, "column given twice (first as column {first})")
            }
            DataErrorKind::EmptyColumnName { position } => {
                write!(f, "header field {position} is empty")
            }
            DataErrorKind::MissingJointColumn => {
                f.write_str("no column for this joint (every joint is required)")
            }
            DataErrorKind::SigmaWithoutColumn => {
                f.write_str("a sigma column without the column it belongs to")
            }
            DataErrorKind::FieldCount { expected, found } => {
                write!(f, "{found} fields, the header has {expected}")
            }
            DataErrorKind::NotANumber { text } => write!(f, "`{text}` is not a number"),
            DataErrorKind::NonFinite => f.write_str("non-finite value (NaN or infinity)"),
            DataErrorKind::MissingJointValue => f.write_str("empty joint value"),
            DataErrorKind::BadSigma { value } => {
                write!(f, "standard deviation must be positive, got {value}")
            }
            DataErrorKind::SigmaWithoutValue => f.write_str("a sigma for a value not measured"),
            DataErrorKind::Semicolons => f.write_str(
                "the header is one field with `;` in it: fields must be separated by commas \
                 (hint: a spreadsheet exported with `;`; write it with `,`, and `.` as the \
                 decimal point, e.g. `tr ';' ','` if no field holds a decimal comma)",
            ),
            DataErrorKind::DuplicateId { id, first } => {
                write!(
                    f,
                    "observation id `{id}` given twice (first on line {first})"
                )
            }
            DataErrorKind::UnknownObservation { id } => write!(
                f,
                "no observation has id `{id}` (ids are the data file's `id` column, or its 1-based row numbers without one)"
            ),
            DataErrorKind::MissingColumn => f.write_str("this column is required"),
            DataErrorKind::MissingValue => f.write_str("empty field (a value is required)"),
            DataErrorKind::SameObservation => {
                f.write_str("a distance between an observation and itself")
            }
            DataErrorKind::NegativeDistance { value } => {
                write!(f, "a distance must not be negative, got {value}")
            }
            DataErrorKind::Malformed { message } => write!(f, "malformed CSV: {message}"),
        }
    }
}

impl std::error::Error for DataError {}

/// What a header column holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Target {
    Id,
    Joint(usize),
    Pose(usize),
    Sensor(usize),
    PoseSigma(usize),
    SensorSigma(usize),
}

pub(crate) fn error(line: usize, column: Option<&str>, kind: DataErrorKind) -> DataError {
    DataError {
        line,
        column: column.map(str::to_owned),
        kind,
    }
}

/// The records that hold data (not blank, not comments), with their 1-based lines. Comment
/// lines start with `#`, after any blanks.
pub(crate) fn records(
    text: &str,
) -> impl Iterator<Item = Result<(usize, csv::StringRecord), DataError>> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let line = move |p: Option<&csv::Position>| p.map_or(1, |p| record_line(text, p));
    reader
        .into_records()
        .filter_map(move |record| match record {
            Ok(r) if r.get(0).is_some_and(|f| f.starts_with('#')) => None,
            Ok(r) if r.iter().all(str::is_empty) && r.len() <= 1 => None,
            Ok(r) => Some(Ok((line(r.position()), r))),
            Err(e) => Some(Err(error(
                e.position().map_or(1, |p| p.line() as usize),
                None,
                DataErrorKind::Malformed {
                    message: e.to_string(),
                },
            ))),
        })
}

/// The 1-based line where the record read from `p` starts: the reader's position is where it
/// began reading, before the empty and comment lines it skipped.
fn record_line(text: &str, p: &csv::Position) -> usize {
    let rest = usize::try_from(p.byte())
        .ok()
        .and_then(|b| text.get(b..))
        .unwrap_or("");
    let skipped = rest
        .split_inclusive('\n')
        .take_while(|l| l.trim_end_matches(['\r', '\n']).is_empty() || l.starts_with('#'))
        .count();
    p.line() as usize + skipped
}

fn parse_header(
    line: usize,
    header: &csv::StringRecord,
    columns: &Columns,
) -> Result<Vec<Target>, DataError> {
    let position = |names: &[String], n: &str| names.iter().position(|m| m == n);
    if header.len() == 1 && header.get(0).is_some_and(|h| h.contains(';')) {
        return Err(error(line, None, DataErrorKind::Semicolons));
    }
    let mut targets = Vec::new();
    let mut names: Vec<&str> = Vec::new();
    for (k, name) in header.iter().enumerate() {
        if name.is_empty() {
            return Err(error(
                line,
                None,
                DataErrorKind::EmptyColumnName { position: k + 1 },
            ));
        }
        if let Some(first) = names.iter().position(|n| *n == name) {
            return Err(error(
                line,
                Some(name),
                DataErrorKind::DuplicateColumn { first: first + 1 },
            ));
        }
        let sigma_of = name.strip_prefix(SIGMA_PREFIX);
        let target = if name == ID_COLUMN {
            Target::Id
        } else if let Some(j) = position(&columns.joints, name) {
            Target::Joint(j)
        } else if let Some(j) = position(&columns.pose, name) {
            Target::Pose(j)
        } else if let Some(s) = position(&columns.sensors, name) {
            Target::Sensor(s)
        } else if let Some(j) = sigma_of.and_then(|n| position(&columns.pose, n)) {
            Target::PoseSigma(j)
        } else if let Some(s) = sigma_of.and_then(|n| position(&columns.sensors, n)) {
            Target::SensorSigma(s)
        } else {
            return Err(error(
                line,
                Some(name),
                DataErrorKind::UnknownColumn {
                    known: columns.all(),
                },
            ));
        };
        names.push(name);
        targets.push(target);
    }
    for (j, joint) in columns.joints.iter().enumerate() {
        if !targets.contains(&Target::Joint(j)) {
            return Err(error(line, Some(joint), DataErrorKind::MissingJointColumn));
        }
    }
    for (target, name) in targets.iter().zip(&names) {
        let has_value = match *target {
            Target::PoseSigma(j) => targets.contains(&Target::Pose(j)),
            Target::SensorSigma(s) => targets.contains(&Target::Sensor(s)),
            _ => true,
        };
        if !has_value {
            return Err(error(line, Some(name), DataErrorKind::SigmaWithoutColumn));
        }
    }
    Ok(targets)
}

/// The number in a field, `None` for an empty one.
pub(crate) fn number(line: usize, column: &str, field: &str) -> Result<Option<f64>, DataError> {
    if field.is_empty() {
        return Ok(None);
    }
    let v = field.parse::<f64>().map_err(|_| {
        error(
            line,
            Some(column),
            DataErrorKind::NotANumber {
                text: field.to_owned(),
            },
        )
    })?;
    if !v.is_finite() {
        return Err(error(line, Some(column), DataErrorKind::NonFinite));
    }
    Ok(Some(v))
}

/// One data row: its 1-based line in the file and what it holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// 1-based line of the file.
    pub line: usize,
    /// Its id: the `id` column, or the 1-based data row number without one.
    pub id: String,
    /// The row's measurements.
    pub observation: Observation,
}

/// Observations from CSV `text` with the column names of `columns` (see the [module
/// docs](self) for the format), one per data row, in file order.
///
/// # Errors
/// The first problem found, scanning the file from the top, as a [`DataError`] with its line
/// and column.
pub fn read_observations(text: &str, columns: &Columns) -> Result<Vec<Observation>, DataError> {
    Ok(read_rows(text, columns)?
        .into_iter()
        .map(|r| r.observation)
        .collect())
}

/// As [`read_observations`], with each row's line number (to report a later problem with an
/// observation, e.g. an unreachable pose, at its line).
///
/// # Errors
/// As [`read_observations`].
pub fn read_rows(text: &str, columns: &Columns) -> Result<Vec<Row>, DataError> {
    let mut records = records(text);
    let Some(first) = records.next() else {
        return Err(error(1, None, DataErrorKind::EmptyFile));
    };
    let (header_line, header) = first?;
    let targets = parse_header(header_line, &header, columns)?;
    let names: Vec<&str> = header.iter().collect();
    let (n, r) = (columns.pose.len(), columns.sensors.len());
    let mut observations = Vec::new();
    for record in records {
        let (line, row) = record?;
        let fields: Vec<&str> = row.iter().collect();
        if fields.len() != targets.len() {
            return Err(error(
                line,
                None,
                DataErrorKind::FieldCount {
                    expected: targets.len(),
                    found: fields.len(),
                },
            ));
        }
        let mut q = vec![f64::NAN; columns.joints.len()];
        let mut obs = Observation::motors(Vec::new(), n, r);
        let mut pose_sigma: Vec<Option<(f64, &str)>> = vec![None; n];
        let mut sensor_sigma: Vec<Option<(f64, &str)>> = vec![None; r];
        let mut id = (observations.len() + 1).to_string();
        for ((target, name), field) in targets.iter().zip(&names).zip(&fields) {
            if *target == Target::Id {
                if field.is_empty() {
                    continue;
                }
                if let Some(first) = observations.iter().find(|o: &&Row| o.id == *field) {
                    return Err(error(
                        line,
                        Some(name),
                        DataErrorKind::DuplicateId {
                            id: (*field).to_owned(),
                            first: first.line,
                        },
                    ));
                }
                id = (*field).to_owned();
                continue;
            }
            let value = number(line, name, field)?;
            match (*target, value) {
                (Target::Id, _) => {}
                (Target::Joint(_), None) => {
                    return Err(error(line, Some(name), DataErrorKind::MissingJointValue));
                }
                (_, None) => {}
                (Target::Joint(j), Some(v)) => set(&mut q, j, v),
                (Target::Pose(j), Some(v)) => set(&mut obs.pose, j, Some(Measured::new(v))),
                (Target::Sensor(s), Some(v)) => {
                    set(&mut obs.readings, s, Some(Measured::new(v)));
                }
                (Target::PoseSigma(_) | Target::SensorSigma(_), Some(v)) if v <= 0.0 => {
                    return Err(error(
                        line,
                        Some(name),
                        DataErrorKind::BadSigma { value: v },
                    ));
                }
                (Target::PoseSigma(j), Some(v)) => set(&mut pose_sigma, j, Some((v, *name))),
                (Target::SensorSigma(s), Some(v)) => {
                    set(&mut sensor_sigma, s, Some((v, *name)));
                }
            }
        }
        attach_sigmas(line, &mut obs.pose, &pose_sigma)?;
        attach_sigmas(line, &mut obs.readings, &sensor_sigma)?;
        obs.q = q;
        observations.push(Row {
            line,
            id,
            observation: obs,
        });
    }
    if observations.is_empty() {
        return Err(error(header_line, None, DataErrorKind::NoDataRows));
    }
    Ok(observations)
}

/// `v[i] = value` when `i` is in range (it always is: targets come from the same columns).
fn set<T>(v: &mut [T], i: usize, value: T) {
    if let Some(slot) = v.get_mut(i) {
        *slot = value;
    }
}

fn attach_sigmas(
    line: usize,
    measured: &mut [Option<Measured>],
    sigmas: &[Option<(f64, &str)>],
) -> Result<(), DataError> {
    for (m, s) in measured.iter_mut().zip(sigmas) {
        match (m, s) {
            (Some(m), Some((sigma, _))) => m.sigma = Some(*sigma),
            (None, Some((_, name))) => {
                return Err(error(line, Some(name), DataErrorKind::SigmaWithoutValue));
            }
            _ => {}
        }
    }
    Ok(())
}

/// Whether entry `i` of the `values` of some observation is measured (with an explicit sigma
/// when `sigma`).
fn measured_somewhere(
    observations: &[Observation],
    values: fn(&Observation) -> &[Option<Measured>],
    i: usize,
    sigma: bool,
) -> bool {
    observations.iter().any(|o| {
        values(o)
            .get(i)
            .copied()
            .flatten()
            .is_some_and(|m| !sigma || m.sigma.is_some())
    })
}

/// [`read_observations`] with the column names of `model`.
///
/// # Errors
/// As [`read_observations`].
pub fn read_for_model(
    model: &dyn CalibrationModel,
    text: &str,
) -> Result<Vec<Observation>, DataError> {
    read_observations(text, &Columns::of(model))
}

/// CSV text for `observations` that [`read_observations`] reads back exactly (values in
/// Rust's shortest round-trip form). Columns: every joint, then each pose coordinate and
/// sensor measured in some observation, then a `sigma_NAME` column for each that has an
/// explicit sigma somewhere. `comment` lines (may be empty) go first, prefixed by `# `.
/// Entries past the columns' lengths are ignored.
pub fn write_observations(
    columns: &Columns,
    observations: &[Observation],
    comment: &str,
) -> String {
    let pose_used = |j: usize, sigma: bool| measured_somewhere(observations, |o| &o.pose, j, sigma);
    let sensor_used =
        |s: usize, sigma: bool| measured_somewhere(observations, |o| &o.readings, s, sigma);
    let mut header: Vec<String> = columns.joints.clone();
    let mut targets: Vec<Target> = (0..columns.joints.len()).map(Target::Joint).collect();
    for (j, name) in columns.pose.iter().enumerate() {
        if pose_used(j, false) {
            header.push(name.clone());
            targets.push(Target::Pose(j));
        }
    }
    for (s, name) in columns.sensors.iter().enumerate() {
        if sensor_used(s, false) {
            header.push(name.clone());
            targets.push(Target::Sensor(s));
        }
    }
    for (j, name) in columns.pose.iter().enumerate() {
        if pose_used(j, true) {
            header.push(format!("{SIGMA_PREFIX}{name}"));
            targets.push(Target::PoseSigma(j));
        }
    }
    for (s, name) in columns.sensors.iter().enumerate() {
        if sensor_used(s, true) {
            header.push(format!("{SIGMA_PREFIX}{name}"));
            targets.push(Target::SensorSigma(s));
        }
    }
    let mut out = String::new();
    for line in comment.lines() {
        let _ = writeln!(out, "# {line}");
    }
    // Writing to memory cannot fail (as `writeln!` to a String above).
    let mut csv = csv::Writer::from_writer(Vec::new());
    let _ = csv.write_record(&header);
    for o in observations {
        let fields: Vec<String> = targets
            .iter()
            .map(|t| {
                let pose = |j: usize| o.pose.get(j).copied().flatten();
                let reading = |s: usize| o.readings.get(s).copied().flatten();
                let value = match *t {
                    Target::Id => None,
                    Target::Joint(j) => o.q.get(j).copied(),
                    Target::Pose(j) => pose(j).map(|m| m.value),
                    Target::Sensor(s) => reading(s).map(|m| m.value),
                    Target::PoseSigma(j) => pose(j).and_then(|m| m.sigma),
                    Target::SensorSigma(s) => reading(s).and_then(|m| m.sigma),
                };
                value.map(|v| format!("{v:?}")).unwrap_or_default()
            })
            .collect();
        let _ = csv.write_record(&fields);
    }
    out.push_str(&String::from_utf8_lossy(
        &csv.into_inner().unwrap_or_default(),
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn h4_columns() -> Columns {
        let s = |v: &[&str]| v.iter().map(|n| (*n).to_owned()).collect::<Vec<_>>();
        Columns {
            joints: s(&["q1", "q2", "q3", "q4"]),
            pose: s(&["x", "y", "z", "theta"]),
            sensors: s(&["gripper"]),
        }
    }

    fn read(text: &str) -> Result<Vec<Observation>, DataError> {
        read_observations(text, &h4_columns())
    }

    fn fails(text: &str) -> DataError {
        match read(text) {
            Ok(o) => panic!("accepted {o:?}"),
            Err(e) => e,
        }
    }

    #[test]
    fn the_plain_h4_header_reads() {
        let text = "# seed 7\nq1,q2,q3,q4,x,y,z,theta\n0.1,0.2,0.3,0.4,0.05,-0.02,-0.41,0.26\n\n\
                    0.1,0.2,0.3,0.4,0.0,0.0,-0.4,0.0\n";
        let obs = read(text).expect("valid");
        assert_eq!(obs.len(), 2);
        assert_eq!(obs[0].q, vec![0.1, 0.2, 0.3, 0.4]);
        assert_eq!(obs[0].pose[3], Some(Measured::new(0.26)));
        assert_eq!(obs[0].readings, vec![None]);
    }

    #[test]
    fn subsets_any_order_sigmas_and_empty_fields() {
        let text =
            "z, q4,q3,q2,q1, gripper,sigma_z,x\n-0.4,4,3,2,1,0.8,1e-5,\n-0.41,4,3,2,1,,,0.01\n";
        let obs = read(text).expect("valid");
        assert_eq!(obs[0].q, vec![1.0, 2.0, 3.0, 4.0]);
        assert_eq!(obs[0].pose[2], Some(Measured::with_sigma(-0.4, 1e-5)));
        assert_eq!(obs[0].pose[0], None);
        assert_eq!(obs[0].readings[0], Some(Measured::new(0.8)));
        assert_eq!(obs[1].pose[0], Some(Measured::new(0.01)));
        assert_eq!(obs[1].readings[0], None);
    }

    #[test]
    fn errors_carry_line_and_column() {
        let e = fails("q1,q2,q3,q4,x\n1,2,3,4,0.1\n1,2,NaN,4,0.1\n");
        assert_eq!((e.line, e.column.as_deref()), (3, Some("q3")));
        assert_eq!(e.kind, DataErrorKind::NonFinite);
        assert_eq!(
            e.to_string(),
            "line 3, column `q3`: non-finite value (NaN or infinity)"
        );
        let e = fails("q1,q2,q4,x\n1,2,4,0.1\n");
        assert_eq!((e.line, e.column.as_deref()), (1, Some("q3")));
        assert_eq!(e.kind, DataErrorKind::MissingJointColumn);
        let e = fails("#c\nq1,q2,q3,q4,x,x\n");
        assert_eq!((e.line, e.column.as_deref()), (2, Some("x")));
        assert_eq!(e.kind, DataErrorKind::DuplicateColumn { first: 5 });
        let e = fails("q1,q2,q3,q4,x\n1,2,3,4\n");
        assert_eq!(
            e.kind,
            DataErrorKind::FieldCount {
                expected: 5,
                found: 4
            }
        );
        assert_eq!(e.line, 2);
        let e = fails("q1,q2,q3,q4,w\n");
        assert_eq!(e.column.as_deref(), Some("w"));
        assert!(
            e.to_string()
                .contains("known: q1, q2, q3, q4, x, y, z, theta, gripper, sigma_x")
        );
        assert_eq!(fails("").kind, DataErrorKind::EmptyFile);
        assert_eq!(fails("# only a comment\n\n").kind, DataErrorKind::EmptyFile);
        let e = fails("\nq1,q2,q3,q4,x\n# nothing\n");
        assert_eq!((e.line, e.kind), (2, DataErrorKind::NoDataRows));
        let e = fails("q1,q2,q3,q4,x\n1,2,3,4,abc\n");
        assert_eq!(e.kind, DataErrorKind::NotANumber { text: "abc".into() });
        let e = fails("q1,q2,q3,q4,x\n1,,3,4,0\n");
        assert_eq!(
            (e.column.as_deref(), e.kind),
            (Some("q2"), DataErrorKind::MissingJointValue)
        );
        let e = fails("q1,q2,q3,q4,x,sigma_x\n1,2,3,4,0,-1\n");
        assert_eq!(e.kind, DataErrorKind::BadSigma { value: -1.0 });
        let e = fails("q1,q2,q3,q4,x,sigma_x\n1,2,3,4,,1e-5\n");
        assert_eq!(e.kind, DataErrorKind::SigmaWithoutValue);
        let e = fails("q1,q2,q3,q4,sigma_x\n");
        assert_eq!(e.kind, DataErrorKind::SigmaWithoutColumn);
        let e = fails("q1,q2,,q3,q4\n");
        assert_eq!(e.kind, DataErrorKind::EmptyColumnName { position: 3 });
        let e = fails("q1,q2,q3,q4,x\n1,2,3,4,inf\n");
        assert_eq!(e.kind, DataErrorKind::NonFinite);
        // Line numbers count comments, blank lines and the lines of a quoted field.
        let e = fails("# a\n\n  # b\nq1,q2,q3,q4,\"x\"\n\"1\",2,3,4,\"0.1\n\"\n \n1,2,3,4,y\n");
        assert_eq!((e.line, e.column.as_deref()), (8, Some("x")));
        assert_eq!(e.kind, DataErrorKind::NotANumber { text: "y".into() });
    }

    #[test]
    fn quoted_fields_and_crlf_read() {
        let obs = read("\u{feff}q1,q2,q3,\" q4 \",x\r\n1,2,3,\"4\",\"0.5\"\r\n").expect("valid");
        assert_eq!(obs[0].q, vec![1.0, 2.0, 3.0, 4.0]);
        assert_eq!(obs[0].pose[0], Some(Measured::new(0.5)));
    }

    #[test]
    fn written_data_reads_back_exactly() {
        let mut a = Observation::motors(vec![0.1, -0.2, 1.0 / 3.0, 4e-9], 4, 1);
        a.pose[0] = Some(Measured::with_sigma(0.012345678901234567, 2e-5));
        a.pose[3] = Some(Measured::new(-0.7));
        let mut b = Observation::motors(vec![1.0, 2.0, 3.0, 4.0], 4, 1);
        b.readings[0] = Some(Measured::new(1.25));
        b.pose[3] = Some(Measured::new(0.5));
        let observations = vec![a, b];
        let text = write_observations(&h4_columns(), &observations, "two poses\nseed 1");
        assert!(
            text.starts_with("# two poses\n# seed 1\nq1,q2,q3,q4,x,theta,gripper,sigma_x\n"),
            "{text}"
        );
        assert_eq!(read(&text), Ok(observations));
    }
}
