//! Writes the study's outputs: `accuracy.csv`, the SVG plots (error vs each setting and error
//! vs cost, log–log) and `ACCURACY.md` (tables, fitted orders, recommendations, limits).

use super::limits;
use super::stats::log_log_slope;
use super::study::{csv, Row, Scale, Setting};
use super::svg::{LogLogPlot, Series};
use super::FAMILIES;
use std::fmt::Write;
use std::path::Path;

/// Errors larger than this are outside the asymptotic range and left out of the order fit.
pub const FIT_MAX_ERROR: f64 = 0.5;
/// Deterministic errors below this are rounding and left out of the order fit.
pub const FIT_MIN_ERROR: f64 = 1e-9;

/// A fitted convergence order in one setting for one observable.
#[derive(Debug, Clone, PartialEq)]
pub struct Order {
    /// Observable.
    pub observable: &'static str,
    /// Fitted slope of log|error| against log(setting).
    pub slope: f64,
    /// Setting values used by the fit.
    pub used: Vec<f64>,
}

/// The rows of the fit: the run finished, the error is above noise (|e| ≥ 2 SE) and rounding,
/// and within the asymptotic range (|e| < [`FIT_MAX_ERROR`]).
pub fn fit_points(rows: &[Row], setting: Setting, observable: &str) -> Vec<(f64, f64)> {
    rows.iter()
        .filter(|r| r.setting == setting && r.observable == observable && r.ok())
        .filter(|r| {
            let e = r.error.abs();
            !r.noise_dominated() && (FIT_MIN_ERROR..FIT_MAX_ERROR).contains(&e)
        })
        .map(|r| (r.value, r.error))
        .collect()
}

/// Observed orders in `setting` of every observable with at least two fit points.
pub fn orders(rows: &[Row], setting: Setting) -> Vec<Order> {
    observables(rows)
        .into_iter()
        .filter_map(|o| {
            let pts = fit_points(rows, setting, o);
            log_log_slope(&pts).map(|slope| Order {
                observable: o,
                slope,
                used: pts.iter().map(|p| p.0).collect(),
            })
        })
        .collect()
}

fn observables(rows: &[Row]) -> Vec<&'static str> {
    let mut v: Vec<&'static str> = Vec::new();
    for r in rows {
        if !v.contains(&r.observable) {
            v.push(r.observable);
        }
    }
    v
}

fn file_stem(s: Setting) -> &'static str {
    match s {
        Setting::Dt => "dt",
        Setting::Segmentation => "segmentation",
        Setting::Tolerance => "tolerance",
        Setting::ContactIterations => "contact_iterations",
    }
}

fn plot(rows: &[Row], setting: Setting, against_cost: bool) -> Option<LogLogPlot> {
    let series: Vec<Series> = observables(rows)
        .into_iter()
        .filter_map(|o| {
            let points: Vec<(f64, f64, f64)> = rows
                .iter()
                .filter(|r| r.setting == setting && r.observable == o && r.ok())
                .filter(|r| r.error.abs() >= FIT_MIN_ERROR)
                .map(|r| {
                    let x = if against_cost {
                        r.cost.wall_per_sim_s()
                    } else {
                        r.value
                    };
                    (x, r.error.abs(), r.stderr)
                })
                .collect();
            (!points.is_empty()).then(|| Series {
                name: o.to_string(),
                points,
            })
        })
        .collect();
    if series.is_empty() {
        return None;
    }
    let (title, x_label) = if against_cost {
        (
            format!("error vs cost, {} varied", setting.key()),
            "cost (wall seconds per simulated second)".to_string(),
        )
    } else {
        (
            format!("error vs {}", setting.key()),
            setting.label().to_string(),
        )
    };
    Some(LogLogPlot {
        title,
        x_label,
        y_label: "|relative error| (bars: 1 SE; < 1e-9 omitted)".into(),
        series,
    })
}

fn write_file(path: &Path, text: &str) -> Result<(), String> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Writes `accuracy.csv`, the plots and `ACCURACY.md` into `dir` (created if needed).
pub fn write(dir: &Path, scale: Scale, rows: &[Row], wall_s: f64) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    write_file(&dir.join("accuracy.csv"), &csv(rows))?;
    let mut plots = Vec::new();
    for s in Setting::ALL {
        for cost in [false, true] {
            if let Some(p) = plot(rows, s, cost) {
                let name = format!(
                    "error_vs_{}{}.svg",
                    if cost { "cost_" } else { "" },
                    file_stem(s)
                );
                write_file(&dir.join(&name), &p.to_svg())?;
                plots.push((s, name));
            }
        }
    }
    write_file(
        &dir.join("ACCURACY.md"),
        &markdown(scale, rows, wall_s, &plots),
    )
}

