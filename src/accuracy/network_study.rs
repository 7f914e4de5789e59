//! `actinet accuracy --network`: what the solver settings cost the network's observables.
//!
//! The reference scene (`scenes/piston.toml`) on a piston of radius [`RADIUS`] for
//! [`DURATION`] s, at two stresses, one setting changed at a time from the shipped defaults:
//! contact iterations, the Brownian stopping rule, the time step and the lid control. Each run
//! is an ordinary `actinet run` folder under `DIR/runs/<stress>Pa/<setting>/seed<k>/`; a run
//! whose `summary.json` says it completed is never run again, so the study resumes where it
//! stopped and its small outputs can be kept in git as they land.
//!
//! Over the window [[`WINDOW`]] of each run (the lid has left its floor at both stresses):
//! * v_s, the slope of a least-squares line through h(t) (µm/s);
//! * ρ_s, the mean density (µm⁻²);
//! * the crossings per filament-second (Σ `crossings` / Σ N·Δt);
//! * the mean load the network felt over σ0 (mean `lid_stress_mean` / σ0);
//! * the cost, µs per vertex-step of the whole run (wall clock: compare within one machine).
//!
//! Each setting's row gives the mean over its seeds with the standard error of that mean, and
//! its difference from the defaults with the standard error of the difference (the seeds of
//! two settings are independent samples: trajectories decorrelate within a fraction of a
//! second).

use crate::analysis::fit::linear_fit;
use crate::analysis::Table;
use crate::output::atomic::write_atomic;
use crate::run::{run, RunOptions};
use crate::scene::Scene;
use crate::stats::{mean_variance, Spread};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Piston radius of the study (µm).
pub const RADIUS: f64 = 0.2;
/// Simulated time of each run (s).
pub const DURATION: f64 = 3.5;
/// The measurement window (s).
pub const WINDOW: [f64; 2] = [2.5, 3.5];
/// The two stresses (Pa): 100 and 1000 pN on the paper's S = 0.785 µm².
pub const STRESSES: [f64; 2] = [127.3, 1273.2];

/// The reference scene the study starts from (built in, so the study runs from anywhere).
const BASE_SCENE: &str = include_str!("../../scenes/piston.toml");

/// The settings compared, each as its `--set` overrides on top of the shipped defaults.
pub const SETTINGS: [(&str, &[&str]); 10] = [
    ("defaults", &[]),
    ("contact_iterations=1", &["solver.contact_iterations=1"]),
    ("contact_iterations=2", &["solver.contact_iterations=2"]),
    ("contact_iterations=4", &["solver.contact_iterations=4"]),
    ("contact_iterations=8", &["solver.contact_iterations=8"]),
    (
        "brownian_tolerance=0.05",
        &["solver.brownian_tolerance=0.05"],
    ),
    (
        "contact_iterations=1+brownian_tolerance=0.05",
        &[
            "solver.contact_iterations=1",
            "solver.brownian_tolerance=0.05",
        ],
    ),
    ("dt=1e-3", &["run.dt=0.001"]),
    ("dt=2.5e-4", &["run.dt=0.00025"]),
    ("lid=force", &["lid.control=\"force\""]),
];

/// One run of the study.
#[derive(Debug, Clone)]
struct Plan {
    stress: f64,
    setting: &'static str,
    overrides: Vec<String>,
    seed: u64,
    dir: PathBuf,
}

/// What one finished run measured over the window.
#[derive(Debug, Clone, Copy)]
struct Measured {
    velocity: f64,
    density: f64,
    crossings_per_filament_second: f64,
    load_over_stress: f64,
    us_per_vertex_step: f64,
}

/// The runs of `seeds` seeds, seed by seed (so that a stopped study has every setting at its
/// first seeds), then stress by stress, then setting by setting.
fn plans(out: &Path, seeds: u64) -> Vec<Plan> {
    let mut v = Vec::new();
    for seed in 1..=seeds {
        for stress in STRESSES {
            for (setting, sets) in SETTINGS {
                let mut overrides = vec![
                    format!("piston.radius={RADIUS}"),
                    format!("run.duration={DURATION}"),
                    format!("lid.stress={stress}"),
                    format!("run.seed={seed}"),
                    "run.threads=1".to_string(),
                ];
                overrides.extend(sets.iter().map(|s| s.to_string()));
                v.push(Plan {
                    stress,
                    setting,
                    overrides,
                    seed,
                    dir: out
                        .join("runs")
                        .join(format!("{stress}Pa"))
                        .join(setting)
                        .join(format!("seed{seed}")),
                });
            }
        }
    }
    v
}

/// The run in `dir` finished (its `summary.json` says `completed`).
fn completed(dir: &Path) -> bool {
    std::fs::read(dir.join("summary.json"))
        .ok()
        .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
        .is_some_and(|v| v["status"] == "completed")
}

