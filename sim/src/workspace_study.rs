//! One workspace study: the sampled map of a sweep, the certified boxes of its region, the
//! check that no sample in a certified box contradicts it, and the files (CSV of every map and
//! box, SVG of each figure for a 2D slice, a markdown summary). `pkmc workspace` and the main
//! job's report both run it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use pkm::analysis::{
    Axis, FigureConfig, MapModel, PoseClass, PoseFigures, Summary, Sweep, WorkspaceMap, sample_map,
};
use pkm_codegen::certify::{Certification, Certifier, PoseBox};

use crate::heat_map::{BoxKind, BoxOverlay, HeatMap, class_map_svg, heat_map_svg};
use crate::map_csv::{display_unit, write_boxes_csv, write_map_csv};
use crate::progress::Progress;

/// What to draw besides the map.
#[derive(Clone, Debug, Default)]
pub struct Marks {
    /// Points (SI, the two swept coordinates), e.g. the paper's measurement grid.
    pub points: Vec<(f64, f64)>,
    /// Their legend.
    pub label: String,
}

/// A study's results.
#[derive(Clone, Debug)]
pub struct Study {
    /// The sampled map.
    pub map: WorkspaceMap,
    /// Its volumes and distributions.
    pub summary: Summary,
    /// Wall time of the sampling (s).
    pub map_seconds: f64,
    /// The certified boxes, when asked.
    pub certification: Option<Certification>,
    /// Wall time of the certification (s).
    pub certify_seconds: f64,
    /// The samples checked against the boxes.
    pub check: Option<BoxCheck>,
    /// The marks drawn on the pictures.
    pub marks: Marks,
}

/// The samples that fall in certified or refused boxes, and how many contradict them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct BoxCheck {
    /// Samples in certified boxes.
    pub in_certified: usize,
    /// Of them, samples that are not regular.
    pub certified_contradicted: usize,
    /// Samples in refused boxes.
    pub in_refused: usize,
    /// Of them, samples that are reachable.
    pub refused_contradicted: usize,
}

/// Why a study failed.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The certifier's settings differ from the map's.
    #[error("the certification's characteristic length and threshold must be the map's")]
    Settings,
    /// A file could not be written.
    #[error("cannot write `{}`: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// A picture could not be drawn.
    #[error("cannot draw `{name}`: {message}")]
    Draw {
        /// The picture.
        name: String,
        /// plotters' message.
        message: String,
    },
}

/// Samples `sweep` on `model` and, with a `certifier`, certifies the sweep's region and checks
/// the samples against its boxes. Progress on stderr.
///
/// # Errors
/// [`StudyError::Settings`] when the certifier's `L` or threshold are not `config`'s.
pub fn run(
    model: &dyn MapModel,
    certifier: Option<&Certifier>,
    sweep: &Sweep,
    config: &FigureConfig,
    marks: Marks,
) -> Result<Study, StudyError> {
    if let Some(c) = certifier {
        let cc = c.config();
        if cc.characteristic_length != config.characteristic_length
            || cc.singular_below != config.singular_below
        {
            return Err(StudyError::Settings);
        }
    }
    let total = sweep.len().unwrap_or(0);
    let started = Instant::now();
    let progress = Progress::new("sampled map", total);
    let map = sample_map(model, sweep, config, &|done| progress.advance_to(done));
    drop(progress);
    let map_seconds = started.elapsed().as_secs_f64();
    let summary = Summary::of(&map);
    let started = Instant::now();
    let certification = certifier.map(|c| {
        let (lo, hi) = sweep.region();
        let budget = c.config().max_boxes;
        let progress = Progress::new("certified boxes", budget);
        let out = c.certify(&PoseBox::new(lo, hi), &|done| progress.advance_to(done));
        drop(progress);
        out
    });
    let certify_seconds = started.elapsed().as_secs_f64();
    let check = certification.as_ref().map(|c| check_boxes(&map, c));
    Ok(Study {
        map,
        summary,
        map_seconds,
        certification,
        certify_seconds,
        check,
        marks,
    })
}

