//! Minimal SVG line charts for the simulation report (no dependencies).
//!
//! [`figure`] lays out [`Panel`]s in a grid; each panel has a frame, "nice" ticks (1, 2, 5 x 10^k),
//! light grid lines, axis labels, a title and (for more than one curve) a legend. Non-finite
//! points are skipped (they break the line), long series are decimated (min/max per bucket, so
//! spikes survive), and the output is deterministic.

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

/// Panel size in px.
const PW: f64 = 480.0;
const PH: f64 = 300.0;
/// Height of the figure title band.
const TITLE_H: f64 = 40.0;
/// Most points kept per series (after decimation).
const MAX_POINTS: usize = 2000;
/// Okabe-Ito colours; series past the palette are drawn dashed.
const PALETTE: [&str; 7] = [
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000",
];
/// Approximate glyph width of the 11 px tick/legend font.
const CHAR_W: f64 = 6.3;

/// A figure of panels laid out in a grid of `columns` columns, with an overall title.
/// Returns the SVG document as a String. Deterministic (same input -> same bytes).
///
/// `columns = 0` is treated as 1, and more columns than panels as one column per panel.
pub fn figure(title: &str, panels: &[Panel<'_>], columns: usize) -> String {
    let cols = columns.clamp(1, panels.len().max(1));
    let rows = panels.len().div_ceil(cols);
    let (w, h) = (cols as f64 * PW, TITLE_H + rows as f64 * PH);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" \
         viewBox=\"0 0 {0} {1}\" font-family=\"Helvetica, Arial, sans-serif\">\n\
         <rect width=\"{0}\" height=\"{1}\" fill=\"#ffffff\"/>\n\
         <text x=\"{2}\" y=\"26\" font-size=\"18\" font-weight=\"bold\" text-anchor=\"middle\" \
         fill=\"#000000\">{3}</text>\n",
        num(w),
        num(h),
        num(w / 2.0),
        esc(title)
    );
    for (i, p) in panels.iter().enumerate() {
        let (ox, oy) = ((i % cols) as f64 * PW, TITLE_H + (i / cols) as f64 * PH);
        panel(&mut s, p, ox, oy);
    }
    s.push_str("</svg>\n");
    s
}

