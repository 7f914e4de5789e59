//! Stability at the extremes of issue 6: short runs of a small branched network under a lid
//! at each end of every range (time step, steric and wall stiffness, bending rigidity, stress,
//! segmentation, nucleation rate), an empty scene and a scene where every filament stalls.
//! Each case must be either *stable and sane* or *stopped with a clear error*, never garbage:
//!
//! * sane: every position finite; every filament's segments at L/(n − 1) to 1e-6 (relative)
//!   and 0 < L ≤ ℓ_max; no vertex deeper in a wall than δ_allowed = F_wall/K + 6·√(kT/K) +
//!   2·v0·dt, where F_wall = 2·σ0·S + 10 pN is twice the lid load plus a margin for the
//!   thermal and growth pushes of single filaments, √(kT/K) the thermal penetration of one
//!   vertex and v0·dt what a plus end grows into a wall after the mechanics of a step;
//! * stopped: `NumericsError` naming the time, the filament, the likely cause and a dt to try;
//!   the run is then repeated at the suggested dt, which must be stable and sane.
//!
//! A case may exceed δ_allowed only where `actinet check` warned about `run.dt` for it (the
//! implicit step is then stable but inaccurate, and the user was told); the table records it.
//!
//! `cargo test --release --test extremes -- --nocapture` prints the outcome table recorded in
//! docs/stability.md.

use actinet::engine::Simulation;
use actinet::error::NumericsError;
use actinet::scene::Scene;

/// The reference scene (run on a 0.2 µm piston: a few filaments, branching, steric contacts).
const BASE: &str = include_str!("../scenes/piston.toml");

#[derive(Debug)]
enum Outcome {
    /// Ran every step, finite with exact segment lengths; the largest wall penetration found
    /// (µm) and its allowed bound.
    Stable {
        penetration: f64,
        allowed: f64,
        filaments: usize,
        height: f64,
        mean_lid_stress: f64,
    },
    /// Stopped with this error.
    Stopped(String),
}

/// Runs `steps` steps of the base scene with `set` applied, checking sanity after every step.
fn run_case(set: &[&str], steps: u64) -> (Outcome, Vec<String>) {
    let mut all: Vec<String> = vec!["piston.radius=0.2".into(), "run.seed=4".into()];
    all.extend(set.iter().map(|s| s.to_string()));
    let (scene, warnings) = Scene::from_toml_with_overrides(BASE, "piston.toml", &all)
        .unwrap_or_else(|e| panic!("{set:?}: refused: {e}"));
    let warned: Vec<String> = warnings.iter().map(|w| w.key.clone()).collect();
    let dt = scene.run.dt;
    let v0 = scene.filament.growth_speed;
    let kt = scene.medium.kt;
    let lmax = scene.filament.max_length;
    let (radius, k, lid_load) = match (&scene.piston, &scene.lid) {
        (Some(p), l) => (
            p.radius,
            p.confine_stiffness,
            l.as_ref().map_or(0.0, |l| l.stress * p.area()),
        ),
        _ => panic!("the extremes scenes have a piston"),
    };
    let allowed = (2.0 * lid_load + 10.0) / k + 6.0 * (kt / k).sqrt() + 2.0 * v0 * dt;
    let mut sim = Simulation::new(scene);
    let (mut penetration, mut stress_sum) = (0.0f64, 0.0);
    for _ in 0..steps {
        let lid = sim.world.lid_height.expect("lid");
        if let Err(e) = sim.step() {
            assert_clear(&e, set);
            return (Outcome::Stopped(e.to_string()), warned);
        }
        let w = &sim.world;
        for f in &w.filaments {
            let pos = &w.positions[f.range()];
            assert!(
                f.length > 0.0 && f.length <= lmax * (1.0 + 1e-12),
                "{set:?}: length {}",
                f.length
            );
            let b = f.segment_length();
            for s in pos.windows(2) {
                let d = (s[1] - s[0]).norm();
                assert!(
                    d.is_finite() && ((d - b) / b).abs() < 1e-6,
                    "{set:?}: step {}: filament {} has a segment of {d} µm, not {b}",
                    w.step,
                    f.id
                );
            }
        }
        for p in &w.positions {
            assert!(p.iter().all(|x| x.is_finite()), "{set:?}: {p:?}");
            let r = (p.x * p.x + p.y * p.y).sqrt();
            // the lid the mechanics saw (the AFM moves it after the step)
            let depth = (-p.z)
                .max(r - radius)
                .max(p.z - lid.max(sim.world.lid_height.unwrap()));
            penetration = penetration.max(depth);
        }
        stress_sum += sim.observables().lid_stress;
    }
    assert!(
        penetration <= allowed || warned.iter().any(|k| k == "run.dt"),
        "{set:?}: a vertex {penetration:.3e} µm deep in a wall (allowed {allowed:.3e}) and \
         `actinet check` was silent"
    );
    let o = sim.observables();
    (
        Outcome::Stable {
            penetration,
            allowed,
            filaments: sim.world.filaments.len(),
            height: o.height,
            mean_lid_stress: stress_sum / steps as f64,
        },
        warned,
    )
}

