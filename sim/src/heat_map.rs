//! SVG heat maps of a workspace map ([`pkm::analysis::WorkspaceMap`]) that sweeps exactly two
//! pose coordinates: one figure coloured per cell
//! ([`heat_map_svg`](crate::heat_map::heat_map_svg)) or the pose classes
//! ([`class_map_svg`](crate::heat_map::class_map_svg)), with certified / refused boxes and
//! marked points drawn over them.
//!
//! The SVG is written here rather than through `plotters` (as [`crate::svg`] does) because
//! plotters' backend rounds every coordinate to a whole pixel and writes one element per cell;
//! the ticks, their labels, the font and the ink colour are [`crate::svg`]'s. The first swept
//! coordinate is the horizontal axis, the second the vertical one, both in display units (mm or
//! deg). Cells are coloured with matplotlib's viridis (perceptually uniform); unreachable poses
//! are white, joints out of range light grey, degenerate poses and undefined values mid grey.
//! To keep the file small, runs of equal-colour cells along a row are merged into one rectangle,
//! all rectangles of one colour share a `<path>`, and coordinates are rounded to 0.1 px. The
//! output is deterministic (same map -> same bytes).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use pkm::analysis::{Axis, PoseClass, PoseFigures, WorkspaceMap};

use crate::map_csv::{coordinate_name, display_unit};
use crate::svg::{CHAR_W, FONT, FigureError, INK, log_ticks, ticks_inside, xml_escape};

/// A heat map of one figure over a map sweeping two pose coordinates.
pub struct HeatMap<'a> {
    /// The map (exactly two swept coordinates).
    pub map: &'a WorkspaceMap,
    /// Figure title.
    pub title: &'a str,
    /// The figure coloured, from the pose figures (SI); `None` (or NaN) where undefined.
    pub value: &'a dyn Fn(&PoseFigures) -> Option<f64>,
    /// Colour bar label, with the unit of `value * scale` (e.g. `"position error [µm]"`).
    pub label: &'a str,
    /// From `value`'s unit to the label's (`value * scale` is shown; e.g. 1e6 for m to µm).
    pub scale: f64,
    /// Colour by `log10(value * scale)` (conditioning figures span decades); values `<= 0`
    /// are then undefined.
    pub log: bool,
    /// Boxes drawn over the cells, in the two swept coordinates (SI).
    pub boxes: &'a [BoxOverlay],
    /// Points marked with small black crosses (SI, the two swept coordinates), e.g. the
    /// paper's measurement grid; those outside the swept region are left out.
    pub points: &'a [(f64, f64)],
    /// Legend text of the points (no legend entry without points).
    pub points_label: &'a str,
}

/// A box of the two swept coordinates (SI), outlined over the cells (clipped to the region).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxOverlay {
    /// Lower corner (first, second swept coordinate).
    pub lo: [f64; 2],
    /// Upper corner.
    pub hi: [f64; 2],
    /// How it is outlined.
    pub kind: BoxKind,
}

/// What a box is, which sets its outline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoxKind {
    /// Certified (dark green, solid).
    Certified,
    /// Refused (grey, dashed).
    Refused,
}

/// An sRGB colour, `0xRRGGBB`.
type Rgb = u32;

/// Matplotlib's viridis sampled at 17 evenly spaced points of its 256-entry table; linear
/// interpolation between them stays within 6/255 of the table.
const VIRIDIS: [Rgb; 17] = [
    0x440154, 0x48186a, 0x472d7b, 0x424086, 0x3b528b, 0x33638d, 0x2c728e, 0x26818e, 0x21908c,
    0x1f9f88, 0x28ae80, 0x3ebc74, 0x5dc963, 0x82d34c, 0xabdc32, 0xd5e21a, 0xfde725,
];
/// Unreachable poses (not drawn: the background).
const UNREACHABLE: Rgb = 0xffffff;
const OUT_OF_RANGE: Rgb = 0xd9d9d9;
/// Degenerate poses and undefined values.
const UNDEFINED: Rgb = 0x8c8c8c;
/// The classes of [`class_map_svg`] (Okabe-Ito: sky blue, vermillion, reddish purple).
const REGULAR: Rgb = 0x56b4e9;
const NEAR_PARALLEL: Rgb = 0xd55e00;
const NEAR_SERIAL: Rgb = 0xcc79a7;

