//! Fuzzing of scene parsing, `--set` overrides and validation (proptest over generated TOML):
//! random sections and keys (mostly from the schema, some unknown, some non-ASCII), random
//! values of every TOML type (NaN, ±inf, −0, subnormals, huge integers, strings with multi-byte
//! characters, long strings, dates, arrays, tables), text-level mutations of the generated files
//! (inserted, deleted, duplicated characters), raw bytes spliced in (malformed UTF-8 included)
//! and raw garbage, with random overrides; and the same for sweep files (`[set]`, `[grid]`),
//! planned against the shipped `scenes/piston.toml`. For every input:
//!
//! * nothing panics;
//! * an error is one line naming the file (`fuzz.toml`, `fuzz-sweep.toml`) — and, for a bad
//!   value, the key — or, for a bad override, the `--set` argument; bytes that are not UTF-8
//!   are located by line and column;
//! * an accepted scene resolves (`to_resolved_toml`) to TOML that parses back to the same
//!   scene, and its `actinet check` warnings each name a key.
//!
//! The corpus in `tests/fuzz_corpus/` (inputs worth keeping: each file is a scene, its
//! `#set KEY=VALUE` lines are overrides) goes through the same checks every run.
//!
//! The suite runs 2000 generated cases per property; run it longer with
//! `ACTINET_FUZZ_CASES=1000000 cargo test --release --test fuzz_scene` (`PROPTEST_CASES` is
//! read too when `ACTINET_FUZZ_CASES` is not set).

use actinet::error::SceneError;
use actinet::scene::Scene;
use actinet::sweep::spec::SweepSpec;
use actinet::sweep::SweepError;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

const FILE: &str = "fuzz.toml";
const SWEEP_FILE: &str = "fuzz-sweep.toml";

/// Generated cases per property: `ACTINET_FUZZ_CASES`, else `PROPTEST_CASES`, else 2000.
fn cases() -> u32 {
    ["ACTINET_FUZZ_CASES", "PROPTEST_CASES"]
        .iter()
        .find_map(|v| std::env::var(v).ok()?.parse().ok())
        .unwrap_or(2000)
}

// Generated text mixes in letters of every UTF-8 length: µ σ é (2 bytes), € (3), 😀 (4).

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
        1 => "[a-z0-9 .\\-µσé€😀]{0,10}".prop_map(toml::Value::String),
        // longer than an error message shows (60 characters), cut at any byte
        1 => "[a-zµσ€😀]{55,90}".prop_map(toml::Value::String),
        1 => Just(toml::Value::Datetime("1979-05-27T07:32:00Z".parse().unwrap())),
    ]
}

