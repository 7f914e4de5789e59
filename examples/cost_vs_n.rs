//! Cost of a time step against the number of filaments N, thread count and peak memory, on
//! BENCHMARKS.md's bench scene (`scenes/bench_N1000.toml` with `filament.initial_count = N`).
//!
//! ```sh
//! cargo build --release
//! cargo run --release --example cost_vs_n -- --out bench-cost [--n 250,1000,4000] \
//!     [--threads 1,2] [--duration 0.01] [--fixed-density] [--set KEY=VALUE ...]
//! cargo run --release --example cost_vs_n -- --out bench-cost --replot [--fixed-density] [--set …]   # redraw from the CSV
//! ```
//!
//! `--fixed-density` widens the piston with N (R = 0.5 µm·√(N/1000)) so that every N has the
//! density of `bench_N1000`; without it N grows in the same piston (denser with N).
//!
//! Each (N, threads) is one `target/release/actinet run` under GNU `/usr/bin/time` (user and
//! system CPU, peak resident memory). CPU µs per vertex-step = (user + system CPU) / vertex
//! steps: less sensitive than wall time to other processes on a shared machine (it still
//! includes the run's setup and its share of cache contention). Writes `cost_vs_n.csv`, a
//! log–log plot `cost_vs_n.png`/`.svg` and prints a Markdown table.

use actinet::plot::{Axis, Figure, Mark, Panel, Series};
use std::path::{Path, PathBuf};
use std::process::Command;

/// One measured run.
struct Row {
    n: u32,
    threads: u32,
    vertex_steps: f64,
    wall_s: f64,
    cpu_s: f64,
    peak_rss_mib: f64,
    cg_per_solve: f64,
    solves_per_step: f64,
}

impl Row {
    fn cpu_us_per_vertex_step(&self) -> f64 {
        self.cpu_s * 1e6 / self.vertex_steps
    }
    fn wall_us_per_vertex_step(&self) -> f64 {
        self.wall_s * 1e6 / self.vertex_steps
    }
}

fn list(arg: &str) -> Result<Vec<u32>, String> {
    arg.split(',')
        .map(|v| v.trim().parse().map_err(|_| format!("not a count: {v:?}")))
        .collect()
}

fn measure(
    actinet: &Path,
    out: &Path,
    n: u32,
    threads: u32,
    duration: f64,
    extra: &[String],
) -> Result<Row, String> {
    let dir = out.join(format!("runs/N{n}_t{threads}"));
    let _ = std::fs::remove_dir_all(&dir);
    let timing = out.join(format!("runs/N{n}_t{threads}.time"));
    std::fs::create_dir_all(out.join("runs")).map_err(|e| e.to_string())?;
    let mut cmd = Command::new("/usr/bin/time");
    cmd.arg("-f")
        .arg("%e %U %S %M")
        .arg("-o")
        .arg(&timing)
        .arg(actinet)
        .args(["run", "scenes/bench_N1000.toml", "--quiet", "--out"])
        .arg(&dir)
        .args(["--set", &format!("filament.initial_count={n}")])
        .args(["--set", &format!("run.threads={threads}")])
        .args(["--set", &format!("run.duration={duration}")]);
    for s in extra {
        cmd.args(["--set", s]);
    }
    let status = cmd
        .status()
        .map_err(|e| format!("/usr/bin/time (GNU time) is needed: {e}"))?;
    if !status.success() {
        return Err(format!(
            "N = {n}, {threads} threads: the run failed ({status})"
        ));
    }
    let t = std::fs::read_to_string(&timing).map_err(|e| e.to_string())?;
    let f: Vec<f64> = t
        .split_whitespace()
        .rev()
        .take(4)
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .map(|v| v.parse().unwrap_or(f64::NAN))
        .collect();
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("summary.json")).map_err(|e| e.to_string())?,
    )
    .map_err(|e| e.to_string())?;
    let num = |k: &str| summary[k].as_f64().unwrap_or(f64::NAN);
    Ok(Row {
        n,
        threads,
        vertex_steps: summary["counters"]["vertex_steps"]
            .as_f64()
            .unwrap_or(f64::NAN),
        wall_s: num("wall_time_s"),
        cpu_s: f[1] + f[2],
        peak_rss_mib: f[3] / 1024.0,
        cg_per_solve: num("mean_cg_iterations_per_solve"),
        solves_per_step: num("mean_solves_per_step"),
    })
}

