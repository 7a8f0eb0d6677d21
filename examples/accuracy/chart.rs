//! The time-versus-error scatter chart of `results/accuracy.svg`, written as SVG text, and the
//! Pareto front it marks.
//!
//! Both axes are logarithmic (times from a fraction of a millisecond to tens of them, errors
//! over three decades). A point whose error is zero cannot sit on a log axis: it is drawn on
//! the bottom edge of the plot and its legend entry says "0".

use std::fmt::Write;

/// One point of a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Legend text.
    pub label: String,
    /// Host time per frame in milliseconds (x).
    pub time_ms: f64,
    /// Error (y), in LSB.
    pub error: f64,
    /// A peer renderer (drawn as a square) rather than a fixel setting (a circle).
    pub peer: bool,
}

/// One panel: a scene's points.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Title above the plot.
    pub title: String,
    /// The points.
    pub points: Vec<Point>,
}

/// The Pareto front of `points` (`(x, y)`, both to be minimised): the indices of the points no
/// other point dominates, sorted by `x` (then `y`). `j` dominates `i` when `x_j <= x_i`,
/// `y_j <= y_i` and one of the two is strictly smaller; equal points do not dominate each
/// other, so both stay on the front. Points with a NaN coordinate are never on it.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let dominates = |j: usize, i: usize| {
        let (a, b) = (points[j], points[i]);
        a.0 <= b.0 && a.1 <= b.1 && (a.0 < b.0 || a.1 < b.1)
    };
    let mut front: Vec<usize> = (0..points.len())
        .filter(|&i| !points[i].0.is_nan() && !points[i].1.is_nan())
        .filter(|&i| !(0..points.len()).any(|j| j != i && dominates(j, i)))
        .collect();
    front.sort_by(|&a, &b| {
        points[a]
            .0
            .total_cmp(&points[b].0)
            .then(points[a].1.total_cmp(&points[b].1))
    });
    front
}

/// A log axis over `[lo, hi]` mapped to pixels `[p0, p1]`.
struct LogAxis {
    lo: f64,
    hi: f64,
    p0: f64,
    p1: f64,
}