/// Figure size and layout (px): the plot area, the colour bar right of it, the legend column.
const WIDTH: u32 = 800;
const HEIGHT: u32 = 640;
const PLOT_L: f64 = 84.0;
const PLOT_R: f64 = 548.0;
const PLOT_T: f64 = 56.0;
const PLOT_B: f64 = 550.0;
const BAR_L: f64 = 572.0;
const BAR_R: f64 = 590.0;
const BAR_B: f64 = 330.0;
const SIDE_X: f64 = 572.0;
const LEGEND_STEP: f64 = 18.0;
/// Text styles, with [`crate::svg`]'s sizes: 18 px titles, 12 px axis labels, 11 px ticks and
/// legends (`dy` centres a text vertically on its `y`).
const TITLE: &str = "font-size=\"18\" text-anchor=\"middle\" font-weight=\"bold\"";
const SUBTITLE: &str = "font-size=\"11\" text-anchor=\"middle\" fill=\"#555555\"";
const AXIS: &str = "font-size=\"12\" text-anchor=\"middle\"";
const TICK_BELOW: &str = "font-size=\"11\" text-anchor=\"middle\"";
const TICK_LEFT: &str = "font-size=\"11\" text-anchor=\"end\" dy=\"0.35em\"";
const TICK_RIGHT: &str = "font-size=\"11\" text-anchor=\"start\" dy=\"0.35em\"";
/// The points' crosses and the legend swatches' edge.
const CROSS: &str = "fill=\"none\" stroke=\"#000000\" stroke-width=\"1.2\"";
const SWATCH_EDGE: &str = "#999999";

/// One swept coordinate of the map.
struct GridAxis {
    /// Range (SI) and cells.
    lo: f64,
    hi: f64,
    points: usize,
    /// From SI to display units.
    factor: f64,
    /// Name and unit, e.g. `x [mm]`.
    label: String,
}

impl GridAxis {
    /// The pixel of `v` (SI) on an axis drawn from `from` (at `lo`) to `to` (at `hi`).
    fn px(&self, v: f64, from: f64, to: f64) -> f64 {
        from + (v - self.lo) / (self.hi - self.lo) * (to - from)
    }
}

/// A map checked for drawing: its two swept coordinates (`x` varies fastest in `poses`).
struct Grid<'m> {
    map: &'m WorkspaceMap,
    x: GridAxis,
    y: GridAxis,
}

/// The two swept coordinates of `map`, or why it cannot be drawn.
fn grid(map: &WorkspaceMap) -> Result<Grid<'_>, FigureError> {
    let swept = map.sweep.swept();
    let name = |i: usize| coordinate_name(&map.robot, i);
    let &[a, b] = swept.as_slice() else {
        let names: Vec<String> = swept.iter().map(|&i| name(i)).collect();
        let (n, names) = (swept.len(), names.join(", "));
        return Err(FigureError(format!(
            "a heat map needs exactly two swept pose coordinates; this map sweeps {n} ({names})"
        )));
    };
    let axis = |i: usize| match map.sweep.axes.get(i) {
        // `hi - lo` finite: both ends are, and the pixel mapping cannot overflow.
        Some(&Axis::Swept { lo, hi, points }) if lo < hi && (hi - lo).is_finite() && points > 0 => {
            let (unit, factor) = display_unit(&map.robot, i);
            let label = format!("{} [{unit}]", name(i));
            Ok(GridAxis {
                lo,
                hi,
                points,
                factor,
                label,
            })
        }
        _ => Err(FigureError(format!(
            "pose coordinate {} is swept over an empty range",
            name(i)
        ))),
    };
    let (x, y) = (axis(a)?, axis(b)?);
    let (n, nx, ny) = (map.poses.len(), x.points, y.points);
    if nx.checked_mul(ny) != Some(n) {
        return Err(FigureError(format!(
            "the map has {n} poses for {nx} x {ny} cells"
        )));
    }
    Ok(Grid { map, x, y })
}

