//! A study: the sweep behind one or more figures (a base scene, fixed overrides, a grid and
//! replicates), run through the sweep machinery into `DIR/<study>/` and analysed run by run
//! with [`analyze_run`].

use super::Scale;
use crate::analysis::{analyze_run, Analysis, AnalysisOptions, Table};
use crate::sweep::manifest::{run_dir, RunState};
use crate::sweep::{run_local, Prepared};
use std::path::{Path, PathBuf};

/// Cost of the engine per vertex and step used for the estimates printed before a study runs
/// (s); measured 30–100 µs on networks on the project's 2-core machine.
pub const COST_PER_VERTEX_STEP: f64 = 50e-6;

/// The sweep behind a figure family at one scale.
#[derive(Debug, Clone)]
pub struct Study {
    /// Folder name under `DIR` (`stress`, `free`, `stall`, ...).
    pub name: &'static str,
    /// The scale it was built for.
    pub scale: Scale,
    /// Text of the base scene (written to `DIR/<name>/scene.toml`).
    pub scene: String,
    /// Master seed of the sweep.
    pub seed: u64,
    /// Runs per grid point.
    pub replicates: u64,
    /// Fixed overrides `(dotted key, TOML value)`.
    pub set: Vec<(String, String)>,
    /// Swept keys with their values (TOML values, in order).
    pub grid: Vec<(String, Vec<String>)>,
    /// Analysis windows fitted to the run length.
    pub options: AnalysisOptions,
}

/// One run of a study, with its analysis when it completed.
#[derive(Debug, Clone)]
pub struct StudyRun {
    /// Run folder name.
    pub name: String,
    /// `run.seed`.
    pub seed: u64,
    /// Replicate index.
    pub replicate: u64,
    /// Swept keys with canonical values, in grid order.
    pub params: Vec<(String, String)>,
    /// The run folder.
    pub dir: PathBuf,
    /// `Ok` analysis of a completed run, or why there is none (failed, pending, analysis error).
    pub analysis: Result<Analysis, String>,
}

impl StudyRun {
    /// The value of swept key `key` as a number (NaN if absent or not a number).
    pub fn param(&self, key: &str) -> f64 {
        self.params
            .iter()
            .find(|(k, _)| k == key)
            .and_then(|(_, v)| v.parse().ok())
            .unwrap_or(f64::NAN)
    }

    /// The run's `timeseries.csv`.
    pub fn timeseries(&self) -> Result<Table, String> {
        Table::read(&self.dir.join("timeseries.csv")).map_err(|e| e.to_string())
    }

    /// `completed`, or the reason the run has no analysis.
    pub fn status(&self) -> String {
        match &self.analysis {
            Ok(_) => "completed".into(),
            Err(e) => e.clone(),
        }
    }
}

/// How to run the study's sweep.
#[derive(Debug, Clone, Default)]
pub struct Execution {
    /// Runs at once on this machine.
    pub jobs: usize,
    /// Write `sweep.sbatch` instead of running (then `--collect` with the sweep command, or
    /// rerun the figure command once the array is done).
    pub slurm: bool,
    /// No line per finished run.
    pub quiet: bool,
}

impl Study {
    /// The sweep file text (`scene = "scene.toml"`, relative to the study folder).
    pub fn sweep_toml(&self) -> String {
        let mut s = format!(
            "# the sweep behind actinet's figures ({} study, {} scale), written by `actinet figure`\n\
             scene = \"scene.toml\"\nseed = {}\nreplicates = {}\n\n[set]\n",
            self.name,
            self.scale.name(),
            self.seed,
            self.replicates
        );
        for (k, v) in &self.set {
            s.push_str(&format!("\"{k}\" = {v}\n"));
        }
        s.push_str("\n[grid]\n");
        for (k, vs) in &self.grid {
            s.push_str(&format!("\"{k}\" = [{}]\n", vs.join(", ")));
        }
        s
    }

