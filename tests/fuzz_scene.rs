//! Fuzzing of scene parsing, `--set` overrides and validation (proptest over generated TOML):
//! random sections and keys (mostly from the schema, some unknown), random values of every TOML
//! type (NaN, ±inf, −0, subnormals, huge integers, strings, dates, arrays, tables), text-level
//! mutations of the generated files (inserted, deleted, duplicated bytes) and raw garbage, with
//! random overrides. For every input:
//!
//! * nothing panics;
//! * an error names the file (`fuzz.toml`) — and, for a bad value, the key — or, for a bad
//!   override, the `--set` argument;
//! * an accepted scene resolves (`to_resolved_toml`) to TOML that parses back to the same
//!   scene, and its `actinet check` warnings each name a key.
//!
//! The corpus in `tests/fuzz_corpus/` (inputs worth keeping: each file is a scene, its
//! `#set KEY=VALUE` lines are overrides) goes through the same checks every run.
//!
//! The suite runs 2000 generated cases per property; run it longer with
//! `PROPTEST_CASES=200000 cargo test --release --test fuzz_scene` (see docs/reliability.md for
//! how long it was run).

use actinet::error::SceneError;
use actinet::scene::Scene;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

const FILE: &str = "fuzz.toml";

/// Generated cases per property: `PROPTEST_CASES`, else 2000.
fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000)
}

/// `(section, key)` of every key of the schema, read off a fully resolved scene with every
/// section present (`""` for top-level keys).
fn schema_keys() -> Vec<(String, String)> {
    let (scene, _) = Scene::from_toml_str(
        "[piston]\n[lid]\n[steric]\n[nucleators]\n[[filaments]]\nminus_end = [0, 0, 0]\n\
         direction = [0, 0, 1]\nlength = 0.1\n",
        "schema",
    )
    .expect("the full scene is valid");
    let table: toml::Table = scene.to_resolved_toml().parse().unwrap();
    let mut keys = Vec::new();
    for (section, v) in &table {
        match v {
            toml::Value::Table(t) => {
                keys.extend(t.keys().map(|k| (section.clone(), k.clone())));
            }
            toml::Value::Array(a) => {
                if let Some(toml::Value::Table(t)) = a.first() {
                    keys.extend(t.keys().map(|k| (section.clone(), k.clone())));
                }
            }
            _ => keys.push((String::new(), section.clone())),
        }
    }
    keys.push(("filament".into(), "stall_force".into()));
    keys
}

fn special_float() -> impl Strategy<Value = f64> {
    prop_oneof![
        prop::sample::select(vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            1e-12,
            1e12,
        ]),
        any::<f64>(),
        -1e4f64..1e4,
    ]
}

fn scalar() -> impl Strategy<Value = toml::Value> {
    prop_oneof![
        3 => special_float().prop_map(toml::Value::Float),
        2 => prop_oneof![any::<i64>(), -1000i64..100_000].prop_map(toml::Value::Integer),
        1 => any::<bool>().prop_map(toml::Value::Boolean),
        1 => "[a-z0-9 .\\-]{0,10}".prop_map(toml::Value::String),
        1 => Just(toml::Value::Datetime("1979-05-27T07:32:00Z".parse().unwrap())),
    ]
}

fn value() -> impl Strategy<Value = toml::Value> {
    scalar().prop_recursive(2, 12, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..5).prop_map(toml::Value::Array),
            prop::collection::btree_map("[a-z_]{1,8}", inner, 0..3)
                .prop_map(|m| toml::Value::Table(m.into_iter().collect())),
        ]
    })
}

/// A key: mostly one of the schema, sometimes a made-up one.
fn key(schema: &[(String, String)]) -> impl Strategy<Value = (String, String)> {
    let known = prop::sample::select(schema.to_vec());
    let sections = prop::sample::select(vec![
        "run",
        "medium",
        "solver",
        "piston",
        "lid",
        "filament",
        "filaments",
        "steric",
        "nucleators",
        "output",
        "",
        "unknown",
    ]);
    prop_oneof![
        8 => known,
        1 => (sections, "[a-zA-Z_]{1,12}").prop_map(|(s, k)| (s.to_string(), k)),
    ]
}

/// A scene as a TOML tree: some keys with random values.
fn scene_table(schema: Vec<(String, String)>) -> impl Strategy<Value = toml::Table> {
    prop::collection::vec((key(&schema), value()), 0..12).prop_map(|entries| {
        let mut t = toml::Table::new();
        for ((section, k), v) in entries {
            if section.is_empty() {
                t.insert(k, v);
            } else if section == "filaments" {
                let arr = t.entry("filaments").or_insert_with(|| {
                    toml::Value::Array(vec![toml::Value::Table(Default::default())])
                });
                if let toml::Value::Array(a) = arr {
                    if let Some(toml::Value::Table(f)) = a.first_mut() {
                        f.insert(k, v);
                    }
                }
            } else {
                let sec = t
                    .entry(section)
                    .or_insert_with(|| toml::Value::Table(Default::default()));
                if let toml::Value::Table(s) = sec {
                    s.insert(k, v);
                }
            }
        }
        t
    })
}