/// Draws `spec` (module docs): the cells coloured by the figure on a viridis scale with a
/// colour bar (nice ticks; decades when `log`), the boxes, the points, and a legend for the
/// uncoloured classes, the boxes and the points. Returns the SVG document (about 800 x 640 px).
///
/// # Errors
/// A map that does not sweep exactly two coordinates (or whose poses do not fill its grid).
pub fn heat_map_svg(spec: &HeatMap<'_>) -> Result<String, FigureError> {
    let g = grid(spec.map)?;
    let shown = |p: &PoseFigures| -> Option<f64> {
        let v = (spec.value)(p)? * spec.scale;
        match (p.class.is_reachable() && v.is_finite(), spec.log) {
            (false, _) => None,
            (true, true) => (v > 0.0).then(|| v.log10()),
            (true, false) => Some(v),
        }
    };
    let values: Vec<Option<f64>> = spec.map.poses.iter().map(shown).collect();
    let range = bar_range(values.iter().flatten().copied(), spec.log);
    let fill = |i: usize| -> Option<Rgb> {
        match spec.map.poses.get(i)?.class {
            PoseClass::Unreachable(_) => None,
            PoseClass::JointOutOfRange(_) => Some(OUT_OF_RANGE),
            PoseClass::Degenerate => Some(UNDEFINED),
            _ => Some(match (values.get(i).copied().flatten(), range) {
                (Some(v), Some((lo, hi))) => viridis((v - lo) / (hi - lo)),
                _ => UNDEFINED,
            }),
        }
    };
    let mut out = plot(&g, spec.title, &fill, spec.boxes, spec.points);
    colour_bar(&mut out, range, spec.log, spec.label);
    let uncoloured = [
        (UNREACHABLE, "unreachable"),
        (OUT_OF_RANGE, "joint out of range"),
        (UNDEFINED, "degenerate / undefined (mid grey)"),
    ];
    let mut entries: Vec<(Swatch, String)> = (uncoloured.into_iter())
        .map(|(c, t)| (Swatch::Fill(c), t.to_string()))
        .collect();
    entries.extend(overlay_entries(spec.boxes, spec.points, spec.points_label));
    legend(&mut out, BAR_B + 40.0, &entries);
    out.push_str("</svg>\n");
    Ok(out)
}

/// Draws the classes of `map` (regular, near a parallel or a serial singularity, unreachable,
/// joint out of range, degenerate), each in its colour, with the boxes and the points, and a
/// legend giving each class's count. Returns the SVG document (about 800 x 640 px).
///
/// # Errors
/// As [`heat_map_svg`].
pub fn class_map_svg(
    map: &WorkspaceMap,
    title: &str,
    boxes: &[BoxOverlay],
    points: &[(f64, f64)],
    points_label: &str,
) -> Result<String, FigureError> {
    let g = grid(map)?;
    let fill = |i: usize| map.poses.get(i).and_then(|p| class_colour(p.class));
    let mut out = plot(&g, title, &fill, boxes, points);
    let classes = [
        PoseClass::Regular,
        PoseClass::NearParallelSingularity,
        PoseClass::NearSerialSingularity,
        PoseClass::Unreachable(0),
        PoseClass::JointOutOfRange(0),
        PoseClass::Degenerate,
    ];
    // Counted by variant: the chain or joint of a refusal does not matter here.
    let same =
        |a: PoseClass, b: PoseClass| core::mem::discriminant(&a) == core::mem::discriminant(&b);
    let mut entries: Vec<(Swatch, String)> = classes
        .iter()
        .map(|&c| {
            let count = map.poses.iter().filter(|p| same(p.class, c)).count();
            let colour = class_colour(c).unwrap_or(UNREACHABLE);
            let name = c.name().replace('_', " ");
            (Swatch::Fill(colour), format!("{name} ({count})"))
        })
        .collect();
    entries.extend(overlay_entries(boxes, points, points_label));
    legend(&mut out, PLOT_T + 6.0, &entries);
    out.push_str("</svg>\n");
    Ok(out)
}

/// The fill of a class (`None`: unreachable, left white).
fn class_colour(class: PoseClass) -> Option<Rgb> {
    match class {
        PoseClass::Regular => Some(REGULAR),
        PoseClass::NearParallelSingularity => Some(NEAR_PARALLEL),
        PoseClass::NearSerialSingularity => Some(NEAR_SERIAL),
        PoseClass::Unreachable(_) => None,
        PoseClass::JointOutOfRange(_) => Some(OUT_OF_RANGE),
        PoseClass::Degenerate => Some(UNDEFINED),
    }
}

/// The colour bar's range over the shown values (`None` without any); a flat range is widened
/// (by 5% of the value, or 0.05 decade under `log`) so that it still has ticks.
fn bar_range(values: impl Iterator<Item = f64>, log: bool) -> Option<(f64, f64)> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if lo > hi {
        return None;
    }
    if hi - lo > 1e-12 * lo.abs().max(hi.abs()) {
        return Some((lo, hi));
    }
    let m = 0.5 * (lo + hi);
    let d = match (log, m.abs() > 1e-300) {
        (true, _) => 0.05,
        (false, true) => 0.05 * m.abs(),
        (false, false) => 1.0,
    };
    Some((m - d, m + d))
}