    /// Number of runs.
    pub fn runs(&self) -> usize {
        self.grid.iter().map(|(_, v)| v.len()).product::<usize>() * self.replicates as usize
    }

    /// The value of a fixed override or of the base scene, as text (for captions); `None`
    /// for a swept key.
    pub fn fixed(&self, key: &str) -> Option<String> {
        if self.grid.iter().any(|(k, _)| k == key) {
            return None;
        }
        if let Some((_, v)) = self.set.iter().find(|(k, _)| k == key) {
            return Some(v.clone());
        }
        let table: toml::Table = self.scene.parse().ok()?;
        let (sec, k) = key.split_once('.')?;
        table.get(sec)?.get(k).map(|v| v.to_string())
    }

    /// A number from [`Study::fixed`] (NaN if absent).
    pub fn fixed_f64(&self, key: &str) -> f64 {
        self.fixed(key)
            .and_then(|v| v.parse().ok())
            .unwrap_or(f64::NAN)
    }

    /// Estimated single-core cost (s) of all runs: filaments reach ℓm within 0.33 s and stay,
    /// so a run of length T holds about k·S·t filaments of ℓm/ds + 1 vertices at time t, i.e.
    /// (ℓm/ds + 1)·k·S·T²/2 vertex-seconds, times [`COST_PER_VERTEX_STEP`] per vertex-step.
    /// The k of a swept `nucleators.surface_rate` is each run's own.
    pub fn estimated_cost(&self) -> f64 {
        let r = self.fixed_f64("piston.radius");
        let area = std::f64::consts::PI * r * r;
        let t = self.fixed_f64("run.duration");
        let dt = self.fixed_f64("run.dt");
        let vertices =
            self.fixed_f64("filament.max_length") / self.fixed_f64("filament.segmentation") + 1.0;
        let ks: Vec<f64> = match self
            .grid
            .iter()
            .find(|(k, _)| k == "nucleators.surface_rate")
        {
            Some((_, v)) => v.iter().filter_map(|x| x.parse().ok()).collect(),
            None => vec![self.fixed_f64("nucleators.surface_rate")],
        };
        let per_k = self.runs() as f64 / ks.len() as f64;
        ks.iter()
            .map(|k| per_k * vertices * k * area * t * t / (2.0 * dt) * COST_PER_VERTEX_STEP)
            .sum()
    }

    /// Writes `dir/<name>/{scene.toml, sweep.toml}`, runs what is not yet done (or writes the
    /// SLURM script), then analyses every completed run. Returns `None` after `--slurm`.
    pub fn execute(&self, dir: &Path, exec: &Execution) -> Result<Option<Vec<StudyRun>>, String> {
        let out = dir.join(self.name);
        std::fs::create_dir_all(&out)
            .map_err(|e| format!("cannot create {}: {e}", out.display()))?;
        let write = |name: &str, text: &str| {
            crate::output::atomic::write_atomic(&out.join(name), text.as_bytes())
                .map_err(|e| e.to_string())
        };
        write("scene.toml", &self.scene)?;
        write("sweep.toml", &self.sweep_toml())?;
        let p = Prepared::new(&out.join("sweep.toml"), &out).map_err(|e| e.to_string())?;
        if exec.slurm {
            let args = crate::sweep::cli::SweepArgs {
                sweep: out.join("sweep.toml"),
                out: out.clone(),
                jobs: None,
                slurm: true,
                collect: false,
                dry_run: false,
                quiet: exec.quiet,
                slurm_time: "48:00:00".into(),
                slurm_mem: "4G".into(),
                slurm_partition: None,
                slurm_max_running: None,
                slurm_option: Vec::new(),
            };
            crate::sweep::cli::sweep(args)?;
            return Ok(None);
        }
        let quiet = exec.quiet;
        let name = self.name;
        if !quiet {
            eprintln!(
                "actinet: figure: {name}: {} runs ({} scale), estimated {:.1} core-minutes in all \
                 at {} µs per vertex-step",
                self.runs(),
                self.scale.name(),
                self.estimated_cost() / 60.0,
                COST_PER_VERTEX_STEP * 1e6
            );
        }
        let outcome = run_local(&p, exec.jobs.max(1), &|line| {
            if !quiet {
                eprintln!("actinet: figure: {name}: {line}");
            }
        })
        .map_err(|e| e.to_string())?;
        if !quiet {
            eprintln!("actinet: figure: {name}: {}", outcome.line());
        }
        Ok(Some(self.collect(&p)))
    }

