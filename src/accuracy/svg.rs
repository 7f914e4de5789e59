//! A minimal self-contained SVG writer for log–log line plots with error bars: axes with
//! decade ticks, axis labels (with units), a legend with a distinct colour (and, past twelve
//! curves, dash pattern) per curve, and hollow markers where a point is within two standard
//! errors of zero (noise-dominated). Enough for the study's figures; the shared plotting
//! module can replace it.

use std::fmt::Write;

/// One curve: points (x, y, standard error of y), drawn as a polyline with markers (hollow
/// where y < 2·SE) and ±1 SE bars (cut at y/10 below: a log axis cannot show an interval that
/// reaches 0); points with y ≤ 0 cannot be drawn on a log axis and are skipped.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// (x, y, stderr of y).
    pub points: Vec<(f64, f64, f64)>,
}

/// A log–log plot.
#[derive(Debug, Clone)]
pub struct LogLogPlot {
    /// Title above the frame.
    pub title: String,
    /// x-axis label, with its unit.
    pub x_label: String,
    /// y-axis label, with its unit.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
}

/// Twelve distinguishable colours (Tableau 10 and two more), then dash patterns.
const COLORS: [&str; 12] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf",
    "#7f7f7f", "#bcbd22", "#000000", "#aec7e8",
];
const DASHES: [&str; 3] = ["", "6,3", "2,2"];
const W: f64 = 720.0;
const H: f64 = 480.0;
const LEFT: f64 = 80.0;
const RIGHT: f64 = 240.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 60.0;

/// log10 range of the positive finite `values`, padded by a twentieth of the span (at least
/// 0.1 decade) on each side so that no marker sits on the frame.
fn log_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| *v > 0.0 && v.is_finite()) {
        lo = lo.min(v.log10());
        hi = hi.max(v.log10());
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = (0.05 * (hi - lo)).max(0.1);
    (lo - pad, hi + pad)
}

/// Tick values inside the log10 range (lo, hi): the decades, and 2× and 5× them when fewer than
/// three decades fall inside.
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let decades: Vec<i32> = (lo.floor() as i32..=hi.ceil() as i32).collect();
    let inside = |v: f64| (lo..=hi).contains(&v.log10());
    let n = decades.iter().filter(|d| inside(10f64.powi(**d))).count();
    let mult: &[f64] = if n < 3 { &[1.0, 2.0, 5.0] } else { &[1.0] };
    decades
        .iter()
        .flat_map(|d| mult.iter().map(move |m| m * 10f64.powi(*d)))
        .filter(|v| inside(*v))
        .collect()
}