/// Appends one panel whose top-left corner is at `(ox, oy)`.
fn panel(s: &mut String, p: &Panel<'_>, ox: f64, oy: f64) {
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
    // Plot area (absolute coordinates).
    let left = ox + (32.0 + CHAR_W * widest).clamp(50.0, 150.0);
    let (right, top, bottom) = (ox + PW - 16.0, oy + 30.0, oy + PH - 44.0);
    let sx = |x: f64| left + (x - x0) / (x1 - x0) * (right - left);
    let sy = |y: f64| bottom - (y - y0) / (y1 - y0) * (bottom - top);

    s.push_str("<g>\n");
    // Grid, ticks and tick labels.
    for (&v, l) in xt.iter().zip(&xl) {
        let x = num(sx(v));
        s.push_str(&format!(
            "<line x1=\"{x}\" y1=\"{t}\" x2=\"{x}\" y2=\"{b}\" stroke=\"#e4e4e4\"/>\n\
             <line x1=\"{x}\" y1=\"{b}\" x2=\"{x}\" y2=\"{b5}\" stroke=\"#333333\"/>\n\
             <text x=\"{x}\" y=\"{ty}\" font-size=\"11\" text-anchor=\"middle\" \
             fill=\"#333333\">{l}</text>\n",
            t = num(top),
            b = num(bottom),
            b5 = num(bottom + 5.0),
            ty = num(bottom + 17.0),
        ));
    }
    for (&v, l) in yt.iter().zip(&yl) {
        let y = num(sy(v));
        s.push_str(&format!(
            "<line x1=\"{l0}\" y1=\"{y}\" x2=\"{r}\" y2=\"{y}\" stroke=\"#e4e4e4\"/>\n\
             <line x1=\"{l5}\" y1=\"{y}\" x2=\"{l0}\" y2=\"{y}\" stroke=\"#333333\"/>\n\
             <text x=\"{tx}\" y=\"{y}\" dy=\"0.35em\" font-size=\"11\" text-anchor=\"end\" \
             fill=\"#333333\">{l}</text>\n",
            l0 = num(left),
            r = num(right),
            l5 = num(left - 5.0),
            tx = num(left - 7.0),
        ));
    }
    // Frame, title and axis labels.
    s.push_str(&format!(
        "<rect x=\"{l}\" y=\"{t}\" width=\"{w}\" height=\"{h}\" fill=\"none\" stroke=\"#333333\"/>\n\
         <text x=\"{cx}\" y=\"{ty}\" font-size=\"13\" font-weight=\"bold\" text-anchor=\"middle\" \
         fill=\"#000000\">{title}</text>\n\
         <text x=\"{cx}\" y=\"{xy}\" font-size=\"12\" text-anchor=\"middle\" \
         fill=\"#000000\">{xlab}</text>\n\
         <text transform=\"translate({yx} {cy}) rotate(-90)\" font-size=\"12\" \
         text-anchor=\"middle\" fill=\"#000000\">{ylab}</text>\n",
        l = num(left),
        t = num(top),
        w = num(right - left),
        h = num(bottom - top),
        cx = num((left + right) / 2.0),
        ty = num(oy + 20.0),
        xy = num(bottom + 35.0),
        yx = num(ox + 18.0),
        cy = num((top + bottom) / 2.0),
        title = esc(p.title),
        xlab = esc(p.x_label),
        ylab = esc(p.y_label),
    ));
    // Curves.
    for (i, c) in curves.iter().enumerate() {
        let mut d = String::new();
        for run in c {
            if let [(x, y)] = run[..] {
                // A lone point (no neighbour to draw a line to): a dot.
                s.push_str(&format!(
                    "<circle cx=\"{}\" cy=\"{}\" r=\"2.5\" fill=\"{}\"/>\n",
                    num(sx(x)),
                    num(sy(y)),
                    color(i)
                ));
                continue;
            }
            for (j, &(x, y)) in run.iter().enumerate() {
                d.push(if j == 0 { 'M' } else { 'L' });
                d.push_str(&format!("{} {}", num(sx(x)), num(sy(y))));
            }
        }
        if !d.is_empty() {
            s.push_str(&format!(
                "<path d=\"{d}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\" \
                 stroke-linejoin=\"round\"{}/>\n",
                color(i),
                dash(i)
            ));
        }
    }
    // Legend, top-right inside the plot area.
    if p.series.len() > 1 {
        let longest = p
            .series
            .iter()
            .map(|c| c.label.chars().count())
            .max()
            .unwrap_or(0);
        let (lw, lh) = (
            34.0 + CHAR_W * longest as f64,
            8.0 + 16.0 * p.series.len() as f64,
        );
        let (lx, ly) = (right - 8.0 - lw, top + 8.0);
        s.push_str(&format!(
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#ffffff\" \
             fill-opacity=\"0.85\" stroke=\"#999999\"/>\n",
            num(lx),
            num(ly),
            num(lw),
            num(lh)
        ));
        for (i, c) in p.series.iter().enumerate() {
            let y = ly + 12.0 + 16.0 * i as f64;
            s.push_str(&format!(
                "<line x1=\"{}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"{}\" stroke-width=\"2\"{}/>\n\
                 <text x=\"{}\" y=\"{y}\" dy=\"0.35em\" font-size=\"11\" fill=\"#000000\">{}</text>\n",
                num(lx + 6.0),
                num(lx + 24.0),
                color(i),
                dash(i),
                num(lx + 28.0),
                esc(c.label),
                y = num(y),
            ));
        }
    }
    s.push_str("</g>\n");
}

fn color(i: usize) -> &'static str {
    PALETTE[i % PALETTE.len()]
}

fn dash(i: usize) -> &'static str {
    if i >= PALETTE.len() {
        " stroke-dasharray=\"6 3\""
    } else {
        ""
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
fn nice_ticks(lo: f64, hi: f64) -> (f64, f64, Vec<f64>) {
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
fn labels(ticks: &[f64]) -> Vec<String> {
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

/// A coordinate with at most 2 decimals (non-finite becomes 0), without trailing zeros or `-0`.
fn num(v: f64) -> String {
    let v = if v.is_finite() {
        (v * 100.0).round() / 100.0
    } else {
        0.0
    };
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// Escapes XML text; drops control characters that XML 1.0 does not allow.
fn esc(t: &str) -> String {
    let mut s = String::with_capacity(t.len());
    for c in t.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&apos;"),
            c if c.is_control() && !matches!(c, '\t' | '\n' | '\r') => {}
            c => s.push(c),
        }
    }
    s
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
        figure("T & U", &[p], 2)
    }

    #[test]
    fn valid_document() {
        let s = one(&[(0.0, 1.0), (1.0, 2.0)]);
        assert!(s.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
        assert!(s.ends_with("</svg>\n"));
        assert!(s.contains("T &amp; U") && s.contains("b &lt;&amp;&gt; &quot;c&quot;"));
        assert!(!s.contains("T & U"));
        let empty = figure("only", &[], 0);
        assert!(empty.starts_with("<svg") && empty.ends_with("</svg>\n") && empty.contains("only"));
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
        assert_eq!(num(-0.001), "0");
        assert_eq!(num(1.005_1), "1.01");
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
