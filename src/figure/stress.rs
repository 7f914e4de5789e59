//! The stress study (f_s = ∞, σ0 swept) and its figures: Fig. 2 (h(t), ρ(t), v_s(σ0),
//! ρ_s(σ0) with the two-regime fit), S5 (nucleator states), S6 (estimation windows), S7
//! (bootstrap of the exponents), S8 (actin volume, mean length), S9 (drag stress).

use super::csv::{f, opt, per_run, Csv};
use super::panels::{
    column, extent, fit_series, high_exponent, hline, log_fit, loglog, per_level, points, vline,
    LogFit,
};
use super::study::{levels, options_for, Study, StudyRun};
use super::{num, save, spread, Comparison, Scale, Written};
use crate::analysis::{subsample_bootstrap, BootstrapOptions, SavitzkyGolay};
use crate::plot::{Axis, Figure, Mark, Panel, Series};
use std::path::Path;

/// The paper's reference scene (`scenes/piston.toml`), base of the stress and stall studies.
pub const PISTON: &str = include_str!("../../scenes/piston.toml");

/// The swept key.
pub const KEY: &str = "lid.stress";

/// Most lines per time-series panel.
const LINES: usize = 6;

/// The stress sweep at `scale`. Paper: 15 stresses from 10 to 1273 Pa × 20 replicates = 300
/// runs of 15 s at R = 0.5 µm (Fig. 2's 300 simulations). Quick: 6 stresses × 1 replicate of
/// 1.5 s at R = 0.2 µm. Smoke: 2 stresses of 0.6 s at R = 0.12 µm.
pub fn study(scale: Scale) -> Study {
    let (stresses, replicates): (&[&str], u64) = match scale {
        Scale::Smoke => (&["20", "200"], 1),
        Scale::Quick => (&["10", "20", "50", "100", "200", "500"], 1),
        Scale::Paper => (
            &[
                "10", "15", "20", "30", "50", "64", "80", "100", "150", "200", "300", "500",
                "636.6", "1000", "1273.2",
            ],
            20,
        ),
    };
    Study {
        name: "stress",
        scale,
        scene: PISTON.into(),
        seed: 2026,
        replicates,
        set: scale.set(),
        grid: vec![(KEY.into(), stresses.iter().map(|s| s.to_string()).collect())],
        options: options_for(scale, scale.geometry().1),
    }
}

fn stress_label(s: f64) -> String {
    format!("σ₀ = {} Pa", num(s))
}

/// (σ0, value) of every analysed run.
fn by_stress(runs: &[StudyRun], v: impl Fn(&crate::analysis::Analysis) -> f64) -> Vec<(f64, f64)> {
    runs.iter()
        .filter_map(|r| Some((r.param(KEY), v(r.analysis.as_ref().ok()?))))
        .collect()
}

fn stress_panel(title: &str, y: &str, pts: Vec<(f64, f64)>, fit: &LogFit) -> Panel {
    let (x0, x1) = extent(pts.iter().map(|p| p.0), true).unwrap_or((1.0, 10.0));
    let mut series = vec![points("simulations", pts, 1)];
    series.extend(fit_series(fit, x0, x1, 2));
    if let LogFit::Broken(b) = fit {
        if let Some((y0, y1)) = extent(series[0].points.iter().map(|p| p.1), true) {
            series.push(vline(b.breakpoint, y0, y1, None, 0));
        }
    }
    loglog(title, "applied stress σ₀ (Pa)", y, series)
}

fn fit_note(f: &LogFit) -> String {
    match f {
        LogFit::Broken(b) => format!("two-regime fit of {} points", b.n),
        LogFit::Single(s) => format!(
            "one power law over {} points (a two-regime fit needs 6)",
            s.n
        ),
        LogFit::None(e) => e.clone(),
    }
}

