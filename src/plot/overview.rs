//! `overview.png`: a run at a glance (height, density, filament count and lid stress against
//! time), drawn from `timeseries.csv` at the end of every `actinet run` and by `actinet plot`.

use super::{Axis, Figure, Mark, Panel, PlotError, Series};
use crate::analysis::{AnalysisError, Table};
use std::path::{Path, PathBuf};

/// The four-panel overview of the run in `dir`, from its `timeseries.csv`.
pub fn overview_figure(dir: &Path) -> Result<Figure, PlotError> {
    let ts = Table::read(&dir.join("timeseries.csv")).map_err(|e| {
        let hint = match e {
            AnalysisError::Io { .. } => format!("; {}", crate::output::not_a_run_folder(dir)),
            _ => String::new(),
        };
        PlotError::Read(format!("{e}{hint}"))
    })?;
    let col = |name: &str| {
        ts.column(name)
            .map(<[f64]>::to_vec)
            .map_err(|e| PlotError::Read(e.to_string()))
    };
    let t = col("time")?;
    let panel = |title: &str, label: &str, y: Vec<f64>| Panel {
        title: Some(title.into()),
        x: Axis::linear("time t (s)"),
        y: Axis::linear(label),
        series: vec![Series {
            label: None,
            points: t.iter().copied().zip(y).collect(),
            mark: Mark::Line,
            color: 1,
        }],
    };
    let scene: Option<toml::Table> = std::fs::read_to_string(dir.join("scene.toml"))
        .ok()
        .and_then(|s| s.parse().ok());
    // the load the network felt, averaged over each sample interval (runs written before the
    // column existed show the instant of each sample)
    let (stress_column, stress_label) = match ts.column("lid_stress_mean") {
        Ok(_) => ("lid_stress_mean", "σ_top (mean over each sample interval)"),
        Err(_) => ("lid_stress", "σ_top (measured)"),
    };
    let mut stress = panel(
        "(D) stress on the lid",
        "lid stress σ_top (Pa)",
        col(stress_column)?,
    );
    let target = scene
        .as_ref()
        .and_then(|v| v.get("lid")?.get("stress")?.as_float());
    // the target stress as a dashed line (not at σ0 = 0, where it would hide the axis)
    let target = target.filter(|s0| *s0 > 0.0);
    if let (Some(s0), Some(&t0), Some(&t1)) = (target, t.first(), t.last()) {
        stress.series[0].label = Some(stress_label.into());
        stress.series.push(Series {
            label: Some(format!("target σ₀ = {s0} Pa")),
            points: vec![(t0, s0), (t1, s0)],
            mark: Mark::Dashed,
            color: 2,
        });
    }
    Ok(Figure {
        panels: vec![
            panel("(A) network height", "height h (µm)", col("height")?),
            panel("(B) network density", "density ρ (µm⁻²)", col("density")?),
            panel("(C) filaments", "filament count N", col("filaments")?),
            stress,
        ],
        columns: 2,
        panel_size: (800, 560),
        caption: scene.map(|v| scene_caption(&v)),
    })
}

/// One line naming the run: σ0, seed, dt, version (read from the resolved scene, best effort;
/// never the folder, so that the same scene and seed draw the same bytes anywhere).
fn scene_caption(v: &toml::Table) -> String {
    let get = |sec: &str, key: &str| v.get(sec).and_then(|s| s.get(key)).map(|x| x.to_string());
    let mut parts = Vec::new();
    if let Some(s) = get("lid", "stress") {
        parts.push(format!("σ₀ = {s} Pa"));
    } else {
        parts.push("no lid".into());
    }
    if let Some(s) = get("run", "seed") {
        parts.push(format!("seed {s}"));
    }
    if let Some(s) = get("run", "dt") {
        parts.push(format!("dt = {s} s"));
    }
    if let Some(s) = v.get("actinet_version").and_then(toml::Value::as_str) {
        parts.push(format!("actinet {s}"));
    }
    parts.join(",  ")
}

/// Draws `dir/overview.png` from `dir/timeseries.csv`; returns the path written.
pub fn write_overview(dir: &Path) -> Result<PathBuf, PlotError> {
    let out = dir.join("overview.png");
    overview_figure(dir)?.save_png(&out)?;
    Ok(out)
}

/// The hook at the end of `actinet run`: draws `overview.png`. A plot that cannot be drawn
/// does not fail the run (its data files are complete); the reason is printed on stderr and
/// returned as a warning for `summary.json`.
pub fn after_run(dir: &Path) -> Option<crate::scene::Warning> {
    let e = write_overview(dir).err()?;
    let w = crate::scene::Warning {
        key: "overview.png".into(),
        message: format!(
            "not drawn: {e}; redraw it with `actinet plot {}`",
            dir.display()
        ),
    };
    eprintln!("actinet: warning: {}: {}", w.key, w.message);
    Some(w)
}
