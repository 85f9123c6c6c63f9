//! SVG line charts for the simulation report, drawn by `plotters` through its SVG backend (text
//! as `<text>` elements, so no font library is needed).
//!
//! [`figure`] lays out [`Panel`]s in a grid under a title; each panel has a frame, "nice" ticks
//! (1, 2, 5 x 10^k), light grid lines, axis labels, a title and (for more than one curve) a
//! legend. The ticks and their labels are computed here (`nice_ticks`, `labels`) because
//! plotters' own float labels stop at 5 decimals, which prints the sub-micrometre errors of the
//! ideal robot as 0. Non-finite points are skipped (they break the line), long series are
//! decimated (min/max per bucket, so spikes survive), and the output is deterministic.

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One curve.
pub struct Series<'a> {
    /// Legend text.
    pub label: &'a str,
    /// The `(x, y)` points, drawn in order; non-finite points are skipped and break the line.
    pub points: &'a [(f64, f64)],
}

/// One panel (sub-plot): title, axis labels with units, curves.
pub struct Panel<'a> {
    /// Title above the plot area.
    pub title: &'a str,
    /// Label of the x axis, with its unit (e.g. `"time [s]"`).
    pub x_label: &'a str,
    /// Label of the y axis, with its unit (drawn rotated).
    pub y_label: &'a str,
    /// The curves, coloured in order from a fixed colour-blind friendly palette.
    pub series: Vec<Series<'a>>,
}

/// A failure of the drawing backend (plotters' error, as text).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FigureError(pub String);

impl std::fmt::Display for FigureError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "drawing a figure: {}", self.0)
    }
}

impl std::error::Error for FigureError {}

fn drawing(e: impl std::fmt::Display) -> FigureError {
    FigureError(e.to_string())
}

/// Panel size in px.
const PW: u32 = 480;
const PH: u32 = 300;
/// Height of the figure title band.
const TITLE_H: u32 = 40;
/// Most points kept per series (after decimation).
const MAX_POINTS: usize = 2000;
/// Okabe-Ito colours; series past the palette are drawn dashed.
const PALETTE: [RGBColor; 7] = [
    RGBColor(0x00, 0x72, 0xB2),
    RGBColor(0xD5, 0x5E, 0x00),
    RGBColor(0x00, 0x9E, 0x73),
    RGBColor(0xCC, 0x79, 0xA7),
    RGBColor(0xE6, 0x9F, 0x00),
    RGBColor(0x56, 0xB4, 0xE9),
    RGBColor(0x00, 0x00, 0x00),
];
/// Frame, ticks and tick labels.
pub(crate) const INK: RGBColor = RGBColor(0x33, 0x33, 0x33);
/// Grid lines.
const GRID: RGBColor = RGBColor(0xec, 0xec, 0xec);
pub(crate) const FONT: &str = "sans-serif";
/// Plotters writes a font of size `s` as `s / 1.24` px: the sizes below give 18 px for the
/// figure title, 13 px for panel titles, 12 px for axis labels and 11 px for ticks and legends.
const TITLE_PX: f64 = 22.3;
const PANEL_TITLE_PX: f64 = 16.1;
const AXIS_PX: f64 = 14.9;
const TICK_PX: f64 = 13.6;
/// Approximate glyph width of the 11 px tick font, to size the y label area.
pub(crate) const CHAR_W: f64 = 6.3;