/// A tick label: 1e-3, 2e-3, 5e-3.
fn tick_label(v: f64) -> String {
    let e = v.log10().floor() as i32;
    let m = (v / 10f64.powi(e)).round();
    format!("{m}e{e}")
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

impl LogLogPlot {
    /// The SVG document.
    pub fn to_svg(&self) -> String {
        let pts = || self.series.iter().flat_map(|s| s.points.iter());
        let (x0, x1) = log_range(pts().map(|p| p.0));
        let (y0, y1) = log_range(pts().filter(|p| p.1 > 0.0).map(|p| p.1));
        let (pw, ph) = (W - LEFT - RIGHT, H - TOP - BOTTOM);
        let sx = |x: f64| LEFT + (x.log10() - x0) / (x1 - x0) * pw;
        let sy = |y: f64| TOP + ph - (y.log10() - y0) / (y1 - y0) * ph;
        let mut o = String::new();
        let _ = writeln!(
            o,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{H}\" \
             font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"{W}\" height=\"{H}\" \
             fill=\"white\"/>\n<text x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">{}</text>\n\
             <defs><clipPath id=\"frame\"><rect x=\"{LEFT}\" y=\"{TOP}\" width=\"{pw}\" \
             height=\"{ph}\"/></clipPath></defs>\n\
             <rect x=\"{LEFT}\" y=\"{TOP}\" width=\"{pw}\" height=\"{ph}\" fill=\"none\" stroke=\"black\"/>",
            LEFT + pw / 2.0,
            esc(&self.title)
        );
        for v in log_ticks(x0, x1) {
            let x = sx(v);
            let _ = writeln!(
                o,
                "<line x1=\"{x:.1}\" y1=\"{TOP}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"#ddd\"/>\
                 <text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
                TOP + ph,
                TOP + ph + 18.0,
                tick_label(v)
            );
        }
        for v in log_ticks(y0, y1) {
            let y = sy(v);
            let _ = writeln!(
                o,
                "<line x1=\"{LEFT}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"#ddd\"/>\
                 <text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
                LEFT + pw,
                LEFT - 6.0,
                y + 4.0,
                tick_label(v)
            );
        }
        let _ = writeln!(
            o,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>\n\
             <text transform=\"translate(20,{:.1}) rotate(-90)\" text-anchor=\"middle\">{}</text>",
            LEFT + pw / 2.0,
            H - 15.0,
            esc(&self.x_label),
            TOP + ph / 2.0,
            esc(&self.y_label)
        );
        let lx = LEFT + pw + 12.0;
        let mut legend = String::new();
        o.push_str("<g clip-path=\"url(#frame)\">\n");
        for (i, s) in self.series.iter().enumerate() {
            let c = COLORS[i % COLORS.len()];
            let dash = match DASHES[(i / COLORS.len()) % DASHES.len()] {
                "" => String::new(),
                d => format!(" stroke-dasharray=\"{d}\""),
            };
            let drawn: Vec<&(f64, f64, f64)> = s.points.iter().filter(|p| p.1 > 0.0).collect();
            let line: Vec<String> = drawn
                .iter()
                .map(|p| format!("{:.1},{:.1}", sx(p.0), sy(p.1)))
                .collect();
            let _ = writeln!(
                o,
                "<polyline points=\"{}\" fill=\"none\" stroke=\"{c}\" stroke-width=\"1.5\"{dash}/>",
                line.join(" ")
            );
            for p in drawn {
                let (x, y) = (sx(p.0), sy(p.1));
                if p.2 > 0.0 && p.2.is_finite() {
                    let _ = writeln!(
                        o,
                        "<line x1=\"{x:.1}\" y1=\"{:.1}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"{c}\" \
                         stroke-opacity=\"0.6\"/>",
                        sy((p.1 - p.2).max(p.1 * 0.1)),
                        sy(p.1 + p.2)
                    );
                }
                let fill = if p.1 < 2.0 * p.2 { "white" } else { c };
                let _ = writeln!(
                    o,
                    "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"3.5\" fill=\"{fill}\" stroke=\"{c}\" \
                     stroke-width=\"1.5\"/>"
                );
            }
            let ly = TOP + 10.0 + 18.0 * i as f64;
            let _ = writeln!(
                legend,
                "<line x1=\"{lx:.1}\" y1=\"{ly:.1}\" x2=\"{:.1}\" y2=\"{ly:.1}\" stroke=\"{c}\" \
                 stroke-width=\"2\"{dash}/><circle cx=\"{:.1}\" cy=\"{ly:.1}\" r=\"3.5\" \
                 fill=\"{c}\"/><text x=\"{:.1}\" y=\"{:.1}\">{}</text>",
                lx + 24.0,
                lx + 12.0,
                lx + 30.0,
                ly + 4.0,
                esc(&s.name)
            );
        }
        o.push_str("</g>\n");
        o.push_str(&legend);
        let ly = TOP + 18.0 + 18.0 * self.series.len() as f64;
        let _ = writeln!(
            o,
            "<circle cx=\"{:.1}\" cy=\"{ly:.1}\" r=\"3.5\" fill=\"white\" stroke=\"black\" \
             stroke-width=\"1.5\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\">noise-dominated \
             (|e| &lt; 2 SE)</text>\n<text x=\"{lx:.1}\" y=\"{:.1}\" font-size=\"11\">bars: ±1 SE \
             (lower end cut at y/10)</text>",
            lx + 12.0,
            lx + 30.0,
            ly + 4.0,
            ly + 22.0
        );
        o.push_str("</svg>\n");
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Decade ticks over a wide range; 2× and 5× ticks where fewer than three decades show.
    #[test]
    fn ticks_cover_the_range() {
        let t = log_ticks(-5.1, -1.9);
        assert_eq!(t.len(), 4);
        assert_eq!(tick_label(t[0]), "1e-5");
        let t: Vec<String> = log_ticks(-2.1, -0.9).into_iter().map(tick_label).collect();
        assert_eq!(t, ["1e-2", "2e-2", "5e-2", "1e-1"]);
    }

    #[test]
    fn svg_has_axes_series_and_skips_non_positive_points() {
        let p = LogLogPlot {
            title: "t <1>".into(),
            x_label: "dt (s)".into(),
            y_label: "error".into(),
            series: vec![Series {
                name: "a".into(),
                points: vec![(1e-4, 1e-2, 1e-3), (1e-3, 0.0, 0.0), (1e-2, 1.0, 0.0)],
            }],
        };
        let s = p.to_svg();
        assert!(s.starts_with("<svg") && s.ends_with("</svg>\n"));
        assert!(s.contains("t &lt;1&gt;") && s.contains("dt (s)") && s.contains(">1e-4<"));
        // two drawn points, one legend marker, the legend's noise marker
        assert_eq!(s.matches("<circle").count(), 4);
        // the first point (1e-2 ± 1e-3) is filled; a point within 2 SE of zero is hollow
        assert!(!s.contains("fill=\"white\" stroke=\"#1f77b4\""));
        let mut q = p.clone();
        q.series[0].points[0].2 = 0.02;
        assert!(q.to_svg().contains("fill=\"white\" stroke=\"#1f77b4\""));
    }
}