impl LogAxis {
    /// An axis covering every positive value of `values`, widened to whole 1-2-5 ticks.
    fn covering(values: impl Iterator<Item = f64>, p0: f64, p1: f64) -> LogAxis {
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for v in values.filter(|v| *v > 0.0 && v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if !lo.is_finite() {
            (lo, hi) = (0.1, 1.0);
        }
        let lo = ticks_125(lo / 1.3, lo).first().copied().unwrap_or(lo / 1.3);
        let hi = (hi * 1.3).max(lo * 10.0);
        LogAxis { lo, hi, p0, p1 }
    }

    fn at(&self, v: f64) -> f64 {
        let v = v.max(self.lo);
        let t = (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln());
        self.p0 + t * (self.p1 - self.p0)
    }

    fn ticks(&self) -> Vec<f64> {
        ticks_125(self.lo, self.hi)
    }
}

/// The values `{1, 2, 5}·10^k` in `[lo, hi]`.
fn ticks_125(lo: f64, hi: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut k = lo.log10().floor() as i32 - 1;
    while 10f64.powi(k) <= hi * 1.0001 {
        for m in [1.0, 2.0, 5.0] {
            let v = m * 10f64.powi(k);
            if v >= lo * 0.9999 && v <= hi * 1.0001 {
                out.push(v);
            }
        }
        k += 1;
    }
    out
}

fn fmt_tick(v: f64) -> String {
    if v >= 1.0 {
        format!("{v:.0}")
    } else {
        let digits = (-v.log10()).ceil() as usize;
        format!("{v:.digits$}")
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

const PLOT_W: f64 = 460.0;
const PLOT_H: f64 = 340.0;
const LEGEND_W: f64 = 330.0;
const MARGIN: f64 = 60.0;

/// The chart as SVG text: one panel per row, each a log-log scatter of time (x) against
/// error (y) with numbered points, the Pareto front in red and connected, and a legend;
/// `y_label` names the error.
pub fn svg(panels: &[Panel], title: &str, y_label: &str) -> String {
    let panel_h = PLOT_H + 2.0 * MARGIN;
    let width = MARGIN + PLOT_W + 30.0 + LEGEND_W;
    let height = 40.0 + panel_h * panels.len() as f64;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="11">"#
    );
    let _ = writeln!(
        s,
        r#"<rect width="{width}" height="{height}" fill="white"/><text x="{}" y="24" font-size="15" text-anchor="middle">{}</text>"#,
        width / 2.0,
        escape(title)
    );
    for (k, panel) in panels.iter().enumerate() {
        let top = 40.0 + k as f64 * panel_h + MARGIN * 0.6;
        panel_svg(&mut s, panel, top, y_label);
    }
    s.push_str("</svg>\n");
    s
}

fn panel_svg(s: &mut String, panel: &Panel, top: f64, y_label: &str) {
    let (left, bottom) = (MARGIN, top + PLOT_H);
    let x = LogAxis::covering(panel.points.iter().map(|p| p.time_ms), left, left + PLOT_W);
    let y = LogAxis::covering(panel.points.iter().map(|p| p.error), bottom, top);
    let _ = writeln!(
        s,
        r##"<text x="{}" y="{}" font-size="13" text-anchor="middle">{}</text><rect x="{left}" y="{top}" width="{PLOT_W}" height="{PLOT_H}" fill="none" stroke="#444"/>"##,
        left + PLOT_W / 2.0,
        top - 10.0,
        escape(&panel.title)
    );
    for t in x.ticks() {
        let px = x.at(t);
        let _ = writeln!(
            s,
            r##"<line x1="{px:.1}" y1="{top}" x2="{px:.1}" y2="{bottom}" stroke="#ddd"/><text x="{px:.1}" y="{}" text-anchor="middle">{}</text>"##,
            bottom + 14.0,
            fmt_tick(t)
        );
    }
    for t in y.ticks() {
        let py = y.at(t);
        let _ = writeln!(
            s,
            r##"<line x1="{left}" y1="{py:.1}" x2="{}" y2="{py:.1}" stroke="#ddd"/><text x="{}" y="{:.1}" text-anchor="end">{}</text>"##,
            left + PLOT_W,
            left - 4.0,
            py + 4.0,
            fmt_tick(t)
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">host time per frame, ms (log)</text><text transform="translate({},{}) rotate(-90)" text-anchor="middle">{} (log)</text>"#,
        left + PLOT_W / 2.0,
        bottom + 30.0,
        left - 42.0,
        top + PLOT_H / 2.0,
        escape(y_label)
    );
    let coords: Vec<(f64, f64)> = panel.points.iter().map(|p| (p.time_ms, p.error)).collect();
    let front = pareto_front(&coords);
    let path: Vec<String> = front
        .iter()
        .map(|&i| format!("{:.1},{:.1}", x.at(coords[i].0), y.at(coords[i].1)))
        .collect();
    if path.len() > 1 {
        let _ = writeln!(
            s,
            r##"<polyline points="{}" fill="none" stroke="#c00" stroke-width="1.5" stroke-dasharray="5,3"/>"##,
            path.join(" ")
        );
    }
    for (i, p) in panel.points.iter().enumerate() {
        let (px, py) = (x.at(p.time_ms), y.at(p.error));
        let color = if front.contains(&i) { "#c00" } else { "#246" };
        if p.peer {
            let _ = writeln!(
                s,
                r#"<rect x="{:.1}" y="{:.1}" width="8" height="8" fill="{color}"/>"#,
                px - 4.0,
                py - 4.0
            );
        } else {
            let _ = writeln!(
                s,
                r#"<circle cx="{px:.1}" cy="{py:.1}" r="4" fill="{color}"/>"#
            );
        }
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" font-size="10" fill="{color}">{}</text>"#,
            px + 5.0,
            py - 4.0,
            i + 1
        );
    }
    // Legend.
    let lx = left + PLOT_W + 30.0;
    let line_h = (PLOT_H / panel.points.len().max(1) as f64).min(14.0);
    let _ = writeln!(
        s,
        r##"<text x="{lx}" y="{}" font-size="10" fill="#c00">red: on the Pareto front (dashed line)</text>"##,
        top - 2.0
    );
    for (i, p) in panel.points.iter().enumerate() {
        let color = if front.contains(&i) { "#c00" } else { "#246" };
        let err = if p.error > 0.0 {
            format!("{:.3}", p.error)
        } else {
            String::from("0")
        };
        let _ = writeln!(
            s,
            r#"<text x="{lx}" y="{:.1}" font-size="10" fill="{color}">{}. {} ({:.3} ms, {err})</text>"#,
            top + 12.0 + i as f64 * line_h,
            i + 1,
            escape(&p.label),
            p.time_ms
        );
    }
}
