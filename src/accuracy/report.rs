//! Writes the study's outputs: `accuracy.csv`, the SVG plots (error vs each setting and error
//! vs cost, log–log) and `ACCURACY.md` (tables, fitted orders, recommendations, limits).

use super::limits;
use super::stats::log_log_slope;
use super::study::{csv, Row, Scale, Setting, StudyTime};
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
                        r.cost.cpu_per_sim_s()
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
            "cost (CPU seconds per simulated second, one core)".to_string(),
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
        y_label: "|relative error| (rounding-level errors < 1e-9 omitted)".into(),
        series,
    })
}

fn write_file(path: &Path, text: &str) -> Result<(), String> {
    crate::output::atomic::write_atomic(path, text.as_bytes()).map_err(|e| e.to_string())
}

/// Writes `accuracy.csv`, the plots and `ACCURACY.md` into `dir` (created if needed).
pub fn write(dir: &Path, scale: Scale, rows: &[Row], time: &StudyTime) -> Result<(), String> {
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
        &markdown(scale, rows, time, &plots),
    )
}

/// The section of `ACCURACY.md` that points to the studies written by their own commands.
pub const STUDIES_ELSEWHERE: &str = "## Network and thermal-shape studies\n\n\
     Two studies have their own command and report, beside this file: \
     [network/network.md](network/network.md) (`actinet accuracy --network`: the reference \
     scene at R = 0.2 µm, one solver setting changed at a time, with v_s, ρ_s, crossings per \
     filament-second, the load the network felt over σ0 and the cost; resumable, its runs kept \
     under `network/runs/`) and [shape/shape.md](shape/shape.md) (`actinet accuracy --shape`: \
     a free filament's ⟨R²⟩ against the discrete worm-like chain at eight time steps).\n\n";

/// Decimals that show a percentage whose standard error is `se` (relative) to its first
/// significant digit: 1 for SE ≥ 0.1%, up to 4.
pub fn percent_decimals(se: f64) -> usize {
    let p = 100.0 * se;
    if p > 0.0 && p.is_finite() {
        (-p.log10()).ceil().clamp(1.0, 4.0) as usize
    } else {
        1
    }
}

/// Error to resolve in [`noise_markdown`]'s estimate of the runs needed (relative).
const RESOLVE_ERROR: f64 = 0.05;

