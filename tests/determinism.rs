//! Reproducibility contract (docs/scene.md, docs/method.md §7): a run is a
//! pure function of its resolved scene and seed.
//!
//! * the same scene and seed twice give byte-identical files (summary.json up to its wall-time
//!   fields);
//! * `run.threads = 1` and `2` give byte-identical `timeseries.csv` and `positions.csv`;
//! * running the written `scene.toml` again reproduces the run bit for bit.
//!
//! No golden digest yet: the physics is still changing.

use actinet::run::{run, RunOptions};
use actinet::scene::Scene;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fresh directory under the system temp dir, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let path = std::env::temp_dir().join(format!(
            "actinet-determinism-{tag}-{}-{n}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).unwrap();
        TempDir(path)
    }

    fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn shipped(name: &str) -> (String, String) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    (text, path.display().to_string())
}

/// A free scene: thermal, growing, one clamped and two free filaments, no piston.
const FREE: &str = r#"
[run]
seed = 12345
dt = 0.0005
duration = 0.05
sample_interval = 0.005

[filament]
rigidity = 0.01
max_length = 0.5

[[filaments]]
minus_end = [0.0, 0.0, 0.0]
direction = [0.0, 0.0, 1.0]
length = 0.2
anchored = true

[[filaments]]
minus_end = [0.1, 0.0, 0.0]
direction = [1.0, 1.0, 0.0]
length = 0.3

[[filaments]]
minus_end = [-0.1, 0.2, 0.05]
direction = [0.0, 1.0, 0.3]
length = 0.12
"#;

/// The scenes the tests run: the paper's reference scene (lid at constant stress) and free
/// growth, shortened to 0.05 s, with positions, plus a free scene without a piston; `extra`
/// overrides apply to all, `piston_extra` only to the piston scenes.
fn scenes(extra: &[&str], piston_extra: &[&str]) -> Vec<(String, Scene)> {
    let mut out = Vec::new();
    for name in ["piston.toml", "free_growth.toml"] {
        let (text, file) = shipped(name);
        let mut sets = vec![
            "run.duration=0.05".to_string(),
            "output.positions=true".into(),
        ];
        sets.extend(extra.iter().chain(piston_extra).map(|s| s.to_string()));
        let (s, _) = Scene::from_toml_with_overrides(&text, &file, &sets).unwrap();
        out.push((name.to_string(), s));
    }
    let mut sets = vec!["output.positions=true".to_string()];
    sets.extend(extra.iter().map(|s| s.to_string()));
    let (s, _) = Scene::from_toml_with_overrides(FREE, "free.toml", &sets).unwrap();
    out.push(("free.toml".into(), s));
    out
}

fn run_into(scene: Scene, dir: &Path) {
    run(scene, Vec::new(), dir, &RunOptions::default())
        .unwrap_or_else(|e| panic!("run into {} failed: {e}", dir.display()));
}

fn read(dir: &Path, file: &str) -> Vec<u8> {
    std::fs::read(dir.join(file))
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.join(file).display()))
}