/// Fig. 2: (A) h(t) and (B) ρ(t) at several σ0, (C) v_s and (D) ρ_s against σ0 (log–log)
/// with the two-regime fit, its exponents and the transition stress.
pub fn fig2(dir: &Path, study: &Study, runs: &[StudyRun]) -> Result<Written, String> {
    let lv = spread(&levels(runs, KEY), LINES);
    let vs = by_stress(runs, |a| a.v_s);
    let rs = by_stress(runs, |a| a.rho_s);
    let fv = log_fit(&vs, true);
    let fr = log_fit(&rs, true);
    let panels = vec![
        Panel {
            title: Some("(A) network height".into()),
            x: Axis::linear("time t (s)"),
            y: Axis::linear("height h (µm)"),
            series: per_level(runs, KEY, &lv, stress_label, |ts, _| column(ts, "height")),
        },
        Panel {
            title: Some("(B) network density".into()),
            x: Axis::linear("time t (s)"),
            y: Axis::linear("density ρ (µm⁻²)"),
            series: per_level(runs, KEY, &lv, stress_label, |ts, _| column(ts, "density")),
        },
        stress_panel(
            "(C) stationary velocity",
            "stationary velocity vₛ (µm/s)",
            vs.clone(),
            &fv,
        ),
        stress_panel(
            "(D) stationary density",
            "stationary density ρₛ (µm⁻²)",
            rs.clone(),
            &fr,
        ),
    ];
    let caption = format!(
        "Fig. 2, f_s = ∞.\n{}\nC: {}; D: {}. Paper: 300 runs of 15 s at R = 0.5 µm.",
        study.caption(runs),
        fit_note(&fv),
        fit_note(&fr)
    );
    let fig = Figure {
        panels,
        columns: 2,
        panel_size: (900, 640),
        caption: Some(caption),
    };
    let table = per_run(
        runs,
        &[("stress", KEY)],
        &["v_s", "rho_s", "flux", "height_exponent", "drag_ratio"],
        |r| {
            let a = r.analysis.as_ref().ok();
            vec![
                opt(a.map(|a| a.v_s)),
                opt(a.map(|a| a.rho_s)),
                opt(a.map(|a| a.v_s * a.rho_s)),
                opt(a.map(|a| a.height_exponent)),
                opt(a.and_then(|a| a.drag_stress.ratio_mean_in_window)),
            ]
        },
    );
    let how = |fit: &LogFit| match fit {
        LogFit::Broken(b) => format!(
            "two-regime log–log fit of {} runs, exponent above the breakpoint; 95 % Student-t",
            b.n
        ),
        LogFit::Single(s) => format!(
            "single power law over all {} runs (too few for two regimes); 95 % Student-t",
            s.n
        ),
        LogFit::None(e) => e.clone(),
    };
    let mut cmp = vec![
        Comparison {
            quantity: "η_v: v_s ∝ σ0^η at high stress".into(),
            ours: high_exponent(&fv),
            how: how(&fv),
            paper: "−0.31".into(),
            theory: "−2/7 = −0.286".into(),
        },
        Comparison {
            quantity: "η_ρ: ρ_s ∝ σ0^η at high stress".into(),
            ours: high_exponent(&fr),
            how: how(&fr),
            paper: "0.34".into(),
            theory: "2/7 = 0.286".into(),
        },
    ];
    if let (Some(a), Some(b)) = (high_exponent(&fv), high_exponent(&fr)) {
        cmp.push(Comparison {
            quantity: "η_v + η_ρ: the flux ρ_s·v_s against σ0".into(),
            ours: Some((a.0 + b.0, [f64::NAN, f64::NAN])),
            how: "sum of the two estimates above (no interval: they share the runs)".into(),
            paper: "≈ 0 (0.03)".into(),
            theory: "0".into(),
        });
    }
    cmp.push(match &fv {
        LogFit::Broken(b) => Comparison {
            quantity: "transition stress σ* (Pa), kink of v_s(σ0)".into(),
            ours: Some((b.breakpoint, b.breakpoint_ci)),
            how: "breakpoint of the two-regime fit of v_s; 95 % profile (F-test) interval".into(),
            paper: "≈ 80".into(),
            theory: "drag ≈ load: ~80".into(),
        },
        other => Comparison {
            quantity: "transition stress σ* (Pa), kink of v_s(σ0)".into(),
            ours: None,
            how: fit_note(other),
            paper: "≈ 80".into(),
            theory: "drag ≈ load: ~80".into(),
        },
    });
    save(dir, "fig2", &fig, &table, cmp)
}

