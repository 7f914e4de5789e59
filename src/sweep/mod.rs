//! `actinet sweep`: a grid over scene keys times replicate seeds (`docs/sweep.md`).
//!
//! A sweep folder `DIR` holds `plan/<run>.toml` (each run's fully resolved scene, written
//! before anything runs), `runs/<run>/` (the standard run files) and `manifest.csv` (one row per
//! run, rebuilt from the run folders). Runs execute locally on a fixed number of worker
//! threads ([`run_local`]) or as a SLURM job array whose task i runs manifest row i
//! ([`slurm`], [`run_task`]); either way a run is a pure function of its plan file, so the
//! outputs do not depend on where, in what order or with how many jobs the runs went, and
//! [`collect`] gathers them with the code that local mode uses.

pub mod cli;
pub mod manifest;
pub mod plan;
pub mod results;
pub mod slurm;
pub mod spec;

use crate::error::{RunError, SceneError};
use crate::run::{run, RunOptions};
use crate::scene::Scene;
use manifest::{run_state, RunState, ERROR_FILE};
use plan::PlannedRun;
use spec::SweepSpec;
use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Anything that stops a sweep before or around its runs (a run's own failure is recorded in
/// the manifest instead). Errors of the sweep file and of arguments are [`SceneError`]s
/// (`Parse`, `Invalid`: file, key, value, allowed range), like those of a scene.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SweepError {
    /// TOML syntax, or a key of the sweep file (or an argument) outside its allowed range.
    #[error(transparent)]
    File(#[from] SceneError),
    /// A file could not be read or written.
    #[error("{path}: {reason}")]
    Io { path: String, reason: String },
    /// A grid point (or the `[set]` overrides) that the scene's validation rejects.
    #[error("{file}: {point}: {error}")]
    Point {
        file: String,
        point: String,
        error: String,
    },
}

/// A checked sweep and its folder, with every plan file written.
pub struct Prepared {
    /// The sweep file.
    pub spec: SweepSpec,
    /// The runs, in manifest order.
    pub runs: Vec<PlannedRun>,
    /// The sweep folder.
    pub out: PathBuf,
}

impl Prepared {
    /// Loads and plans the sweep file (validating every run) and writes `out/plan/`.
    pub fn new(sweep_file: &Path, out: &Path) -> Result<Prepared, SweepError> {
        let spec = SweepSpec::load(sweep_file)?;
        let runs = plan::plan(&spec)?;
        let p = Prepared {
            spec,
            runs,
            out: out.to_path_buf(),
        };
        let out_error = |reason: String| SweepError::Io {
            path: format!("--out {}", out.display()),
            reason,
        };
        if out.exists() && !out.is_dir() {
            return Err(out_error(
                "is not a folder; --out must be a folder: a new one, or that of an earlier \
                 run of this sweep to resume it"
                    .into(),
            ));
        }
        std::fs::create_dir_all(out).map_err(|e| {
            out_error(format!(
                "cannot create the sweep folder (--out): {e}; choose another --out"
            ))
        })?;
        for d in ["plan", "runs"] {
            let dir = out.join(d);
            std::fs::create_dir_all(&dir).map_err(|e| io(&dir, e))?;
        }
        for r in &p.runs {
            write_text(&plan_file(out, &r.name), &r.resolved)?;
        }
        Ok(p)
    }

    /// The swept keys (manifest columns), in grid order.
    pub fn grid_keys(&self) -> Vec<String> {
        self.spec.grid.iter().map(|(k, _)| k.clone()).collect()
    }

    /// Current state of every run, read from the run folders.
    pub fn states(&self) -> Vec<RunState> {
        self.runs
            .iter()
            .map(|r| run_state(&manifest::run_dir(&self.out, &r.name), &r.resolved))
            .collect()
    }

    /// Rewrites `manifest.csv` (atomically) from `states`.
    pub fn write_manifest(&self, states: &[RunState]) -> Result<(), SweepError> {
        let text = manifest::render(&self.grid_keys(), &self.runs, states);
        write_text(&self.manifest_path(), &text)
    }

    /// `out/manifest.csv`.
    pub fn manifest_path(&self) -> PathBuf {
        self.out.join("manifest.csv")
    }
}

/// Tally of a sweep's runs, by status.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Outcome {
    /// Runs in the sweep.
    pub total: usize,
    /// Completed runs (including skipped ones).
    pub completed: usize,
    /// Completed runs found already done and not run again.
    pub skipped: usize,
    /// Runs that failed.
    pub failed: usize,
    /// Runs neither completed nor failed (pending, interrupted, stale).
    pub pending: usize,
}

impl Outcome {
    fn tally(states: &[RunState], skipped: usize) -> Outcome {
        let count = |f: fn(&RunState) -> bool| states.iter().filter(|s| f(s)).count();
        Outcome {
            total: states.len(),
            completed: count(|s| matches!(s, RunState::Completed(_))),
            skipped,
            failed: count(|s| matches!(s, RunState::Failed(_))),
            pending: count(|s| !matches!(s, RunState::Completed(_) | RunState::Failed(_))),
        }
    }

    /// One summary line, e.g. `4 runs: 3 completed (1 already done), 1 failed, 0 pending`
    /// (the parenthesis only when runs were skipped).
    pub fn line(&self) -> String {
        let done = if self.skipped > 0 {
            format!(" ({} already done)", self.skipped)
        } else {
            String::new()
        };
        format!(
            "{} runs: {} completed{done}, {} failed, {} pending",
            self.total, self.completed, self.failed, self.pending
        )
    }
}

