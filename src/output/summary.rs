//! `summary.json`: how the run went.

use crate::engine::simulation::{Counters, Observables};
use crate::error::RunError;
use crate::scene::Warning;
use serde::Serialize;
use std::path::Path;

/// Contents of `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// `"completed"` or `"failed"`.
    pub status: String,
    /// The error that stopped a failed run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// actinet version.
    pub actinet_version: String,
    /// Master seed.
    pub seed: u64,
    /// Worker threads used.
    pub threads: u32,
    /// Wall-clock time of the simulation loop (s).
    pub wall_time_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time reached (s).
    pub simulated_time_s: f64,
    /// Wall time per vertex-step (µs).
    pub us_per_vertex_step: f64,
    /// The observables at the end.
    pub final_state: Observables,
    /// Solver and health counters.
    pub counters: Counters,
    /// Mean linear solves per step (1 = no contact re-solve was needed).
    pub mean_solves_per_step: f64,
    /// Mean conjugate-gradient iterations per step (0 when no coupling crosses filaments).
    pub mean_cg_iterations_per_step: f64,
    /// Mean conjugate-gradient iterations per linear solve.
    pub mean_cg_iterations_per_solve: f64,
    /// Peak resident memory of the process that finished the run (MiB; Linux only, absent
    /// elsewhere). After `resume`, that of the resumed process; absent for the runs of a
    /// sweep, which share one process.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_memory_mib: Option<f64>,
    /// Warnings about the scene and the run.
    pub warnings: Vec<Warning>,
}

impl Summary {
    /// Writes `summary.json` atomically (temporary file, then rename).
    pub fn write(&self, dir: &Path) -> Result<(), RunError> {
        let text = serde_json::to_string_pretty(self).expect("summary serialises");
        super::atomic::write_atomic(&dir.join("summary.json"), (text + "\n").as_bytes())
    }
}