/// Per-time mean and standard deviation over `runs` of `frac(ts, i)` (None skips a sample).
fn mean_over(
    runs: &[&StudyRun],
    frac: impl Fn(&crate::analysis::Table, usize) -> Option<f64>,
) -> Vec<(f64, f64, f64)> {
    let tables: Vec<_> = runs.iter().filter_map(|r| r.timeseries().ok()).collect();
    let Some(first) = tables.first() else {
        return Vec::new();
    };
    let Ok(t) = first.column("time") else {
        return Vec::new();
    };
    (0..t.len())
        .filter_map(|i| {
            let v: Vec<f64> = tables
                .iter()
                .filter(|ts| ts.rows() > i)
                .filter_map(|ts| frac(ts, i))
                .collect();
            if v.is_empty() {
                return None;
            }
            let (m, sd) = crate::stats::mean_sd(&v, crate::stats::Spread::Population);
            Some((t[i], m, sd))
        })
        .collect()
}

/// Fraction of nucleators in column `col` at sample `i` (None when there are none).
fn state_fraction(ts: &crate::analysis::Table, i: usize, col: &str) -> Option<f64> {
    let g = |c: &str| ts.column(c).ok().map(|v| v[i]);
    let total = g("nucleators_free")? + g("nucleators_bound")? + g("nucleators_branched")?;
    (total > 0.0).then(|| g(col).map(|x| x / total))?
}

/// S5: mean fraction of nucleators FF / AF / AA against time over all runs (± 1 sd), and the
/// AA fraction at each stress.
pub fn s5(dir: &Path, study: &Study, runs: &[StudyRun]) -> Result<Written, String> {
    let ok: Vec<&StudyRun> = runs.iter().filter(|r| r.analysis.is_ok()).collect();
    let states = [
        ("nucleators_free", "FF (free)", 1),
        ("nucleators_bound", "AF (bound)", 3),
        ("nucleators_branched", "AA (branched)", 2),
    ];
    let mut left = Vec::new();
    let mut table = Csv::new(&["time", "state", "stress", "mean_fraction", "sd"]);
    for (col, label, color) in states {
        let m = mean_over(&ok, |ts, i| state_fraction(ts, i, col));
        for (t, v, sd) in &m {
            table.push(vec![f(*t), col.into(), "all".into(), f(*v), f(*sd)]);
        }
        left.push(Series {
            label: Some(format!("{label}, mean of {} runs", ok.len())),
            points: m.iter().map(|p| (p.0, p.1)).collect(),
            mark: Mark::Line,
            color,
        });
        for sign in [-1.0, 1.0] {
            left.push(Series {
                label: None,
                points: fraction_band(&m, sign),
                mark: Mark::Dashed,
                color,
            });
        }
    }
    let lv = spread(&levels(runs, KEY), LINES);
    let mut right = Vec::new();
    for (i, s) in lv.iter().enumerate() {
        let at: Vec<&StudyRun> = ok.iter().copied().filter(|r| r.param(KEY) == *s).collect();
        let m = mean_over(&at, |ts, i| state_fraction(ts, i, "nucleators_branched"));
        for (t, v, sd) in &m {
            table.push(vec![
                f(*t),
                "nucleators_branched".into(),
                f(*s),
                f(*v),
                f(*sd),
            ]);
        }
        right.push(Series {
            label: Some(stress_label(*s)),
            points: m.iter().map(|p| (p.0, p.1)).collect(),
            mark: Mark::Line,
            color: i + 1,
        });
    }
    let fig = Figure {
        panels: vec![
            Panel {
                title: Some("nucleator states (dashed: ± 1 sd, within [0, 1])".into()),
                x: Axis::linear("time t (s)"),
                y: Axis::linear("fraction of nucleators"),
                series: left,
            },
            Panel {
                title: Some("AA fraction by stress".into()),
                x: Axis::linear("time t (s)"),
                y: Axis::linear("fraction AA"),
                series: right,
            },
        ],
        columns: 2,
        panel_size: (900, 640),
        caption: Some(format!("Fig. S5, f_s = ∞.\n{}", study.caption(runs))),
    };
    save(dir, "s5", &fig, &table, Vec::new())
}