/// Viridis at `t` in `[0, 1]` (clamped; NaN gives the low end), interpolated in sRGB as SVG
/// gradients are (so the cells match the colour bar).
fn viridis(t: f64) -> Rgb {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let s = t * (VIRIDIS.len() - 1) as f64;
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - i as f64;
    let (Some(&a), Some(&b)) = (VIRIDIS.get(i), VIRIDIS.get(i + 1)) else {
        return UNDEFINED;
    };
    let channel = |c: Rgb, k: u32| f64::from((c >> k) & 0xff);
    let mix = |k: u32| ((channel(a, k) * (1.0 - f) + channel(b, k) * f).round() as u32) << k;
    mix(16) | mix(8) | mix(0)
}

fn hex(c: Rgb) -> String {
    format!("#{c:06x}")
}

/// `v` px in tenths of a pixel (clamped, so that a far-off value cannot overflow).
fn tenths(v: f64) -> i64 {
    (v * 10.0).round().clamp(-1e9, 1e9) as i64
}

/// A length in tenths of a pixel as SVG text: `12`, `12.3`, `-0.5`.
fn px(t: i64) -> String {
    let (sign, a) = if t < 0 { ("-", -t) } else { ("", t) };
    match a % 10 {
        0 => format!("{sign}{}", a / 10),
        d => format!("{sign}{}.{d}", a / 10),
    }
}

/// `v` px rounded to 0.1 px, as SVG text.
fn f(v: f64) -> String {
    px(tenths(v))
}

/// A `<text>` at `(x, y)` with the attributes `style`.
fn text(out: &mut String, x: f64, y: f64, style: &str, t: &str) {
    let (x, y, t) = (f(x), f(y), xml_escape(t));
    let _ = writeln!(out, "<text x=\"{x}\" y=\"{y}\" {style}>{t}</text>");
}

/// A 12 px `<text>` rotated to read upwards, centred on `(x, y)`.
fn upright_text(out: &mut String, x: f64, y: f64, t: &str) {
    let (x, y, t) = (f(x), f(y), xml_escape(t));
    let at = format!("transform=\"translate({x} {y}) rotate(-90)\"");
    let _ = writeln!(out, "<text {at} {AXIS}>{t}</text>");
}

/// A `<path>` with the attributes `style`, unless `d` is empty.
fn path(out: &mut String, style: &str, d: &str) {
    if !d.is_empty() {
        let _ = writeln!(out, "<path {style} d=\"{d}\"/>");
    }
}

/// The document up to the plot's axes: size, background, title, the robot with the fixed
/// coordinates, the cells, the boxes and points, the frame, ticks and axis labels.
fn plot(
    g: &Grid<'_>,
    title: &str,
    fill: &dyn Fn(usize) -> Option<Rgb>,
    boxes: &[BoxOverlay],
    points: &[(f64, f64)],
) -> String {
    let mut out = String::with_capacity(64 * 1024);
    let _ = writeln!(
        out,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{WIDTH}\" height=\"{HEIGHT}\" \
         viewBox=\"0 0 {WIDTH} {HEIGHT}\" font-family=\"{FONT}\">\n\
         <rect width=\"{WIDTH}\" height=\"{HEIGHT}\" fill=\"#ffffff\"/>"
    );
    let centre = f64::from(WIDTH) / 2.0;
    text(&mut out, centre, 26.0, TITLE, title);
    let robot = &g.map.robot;
    let fixed: Vec<String> = (g.map.sweep.axes.iter().enumerate())
        .filter_map(|(i, a)| match *a {
            Axis::Fixed(v) => {
                let (name, (unit, factor)) = (coordinate_name(robot, i), display_unit(robot, i));
                Some(format!("{name} = {} {unit}", tidy(v * factor)))
            }
            Axis::Swept { .. } => None,
        })
        .collect();
    let subtitle = match fixed.is_empty() {
        true => robot.name.clone(),
        false => format!("{}: {}", robot.name, fixed.join(", ")),
    };
    text(&mut out, centre, 44.0, SUBTITLE, &subtitle);
    cells(&mut out, g, fill);
    overlays(&mut out, g, boxes, points);
    axes(&mut out, g);
    out
}

/// `v` rounded to 1e-6 (display units), without `-0`.
fn tidy(v: f64) -> String {
    // `+ 0.0` turns `-0` into `0`.
    format!("{}", (v * 1e6).round() / 1e6 + 0.0)
}