/// A figure of panels laid out in a grid of `columns` columns, with an overall title.
/// Returns the SVG document. Deterministic (same input -> same bytes).
///
/// `columns = 0` is treated as 1, and more columns than panels as one column per panel.
///
/// # Errors
/// A failure of plotters' SVG backend (none is expected when drawing into memory).
pub fn figure(title: &str, panels: &[Panel<'_>], columns: usize) -> Result<String, FigureError> {
    let cols = columns.clamp(1, panels.len().max(1));
    let rows = panels.len().div_ceil(cols);
    let size = (cols as u32 * PW, TITLE_H + rows as u32 * PH);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(drawing)?;
        let (band, body) = root.split_vertically(TITLE_H);
        let title = &xml_text(title);
        let style = (FONT, TITLE_PX)
            .into_font()
            .style(FontStyle::Bold)
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Center));
        band.draw_text(title, &style, (size.0 as i32 / 2, 22))
            .map_err(drawing)?;
        if rows > 0 {
            for (area, p) in body.split_evenly((rows, cols)).iter().zip(panels) {
                panel(area, p)?;
            }
        }
        root.present().map_err(drawing)?;
    }
    Ok(svg)
}

/// Draws one panel into `area`.
fn panel(area: &DrawingArea<SVGBackend<'_>, Shift>, p: &Panel<'_>) -> Result<(), FigureError> {
    let curves: Vec<Vec<Vec<(f64, f64)>>> = p.series.iter().map(|c| runs(c.points)).collect();
    let all = || curves.iter().flatten().flatten();
    let (xr, yr) = (
        axis_range(all().map(|q| q.0)),
        axis_range(all().map(|q| q.1)),
    );
    let (x0, x1, xt) = nice_ticks(xr.0, xr.1);
    let (y0, y1, yt) = nice_ticks(yr.0, yr.1);
    let (xl, yl) = (labels(&xt), labels(&yt));
    let widest = yl.iter().map(|l| l.chars().count()).max().unwrap_or(1) as f64;
    let (title, x_desc, y_desc) = (xml_text(p.title), xml_text(p.x_label), xml_text(p.y_label));
    let mut chart = ChartBuilder::on(area)
        .caption(
            title,
            (FONT, PANEL_TITLE_PX).into_font().style(FontStyle::Bold),
        )
        .margin_top(4)
        .margin_right(16)
        .margin_left(6)
        .x_label_area_size(40)
        .y_label_area_size((26.0 + CHAR_W * widest).clamp(44.0, 144.0) as u32)
        .build_cartesian_2d(Axis::new(x0, x1, &xt), Axis::new(y0, y1, &yt))
        .map_err(drawing)?;
    // Plotters hands back the key points given above: look their labels up.
    let label = |ticks: &[f64], names: &[String], v: f64| {
        let i = ticks.iter().position(|t| *t == v);
        i.and_then(|i| names.get(i).cloned())
            .unwrap_or_else(|| format!("{v}"))
    };
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .axis_desc_style((FONT, AXIS_PX).into_font().color(&BLACK))
        .label_style((FONT, TICK_PX).into_font().color(&INK))
        .bold_line_style(GRID)
        .light_line_style(TRANSPARENT)
        .axis_style(INK)
        .x_label_formatter(&|v| label(&xt, &xl, *v))
        .y_label_formatter(&|v| label(&yt, &yl, *v))
        .draw()
        .map_err(drawing)?;
    // Close the frame: the mesh draws the left and bottom axes.
    let frame = PathElement::new(vec![(x0, y1), (x1, y1), (x1, y0)], INK.stroke_width(1));
    chart.plotting_area().draw(&frame).map_err(drawing)?;
    for (i, (series, runs)) in p.series.iter().zip(&curves).enumerate() {
        let style = PALETTE[i % PALETTE.len()].stroke_width(2);
        let dashed = i >= PALETTE.len();
        // The first element drawn carries the legend entry (an empty series still gets one).
        let mut legend = Some(xml_text(series.label));
        let empty: &[(f64, f64)] = &[];
        let parts = runs.iter().map(Vec::as_slice);
        for run in parts.chain(runs.is_empty().then_some(empty)) {
            let anno = match run {
                [q] => chart.draw_series(std::iter::once(Circle::new(*q, 3, style.filled()))),
                _ if dashed => {
                    chart.draw_series(DashedLineSeries::new(run.iter().copied(), 6, 3, style))
                }
                _ => chart.draw_series(LineSeries::new(run.iter().copied(), style)),
            }
            .map_err(drawing)?;
            if let Some(text) = legend.take() {
                anno.label(text)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
        }
    }
    if p.series.len() > 1 {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .margin(8)
            .legend_area_size(26)
            .label_font((FONT, TICK_PX).into_font().color(&BLACK))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(0x99, 0x99, 0x99))
            .draw()
            .map_err(drawing)?;
    }
    Ok(())
}