/// Reads the window's observables of the finished run in `p.dir`.
fn measure(p: &Plan) -> Result<Measured, String> {
    let fail = |e: &dyn std::fmt::Display| format!("{}: {e}", p.dir.display());
    let ts = Table::read(&p.dir.join("timeseries.csv")).map_err(|e| fail(&e))?;
    let col = |name: &str| ts.column(name).map_err(|e| fail(&e));
    let (t, h, rho) = (col("time")?, col("height")?, col("density")?);
    let (felt, crossings, n) = (
        col("lid_stress_mean")?,
        col("crossings")?,
        col("filaments")?,
    );
    let idx: Vec<usize> = (0..t.len())
        .filter(|&i| t[i] >= WINDOW[0] && t[i] <= WINDOW[1])
        .collect();
    if idx.len() < 3 {
        return Err(fail(&format!(
            "fewer than 3 samples in the window {WINDOW:?} s"
        )));
    }
    let pick = |x: &[f64]| idx.iter().map(|&i| x[i]).collect::<Vec<f64>>();
    let fit = linear_fit(&pick(t), &pick(h)).map_err(|e| fail(&e))?;
    let mean = |x: &[f64]| pick(x).iter().sum::<f64>() / idx.len() as f64;
    // crossings of each row happened over the interval since the previous row
    let (mut crossed, mut exposure) = (0.0, 0.0);
    for &i in idx.iter().filter(|&&i| i > 0) {
        crossed += crossings[i];
        exposure += n[i] * (t[i] - t[i - 1]);
    }
    let summary: serde_json::Value = std::fs::read(p.dir.join("summary.json"))
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok())
        .ok_or_else(|| fail(&"summary.json unreadable"))?;
    Ok(Measured {
        velocity: fit.slope,
        density: mean(rho),
        crossings_per_filament_second: crossed / exposure,
        load_over_stress: mean(felt) / p.stress,
        us_per_vertex_step: summary["us_per_vertex_step"].as_f64().unwrap_or(f64::NAN),
    })
}

/// Mean and standard error of the mean (NaN below two values).
fn mean_se(x: &[f64]) -> (f64, f64) {
    let (m, var) = mean_variance(x, Spread::Sample);
    (m, (var / x.len() as f64).sqrt())
}

/// Runs the study into `out` (the runs not yet completed, `jobs` at a time; none when
/// `collect`) with `seeds` seeds per setting and stress, writing `network.csv` and
/// `network.md` there from every completed run after each run and at the end. `progress`
/// receives a line per run.
pub fn run_network_study(
    out: &Path,
    seeds: u64,
    jobs: usize,
    collect: bool,
    progress: &(dyn Fn(String) + Sync),
) -> Result<(), String> {
    let all = plans(out, seeds);
    let pending: Vec<&Plan> = match collect {
        true => Vec::new(),
        false => all.iter().filter(|p| !completed(&p.dir)).collect(),
    };
    // one report written at a time (they share their temporary files)
    let reporting = std::sync::Mutex::new(());
    let done = all.iter().filter(|p| completed(&p.dir)).count();
    progress(match collect {
        true => format!("{} runs, {done} completed: the report only", all.len()),
        false => format!(
            "{} runs, {done} completed, {} to run ({jobs} at a time)",
            all.len(),
            pending.len()
        ),
    });
    let one = |p: &Plan| -> Result<(), String> {
        let (scene, warnings) =
            Scene::from_toml_with_overrides(BASE_SCENE, "scenes/piston.toml", &p.overrides)
                .map_err(|e| e.to_string())?;
        let opts = RunOptions::default();
        let s = run(scene, warnings, &p.dir, &opts).map_err(|e| e.to_string())?;
        progress(format!(
            "{} Pa, {}, seed {}: {:.0} s",
            p.stress, p.setting, p.seed, s.wall_time_s
        ));
        let _one_at_a_time = reporting.lock().unwrap_or_else(|e| e.into_inner());
        report(out, &all)
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| e.to_string())?;
    let failures: Vec<String> = pool.install(|| {
        use rayon::prelude::*;
        pending.par_iter().filter_map(|p| one(p).err()).collect()
    });
    report(out, &all)?;
    match failures.first() {
        Some(f) => Err(format!("{} runs failed; the first: {f}", failures.len())),
        None => Ok(()),
    }
}

