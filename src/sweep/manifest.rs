//! `manifest.csv`: one row per planned run, in plan order, rebuilt from the run folders alone
//! (so local runs, SLURM tasks and resumed sweeps are collected by the same code).

use super::plan::PlannedRun;
use super::results::{key_results, RESULT_COLUMNS};
use super::SweepError;
use crate::error::SceneError;
use std::path::{Path, PathBuf};

/// Written by a sweep when a run stopped without writing `summary.json` (an output error or a
/// panic); holds the error.
pub const ERROR_FILE: &str = "error.txt";

/// Where a run stands, judged from its folder.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    /// No folder yet.
    Pending,
    /// A folder without `summary.json`: started and interrupted (it is redone).
    Incomplete,
    /// `summary.json` says completed and `scene.toml` is the planned scene.
    Completed(Vec<String>),
    /// The run failed, with its error.
    Failed(String),
    /// The folder holds a run of another scene (the sweep or its scene changed): redone.
    Stale,
}

impl RunState {
    /// The `status` column.
    pub fn label(&self) -> &'static str {
        match self {
            RunState::Pending => "pending",
            RunState::Incomplete => "incomplete",
            RunState::Completed(_) => "completed",
            RunState::Failed(_) => "failed",
            RunState::Stale => "stale",
        }
    }
}

/// The folder of run `name` in the sweep folder `out`.
pub fn run_dir(out: &Path, name: &str) -> PathBuf {
    out.join("runs").join(name)
}

/// Reads the state of the run in `dir`, planned with the resolved scene `resolved`.
pub fn run_state(dir: &Path, resolved: &str) -> RunState {
    let Ok(text) = std::fs::read_to_string(dir.join("summary.json")) else {
        if let Ok(e) = std::fs::read_to_string(dir.join(ERROR_FILE)) {
            return RunState::Failed(e.trim().to_string());
        }
        return if dir.exists() {
            RunState::Incomplete
        } else {
            RunState::Pending
        };
    };
    match std::fs::read_to_string(dir.join("scene.toml")) {
        Ok(scene) if scene == resolved => {}
        _ => return RunState::Stale,
    }
    let summary: serde_json::Value = match serde_json::from_str(&text) {
        Ok(v) => v,
        Err(_) => return RunState::Incomplete,
    };
    match summary["status"].as_str() {
        Some("completed") => match key_results(dir, &summary) {
            Ok(r) => RunState::Completed(r),
            Err(e) => RunState::Failed(e),
        },
        Some("failed") => RunState::Failed(
            summary["error"]
                .as_str()
                .unwrap_or("failed (no error recorded)")
                .to_string(),
        ),
        _ => RunState::Incomplete,
    }
}

/// The manifest text for `runs` with their `states` (same order).
pub fn render(grid_keys: &[String], runs: &[PlannedRun], states: &[RunState]) -> String {
    let mut header = vec!["run".to_string(), "seed".into(), "status".into()];
    header.extend(grid_keys.iter().cloned());
    header.extend(RESULT_COLUMNS.iter().map(|c| c.to_string()));
    header.push("error".into());
    let mut out = csv_line(&header);
    for (run, state) in runs.iter().zip(states) {
        let mut row = vec![run.name.clone(), run.seed.to_string(), state.label().into()];
        row.extend(run.params.iter().map(|(_, v)| v.clone()));
        match state {
            RunState::Completed(r) => row.extend(r.iter().cloned()),
            _ => row.extend(RESULT_COLUMNS.iter().map(|_| String::new())),
        }
        row.push(match state {
            RunState::Failed(e) => e.clone(),
            _ => String::new(),
        });
        out.push_str(&csv_line(&row));
    }
    out
}

/// One CSV line (with its newline); fields holding a comma, quote or newline are quoted.
pub fn csv_line(fields: &[String]) -> String {
    let quoted: Vec<String> = fields
        .iter()
        .map(|f| {
            if f.contains([',', '"', '\n', '\r']) {
                format!("\"{}\"", f.replace('"', "\"\"").replace(['\n', '\r'], " "))
            } else {
                f.clone()
            }
        })
        .collect();
    quoted.join(",") + "\n"
}

/// The run name of data row `index` (0-based) of a manifest file.
pub fn run_at(manifest: &Path, index: usize) -> Result<String, SweepError> {
    let text = std::fs::read_to_string(manifest).map_err(|e| SweepError::Io {
        path: manifest.display().to_string(),
        reason: format!("{e}; DIR must be a sweep folder written by `actinet sweep --slurm`"),
    })?;
    let rows: Vec<&str> = text.lines().skip(1).collect();
    let row = rows.get(index).ok_or_else(|| {
        SweepError::File(SceneError::Invalid {
            file: manifest.display().to_string(),
            key: "--index".into(),
            value: index.to_string(),
            allowed: format!(
                "must lie in [0, {}] (the data rows of the manifest)",
                rows.len() as i64 - 1
            ),
        })
    })?;
    Ok(row.split(',').next().unwrap_or("").to_string())
}