/// The cells: per row, runs of equal colour merged into one rectangle; one `<path>` per colour
/// (in colour order, so the output is deterministic). `fill(pose index)`, `None` leaves white.
fn cells(out: &mut String, g: &Grid<'_>, fill: &dyn Fn(usize) -> Option<Rgb>) {
    let (nx, ny) = (g.x.points, g.y.points);
    // Shared edges (rounded once), so that neighbouring cells neither overlap nor leave gaps.
    let xe: Vec<i64> = (0..=nx)
        .map(|k| tenths(PLOT_L + (PLOT_R - PLOT_L) * k as f64 / nx as f64))
        .collect();
    let ye: Vec<i64> = (0..=ny)
        .map(|k| tenths(PLOT_B - (PLOT_B - PLOT_T) * k as f64 / ny as f64))
        .collect();
    let mut paths: BTreeMap<Rgb, String> = BTreeMap::new();
    for row in 0..ny {
        let (Some(&bottom), Some(&top)) = (ye.get(row), ye.get(row + 1)) else {
            continue;
        };
        let (mut start, mut current) = (0, None);
        for k in 0..=nx {
            let c = if k < nx { fill(row * nx + k) } else { None };
            if k < nx && c == current {
                continue;
            }
            if let (Some(rgb), Some(&l), Some(&r)) = (current, xe.get(start), xe.get(k))
                && r > l
            {
                let d = paths.entry(rgb).or_default();
                let (w, h) = (px(r - l), px(bottom - top));
                let _ = write!(d, "M{} {}h{w}v{h}h-{w}z", px(l), px(top));
            }
            (start, current) = (k, c);
        }
    }
    out.push_str("<g shape-rendering=\"crispEdges\">\n");
    for (rgb, d) in &paths {
        path(out, &format!("fill=\"{}\"", hex(*rgb)), d);
    }
    out.push_str("</g>\n");
}

/// The outline attributes of a box kind.
fn box_style(kind: BoxKind) -> &'static str {
    match kind {
        BoxKind::Certified => "fill=\"none\" stroke=\"#1b7837\" stroke-width=\"1.5\"",
        BoxKind::Refused => {
            "fill=\"none\" stroke=\"#666666\" stroke-width=\"1\" stroke-dasharray=\"4 2\""
        }
    }
}

/// The path of a small cross centred on `(x, y)` px.
fn cross(d: &mut String, x: f64, y: f64) {
    let _ = write!(d, "M{} {}l6 6m0 -6l-6 6", f(x - 3.0), f(y - 3.0));
}

/// The boxes (refused first, certified over them), clipped to the region, then the points
/// inside it.
fn overlays(out: &mut String, g: &Grid<'_>, boxes: &[BoxOverlay], points: &[(f64, f64)]) {
    for kind in [BoxKind::Refused, BoxKind::Certified] {
        let mut d = String::new();
        for b in boxes.iter().filter(|b| b.kind == kind) {
            // Checked first: `max` and `min` would turn a NaN corner into the region's edge.
            if !b.lo.iter().chain(&b.hi).all(|v| v.is_finite()) {
                continue;
            }
            let (x0, x1) = (b.lo[0].max(g.x.lo), b.hi[0].min(g.x.hi));
            let (y0, y1) = (b.lo[1].max(g.y.lo), b.hi[1].min(g.y.hi));
            if !(x0 < x1 && y0 < y1) {
                continue;
            }
            let (l, r) = (g.x.px(x0, PLOT_L, PLOT_R), g.x.px(x1, PLOT_L, PLOT_R));
            let (bottom, top) = (g.y.px(y0, PLOT_B, PLOT_T), g.y.px(y1, PLOT_B, PLOT_T));
            let (w, h) = (px(tenths(r) - tenths(l)), px(tenths(bottom) - tenths(top)));
            let _ = write!(d, "M{} {}h{w}v{h}h-{w}z", f(l), f(top));
        }
        path(out, box_style(kind), &d);
    }
    let inside = |v: f64, a: &GridAxis| a.lo <= v && v <= a.hi;
    let mut d = String::new();
    for &(a, b) in points
        .iter()
        .filter(|p| inside(p.0, &g.x) && inside(p.1, &g.y))
    {
        cross(&mut d, g.x.px(a, PLOT_L, PLOT_R), g.y.px(b, PLOT_B, PLOT_T));
    }
    path(out, CROSS, &d);
}

/// The stroke of frames and ticks: [`crate::svg`]'s ink.
fn ink_stroke() -> String {
    let ink = hex(u32::from_be_bytes([0, INK.0, INK.1, INK.2]));
    format!("fill=\"none\" stroke=\"{ink}\"")
}

