//! CSV tables of a workspace map ([`pkm::analysis::WorkspaceMap`]): one row per pose
//! ([`write_map_csv`](crate::map_csv::write_map_csv)) and one row per box of a certified or
//! refused region ([`write_boxes_csv`](crate::map_csv::write_boxes_csv)).
//!
//! Quantities are in display units, named in the column: lengths in mm, angles in deg, tool
//! errors in µm (`_um`) and millidegrees (`_mdeg`). Numbers are written with `{:e}` (Rust's
//! shortest representation that parses back to the same `f64`, e.g. `1.25e1`); a cell is empty
//! where the figure is undefined (NaN, infinite or absent). Rows follow the sweep's order (the
//! first coordinate fastest), so the same map always gives the same bytes.

use std::io::{self, Write};

use pkm::analysis::{MapRobot, PoseClass, PoseFigures, WorkspaceMap};

/// mm per m.
const MM: f64 = 1e3;
/// µm per m.
const UM: f64 = 1e6;
/// Millidegrees per rad.
const MDEG: f64 = 180e3 / std::f64::consts::PI;

/// A figure column: its name (with unit) and its value in that unit.
type Column = (&'static str, fn(&PoseFigures) -> Option<f64>);

/// The figure columns, in the order of [`pkm::analysis::FIGURES`]. The conditionings, the
/// dexterity and the velocity amplification are ratios (`S_x J S_q^-1` maps m/s to m/s, a
/// rotation counted as `L` times its angle), so their columns carry no unit.
const FIGURE_COLUMNS: [Column; 13] = [
    ("parallel_conditioning", |p| Some(p.parallel_conditioning)),
    ("serial_conditioning", |p| Some(p.serial_conditioning)),
    ("dexterity", |p| Some(p.dexterity)),
    ("velocity_amplification_min", |p| {
        Some(p.velocity_amplification.0)
    }),
    ("velocity_amplification_max", |p| {
        Some(p.velocity_amplification.1)
    }),
    ("position_error_worst_um", |p| {
        p.accuracy.map(|a| a.position_worst * UM)
    }),
    ("position_error_rms_um", |p| {
        p.accuracy.map(|a| a.position_rms * UM)
    }),
    ("rotation_error_worst_mdeg", |p| {
        p.accuracy.map(|a| a.rotation_worst * MDEG)
    }),
    ("rotation_error_rms_mdeg", |p| {
        p.accuracy.map(|a| a.rotation_rms * MDEG)
    }),
    ("position_error_worst_with_sensors_um", |p| {
        p.accuracy_with_sensors.map(|a| a.position_worst * UM)
    }),
    ("position_error_rms_with_sensors_um", |p| {
        p.accuracy_with_sensors.map(|a| a.position_rms * UM)
    }),
    ("rotation_error_worst_with_sensors_mdeg", |p| {
        p.accuracy_with_sensors.map(|a| a.rotation_worst * MDEG)
    }),
    ("rotation_error_rms_with_sensors_mdeg", |p| {
        p.accuracy_with_sensors.map(|a| a.rotation_rms * MDEG)
    }),
];

/// The display unit of pose coordinate `i` and the factor from SI to it: deg for an angle,
/// mm for a length.
pub(crate) fn display_unit(robot: &MapRobot, i: usize) -> (&'static str, f64) {
    if robot.pose_is_angle.get(i).copied().unwrap_or(false) {
        ("deg", 180.0 / std::f64::consts::PI)
    } else {
        ("mm", MM)
    }
}

/// The name of pose coordinate `i` (`x1`, `x2`, ... where the robot has none).
pub(crate) fn coordinate_name(robot: &MapRobot, i: usize) -> String {
    robot
        .pose_names
        .get(i)
        .cloned()
        .unwrap_or_else(|| format!("x{}", i + 1))
}

/// A number as written in the tables: `{:e}`, empty when not finite.
fn number(v: f64) -> String {
    if v.is_finite() {
        format!("{v:e}")
    } else {
        String::new()
    }
}

fn invalid(message: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, message)
}

