//! The linear solve of one step alone, `engine::mechanics::Mechanics::solve`, on BENCHMARKS.md's
//! bench scene (`scenes/bench_N{250,1000,4000}.toml`: N static 0.3 µm filaments of 11 vertices
//! in the R = 0.5 µm, 1 µm high piston), for N = 250, 1000 and 4000, single thread, with two
//! solver settings:
//!
//! - `mechanics/defaults/N`: the scene defaults (up to `solver.contact_iterations` = 16 solves
//!   per step, relative residual `solver.tolerance`);
//! - `mechanics/cpp/N`: the C++ engine's settings, `solver.contact_iterations = 1` and
//!   `solver.brownian_tolerance = 0.05` (one solve per step; no candidate contacts, since the
//!   search margin is 0 with one solve).
//!
//! The state is fixed: the scene is stepped `RELAX_STEPS` times with the defaults, so that the
//! deepest overlaps of the random placement have relaxed, and that world is kept for both
//! settings. Each timed iteration is the same solve: outside the timing, the world is cloned
//! (positions and the filaments' noise streams fresh), `Mechanics::prepare` and
//! `ContactSearch::steric_couplings` run as `Simulation::step` runs them, with the constants
//! the simulation would use (`Simulation::step_constants`, `Simulation::steric_constants`);
//! only `Mechanics::solve` is timed: assembly and factorisation of the filament blocks, the
//! contact-space Schur complement and its CG, the contact re-solves and the restoration of the
//! segment lengths. The bench checks that its solve does the solves and CG iterations that
//! `Simulation::step` does from the same state, and that every timed solve gives the same
//! outcome. Criterion reports elements/s with one element = one vertex-step; after each
//! setting a line gives µs per vertex-step of the solve, the solves and CG iterations it did
//! and its couplings. The figure is the median wall time of the timed solves whose run-queue
//! wait (time the bench was ready to run while another process held the core, read around each
//! solve outside the timing) stayed under 5 % of their wall time, when there are enough of
//! them, else of all solves, flagged CONTENDED: on a shared machine, trust the clean lines.
//!
//! `cargo bench --bench mechanics` (about 3 minutes on 2 cores).

mod common;

