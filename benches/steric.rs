//! The steric hot path on its own, on BENCHMARKS.md's bench scene (N static 0.3 µm filaments of 11
//! vertices in the R = 0.5 µm, 1 µm high piston) for N = 1000, 4000 and 8000:
//!
//! - `steric/contacts/N`: `ContactSearch::steric_couplings`: segment midpoints, grid build,
//!   candidate pairs from the grid, closest points of every cross-filament pair, and a
//!   `Coupling` for each pair closer than 2r + margin. Throughput elements = segments (10·N).
//! - `steric/grid/N`: `SegmentGrid::build` + `for_each_pair` alone, on the same midpoints and
//!   cell size, only counting the pairs: the share of the search that is the grid.
//! - `steric/closest_points`: one call of `physics::steric::closest_points` on segment pairs
//!   taken from the N = 1000 grid pairs (cycled through, so that the branches vary).
//!
//! The worlds are those of the scenes after `RELAX_STEPS` full `Simulation::step`s, so that
//! the deepest overlaps of the random initial placement have been pushed apart. After each N a
//! line gives the grid pairs (cross-filament pairs of segments in neighbouring cells), the
//! candidate contacts (couplings produced), the active contacts (d < 2r) and the median time
//! per call in µs per segment.
//!
//! `cargo bench --bench steric`.

mod common;

use actinet::engine::coupling::{ContactSearch, Coupling, StericConstants};
use actinet::engine::simulation::steric_margin;
use actinet::engine::Simulation;
use actinet::model::World;
use actinet::physics::steric::closest_points;
use actinet::spatial::SegmentGrid;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use nalgebra::Vector3;
use std::hint::black_box;
use std::time::{Duration, Instant};

const COUNTS: [u32; 3] = [1000, 4000, 8000];
/// Full steps taken from the random placement before the search is timed.
const RELAX_STEPS: usize = 3;

/// Midpoints, segment → filament, and the longest segment, as `steric_couplings` builds them.
fn segments(world: &World) -> (Vec<Vector3<f64>>, Vec<u32>, Vec<u32>, f64) {
    let mut mid = Vec::new();
    let mut fil = Vec::new();
    let mut first = Vec::new();
    let mut longest: f64 = 0.0;
    for (fi, f) in world.filaments.iter().enumerate() {
        let r = f.range();
        for k in 0..(f.vertex_count - 1) as usize {
            mid.push((world.positions[r.start + k] + world.positions[r.start + k + 1]) * 0.5);
            fil.push(fi as u32);
            first.push((r.start + k) as u32);
        }
        longest = longest.max(f.segment_length());
    }
    (mid, fil, first, longest)
}

fn steric(c: &mut Criterion) {
    // criterion draws its plots with this crate's plotters, which has no system fonts
    actinet::plot::register_font();
    let mut group = c.benchmark_group("steric");
    let mut sample_pairs: Vec<[Vector3<f64>; 4]> = Vec::new();
    for n in COUNTS {
        let (scene, _) = common::bench_scene(n, 1);
        let constants = StericConstants {
            stiffness: scene.steric.as_ref().map_or(5000.0, |s| s.stiffness),
            contact: 2.0 * scene.filament.radius,
            margin: steric_margin(&scene),
        };
        let t = Instant::now();
        let mut sim = Simulation::new(scene);
        for _ in 0..RELAX_STEPS {
            sim.step().expect("bench scene steps");
        }
        let relax = t.elapsed().as_secs_f64();
        let world = sim.world.clone();
        drop(sim);
        let pinned = vec![false; world.positions.len()];
        let (mid, fil, first, longest) = segments(&world);
        let nseg = mid.len() as u64;
        let cell = longest + constants.contact + constants.margin;

        // counts
        let mut search = ContactSearch::default();
        let mut out: Vec<Coupling> = Vec::new();
        let mut far = Vec::new();
        search.steric_couplings(&world, &constants, &pinned, &mut out, &mut far, None);
        let candidates = out.len() + far.len();
        let active = out.len();
        let mut grid = SegmentGrid::default();
        grid.build(&mid, cell);
        let mut grid_pairs = 0u64;
        grid.for_each_pair(|i, j| {
            if fil[i as usize] != fil[j as usize] {
                grid_pairs += 1;
                if n == COUNTS[0] && sample_pairs.len() < 4096 {
                    let (a, b) = (first[i as usize] as usize, first[j as usize] as usize);
                    let p = &world.positions;
                    sample_pairs.push([p[a], p[a + 1], p[b], p[b + 1]]);
                }
            }
        });

        if n == COUNTS[0] {
            group.throughput(Throughput::Elements(1));
            let mut i = 0usize;
            group.bench_function("closest_points", |b| {
                b.iter(|| {
                    let [p0, p1, q0, q1] = &sample_pairs[i % sample_pairs.len()];
                    i += 1;
                    black_box(closest_points(
                        black_box(p0),
                        black_box(p1),
                        black_box(q0),
                        black_box(q1),
                    ))
                })
            });
        }
        group.throughput(Throughput::Elements(nseg));
        group.bench_function(BenchmarkId::new("contacts", n), |b| {
            b.iter(|| {
                out.clear();
                far.clear();
                search.steric_couplings(
                    black_box(&world),
                    &constants,
                    &pinned,
                    &mut out,
                    &mut far,
                    None,
                );
                black_box(out.len() + far.len())
            })
        });
        group.bench_function(BenchmarkId::new("grid", n), |b| {
            b.iter(|| {
                grid.build(black_box(&mid), cell);
                let mut count = 0u32;
                grid.for_each_pair(|i, j| count += (fil[i as usize] != fil[j as usize]) as u32);
                black_box(count)
            })
        });

        // a plain median of our own for the summary line (criterion's is in its report)
        let time_median = |f: &mut dyn FnMut()| {
            let mut v: Vec<f64> = (0..15)
                .map(|_| {
                    let t = Instant::now();
                    f();
                    t.elapsed().as_secs_f64()
                })
                .collect();
            common::median(&mut v)
        };
        let search_s = time_median(&mut || {
            out.clear();
            far.clear();
            search.steric_couplings(&world, &constants, &pinned, &mut out, &mut far, None);
            black_box(out.len() + far.len());
        });
        let grid_s = time_median(&mut || {
            grid.build(&mid, cell);
            let mut count = 0u32;
            grid.for_each_pair(|i, j| count += (fil[i as usize] != fil[j as usize]) as u32);
            black_box(count);
        });
        println!(
            "steric N={n} segments={nseg} (after {RELAX_STEPS} steps, {relax:.1} s): \
             grid pairs {grid_pairs} ({:.1}/segment), candidate contacts (d < 2r + {:.1} nm) \
             {candidates} ({:.2}/segment), active (d < 2r) {active} ({:.3}/segment); \
             steric_couplings {:.3} ms = {:.3} µs/segment, of which grid build + pairs \
             {:.3} ms = {:.3} µs/segment",
            grid_pairs as f64 / nseg as f64,
            constants.margin * 1e3,
            candidates as f64 / nseg as f64,
            active as f64 / nseg as f64,
            search_s * 1e3,
            search_s * 1e6 / nseg as f64,
            grid_s * 1e3,
            grid_s * 1e6 / nseg as f64,
        );
    }

    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    targets = steric
}
criterion_main!(benches);