/// Writes `map` as CSV: a header, then one row per pose in the sweep's order. Columns: every
/// pose coordinate in display units (`x_mm`, `theta_deg`, ...), `class`
/// ([`PoseClass::name`]), `chain` (the 1-based chain of an unreachable pose or joint of an
/// out-of-range one, empty otherwise), then the 13 figures of [`pkm::analysis::FIGURES`] with
/// their unit in the name (`position_error_worst_um`, `rotation_error_rms_with_sensors_mdeg`,
/// ...). Numbers as the module docs say.
///
/// # Errors
/// A write error of `out`, or [`io::ErrorKind::InvalidInput`] when the sweep does not match the
/// robot's coordinates or the number of poses.
pub fn write_map_csv(map: &WorkspaceMap, out: &mut dyn Write) -> io::Result<()> {
    let n = map.robot.n();
    if map.sweep.axes.len() != n {
        return Err(invalid(format!(
            "the sweep has {} axes, the robot {n} pose coordinates",
            map.sweep.axes.len()
        )));
    }
    if map.sweep.len() != Some(map.poses.len()) {
        return Err(invalid(format!(
            "the map has {} poses, its sweep {:?}",
            map.poses.len(),
            map.sweep.len()
        )));
    }
    let mut w = csv::Writer::from_writer(out);
    let mut header: Vec<String> = (0..n)
        .map(|i| {
            format!(
                "{}_{}",
                coordinate_name(&map.robot, i),
                display_unit(&map.robot, i).0
            )
        })
        .collect();
    header.extend(["class".to_string(), "chain".to_string()]);
    header.extend(FIGURE_COLUMNS.iter().map(|(name, _)| name.to_string()));
    w.write_record(&header)?;
    let factors: Vec<f64> = (0..n).map(|i| display_unit(&map.robot, i).1).collect();
    let mut x = vec![0.0; n];
    let mut row: Vec<String> = Vec::with_capacity(header.len());
    for (i, p) in map.poses.iter().enumerate() {
        map.sweep.pose(i, &mut x);
        row.clear();
        row.extend(x.iter().zip(&factors).map(|(v, f)| number(v * f)));
        row.push(p.class.name().to_string());
        row.push(match p.class {
            PoseClass::Unreachable(k) | PoseClass::JointOutOfRange(k) => k.to_string(),
            _ => String::new(),
        });
        row.extend(
            FIGURE_COLUMNS
                .iter()
                .map(|(_, f)| f(p).map_or_else(String::new, number)),
        );
        w.write_record(&row)?;
    }
    w.flush()
}

/// Writes boxes of pose space as CSV: a header (`kind`, then `{name}_lo_{unit}` and
/// `{name}_hi_{unit}` of every pose coordinate, e.g. `x_lo_mm`, `x_hi_mm`, `theta_lo_deg`),
/// then the rows of [`write_box_rows`]. Each box is `(lo, hi)` in SI, one value per pose
/// coordinate.
///
/// # Errors
/// As [`write_box_rows`].
pub fn write_boxes_csv(
    boxes: &[(Vec<f64>, Vec<f64>)],
    kind: &str,
    robot: &MapRobot,
    out: &mut dyn Write,
) -> io::Result<()> {
    let mut header = vec!["kind".to_string()];
    for i in 0..robot.n() {
        let (name, unit) = (coordinate_name(robot, i), display_unit(robot, i).0);
        header.push(format!("{name}_lo_{unit}"));
        header.push(format!("{name}_hi_{unit}"));
    }
    let mut w = csv::Writer::from_writer(out);
    w.write_record(&header)?;
    box_rows(&mut w, boxes, kind, robot)
}

/// The rows of [`write_boxes_csv`] without its header (to append boxes of another `kind` to the
/// same table): `kind`, then lo and hi of every coordinate in display units.
///
/// # Errors
/// A write error of `out`, or [`io::ErrorKind::InvalidInput`] for a box whose `lo` or `hi` does
/// not have one value per pose coordinate (the boxes before it are written).
pub fn write_box_rows(
    boxes: &[(Vec<f64>, Vec<f64>)],
    kind: &str,
    robot: &MapRobot,
    out: &mut dyn Write,
) -> io::Result<()> {
    box_rows(&mut csv::Writer::from_writer(out), boxes, kind, robot)
}