/// The indices along each axis of the cell centres inside `[lo, hi]` (closed), or `None` when
/// an axis has none.
fn cells_inside(sweep: &Sweep, b: &PoseBox) -> Option<Vec<(usize, usize)>> {
    let mut out = Vec::new();
    for (i, axis) in sweep.axes.iter().enumerate() {
        let (blo, bhi) = (*b.lo.get(i)?, *b.hi.get(i)?);
        match *axis {
            Axis::Fixed(v) => {
                if !(blo <= v && v <= bhi) {
                    return None;
                }
            }
            Axis::Swept { lo, hi, points } => {
                let h = (hi - lo) / points as f64;
                let centre = |k: usize| lo + (k as f64 + 0.5) * h;
                // Candidates around the analytic index range, then exact tests.
                let first = (((blo - lo) / h - 0.5).floor().max(0.0) as usize).min(points);
                let mut k0 = first.saturating_sub(1);
                while k0 < points && centre(k0) < blo {
                    k0 += 1;
                }
                let mut k1 = k0;
                while k1 < points && centre(k1) <= bhi {
                    k1 += 1;
                }
                if k1 == k0 {
                    return None;
                }
                out.push((k0, k1));
            }
        }
    }
    Some(out)
}

/// Visits the sample indices of the cells inside `b`.
fn for_each_sample(sweep: &Sweep, b: &PoseBox, mut visit: impl FnMut(usize)) {
    let Some(ranges) = cells_inside(sweep, b) else {
        return;
    };
    let strides: Vec<usize> = sweep
        .axes
        .iter()
        .filter_map(|a| match a {
            Axis::Swept { points, .. } => Some(*points),
            Axis::Fixed(_) => None,
        })
        .scan(1usize, |acc, p| {
            let s = *acc;
            *acc = acc.saturating_mul(p);
            Some(s)
        })
        .collect();
    let mut index: Vec<usize> = ranges.iter().map(|r| r.0).collect();
    loop {
        visit(index.iter().zip(&strides).map(|(k, s)| k * s).sum());
        let mut d = 0;
        loop {
            let (Some(k), Some(r)) = (index.get_mut(d), ranges.get(d)) else {
                return;
            };
            *k += 1;
            if *k < r.1 {
                break;
            }
            *k = r.0;
            d += 1;
        }
    }
}

/// Every sample in a certified box must be regular, every one in a refused box unreachable.
pub fn check_boxes(map: &WorkspaceMap, c: &Certification) -> BoxCheck {
    let mut out = BoxCheck::default();
    let class = |i: usize| map.poses.get(i).map(|p| p.class);
    for b in &c.certified {
        for_each_sample(&map.sweep, b, |i| {
            out.in_certified += 1;
            if class(i) != Some(PoseClass::Regular) {
                out.certified_contradicted += 1;
            }
        });
    }
    for b in &c.refused {
        for_each_sample(&map.sweep, b, |i| {
            out.in_refused += 1;
            if class(i).is_some_and(PoseClass::is_reachable) {
                out.refused_contradicted += 1;
            }
        });
    }
    out
}

/// A coordinate's display unit and scale (mm, deg), as the CSV writes it.
fn unit(map: &WorkspaceMap, i: usize) -> (&'static str, f64) {
    display_unit(&map.robot, i)
}

/// The volume's display unit and scale over the swept coordinates (`mm^2 deg`).
fn volume_unit(map: &WorkspaceMap) -> (String, f64) {
    let swept = map.sweep.swept();
    let (mut lengths, mut angles, mut scale) = (0, 0, 1.0);
    for &i in &swept {
        let (u, s) = unit(map, i);
        scale *= s;
        if u == "mm" {
            lengths += 1;
        } else {
            angles += 1;
        }
    }
    let power = |u: &str, k: i32| match k {
        0 => String::new(),
        1 => u.to_string(),
        _ => format!("{u}^{k}"),
    };
    let text = [power("mm", lengths), power("deg", angles)]
        .into_iter()
        .filter(|s| !s.is_empty())
        .collect::<Vec<_>>()
        .join(" ");
    (text, scale)
}

/// The figures' display units and scales, in [`FIGURES`] order.
fn figure_units(map: &WorkspaceMap) -> Vec<(&'static str, f64)> {
    let velocity = if map.robot.joint_is_angle.iter().all(|a| *a) {
        ("mm/s per rad/s", 1e3)
    } else if map.robot.joint_is_angle.iter().any(|a| *a) {
        ("m/s per rad/s or m/s", 1.0)
    } else {
        ("mm/s per mm/s", 1.0)
    };
    let mut out = vec![("", 1.0), ("", 1.0), ("", 1.0), velocity, velocity];
    for _ in 0..2 {
        out.extend([
            ("um", 1e6),
            ("um", 1e6),
            ("mdeg", 1e3f64.to_degrees()),
            ("mdeg", 1e3f64.to_degrees()),
        ]);
    }
    out
}

