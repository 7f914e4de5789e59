//! Physics a scene does not declare costs nothing: one thermal, growing 0.3 µm filament in a
//! piston, stepped without and with inert `[steric]` (one filament, so no pair ever forms),
//! `[nucleators]` (surface_rate = 0) and `[lid]` (stress = 0) sections. The bare scene builds
//! no steric grid, runs no nucleator stage and no lid control (tests/sections.rs counts it);
//! the ratio printed at the end is what declaring them costs.
//!
//! `cargo bench --bench sections`.

use actinet::engine::Simulation;
use actinet::model::World;
use actinet::scene::Scene;
use criterion::{criterion_group, criterion_main, Criterion};
use std::time::{Duration, Instant};

use actinet::accuracy::sections::{INERT_SECTIONS as SECTIONS, SINGLE_FILAMENT as BARE};

/// Steps replayed from a saved state, so every timed step is one of the same 100.
struct Replay {
    sim: Simulation,
    start: World,
    since: u32,
}

impl Replay {
    fn new(text: &str) -> Replay {
        let (scene, _) = Scene::from_toml_str(text, "sections bench").expect("bench scene");
        let sim = Simulation::new(scene);
        let start = sim.world.clone();
        Replay {
            sim,
            start,
            since: 0,
        }
    }

    fn step(&mut self) {
        if self.since == 100 {
            self.sim.world = self.start.clone();
            self.since = 0;
        }
        self.sim.step().expect("bench scene steps");
        self.since += 1;
    }

    /// Mean wall time of one step over `n` steps (s).
    fn time(&mut self, n: u32) -> f64 {
        let t = Instant::now();
        for _ in 0..n {
            self.step();
        }
        t.elapsed().as_secs_f64() / n as f64
    }
}

fn sections(c: &mut Criterion) {
    // criterion draws its plots with this crate's plotters, which has no system fonts
    actinet::plot::register_font();
    let mut g = c.benchmark_group("single_filament_step");
    g.measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(300));
    let with = format!("{BARE}{SECTIONS}");
    for (name, text) in [("bare", BARE), ("inert_sections", with.as_str())] {
        let mut r = Replay::new(text);
        g.bench_function(name, |b| b.iter(|| r.step()));
    }
    g.finish();
    // interleaved chunks, fastest of each: robust to other processes on a shared machine
    let (mut bare, mut full) = (Replay::new(BARE), Replay::new(&with));
    let (mut a, mut b) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..20 {
        a = a.min(bare.time(1000));
        b = b.min(full.time(1000));
    }
    println!(
        "single filament, fastest of 20 interleaved 1000-step chunks: bare {:.2} µs/step, with \
         inert [steric] [nucleators] [lid] {:.2} µs/step, ratio {:.3}",
        a * 1e6,
        b * 1e6,
        b / a
    );
}

criterion_group!(benches, sections);
criterion_main!(benches);