/// Writes `network.csv` (one row per setting and stress) and `network.md` from the completed
/// runs among `all`.
fn report(out: &Path, all: &[Plan]) -> Result<(), String> {
    let mut csv = String::from(
        "stress_pa,setting,seeds,v_s_um_per_s,v_s_se,v_s_diff,v_s_diff_se,rho_s_per_um2,\
         rho_s_se,rho_s_diff,rho_s_diff_se,crossings_per_filament_s,crossings_se,\
         load_over_sigma0,load_se,us_per_vertex_step\n",
    );
    let mut md = format!(
        "# Network accuracy: solver settings against the network's observables\n\n\
         `actinet accuracy --network` (src/accuracy/network_study.rs): `scenes/piston.toml` at \
         R = {RADIUS} µm for {DURATION} s, one setting changed at a time from the defaults; \
         v_s, ρ_s, crossings and the load felt over {WINDOW:?} s; mean ± standard error over \
         the completed seeds, and the difference from the defaults ± its standard error \
         (relative to the defaults' mean). Cost: µs per vertex-step (wall clock).\n\n\
         | σ0 (Pa) | setting | seeds | v_s (µm/s) | Δv_s | ρ_s (µm⁻²) | Δρ_s | crossings per \
         filament-s | load/σ0 | µs/vertex-step |\n|---|---|---|---|---|---|---|---|---|---|\n"
    );
    for stress in STRESSES {
        let of = |setting: &str| -> Result<Vec<Measured>, String> {
            all.iter()
                .filter(|p| p.stress == stress && p.setting == setting && completed(&p.dir))
                .map(measure)
                .collect()
        };
        let base = of("defaults")?;
        let (bv, bv_se) = mean_se(&base.iter().map(|m| m.velocity).collect::<Vec<_>>());
        let (br, br_se) = mean_se(&base.iter().map(|m| m.density).collect::<Vec<_>>());
        for (setting, _) in SETTINGS {
            let m = of(setting)?;
            if m.is_empty() {
                continue;
            }
            let stat = |f: fn(&Measured) -> f64| mean_se(&m.iter().map(f).collect::<Vec<_>>());
            let (v, v_se) = stat(|m| m.velocity);
            let (r, r_se) = stat(|m| m.density);
            let (c, c_se) = stat(|m| m.crossings_per_filament_second);
            let (l, l_se) = stat(|m| m.load_over_stress);
            let (cost, _) = stat(|m| m.us_per_vertex_step);
            let (dv, dv_se) = ((v - bv) / bv, (v_se.hypot(bv_se)) / bv);
            let (dr, dr_se) = ((r - br) / br, (r_se.hypot(br_se)) / br);
            let _ = writeln!(
                csv,
                "{stress},{setting},{},{v},{v_se},{dv},{dv_se},{r},{r_se},{dr},{dr_se},{c},{c_se},\
                 {l},{l_se},{cost}",
                m.len()
            );
            let pm = |x: f64, se: f64, digits: usize| {
                if se.is_finite() {
                    format!("{x:.digits$} ± {se:.digits$}")
                } else {
                    format!("{x:.digits$}")
                }
            };
            let pct = |x: f64, se: f64| {
                if setting == "defaults" || !x.is_finite() {
                    "–".to_string()
                } else if se.is_finite() {
                    format!("{:+.1} ± {:.1} %", 100.0 * x, 100.0 * se)
                } else {
                    format!("{:+.1} %", 100.0 * x)
                }
            };
            let _ = writeln!(
                md,
                "| {stress} | {setting} | {} | {} | {} | {} | {} | {} | {} | {cost:.1} |",
                m.len(),
                pm(v, v_se, 4),
                pct(dv, dv_se),
                pm(r, r_se, 0),
                pct(dr, dr_se),
                pm(c, c_se, 2),
                pm(l, l_se, 4),
            );
        }
    }
    write_atomic(&out.join("network.csv"), csv.as_bytes()).map_err(|e| e.to_string())?;
    write_atomic(&out.join("network.md"), md.as_bytes()).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With no completed run the report is the table's header alone, not an error.
    #[test]
    fn a_study_without_runs_reports_an_empty_table() {
        let dir = std::env::temp_dir().join(format!("actinet-netstudy-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        run_network_study(&dir, 1, 1, true, &|_| {}).unwrap();
        let md = std::fs::read_to_string(dir.join("network.md")).unwrap();
        assert!(
            md.trim_end()
                .ends_with("|---|---|---|---|---|---|---|---|---|---|"),
            "{md}"
        );
        let csv = std::fs::read_to_string(dir.join("network.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Every setting of the study is a valid scene at both stresses, and the plan runs seed
    /// by seed, each run in its own folder.
    #[test]
    fn every_planned_run_is_a_valid_scene_in_its_own_folder() {
        let all = plans(Path::new("out"), 2);
        assert_eq!(all.len(), 2 * STRESSES.len() * SETTINGS.len());
        assert!(all[..all.len() / 2].iter().all(|p| p.seed == 1));
        let mut dirs: Vec<&PathBuf> = all.iter().map(|p| &p.dir).collect();
        dirs.sort();
        dirs.dedup();
        assert_eq!(dirs.len(), all.len());
        for p in &all {
            let (scene, _) =
                Scene::from_toml_with_overrides(BASE_SCENE, "piston.toml", &p.overrides)
                    .unwrap_or_else(|e| panic!("{}: {e}", p.setting));
            assert_eq!(scene.run.seed.0, p.seed);
        }
    }
}
