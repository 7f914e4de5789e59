//! Helpers shared by the validation suites: scenes from TOML text, and small statistics.

#![allow(dead_code)]

use actinet::engine::Simulation;
use actinet::scene::Scene;

/// Parses and validates a scene written inline in a test; panics with the error otherwise.
pub fn scene(toml: &str) -> Scene {
    match Scene::from_toml_str(toml, "validation scene") {
        Ok((s, _warnings)) => s,
        Err(e) => panic!("invalid validation scene: {e}\n{toml}"),
    }
}

/// A simulation of the scene written inline.
pub fn sim(toml: &str) -> Simulation {
    Simulation::new(scene(toml))
}

/// Advances `n` steps, panicking on a numerical failure.
pub fn run(sim: &mut Simulation, n: usize) {
    for _ in 0..n {
        sim.step().expect("numerics");
    }
}

/// Mean and standard error of the mean of independent samples (the study's estimator).
pub use actinet::accuracy::stats::mean_se;