/// The sweep as text: `x -100 .. 100 mm (200), z = -400 mm`.
pub fn sweep_text(map: &WorkspaceMap) -> String {
    let parts: Vec<String> = map
        .sweep
        .axes
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let name = map.robot.pose_names.get(i).map_or("?", String::as_str);
            let (u, s) = unit(map, i);
            match *a {
                Axis::Fixed(v) => format!("{name} = {} {u}", v * s),
                Axis::Swept { lo, hi, points } => {
                    format!("{name} {} .. {} {u} ({points} cells)", lo * s, hi * s)
                }
            }
        })
        .collect();
    parts.join(", ")
}

/// The markdown summary of a study (headed at level `level`).
pub fn summary_markdown(study: &Study, level: usize) -> String {
    let (map, s) = (&study.map, &study.summary);
    let (vu, vs) = volume_unit(map);
    let h = "#".repeat(level);
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{h} Workspace of `{}`: {}\n",
        map.robot.name,
        sweep_text(map)
    );
    let _ = writeln!(
        t,
        "{} poses sampled in {:.2} s ({:.0} poses/s on {} threads); characteristic length {} mm, \
         near a singularity below a conditioning of {}.\n",
        s.samples,
        study.map_seconds,
        s.samples as f64 / study.map_seconds.max(1e-9),
        rayon::current_num_threads(),
        map.config.characteristic_length * 1e3,
        map.config.singular_below
    );
    let _ = writeln!(t, "| volume ({vu}) | sampled | share |\n|---|---|---|");
    let share = |v: f64| {
        if s.region_volume > 0.0 {
            v / s.region_volume
        } else {
            0.0
        }
    };
    for (name, v) in [
        ("region", s.region_volume),
        ("reachable (joints in range)", s.reachable_volume),
        ("regular", s.regular_volume),
        ("near a parallel singularity", s.near_parallel_volume),
        ("near a serial singularity", s.near_serial_volume),
    ] {
        let _ = writeln!(t, "| {name} | {:.6e} | {:.4} |", v * vs, share(v));
    }
    for (k, count) in s
        .unreachable_by_chain
        .iter()
        .enumerate()
        .filter(|(_, c)| **c > 0)
    {
        let _ = writeln!(
            t,
            "| unreachable by chain {} | {:.6e} | |",
            k + 1,
            *count as f64 * s.cell_volume * vs
        );
    }
    for (k, count) in s
        .out_of_range_by_joint
        .iter()
        .enumerate()
        .filter(|(_, c)| **c > 0)
    {
        let _ = writeln!(
            t,
            "| joint {} out of range | {:.6e} | |",
            k + 1,
            *count as f64 * s.cell_volume * vs
        );
    }
    if let (Some(c), Some(check)) = (&study.certification, &study.check) {
        let _ = writeln!(
            t,
            "\nCertified by interval arithmetic ({} boxes evaluated to depth {} in {:.2} s): \
             **{:.6e} {vu} proven regular** (a lower bound of the regular volume: {:.4} of the \
             region, {:.3} of the sampled regular volume), {:.6e} {vu} proven unreachable, \
             {:.6e} {vu} undecided. Of the samples, {} lie in certified boxes and {} of them are \
             not regular; {} lie in refused boxes and {} of them are reachable.",
            c.boxes_evaluated,
            c.depth,
            study.certify_seconds,
            c.certified_volume * vs,
            c.certified_fraction(),
            if s.regular_volume > 0.0 {
                c.certified_volume / s.regular_volume
            } else {
                0.0
            },
            c.refused_volume * vs,
            c.undecided_volume * vs,
            check.in_certified,
            check.certified_contradicted,
            check.in_refused,
            check.refused_contradicted
        );
    }
    let _ = writeln!(
        t,
        "\nOver the regular poses:\n\n| figure | unit | min | p5 | median | p95 | max |\n|---|---|---|---|---|---|---|"
    );
    let angles = map.robot.pose_is_angle.iter().any(|a| *a);
    for ((name, d), (u, scale)) in s.distributions.iter().zip(figure_units(map)) {
        // Rotation errors are all zero without an angle coordinate.
        if name.starts_with("rotation") && !angles {
            continue;
        }
        if let Some(d) = d {
            let _ = writeln!(
                t,
                "| {name} | {u} | {:.4e} | {:.4e} | {:.4e} | {:.4e} | {:.4e} |",
                d.min * scale,
                d.p5 * scale,
                d.median * scale,
                d.p95 * scale,
                d.max * scale
            );
        }
    }
    force_rows(&mut t, s, map);
    t
}