/// One edge of a ±1 sd band of fractions (`sign` −1 or +1) over (time, mean, sd) points, cut to
/// [0, 1]: a fraction's spread over few runs can reach past what a fraction can be.
fn fraction_band(m: &[(f64, f64, f64)], sign: f64) -> Vec<(f64, f64)> {
    m.iter()
        .map(|&(t, mean, sd)| (t, (mean + sign * sd).clamp(0.0, 1.0)))
        .collect()
}

/// S6: the Savitzky–Golay velocity against time at several stresses with the v_s window, and
/// the density with the ρ_s window.
pub fn s6(dir: &Path, study: &Study, runs: &[StudyRun]) -> Result<Written, String> {
    let o = &study.options;
    let sg = SavitzkyGolay {
        half_window: o.sg_half_window,
        order: o.sg_order,
    };
    let lv = spread(&levels(runs, KEY), LINES);
    let mut table = Csv::new(&["run", "stress", "time", "velocity", "density"]);
    let velocity = |ts: &crate::analysis::Table| -> Vec<(f64, f64)> {
        let (Ok(t), Ok(h)) = (ts.column("time"), ts.column("height")) else {
            return Vec::new();
        };
        crate::analysis::run::velocity(t, h, &sg)
            .map(|v| t.iter().copied().zip(v).collect())
            .unwrap_or_default()
    };
    for r in runs.iter().filter(|r| r.analysis.is_ok()) {
        if let Ok(ts) = r.timeseries() {
            let v = velocity(&ts);
            for ((t, v), (_, d)) in v.iter().zip(column(&ts, "density")) {
                table.push(vec![r.name.clone(), f(r.param(KEY)), f(*t), f(*v), f(d)]);
            }
        }
    }
    let mut left = per_level(runs, KEY, &lv, stress_label, |ts, _| velocity(ts));
    let mut right = per_level(runs, KEY, &lv, stress_label, |ts, _| column(ts, "density"));
    let t_end = study.fixed_f64("run.duration");
    if let Some((y0, y1)) = extent(
        left.iter().flat_map(|s| s.points.iter().map(|p| p.1)),
        false,
    ) {
        // black: the colours from 1 on are the stress levels
        left.push(vline(o.window_start, y0, y1, Some("v_s window".into()), 0));
        left.push(vline(o.window_end, y0, y1, None, 0));
    }
    if let Some((y0, y1)) = extent(
        right.iter().flat_map(|s| s.points.iter().map(|p| p.1)),
        false,
    ) {
        right.push(vline(
            t_end - o.density_window,
            y0,
            y1,
            Some("ρ_s window".into()),
            0,
        ));
        right.push(vline(t_end, y0, y1, None, 0));
    }
    let fig = Figure {
        panels: vec![
            Panel {
                title: Some(format!(
                    "velocity (Savitzky–Golay, order {}, ±{} samples)",
                    o.sg_order, o.sg_half_window
                )),
                x: Axis::linear("time t (s)"),
                y: Axis::linear("velocity v (µm/s)"),
                series: left,
            },
            Panel {
                title: Some("density".into()),
                x: Axis::linear("time t (s)"),
                y: Axis::linear("density ρ (µm⁻²)"),
                series: right,
            },
        ],
        columns: 2,
        panel_size: (900, 640),
        caption: Some(format!("Fig. S6, f_s = ∞.\n{}", study.caption(runs))),
    };
    save(dir, "s6", &fig, &table, Vec::new())
}