    /// Analyses the completed runs of a prepared study (others carry their state).
    fn collect(&self, p: &Prepared) -> Vec<StudyRun> {
        p.runs
            .iter()
            .zip(p.states())
            .map(|(r, state)| {
                let dir = run_dir(&p.out, &r.name);
                let analysis = match state {
                    RunState::Completed(_) => analyze_run(&dir, &self.options)
                        .map_err(|e| format!("analysis failed: {e}"))
                        .and_then(|a| {
                            a.write(&dir).map_err(|e| e.to_string())?;
                            Ok(a)
                        }),
                    RunState::Failed(e) => Err(format!("failed: {e}")),
                    other => Err(other.label().to_string()),
                };
                StudyRun {
                    name: r.name.clone(),
                    seed: r.seed,
                    replicate: r.replicate,
                    params: r.params.clone(),
                    dir,
                    analysis,
                }
            })
            .collect()
    }

    /// Two caption lines: scale, piston, run length, time step, k and windows; the grid,
    /// replicates, seed and run counts.
    pub fn caption(&self, runs: &[StudyRun]) -> String {
        let ok = runs.iter().filter(|r| r.analysis.is_ok()).count();
        let grid: Vec<String> = self
            .grid
            .iter()
            .map(|(k, v)| format!("{k} ∈ {{{}}}", v.join(", ")))
            .collect();
        let k = self
            .fixed("nucleators.surface_rate")
            .map(|k| format!(", k = {k} µm⁻²s⁻¹"))
            .unwrap_or_default();
        format!(
            "{} scale: R = {} µm, T = {} s, dt = {} s{k}; v_s over [{}, {}] s, ρ_s over the last {} s.\n\
             {} × {} replicate(s), master seed {}: {ok} of {} runs analysed.",
            self.scale.name(),
            self.fixed("piston.radius").unwrap_or_default(),
            self.fixed("run.duration").unwrap_or_default(),
            self.fixed("run.dt").unwrap_or_default(),
            self.options.window_start,
            self.options.window_end,
            self.options.density_window,
            grid.join(" × "),
            self.replicates,
            self.seed,
            runs.len(),
        )
    }
}

/// The analysis windows of a scale: the paper's at paper scale, else windows that fit a run
/// of `duration` seconds (velocity over the last third, density over the last fifth, fits
/// from a third of the run to its end).
pub fn options_for(scale: Scale, duration: f64) -> AnalysisOptions {
    match scale {
        Scale::Paper => AnalysisOptions::default(),
        Scale::Quick | Scale::Smoke => AnalysisOptions {
            window_start: round3(duration * 2.0 / 3.0),
            window_end: duration,
            density_window: round3(duration / 5.0),
            fit_start: Some(round3(duration / 3.0)),
            fit_end: Some(duration),
            ..AnalysisOptions::default()
        },
    }
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// Distinct values of swept key `key` over `runs`, sorted ascending.
pub fn levels(runs: &[StudyRun], key: &str) -> Vec<f64> {
    let mut v: Vec<f64> = runs
        .iter()
        .map(|r| r.param(key))
        .filter(|x| x.is_finite())
        .collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// A run's own wall time from its `summary.json` (s; 0 when unknown).
pub fn wall_time(run: &StudyRun) -> f64 {
    std::fs::read_to_string(run.dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["wall_time_s"].as_f64())
        .unwrap_or(0.0)
}
