//! One full time step (`Simulation::step`) of a *branched* network at about 1000, 4000 and 8000
//! filaments, with everything of the reference scene on: piston R = 0.5 µm with confinement,
//! lid at σ0 = 636.6 Pa, `[steric]` K = 5000, `[nucleators]` (values of `scenes/piston.toml`),
//! growth at 1 µm/s (the 0.3 µm filaments are capped, so only new daughters would grow).
//!
//! Growing such a network with the engine takes far too long, so the world is built directly:
//! N/2 mothers of 0.3 µm placed at random by `setup::initial_world` in a piston whose height is
//! chosen for a polymer density ρ = `DENSITY` µm⁻² (µm of filament per µm³; height =
//! N·0.3/(S·ρ)), then one daughter of 0.3 µm per mother (mothers taken in turn until N
//! filaments), rooted on the mother at a uniform arc length in [0.03, 0.27] µm at the branch
//! angle of 70° and a uniform azimuth, as `engine::nucleation::add_daughter` builds it, with
//! both of its ends inside the piston (up to 100 draws per daughter). The world is then stepped
//! `RELAX_STEPS` times from the random placement, that state is saved and every timed step is
//! replayed from it (at most `SEGMENT` steps before the world is put back, outside the timing).
//!
//! Steps that take under `CRITERION_MAX` seconds also go through criterion (flat sampling,
//! 10 samples); slower ones are timed only by the summary line, over `SLOW_STEPS` steps. The
//! summary gives wall and CPU time per step, µs per vertex-step, the run-queue wait (time the
//! bench was ready to run while another process held the core), and solves and CG iterations
//! per step from `Simulation::counters` over the timed steps.
//!
//! `cargo bench --bench network`; `ACTINET_BENCH_COUNTS=1000,4000` runs only those N.

mod common;

