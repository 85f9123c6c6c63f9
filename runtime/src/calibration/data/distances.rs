//! Distances between observations from CSV text: one row per measured distance.
//!
//! ```text
//! # calipers across the printed hexagon (m)
//! a,b,distance,sigma
//! p1,p4,0.12003,2e-5
//! p2,p5,0.11998,
//! ```
//!
//! - `a`, `b`: the ids of two observations of the data file (its `id` column, or its 1-based
//!   data row numbers without one);
//! - `distance`: between their tool positions (m), over the pose's translation coordinates;
//! - `sigma` (optional column, empty field allowed): its standard deviation (m); default
//!   [`CalibrationConfig::distance_sigma`](crate::calibration::CalibrationConfig::distance_sigma).

use super::{DataError, DataErrorKind, Row, error, number, records};
use crate::calibration::observation::Distance;

/// The columns of a distances file.
const COLUMNS: [&str; 4] = ["a", "b", "distance", "sigma"];

/// One distance row: its 1-based line and the distance (observation indices into `rows`).
#[derive(Clone, Debug, PartialEq)]
pub struct DistanceRow {
    /// 1-based line of the file.
    pub line: usize,
    /// The distance.
    pub distance: Distance,
}

/// Distances from CSV `text`, naming the observations of `rows` (see the [module
/// docs](self)).
///
/// # Errors
/// The first problem found, as a [`DataError`] with its line and column: a missing or unknown
/// column, an id no row has, the same observation twice, a negative or non-numeric value.
pub fn read_distances(text: &str, rows: &[Row]) -> Result<Vec<DistanceRow>, DataError> {
    let mut records = records(text);
    let Some(first) = records.next() else {
        return Err(error(1, None, DataErrorKind::EmptyFile));
    };
    let (header_line, header) = first?;
    if header.len() == 1 && header.get(0).is_some_and(|h| h.contains(';')) {
        return Err(error(header_line, None, DataErrorKind::Semicolons));
    }
    let mut at = [None; 4];
    for (k, name) in header.iter().enumerate() {
        let Some(c) = COLUMNS.iter().position(|n| *n == name) else {
            return Err(error(
                header_line,
                Some(name),
                DataErrorKind::UnknownColumn {
                    known: COLUMNS.iter().map(|s| s.to_string()).collect(),
                },
            ));
        };
        if let Some(first) = at[c] {
            return Err(error(
                header_line,
                Some(name),
                DataErrorKind::DuplicateColumn { first: first + 1 },
            ));
        }
        at[c] = Some(k);
    }
    for c in 0..3 {
        if at[c].is_none() {
            return Err(error(
                header_line,
                Some(COLUMNS[c]),
                DataErrorKind::MissingColumn,
            ));
        }
    }
    let mut out = Vec::new();
    for record in records {
        let (line, row) = record?;
        if row.len() != header.len() {
            return Err(error(
                line,
                None,
                DataErrorKind::FieldCount {
                    expected: header.len(),
                    found: row.len(),
                },
            ));
        }
        let field = |c: usize| at[c].and_then(|k| row.get(k)).unwrap_or("");
        let observation = |c: usize| {
            let id = field(c);
            rows.iter().position(|r| r.id == id).ok_or_else(|| {
                error(
                    line,
                    Some(COLUMNS[c]),
                    DataErrorKind::UnknownObservation { id: id.to_owned() },
                )
            })
        };
        let (a, b) = (observation(0)?, observation(1)?);
        if a == b {
            return Err(error(line, Some("b"), DataErrorKind::SameObservation));
        }
        let Some(value) = number(line, "distance", field(2))? else {
            return Err(error(line, Some("distance"), DataErrorKind::MissingValue));
        };
        if value < 0.0 {
            return Err(error(
                line,
                Some("distance"),
                DataErrorKind::NegativeDistance { value },
            ));
        }
        let sigma = number(line, "sigma", field(3))?;
        if let Some(s) = sigma
            && s <= 0.0
        {
            return Err(error(
                line,
                Some("sigma"),
                DataErrorKind::BadSigma { value: s },
            ));
        }
        out.push(DistanceRow {
            line,
            distance: Distance { a, b, value, sigma },
        });
    }
    if out.is_empty() {
        return Err(error(header_line, None, DataErrorKind::NoDataRows));
    }
    Ok(out)
}

