//! Rendering a [`Figure`] on a plotters backend.

use super::{Axis, Figure, Mark, Panel, PlotError, Series, PALETTE};
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Font family name the bundled font is registered under.
const FAMILY: &str = "sans-serif";

/// Registers the bundled DejaVu Sans as plotters' `sans-serif` family (once). This crate's
/// plotters draws text with ab_glyph and no system fonts, so anything else that draws with it
/// in the same program needs this first: criterion's plots in the benches, for one.
pub fn register_font() {
    REGISTER.call_once(|| {
        if plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_err() {
            unreachable!("the bundled DejaVu Sans is a valid TrueType font");
        }
    });
}

/// Text sizes scale with the panel: a 800×600 panel gets 22 px axis labels, 18 px ticks.
fn scale(panel: (u32, u32)) -> f64 {
    (panel.0.min(panel.1 * 4 / 3) as f64 / 800.0).max(0.4)
}

/// Height of the caption strip (px): 44 px for one line, 28 px more per further line.
pub(super) fn caption_height(panel: (u32, u32), text: &str) -> u32 {
    let extra = text.lines().count().saturating_sub(1) as f64;
    ((44.0 + 28.0 * extra) * scale(panel)) as u32
}

pub(super) fn render<DB: DrawingBackend>(
    fig: &Figure,
    backend: DB,
    path: &Path,
) -> Result<(), PlotError> {
    register_font();
    let err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    let root = backend.into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let s = scale(fig.panel_size);
    let (body, caption) = if let Some(text) = &fig.caption {
        let (w, h) = root.dim_in_pixel();
        let (body, strip) = root.split_vertically(h - caption_height(fig.panel_size, text));
        for (i, line) in text.lines().enumerate() {
            strip
                .draw(&Text::new(
                    line.to_string(),
                    ((w / 60) as i32, ((10.0 + 28.0 * i as f64) * s) as i32),
                    (FAMILY, 20.0 * s).into_font().color(&BLACK.mix(0.8)),
                ))
                .map_err(|e| err(&e))?;
        }
        (body, Some(strip))
    } else {
        (root.clone(), None)
    };
    let rows = fig.panels.len().div_ceil(fig.columns.max(1));
    let areas = body.split_evenly((rows.max(1), fig.columns.max(1)));
    for (panel, area) in fig.panels.iter().zip(&areas) {
        draw_panel(panel, area, s).map_err(|e| match e {
            PanelError::Empty(m) => PlotError::Empty(format!("{}: {m}", path.display())),
            PanelError::Draw(m) => err(&m),
        })?;
    }
    drop(caption);
    root.present().map_err(|e| err(&e))
}

enum PanelError {
    Empty(String),
    Draw(String),
}

fn draw_panel<DB: DrawingBackend>(
    p: &Panel,
    area: &DrawingArea<DB, Shift>,
    s: f64,
) -> Result<(), PanelError> {
    let xr = range(
        &p.x,
        p.series.iter().flat_map(|se| visible(se, p).map(|q| q.0)),
    )
    .ok_or_else(|| PanelError::Empty(format!("panel {:?}: no point to draw", p.y.label)))?;
    let yr = range(
        &p.y,
        p.series.iter().flat_map(|se| visible(se, p).map(|q| q.1)),
    )
    .ok_or_else(|| PanelError::Empty(format!("panel {:?}: no point to draw", p.y.label)))?;
    let (w, h) = area.dim_in_pixel();
    // the plot area inside the chart's margins, label areas and title (see `chart`)
    let title = if p.title.is_some() { 40.0 } else { 0.0 };
    let plot_px = (
        (w as f64 - (14.0 + 28.0 + 100.0) * s).max(1.0),
        (h as f64 - (2.0 * 14.0 + 70.0 + title) * s).max(1.0),
    );
    let corner = legend_corner(p, xr, yr, legend_extent(p, plot_px, s));
    let lin = |r: (f64, f64)| r.0..r.1;
    // tick labels along each axis: as wide as their characters on x, one line high on y
    let label_font = TICK_FONT * s;
    let log = |r: (f64, f64), axis_px: f64, horizontal: bool| {
        let (bold, light) = log_ticks(r, axis_px, |v| {
            if horizontal {
                tick(v).chars().count() as f64 * DIGIT_EM * label_font
            } else {
                label_font
            }
        });
        (r.0..r.1)
            .log_scale()
            .with_key_points(bold)
            .with_light_points(light)
    };
    let (logx, logy) = (|| log(xr, plot_px.0, true), || log(yr, plot_px.1, false));
    match (p.x.log, p.y.log) {
        (false, false) => chart(p, area, s, corner, lin(xr), lin(yr)),
        (true, false) => chart(p, area, s, corner, logx(), lin(yr)),
        (false, true) => chart(p, area, s, corner, lin(xr), logy()),
        (true, true) => chart(p, area, s, corner, logx(), logy()),
    }
}

