//! Output: CSV tables (through the `csv` crate), SVG figures and the markdown report, all in one
//! folder.

use crate::equilibrium::Law;
use crate::scenario::Run;
use crate::stats::{COLUMNS, PAPER_TABLE3, ROWS, Table3, mean_std};
use crate::svg::{FigureError, Panel, Series, figure};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Where the report goes, and what it holds so far.
#[derive(Debug)]
pub struct Report {
    /// Output folder.
    pub dir: PathBuf,
    /// The markdown text.
    pub markdown: String,
    /// Files written, relative to `dir`.
    pub files: Vec<String>,
}

/// A file of the report could not be written (or its folder created).
#[derive(Debug, thiserror::Error)]
#[error("cannot write the report: {0}")]
pub struct WriteError(#[from] pub std::io::Error);

impl Report {
    /// A report writing into `dir` (created if missing).
    pub fn new(dir: &Path) -> Result<Self, WriteError> {
        std::fs::create_dir_all(dir)?;
        Ok(Report {
            dir: dir.to_path_buf(),
            markdown: String::new(),
            files: Vec::new(),
        })
    }

    /// Write a file of the report.
    pub fn write(&mut self, name: &str, contents: &str) -> Result<(), WriteError> {
        std::fs::write(self.dir.join(name), contents)?;
        self.files.push(name.to_string());
        Ok(())
    }

    /// Append markdown.
    pub fn md(&mut self, text: &str) {
        self.markdown.push_str(text);
        if !text.ends_with('\n') {
            self.markdown.push('\n');
        }
    }

    /// Write `report.md`.
    pub fn finish(&mut self) -> Result<PathBuf, WriteError> {
        let md = self.markdown.clone();
        self.write("report.md", &md)?;
        Ok(self.dir.join("report.md"))
    }

    /// [`finish`](Self::finish), then say on standard output where the report is and how long
    /// the run since `started` took.
    pub fn finish_and_announce(&mut self, started: std::time::Instant) -> Result<(), WriteError> {
        let path = self.finish()?;
        println!(
            "report written to {} ({:.1} s)",
            path.display(),
            started.elapsed().as_secs_f64()
        );
        Ok(())
    }
}

/// A CSV table built in memory through the `csv` crate (a field with a comma, a quote or a
/// line break is quoted).
pub struct Csv(csv::Writer<Vec<u8>>);

impl Csv {
    /// A table whose first row is `header`.
    pub fn new(header: &[&str]) -> Self {
        let mut table = Csv(csv::Writer::from_writer(Vec::new()));
        table.row(header);
        table
    }

    /// Appends one row.
    pub fn row<I>(&mut self, fields: I)
    where
        I: IntoIterator,
        I::Item: AsRef<[u8]>,
    {
        // Writing to memory cannot fail (as `writeln!` to a String).
        let _ = self.0.write_record(fields);
    }

    /// The CSV text.
    pub fn finish(self) -> String {
        String::from_utf8_lossy(&self.0.into_inner().unwrap_or_default()).into_owned()
    }
}

/// Pose errors of a run in display units: (t s, x mm, y mm, z mm, theta deg).
fn display(run: &Run<4>) -> Vec<[f64; 5]> {
    run.t
        .iter()
        .zip(&run.error)
        .map(|(t, e)| [*t, e[0] * 1e3, e[1] * 1e3, e[2] * 1e3, e[3].to_degrees()])
        .collect()
}

/// The four error-versus-time panels of one case (like the paper's Figures 11-13).
///
/// # Errors
/// A failure of the drawing backend ([`figure`]).
pub fn run_figure(title: &str, run: &Run<4>) -> Result<String, FigureError> {
    let d = display(run);
    let pts = |k: usize| -> Vec<(f64, f64)> { d.iter().map(|r| (r[0], r[k])).collect() };
    let (px, py, pz, pt) = (pts(1), pts(2), pts(3), pts(4));
    let panels = vec![
        Panel {
            title: "error on x",
            x_label: "time (s)",
            y_label: "x error (mm)",
            series: vec![Series {
                label: "x",
                points: &px,
            }],
        },
        Panel {
            title: "error on y",
            x_label: "time (s)",
            y_label: "y error (mm)",
            series: vec![Series {
                label: "y",
                points: &py,
            }],
        },
        Panel {
            title: "error on z",
            x_label: "time (s)",
            y_label: "z error (mm)",
            series: vec![Series {
                label: "z",
                points: &pz,
            }],
        },
        Panel {
            title: "error on theta",
            x_label: "time (s)",
            y_label: "theta error (deg)",
            series: vec![Series {
                label: "theta",
                points: &pt,
            }],
        },
    ];
    figure(title, &panels, 2)
}

/// CSV of a run: `t_s,ex_mm,ey_mm,ez_mm,etheta_deg`.
pub fn run_csv(run: &Run<4>) -> String {
    let mut table = Csv::new(&["t_s", "ex_mm", "ey_mm", "ez_mm", "etheta_deg"]);
    for r in display(run) {
        let errors = r[1..].iter().map(|v| format!("{v:.6}"));
        table.row(std::iter::once(format!("{:.4}", r[0])).chain(errors));
    }
    table.finish()
}

fn fmt(v: f64) -> String {
    if !v.is_finite() {
        return "-".into();
    }
    let a = v.abs();
    if a >= 1000.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 0.1 || a == 0.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

/// Table 3 in markdown: ours (one column per law) beside the paper's (usual, redundant).
pub fn table3_markdown(tables: &[(Law, Table3)]) -> String {
    let mut s = String::new();
    for (c, col) in COLUMNS.iter().enumerate() {
        let _ = writeln!(s, "\n**{col}**\n");
        let mut header = String::from("| |");
        let mut rule = String::from("|---|");
        for (law, _) in tables {
            let _ = write!(header, " {} |", law.name());
            rule.push_str("---:|");
        }
        header.push_str(" paper usual | paper red. |");
        rule.push_str("---:|---:|");
        let _ = writeln!(s, "{header}\n{rule}");
        for (r, row) in ROWS.iter().enumerate() {
            if r == 4 && c == 3 {
                continue; // the paper gives no average of |.| for the norm
            }
            let mut line = format!("| {row} |");
            for (_, t) in tables {
                let _ = write!(line, " {} |", fmt(t.rows[r].get(c)));
            }
            match PAPER_TABLE3[r][c] {
                Some((u, red)) => {
                    let _ = write!(line, " {} | {} |", fmt(u), fmt(red));
                }
                None => line.push_str(" - | - |"),
            }
            let _ = writeln!(s, "{line}");
        }
    }
    s
}

/// CSV of a Table 3: `law,row,statistic,value`.
pub fn table3_csv(tables: &[(String, Table3)]) -> String {
    let mut table = Csv::new(&["set", "row", "statistic", "value"]);
    for (name, t) in tables {
        for (r, row) in ROWS.iter().enumerate() {
            for (c, col) in COLUMNS.iter().enumerate() {
                let value = t.rows[r].get(c).to_string();
                table.row([name.as_str(), row, col, value.as_str()]);
            }
        }
    }
    table.finish()
}

/// Mean and standard deviation over draws of statistic (row, column) of each table.
pub fn spread(tables: &[Table3], row: usize, col: usize) -> (f64, f64) {
    let v: Vec<f64> = tables.iter().map(|t| t.rows[row].get(col)).collect();
    mean_std(&v)
}

/// A markdown row `| lead | joint | redundant | cartesian |` of `mean ± std` cells, `spread(l)`
/// giving the (mean, std) of law `l` (in `Law::ALL` order).
pub fn law_row(lead: &str, spread: impl FnMut(usize) -> (f64, f64)) -> String {
    let cells: Vec<String> = (0..3).map(spread).map(pm).collect();
    format!("| {lead} | {} |", cells.join(" | "))
}

/// `mean ± std` text.
pub fn pm((m, s): (f64, f64)) -> String {
    format!("{} ± {}", fmt(m), fmt(s))
}

/// A one-line summary of a final error: `x +0.12 mm, y ..., theta ... deg` (tiny values in
/// scientific notation, so "no static error" is visible as such).
pub fn error_line(e: &nalgebra::SVector<f64, 4>) -> String {
    let f = |v: f64, digits: usize| {
        if v.abs() < 1e-3 {
            format!("{v:+.2e}")
        } else {
            format!("{v:+.digits$}")
        }
    };
    format!(
        "x {} mm, y {} mm, z {} mm, theta {} deg",
        f(e[0] * 1e3, 4),
        f(e[1] * 1e3, 4),
        f(e[2] * 1e3, 4),
        f(e[3].to_degrees(), 5)
    )
}