/// `t` without the control characters that XML 1.0 does not allow (plotters escapes the rest).
pub(crate) fn xml_text(t: &str) -> String {
    t.chars()
        .filter(|c| !c.is_control() || matches!(c, '\t' | '\n' | '\r'))
        .collect()
}

/// `t` as XML character data, for SVG written by hand (plotters escapes its texts the same
/// way).
pub(crate) fn xml_escape(t: &str) -> String {
    let mut out = String::with_capacity(t.len());
    for c in xml_text(t).chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(c),
        }
    }
    out
}

/// A linear `f64` axis over `lo..hi` whose ticks and grid lines are `ticks` (and no minor
/// lines).
struct Axis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl Axis {
    fn new(lo: f64, hi: f64, ticks: &[f64]) -> Self {
        Axis {
            lo,
            hi,
            ticks: ticks.to_vec(),
        }
    }
}

impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let t = (value - self.lo) / (self.hi - self.lo);
        let px = (f64::from(limit.1 - limit.0) * t + 1e-3).floor();
        // Clamped so that a point far outside cannot overflow; NaN casts to 0.
        limit.0.saturating_add(px.clamp(-1e6, 1e6) as i32)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// Splits a series into runs of finite points (clamped to +-1e300 so ranges cannot overflow),
/// each decimated so the series keeps at most about [`MAX_POINTS`] points.
fn runs(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let ok = |&(x, y): &(f64, f64)| x.is_finite() && y.is_finite();
    let n = points.iter().filter(|q| ok(q)).count();
    let bucket = n.div_ceil(MAX_POINTS / 2).max(1);
    points
        .split(|q| !ok(q))
        .filter(|r| !r.is_empty())
        .map(|r| {
            let r: Vec<_> = r
                .iter()
                .map(|&(x, y)| (x.clamp(-1e300, 1e300), y.clamp(-1e300, 1e300)))
                .collect();
            decimate(&r, bucket)
        })
        .collect()
}

