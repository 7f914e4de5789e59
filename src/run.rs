//! `actinet run`: a scene from t = 0 to `run.duration`, writing the files of SCENE.md.

use crate::engine::Simulation;
use crate::error::RunError;
use crate::output::{LayersWriter, PositionsWriter, Summary, TimeseriesWriter};
use crate::scene::{Scene, Warning};
use std::path::Path;
use std::time::Instant;

/// How to run (not part of the physics).
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Show a progress bar on stderr when it is a terminal.
    pub progress: bool,
}

/// Runs `scene` into `dir` (created if needed). On a numerical failure the files written so
/// far are kept, `summary.json` says `"failed"` with the reason, and the error is returned.
pub fn run(
    scene: Scene,
    warnings: Vec<Warning>,
    dir: &Path,
    opts: &RunOptions,
) -> Result<Summary, RunError> {
    std::fs::create_dir_all(dir).map_err(|e| RunError::output(dir, e))?;
    let scene_path = dir.join("scene.toml");
    std::fs::write(&scene_path, scene.to_resolved_toml())
        .map_err(|e| RunError::output(&scene_path, e))?;

    let steps = scene.steps();
    let every = scene.sample_every();
    let want_positions = scene.output.positions;
    let layers = scene.output.layers.then(|| {
        let r = scene.piston.as_ref().map_or(0.0, |p| p.radius);
        (std::f64::consts::PI * r * r, scene.output.slice_height)
    });
    let seed = scene.run.seed.0;
    let threads = scene.run.threads;
    let mut sim = Simulation::new(scene);
    let mut series = TimeseriesWriter::create(dir)?;
    let mut positions = if want_positions {
        Some(PositionsWriter::create(dir)?)
    } else {
        None
    };
    let mut layers = match layers {
        Some((area, dz)) => Some(LayersWriter::create(dir, area, dz)?),
        None => None,
    };
    series.write(&sim.observables())?;
    if let Some(p) = positions.as_mut() {
        p.write(sim.time(), &sim.world)?;
    }
    if let Some(l) = layers.as_mut() {
        l.write(sim.time(), &sim.world)?;
    }
    let bar = progress_bar(opts.progress, steps);
    let started = Instant::now();
    let mut failure = None;
    for k in 1..=steps {
        if let Err(e) = sim.step() {
            failure = Some(e);
            break;
        }
        if k % every == 0 || k == steps {
            series.write(&sim.observables())?;
            if let Some(p) = positions.as_mut() {
                p.write(sim.time(), &sim.world)?;
            }
            if let Some(l) = layers.as_mut() {
                l.write(sim.time(), &sim.world)?;
            }
        }
        if let Some(b) = &bar {
            if k % 200 == 0 || k == steps {
                b.set_position(k);
                b.set_message(format!(
                    "t = {:.3} s, N = {}",
                    sim.time(),
                    sim.world.filaments.len()
                ));
            }
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let wall = started.elapsed().as_secs_f64();
    series.finish()?;
    if let Some(p) = positions {
        p.finish()?;
    }
    if let Some(l) = layers {
        l.finish()?;
    }
    let mut warnings = warnings;
    warnings.extend(crate::plot::overview::after_run(dir));
    let counters = sim.counters();
    let summary = Summary {
        status: if failure.is_some() {
            "failed"
        } else {
            "completed"
        }
        .into(),
        error: failure.as_ref().map(|e| e.to_string()),
        actinet_version: crate::VERSION.into(),
        seed,
        threads,
        wall_time_s: wall,
        steps: sim.world.step,
        simulated_time_s: sim.time(),
        us_per_vertex_step: if counters.vertex_steps > 0 {
            wall * 1e6 / counters.vertex_steps as f64
        } else {
            0.0
        },
        final_state: sim.observables(),
        counters,
        mean_solves_per_step: if counters.steps > 0 {
            counters.solves as f64 / counters.steps as f64
        } else {
            0.0
        },
        mean_cg_iterations_per_step: if counters.steps > 0 {
            counters.cg_iterations as f64 / counters.steps as f64
        } else {
            0.0
        },
        warnings,
    };
    summary.write(dir)?;
    match failure {
        Some(e) => Err(e.into()),
        None => Ok(summary),
    }
}

fn progress_bar(enabled: bool, steps: u64) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if !enabled || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(steps);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {percent}% eta {eta} {msg}",
        )
        .expect("template")
        .progress_chars("=> "),
    );
    Some(bar)
}
