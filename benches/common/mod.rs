//! Shared by the benches: the bench scene of BENCHMARKS.md at any filament count.
//!
//! `scenes/bench_N{250,1000,4000}.toml` are loaded as shipped; other counts load
//! `scenes/bench_N1000.toml` with `filament.initial_count` overridden. The scenes declare
//! `[steric]` (the C++ engine's bench figures of docs/method.md §9.2 have it on). Set
//! `ACTINET_BENCH_STERIC=off` to strip the section (the comparable C++ row is then "steric
//! off").

#![allow(dead_code)]

use actinet::scene::Scene;
use std::path::PathBuf;

/// Filament counts that have a shipped scene file.
pub const SHIPPED: [u32; 3] = [250, 1000, 4000];

/// The bench scene with `n` filaments and `run.threads = threads`, and a one-line note on its
/// `[steric]` section.
pub fn bench_scene(n: u32, threads: u32) -> (Scene, String) {
    bench_scene_with(n, threads, &[])
}

/// [`bench_scene`] with further `KEY=VALUE` overrides (`--set` syntax), applied after
/// `filament.initial_count` and `run.threads`.
pub fn bench_scene_with(n: u32, threads: u32, extra: &[&str]) -> (Scene, String) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let file = if SHIPPED.contains(&n) {
        root.join(format!("bench_N{n}.toml"))
    } else {
        root.join("bench_N1000.toml")
    };
    let name = file.display().to_string();
    let text = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut overrides = vec![
        format!("filament.initial_count={n}"),
        format!("run.threads={threads}"),
    ];
    overrides.extend(extra.iter().map(|s| s.to_string()));
    if std::env::var("ACTINET_BENCH_STERIC").is_ok_and(|v| v == "off") {
        let (scene, _) = parse_without_steric(&text, &name, &overrides);
        return (
            scene,
            "[steric] stripped (ACTINET_BENCH_STERIC=off)".to_string(),
        );
    }
    let (scene, _) =
        Scene::from_toml_with_overrides(&text, &name, &overrides).unwrap_or_else(|e| panic!("{e}"));
    let note = match &scene.steric {
        Some(s) => format!("[steric] on, stiffness {} pN/µm", s.stiffness),
        None => "no [steric] section".to_string(),
    };
    (scene, note)
}

fn parse_without_steric(
    text: &str,
    name: &str,
    overrides: &[String],
) -> (Scene, Vec<actinet::scene::Warning>) {
    let mut table: toml::Table = text.parse().expect("bench scene is TOML");
    table.remove("steric");
    let text = toml::to_string(&table).expect("TOML serialises");
    Scene::from_toml_with_overrides(&text, name, overrides).unwrap_or_else(|e| panic!("{e}"))
}

/// Median of a non-empty slice (sorted in place).
pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// The items that are `clean` when there are at least `need` of them, labelled "clean", else
/// all items, labelled "CONTENDED: all" (what a summary line trusts on a shared machine).
pub fn clean_or_all<T>(
    all: &[T],
    clean: impl Fn(&T) -> bool,
    need: usize,
) -> (Vec<&T>, &'static str) {
    let picked: Vec<&T> = all.iter().filter(|s| clean(s)).collect();
    if picked.len() >= need {
        (picked, "clean")
    } else {
        (all.iter().collect(), "CONTENDED: all")
    }
}

/// CPU time and run-queue wait (ns) of all threads of this process so far, from
/// `/proc/self/task/*/schedstat` (Linux; `None` elsewhere). The wait is time a thread was ready
/// to run but another process had the core: on a shared machine it says how much of a wall
/// time is someone else's.
pub fn sched_ns() -> Option<(u64, u64)> {
    let mut cpu = 0;
    let mut wait = 0;
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let text = std::fs::read_to_string(task.ok()?.path().join("schedstat")).ok()?;
        let mut fields = text.split_whitespace().map(|f| f.parse::<u64>().ok());
        cpu += fields.next()??;
        wait += fields.next()??;
    }
    Some((cpu, wait))
}

/// Times `steps` steps of `sim`, putting its world back to `start` (outside the timing) whenever
/// `segment` steps have run since the last reset, so every timed step is one of the same
/// `segment` steps of one trajectory.
pub fn time_replayed(
    sim: &mut actinet::engine::Simulation,
    start: &actinet::model::World,
    since_reset: &mut u64,
    segment: u64,
    steps: u64,
) -> std::time::Duration {
    let mut total = std::time::Duration::ZERO;
    let mut done = 0;
    while done < steps {
        if *since_reset == segment {
            sim.world.clone_from(start);
            *since_reset = 0;
        }
        let chunk = (steps - done).min(segment - *since_reset);
        let t = std::time::Instant::now();
        for _ in 0..chunk {
            std::hint::black_box(sim.step().expect("bench steps"));
        }
        total += t.elapsed();
        done += chunk;
        *since_reset += chunk;
    }
    total
}
