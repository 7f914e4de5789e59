//! Figures as a paper prints them: panels of line and scatter plots with labelled axes (units
//! in the labels), linear or logarithmic scales, legends, and fitted lines, written as PNG
//! (bitmap) and SVG. Text is drawn with DejaVu Sans, bundled in the binary
//! (`assets/fonts/`), so no system font or font library is needed on a headless machine.
//!
//! Drawing uses `plotters` with its bitmap and SVG backends; a [`Figure`] describes the plot
//! and [`Figure::save_png`] / [`Figure::save_svg`] render it (written to a temporary name and
//! renamed, so a reader never sees half a file).

pub mod cli;
mod draw;
pub use draw::register_font;
pub mod overview;

use std::io::Write;
use std::path::Path;
use thiserror::Error;

/// Why a figure could not be written.
#[derive(Debug, Error)]
pub enum PlotError {
    /// The file could not be written.
    #[error("cannot write {path}: {reason}")]
    Io { path: String, reason: String },
    /// The data to draw could not be read (the message names the file and what to change).
    #[error("cannot read {0}")]
    Read(String),
    /// Nothing to draw (no finite point, or none positive on a log axis).
    #[error("{0}")]
    Empty(String),
    /// The drawing backend failed.
    #[error("drawing {path}: {reason}")]
    Draw { path: String, reason: String },
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// Solid line through the points in order.
    Line,
    /// Dashed line (fits, guides).
    Dashed,
    /// Filled circles, no line.
    Points,
}

/// One data series of a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry; `None` leaves it out of the legend.
    pub label: Option<String>,
    /// (x, y) in axis units; non-finite points (and non-positive ones on a log axis) are
    /// skipped.
    pub points: Vec<(f64, f64)>,
    pub mark: Mark,
    /// Index into the palette (series sharing a colour: a data set and its fit).
    pub color: usize,
}

/// An axis: its label (with the unit, e.g. "time t (s)") and scale.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub label: String,
    /// Logarithmic scale.
    pub log: bool,
    /// Fixed range; `None` = from the data, padded by 4 %.
    pub range: Option<(f64, f64)>,
}

impl Axis {
    /// A linear axis ranged from the data.
    pub fn linear(label: impl Into<String>) -> Axis {
        Axis {
            label: label.into(),
            log: false,
            range: None,
        }
    }

    /// A logarithmic axis ranged from the data.
    pub fn log(label: impl Into<String>) -> Axis {
        Axis {
            label: label.into(),
            log: true,
            range: None,
        }
    }
}

/// One panel (one pair of axes).
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Title above the panel (e.g. "(A) height").
    pub title: Option<String>,
    pub x: Axis,
    pub y: Axis,
    pub series: Vec<Series>,
}

/// A figure: panels on a grid, optionally a caption below them (one line per `\n`).
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub columns: usize,
    /// Size of one panel in pixels (PNG) or user units (SVG).
    pub panel_size: (u32, u32),
    /// A line of text under the panels (scale, parameters).
    pub caption: Option<String>,
}

/// The palette: Okabe–Ito colours (distinguishable with colour-vision deficiency), black first.
pub const PALETTE: [(u8, u8, u8); 8] = [
    (0, 0, 0),
    (0, 114, 178),
    (213, 94, 0),
    (0, 158, 115),
    (204, 121, 167),
    (230, 159, 0),
    (86, 180, 233),
    (240, 228, 66),
];

impl Figure {
    /// Overall size in pixels.
    pub fn size(&self) -> (u32, u32) {
        let cols = self.columns.max(1) as u32;
        let rows = self.panels.len().div_ceil(self.columns.max(1)) as u32;
        let caption = match &self.caption {
            Some(text) => draw::caption_height(self.panel_size, text),
            None => 0,
        };
        (
            self.panel_size.0 * cols,
            self.panel_size.1 * rows.max(1) + caption,
        )
    }

    /// Renders the figure as a PNG at `path` (written as `path` with a `.tmp.png` suffix, then
    /// renamed).
    pub fn save_png(&self, path: &Path) -> Result<(), PlotError> {
        let tmp = path.with_extension("tmp.png");
        {
            let backend = plotters::backend::BitMapBackend::new(&tmp, self.size());
            draw::render(self, backend, path)?;
        }
        rename_or_clean(&tmp, path)
    }