fn value() -> impl Strategy<Value = toml::Value> {
    scalar().prop_recursive(2, 12, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..5).prop_map(toml::Value::Array),
            prop::collection::btree_map("[a-z_µσ]{1,8}", inner, 0..3)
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
        1 => (sections, "[a-zA-Z_µσé€😀]{1,12}").prop_map(|(s, k)| (s.to_string(), k)),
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
        "[\\[\\]={}\",.#'\n a-z0-9\\-+µσé€😀]{0,4}",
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
            "[a-z0-9.\\[\\]{}= \\-µσé€😀]{0,8}",
            "[a-zµσ€😀]{55,90}",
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

/// Bytes spliced into a text: (position fraction, bytes), malformed UTF-8 among them (lone
/// continuation bytes, cut-short sequences, overlong forms, surrogates, 0xFF).
fn byte_edit() -> impl Strategy<Value = (f64, Vec<u8>)> {
    let piece = prop_oneof![
        any::<u8>().prop_map(|b| vec![b]),
        prop::sample::select(vec![
            vec![0x80],
            vec![0xbf],
            vec![0xc2],
            vec![0xe2, 0x82],
            vec![0xf0, 0x9f, 0x98],
            vec![0xc0, 0xaf],
            vec![0xed, 0xa0, 0x80],
            vec![0xf4, 0x90, 0x80, 0x80],
            vec![0xfe],
            vec![0xff],
            "µ".as_bytes().to_vec(),
            "€".as_bytes().to_vec(),
        ]),
    ];
    (
        0.0f64..1.0,
        prop::collection::vec(piece, 1..4).prop_map(|v| v.concat()),
    )
}

fn splice_bytes(text: &str, edits: &[(f64, Vec<u8>)]) -> Vec<u8> {
    let mut b = text.as_bytes().to_vec();
    for (at, ins) in edits {
        let i = ((b.len() as f64) * at) as usize;
        b.splice(i..i, ins.iter().copied());
    }
    b
}

/// A file's bytes as `Scene::load` reads them: text that is not UTF-8 is refused naming where,
/// the rest goes through [`check`].
fn check_bytes(bytes: Vec<u8>, sets: &[String]) -> Result<(), TestCaseError> {
    let valid = std::str::from_utf8(&bytes).is_ok();
    match actinet::text::utf8_text(bytes) {
        Ok(text) => check(&text, sets),
        Err(reason) => {
            prop_assert!(!valid, "valid UTF-8 refused: {}", reason);
            prop_assert!(
                reason.contains(" at line ") && reason.contains(", column "),
                "{}",
                reason
            );
            prop_assert!(!reason.contains('\n'), "{:?}", reason);
            Ok(())
        }
    }
}

/// A sweep file as a TOML tree: the five top-level keys (each usually present, sometimes with
/// a random value or a made-up key beside them), `[set]` and `[grid]` over schema and made-up
/// dotted keys.
fn sweep_table(schema: Vec<(String, String)>) -> impl Strategy<Value = toml::Table> {
    let dotted =
        || key(&schema).prop_map(|(s, k)| if s.is_empty() { k } else { format!("{s}.{k}") });
    (
        prop_oneof![
            4 => Just(toml::Value::String("piston.toml".into())),
            1 => value(),
        ],
        prop_oneof![4 => (0i64..1000).prop_map(toml::Value::Integer), 1 => value()],
        prop_oneof![4 => (1i64..3).prop_map(toml::Value::Integer), 1 => value()],
        prop::collection::vec((dotted(), value()), 0..3),
        prop::collection::vec(
            (
                dotted(),
                prop_oneof![
                    4 => prop::collection::vec(scalar(), 0..3).prop_map(toml::Value::Array),
                    1 => value(),
                ],
            ),
            0..3,
        ),
        prop::option::of(("[a-zµσ]{1,8}", value())),
    )
        .prop_map(|(scene, seed, replicates, set, grid, extra)| {
            let mut t = toml::Table::new();
            t.insert("scene".into(), scene);
            t.insert("seed".into(), seed);
            t.insert("replicates".into(), replicates);
            t.insert("set".into(), toml::Value::Table(set.into_iter().collect()));
            t.insert(
                "grid".into(),
                toml::Value::Table(grid.into_iter().collect()),
            );
            if let Some((k, v)) = extra {
                t.insert(k, v);
            }
            t
        })
}

/// Errors of a sweep file or of its planning are one line naming the sweep file; a sweep that
/// is accepted and small is planned against the shipped scene, with the same rule.
fn check_sweep(text: &str) -> Result<(), TestCaseError> {
    let scenes = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let checked = match SweepSpec::from_toml_str(text, SWEEP_FILE, &scenes) {
        Ok(spec) => {
            let runs: usize = spec.grid.iter().map(|(_, v)| v.len()).product();
            if spec.replicates.saturating_mul(runs as u64) > 64 {
                return Ok(());
            }
            actinet::sweep::plan::plan(&spec).map(|_| ())
        }
        Err(e) => Err(e),
    };
    if let Err(e) = checked {
        let msg = e.to_string();
        prop_assert!(
            !matches!(e, SweepError::Io { .. }),
            "an I/O error from text: {}",
            msg
        );
        prop_assert!(msg.contains(SWEEP_FILE), "{}", msg);
        prop_assert!(!msg.contains('\n'), "error is not one line: {:?}", msg);
    }
    Ok(())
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

    /// Generated scenes and the reference one with raw bytes spliced in (malformed UTF-8 often).
    #[test]
    fn scenes_with_raw_bytes(
        t in scene_table(schema_keys()),
        reference in any::<bool>(),
        edits in prop::collection::vec(byte_edit(), 1..4),
        sets in prop::collection::vec(override_arg(schema_keys()), 0..2),
    ) {
        let text = if reference {
            include_str!("../scenes/piston.toml").to_string()
        } else {
            toml::to_string(&t).unwrap_or_default()
        };
        check_bytes(splice_bytes(&text, &edits), &sets)?;
    }

    /// Generated sweep files, planned when accepted.
    #[test]
    fn sweep_files(t in sweep_table(schema_keys())) {
        check_sweep(&toml::to_string(&t).unwrap_or_default())?;
    }

    /// The same torn by random edits, or arbitrary text.
    #[test]
    fn sweep_files_mutated(
        t in sweep_table(schema_keys()),
        edits in prop::collection::vec(edit(), 1..6),
        garbage in prop::option::weighted(0.2, "\\PC{0,200}"),
    ) {
        let text = garbage.unwrap_or_else(|| mutate(&toml::to_string(&t).unwrap_or_default(), &edits));
        check_sweep(&text)?;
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
        let bytes = std::fs::read(&f).unwrap();
        let sets: Vec<String> = String::from_utf8_lossy(&bytes)
            .lines()
            .filter_map(|l| l.strip_prefix("#set "))
            .map(str::to_string)
            .collect();
        if let Err(e) = check_bytes(bytes, &sets) {
            panic!("{}: {e}", f.display());
        }
    }
}