/// Ticks of a log axis over `r`, drawn `axis_px` pixels long, whose label at v takes
/// `label_px(v)` pixels along the axis. Labels are proposed at every integer mantissa when the
/// axis spans about a decade, at 1, 2, 5 up to 2.5 decades, at the powers of ten beyond; a
/// proposed label is drawn only where it keeps clear of those drawn before it (powers of ten
/// first, then 2 and 5, then the others, so that 100 wins over 90), otherwise its tick is a
/// minor one. Unlabelled minor ticks stand at every other integer mantissa.
fn log_ticks(r: (f64, f64), axis_px: f64, label_px: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
    let decades = (r.1 / r.0).log10();
    let labelled: &[u32] = if decades <= 1.2 {
        &[1, 2, 3, 4, 5, 6, 7, 8, 9]
    } else if decades <= 2.5 {
        &[1, 2, 5]
    } else {
        &[1]
    };
    let (k0, k1) = (r.0.log10().floor() as i32, r.1.log10().ceil() as i32);
    let mut proposed = Vec::new();
    let mut light = Vec::new();
    for k in k0..=k1 {
        for m in 1..=9u32 {
            // 3 significant digits, so ticks print exactly (2e-5, not 2.0000000000000002e-5)
            let v: f64 = format!("{m}e{k}").parse().expect("a number");
            if v < r.0 || v > r.1 {
                continue;
            }
            if labelled.contains(&m) {
                proposed.push((m, v));
            } else if decades <= 6.0 {
                light.push(v);
            }
        }
    }
    let rank = |m: u32| match m {
        1 => 0,
        2 | 5 => 1,
        _ => 2,
    };
    proposed.sort_by_key(|&(m, _)| rank(m));
    let at = |v: f64| (v / r.0).log10() / decades * axis_px;
    // clear space between two labels: a third of the smaller one's extent
    let clear = |u: f64, v: f64| {
        let (a, b) = (label_px(u), label_px(v));
        (at(u) - at(v)).abs() >= (a + b) / 2.0 + a.min(b) / 3.0
    };
    let mut bold: Vec<f64> = Vec::new();
    for (_, v) in proposed {
        if bold.iter().all(|&u| clear(u, v)) {
            bold.push(v);
        } else if decades <= 6.0 {
            light.push(v);
        }
    }
    bold.sort_by(f64::total_cmp);
    light.sort_by(f64::total_cmp);
    (bold, light)
}

/// The legend's width and height as fractions of the plot area (`plot_px`, pixels), from its
/// longest label and its number of entries at the legend font (19 px × s, glyphs ≈ 0.55 em
/// wide on average) with the margins and the sample mark `chart` draws; at most the whole area.
fn legend_extent(p: &Panel, plot_px: (f64, f64), s: f64) -> (f64, f64) {
    let labels: Vec<&String> = p.series.iter().filter_map(|se| se.label.as_ref()).collect();
    let longest = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0) as f64;
    let width = (2.0 * 8.0 + 30.0 + 8.0) * s + longest * 0.55 * 19.0 * s;
    let height = 2.0 * 8.0 * s + labels.len() as f64 * 1.3 * 19.0 * s;
    (
        (width / plot_px.0 + 0.02).min(1.0),
        (height / plot_px.1 + 0.02).min(1.0),
    )
}