/// The exponents of `pts` above the transition, refitted on 300 half-subsamples without
/// replacement (the paper's bootstrap): (original, values, fitting-set note).
fn bootstrap_exponents(
    pts: &[(f64, f64)],
    seed: u64,
    entity: u64,
) -> Result<(f64, Vec<f64>, String), String> {
    let fit = log_fit(pts, true);
    if let LogFit::None(e) = &fit {
        return Err(e.clone());
    }
    let good: Vec<(f64, f64)> = pts
        .iter()
        .copied()
        .filter(|p| p.0 > 0.0 && p.1 > 0.0)
        .collect();
    let (set, note) = match &fit {
        LogFit::Broken(b) => {
            let above: Vec<(f64, f64)> = good
                .iter()
                .copied()
                .filter(|p| p.0 >= b.breakpoint)
                .collect();
            if above.len() >= 5 {
                let n = above.len();
                (
                    above,
                    format!("{n} runs above σ* = {} Pa", num(b.breakpoint)),
                )
            } else {
                let n = good.len();
                (
                    good,
                    format!(
                        "all {n} runs ({} above σ* = {} Pa, too few)",
                        above.len(),
                        num(b.breakpoint)
                    ),
                )
            }
        }
        _ => {
            let n = good.len();
            (good, format!("all {n} runs"))
        }
    };
    // the original value is the same power-law fit on the whole fitting set (the red cross)
    let (x, y): (Vec<f64>, Vec<f64>) = set.iter().copied().unzip();
    let orig = crate::analysis::fit_power_law(&x, &y)
        .map_err(|e| e.to_string())?
        .exponent;
    let mut values = Vec::new();
    let opts = BootstrapOptions {
        seed,
        entity,
        ..Default::default()
    };
    subsample_bootstrap(set.len(), &opts, |idx| {
        let x: Vec<f64> = idx.iter().map(|&i| set[i].0).collect();
        let y: Vec<f64> = idx.iter().map(|&i| set[i].1).collect();
        let e = crate::analysis::fit_power_law(&x, &y)
            .ok()
            .map(|f| f.exponent);
        if let Some(v) = e.filter(|v| v.is_finite()) {
            values.push(v);
        }
        e
    })
    .map_err(|e| e.to_string())?;
    Ok((orig, values, note))
}

/// A histogram of `values` (20 bins) as a step line, with the original value and the mean.
fn histogram_panel(title: &str, x: &str, orig: f64, values: &[f64]) -> Panel {
    let (lo, hi) = extent(values.iter().copied(), false).unwrap_or((orig - 1.0, orig + 1.0));
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.01, hi + 0.01)
    };
    let bins = 20;
    let w = (hi - lo) / bins as f64;
    let mut count = vec![0usize; bins];
    for v in values {
        count[(((v - lo) / w) as usize).min(bins - 1)] += 1;
    }
    let mut step = vec![(lo, 0.0)];
    for (i, c) in count.iter().enumerate() {
        step.push((lo + i as f64 * w, *c as f64));
        step.push((lo + (i + 1) as f64 * w, *c as f64));
    }
    step.push((hi, 0.0));
    let top = *count.iter().max().unwrap_or(&1) as f64;
    let mean = values.iter().sum::<f64>() / values.len().max(1) as f64;
    Panel {
        title: Some(title.into()),
        x: Axis::linear(x),
        y: Axis::linear("resamples per bin"),
        series: vec![
            Series {
                label: Some(format!("{} resamples", values.len())),
                points: step,
                mark: Mark::Line,
                color: 1,
            },
            vline(
                orig,
                0.0,
                top,
                Some(format!("full-set fit {}", num(orig))),
                2,
            ),
            vline(
                mean,
                0.0,
                top,
                Some(format!("bootstrap mean {}", num(mean))),
                5,
            ),
        ],
    }
}

