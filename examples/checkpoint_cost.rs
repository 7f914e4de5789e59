//! Cost of the next steps of a run from its checkpoint, with optional scene overrides, without
//! touching the run's folder: the way BENCHMARKS.md measures the reference network along its run.
//!
//! ```sh
//! actinet run scenes/piston.toml --out ref15 --checkpoint-every 0.25   # stop it after t = 1.5 s
//! cargo run --release --example checkpoint_cost -- ref15 20 [KEY=VALUE ...]
//! ```
//!
//! Prints the wall time per step, µs per vertex-step, solves and conjugate-gradient iterations
//! per step, the active couplings and the filament count.

use actinet::engine::simulation::Simulation;
use actinet::scene::Scene;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dir, steps, overrides @ ..] = args.as_slice() else {
        return Err("usage: checkpoint_cost RUN_DIR STEPS [KEY=VALUE ...]".into());
    };
    let steps: u64 = steps
        .parse()
        .map_err(|_| format!("STEPS must be a positive integer, got {steps:?}"))?;
    let (_, state) = actinet::checkpoint::load_for_resume(std::path::Path::new(dir))
        .map_err(|e| e.to_string())?;
    let (scene, _) = Scene::from_toml_with_overrides(&state.scene_toml, "scene.toml", overrides)
        .map_err(|e| e.to_string())?;
    let mut sim = Simulation::from_state(
        scene,
        state.world,
        Default::default(),
        state.last,
        state.window,
    );
    let t0 = sim.time();
    let clock = std::time::Instant::now();
    for _ in 0..steps {
        sim.step().map_err(|e| e.to_string())?;
    }
    let wall = clock.elapsed().as_secs_f64();
    let c = sim.counters();
    let per_step = |x: u64| x as f64 / steps.max(1) as f64;
    println!(
        "t = {t0:.3} s, {steps} steps {overrides:?}: {:.3} s per step, {:.1} µs per vertex-step, \
         {:.2} solves and {:.1} CG iterations per step, {:.0} active couplings, N = {}",
        wall / steps.max(1) as f64,
        wall * 1e6 / c.vertex_steps.max(1) as f64,
        per_step(c.solves),
        per_step(c.cg_iterations),
        per_step(c.active_couplings),
        sim.world.filaments.len()
    );
    Ok(())
}