/// A stopped run names the time, the filament or the solver, a cause and a dt to try.
fn assert_clear(e: &NumericsError, set: &[&str]) {
    let m = e.to_string();
    for want in ["t = ", "run.dt"] {
        assert!(m.contains(want), "{set:?}: {m}");
    }
    assert!(
        (m.contains("filament") && m.contains("likely cause")) || m.contains("solver"),
        "{set:?}: {m}"
    );
}

fn row(name: &str, set: &[&str], steps: u64) -> Outcome {
    let started = std::time::Instant::now();
    let (o, warned) = run_case(set, steps);
    if let Outcome::Stopped(m) = &o {
        // the suggested time step must cure it
        let dt = m
            .rsplit("try run.dt = ")
            .next()
            .and_then(|t| t.trim().parse::<f64>().ok())
            .unwrap_or_else(|| panic!("{set:?}: no dt suggested: {m}"));
        let mut again: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        again.push(format!("run.dt={dt}"));
        again.push(format!("run.sample_interval={dt}"));
        let again: Vec<&str> = again.iter().map(String::as_str).collect();
        let cured = row(&format!("{name}, suggested dt"), &again, steps);
        assert!(
            stable(&cured),
            "{set:?}: the suggested dt {dt} fails: {cured:?}"
        );
    }
    let wall = started.elapsed().as_secs_f64();
    let what = match &o {
        Outcome::Stable {
            penetration,
            allowed,
            filaments,
            height,
            mean_lid_stress,
        } => format!(
            "{} | N = {filaments}, h = {height:.4} µm, mean σ_top = {mean_lid_stress:.1} Pa, \
             deepest {penetration:.2e} µm (allowed {allowed:.2e})",
            if penetration <= allowed {
                "stable"
            } else {
                "stable, inaccurate (warned)"
            }
        ),
        Outcome::Stopped(m) => format!("stopped: {m}"),
    };
    let warned = if warned.is_empty() {
        "—".to_string()
    } else {
        warned.join(", ")
    };
    println!(
        "| {name} | `{}` | {steps} | {what} | {warned} | {wall:.2} s |",
        set.join(" ")
    );
    o
}

fn stable(o: &Outcome) -> bool {
    matches!(o, Outcome::Stable { .. })
}

#[test]
fn time_step_from_1e_6_to_1e_2() {
    for (dt, steps) in [
        (1e-6, 200),
        (1e-5, 200),
        (1e-4, 200),
        (1e-3, 150),
        (1e-2, 40),
    ] {
        let set = [
            format!("run.dt={dt}"),
            format!("run.sample_interval={dt}"),
            "run.duration=100".to_string(),
        ];
        let set: Vec<&str> = set.iter().map(String::as_str).collect();
        let o = row("dt", &set, steps);
        if dt <= 1e-3 {
            assert!(stable(&o), "dt = {dt}: {o:?}");
        }
    }
}

#[test]
fn stiffnesses_from_1_to_1e6() {
    for k in ["1", "1e6"] {
        let s = format!("steric.stiffness={k}");
        assert!(stable(&row("K_steric", &[&s], 200)), "{s}");
        let c = format!("piston.confine_stiffness={k}");
        assert!(stable(&row("K_confine", &[&c], 200)), "{c}");
    }
}

#[test]
fn rigidity_from_1e_4_to_1() {
    for kappa in ["1e-4", "1"] {
        let s = format!("filament.rigidity={kappa}");
        assert!(stable(&row("κ", &[&s], 200)), "{s}");
    }
}

#[test]
fn stress_from_0_to_1e4() {
    for sigma in ["0", "1e4"] {
        let s = format!("lid.stress={sigma}");
        assert!(stable(&row("σ0", &[&s], 200)), "{s}");
    }
}

#[test]
fn segmentation_from_half_to_a_hundredth_of_the_max_length() {
    for (ds, steps) in [("0.15", 200), ("0.003", 30)] {
        let s = format!("filament.segmentation={ds}");
        assert!(stable(&row("segmentation", &[&s], steps)), "{s}");
    }
    // 0.3 µm filaments placed in a 0.3 µm wide piston, 101 vertices each: either stable, or
    // stopped with a dt that `row` checks cures it
    row(
        "segmentation, jammed",
        &["filament.segmentation=0.003", "piston.radius=0.15"],
        30,
    );
}

#[test]
fn nucleation_rate_from_0_to_1e4() {
    for rate in ["0", "1e4"] {
        let s = format!("nucleators.surface_rate={rate}");
        assert!(stable(&row("nucleation", &[&s], 200)), "{s}");
    }
}

/// No filament and no nucleator: the lid comes down to its floor and stays; nothing else
/// happens, and nothing divides by zero.
#[test]
fn an_empty_scene_runs() {
    let set = ["filament.initial_count=0", "nucleators.surface_rate=0"];
    let o = row("empty", &set, 200);
    match o {
        Outcome::Stable {
            filaments, height, ..
        } => {
            assert_eq!(filaments, 0);
            assert_eq!(height, 0.1, "the lid sits at its floor");
        }
        other => panic!("{other:?}"),
    }
    let (scene, _) = Scene::from_toml_str("", "empty.toml").unwrap();
    let mut sim = Simulation::new(scene);
    for _ in 0..10 {
        sim.step().unwrap();
    }
    assert_eq!(sim.observables().filaments, 0);
}