use actinet::engine::coupling::{Candidate, ContactSearch, Coupling, StericConstants};
use actinet::engine::mechanics::{
    Candidates, FilamentInput, Mechanics, MechanicsOutcome, StepConstants,
};
use actinet::engine::simulation::Counters;
use actinet::engine::Simulation;
use actinet::model::World;
use criterion::{
    criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use std::cell::RefCell;
use std::time::{Duration, Instant};

const COUNTS: [u32; 3] = [250, 1000, 4000];
/// Full steps taken from the random placement before the solve is timed.
const RELAX_STEPS: usize = 10;
/// The settings timed: name and scene overrides.
const SETTINGS: [(&str, &[&str]); 2] = [
    ("defaults", &[]),
    (
        "cpp",
        &[
            "solver.contact_iterations=1",
            "solver.brownian_tolerance=0.05",
        ],
    ),
];
/// Solves slower than this (s) are sampled flat (the same number of solves in every sample).
const SLOW_SOLVE: f64 = 0.02;
/// Solves needed whose run-queue wait is under `CLEAN_WAIT` of their wall time.
const CLEAN: usize = 3;
const CLEAN_WAIT: f64 = 0.05;

/// One timed solve: wall time and the run-queue wait around it (s).
struct Solve {
    wall: f64,
    wait: f64,
}

impl Solve {
    /// Hardly disturbed by other processes.
    fn clean(&self) -> bool {
        self.wait < CLEAN_WAIT * self.wall
    }
}

/// One step's solve, ready to repeat: the fixed state and the engine's constants for it.
struct SolveCase {
    world: World,
    constants: StepConstants,
    steric: StericConstants,
    /// The counters of `Simulation::step` from this state: its one solve must be ours.
    step: Counters,
}

/// What `prepare` and the contact search hand to `solve`.
struct Prepared {
    world: World,
    couplings: Vec<Coupling>,
    candidates: Vec<Candidate>,
}

impl SolveCase {
    /// The case of `world` under the scene of `n` filaments with the `extra` overrides.
    fn new(n: u32, extra: &[&str], world: &World) -> SolveCase {
        let (scene, _) = common::bench_scene_with(n, 1, extra);
        assert!(
            scene.nucleators.is_none(),
            "no branch couplings in the bench"
        );
        let mut sim = Simulation::from_world(scene, world.clone());
        let constants = sim.step_constants();
        let steric = sim
            .steric_constants()
            .expect("the bench scene has [steric]");
        sim.step().expect("bench scene steps");
        SolveCase {
            world: world.clone(),
            constants,
            steric,
            step: sim.counters(),
        }
    }

    /// A fresh copy of the state, prepared as `Simulation::mechanics` prepares a step.
    fn prepare(&self, mechanics: &mut Mechanics, search: &mut ContactSearch) -> Prepared {
        let mut world = self.world.clone();
        let inputs = world.filaments.iter_mut().map(FilamentInput::of);
        mechanics.prepare(&world.positions, inputs, &self.constants, None);
        let mut couplings = Vec::new();
        let mut candidates = Vec::new();
        search.steric_couplings(
            &world,
            &self.steric,
            mechanics.pinned(),
            &mut couplings,
            &mut candidates,
            None,
        );
        // room for every candidate joining, as the engine's reused vector has
        couplings.reserve(candidates.len());
        Prepared {
            world,
            couplings,
            candidates,
        }
    }

    /// The timed part: the solve of the prepared step.
    fn solve(&self, mechanics: &mut Mechanics, p: &mut Prepared) -> MechanicsOutcome {
        let candidates = Candidates {
            list: &p.candidates,
            stiffness: self.steric.stiffness,
            contact: self.steric.contact,
        };
        mechanics.solve(
            &mut p.world.positions,
            &mut p.couplings,
            candidates,
            &[],
            &self.constants,
            None,
        )
    }
}

fn mechanics(c: &mut Criterion) {
    // criterion's plots draw text with this crate's plotters, which has no system fonts
    actinet::plot::register_font();
    let mut group = c.benchmark_group("mechanics");
    for n in COUNTS {
        let (scene, _) = common::bench_scene(n, 1);
        let mut sim = Simulation::new(scene);
        for _ in 0..RELAX_STEPS {
            sim.step().expect("bench scene steps");
        }
        let world = sim.world.clone();
        drop(sim);
        let vertices = world.positions.len() as u64;
        group.throughput(Throughput::Elements(vertices));
        for (name, extra) in SETTINGS {
            let case = SolveCase::new(n, extra, &world);
            let mechanics = RefCell::new(Mechanics::default());
            let mut search = ContactSearch::default();

            // one untimed solve: the outcome every timed solve must repeat, and pilot times of
            // the solve and of a whole iteration (setup included)
            let t = Instant::now();
            let mut p = case.prepare(&mut mechanics.borrow_mut(), &mut search);
            let (candidates, couplings) = (p.candidates.len(), p.couplings.len());
            let ts = Instant::now();
            let expected = case.solve(&mut mechanics.borrow_mut(), &mut p);
            let pilot = ts.elapsed().as_secs_f64();
            let iteration = t.elapsed().as_secs_f64();
            assert_eq!(
                (expected.solves as u64, expected.cg_iterations as u64),
                (case.step.solves, case.step.cg_iterations),
                "the bench's solve is the one Simulation::step does"
            );
            drop(p);
            if pilot > SLOW_SOLVE {
                group
                    .sampling_mode(SamplingMode::Flat)
                    .measurement_time(Duration::from_secs_f64((12.0 * iteration).max(4.0)));
            } else {
                group
                    .sampling_mode(SamplingMode::Auto)
                    .measurement_time(Duration::from_secs(2));
            }

            // wall time of every timed solve, and the run-queue wait around it (read in the
            // setups, outside the timing)
            let mut walls: Vec<f64> = Vec::new();
            let mut waits: Vec<f64> = Vec::new();
            let mut pending: Option<u64> = None;
            let mut same = true;
            group.bench_function(BenchmarkId::new(name, n), |b| {
                b.iter_batched_ref(
                    || {
                        let now = common::sched_ns().map(|(_, wait)| wait);
                        if let (Some(w0), Some(w1)) = (pending, now) {
                            waits.push(w1.saturating_sub(w0) as f64 * 1e-9);
                        }
                        let p = case.prepare(&mut mechanics.borrow_mut(), &mut search);
                        pending = common::sched_ns().map(|(_, wait)| wait);
                        p
                    },
                    |p| {
                        let t = Instant::now();
                        let out = case.solve(&mut mechanics.borrow_mut(), p);
                        walls.push(t.elapsed().as_secs_f64());
                        same &= out == expected;
                        out
                    },
                    BatchSize::PerIteration,
                )
            });
            assert!(same, "every timed solve is the same solve");
            let solves: Vec<Solve> = walls
                .iter()
                .zip(&waits)
                .map(|(&wall, &wait)| Solve { wall, wait })
                .collect();
            let (picked, which) = common::clean_or_all(&solves, Solve::clean, CLEAN);
            let us = |s: f64| s * 1e6 / vertices as f64;
            let median = common::median(&mut picked.iter().map(|s| s.wall).collect::<Vec<_>>());
            let best = picked.iter().map(|s| s.wall).fold(f64::INFINITY, f64::min);
            let wait =
                common::median(&mut picked.iter().map(|s| s.wait / s.wall).collect::<Vec<_>>());
            println!(
                "mechanics {name} N={n} vertices={vertices}: {:.3} µs per vertex-step of the \
                 solve (median of {} {which} solves, of {}; best {:.3}; run-queue wait {:.0}% \
                 of wall), {:.2} ms/solve; {} solves and {} CG iterations in the step, {} \
                 couplings at the start + {} candidates, {} active at the end",
                us(median),
                picked.len(),
                solves.len(),
                us(best),
                100.0 * wait,
                median * 1e3,
                expected.solves,
                expected.cg_iterations,
                couplings,
                candidates,
                expected.active_couplings,
            );
        }
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1));
    targets = mechanics
}
criterion_main!(benches);