fn main() -> Result<(), String> {
    let mut out = PathBuf::from("bench-cost");
    let (mut ns, mut threads, mut duration) = (vec![250, 1000, 4000], vec![1, 2], 0.01);
    let mut extra = Vec::new();
    let mut replot = false;
    let mut fixed_density = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--out" => out = PathBuf::from(value()?),
            "--n" => ns = list(&value()?)?,
            "--threads" => threads = list(&value()?)?,
            "--duration" => {
                let v = value()?;
                duration = v.parse().map_err(|_| format!("--duration {v:?}"))?
            }
            "--set" => extra.push(value()?),
            "--replot" => replot = true,
            "--fixed-density" => fixed_density = true,
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    let rows = if replot {
        let rows = read_csv(&out.join("cost_vs_n.csv"))?;
        threads = rows.iter().map(|r| r.threads).collect();
        threads.sort_unstable();
        threads.dedup();
        rows
    } else {
        measure_all(&out, &ns, &threads, duration, &extra, fixed_density)?
    };
    report(&out, &rows, &threads, duration, fixed_density, &extra)
}

/// Reads back the rows of a `cost_vs_n.csv`.
fn read_csv(path: &Path) -> Result<Vec<Row>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    text.lines()
        .skip(1)
        .map(|line| {
            let f: Vec<f64> = line
                .split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect();
            if f.len() != 11 {
                return Err(format!("{}: malformed row {line:?}", path.display()));
            }
            Ok(Row {
                n: f[0] as u32,
                threads: f[1] as u32,
                vertex_steps: f[3],
                wall_s: f[4],
                cpu_s: f[5],
                peak_rss_mib: f[10],
                cg_per_solve: f[9],
                solves_per_step: f[8],
            })
        })
        .collect()
}

fn measure_all(
    out: &Path,
    ns: &[u32],
    threads: &[u32],
    duration: f64,
    extra: &[String],
    fixed_density: bool,
) -> Result<Vec<Row>, String> {
    let actinet = PathBuf::from("target/release/actinet");
    if !actinet.exists() {
        return Err("build the binary first: cargo build --release".into());
    }
    let mut rows = Vec::new();
    for &n in ns {
        let mut sets = extra.to_vec();
        if fixed_density {
            sets.push(format!(
                "piston.radius={}",
                0.5 * (n as f64 / 1000.0).sqrt()
            ));
        }
        for &t in threads {
            let r = measure(&actinet, out, n, t, duration, &sets)?;
            eprintln!(
                "N = {n}, {t} thread(s): {:.1} CPU µs per vertex-step",
                r.cpu_us_per_vertex_step()
            );
            rows.push(r);
        }
    }
    Ok(rows)
}

/// The cost axis's range: from just below the lowest point to 4× the highest, so that the
/// legend has the upper part of the plot to itself.
fn headroom(series: &[Series]) -> (f64, f64) {
    let ys = (series.iter().flat_map(|se| se.points.iter().map(|p| p.1)))
        .filter(|y| y.is_finite() && *y > 0.0);
    let (lo, hi) = ys.fold((f64::INFINITY, 0.0_f64), |(lo, hi), y| {
        (lo.min(y), hi.max(y))
    });
    (lo / 1.25, hi * 4.0)
}

