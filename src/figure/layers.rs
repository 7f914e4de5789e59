//! S10 and S11: the layers of a freely growing network (σ0 = 0) at a high and a low
//! nucleation rate, from `layers.csv`: the height and the local density (slice δz = 0.2 µm)
//! of the segments against time, grouped by the birth time of their filament.

use super::csv::{f, Csv};
use super::study::{options_for, Study, StudyRun};
use super::{num, save, Scale, Written};
use crate::analysis::Table;
use crate::plot::{Axis, Figure, Mark, Panel, Series};
use std::path::Path;

/// The two nucleation rates of S10 and S11 (µm⁻²·s⁻¹).
pub const K_HIGH: f64 = 1378.0;
pub const K_LOW: f64 = 390.0;

/// Birth-time groups per figure.
const GROUPS: usize = 6;

/// The layers sweep: free growth at k = 1378 and 390 with `output.layers`, one run each
/// (paper: 15 s at R = 0.5 µm; quick 1.5 s at R = 0.2 µm; smoke 0.6 s at R = 0.12 µm).
pub fn study(scale: Scale) -> Study {
    let mut set = scale.set();
    set.push(("output.layers".into(), "true".into()));
    set.push(("output.slice_height".into(), "0.2".into()));
    Study {
        name: "layers",
        scale,
        scene: super::free::FREE.into(),
        seed: 2026,
        replicates: 1,
        set,
        grid: vec![(
            super::free::KEY.into(),
            vec![K_LOW.to_string(), K_HIGH.to_string()],
        )],
        options: options_for(scale, scale.geometry().1),
    }
}

/// Per birth-time group and sample time: mean segment height and mean local density.
struct Layer {
    /// Birth-time range of the group (s).
    born: (f64, f64),
    /// (time, mean height, mean local density).
    points: Vec<(f64, f64, f64)>,
}

fn group(t: &Table, duration: f64) -> Result<Vec<Layer>, String> {
    let col = |c: &str| t.column(c).map_err(|e| e.to_string());
    let (time, h, born, rho) = (
        col("time")?,
        col("height")?,
        col("birth_time")?,
        col("local_density")?,
    );
    let w = duration / GROUPS as f64;
    let mut layers: Vec<Layer> = (0..GROUPS)
        .map(|g| Layer {
            born: (g as f64 * w, (g + 1) as f64 * w),
            points: Vec::new(),
        })
        .collect();
    // rows come ordered by time; accumulate each time's sums per group
    let mut i = 0;
    while i < time.len() {
        let t0 = time[i];
        let mut sum = vec![(0.0, 0.0, 0usize); GROUPS];
        while i < time.len() && time[i] == t0 {
            let g = ((born[i] / w) as usize).min(GROUPS - 1);
            sum[g].0 += h[i];
            sum[g].1 += rho[i];
            sum[g].2 += 1;
            i += 1;
        }
        for (g, (sh, sr, n)) in sum.into_iter().enumerate() {
            if n > 0 {
                layers[g].points.push((t0, sh / n as f64, sr / n as f64));
            }
        }
    }
    Ok(layers
        .into_iter()
        .filter(|l| !l.points.is_empty())
        .collect())
}

/// S10 (k = 1378) or S11 (k = 390).
pub fn figure(name: &str, dir: &Path, study: &Study, runs: &[StudyRun]) -> Result<Written, String> {
    let k = if name == "s10" { K_HIGH } else { K_LOW };
    let run = runs
        .iter()
        .find(|r| r.param(super::free::KEY) == k)
        .ok_or_else(|| format!("{name}: no run at k = {k}"))?;
    if let Err(e) = &run.analysis {
        return Err(format!("{name}: the run at k = {k}: {e}"));
    }
    let path = run.dir.join("layers.csv");
    let t = Table::read(&path).map_err(|e| e.to_string())?;
    let layers = group(&t, study.fixed_f64("run.duration"))?;
    let series = |pick: fn(&(f64, f64, f64)) -> f64| -> Vec<Series> {
        layers
            .iter()
            .enumerate()
            .map(|(i, l)| Series {
                label: Some(format!("born {}–{} s", num(l.born.0), num(l.born.1))),
                points: l.points.iter().map(|p| (p.0, pick(p))).collect(),
                mark: Mark::Line,
                color: i + 1,
            })
            .collect()
    };
    let mut table = Csv::new(&[
        "time",
        "born_from",
        "born_to",
        "mean_height",
        "mean_local_density",
    ]);
    for l in &layers {
        for p in &l.points {
            table.push(vec![f(p.0), f(l.born.0), f(l.born.1), f(p.1), f(p.2)]);
        }
    }
    let fig = Figure {
        panels: vec![
            Panel {
                title: Some("layer height (mean over its segments)".into()),
                x: Axis::linear("time t (s)"),
                y: Axis::linear("height z (µm)"),
                series: series(|p| p.1),
            },
            Panel {
                title: Some("layer local density (slice δz = 0.2 µm)".into()),
                x: Axis::linear("time t (s)"),
                y: Axis::linear("local density d (µm⁻²)"),
                series: series(|p| p.2),
            },
        ],
        columns: 2,
        panel_size: (900, 640),
        caption: Some(format!(
            "Fig. {}, σ₀ = 0, f_s = ∞, k = {} µm⁻²s⁻¹, layers by filament birth time.\n{}",
            name.to_uppercase(),
            num(k),
            study.caption(runs)
        )),
    };
    save(dir, name, &fig, &table, Vec::new())
}
