//! The warm start of each step's solve from the couplings' forces of the last step
//! (`solver.warm_start`, engine::warm_start): on a branched network pushing its lid the
//! forces carry over, so the solves take fewer conjugate-gradient iterations; without it,
//! nothing is carried. (That a checkpoint carries them, so that a resumed run equals an
//! uninterrupted one, is tests/checkpoint.rs.)

use actinet::engine::simulation::Simulation;
use actinet::scene::Scene;

/// The reference scene shrunk to a 0.2 µm piston, with `overrides`.
fn network(overrides: &[&str]) -> Simulation {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/piston.toml"))
        .expect("reference scene");
    let mut all = vec!["piston.radius=0.2".to_string()];
    all.extend(overrides.iter().map(|s| s.to_string()));
    let (scene, _) = Scene::from_toml_with_overrides(&text, "piston.toml", &all).expect("scene");
    Simulation::new(scene)
}

/// CG iterations and couplings' forces kept after `steps` steps.
fn iterations(overrides: &[&str], steps: usize) -> (u64, usize) {
    let mut sim = network(overrides);
    for _ in 0..steps {
        sim.step().expect("the network steps");
    }
    (sim.counters().cg_iterations, sim.world.contact_forces.len())
}

/// With the C++ engine's scheme (one solve per step, the Brownian criterion), where the
/// first solve is the one that stands, the carried forces save at least 5 % of the iterations
/// over 600 steps (measured: 15 %); with the default scheme they are kept too, and with the
/// key off nothing is kept.
#[test]
fn carried_forces_save_iterations_on_a_pushing_network() {
    const CPP: [&str; 2] = [
        "solver.contact_iterations=1",
        "solver.brownian_tolerance=0.05",
    ];
    let run = |scheme: &[&str], on: bool| {
        let key = format!("solver.warm_start={on}");
        let mut o = scheme.to_vec();
        o.push(&key);
        iterations(&o, 600)
    };
    let ((warm, kept), (cold, none)) = (run(&CPP, true), run(&CPP, false));
    assert!(kept > 0, "no force kept");
    assert_eq!(none, 0, "forces kept without the warm start");
    assert!(
        warm as f64 <= 0.95 * cold as f64,
        "{warm} CG iterations with the warm start, {cold} without"
    );
    let ((_, kept), (_, none)) = (run(&[], true), run(&[], false));
    assert!(
        kept > 0 && none == 0,
        "default scheme: {kept} kept warm, {none} cold"
    );
}
