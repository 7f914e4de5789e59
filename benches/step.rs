//! One full time step (`Simulation::step`) of BENCHMARKS.md's bench scene: N static 0.3 µm
//! filaments (11 vertices each) in the R = 0.5 µm, 1 µm high piston, for N = 100 … 5000, with
//! `run.threads` = 1 and 2. Criterion reports elements/s with one element = one vertex-step;
//! after each N a line gives µs per vertex-step, the figure of the C++ engine's table in
//! docs/method.md §9.2.
//!
//! The workload is fixed: the scene is stepped `WARMUP_STEPS` times, that state is kept, and
//! every `SEGMENT` timed steps the world is put back to it (outside the timing), so every timed
//! step is one of the same `SEGMENT` steps of one trajectory whatever criterion's iteration
//! count.
//!
//! The summary line gives wall and CPU time and the run-queue wait (time the bench was ready
//! to run while another process held the core), from segments whose wait stayed under 5 %
//! when there are enough of them, else from all segments, flagged CONTENDED: on a shared
//! machine, trust the clean lines. With `run.threads` > 1 the CPU time includes rayon's idle
//! spinning.
//!
//! `cargo bench --bench step`; `ACTINET_BENCH_STERIC=off` strips `[steric]` from the scenes.

mod common;

use actinet::engine::Simulation;
use actinet::model::World;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::time::{Duration, Instant};

const COUNTS: [u32; 5] = [100, 250, 1000, 4000, 5000];
const THREADS: [u32; 2] = [1, 2];
const WARMUP_STEPS: usize = 10;
const SEGMENT: u64 = 50;
/// Segments needed whose run-queue wait is under `CLEAN_WAIT` of their wall time.
const CLEAN: usize = 3;
const CLEAN_WAIT: f64 = 0.05;
/// Most time spent looking for clean segments, per N and thread count.
const SEGMENT_BUDGET: Duration = Duration::from_secs(6);

/// A simulation that replays the same `SEGMENT` steps from a saved state.
struct Replay {
    sim: Simulation,
    start: World,
    since_reset: u64,
}

impl Replay {
    fn new(n: u32, threads: u32) -> (Replay, String) {
        let (scene, note) = common::bench_scene(n, threads);
        let mut sim = Simulation::new(scene);
        for _ in 0..WARMUP_STEPS {
            sim.step().expect("bench scene steps");
        }
        let start = sim.world.clone();
        let replay = Replay {
            sim,
            start,
            since_reset: 0,
        };
        (replay, note)
    }

    fn vertices(&self) -> u64 {
        self.sim.world.positions.len() as u64
    }

    /// Times `steps` steps, resetting the world every `SEGMENT` steps outside the timing.
    fn time(&mut self, steps: u64) -> Duration {
        common::time_replayed(
            &mut self.sim,
            &self.start,
            &mut self.since_reset,
            SEGMENT,
            steps,
        )
    }

    /// Whole segments from the saved state, each with its wall seconds per step, CPU seconds
    /// per step and run-queue wait as a fraction of its wall time (both summed over all
    /// threads, so the wait can exceed 100 % with threads). Runs until it has `CLEAN` segments
    /// whose wait is under `CLEAN_WAIT` (and at least 1 s of segments), or for at most
    /// `SEGMENT_BUDGET`.
    fn segments(&mut self) -> Vec<Segment> {
        let mut out = Vec::new();
        let started = Instant::now();
        loop {
            let clean = out.iter().filter(|s: &&Segment| s.clean()).count();
            let elapsed = started.elapsed();
            if (clean >= CLEAN && elapsed >= Duration::from_secs(1))
                || (out.len() >= CLEAN && elapsed >= SEGMENT_BUDGET)
            {
                return out;
            }
            self.sim.world.clone_from(&self.start);
            self.since_reset = 0;
            let before = common::sched_ns();
            let wall = self.time(SEGMENT).as_secs_f64();
            let (cpu, wait) = match (before, common::sched_ns()) {
                (Some((c0, w0)), Some((c1, w1))) => (
                    c1.saturating_sub(c0) as f64 * 1e-9,
                    w1.saturating_sub(w0) as f64 * 1e-9,
                ),
                _ => (f64::NAN, 0.0),
            };
            out.push(Segment {
                wall: wall / SEGMENT as f64,
                cpu: cpu / SEGMENT as f64,
                wait: wait / wall,
            });
        }
    }
}

/// One timed segment (see [`Replay::segments`]).
struct Segment {
    wall: f64,
    cpu: f64,
    wait: f64,
}

impl Segment {
    /// Hardly disturbed by other processes.
    fn clean(&self) -> bool {
        self.wait < CLEAN_WAIT
    }
}

fn step(c: &mut Criterion) {
    // criterion draws its plots with this crate's plotters, which has no system fonts
    actinet::plot::register_font();
    for threads in THREADS {
        let mut group = c.benchmark_group(format!("step/threads={threads}"));
        for n in COUNTS {
            let (mut replay, note) = Replay::new(n, threads);
            let vertices = replay.vertices();
            if n == COUNTS[0] {
                println!("bench scene: {note}");
            }
            group.throughput(Throughput::Elements(vertices));
            group.bench_function(BenchmarkId::from_parameter(n), |b| {
                b.iter_custom(|iters| replay.time(iters))
            });
            let all = replay.segments();
            let (seg, which) = common::clean_or_all(&all, Segment::clean, CLEAN);
            let us = |s: f64| s * 1e6 / vertices as f64;
            let median = |f: fn(&Segment) -> f64| {
                common::median(&mut seg.iter().map(|s| f(s)).collect::<Vec<_>>())
            };
            let best = seg.iter().map(|s| s.wall).fold(f64::INFINITY, f64::min);
            let wall = median(|s| s.wall);
            let counters = replay.sim.counters();
            println!(
                "step threads={threads} N={n} vertices={vertices}: {:.3} µs per vertex-step \
                 (median wall of {} {which} segments of {SEGMENT} steps, of {}; best {:.3}; \
                 CPU {:.3}; run-queue wait {:.0}% of wall), {:.4} s/step, \
                 {:.3} solves and {:.1} CG iterations per step",
                us(wall),
                seg.len(),
                all.len(),
                us(best),
                us(median(|s| s.cpu)),
                100.0 * median(|s| s.wait),
                wall,
                counters.solves as f64 / counters.steps.max(1) as f64,
                counters.cg_iterations as f64 / counters.steps.max(1) as f64,
            );
        }
        group.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = step
}
criterion_main!(benches);