    /// Renders the figure as an SVG at `path`.
    pub fn save_svg(&self, path: &Path) -> Result<(), PlotError> {
        let mut text = String::new();
        {
            let backend = plotters::backend::SVGBackend::with_string(&mut text, self.size());
            draw::render(self, backend, path)?;
        }
        crate::output::atomic::write_atomic_with(path, |w| w.write_all(text.as_bytes()))
            .map_err(|e| io(&e.path, e.source))
    }

    /// Writes `STEM.png` and `STEM.svg`.
    pub fn save(&self, stem: &Path) -> Result<(), PlotError> {
        self.save_png(&stem.with_extension("png"))?;
        self.save_svg(&stem.with_extension("svg"))
    }
}

/// Renames the finished temporary file into place; on failure removes it.
fn rename_or_clean(tmp: &Path, path: &Path) -> Result<(), PlotError> {
    std::fs::rename(tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(tmp);
        io(path, e)
    })
}

fn io(path: &Path, e: impl std::fmt::Display) -> PlotError {
    PlotError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}

/// A fitted power law y = A·x^β drawn over [x0, x1] as a dashed line of `points` samples,
/// evenly spaced in log x.
pub fn power_law_line(
    prefactor: f64,
    exponent: f64,
    x0: f64,
    x1: f64,
    points: usize,
) -> Vec<(f64, f64)> {
    let (l0, l1) = (x0.ln(), x1.ln());
    (0..points)
        .map(|i| {
            let x = (l0 + (l1 - l0) * i as f64 / (points - 1).max(1) as f64).exp();
            (x, prefactor * x.powf(exponent))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::fit_power_law;

    /// A log–log figure like the paper's Fig. 2C: points, a fitted power law labelled with
    /// its exponent, written as PNG and SVG.
    fn demo() -> Figure {
        let x: Vec<f64> = (0..12).map(|i| 20.0 * 1.5f64.powi(i)).collect();
        let y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, x)| 0.9 * x.powf(-0.31) * (1.0 + 0.03 * ((i * 7 % 5) as f64 - 2.0)))
            .collect();
        let f = fit_power_law(&x, &y).unwrap();
        Figure {
            panels: vec![Panel {
                title: Some("(C) stationary velocity".into()),
                x: Axis::log("applied stress σ₀ (Pa)"),
                y: Axis::log("stationary velocity vₛ (µm/s)"),
                series: vec![
                    Series {
                        label: Some("simulations".into()),
                        points: x.iter().copied().zip(y.iter().copied()).collect(),
                        mark: Mark::Points,
                        color: 1,
                    },
                    Series {
                        label: Some(format!(
                            "fit: β = {:.3} ± {:.3}",
                            f.exponent,
                            f.exponent_ci[1] - f.exponent
                        )),
                        points: power_law_line(f.prefactor, f.exponent, x[0], x[11], 50),
                        mark: Mark::Dashed,
                        color: 2,
                    },
                ],
            }],
            columns: 1,
            panel_size: (800, 600),
            caption: Some("synthetic data, 3 % deterministic scatter".into()),
        }
    }

    #[test]
    fn log_log_figure_with_a_fit_renders_as_png_and_svg() {
        let dir = std::env::var_os("ACTINET_KEEP_PLOTS")
            .map(std::path::PathBuf::from)
            .unwrap_or_else(|| {
                std::env::temp_dir().join(format!("actinet-plot-{}", std::process::id()))
            });
        std::fs::create_dir_all(&dir).unwrap();
        let stem = dir.join("loglog");
        demo().save(&stem).unwrap();
        let png = std::fs::read(stem.with_extension("png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let w = u32::from_be_bytes(png[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(png[20..24].try_into().unwrap());
        assert_eq!((w, h), demo().size());
        let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
        assert!(svg.contains("fit: β = -0.3"), "legend with the exponent");
        assert!(
            svg.contains("applied stress σ₀ (Pa)"),
            "axis label with unit"
        );
        assert!(
            !dir.join("loglog.tmp.png").exists(),
            "no temporary left behind"
        );
        if std::env::var_os("ACTINET_KEEP_PLOTS").is_none() {
            std::fs::remove_dir_all(&dir).ok();
        }
    }

    #[test]
    fn a_panel_without_drawable_points_is_an_error_not_a_blank_figure() {
        let mut f = demo();
        f.panels[0]
            .series
            .iter_mut()
            .for_each(|s| s.points = vec![(-1.0, 2.0)]);
        let dir = std::env::temp_dir().join(format!("actinet-plot-e-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let err = f.save_svg(&dir.join("x.svg")).unwrap_err();
        assert!(matches!(err, PlotError::Empty(_)), "{err}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