/// The "where noise dominates" section: per family with statistical errors, the finished rows
/// within 2 SE of the reference, those above it, and, from the median standard error, how many
/// times the runs it would take to resolve a [`RESOLVE_ERROR`] error at 2 SE (SE ∝ 1/√runs).
pub fn noise_markdown(rows: &[Row]) -> String {
    let mut o = String::new();
    for f in FAMILIES {
        let stat: Vec<&Row> = rows
            .iter()
            .filter(|r| r.family == f.name && r.ok() && r.stderr > 0.0)
            .collect();
        if stat.is_empty() {
            continue;
        }
        let noisy = stat.iter().filter(|r| r.noise_dominated()).count();
        let mut se: Vec<f64> = stat.iter().map(|r| r.stderr).collect();
        se.sort_by(f64::total_cmp);
        let median = se[se.len() / 2];
        let _ = write!(
            o,
            "* **{}**: {noisy} of {} rows noise-dominated (median SE {:.d$}%)",
            f.name,
            stat.len(),
            100.0 * median,
            d = percent_decimals(median)
        );
        let above: Vec<String> = stat
            .iter()
            .filter(|r| !r.noise_dominated())
            .map(|r| {
                format!(
                    "{} = {} {} ({:+.d$} ± {:.d$}%)",
                    r.setting.key(),
                    r.value,
                    r.observable,
                    100.0 * r.error,
                    100.0 * r.stderr,
                    d = percent_decimals(r.stderr)
                )
            })
            .collect();
        if !above.is_empty() && noisy * 2 > stat.len() {
            let _ = write!(o, "; above noise: {}", above.join(", "));
        }
        let factor = (2.0 * median / RESOLVE_ERROR).powi(2);
        if factor > 2.0 {
            let _ = write!(
                o,
                "; resolving a {:.0}% error at 2 SE would take about {factor:.0}× the runs",
                100.0 * RESOLVE_ERROR
            );
        }
        o += ".\n";
    }
    o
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
pub fn markdown(
    scale: Scale,
    rows: &[Row],
    time: &StudyTime,
    plots: &[(Setting, String)],
) -> String {
    let mut o = String::new();
    let mode = match scale {
        Scale::Quick => "quick mode (`actinet accuracy --quick`)",
        Scale::Full => "full mode (`actinet accuracy`)",
    };
    let _ = writeln!(
        o,
        "# Accuracy: what each setting costs and what it buys\n\n\
         Generated by {mode} in {:.0} s of wall time on one core of a shared machine ({:.0} s \
         of CPU: its running time on an unloaded core); the numbers are this \
         run's. Errors are relative, (measured − reference)/|reference|, with one standard \
         error from seeded replicates (or batch means); a row is *noise-dominated* when \
         |error| < 2·SE. Cost is the CPU time of the (single-threaded) runs behind the row spent \
         stepping, per simulated second and per vertex-step: their wall time on an unloaded \
         core, not inflated by other load on the machine.\n",
        time.wall_s, time.cpu_s
    );
    o += "## Observables and references\n\n";
    for f in FAMILIES {
        let _ = writeln!(o, "* **{}**: {}", f.name, (f.describe)(scale));
    }
    o += "\nOne knob varies at a time; the others stay at the defaults (dt = 5e-4 s, ds = \
          0.03 µm, tolerance 1e-6, 16 contact iterations) unless the family says otherwise.\n\n";
    o += STUDIES_ELSEWHERE;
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
    let negative: Vec<&str> = orders(rows, Setting::Dt)
        .iter()
        .filter(|o| o.slope < 0.0)
        .map(|o| o.observable)
        .collect();
    if !negative.is_empty() {
        let _ = writeln!(
            o,
            "\nA negative order ({}) means the error grows as dt falls, towards a limit that is \
             not zero: the implicit step damps thermal fluctuations at large dt, and resolving \
             them at small dt reveals a small bias of the model against the closed form, not a \
             discretisation error.{}",
            negative.join(", "),
            if negative.contains(&"stall_load_thermal") {
                " For the stall load it is the +2e-4 of f_s that the averaged load's own residual \
                 fluctuation leaves, var(f̄)/(2·f0) (engine::growth::load_memory)."
            } else {
                ""
            }
        );
    }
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
    o += "\n## Where noise dominates\n\n\
          A row is noise-dominated when |error| < 2 SE: the setting's effect, if any, is below \
          what the study's runs resolve, and its plot marker is hollow (for an observable with a \
          closed form, noise-dominated at every setting means exact to the study's resolution). \
          The standard error \
          falls only as 1/√runs, so where the estimate below asks for many times the runs, a \
          modest increase in seeds or duration does not change the verdict (for the network: \
          its dt convergence shows only where it is listed above noise).\n\n";
    o += &noise_markdown(rows);
    o += "\n## Recommended settings\n\n";
    o += &limits::recommendations_markdown(rows);
    o += "\n## Limits of the method (used by `actinet check`)\n\n";
    o += &limits::limits_markdown();
    o += "\n## Plots\n\n";
    for (s, name) in plots {
        let _ = writeln!(o, "![{}]({name})\n", s.key());
    }
    o += "## Table\n\n| setting | value | observable | error ± SE | noise | CPU s / sim s | µs / vertex-step | status |\n|---|---|---|---|---|---|---|---|\n";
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
            r.cost.cpu_per_sim_s(),
            r.cost.us_per_vertex_step(),
            crate::text::shorten(&r.status, 90)
        );
    }
    o
}