/// The corner of the plot area whose legend-sized box (`extent`: width and height as
/// fractions of the area) covers the fewest points, for the legend.
fn legend_corner(
    p: &Panel,
    xr: (f64, f64),
    yr: (f64, f64),
    extent: (f64, f64),
) -> SeriesLabelPosition {
    let unit = |v: f64, r: (f64, f64), log: bool| {
        if log {
            (v / r.0).ln() / (r.1 / r.0).ln()
        } else {
            (v - r.0) / (r.1 - r.0)
        }
    };
    // candidate boxes in unit coordinates (x0, x1, y0, y1), in order of preference
    let (bw, bh) = extent;
    let (mid0, mid1) = (0.5 - bh / 2.0, 0.5 + bh / 2.0);
    let boxes = [
        (SeriesLabelPosition::UpperLeft, (0.0, bw, 1.0 - bh, 1.0)),
        (
            SeriesLabelPosition::UpperRight,
            (1.0 - bw, 1.0, 1.0 - bh, 1.0),
        ),
        (SeriesLabelPosition::LowerRight, (1.0 - bw, 1.0, 0.0, bh)),
        (SeriesLabelPosition::LowerLeft, (0.0, bw, 0.0, bh)),
        (
            SeriesLabelPosition::MiddleRight,
            (1.0 - bw, 1.0, mid0, mid1),
        ),
        (SeriesLabelPosition::MiddleLeft, (0.0, bw, mid0, mid1)),
    ];
    let mut count = [0usize; 6];
    for se in &p.series {
        let pts: Vec<(f64, f64)> = visible(se, p).collect();
        // sample lines densely enough that a line through a box counts
        let dense: Vec<(f64, f64)> = pts
            .windows(2)
            .flat_map(|w| {
                (0..8).map(move |i| {
                    let f = i as f64 / 8.0;
                    (
                        w[0].0 + f * (w[1].0 - w[0].0),
                        w[0].1 + f * (w[1].1 - w[0].1),
                    )
                })
            })
            .chain(pts.iter().copied())
            .collect();
        for (x, y) in dense {
            let (u, v) = (unit(x, xr, p.x.log), unit(y, yr, p.y.log));
            for (k, (_, b)) in boxes.iter().enumerate() {
                count[k] += (u >= b.0 && u <= b.1 && v >= b.2 && v <= b.3) as usize;
            }
        }
    }
    let best = (0..boxes.len())
        .min_by_key(|&i| count[i])
        .expect("candidates");
    boxes[best].0.clone()
}

/// The points of a series that can be drawn on the panel's axes.
fn visible<'a>(se: &'a Series, p: &'a Panel) -> impl Iterator<Item = (f64, f64)> + 'a {
    se.points.iter().copied().filter(move |&(x, y)| {
        x.is_finite() && y.is_finite() && (!p.x.log || x > 0.0) && (!p.y.log || y > 0.0)
    })
}

/// The axis range: fixed, or the data's padded by 4 % (of the span, or of the decades).
fn range(axis: &Axis, values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    if let Some(r) = axis.range {
        return Some(r);
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return None;
    }
    if axis.log {
        let (a, b) = (lo.log10(), hi.log10());
        let pad = ((b - a) * 0.04).max(0.05);
        Some((10f64.powf(a - pad), 10f64.powf(b + pad)))
    } else {
        let span = hi - lo;
        let pad = if span > 0.0 {
            span * 0.04
        } else if lo != 0.0 {
            lo.abs() * 0.1
        } else {
            1.0
        };
        // a quantity that starts at zero keeps its axis at zero
        let bottom = if lo >= 0.0 && lo - pad < 0.0 {
            0.0
        } else {
            lo - pad
        };
        Some((bottom, hi + pad))
    }
}

/// A tick label: plain decimals in [1e-3, 1e5), otherwise a×10^k written with superscripts.
fn tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let k = v.abs().log10().floor();
    let mant = v / 10f64.powf(k);
    if (1e-3..1e5).contains(&v.abs()) {
        let digits = (-(k as i32) + 3).clamp(0, 6) as usize;
        let s = format!("{v:.digits$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        return s;
    }
    let m = (mant * 100.0).round() / 100.0;
    let exp = crate::text::superscript(k as i32);
    if m == 1.0 {
        format!("10{exp}")
    } else {
        format!("{m}×10{exp}")
    }
}

/// Size of the tick labels (px at scale 1).
const TICK_FONT: f64 = 20.0;

/// Advance of a digit of DejaVu Sans, in em (1303/2048).
const DIGIT_EM: f64 = 0.64;

/// Points above which a line is drawn segment by segment (see `chart`).
const DENSE_LINE: usize = 64;