/// `out/plan/<name>.toml`.
pub fn plan_file(out: &Path, name: &str) -> PathBuf {
    out.join("plan").join(format!("{name}.toml"))
}

/// Runs one planned run from its resolved scene into `out/runs/<name>/`, removing whatever
/// an interrupted attempt left there first. Returns the error of a failed run; a run that
/// stops without writing `summary.json` leaves its error in `error.txt`.
pub fn execute(out: &Path, name: &str, resolved: &str) -> Result<(), String> {
    let dir = manifest::run_dir(out, name);
    if dir.exists() {
        std::fs::remove_dir_all(&dir)
            .map_err(|e| format!("cannot clear {}: {e}", dir.display()))?;
    }
    let file = plan_file(out, name).display().to_string();
    let (scene, warnings) = Scene::from_toml_str(resolved, &file).map_err(|e| e.to_string())?;
    let result = std::panic::catch_unwind(|| {
        run(
            scene,
            warnings,
            &dir,
            &RunOptions {
                progress: false,
                ..Default::default()
            },
        )
    });
    let error = match result {
        Ok(Ok(_)) => return Ok(()),
        Ok(Err(RunError::Numerics(e))) => return Err(e.to_string()),
        Ok(Err(e)) => e.to_string(),
        Err(panic) => format!(
            "the run panicked: {}",
            panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied())
                .unwrap_or("(no message)")
        ),
    };
    // best effort: the error is returned (and printed) even if this cannot be written
    let _ = std::fs::create_dir_all(&dir)
        .and_then(|()| std::fs::write(dir.join(ERROR_FILE), format!("{error}\n")));
    Err(error)
}

/// Runs every run that is not completed on `jobs` worker threads (each run single-threaded
/// unless the sweep sets `run.threads`), rewriting `manifest.csv` as runs finish. `report`
/// receives one line per finished run.
pub fn run_local(
    p: &Prepared,
    jobs: usize,
    report: &(dyn Fn(&str) + Sync),
) -> Result<Outcome, SweepError> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let mut states = p.states();
    let todo: Vec<usize> = (0..p.runs.len())
        .filter(|&i| !matches!(states[i], RunState::Completed(_)))
        .collect();
    let skipped = p.runs.len() - todo.len();
    p.write_manifest(&states)?;
    let next = AtomicUsize::new(0);
    let (tx, rx) = std::sync::mpsc::channel();
    let mut write_error = None;
    std::thread::scope(|s| {
        for _ in 0..jobs.clamp(1, todo.len().max(1)) {
            let tx = tx.clone();
            let (next, todo) = (&next, &todo);
            s.spawn(move || loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&i) = todo.get(k) else { break };
                let r = &p.runs[i];
                let started = std::time::Instant::now();
                let result = execute(&p.out, &r.name, &r.resolved);
                if tx.send((i, result, started.elapsed())).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        for (done, (i, result, wall)) in rx.iter().enumerate() {
            let r = &p.runs[i];
            states[i] = run_state(&manifest::run_dir(&p.out, &r.name), &r.resolved);
            let what = match (&result, &states[i]) {
                (Err(e), _) => format!("failed: {e}"),
                (Ok(()), st) => st.label().to_string(),
            };
            report(&format!(
                "[{}/{}] {}: {what} ({:.1} s)",
                done + 1,
                todo.len(),
                r.name,
                wall.as_secs_f64()
            ));
            if let Err(e) = p.write_manifest(&states) {
                write_error.get_or_insert(e);
            }
        }
    });
    if let Some(e) = write_error {
        return Err(e);
    }
    Ok(Outcome::tally(&states, skipped))
}

/// Rebuilds `manifest.csv` from the run folders without running anything (after a SLURM
/// array, or to look at a sweep in progress).
pub fn collect(p: &Prepared) -> Result<Outcome, SweepError> {
    let states = p.states();
    p.write_manifest(&states)?;
    Ok(Outcome::tally(&states, 0))
}

/// Runs data row `index` of `out/manifest.csv` from its plan file (one SLURM array task).
/// Skips a run that is already completed. Writes only into the run's own folder.
pub fn run_task(out: &Path, index: usize) -> Result<String, String> {
    let name = manifest::run_at(&out.join("manifest.csv"), index).map_err(|e| e.to_string())?;
    let path = plan_file(out, &name);
    let resolved = std::fs::read_to_string(&path)
        .map_err(|e| format!("{}: cannot read the plan file: {e}", path.display()))?;
    let dir = manifest::run_dir(out, &name);
    if let RunState::Completed(_) = run_state(&dir, &resolved) {
        return Ok(format!("{name}: already completed"));
    }
    execute(out, &name, &resolved).map_err(|e| format!("{name}: {e}"))?;
    Ok(format!("{name}: completed"))
}

/// Writes a plan file or the manifest atomically (several processes may rewrite the manifest).
fn write_text(path: &Path, text: &str) -> Result<(), SweepError> {
    crate::output::atomic::write_atomic_with(path, |w| w.write_all(text.as_bytes()))
        .map_err(|e| io(&e.path, e.source))
}

fn io(path: &Path, e: std::io::Error) -> SweepError {
    SweepError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}