/// summary.json without the lines of its wall-clock and memory fields.
fn summary_without_timing(dir: &Path) -> String {
    let text = String::from_utf8(read(dir, "summary.json")).unwrap();
    assert!(
        text.contains("\"wall_time_s\""),
        "summary.json lost wall_time_s"
    );
    text.lines()
        .filter(|l| {
            let l = l.trim_start();
            ![
                "\"wall_time_s\"",
                "\"us_per_vertex_step\"",
                "\"peak_memory_mib\"",
            ]
            .iter()
            .any(|k| l.starts_with(k))
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn assert_same_file(a: &Path, b: &Path, file: &str, what: &str) {
    let (x, y) = (read(a, file), read(b, file));
    if x != y {
        let (xs, ys) = (String::from_utf8_lossy(&x), String::from_utf8_lossy(&y));
        let line = xs
            .lines()
            .zip(ys.lines())
            .position(|(p, q)| p != q)
            .unwrap_or(xs.lines().count().min(ys.lines().count()));
        panic!(
            "{what}: {file} differs ({} vs {} bytes), first at line {}:\n  {}\n  {}",
            x.len(),
            y.len(),
            line + 1,
            xs.lines().nth(line).unwrap_or("<end>"),
            ys.lines().nth(line).unwrap_or("<end>")
        );
    }
}

fn assert_same_run(a: &Path, b: &Path, what: &str) {
    for file in ["scene.toml", "timeseries.csv", "positions.csv"] {
        assert_same_file(a, b, file, what);
    }
    assert_eq!(
        summary_without_timing(a),
        summary_without_timing(b),
        "{what}: summary.json differs beyond its timing fields"
    );
}

#[test]
fn same_scene_and_seed_give_identical_files() {
    for (name, scene) in scenes(&[], &[]) {
        let (a, b) = (TempDir::new("twice-a"), TempDir::new("twice-b"));
        run_into(scene.clone(), a.path());
        run_into(scene, b.path());
        let rows = String::from_utf8(read(a.path(), "timeseries.csv"))
            .unwrap()
            .lines()
            .count();
        assert!(rows > 2, "{name}: timeseries.csv has only {rows} lines");
        assert_same_run(a.path(), b.path(), &format!("{name} run twice"));
    }
}

#[test]
fn thread_count_does_not_change_results() {
    // more filaments than threads, so the work is really split
    for (name, one) in scenes(&[], &["filament.initial_count=12"]) {
        let mut two = one.clone();
        two.run.threads = 2;
        assert_eq!(one.run.threads, 1);
        let (a, b) = (TempDir::new("threads-1"), TempDir::new("threads-2"));
        run_into(one, a.path());
        run_into(two, b.path());
        for file in ["timeseries.csv", "positions.csv"] {
            assert_same_file(a.path(), b.path(), file, &format!("{name}, threads 1 vs 2"));
        }
    }
}

#[test]
fn rerunning_the_written_scene_reproduces_the_run() {
    for (name, scene) in scenes(&["run.seed=987654321"], &[]) {
        let (a, b) = (TempDir::new("rerun-a"), TempDir::new("rerun-b"));
        run_into(scene, a.path());
        let (again, _) = Scene::load(&a.path().join("scene.toml"), &[])
            .unwrap_or_else(|e| panic!("{name}: the written scene.toml is rejected: {e}"));
        assert_eq!(again.run.seed.0, 987654321);
        run_into(again, b.path());
        assert_same_run(
            a.path(),
            b.path(),
            &format!("{name} re-run from its scene.toml"),
        );
    }
}

/// The parallel paths (per-filament jobs run on the pool from 256 filaments on) give the same
/// bits as one thread: 300 filaments of 0.4 µm with steric contacts, walls and a lid, 10 steps,
/// threads 1, 2 and 3.
#[test]
fn parallel_jobs_are_bit_identical_to_one_thread() {
    let base = "[run]\nseed = 5\ndt = 0.0005\n\n[piston]\nradius = 0.5\ninitial_height = 1.0\n\n\
                [lid]\nstress = 50.0\n\n[filament]\nmax_length = 0.4\ninitial_count = 300\n\n\
                [steric]\nstiffness = 5000.0\n";
    let mut reference: Option<u64> = None;
    for threads in [1, 2, 3] {
        let (scene, _) = Scene::from_toml_with_overrides(
            base,
            "parallel.toml",
            &[format!("run.threads={threads}")],
        )
        .unwrap();
        let mut sim = actinet::engine::Simulation::new(scene);
        assert!(sim.world.filaments.len() >= 256, "must exercise the pool");
        for _ in 0..10 {
            sim.step().unwrap();
        }
        assert!(
            sim.counters().active_couplings > 0,
            "must exercise steric contacts"
        );
        let d = sim.world.digest();
        match reference {
            None => reference = Some(d),
            Some(r) => assert_eq!(r, d, "threads = {threads} differs from threads = 1"),
        }
    }
}

/// The contact-space solve on two threads (used from 6144 coupling columns on: the two halves
/// of the piston and then their interface, module `engine::mechanics::team`) gives the same
/// bits as on one: the bench scene with 2000 filaments, with a contact re-solve, 4 steps.
#[test]
fn two_thread_contact_space_solve_is_bit_identical_to_one_thread() {
    let file = format!("{}/scenes/bench_N1000.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&file).unwrap();
    let digests: Vec<u64> = [1, 2]
        .into_iter()
        .map(|threads| {
            let sets = [
                format!("run.threads={threads}"),
                "filament.initial_count=2000".into(),
                "solver.contact_iterations=2".into(),
            ];
            let (scene, _) = Scene::from_toml_with_overrides(&text, &file, &sets).unwrap();
            let mut sim = actinet::engine::Simulation::new(scene);
            for _ in 0..4 {
                sim.step().unwrap();
            }
            let c = sim.counters();
            assert!(
                c.active_couplings / c.steps >= 6144,
                "must exercise the two-thread solve: {} couplings per step",
                c.active_couplings / c.steps
            );
            assert!(c.solves > c.steps, "must exercise contact re-solves");
            sim.world.digest()
        })
        .collect();
    assert_eq!(
        digests[0], digests[1],
        "threads = 2 differs from threads = 1"
    );
}

/// Counting crossings only observes: with `output.crossings = false` a run at 16 contact
/// iterations (whose search has its margin either way) follows the same trajectory bit for
/// bit, and its observables differ only in the crossing count, which is absent.
#[test]
fn counting_crossings_does_not_change_the_trajectory() {
    let base = "[run]\nseed = 5\ndt = 0.0005\n\n[piston]\nradius = 0.3\ninitial_height = 0.6\n\n\
                [filament]\nmax_length = 0.3\ninitial_count = 300\ngrowth_speed = 0\n\
                depolymerization_speed = 0\n\n[steric]\nstiffness = 5000.0\n";
    let sim = |counting: bool| {
        let set = [format!("output.crossings={counting}")];
        let (scene, _) = Scene::from_toml_with_overrides(base, "count.toml", &set).unwrap();
        let mut sim = actinet::engine::Simulation::new(scene);
        for _ in 0..20 {
            sim.step().unwrap();
        }
        sim
    };
    let (on, off) = (sim(true), sim(false));
    assert_eq!(on.world.digest(), off.world.digest());
    let (a, b) = (on.observables(), off.observables());
    assert!(a.crossings.is_some() && b.crossings.is_none());
    assert_eq!(
        actinet::engine::simulation::Observables {
            crossings: None,
            ..a
        },
        b
    );
    assert!(on.counters().crossings > 0, "the dense scene must cross");
    assert_eq!(off.counters().crossings, 0);
}
