//! The scene-error corpus (lumol's pattern): every file under `tests/scenes/bad/` must be
//! rejected with a one-line message that names the file and contains each of its
//! `#^ expected text` lines (the key, usually with the value and the reason); every file under
//! `tests/scenes/good/` (and the shipped `scenes/`) must parse. Plus the `--set` overrides:
//! malformed ones, and ones validated exactly like the file.
//!
//! To add a case, drop a file in one of the folders; no code change is needed.

use actinet::scene::Scene;
use std::path::{Path, PathBuf};

fn corpus(kind: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/scenes")
        .join(kind);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("toml"))
        .collect();
    files.sort();
    files
}

/// The `#^ ...` lines of a scene file.
fn expectations(text: &str) -> Vec<String> {
    text.lines()
        .filter_map(|l| l.trim_start().strip_prefix("#^"))
        .map(|e| e.trim().to_string())
        .filter(|e| !e.is_empty())
        .collect()
}

#[test]
fn every_bad_scene_is_rejected_naming_key_and_file() {
    let files = corpus("bad");
    assert!(
        files.len() > 100,
        "the bad corpus looks truncated: {} files",
        files.len()
    );
    let mut failures = Vec::new();
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        let expected = expectations(&text);
        let name = path.file_name().unwrap().to_string_lossy();
        if expected.is_empty() {
            failures.push(format!("{name}: has no `#^ expected text` line"));
            continue;
        }
        match Scene::load(path, &[]) {
            Ok(_) => failures.push(format!(
                "{name}: accepted, expected an error with {expected:?}"
            )),
            Err(e) => {
                let msg = e.to_string();
                let file = path.display().to_string();
                if !msg.contains(&file) {
                    failures.push(format!("{name}: message does not name the file: {msg}"));
                }
                if msg.contains('\n') {
                    failures.push(format!("{name}: message spans several lines: {msg:?}"));
                }
                for want in &expected {
                    if !msg.contains(want.as_str()) {
                        failures.push(format!("{name}: message lacks {want:?}: {msg}"));
                    }
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} bad scenes misbehave:\n{}",
        failures.len(),
        files.len(),
        failures.join("\n")
    );
}

#[test]
fn every_good_scene_parses_and_resolves() {
    let mut files = corpus("good");
    assert!(!files.is_empty());
    files.extend(
        std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("toml")),
    );
    let mut failures = Vec::new();
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        if !expectations(&text).is_empty() {
            failures.push(format!("{}: a good scene has `#^` lines", path.display()));
        }
        match Scene::load(path, &[]) {
            Err(e) => failures.push(format!("{}: rejected: {e}", path.display())),
            Ok((s, _)) => {
                // the resolved form of a good scene is itself a good scene
                if let Err(e) = Scene::from_toml_str(&s.to_resolved_toml(), "resolved.toml") {
                    failures.push(format!("{}: resolved form rejected: {e}", path.display()));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn good_scenes_resolve_as_documented() {
    let load = |name: &str| {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/scenes/good")
            .join(name);
        Scene::load(&path, &[]).unwrap().0
    };
    let s = load("stall_force.toml");
    assert_eq!(s.filament.stall_force, None);
    let f0 = s.filament.growth_force.unwrap();
    assert!((f0 - 3.87 / 10f64.ln()).abs() < 1e-12, "f0 = {f0}");
    let s = load("stall_force_inf_no_depolymerization.toml");
    assert_eq!(s.filament.growth_force, Some(f64::INFINITY));
    let s = load("empty.toml");
    assert!(s.piston.is_none() && s.lid.is_none() && s.steric.is_none());
    assert!(s.nucleators.is_none() && s.filaments.is_empty());
    assert_eq!(s.filament.growth_force, Some(f64::INFINITY));
    assert_eq!(load("seed_large.toml").run.seed.0, u64::MAX);
    let s = load("inline_tables.toml");
    assert_eq!((s.run.seed.0, s.filaments.len()), (42, 1));
    assert_eq!(s.piston.unwrap().radius, 0.4);
}

/// A valid base scene for the override tests.
const BASE: &str =
    "[run]\ndt = 0.0005\n[piston]\n[lid]\nstress = 100.0\n[filament]\ngrowth_force = 1.68\n";

fn with_sets(sets: &[&str]) -> Result<Scene, String> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scene::from_toml_with_overrides(BASE, "base.toml", &sets)
        .map(|(s, _)| s)
        .map_err(|e| e.to_string())
}

#[test]
fn malformed_overrides_are_rejected() {
    for (arg, want) in [
        ("foo", "expected KEY=VALUE"),
        ("lid.stress", "expected KEY=VALUE"),
        ("a..b=1", "malformed dotted key"),
        (".a=1", "malformed dotted key"),
        ("run.=1", "malformed dotted key"),
        ("=3", "empty key"),
        ("lid.stress=", "the value is empty"),
        ("run.dt.x=1", "`dt` is not a section"),
    ] {
        let msg = with_sets(&[arg]).expect_err(arg);
        assert!(
            msg.starts_with(&format!("--set {arg}:")),
            "--set {arg}: {msg}"
        );
        assert!(
            msg.contains(want),
            "--set {arg}: expected {want:?} in {msg:?}"
        );
        assert!(!msg.contains('\n'), "--set {arg}: {msg:?}");
    }
}

#[test]
fn overrides_are_validated_like_the_file() {
    for (arg, want) in [
        ("lid.stress=-1", "lid.stress = -1: must lie in"),
        ("lid.stress=nan", "lid.stress = NaN"),
        ("run.dt=0", "run.dt = 0:"),
        ("run.sample_interval=0.0007", "run.sample_interval = 0.0007"),
        ("run.threads=-1", "`run.threads`"),
        ("run.seed=-3", "run.seed = -3"),
        ("filament.stall_force=3.87", "give one of the two"),
        ("filament.initial_count=-1", "`filament.initial_count`"),
        (
            "nucleators.branch_angle=180",
            "nucleators.branch_angle = 180",
        ),
        ("piston.radius=0", "piston.radius = 0:"),
    ] {
        let msg = with_sets(&[arg]).expect_err(arg);
        assert!(
            msg.contains("base.toml"),
            "--set {arg}: the file is not named: {msg}"
        );
        assert!(
            msg.contains(want),
            "--set {arg}: expected {want:?} in {msg:?}"
        );
        assert!(!msg.contains('\n'), "--set {arg}: {msg:?}");
    }
    // validation sees the scene after all overrides: removing the contradiction fixes it
    let s = with_sets(&["filament.growth_force=2.0", "filament.growth_force=3.0"]).unwrap();
    assert_eq!(s.filament.growth_force, Some(3.0));
}

#[test]
fn unknown_keys_and_wrong_types_are_blamed_on_the_override() {
    for (arg, want) in [
        (
            "run.dt=abc",
            "run.dt = \"abc\": must be a number, not a string",
        ),
        (
            "run.bogus=1",
            "run.bogus = 1: unknown key; the keys of [run] are:",
        ),
        (
            "lid.stres=100",
            "lid.stres = 100: unknown key; did you mean lid.stress?",
        ),
        (
            "lid.strèss=100",
            "lid.\"strèss\" = 100: unknown key; did you mean lid.stress?",
        ),
        (
            "bogus.key=1",
            "bogus = { key = 1 }: unknown key; the top-level sections are:",
        ),
        (
            "output.positions=maybe",
            "output.positions = \"maybe\": must be a boolean",
        ),
        ("filaments=3", "filaments = 3: must be an array of tables"),
    ] {
        let msg = with_sets(&[arg]).expect_err(arg);
        assert!(
            msg.starts_with(&format!("--set {arg}: {want}")),
            "--set {arg}: expected {want:?} after the argument in {msg:?}"
        );
        assert!(
            !msg.contains("base.toml"),
            "--set {arg}: the file is blamed: {msg}"
        );
        assert!(!msg.contains('\n'), "--set {arg}: {msg:?}");
    }
    // an override replacing a wrongly typed value of the file fixes it
    let bad = BASE.replace("stress = 100.0", "stress = \"high\"");
    let err = Scene::from_toml_str(&bad, "base.toml")
        .unwrap_err()
        .to_string();
    assert!(err.contains("base.toml: lid.stress = \"high\""), "{err}");
    let sets = vec!["lid.stress=300".to_string()];
    let (s, _) = Scene::from_toml_with_overrides(&bad, "base.toml", &sets).unwrap();
    assert_eq!(s.lid.unwrap().stress, 300.0);
}

#[test]
fn valid_overrides_are_applied() {
    let s = with_sets(&[
        "lid.stress=1273",
        "run.seed=7",
        "filament.growth_force=inf",
        "output.positions=true",
        "medium.kT=0",
        "steric.stiffness=2500",
    ])
    .unwrap();
    assert_eq!(s.lid.as_ref().unwrap().stress, 1273.0);
    assert_eq!(s.run.seed.0, 7);
    assert_eq!(s.filament.growth_force, Some(f64::INFINITY));
    assert!(s.output.positions);
    assert_eq!(s.medium.kt, 0.0);
    assert_eq!(s.steric.as_ref().unwrap().stiffness, 2500.0);
    // a seed above i64::MAX is not a TOML integer, but is still accepted on the command line
    let s = with_sets(&["run.seed=18446744073709551615"]).unwrap();
    assert_eq!(s.run.seed.0, u64::MAX);
    // later overrides win
    let s = with_sets(&["run.seed=1", "run.seed=2"]).unwrap();
    assert_eq!(s.run.seed.0, 2);
}