/// The force amplification (tool force per joint effort, `tau = J^T F`): the inverses of the
/// velocity amplification's singular values, so its order statistics are theirs reversed.
fn force_rows(t: &mut String, s: &Summary, map: &WorkspaceMap) {
    let unit = if map.robot.joint_is_angle.iter().all(|a| *a) {
        "N per N m"
    } else if map.robot.joint_is_angle.iter().any(|a| *a) {
        "N per N m or N"
    } else {
        "N per N"
    };
    let of = |name: &str| {
        s.distributions
            .iter()
            .find(|(n, _)| *n == name)
            .and_then(|(_, d)| *d)
    };
    for (name, from) in [
        ("force_amplification_min", "velocity_amplification_max"),
        ("force_amplification_max", "velocity_amplification_min"),
    ] {
        if let Some(d) = of(from) {
            let _ = writeln!(
                t,
                "| {name} | {unit} | {:.4e} | {:.4e} | {:.4e} | {:.4e} | {:.4e} |",
                1.0 / d.max,
                1.0 / d.p95,
                1.0 / d.median,
                1.0 / d.p5,
                1.0 / d.min
            );
        }
    }
}

/// A picture: its file name, title, figure and scale.
struct Picture {
    file: &'static str,
    title: &'static str,
    label: &'static str,
    scale: f64,
    log: bool,
    value: fn(&PoseFigures) -> Option<f64>,
}

/// The heat maps drawn for a 2D slice.
fn pictures(angles: bool) -> Vec<Picture> {
    let mut out = vec![
        Picture {
            file: "parallel_conditioning.svg",
            title: "parallel conditioning (1/cond of the unit-row J_x)",
            label: "c_par",
            scale: 1.0,
            log: true,
            value: |p| Some(p.parallel_conditioning).filter(|v| v.is_finite()),
        },
        Picture {
            file: "serial_conditioning.svg",
            title: "serial conditioning (sigma_min of the scaled J_q)",
            label: "c_ser",
            scale: 1.0,
            log: true,
            value: |p| Some(p.serial_conditioning).filter(|v| v.is_finite()),
        },
        Picture {
            file: "dexterity.svg",
            title: "dexterity (1/cond of the scaled J)",
            label: "1/cond(J)",
            scale: 1.0,
            log: true,
            value: |p| Some(p.dexterity).filter(|v| v.is_finite()),
        },
        Picture {
            file: "position_error.svg",
            title: "worst position error per encoder count (motors)",
            label: "position error [um]",
            scale: 1e6,
            log: false,
            value: |p| p.accuracy.map(|a| a.position_worst),
        },
        Picture {
            file: "position_error_with_sensors.svg",
            title: "worst position error per encoder count (motors and sensors, TEJ)",
            label: "position error [um]",
            scale: 1e6,
            log: false,
            value: |p| p.accuracy_with_sensors.map(|a| a.position_worst),
        },
    ];
    if angles {
        out.extend([
            Picture {
                file: "rotation_error.svg",
                title: "worst rotation error per encoder count (motors)",
                label: "rotation error [mdeg]",
                scale: 1e3f64.to_degrees(),
                log: false,
                value: |p| p.accuracy.map(|a| a.rotation_worst),
            },
            Picture {
                file: "rotation_error_with_sensors.svg",
                title: "worst rotation error per encoder count (motors and sensors, TEJ)",
                label: "rotation error [mdeg]",
                scale: 1e3f64.to_degrees(),
                log: false,
                value: |p| p.accuracy_with_sensors.map(|a| a.rotation_worst),
            },
        ]);
    }
    out
}