/// S7: the paper's bootstrap of η_v and η_ρ (300 half-subsamples without replacement).
pub fn s7(dir: &Path, study: &Study, runs: &[StudyRun]) -> Result<Written, String> {
    let (ov, bv, nv) = bootstrap_exponents(&by_stress(runs, |a| a.v_s), study.seed, 0)
        .map_err(|e| format!("s7: the v_s exponent: {e}"))?;
    let (or, br, nr) = bootstrap_exponents(&by_stress(runs, |a| a.rho_s), study.seed, 1)
        .map_err(|e| format!("s7: the ρ_s exponent: {e}"))?;
    let mut table = Csv::new(&["resample", "eta_v", "eta_rho"]);
    for i in 0..bv.len().max(br.len()) {
        table.push(vec![
            i.to_string(),
            opt(bv.get(i).copied()),
            opt(br.get(i).copied()),
        ]);
    }
    let fig = Figure {
        panels: vec![
            histogram_panel("(A) η_v, the exponent of vₛ(σ₀)", "exponent η_v", ov, &bv),
            histogram_panel("(B) η_ρ, the exponent of ρₛ(σ₀)", "exponent η_ρ", or, &br),
        ],
        columns: 2,
        panel_size: (900, 640),
        caption: Some(format!(
            "Fig. S7: fitting sets η_v: {nv}; η_ρ: {nr}; 300 half-subsamples without replacement.\n{}",
            study.caption(runs)
        )),
    };
    save(dir, "s7", &fig, &table, Vec::new())
}

/// S8: total actin volume V = L·πr² and mean filament length against time.
pub fn s8(dir: &Path, study: &Study, runs: &[StudyRun]) -> Result<Written, String> {
    let r = study.fixed_f64("filament.radius");
    let s0 = std::f64::consts::PI * r * r;
    let lv = spread(&levels(runs, KEY), LINES);
    let vol = |ts: &crate::analysis::Table, _: &StudyRun| {
        column(ts, "polymer_length")
            .into_iter()
            .map(|(t, l)| (t, l * s0))
            .collect()
    };
    let mut table = Csv::new(&["run", "stress", "time", "actin_volume", "mean_length"]);
    for run in runs.iter().filter(|r| r.analysis.is_ok()) {
        if let Ok(ts) = run.timeseries() {
            for ((t, l), (_, m)) in column(&ts, "polymer_length")
                .into_iter()
                .zip(column(&ts, "mean_length"))
            {
                table.push(vec![
                    run.name.clone(),
                    f(run.param(KEY)),
                    f(t),
                    f(l * s0),
                    f(m),
                ]);
            }
        }
    }
    let fig = Figure {
        panels: vec![
            Panel {
                title: Some("actin volume".into()),
                x: Axis::linear("time t (s)"),
                y: Axis::linear("actin volume V (µm³)"),
                series: per_level(runs, KEY, &lv, stress_label, vol),
            },
            Panel {
                title: Some("mean filament length".into()),
                x: Axis::linear("time t (s)"),
                y: Axis::linear("mean length ⟨ℓ⟩ (µm)"),
                series: per_level(runs, KEY, &lv, stress_label, |ts, _| {
                    column(ts, "mean_length")
                }),
            },
        ],
        columns: 2,
        panel_size: (900, 640),
        caption: Some(format!(
            "Fig. S8, f_s = ∞, V = L·πr², r = {r} µm.\n{}",
            study.caption(runs)
        )),
    };
    save(dir, "s8", &fig, &table, Vec::new())
}