/// Keeps, per bucket of `bucket` consecutive points, the lowest and highest point (in order),
/// plus the run's first and last points.
fn decimate(run: &[(f64, f64)], bucket: usize) -> Vec<(f64, f64)> {
    if bucket <= 1 {
        return run.to_vec();
    }
    let mut out = Vec::new();
    let last = run.len().div_ceil(bucket).saturating_sub(1);
    for (k, chunk) in run.chunks(bucket).enumerate() {
        let (mut lo, mut hi) = (0, 0);
        for (i, q) in chunk.iter().enumerate() {
            if q.1 < chunk[lo].1 {
                lo = i;
            }
            if q.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let mut idx = vec![lo.min(hi), lo.max(hi)];
        if k == 0 {
            idx.push(0);
        }
        if k == last {
            idx.push(chunk.len() - 1);
        }
        idx.sort_unstable();
        idx.dedup();
        out.extend(idx.into_iter().map(|i| chunk[i]));
    }
    out
}

/// Data range with 5% padding; a flat (or empty) range becomes a symmetric one around the value.
fn axis_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if lo > hi {
        return (-0.05, 1.05);
    }
    let span = hi - lo;
    if span <= (1e-9 * lo.abs().max(hi.abs())).max(1e-300) {
        let m = (lo + hi) / 2.0;
        let d = if m.abs() < 1e-300 { 1.0 } else { m.abs() * 0.1 };
        return (m - d, m + d);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// Tick values for `[lo, hi]` (requires `lo < hi`, finite): 4-8 multiples of a 1/2/5 x 10^k step,
/// as close to 5-6 ticks as possible. Returns the (possibly extended) range and the ticks.
pub(crate) fn nice_ticks(lo: f64, hi: f64) -> (f64, f64, Vec<f64>) {
    if !(lo < hi && (hi - lo).is_finite()) {
        return (lo, hi, Vec::new());
    }
    let mag = 10f64.powi(((hi - lo) / 10.0).log10().floor() as i32);
    // Tick indices, tolerant to rounding (0.9 / 0.1 = 9.000000000000002).
    let first = |v: f64, s: f64| (v / s - 1e-9).ceil();
    let last = |v: f64, s: f64| (v / s + 1e-9).floor();
    let count = |s: f64| last(hi, s) - first(lo, s) + 1.0;
    let steps = [1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0].map(|m| m * mag);
    let best = steps
        .iter()
        .filter(|&&s| (4.0..=8.0).contains(&count(s)))
        .min_by_key(|&&s| (2.0 * count(s) - 11.0).abs() as i64);
    let (mut lo, mut hi) = (lo, hi);
    let step = match best {
        Some(&s) => s,
        None => {
            // Only 3 ticks fit at the next larger step: extend the range to one more tick.
            let s = steps
                .iter()
                .copied()
                .find(|&s| count(s) <= 8.0)
                .unwrap_or(steps[6]);
            let (below, above) = ((first(lo, s) - 1.0) * s, (last(hi, s) + 1.0) * s);
            if lo - below < above - hi {
                lo = below;
            } else {
                hi = above;
            }
            s
        }
    };
    if !(step.is_finite() && step > 0.0) {
        return (lo, hi, vec![lo, hi]);
    }
    let i0 = first(lo, step);
    let n = (last(hi, step) - i0 + 1.0).clamp(0.0, 20.0) as usize;
    let ticks: Vec<f64> = (0..n)
        .map(|k| {
            let v = (i0 + k as f64) * step;
            if v.abs() < step * 1e-9 { 0.0 } else { v }
        })
        .collect();
    let (t0, t1) = (ticks.first().copied(), ticks.last().copied());
    let lo = t0.map_or(lo, |t| lo.min(t));
    let hi = t1.map_or(hi, |t| hi.max(t));
    (lo, hi, ticks)
}

/// Compact tick labels: fixed notation with just enough decimals for the step, or `2.5e-6`
/// style for tiny or huge values; never `-0`.
pub(crate) fn labels(ticks: &[f64]) -> Vec<String> {
    let step = match ticks {
        [a, b, ..] => (b - a).abs(),
        _ => 1.0,
    };
    let big = ticks.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let sci = !(1e-3..1e5).contains(&big);
    let e_step = step.log10().floor();
    let trim = |m: &str| -> String {
        if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            m.to_string()
        }
    };
    ticks
        .iter()
        .map(|&v| {
            let l = if v == 0.0 {
                "0".to_string()
            } else if sci {
                let p = (v.abs().log10().floor() - e_step).clamp(0.0, 15.0) as usize;
                let s = format!("{v:.p$e}");
                match s.split_once('e') {
                    Some((m, e)) => format!("{}e{e}", trim(m)),
                    None => s,
                }
            } else {
                let d = (-e_step).clamp(0.0, 15.0) as usize;
                trim(&format!("{v:.d$}"))
            };
            if l.parse::<f64>() == Ok(0.0) {
                "0".to_string()
            } else {
                l
            }
        })
        .collect()
}

/// The nice ticks of `lo..hi` that lie inside it (for an axis whose range must stay `lo..hi`),
/// with their labels.
pub(crate) fn ticks_inside(lo: f64, hi: f64) -> Vec<(f64, String)> {
    let eps = (hi - lo).abs() * 1e-9;
    let ticks: Vec<f64> = (nice_ticks(lo, hi).2.into_iter())
        .filter(|v| *v >= lo - eps && *v <= hi + eps)
        .collect();
    let names = labels(&ticks);
    ticks.into_iter().zip(names).collect()
}

/// Ticks of a log10 colour bar over `lo..hi` (decades): decades when two or more fit (at most
/// 7), else 1, 2, 5 x 10^k, else the values' own nice ticks placed at their logarithms.
pub(crate) fn log_ticks(lo: f64, hi: f64) -> Vec<(f64, String)> {
    let eps = 1e-9;
    let (k0, k1) = ((lo - eps).ceil(), (hi + eps).floor());
    if k1 - k0 >= 1.0 {
        let step = ((k1 - k0 + 1.0) / 7.0).ceil().max(1.0);
        let n = ((k1 - k0) / step).floor().clamp(0.0, 7.0) as usize + 1;
        let tick = |i: usize| k0 + i as f64 * step;
        return (0..n)
            .map(|i| (tick(i), power_label(1, tick(i) as i32)))
            .collect();
    }
    let mut out = Vec::new();
    for k in (lo.floor() as i32)..=(hi.ceil() as i32) {
        for m in [1u8, 2, 5] {
            let v = f64::from(m).log10() + f64::from(k);
            if lo - eps <= v && v <= hi + eps {
                out.push((v, power_label(m, k)));
            }
        }
    }
    if out.len() >= 2 {
        return out;
    }
    // Less than a factor of about 2.5 in all: linear ticks.
    (ticks_inside(10f64.powf(lo), 10f64.powf(hi)).into_iter())
        .filter(|(v, _)| *v > 0.0)
        .map(|(v, l)| (v.log10(), l))
        .collect()
}

/// `m x 10^k` as a tick label: fixed notation from 0.001 to 50000, else `2e-6` style.
fn power_label(m: u8, k: i32) -> String {
    match k {
        0..=4 => format!("{m}{}", "0".repeat(k.unsigned_abs() as usize)),
        -3..=-1 => format!("0.{}{m}", "0".repeat((k.unsigned_abs() - 1) as usize)),
        _ => format!("{m}e{k}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(points: &[(f64, f64)]) -> String {
        let series = vec![
            Series { label: "a", points },
            Series {
                label: "b <&> \"c\"",
                points: &[],
            },
        ];
        let p = Panel {
            title: "t",
            x_label: "x [s]",
            y_label: "y [m]",
            series,
        };
        figure("T & U", &[p], 2).expect("drawn")
    }

    #[test]
    fn valid_document() {
        let s = one(&[(0.0, 1.0), (1.0, 2.0)]);
        assert!(s.starts_with("<svg"), "{s}");
        assert!(s.trim_end().ends_with("</svg>"), "{s}");
        assert!(
            s.contains("T &amp; U") && s.contains("b &lt;&amp;&gt;"),
            "{s}"
        );
        assert!(!s.contains("T & U") && !s.contains("<&>"));
        let bell = figure("ring\u{7}", &[], 1).expect("drawn");
        assert!(bell.contains("ring") && !bell.contains('\u{7}'));
        // Plotters writes each text on a line of its own.
        for text in [
            "T &amp; U",
            "t",
            "x [s]",
            "y [m]",
            "a",
            "b &lt;&amp;&gt; &quot;c&quot;",
        ] {
            assert!(s.contains(&format!("\n{text}\n")), "{text}");
        }
        let empty = figure("only", &[], 0).expect("drawn");
        assert!(empty.starts_with("<svg") && empty.trim_end().ends_with("</svg>"));
        assert!(empty.contains("only"));
    }

    #[test]
    fn no_nan() {
        let nan = f64::NAN;
        for pts in [
            vec![(nan, nan)],
            vec![(0.0, nan), (1.0, f64::INFINITY), (2.0, 3.0), (nan, 1.0)],
            vec![(0.0, 0.0), (1.0, 0.0)],
            vec![(5.0, 7.0)],
            vec![(-1e308, 1e308), (1e308, -1e308)],
            vec![(0.0, 1e-310), (1.0, 2e-310)],
        ] {
            let s = one(&pts);
            assert!(!s.contains("NaN") && !s.contains("inf"), "{s}");
        }
    }

    #[test]
    fn nice() {
        for (lo, hi) in [
            (0.0, 1.0),
            (-3.3, 7.1),
            (1.0, 18.0),
            (1e-7, 3e-6),
            (-0.05, 0.05),
            (2e3, 9e5),
        ] {
            let (a, b, t) = nice_ticks(lo, hi);
            assert!((4..=8).contains(&t.len()), "{lo} {hi} {t:?}");
            assert!(a <= lo && b >= hi && t.iter().all(|&v| v >= a && v <= b));
            let step = t[1] - t[0];
            let m = step / 10f64.powf(step.log10().floor());
            assert!(
                [1.0, 2.0, 5.0].iter().any(|k| (m - k).abs() < 1e-6),
                "{step}"
            );
        }
        // A sweep over scales and offsets: always 4-8 ticks inside the returned range.
        for e in -15..15 {
            for k in 1..60 {
                let (lo, hi) = (
                    (k as f64 * 0.37).sin() * 0.3 * 10f64.powi(e),
                    (k as f64 * 0.11 + 0.2) * 10f64.powi(e),
                );
                let (a, b, t) = nice_ticks(lo, hi);
                assert!(
                    (4..=8).contains(&t.len()) && a <= t[0] && t[t.len() - 1] <= b,
                    "{lo} {hi} {t:?}"
                );
            }
        }
        assert_eq!(
            labels(&nice_ticks(-0.05, 0.05).2),
            ["-0.04", "-0.02", "0", "0.02", "0.04"]
        );
        assert_eq!(
            labels(&[0.0, 1e-6, 2e-6, 3e-6]),
            ["0", "1e-6", "2e-6", "3e-6"]
        );
        assert_eq!(labels(&[-1.0, -0.5, 0.0, 0.5]), ["-1", "-0.5", "0", "0.5"]);
        assert_eq!(labels(&[2e5, 4e5, 6e5]), ["2e5", "4e5", "6e5"]);
    }

    #[test]
    fn inside_and_log_ticks() {
        let names = |t: Vec<(f64, String)>| t.into_iter().map(|(_, l)| l).collect::<Vec<_>>();
        assert_eq!(
            names(ticks_inside(-100.0, 100.0)),
            ["-100", "-50", "0", "50", "100"]
        );
        assert_eq!(names(log_ticks(-2.2, 0.3)), ["0.01", "0.1", "1"]);
        let decades = ["1e-12", "1e-9", "1e-6", "0.001", "1", "1000"];
        assert_eq!(names(log_ticks(-12.0, 3.0)), decades);
        assert_eq!(names(log_ticks(-0.9, -0.05)), ["0.2", "0.5"]);
        assert_eq!(
            names(log_ticks(0.0, 0.2)),
            ["1", "1.1", "1.2", "1.3", "1.4", "1.5"]
        );
        assert_eq!([power_label(5, -7), power_label(2, 4)], ["5e-7", "20000"]);
        assert_eq!(xml_escape("a<&>\"'\u{7}"), "a&lt;&amp;&gt;&quot;&apos;");
    }

    #[test]
    fn deterministic() {
        let pts: Vec<_> = (0..100).map(|i| (i as f64, (i as f64).sin())).collect();
        assert_eq!(one(&pts), one(&pts));
    }

    #[test]
    fn decimation_keeps_spike() {
        let mut pts: Vec<_> = (0..20_000).map(|i| (i as f64 * 1e-3, 0.0)).collect();
        pts[12_345].1 = 50.0;
        let r = runs(&pts);
        let kept: usize = r.iter().map(Vec::len).sum();
        assert!(kept <= MAX_POINTS + 2, "{kept}");
        assert!(r.iter().flatten().any(|q| q.1 == 50.0));
        assert_eq!(r[0].first(), pts.first());
        assert_eq!(r[0].last(), pts.last());
    }
}