/// Writes the CSV, the plot and the Markdown table.
fn report(
    out: &Path,
    rows: &[Row],
    threads: &[u32],
    duration: f64,
    fixed_density: bool,
    extra: &[String],
) -> Result<(), String> {
    let mut csv = String::from(
        "n,threads,vertices,vertex_steps,wall_s,cpu_s,cpu_us_per_vertex_step,\
         wall_us_per_vertex_step,solves_per_step,cg_iterations_per_solve,peak_rss_mib\n",
    );
    println!("| N | threads | CPU µs/vertex-step | wall µs/vertex-step | solves/step | CG iterations/solve | peak RSS (MiB) |");
    println!("|---:|---:|---:|---:|---:|---:|---:|");
    for r in rows {
        csv += &format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            r.n,
            r.threads,
            11 * r.n,
            r.vertex_steps,
            r.wall_s,
            r.cpu_s,
            r.cpu_us_per_vertex_step(),
            r.wall_us_per_vertex_step(),
            r.solves_per_step,
            r.cg_per_solve,
            r.peak_rss_mib
        );
        println!(
            "| {} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.0} |",
            r.n,
            r.threads,
            r.cpu_us_per_vertex_step(),
            r.wall_us_per_vertex_step(),
            r.solves_per_step,
            r.cg_per_solve,
            r.peak_rss_mib
        );
    }
    std::fs::write(out.join("cost_vs_n.csv"), csv).map_err(|e| e.to_string())?;
    let mut series = Vec::new();
    for (k, &t) in threads.iter().enumerate() {
        let pick = |f: fn(&Row) -> f64| -> Vec<(f64, f64)> {
            rows.iter()
                .filter(|r| r.threads == t)
                .map(|r| (r.n as f64, f(r)))
                .collect()
        };
        series.push(Series {
            label: Some(format!("actinet, {t} thread(s), wall")),
            points: pick(Row::wall_us_per_vertex_step),
            mark: Mark::Line,
            color: 1 + k,
        });
        if t == 1 {
            series.push(Series {
                label: Some("actinet, 1 thread, CPU".into()),
                points: pick(Row::cpu_us_per_vertex_step),
                mark: Mark::Dashed,
                color: 1,
            });
        }
    }
    series.push(Series {
        label: Some("C++ engine (DESIGN.md, fixed piston), wall".into()),
        points: vec![(250.0, 6.4), (1000.0, 16.7), (4000.0, 28.9)],
        mark: Mark::Points,
        color: 0,
    });
    series.push(Series {
        label: Some("issue 5 target".into()),
        points: vec![(1000.0, 3.3), (4000.0, 5.8)],
        mark: Mark::Dashed,
        color: 0,
    });
    let figure = Figure {
        panels: vec![Panel {
            title: Some("cost of a step against N (bench scene, steric on)".into()),
            x: Axis {
                // a margin on both sides, so that the smallest and largest N sit inside
                range: rows
                    .iter()
                    .map(|r| r.n as f64)
                    .fold(None, |acc: Option<(f64, f64)>, n| {
                        Some(acc.map_or((n, n), |(lo, hi)| (lo.min(n), hi.max(n))))
                    })
                    .map(|(lo, hi)| (lo / 1.25, hi * 1.25)),
                ..Axis::log("filaments N (11 vertices each)")
            },
            y: Axis {
                // headroom above the C++ engine's points for the legend
                range: Some(headroom(&series)),
                ..Axis::log("µs per vertex-step")
            },
            series,
        }],
        columns: 1,
        panel_size: (1000, 640),
        caption: Some(format!(
            "scenes/bench_N1000.toml with filament.initial_count = N ({}),\n\
             run.duration = {duration} s from the random placement, dt = 5e-4 s; one run per point.\n\
             Settings: {}.\n\
             CPU = user + system CPU of the process.",
            if fixed_density {
                "R = 0.5 µm·√(N/1000): fixed density"
            } else {
                "same piston, so density grows with N"
            },
            if extra.is_empty() {
                "the scene's defaults".to_string()
            } else {
                extra.join(", ")
            }
        )),
    };
    figure
        .save(&out.join("cost_vs_n"))
        .map_err(|e| e.to_string())?;
    eprintln!("wrote {}", out.join("cost_vs_n.{csv,png,svg}").display());
    Ok(())
}