/// CSV text for `distances` between the observations `ids` (indices into it) that
/// [`read_distances`] reads back exactly; `comment` lines first, prefixed by `# `.
pub fn write_distances(distances: &[Distance], ids: &[String], comment: &str) -> String {
    use core::fmt::Write as _;
    let mut out = String::new();
    for line in comment.lines() {
        let _ = writeln!(out, "# {line}");
    }
    let mut csv = csv::Writer::from_writer(Vec::new());
    let _ = csv.write_record(COLUMNS);
    for d in distances {
        let id = |o: usize| ids.get(o).cloned().unwrap_or_default();
        let sigma = d.sigma.map(|s| format!("{s:?}")).unwrap_or_default();
        let _ = csv.write_record([id(d.a), id(d.b), format!("{:?}", d.value), sigma]);
    }
    out.push_str(&String::from_utf8_lossy(
        &csv.into_inner().unwrap_or_default(),
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::data::{Columns, read_rows};

    fn rows(text: &str) -> Vec<Row> {
        let columns = Columns {
            joints: vec!["q1".into(), "q2".into()],
            pose: vec!["x".into(), "y".into()],
            sensors: Vec::new(),
        };
        read_rows(text, &columns).expect("valid data")
    }

    #[test]
    fn ids_come_from_the_id_column_or_the_row_number() {
        let named = rows("id,q1,q2\np1,0,0\np2,1,1\n");
        let text = "a,b,distance,sigma\np1,p2,0.1,\np2,p1,0.2,1e-5\n";
        let d = read_distances(text, &named).expect("valid");
        assert_eq!(
            (d[0].distance.a, d[0].distance.b, d[0].distance.sigma),
            (0, 1, None)
        );
        assert_eq!((d[1].line, d[1].distance.sigma), (3, Some(1e-5)));
        let numbered = rows("q1,q2\n0,0\n1,1\n");
        let d = read_distances("a,b,distance\n2,1,0.5\n", &numbered).expect("valid");
        assert_eq!((d[0].distance.a, d[0].distance.b), (1, 0));
        let ids: Vec<String> = named.iter().map(|r| r.id.clone()).collect();
        let back = write_distances(&[d[0].distance], &ids, "c");
        assert_eq!(
            read_distances(&back, &named).expect("round trip")[0].distance,
            d[0].distance
        );
    }

    #[test]
    fn bad_rows_name_their_line_and_column() {
        let named = rows("id,q1,q2\np1,0,0\np2,1,1\n");
        let fails = |text: &str| read_distances(text, &named).expect_err("invalid");
        let e = fails("a,b,distance\np1,p3,0.1\n");
        assert_eq!((e.line, e.column.as_deref()), (2, Some("b")));
        assert_eq!(
            e.kind,
            DataErrorKind::UnknownObservation { id: "p3".into() }
        );
        assert!(e.to_string().contains("no observation has id `p3`"), "{e}");
        assert_eq!(
            fails("a,b,distance\np1,p1,0.1\n").kind,
            DataErrorKind::SameObservation
        );
        assert_eq!(
            fails("a,b,distance\np1,p2,-0.1\n").kind,
            DataErrorKind::NegativeDistance { value: -0.1 }
        );
        assert_eq!(
            fails("a,distance\np1,0.1\n").kind,
            DataErrorKind::MissingColumn
        );
        assert_eq!(
            fails("a;b;distance\np1;p2;0.1\n").kind,
            DataErrorKind::Semicolons
        );
        let e = rows_error("id,q1,q2\np1,0,0\np1,1,1\n");
        assert_eq!(
            (e.line, e.kind),
            (
                3,
                DataErrorKind::DuplicateId {
                    id: "p1".into(),
                    first: 2
                }
            )
        );
        let e = rows_error("q1;q2\n0;0\n");
        assert_eq!(e.kind, DataErrorKind::Semicolons);
        assert!(e.to_string().contains("separated by commas"), "{e}");
    }

    fn rows_error(text: &str) -> DataError {
        let columns = Columns {
            joints: vec!["q1".into(), "q2".into()],
            pose: Vec::new(),
            sensors: Vec::new(),
        };
        read_rows(text, &columns).expect_err("invalid")
    }
}