/// One text edit: (position fraction, bytes deleted, text inserted).
fn edit() -> impl Strategy<Value = (f64, usize, String)> {
    (
        0.0f64..1.0,
        0usize..4,
        "[\\[\\]={}\",.#'\n a-z0-9\\-+]{0,4}",
    )
}

fn mutate(text: &str, edits: &[(f64, usize, String)]) -> String {
    let mut s: Vec<char> = text.chars().collect();
    for (at, del, ins) in edits {
        let i = ((s.len() as f64) * at) as usize;
        let j = (i + del).min(s.len());
        s.splice(i..j, ins.chars());
    }
    s.into_iter().collect()
}

/// An override: a schema or made-up dotted key, `=` (usually) and a value's text.
fn override_arg(schema: Vec<(String, String)>) -> impl Strategy<Value = String> {
    (
        key(&schema),
        prop_oneof![8 => Just("="), 1 => Just(""), 1 => Just("==")],
        prop_oneof![
            value().prop_map(|v| v.to_string()),
            "[a-z0-9.\\[\\]{}= \\-]{0,8}",
        ],
    )
        .prop_map(|((s, k), eq, v)| {
            if s.is_empty() {
                format!("{k}{eq}{v}")
            } else {
                format!("{s}.{k}{eq}{v}")
            }
        })
}

/// The properties every input must satisfy (see the module comment).
fn check(text: &str, sets: &[String]) -> Result<(), TestCaseError> {
    match Scene::from_toml_with_overrides(text, FILE, sets) {
        Ok((scene, warnings)) => {
            let resolved = scene.to_resolved_toml();
            let (back, _) = Scene::from_toml_str(&resolved, "resolved.toml").map_err(|e| {
                TestCaseError::fail(format!("the resolved scene is refused: {e}\n{resolved}"))
            })?;
            let stamped = Scene {
                actinet_version: back.actinet_version.clone(),
                ..scene
            };
            prop_assert_eq!(back, stamped, "resolved scene differs:\n{}", resolved);
            for w in warnings {
                prop_assert!(!w.key.is_empty() && !w.message.is_empty(), "{:?}", w);
            }
        }
        Err(e) => {
            let msg = e.to_string();
            match &e {
                SceneError::Io { file, .. } | SceneError::Parse { file, .. } => {
                    prop_assert!(file == FILE && msg.contains(FILE), "{}", msg);
                }
                SceneError::Invalid { file, key, .. } => {
                    prop_assert!(file == FILE && msg.contains(FILE), "{}", msg);
                    prop_assert!(!key.is_empty() && msg.contains(key.as_str()), "{}", msg);
                }
                SceneError::Override { arg, .. } => {
                    prop_assert!(sets.contains(arg), "{}", msg);
                    prop_assert!(
                        msg.contains("--set") && msg.contains(arg.as_str()),
                        "{}",
                        msg
                    );
                }
            }
            prop_assert!(!msg.contains('\n'), "error is not one line: {:?}", msg);
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    /// Generated trees of schema keys with random values, with random overrides.
    #[test]
    fn generated_scenes(
        t in scene_table(schema_keys()),
        sets in prop::collection::vec(override_arg(schema_keys()), 0..3),
    ) {
        check(&toml::to_string(&t).unwrap_or_default(), &sets)?;
    }

    /// The same, then the text torn by random edits.
    #[test]
    fn mutated_scenes(
        t in scene_table(schema_keys()),
        edits in prop::collection::vec(edit(), 1..6),
    ) {
        let text = mutate(&toml::to_string(&t).unwrap_or_default(), &edits);
        check(&text, &[])?;
    }

    /// A valid scene (the reference one) with random overrides and edits.
    #[test]
    fn the_reference_scene_mutated(
        sets in prop::collection::vec(override_arg(schema_keys()), 0..4),
        edits in prop::collection::vec(edit(), 0..3),
    ) {
        let base = include_str!("../scenes/piston.toml");
        check(&mutate(base, &edits), &sets)?;
    }

    /// Arbitrary text.
    #[test]
    fn garbage(text in "\\PC{0,200}", sets in prop::collection::vec("\\PC{0,20}", 0..2)) {
        check(&text, &sets)?;
    }
}

/// Every input kept in `tests/fuzz_corpus/` passes the same checks.
#[test]
fn the_corpus() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_corpus");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(files.len() >= 10, "corpus too small: {}", files.len());
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let sets: Vec<String> = text
            .lines()
            .filter_map(|l| l.strip_prefix("#set "))
            .map(str::to_string)
            .collect();
        if let Err(e) = check(&text, &sets) {
            panic!("{}: {e}", f.display());
        }
    }
}