fn chart<DB, X, Y>(
    p: &Panel,
    area: &DrawingArea<DB, Shift>,
    s: f64,
    corner: SeriesLabelPosition,
    x: X,
    y: Y,
) -> Result<(), PanelError>
where
    DB: DrawingBackend,
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let de = |e: &dyn std::fmt::Display| PanelError::Draw(e.to_string());
    let px = |v: f64| (v * s).round() as i32;
    let mut b = ChartBuilder::on(area);
    b.margin(px(14.0))
        .margin_right(px(28.0))
        .x_label_area_size(px(70.0))
        .y_label_area_size(px(100.0));
    if let Some(t) = &p.title {
        b.caption(t, (FAMILY, 26.0 * s).into_font());
    }
    let mut c = b.build_cartesian_2d(x, y).map_err(|e| de(&e))?;
    let (xlog, ylog) = (p.x.log, p.y.log);
    let xf = |v: &f64| tick(*v);
    let yf = |v: &f64| tick(*v);
    c.configure_mesh()
        .x_desc(p.x.label.as_str())
        .y_desc(p.y.label.as_str())
        .axis_desc_style((FAMILY, 24.0 * s).into_font())
        .label_style((FAMILY, TICK_FONT * s).into_font())
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .x_labels(if xlog { 40 } else { 7 })
        .y_labels(if ylog { 40 } else { 7 })
        .light_line_style(BLACK.mix(0.04))
        .bold_line_style(BLACK.mix(0.12))
        .axis_style(BLACK.stroke_width(px(1.5).max(1) as u32))
        .set_all_tick_mark_size(px(6.0))
        .draw()
        .map_err(|e| de(&e))?;
    let lw = px(2.5).max(1) as u32;
    let mut any_label = false;
    for se in &p.series {
        let (r, g, bl) = PALETTE[se.color % PALETTE.len()];
        let color = RGBColor(r, g, bl);
        let pts: Vec<(f64, f64)> = visible(se, p).collect();
        let style = color.stroke_width(lw);
        let anno = match se.mark {
            // a dense line segment by segment: the backend joins a thick polyline's segments
            // with unbounded miters, which a noisy series turns into spikes far outside the
            // data (and the plot area); separate segments have no joins
            Mark::Line if pts.len() > DENSE_LINE => c
                .draw_series(
                    pts.windows(2)
                        .map(|w| PathElement::new(vec![w[0], w[1]], style)),
                )
                .map_err(|e| de(&e))?,
            Mark::Line => c
                .draw_series(LineSeries::new(pts, style))
                .map_err(|e| de(&e))?,
            Mark::Dashed => c
                .draw_series(DashedLineSeries::new(pts, px(10.0), px(6.0), style))
                .map_err(|e| de(&e))?,
            Mark::Points => c
                .draw_series(
                    pts.into_iter()
                        .map(|q| Circle::new(q, px(4.0), color.mix(0.85).filled())),
                )
                .map_err(|e| de(&e))?,
        };
        if let Some(label) = &se.label {
            any_label = true;
            let mark = se.mark;
            let l = px(14.0);
            let r = px(4.0);
            anno.label(label.as_str()).legend(
                move |(x, y)| -> DynElement<'static, DB, (i32, i32)> {
                    match mark {
                        Mark::Points => Circle::new((x + l / 2, y), r, color.filled()).into_dyn(),
                        Mark::Dashed => plotters::element::DashedPathElement::new(
                            vec![(x, y), (x + l + l / 2, y)],
                            l / 2,
                            l / 4,
                            color.stroke_width(lw),
                        )
                        .into_dyn(),
                        Mark::Line => PathElement::new(
                            vec![(x, y), (x + l + l / 2, y)],
                            color.stroke_width(lw),
                        )
                        .into_dyn(),
                    }
                },
            );
        }
    }
    if any_label {
        c.configure_series_labels()
            .position(corner)
            .label_font((FAMILY, 19.0 * s).into_font())
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.3))
            .margin(px(8.0))
            .legend_area_size(px(30.0))
            .draw()
            .map_err(|e| de(&e))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{legend_corner, legend_extent, log_ticks, render, scale, tick};
    use crate::plot::{Axis, Figure, Mark, Panel, Series, PALETTE};
    use plotters::prelude::SeriesLabelPosition;

    fn panel_with(label: &str, points: Vec<(f64, f64)>) -> Panel {
        Panel {
            title: None,
            x: Axis::linear("x"),
            y: Axis::linear("y"),
            series: vec![Series {
                label: Some(label.into()),
                points,
                mark: Mark::Points,
                color: 0,
            }],
        }
    }

    #[test]
    fn a_dense_noisy_line_stays_within_its_plot_area() {
        // a sawtooth between 0 and 1: a thick polyline's mitred joins would spike far beyond
        let zigzag = (0..2000).map(|i| (i as f64, (i % 2) as f64)).collect();
        let mut panel = panel_with("a", zigzag);
        panel.series[0].mark = Mark::Line;
        panel.series[0].label = None;
        panel.series[0].color = 1;
        let fig = Figure {
            panels: vec![panel],
            columns: 1,
            panel_size: (800, 560),
            caption: None,
        };
        let (w, h) = fig.size();
        let mut pixels = vec![0u8; (w * h * 3) as usize];
        {
            let backend = plotters::backend::BitMapBackend::with_buffer(&mut pixels, (w, h));
            render(&fig, backend, std::path::Path::new("zigzag.png")).expect("drawn");
        }
        // the rows of the x-axis labels, below the plot area (its margin and label area)
        let below = h - ((14.0 + 70.0 - 10.0) * scale(fig.panel_size)) as u32;
        let (r, g, b) = PALETTE[1];
        let stray = pixels
            .chunks_exact(3)
            .enumerate()
            .filter(|(k, px)| *k as u32 / w >= below && px[..] == [r, g, b])
            .count();
        assert_eq!(stray, 0, "pixels of the line below the plot area");
        let drawn = pixels
            .chunks_exact(3)
            .filter(|px| px[..] == [r, g, b])
            .count();
        assert!(drawn > 1000, "the line is drawn ({drawn} pixels)");
    }

    #[test]
    fn the_legend_avoids_the_points_under_its_whole_box() {
        let p = panel_with("an entry", vec![(0.5, 0.85)]);
        let unit = (0.0, 1.0);
        // a box 45 % wide misses the point, one 60 % wide covers it
        let narrow = legend_corner(&p, unit, unit, (0.45, 0.3));
        assert!(matches!(narrow, SeriesLabelPosition::UpperLeft));
        let wide = legend_corner(&p, unit, unit, (0.6, 0.3));
        assert!(!matches!(wide, SeriesLabelPosition::UpperLeft));
    }

    #[test]
    fn the_legend_grows_with_its_longest_label_and_its_entries() {
        let short = legend_extent(&panel_with("a", vec![]), (800.0, 400.0), 1.0);
        let long = legend_extent(&panel_with(&"a".repeat(60), vec![]), (800.0, 400.0), 1.0);
        assert!(long.0 > short.0 + 0.5 && long.0 <= 1.0 && long.1 == short.1);
        let mut two = panel_with("a", vec![]);
        two.series.push(two.series[0].clone());
        assert!(legend_extent(&two, (800.0, 400.0), 1.0).1 > short.1);
    }

    #[test]
    fn tick_labels_are_short_and_exact() {
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(2.5), "2.5");
        assert_eq!(tick(0.001), "0.001");
        assert_eq!(tick(1500.0), "1500");
        assert_eq!(tick(2e-4), "2×10⁻⁴");
        assert_eq!(tick(1e6), "10⁶");
        assert_eq!(tick(0.3), "0.3");
    }

    #[test]
    fn log_ticks_label_more_mantissas_on_short_axes() {
        // on a long axis every proposed label fits
        let wide = |v: f64| tick(v).chars().count() as f64 * 12.8;
        let (bold, light) = log_ticks((17.0, 2000.0), 1e4, wide);
        assert_eq!(bold, vec![20.0, 50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0]);
        assert!(light.contains(&30.0) && light.contains(&900.0) && !light.contains(&10.0));
        let (bold, _) = log_ticks((0.08, 0.3), 1e4, wide);
        assert_eq!(bold, vec![0.08, 0.09, 0.1, 0.2, 0.3]);
        let (bold, _) = log_ticks((1e-3, 1e3), 1e4, wide);
        assert_eq!(bold, vec![1e-3, 1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3]);
    }

    /// Fig. 2 at the smoke scale: σ₀ from 20 to 200 Pa across a panel 760 px wide printed
    /// "90100"; the label at 90 gives way to 100, and no two labels drawn overlap.
    #[test]
    fn log_tick_labels_do_not_overlap() {
        let wide = |v: f64| tick(v).chars().count() as f64 * 12.8;
        let r = (17.3, 231.0);
        let (bold, light) = log_ticks(r, 760.0, wide);
        assert!(bold.contains(&100.0) && bold.contains(&20.0) && bold.contains(&200.0));
        assert!(!bold.contains(&90.0) && light.contains(&90.0), "{bold:?}");
        let at = |v: f64| (v / r.0).log10() / (r.1 / r.0).log10() * 760.0;
        for w in bold.windows(2) {
            let gap = at(w[1]) - at(w[0]) - (wide(w[0]) + wide(w[1])) / 2.0;
            assert!(gap > 0.0, "labels {} and {} overlap: {bold:?}", w[0], w[1]);
        }
        // every integer mantissa keeps its tick, labelled or not
        assert_eq!(
            bold.len() + light.len(),
            10,
            "20 to 90, 100, 200: {bold:?} {light:?}"
        );
    }
}
