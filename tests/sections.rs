//! Model only what a scene requires: a scene that does not declare `[steric]`, `[nucleators]`
//! or `[lid]` builds no steric grid, runs no nucleator stage and no lid control; declaring
//! them (even inert: one filament, rate 0, stress 0) does that work every step.

use actinet::engine::Simulation;
use actinet::scene::Scene;

use actinet::accuracy::sections::{INERT_SECTIONS as SECTIONS, SINGLE_FILAMENT as BARE};

fn counters_after(text: &str, steps: u64) -> actinet::engine::simulation::Counters {
    let (scene, _) = Scene::from_toml_str(text, "sections test").expect("valid scene");
    let mut sim = Simulation::new(scene);
    for _ in 0..steps {
        sim.step().expect("numerics");
    }
    sim.counters()
}

#[test]
fn undeclared_sections_do_no_work() {
    let c = counters_after(BARE, 40);
    assert_eq!(c.steps, 40);
    assert_eq!(
        (c.grid_builds, c.nucleator_updates, c.lid_updates),
        (0, 0, 0),
        "{c:?}"
    );
}

#[test]
fn declared_sections_do_their_work_every_step() {
    let c = counters_after(&format!("{BARE}{SECTIONS}"), 40);
    assert_eq!(
        (c.grid_builds, c.nucleator_updates, c.lid_updates),
        (40, 40, 40),
        "{c:?}"
    );
}
