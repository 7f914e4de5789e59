//! The wall-time cost of a long run, measured on a quiet machine from the checkpoints it left:
//! a few steps are timed from each checkpoint and the cost per step is integrated over the
//! run's steps (trapezoid between checkpoints). A run's own `wall_time_s` counts every
//! interruption and every other process sharing the cores; this does not.
//!
//! ```sh
//! actinet run scenes/piston.toml --out ref --checkpoint-every 0.25 --keep-checkpoints
//! cargo run --release --example trajectory_cost -- ref/checkpoints 10 [KEY=VALUE ...]
//! cargo run --release --example trajectory_cost -- DIR1 DIR2 ... 10 [KEY=VALUE ...]
//! ```
//!
//! Every `*.actinet` checkpoint in the folders counts once per step (a step found in two folders
//! is timed once). Prints, per checkpoint, t, N, vertices, wall s per step, µs per
//! vertex-step, solves and CG iterations per step, then the integrated wall time over the
//! steps the checkpoints span.

use actinet::engine::simulation::Simulation;
use actinet::scene::Scene;
use std::path::{Path, PathBuf};

/// The checkpoint at `path`, or None for a JSON file that is not one.
fn load(path: &Path) -> Result<Option<actinet::checkpoint::RunState>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    if !bytes.starts_with(b"actinet-checkpoint") {
        return Ok(None);
    }
    actinet::checkpoint::decode(&bytes, path)
        .map(Some)
        .map_err(|e| e.to_string())
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: trajectory_cost CHECKPOINT_DIR [CHECKPOINT_DIR ...] STEPS [KEY=VALUE ...]";
    let Some(at) = args.iter().position(|a| a.parse::<u64>().is_ok()) else {
        return Err(usage.into());
    };
    let (dirs, steps, overrides) = (&args[..at], &args[at], &args[at + 1..]);
    if dirs.is_empty() {
        return Err(usage.into());
    }
    let steps: u64 = steps
        .parse()
        .ok()
        .filter(|&s| s > 0)
        .ok_or(format!("STEPS must be a positive integer, got {steps:?}"))?;
    // the steps first (one checkpoint in memory at a time: late ones are large)
    let mut files: Vec<(u64, PathBuf)> = Vec::new();
    for dir in dirs {
        for entry in std::fs::read_dir(dir).map_err(|e| format!("{dir}: {e}"))? {
            let path = entry.map_err(|e| e.to_string())?.path();
            if path.extension().is_some_and(|e| e == "actinet") {
                match load(&path)? {
                    Some(state) => files.push((state.world.step, path)),
                    None => eprintln!("{}: not a checkpoint, skipped", path.display()),
                }
            }
        }
    }
    files.sort();
    files.dedup_by_key(|f| f.0);
    if files.is_empty() {
        return Err(format!(
            "{}: no checkpoint (*.actinet) files",
            dirs.join(", ")
        ));
    }
    println!("step,t_s,filaments,vertices,s_per_step,us_per_vertex_step,solves_per_step,cg_iterations_per_step");
    let mut points = Vec::new();
    for (step, path) in files {
        let state = load(&path)?.ok_or(format!("{}: not a checkpoint", path.display()))?;
        let (scene, _) =
            Scene::from_toml_with_overrides(&state.scene_toml, "scene.toml", overrides)
                .map_err(|e| format!("{}: {e}", path.display()))?;
        let mut sim = Simulation::from_state(
            scene,
            state.world,
            Default::default(),
            state.last,
            state.window,
        );
        let (t0, vertices) = (sim.time(), sim.world.positions.len());
        let clock = std::time::Instant::now();
        for _ in 0..steps {
            sim.step().map_err(|e| e.to_string())?;
        }
        let per_step = clock.elapsed().as_secs_f64() / steps as f64;
        let c = sim.counters();
        println!(
            "{step},{t0:.4},{},{vertices},{per_step:.4},{:.2},{:.2},{:.1}",
            sim.world.filaments.len(),
            per_step * 1e6 * steps as f64 / c.vertex_steps.max(1) as f64,
            c.solves as f64 / steps as f64,
            c.cg_iterations as f64 / steps as f64,
        );
        points.push((step as f64, per_step));
    }
    let total: f64 = points
        .windows(2)
        .map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0))
        .sum();
    let (first, last) = (points[0].0, points[points.len() - 1].0);
    println!(
        "# steps {first} to {last}: {:.0} s of wall time integrated ({:.2} h)",
        total,
        total / 3600.0
    );
    Ok(())
}