/// Writes `text` to `dir/name`, recording the path.
fn write_file(
    dir: &Path,
    name: &str,
    bytes: &[u8],
    written: &mut Vec<PathBuf>,
) -> Result<(), StudyError> {
    let path = dir.join(name);
    std::fs::write(&path, bytes).map_err(|source| StudyError::Write {
        path: path.clone(),
        source,
    })?;
    written.push(path);
    Ok(())
}

/// The overlays of the certified and refused boxes, in the two swept coordinates.
fn overlays(map: &WorkspaceMap, c: Option<&Certification>) -> Vec<BoxOverlay> {
    let swept = map.sweep.swept();
    let (Some(&a), Some(&b)) = (swept.first(), swept.get(1)) else {
        return Vec::new();
    };
    let Some(c) = c else {
        return Vec::new();
    };
    let of = |bx: &PoseBox, kind: BoxKind| -> Option<BoxOverlay> {
        Some(BoxOverlay {
            lo: [*bx.lo.get(a)?, *bx.lo.get(b)?],
            hi: [*bx.hi.get(a)?, *bx.hi.get(b)?],
            kind,
        })
    };
    c.certified
        .iter()
        .filter_map(|bx| of(bx, BoxKind::Certified))
        .chain(c.refused.iter().filter_map(|bx| of(bx, BoxKind::Refused)))
        .collect()
}

/// Writes the study into `dir` (created): `map.csv`, the boxes' CSV, `summary.md`, and for a
/// 2D slice the class map and one heat map per figure. Returns the files written.
///
/// # Errors
/// [`StudyError`] for a file that cannot be written or a picture that cannot be drawn.
pub fn write(study: &Study, dir: &Path) -> Result<Vec<PathBuf>, StudyError> {
    std::fs::create_dir_all(dir).map_err(|source| StudyError::Write {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut written = Vec::new();
    let mut csv = Vec::new();
    let io = |source, name: &str| StudyError::Write {
        path: dir.join(name),
        source,
    };
    write_map_csv(&study.map, &mut csv).map_err(|e| io(e, "map.csv"))?;
    write_file(dir, "map.csv", &csv, &mut written)?;
    if let Some(c) = &study.certification {
        let mut out = Vec::new();
        let boxes = |v: &[PoseBox]| {
            v.iter()
                .map(|b| (b.lo.clone(), b.hi.clone()))
                .collect::<Vec<_>>()
        };
        write_boxes_csv(
            &boxes(&c.certified),
            "certified",
            &study.map.robot,
            &mut out,
        )
        .and_then(|()| write_boxes_csv(&boxes(&c.refused), "refused", &study.map.robot, &mut out))
        .map_err(|e| io(e, "boxes.csv"))?;
        write_file(dir, "boxes.csv", &out, &mut written)?;
    }
    if study.map.sweep.swept().len() == 2 {
        let boxes = overlays(&study.map, study.certification.as_ref());
        let title = format!("{} - pose classes", study.map.robot.name);
        let draw = |name: &str, svg: Result<String, crate::svg::FigureError>| {
            svg.map_err(|e| StudyError::Draw {
                name: name.to_string(),
                message: e.0,
            })
        };
        let svg = draw(
            "classes.svg",
            class_map_svg(
                &study.map,
                &title,
                &boxes,
                &study.marks.points,
                &study.marks.label,
            ),
        )?;
        write_file(dir, "classes.svg", svg.as_bytes(), &mut written)?;
        let angles = study.map.robot.pose_is_angle.iter().any(|a| *a);
        for p in pictures(angles) {
            let has_value = study.map.poses.iter().any(|f| (p.value)(f).is_some());
            if !has_value {
                continue;
            }
            let title = format!("{} - {}", study.map.robot.name, p.title);
            let svg = draw(
                p.file,
                heat_map_svg(&HeatMap {
                    map: &study.map,
                    title: &title,
                    value: &p.value,
                    label: p.label,
                    scale: p.scale,
                    log: p.log,
                    boxes: &boxes,
                    points: &study.marks.points,
                    points_label: &study.marks.label,
                }),
            )?;
            write_file(dir, p.file, svg.as_bytes(), &mut written)?;
        }
    }
    let mut summary = summary_markdown(study, 1);
    if study.map.sweep.swept().len() != 2 {
        summary.push_str(
            "\nPictures are drawn for slices sweeping two coordinates; `map.csv` has every pose.\n",
        );
    }
    write_file(dir, "summary.md", summary.as_bytes(), &mut written)?;
    Ok(written)
}