/// Frame, ticks, tick labels and axis labels of the plot area.
fn axes(out: &mut String, g: &Grid<'_>) {
    let (w, h) = (f(PLOT_R - PLOT_L), f(PLOT_B - PLOT_T));
    let frame = format!("M{} {}h{w}v{h}h-{w}z", f(PLOT_L), f(PLOT_T));
    let mut d = String::new();
    let (xlo, xhi) = (g.x.lo * g.x.factor, g.x.hi * g.x.factor);
    for (v, l) in ticks_inside(xlo, xhi) {
        let x = PLOT_L + (v - xlo) / (xhi - xlo) * (PLOT_R - PLOT_L);
        let _ = write!(d, "M{} {}v5", f(x), f(PLOT_B));
        text(out, x, PLOT_B + 18.0, TICK_BELOW, &l);
    }
    let (ylo, yhi) = (g.y.lo * g.y.factor, g.y.hi * g.y.factor);
    let mut widest = 1;
    for (v, l) in ticks_inside(ylo, yhi) {
        let y = PLOT_B - (v - ylo) / (yhi - ylo) * (PLOT_B - PLOT_T);
        let _ = write!(d, "M{} {}h-5", f(PLOT_L), f(y));
        text(out, PLOT_L - 8.0, y, TICK_LEFT, &l);
        widest = widest.max(l.chars().count());
    }
    path(out, &ink_stroke(), &(frame + &d));
    let centre = (PLOT_L + PLOT_R) / 2.0;
    text(out, centre, PLOT_B + 40.0, AXIS, &g.x.label);
    let x = (PLOT_L - 8.0 - CHAR_W * widest as f64 - 10.0).max(12.0);
    upright_text(out, x, (PLOT_T + PLOT_B) / 2.0, &g.y.label);
}