/// Every filament stalls: three clamped filaments 0.05 µm long grow into the lid (at 0.1 µm,
/// held down by σ0 = 1e4 Pa) with a stall force of f0·ln(v0/v_dep) = 0.23 pN (f0 = 0.1 pN),
/// far below the lid load. After 0.1 s the plus ends have stopped: the mean growth speed over
/// steps 200–400 is below 2 % of v0, and the run stays sane.
#[test]
fn a_scene_where_every_filament_stalls() {
    let filaments = "filaments=[\
        {minus_end=[0,0,0],direction=[0,0,1],length=0.05,anchored=true},\
        {minus_end=[0.05,0,0],direction=[0,0,1],length=0.05,anchored=true},\
        {minus_end=[0,0.05,0],direction=[0,0,1],length=0.05,anchored=true}]";
    let set = [
        "filament.growth_force=0.1",
        "filament.max_length=1",
        "filament.initial_count=0",
        "lid.stress=1e4",
        "nucleators.surface_rate=0",
        filaments,
    ];
    let mut all: Vec<String> = vec!["piston.radius=0.2".into(), "run.seed=4".into()];
    all.extend(set.iter().map(|s| s.to_string()));
    let (scene, _) = Scene::from_toml_with_overrides(BASE, "piston.toml", &all).unwrap();
    let v0 = scene.filament.growth_speed;
    let dt = scene.run.dt;
    let mut sim = Simulation::new(scene);
    let steps = 400;
    for _ in 0..steps / 2 {
        sim.step().unwrap();
    }
    let half = sim.world.polymer_length();
    for _ in 0..steps / 2 {
        sim.step().unwrap();
    }
    assert_eq!(sim.world.filaments.len(), 3);
    assert!(
        half > 0.09,
        "the filaments reached the lid ({half} µm in all)"
    );
    let speed = (sim.world.polymer_length() - half) / (3.0 * (steps / 2) as f64 * dt);
    println!(
        "| every filament stalls | three clamped filaments, f0 = 0.1 pN, σ0 = 1e4 Pa | {steps} | \
         mean growth speed {speed:.4} µm/s over steps 200–400 ({:.2} % of v0), total length \
         {:.4} µm | — | |",
        100.0 * speed / v0,
        sim.world.polymer_length()
    );
    assert!(
        speed.abs() < 0.02 * v0,
        "plus ends still grow at {speed} µm/s"
    );
    assert!(stable(&row("every filament stalls", &set, 400)));
}

/// A conjugate gradient that cannot converge (one iteration allowed) on a branched network
/// with contacts stops the run with the residual, the tolerance and what to change.
#[test]
fn solver_non_convergence_stops_the_run() {
    let (o, _) = run_case(&["solver.max_iterations=1", "solver.tolerance=1e-12"], 200);
    match o {
        Outcome::Stopped(m) => {
            println!("| solver | `solver.max_iterations=1 solver.tolerance=1e-12` | 200 | stopped: {m} | — | |");
            for want in [
                "did not converge",
                "residual",
                "solver.max_iterations",
                "run.dt",
            ] {
                assert!(m.contains(want), "{want:?} missing: {m}");
            }
        }
        other => panic!("one CG iteration converged throughout: {other:?}"),
    }
}

/// A piston so thin that its area underflows (radius 5e-324 µm passes the range check) would
/// write `inf` stresses: the run stops at t = 0 instead, naming the column and the keys, marks
/// `summary.json` failed and writes no non-finite row.
#[test]
fn a_degenerate_piston_stops_instead_of_writing_inf() {
    let dir = std::env::temp_dir().join(format!("actinet-extremes-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (scene, w) =
        Scene::from_toml_with_overrides(BASE, "piston.toml", &["piston.radius=5e-324".into()])
            .unwrap();
    let err = actinet::run::run(scene, w, &dir, &Default::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("density = inf") && err.contains("piston.radius"),
        "{err}"
    );
    let series = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    assert_eq!(series.lines().count(), 1, "only the header: {series}");
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(summary.contains("\"status\": \"failed\""), "{summary}");
    println!("| degenerate piston | `piston.radius=5e-324` | 0 | stopped: {err} | — | |");

    // and an empty scene writes +0, not "-0", for its sums
    let (scene, w) = Scene::from_toml_with_overrides(
        BASE,
        "piston.toml",
        &[
            "filament.initial_count=0".into(),
            "nucleators.surface_rate=0".into(),
            "run.duration=0.01".into(),
        ],
    )
    .unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    actinet::run::run(scene, w, &dir, &Default::default()).unwrap();
    let series = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    assert!(!series.contains("-0"), "{series}");
    std::fs::remove_dir_all(&dir).unwrap();
}