/// One row per box into `w`, then flushes it.
fn box_rows<W: Write>(
    w: &mut csv::Writer<W>,
    boxes: &[(Vec<f64>, Vec<f64>)],
    kind: &str,
    robot: &MapRobot,
) -> io::Result<()> {
    let n = robot.n();
    for (k, (lo, hi)) in boxes.iter().enumerate() {
        if lo.len() != n || hi.len() != n {
            w.flush()?;
            return Err(invalid(format!(
                "box {} has {} and {} bounds for {n} pose coordinates",
                k + 1,
                lo.len(),
                hi.len()
            )));
        }
        let mut row = vec![kind.to_string()];
        for (i, (a, b)) in lo.iter().zip(hi).enumerate() {
            let f = display_unit(robot, i).1;
            row.push(number(a * f));
            row.push(number(b * f));
        }
        w.write_record(&row)?;
    }
    w.flush()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use pkm::analysis::{Accuracy, Axis, FigureConfig, Sweep};

    /// A planar robot: `x`, `y` lengths and `theta` an angle.
    pub(crate) fn planar_robot() -> MapRobot {
        MapRobot {
            name: "planar".into(),
            pose_names: vec!["x".into(), "y".into(), "theta".into()],
            pose_is_angle: vec![false, false, true],
            pose_ranges: vec![Some((-0.2, 0.2)), Some((-0.2, 0.2)), Some((-1.0, 1.0))],
            joint_names: vec!["q1".into(), "q2".into(), "q3".into()],
            joint_is_angle: vec![false, false, false],
            joint_limits: vec![None; 3],
            joint_resolutions: vec![Some(1e-6); 3],
            sensors: Vec::new(),
        }
    }

    /// Made-up figures at `(x, y)`: smooth in both, unreachable for `x > 0.08` (chain 2).
    pub(crate) fn figures_at(x: f64, y: f64) -> PoseFigures {
        if x > 0.08 {
            return PoseFigures::refused(PoseClass::Unreachable(2));
        }
        let c = 0.02 + (x + 0.1) * (y + 0.1) * 10.0;
        let accuracy = Accuracy {
            position_worst: 1e-6 * (1.0 + x * x + y),
            position_rms: 0.6e-6 * (1.0 + x),
            rotation_worst: 2e-5 * (1.0 + y * y),
            rotation_rms: 1e-5,
        };
        PoseFigures {
            class: if c < 0.05 {
                PoseClass::NearParallelSingularity
            } else {
                PoseClass::Regular
            },
            parallel_conditioning: c,
            serial_conditioning: 0.5 + x,
            dexterity: 0.3 + y,
            velocity_amplification: (0.8 + x, 1.7 - y),
            accuracy: Some(accuracy),
            accuracy_with_sensors: (y > 0.0).then_some(accuracy),
        }
    }

    /// A map sweeping `x` over -100..100 mm and `y` over -50..100 mm (`nx` x `ny` cells) at
    /// `theta` = 0.2 rad, with one joint out of range and one degenerate pose.
    pub(crate) fn sample_map(nx: usize, ny: usize) -> WorkspaceMap {
        let sweep = Sweep {
            axes: vec![
                Axis::Swept {
                    lo: -0.1,
                    hi: 0.1,
                    points: nx,
                },
                Axis::Swept {
                    lo: -0.05,
                    hi: 0.1,
                    points: ny,
                },
                Axis::Fixed(0.2),
            ],
        };
        let mut x = [0.0; 3];
        let mut poses: Vec<PoseFigures> = (0..nx * ny)
            .map(|i| {
                sweep.pose(i, &mut x);
                figures_at(x[0], x[1])
            })
            .collect();
        poses[1] = PoseFigures::refused(PoseClass::JointOutOfRange(3));
        poses[2] = PoseFigures::refused(PoseClass::Degenerate);
        WorkspaceMap {
            robot: planar_robot(),
            sweep,
            config: FigureConfig::default(),
            poses,
        }
    }

    fn csv_of(map: &WorkspaceMap) -> String {
        let mut out = Vec::new();
        write_map_csv(map, &mut out).unwrap();
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn header_rows_and_cells() {
        let map = sample_map(20, 15);
        let text = csv_of(&map);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 1 + 300);
        assert_eq!(
            lines[0],
            "x_mm,y_mm,theta_deg,class,chain,parallel_conditioning,serial_conditioning,\
             dexterity,velocity_amplification_min,velocity_amplification_max,\
             position_error_worst_um,position_error_rms_um,rotation_error_worst_mdeg,\
             rotation_error_rms_mdeg,position_error_worst_with_sensors_um,\
             position_error_rms_with_sensors_um,rotation_error_worst_with_sensors_mdeg,\
             rotation_error_rms_with_sensors_mdeg"
        );
        let cells = |k: usize| -> Vec<&str> { lines[k + 1].split(',').collect() };
        assert!(lines[1..].iter().all(|l| l.split(',').count() == 18));
        // Pose 0: the first cell centre, theta fixed at 0.2 rad.
        let row = cells(0);
        assert_eq!(row[0].parse::<f64>().unwrap(), -0.095 * 1e3);
        assert_eq!(row[1].parse::<f64>().unwrap(), -0.045 * 1e3);
        assert_eq!(
            row[2].parse::<f64>().unwrap(),
            0.2 * (180.0 / std::f64::consts::PI)
        );
        // Round trip of a figure, exactly.
        let c = map.poses[0].parallel_conditioning;
        assert_eq!(row[5].parse::<f64>().unwrap(), c);
        let worst = map.poses[0].accuracy.unwrap().rotation_worst;
        assert_eq!(row[12].parse::<f64>().unwrap(), worst * MDEG);
        // y < 0: no sensor accuracy, four empty cells at the end.
        assert!(row[14..].iter().all(|c| c.is_empty()), "{row:?}");
        // Joint out of range, degenerate, unreachable: the class, the chain, empty figures.
        let (oor, degenerate) = (cells(1), cells(2));
        assert_eq!((oor[3], oor[4]), ("joint_out_of_range", "3"));
        assert_eq!((degenerate[3], degenerate[4]), ("degenerate", ""));
        assert!(
            oor[5..]
                .iter()
                .chain(&degenerate[5..])
                .all(|c| c.is_empty())
        );
        let unreachable = cells(19);
        assert_eq!((unreachable[3], unreachable[4]), ("unreachable", "2"));
        assert!(unreachable[5..].iter().all(|c| c.is_empty()));
        assert_eq!(cells(3)[3], "near_parallel_singularity");
        assert!(text.lines().any(|l| l.contains(",regular,,")));
        assert_eq!(text, csv_of(&map));
    }

    #[test]
    fn mismatched_map_is_an_error() {
        let mut map = sample_map(4, 3);
        map.poses.pop();
        let mut out = Vec::new();
        let e = write_map_csv(&map, &mut out).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
    }

    #[test]
    fn boxes() {
        let robot = planar_robot();
        let boxes = vec![
            (vec![-0.1, 0.0, -0.5], vec![0.05, 0.025, 0.5]),
            (vec![0.0, f64::NAN, 0.0], vec![0.1, 0.1, 0.1]),
        ];
        let mut out = Vec::new();
        write_boxes_csv(&boxes, "certified", &robot, &mut out).unwrap();
        write_box_rows(&boxes[..1], "refused", &robot, &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[0],
            "kind,x_lo_mm,x_hi_mm,y_lo_mm,y_hi_mm,theta_lo_deg,theta_hi_deg"
        );
        assert_eq!(lines.len(), 4);
        let row: Vec<&str> = lines[1].split(',').collect();
        assert_eq!(row[0], "certified");
        assert_eq!(row[1].parse::<f64>().unwrap(), -0.1 * 1e3);
        assert_eq!(row[4].parse::<f64>().unwrap(), 0.025 * 1e3);
        assert_eq!(row[5].parse::<f64>().unwrap(), (-0.5f64).to_degrees());
        assert_eq!(lines[2].split(',').nth(3), Some(""));
        assert!(lines[3].starts_with("refused,"));
        let short = vec![(vec![0.0], vec![1.0])];
        let e = write_box_rows(&short, "x", &robot, &mut Vec::new()).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
    }
}