/// The colour bar over `range` (of the shown values; log10 of them under `log`), with its
/// ticks and `label`; without a range (no defined value) it says so.
fn colour_bar(out: &mut String, range: Option<(f64, f64)>, log: bool, label: &str) {
    out.push_str("<defs><linearGradient id=\"pkm-viridis\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">");
    let last = (VIRIDIS.len() - 1) as f64;
    for (k, c) in VIRIDIS.iter().enumerate() {
        let (offset, colour) = (tidy(k as f64 / last), hex(*c));
        let _ = write!(out, "<stop offset=\"{offset}\" stop-color=\"{colour}\"/>");
    }
    out.push_str("</linearGradient></defs>\n");
    let (x, y, w, h) = (f(BAR_L), f(PLOT_T), f(BAR_R - BAR_L), f(BAR_B - PLOT_T));
    let bar = format!("x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{h}\"");
    let _ = writeln!(out, "<rect {bar} fill=\"url(#pkm-viridis)\"/>");
    // The bar's frame, then its ticks, in one path.
    let (mut d, mut widest) = (format!("M{x} {y}h{w}v{h}h-{w}z"), 1);
    let middle = (PLOT_T + BAR_B) / 2.0;
    match range {
        Some((lo, hi)) => {
            let ticks = if log {
                log_ticks(lo, hi)
            } else {
                ticks_inside(lo, hi)
            };
            for (v, l) in &ticks {
                let y = BAR_B - (v - lo) / (hi - lo) * (BAR_B - PLOT_T);
                let _ = write!(d, "M{} {}h4", f(BAR_R), f(y));
                text(out, BAR_R + 7.0, y, TICK_RIGHT, l);
                widest = widest.max(l.chars().count());
            }
        }
        None => {
            upright_text(out, BAR_R + 16.0, middle, "no defined value");
            widest = 2;
        }
    }
    path(out, &ink_stroke(), &d);
    // The rotated text lies left of its baseline `x`: leave room for its height.
    let x = (BAR_R + 7.0 + CHAR_W * widest as f64 + 20.0).min(f64::from(WIDTH) - 8.0);
    upright_text(out, x, middle, label);
}

/// A legend entry's symbol.
enum Swatch {
    /// A filled square.
    Fill(Rgb),
    /// A box outline.
    Outline(BoxKind),
    /// A cross (the marked points).
    Cross,
}

/// The legend entries of the boxes present and of the points.
fn overlay_entries(
    boxes: &[BoxOverlay],
    points: &[(f64, f64)],
    label: &str,
) -> Vec<(Swatch, String)> {
    let has = |k: BoxKind| boxes.iter().any(|b| b.kind == k);
    let entries = [
        (
            has(BoxKind::Certified),
            Swatch::Outline(BoxKind::Certified),
            "certified box",
        ),
        (
            has(BoxKind::Refused),
            Swatch::Outline(BoxKind::Refused),
            "refused box",
        ),
        (!points.is_empty(), Swatch::Cross, label),
    ];
    (entries.into_iter().filter(|e| e.0))
        .map(|(_, swatch, text)| (swatch, text.to_string()))
        .collect()
}

/// The legend column from `top`, one entry per line.
fn legend(out: &mut String, top: f64, entries: &[(Swatch, String)]) {
    for (i, (swatch, label)) in entries.iter().enumerate() {
        let y = top + i as f64 * LEGEND_STEP;
        let (x0, y0) = (f(SIDE_X), f(y - 5.0));
        let corner = format!("x=\"{x0}\" y=\"{y0}\" width=\"14\" height=\"10\"");
        match swatch {
            Swatch::Fill(c) => {
                let fill = hex(*c);
                let _ = writeln!(
                    out,
                    "<rect {corner} fill=\"{fill}\" stroke=\"{SWATCH_EDGE}\"/>"
                );
            }
            Swatch::Outline(kind) => {
                let _ = writeln!(out, "<rect {corner} {}/>", box_style(*kind));
            }
            Swatch::Cross => {
                let mut d = String::new();
                cross(&mut d, SIDE_X + 7.0, y);
                path(out, CROSS, &d);
            }
        }
        text(out, SIDE_X + 22.0, y, TICK_RIGHT, label);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map_csv::tests::sample_map;

    fn overlay(lo: [f64; 2], hi: [f64; 2], kind: BoxKind) -> BoxOverlay {
        BoxOverlay { lo, hi, kind }
    }

    /// A certified box, a refused one crossing the region's edge, one with a NaN corner.
    fn boxes() -> Vec<BoxOverlay> {
        vec![
            overlay([-0.05, 0.0], [0.0, 0.05], BoxKind::Certified),
            overlay([0.05, -1.0], [1.0, 1.0], BoxKind::Refused),
            overlay([f64::NAN, 0.0], [0.0, 0.01], BoxKind::Refused),
        ]
    }
    const POINTS: [(f64, f64); 3] = [(0.0, 0.0), (0.02, 0.03), (5.0, 0.0)];

    fn draw(map: &WorkspaceMap, log: bool) -> Result<String, FigureError> {
        heat_map_svg(&HeatMap {
            map,
            title: "Parallel conditioning & <H4>",
            value: &|p| Some(p.parallel_conditioning),
            label: "parallel conditioning [-]",
            scale: 1.0,
            log,
            boxes: &boxes(),
            points: &POINTS,
            points_label: "paper's grid",
        })
    }

    /// Well formed, and every `|`-separated text of `texts` is in it.
    fn check(s: &str, texts: &str) {
        let whole = s.starts_with("<svg") && s.trim_end().ends_with("</svg>");
        assert!(whole, "{s}");
        assert!(!s.contains("NaN") && !s.contains("inf"), "{s}");
        assert_eq!(s.matches("<text").count(), s.matches("</text>").count());
        // No element repeats an attribute (XML forbids it; a `style` constant could).
        for tag in s.split('<').filter_map(|t| t.split('>').next()) {
            let parts: Vec<&str> = tag.split("=\"").collect();
            let names = parts.iter().take(parts.len() - 1);
            let mut names: Vec<&str> = names.filter_map(|p| p.rsplit(' ').next()).collect();
            let n = names.len();
            names.sort_unstable();
            names.dedup();
            assert_eq!(names.len(), n, "{tag}");
        }
        for t in texts.split('|') {
            assert!(s.contains(t), "{t} in {s}");
        }
    }

    fn has_fill(s: &str, c: Rgb) -> bool {
        s.contains(&format!("<path fill=\"{}\"", hex(c)))
    }

    #[test]
    fn heat_map() {
        let map = sample_map(20, 15);
        for log in [false, true] {
            let s = draw(&map, log).unwrap();
            check(
                &s,
                "Parallel conditioning &amp; &lt;H4&gt;|planar: theta = 11.459156 deg|>x [mm]<|\
                 >y [mm]<|>parallel conditioning [-]<|>unreachable<|>joint out of range<|\
                 >degenerate / undefined (mid grey)<|>certified box<|>refused box<|\
                 >paper&apos;s grid<|pkm-viridis|stroke-dasharray|#1b7837|>-50<|>0<|>50<",
            );
            for c in [OUT_OF_RANGE, UNDEFINED, VIRIDIS[0], VIRIDIS[16]] {
                assert!(has_fill(&s, c), "{c:06x}");
            }
            assert_eq!(s, draw(&map, log).unwrap());
        }
        // The conditioning spans 0.02 .. 0.36: 1, 2, 5 ticks on the log bar.
        check(&draw(&map, true).unwrap(), ">0.05<|>0.1<|>0.2<");
        let linear = heat_map_svg(&HeatMap {
            value: &|p| p.accuracy.map(|a| a.position_worst),
            label: "position error per count [µm]",
            scale: 1e6,
            log: false,
            boxes: &[],
            points: &[],
            points_label: "unused",
            title: "worst",
            map: &map,
        })
        .unwrap();
        check(&linear, ">position error per count [µm]<|>1.04<");
        assert!(!linear.contains("unused") && !linear.contains("certified box"));
    }

    #[test]
    fn refuses_other_sweeps() {
        let refused = |m: &WorkspaceMap, why: &str| {
            let e = draw(m, false).unwrap_err();
            assert!(e.0.contains(why), "{e}");
            assert_eq!(class_map_svg(m, "t", &[], &[], "").unwrap_err(), e);
        };
        let mut three = sample_map(4, 3);
        three.sweep.axes[2] = three.sweep.axes[0];
        refused(
            &three,
            "needs exactly two swept pose coordinates; this map sweeps 3",
        );
        refused(&three, "(x, y, theta)");
        let mut one = sample_map(4, 1);
        one.sweep.axes[1] = Axis::Fixed(0.0);
        refused(&one, "sweeps 1 (x)");
        let mut short = sample_map(4, 3);
        short.poses.pop();
        refused(&short, "11 poses for 4 x 3 cells");
    }

    #[test]
    fn flat_and_empty_maps() {
        let mut flat = sample_map(20, 15);
        flat.poses
            .iter_mut()
            .for_each(|p| p.parallel_conditioning = 0.25);
        for log in [false, true] {
            let s = draw(&flat, log).unwrap();
            check(&s, "0.25");
            assert!(has_fill(&s, viridis(0.5)));
        }
        let mut none = sample_map(20, 15);
        none.poses
            .fill(PoseFigures::refused(PoseClass::Unreachable(1)));
        for log in [false, true] {
            let s = draw(&none, log).unwrap();
            check(&s, ">no defined value<");
            assert!(!s.contains("<path fill=\"#"));
        }
        let s = class_map_svg(&none, "none", &[], &[], "").unwrap();
        check(&s, ">unreachable (300)<|>regular (0)<");
    }

    #[test]
    fn class_map() {
        let map = sample_map(20, 15);
        let draw = || class_map_svg(&map, "Classes", &boxes(), &POINTS, "grid").unwrap();
        let s = draw();
        check(
            &s,
            ">Classes<|>x [mm]<|>y [mm]<|>regular (|>near parallel singularity (|\
             >near serial singularity (0)<|>unreachable (30)<|>joint out of range (1)<|\
             >degenerate (1)<|>certified box<|>refused box<|>grid<",
        );
        for c in [REGULAR, NEAR_PARALLEL, OUT_OF_RANGE, UNDEFINED] {
            assert!(has_fill(&s, c), "{c:06x}");
        }
        assert_eq!(s, draw());
    }

    #[test]
    fn large_map_stays_small() {
        let map = sample_map(200, 200);
        let s = draw(&map, true).unwrap();
        let c = class_map_svg(&map, "classes", &boxes(), &POINTS, "grid").unwrap();
        let (heat, classes) = (s.len(), c.len());
        eprintln!("200 x 200: heat map {heat} bytes, class map {classes} bytes");
        check(&s, "pkm-viridis");
        assert!(s.len() < 3_000_000 && c.len() < 100_000);
    }

    #[test]
    fn helpers() {
        let lengths = [px(123), px(120), px(-5), px(0)];
        assert_eq!(lengths, ["12.3", "12", "-0.5", "0"]);
        let ends = [viridis(0.0), viridis(f64::NAN), viridis(0.5), viridis(1.0)];
        assert_eq!(ends, [VIRIDIS[0], VIRIDIS[0], VIRIDIS[8], VIRIDIS[16]]);
        assert_eq!([tidy(-1e-9), tidy(0.1 + 0.2)], ["0", "0.3"]);
        assert_eq!(bar_range([3.0, 3.0].into_iter(), false), Some((2.85, 3.15)));
        assert_eq!(bar_range(std::iter::empty(), true), None);
    }
}