use actinet::engine::setup::{add_straight_filament, initial_world};
use actinet::engine::Simulation;
use actinet::model::{BranchLink, World};
use actinet::rng::{self, Purpose};
use actinet::scene::Scene;
use criterion::{
    criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use nalgebra::Vector3;
use std::time::{Duration, Instant};

const COUNTS: [u32; 3] = [1000, 4000, 8000];
/// Polymer density of the built network (µm⁻²), as in the paper's stationary networks.
const DENSITY: f64 = 200.0;
const RADIUS: f64 = 0.5;
const LENGTH: f64 = 0.3;
const RELAX_STEPS: usize = 3;
const SEGMENT: u64 = 5;
/// Steps (s) above which criterion is skipped.
const CRITERION_MAX: f64 = 3.0;
/// Timed steps of the summary: fast and slow networks.
const FAST_STEPS: u64 = 5;
const SLOW_STEPS: u64 = 2;

fn scene(mothers: u32, height: f64) -> Scene {
    let text = format!(
        r#"
[run]
seed = 1
dt = 0.0005
duration = 1.0
sample_interval = 0.01
threads = 1

[medium]
viscosity = 0.1
kT = 0.0042

[piston]
radius = {RADIUS}
initial_height = {height}
confine_stiffness = 1000.0

[lid]
stress = 636.6
attenuation = 1.0
max_step = 0.002

[filament]
rigidity = 0.04
radius = 0.005
segmentation = 0.03
max_length = {LENGTH}
growth_speed = 1.0
depolymerization_speed = 0.1
growth_force = inf
initial_count = {mothers}

[steric]
stiffness = 5000.0

[nucleators]
surface_rate = 636.6
diffusion = 0.1
binding_rate = 1000.0
binding_range = 0.01
nucleation_rate = 1000.0
branch_angle = 70.0
angular_stiffness = 0.5
"#
    );
    Scene::from_toml_str(&text, "benches/network.rs")
        .unwrap_or_else(|e| panic!("{e}"))
        .0
}

fn perpendicular(t: &Vector3<f64>) -> Vector3<f64> {
    let helper = if t.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    t.cross(&helper).normalize()
}

/// The branched world of about `n` filaments (`n/2` mothers + daughters) and its scene.
fn network(n: u32) -> (Scene, World, String) {
    let area = std::f64::consts::PI * RADIUS * RADIUS;
    let height = n as f64 * LENGTH / (area * DENSITY);
    let mothers = n / 2;
    let scene = scene(mothers, height);
    let mut world = initial_world(&scene);
    let margin = scene.filament.radius;
    let inside = |p: &Vector3<f64>| {
        p.z >= margin && p.z <= height - margin && (p.x * p.x + p.y * p.y).sqrt() <= RADIUS - margin
    };
    let theta = 70f64.to_radians();
    let mut r = rng::stream(7, Purpose::Placement, 1);
    let mut failed = 0u32;
    let mut m = 0usize;
    while world.filaments.len() < n as usize && failed < 10 * n {
        let mother = &world.filaments[m % mothers as usize];
        m += 1;
        let (first, count, len, id) = (
            mother.first as usize,
            mother.vertex_count,
            mother.length,
            mother.id,
        );
        let mut placed = false;
        for _ in 0..100 {
            let s = 0.03 + (len - 0.06) * rng::uniform(&mut r);
            let phi = std::f64::consts::TAU * rng::uniform(&mut r);
            let (j, u) = actinet::engine::coupling::junction_segment(len, count, s);
            let a = world.positions[first + j as usize];
            let b = world.positions[first + j as usize + 1];
            let root = a + (b - a) * u;
            let t = (b - a).normalize();
            let e1 = perpendicular(&t);
            let e2 = t.cross(&e1);
            let dir = t * theta.cos() + (e1 * phi.cos() + e2 * phi.sin()) * theta.sin();
            if inside(&root) && inside(&(root + dir * LENGTH)) {
                let link = BranchLink {
                    mother: id,
                    arclength: s,
                };
                add_straight_filament(&mut world, &scene, root, dir, LENGTH, None, Some(link), 0.0);
                placed = true;
                break;
            }
        }
        if !placed {
            failed += 1;
        }
    }
    let daughters = world.filaments.len() - mothers as usize;
    let note = format!(
        "{mothers} mothers + {daughters} daughters, piston height {height:.3} µm \
         (ρ = {DENSITY} µm⁻²), {} vertices",
        world.positions.len()
    );
    (scene, world, note)
}

struct Replay {
    sim: Simulation,
    start: World,
    since_reset: u64,
}

impl Replay {
    fn time(&mut self, steps: u64) -> Duration {
        common::time_replayed(
            &mut self.sim,
            &self.start,
            &mut self.since_reset,
            SEGMENT,
            steps,
        )
    }
}

fn step(c: &mut Criterion) {
    // criterion draws its plots with this crate's plotters, which has no system fonts
    actinet::plot::register_font();
    let mut group = c.benchmark_group("network");
    group.sampling_mode(SamplingMode::Flat);
    let only: Option<Vec<u32>> = std::env::var("ACTINET_BENCH_COUNTS")
        .ok()
        .map(|v| v.split(',').filter_map(|x| x.trim().parse().ok()).collect());
    for n in COUNTS {
        if only.as_ref().is_some_and(|o| !o.contains(&n)) {
            continue;
        }
        let (scene, world, note) = network(n);
        let t = Instant::now();
        let mut sim = Simulation::from_world(scene, world);
        for _ in 0..RELAX_STEPS {
            sim.step().expect("network steps");
        }
        let relax = t.elapsed().as_secs_f64() / RELAX_STEPS as f64;
        let start = sim.world.clone();
        let vertices = start.positions.len() as u64;
        let filaments = start.filaments.len();
        println!("network N≈{n}: {note}; relaxation {RELAX_STEPS} steps at {relax:.2} s/step");
        let mut replay = Replay {
            sim,
            start,
            since_reset: 0,
        };
        // the summary: timed steps from the saved state, with counters and run-queue wait
        let steps = if relax < CRITERION_MAX {
            FAST_STEPS
        } else {
            SLOW_STEPS
        };
        replay.sim.world.clone_from(&replay.start);
        replay.since_reset = 0;
        let c0 = replay.sim.counters();
        let s0 = common::sched_ns();
        let wall = replay.time(steps).as_secs_f64() / steps as f64;
        let s1 = common::sched_ns();
        let c1 = replay.sim.counters();
        let (cpu, wait) = match (s0, s1) {
            (Some((a0, w0)), Some((a1, w1))) => (
                (a1 - a0) as f64 * 1e-9 / steps as f64,
                (w1 - w0) as f64 * 1e-9 / steps as f64,
            ),
            _ => (f64::NAN, 0.0),
        };
        let per = |x: u64| x as f64 / (c1.steps - c0.steps) as f64;
        println!(
            "network N={filaments} vertices={vertices}: {:.1} µs per vertex-step \
             ({:.3} s/step wall over {steps} steps from the saved state, CPU {:.3} s, \
             run-queue wait {:.0}% of wall), {:.2} solves, {:.0} CG iterations (max {} in one \
             step over the run), {:.0} active couplings per step, {} unsettled",
            wall * 1e6 / vertices as f64,
            wall,
            cpu,
            100.0 * wait / wall,
            per(c1.solves - c0.solves),
            per(c1.cg_iterations - c0.cg_iterations),
            c1.max_cg_iterations_per_step,
            per(c1.active_couplings - c0.active_couplings),
            c1.unsettled_contacts - c0.unsettled_contacts,
        );
        if relax < CRITERION_MAX {
            group.throughput(Throughput::Elements(vertices));
            group.bench_function(BenchmarkId::from_parameter(n), |b| {
                b.iter_custom(|iters| replay.time(iters))
            });
        } else {
            println!(
                "network N≈{n}: {relax:.1} s per step, above {CRITERION_MAX} s: not run \
                 through criterion (summary line only)"
            );
        }
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    targets = step
}
criterion_main!(benches);