fn fmt_err(r: &Row) -> String {
    if !r.ok() {
        return "—".into();
    }
    if r.stderr == 0.0 {
        return format!("{:+.2e} (deterministic)", r.error);
    }
    format!("{:+.2e} ± {:.1e}", r.error, r.stderr)
}

/// The text of `ACCURACY.md`.
pub fn markdown(scale: Scale, rows: &[Row], wall_s: f64, plots: &[(Setting, String)]) -> String {
    let mut o = String::new();
    let mode = match scale {
        Scale::Quick => "quick mode (`actinet accuracy --quick`)",
        Scale::Full => "full mode (`actinet accuracy`)",
    };
    let _ = writeln!(
        o,
        "# Accuracy: what each setting costs and what it buys\n\n\
         Generated by {mode} in {wall_s:.0} s of wall time on one core; the numbers are this \
         run's. Errors are relative, (measured − reference)/|reference|, with one standard \
         error from seeded replicates (or batch means); a row is *noise-dominated* when \
         |error| < 2·SE. Cost is the stepping wall time of the runs behind the row, per \
         simulated second and per vertex-step; it is wall-clock time on the machine that ran the \
         study, including any other load on it.\n"
    );
    o += "## Observables and references\n\n";
    for f in FAMILIES {
        let _ = writeln!(o, "* **{}**: {}", f.name, (f.describe)(scale));
    }
    o += "\nOne knob varies at a time; the others stay at the defaults (dt = 5e-4 s, ds = \
          0.03 µm, tolerance 1e-6, 16 contact iterations) unless the family says otherwise.\n\n";
    o += "## Observed convergence order in dt\n\n\
          Slope of log|error| against log dt over the rows that finished, are above noise \
          (|e| ≥ 2 SE) and rounding (1e-9), and are in the asymptotic range (|e| < 0.5).\n\n\
          | observable | order | dt used (s) |\n|---|---|---|\n";
    for ord in orders(rows, Setting::Dt) {
        let used: Vec<String> = ord.used.iter().map(|v| format!("{v:e}")).collect();
        let _ = writeln!(
            o,
            "| {} | {:.2} | {} |",
            ord.observable,
            ord.slope,
            used.join(", ")
        );
    }
    o += "\nA negative order means the error grows as dt falls: the implicit step damps thermal \
          fluctuations at large dt, and resolving them at small dt reveals a physical bias of the \
          model against the deterministic closed form (the thermal stall and ratchet), not a \
          discretisation error.\n";
    let seg = orders(rows, Setting::Segmentation);
    if !seg.is_empty() {
        o += "\nOrder in the segmentation, same rule:\n\n| observable | order | ds used (µm) |\n|---|---|---|\n";
        for ord in seg {
            let used: Vec<String> = ord.used.iter().map(|v| format!("{v}")).collect();
            let _ = writeln!(
                o,
                "| {} | {:.2} | {} |",
                ord.observable,
                ord.slope,
                used.join(", ")
            );
        }
    }
    o += "\n## Recommended settings\n\n";
    o += &limits::recommendations_markdown(rows);
    o += "\n## Limits of the method (used by `actinet check`)\n\n";
    o += &limits::limits_markdown();
    o += "\n## Plots\n\n";
    for (s, name) in plots {
        let _ = writeln!(o, "![{}]({name})\n", s.key());
    }
    o += "## Table\n\n| setting | value | observable | error ± SE | noise | wall s / sim s | µs / vertex-step | status |\n|---|---|---|---|---|---|---|---|\n";
    for r in rows {
        let _ = writeln!(
            o,
            "| {} | {} | {} | {} | {} | {:.3e} | {:.2} | {} |",
            r.setting.key(),
            r.value,
            r.observable,
            fmt_err(r),
            if r.ok() && r.noise_dominated() {
                "yes"
            } else {
                ""
            },
            r.cost.wall_per_sim_s(),
            r.cost.us_per_vertex_step(),
            r.status.chars().take(90).collect::<String>()
        );
    }
    o
}
