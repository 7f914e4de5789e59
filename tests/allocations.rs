//! The step allocates nothing once its buffers have grown to what the step needs: a step
//! repeated from the same state, with the scratch the first attempt left, makes no heap
//! allocation (single thread; with `run.threads` > 1 the thread pool's job lists allocate).
//! Counted with a global allocator that counts the allocations of the calling thread only,
//! so tests running beside it do not disturb the count.

use actinet::engine::Simulation;
use actinet::scene::Scene;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct CountingAllocator;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count_one() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_one();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, size: usize) -> *mut u8 {
        count_one();
        unsafe { System.realloc(ptr, layout, size) }
    }
}

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

fn allocations() -> u64 {
    ALLOCATIONS.with(|c| c.get())
}

fn simulation(file: &str, sets: &[&str]) -> Simulation {
    let path = format!("{}/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let (scene, _) = Scene::from_toml_with_overrides(&text, &path, &sets).unwrap();
    assert_eq!(scene.run.threads, 1);
    Simulation::new(scene)
}

/// Steps `warmup` times, then on until a step satisfies `wanted` (given the filament counts
/// before and after it), and takes that step again from the same state; returns the
/// allocations of the second attempt, after checking it repeated the first bit for bit.
fn allocations_of_repeated_step(
    sim: &mut Simulation,
    warmup: usize,
    wanted: impl Fn(usize, usize) -> bool,
) -> u64 {
    for _ in 0..warmup {
        sim.step().unwrap();
    }
    let mut before = sim.world.clone();
    for _ in 0..10_000 {
        before.clone_from(&sim.world);
        sim.step().unwrap();
        if wanted(before.filaments.len(), sim.world.filaments.len()) {
            break;
        }
    }
    assert!(wanted(before.filaments.len(), sim.world.filaments.len()));
    let first = sim.world.positions.clone();
    // into the storage the first attempt grew (an assignment would bring the clone's
    // exact-size vectors)
    sim.world.clone_from(&before);
    let start = allocations();
    sim.step().unwrap();
    let made = allocations() - start;
    assert_eq!(
        sim.world.positions, first,
        "the repeated step differs from the first"
    );
    made
}

#[test]
fn a_steric_step_with_contact_iterations_allocates_nothing_once_grown() {
    let mut sim = simulation("scenes/bench_N1000.toml", &[]);
    let made = allocations_of_repeated_step(&mut sim, 5, |_, _| true);
    assert!(
        sim.counters().solves > 6 * 2,
        "contact re-solves were exercised"
    );
    assert_eq!(made, 0, "allocations in a repeated step of bench_N1000");
}

#[test]
fn a_single_solve_step_allocates_nothing_once_grown() {
    let mut sim = simulation(
        "scenes/bench_N1000.toml",
        &[
            "solver.contact_iterations=1",
            "solver.brownian_tolerance=0.05",
        ],
    );
    assert_eq!(allocations_of_repeated_step(&mut sim, 5, |_, _| true), 0);
}

#[test]
fn a_network_step_that_branches_allocates_nothing_once_grown() {
    // the reference scene after 0.25 s, at a step that nucleates a daughter: growth,
    // nucleators, branches, steric contacts, lid
    let mut sim = simulation("scenes/piston.toml", &[]);
    let made = allocations_of_repeated_step(&mut sim, 500, |before, after| after > before);
    assert!(sim.world.filaments.len() > 20, "branches have formed");
    assert_eq!(
        made, 0,
        "allocations in a repeated step of the reference scene"
    );
}