/// S9: drag stress σ_d(t) = Γ(t)·v(t)/S, σ_d/σ0 against time (equality line at 1), and the
/// window mean of σ_d/σ0 against σ0.
pub fn s9(dir: &Path, study: &Study, runs: &[StudyRun]) -> Result<Written, String> {
    let o = &study.options;
    let sg = SavitzkyGolay {
        half_window: o.sg_half_window,
        order: o.sg_order,
    };
    let sd = |ts: &crate::analysis::Table, run: &StudyRun| -> Vec<(f64, f64)> {
        let (Ok(t), Ok(h), Ok(g)) = (ts.column("time"), ts.column("height"), ts.column("drag"))
        else {
            return Vec::new();
        };
        let area = run.analysis.as_ref().map(|a| a.area).unwrap_or(f64::NAN);
        crate::analysis::run::velocity(t, h, &sg)
            .map(|v| {
                let s = crate::analysis::stationary::drag_stress(g, &v, area);
                t.iter().copied().zip(s).collect()
            })
            .unwrap_or_default()
    };
    let lv: Vec<f64> = spread(&levels(runs, KEY), LINES)
        .into_iter()
        .filter(|s| *s > 0.0)
        .collect();
    let left = per_level(runs, KEY, &lv, stress_label, sd);
    let mut right = per_level(runs, KEY, &lv, stress_label, |ts, run| {
        let s0 = run.param(KEY);
        sd(ts, run).into_iter().map(|(t, s)| (t, s / s0)).collect()
    });
    if let Some((t0, t1)) = extent(
        right.iter().flat_map(|s| s.points.iter().map(|p| p.0)),
        false,
    ) {
        // black: the colours from 1 on are the stress levels
        right.push(hline(1.0, t0, t1, Some("σ_d = σ₀".into()), 0));
    }
    let ratio = by_stress(runs, |a| {
        a.drag_stress.ratio_mean_in_window.unwrap_or(f64::NAN)
    });
    let (x0, x1) = extent(ratio.iter().map(|p| p.0), true).unwrap_or((1.0, 10.0));
    let third = loglog(
        "σ_d/σ₀ in the v_s window",
        "applied stress σ₀ (Pa)",
        "drag ratio σ_d/σ₀",
        vec![
            points("simulations", ratio, 1),
            hline(1.0, x0, x1, Some("σ_d = σ₀".into()), 0),
        ],
    );
    let mut table = Csv::new(&[
        "run",
        "stress",
        "status",
        "drag_stress_window",
        "ratio_window",
        "ratio_max",
        "first_time_above_stress",
    ]);
    for r in runs {
        let a = r.analysis.as_ref().ok();
        table.push(vec![
            r.name.clone(),
            f(r.param(KEY)),
            r.status(),
            opt(a.map(|a| a.drag_stress.mean_in_window)),
            opt(a.and_then(|a| a.drag_stress.ratio_mean_in_window)),
            opt(a.and_then(|a| a.drag_stress.ratio_max)),
            opt(a.and_then(|a| a.drag_stress.first_time_above_stress)),
        ]);
    }
    let fig = Figure {
        panels: vec![
            Panel {
                title: Some("drag stress".into()),
                x: Axis::linear("time t (s)"),
                y: Axis::linear("drag stress σ_d = Γv/S (Pa)"),
                series: left,
            },
            Panel {
                title: Some("drag stress over applied stress".into()),
                x: Axis::linear("time t (s)"),
                y: Axis::linear("σ_d/σ₀"),
                series: right,
            },
            third,
        ],
        columns: 3,
        panel_size: (760, 600),
        caption: Some(format!("Fig. S9, f_s = ∞.\n{}", study.caption(runs))),
    };
    save(dir, "s9", &fig, &table, Vec::new())
}

#[cfg(test)]
mod tests {
    use super::fraction_band;

    /// Three runs with AA fractions 1, 1, 0 have mean 2/3 and sd 0.47: the band's upper edge
    /// would be 1.14 and its lower one at another time −0.14; both are cut to [0, 1].
    #[test]
    fn fraction_bands_stay_within_zero_and_one() {
        let sd = (2.0f64 / 9.0).sqrt();
        let m = [(0.1, 2.0 / 3.0, sd), (0.2, 1.0 / 3.0, sd), (0.3, 0.5, 0.1)];
        assert_eq!(
            fraction_band(&m, 1.0),
            vec![(0.1, 1.0), (0.2, 1.0 / 3.0 + sd), (0.3, 0.6)]
        );
        assert_eq!(
            fraction_band(&m, -1.0),
            vec![(0.1, 2.0 / 3.0 - sd), (0.2, 0.0), (0.3, 0.4)]
        );
    }
}
