//! The sweep file (`docs/sweep.md`): a base scene, a master seed, a replicate count, fixed
//! overrides (`[set]`) and lists of values per scene key (`[grid]`), with strict validation.

use super::SweepError;
use crate::error::SceneError;
use crate::text::{closest, shown_value};
use std::path::{Path, PathBuf};

/// Most replicates per grid point (a typo guard, not a physical limit).
pub const MAX_REPLICATES: u64 = 1_000_000;

/// A parsed and checked sweep file. Keys of `set` and `grid` are dotted scene keys, sorted.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpec {
    /// The sweep file, as given (names it in errors).
    pub file: String,
    /// The base scene, resolved relative to the sweep file's folder.
    pub scene: PathBuf,
    /// Master seed from which every run's `run.seed` is derived.
    pub seed: u64,
    /// Runs per grid point, each with its own seed.
    pub replicates: u64,
    /// Fixed overrides applied to every run, sorted by key.
    pub set: Vec<(String, toml::Value)>,
    /// Swept keys with their values (in file order), sorted by key.
    pub grid: Vec<(String, Vec<toml::Value>)>,
}

const TOP_KEYS: [&str; 5] = ["scene", "seed", "replicates", "set", "grid"];

impl SweepSpec {
    /// Reads and checks a sweep file.
    pub fn load(path: &Path) -> Result<SweepSpec, SweepError> {
        let file = path.display().to_string();
        let text = crate::text::read_text(path).map_err(|reason| SweepError::Io {
            path: file.clone(),
            reason: format!("cannot read the sweep file: {reason}"),
        })?;
        let base = path.parent().unwrap_or(Path::new(""));
        Self::from_toml_str(&text, &file, base)
    }

    /// Parses and checks sweep TOML text; `file` names it in errors and `base` is the folder
    /// the `scene` path is relative to.
    pub fn from_toml_str(text: &str, file: &str, base: &Path) -> Result<SweepSpec, SweepError> {
        let fail = |key: &str, value: String, allowed: String| {
            SweepError::File(SceneError::Invalid {
                file: file.to_string(),
                key: key.to_string(),
                value,
                allowed,
            })
        };
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            SweepError::File(SceneError::Parse {
                file: file.to_string(),
                message: crate::scene::one_line(&e.to_string()),
            })
        })?;
        for (k, v) in &table {
            if !TOP_KEYS.contains(&k.as_str()) {
                return Err(fail(
                    k,
                    shown_value(v),
                    format!(
                        "unknown key; {}the keys of a sweep file are: {}",
                        closest(k, &TOP_KEYS)
                            .map(|c| format!("did you mean {c}? "))
                            .unwrap_or_default(),
                        TOP_KEYS.join(", ")
                    ),
                ));
            }
        }
        let scene = match table.get("scene") {
            Some(toml::Value::String(s)) if !s.trim().is_empty() => base.join(s.trim()),
            Some(v) => {
                return Err(fail(
                    "scene",
                    shown_value(v),
                    "must be a non-empty string: the scene file, relative to the sweep file".into(),
                ))
            }
            None => {
                return Err(fail(
                    "scene",
                    "(missing)".into(),
                    "required: the scene file, relative to the sweep file".into(),
                ))
            }
        };
        let seed = match table.get("seed") {
            Some(toml::Value::Integer(i)) if *i >= 0 => *i as u64,
            Some(toml::Value::String(s)) if s.trim().parse::<u64>().is_ok() => {
                s.trim().parse::<u64>().unwrap_or_default()
            }
            Some(v) => {
                return Err(fail(
                    "seed",
                    shown_value(v),
                    "must be an integer 0 ..= 18446744073709551615 (a string of digits above \
                     2^63 - 1)"
                        .into(),
                ))
            }
            None => {
                return Err(fail(
                    "seed",
                    "(missing)".into(),
                    "required: the master seed, an integer 0 ..= 18446744073709551615".into(),
                ))
            }
        };
        let replicates = match table.get("replicates") {
            None => 1,
            Some(toml::Value::Integer(i)) if (1..=MAX_REPLICATES as i64).contains(i) => *i as u64,
            Some(v) => {
                return Err(fail(
                    "replicates",
                    shown_value(v),
                    format!("must be an integer in [1, {MAX_REPLICATES}]"),
                ))
            }
        };
        let set = match table.get("set") {
            None => Vec::new(),
            Some(toml::Value::Table(t)) => flatten(t, "", "set", file)?,
            Some(v) => {
                return Err(fail(
                    "set",
                    shown_value(v),
                    "must be a table of fixed overrides: [set] \"lid.stress\" = 100".into(),
                ))
            }
        };
        let grid_flat = match table.get("grid") {
            None => Vec::new(),
            Some(toml::Value::Table(t)) => flatten(t, "", "grid", file)?,
            Some(v) => {
                return Err(fail(
                    "grid",
                    shown_value(v),
                    "must be a table of lists: [grid] \"lid.stress\" = [100, 1000]".into(),
                ))
            }
        };
        let mut grid = Vec::new();
        for (key, v) in grid_flat {
            let gkey = format!("grid.\"{key}\"");
            let toml::Value::Array(values) = v else {
                return Err(fail(
                    &gkey,
                    shown_value(&v),
                    "must be a non-empty list of values, e.g. [100, 1000]".into(),
                ));
            };
            if values.is_empty() {
                return Err(fail(
                    &gkey,
                    "[]".into(),
                    "must be a non-empty list of values, e.g. [100, 1000]".into(),
                ));
            }
            let canon: Vec<String> = values.iter().map(canonical_value).collect();
            for (i, c) in canon.iter().enumerate() {
                if canon[..i].contains(c) {
                    return Err(fail(
                        &gkey,
                        shown_value(&toml::Value::Array(values.clone())),
                        format!("the value {c} appears twice; every value of a list must differ"),
                    ));
                }
            }
            grid.push((key, values));
        }
        for (key, v) in &set {
            if grid.iter().any(|(g, _)| g == key) {
                return Err(fail(
                    &format!("set.\"{key}\""),
                    shown_value(v),
                    "this key is also in [grid]; give it in one of the two tables".into(),
                ));
            }
        }
        let seeded = set
            .iter()
            .map(|(k, v)| (format!("set.\"{k}\""), shown_value(v)))
            .chain(grid.iter().map(|(k, v)| {
                (
                    format!("grid.\"{k}\""),
                    shown_value(&toml::Value::Array(v.clone())),
                )
            }))
            .find(|(k, _)| k.ends_with("\"run.seed\""));
        if let Some((key, value)) = seeded {
            return Err(fail(
                &key,
                value,
                "run.seed is derived for each run from the sweep's `seed`; set `seed` and \
                 `replicates` instead"
                    .into(),
            ));
        }
        Ok(SweepSpec {
            file: file.to_string(),
            scene,
            seed,
            replicates,
            set,
            grid,
        })
    }
}

/// Flattens `[set]` / `[grid]`: quoted dotted keys (`"lid.stress" = …`) and nested tables
/// (`[grid.lid] stress = …`) both give `lid.stress`; the result is sorted by key.
fn flatten(
    t: &toml::Table,
    prefix: &str,
    section: &str,
    file: &str,
) -> Result<Vec<(String, toml::Value)>, SweepError> {
    let mut out = Vec::new();
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        if key.split('.').any(|p| p.trim().is_empty()) {
            return Err(SweepError::File(SceneError::Invalid {
                file: file.to_string(),
                key: format!("{section}.\"{key}\""),
                value: shown_value(v),
                allowed: "malformed dotted key; write scene keys as \"lid.stress\"".into(),
            }));
        }
        match v {
            toml::Value::Table(inner) => out.extend(flatten(inner, &key, section, file)?),
            _ => out.push((key, v.clone())),
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}

/// The canonical text of a value, used in run names, seeds and manifest columns: numbers by
/// their value (`100`, `100.0` and `1e2` are all `100`; `0.25`, `1e-7`, `1e20`, `inf`), strings
/// without quotes, arrays as `[a,b,c]`.
pub fn canonical_value(v: &toml::Value) -> String {
    match v {
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(f) => {
            if f.fract() == 0.0 && f.abs() < 9.007_199_254_740_992e15 {
                format!("{}", *f as i64)
            } else {
                // shortest round-trip digits, exponent form for very small or large values
                format!("{f:?}")
            }
        }
        toml::Value::String(s) => s.clone(),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::Datetime(d) => d.to_string(),
        toml::Value::Array(a) => {
            let items: Vec<String> = a.iter().map(canonical_value).collect();
            format!("[{}]", items.join(","))
        }
        toml::Value::Table(t) => toml::Value::Table(t.clone()).to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<SweepSpec, SweepError> {
        SweepSpec::from_toml_str(text, "s.toml", Path::new("dir"))
    }

    #[test]
    fn reads_keys_and_sorts_the_grid() {
        let s = parse(
            "scene = \"a.toml\"\nseed = 5\nreplicates = 3\n[set]\n\"run.duration\" = 0.1\n\
             [grid]\n\"lid.stress\" = [100, 1000]\n[grid.filament]\nrigidity = [0.04]\n",
        )
        .unwrap();
        assert_eq!(s.scene, Path::new("dir/a.toml"));
        assert_eq!((s.seed, s.replicates), (5, 3));
        assert_eq!(s.set[0].0, "run.duration");
        let keys: Vec<&str> = s.grid.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(keys, ["filament.rigidity", "lid.stress"]);
    }

    #[test]
    fn canonical_numbers_do_not_depend_on_spelling() {
        let v = |t: &str| -> toml::Value {
            format!("v = {t}").parse::<toml::Table>().unwrap()["v"].clone()
        };
        assert_eq!(canonical_value(&v("100")), "100");
        assert_eq!(canonical_value(&v("100.0")), "100");
        assert_eq!(canonical_value(&v("1e2")), "100");
        assert_eq!(canonical_value(&v("0.25")), "0.25");
        assert_eq!(canonical_value(&v("inf")), "inf");
        assert_eq!(canonical_value(&v("1e-7")), "1e-7");
        assert_eq!(canonical_value(&v("1e20")), "1e20");
        assert_eq!(canonical_value(&v("[0, 0.5, 1]")), "[0,0.5,1]");
    }

    #[test]
    fn rejects_bad_files_naming_the_key() {
        let cases = [
            ("seed = 1\n", "scene"),
            ("scene = \"a\"\n", "seed"),
            ("scene = \"a\"\nseed = -1\n", "seed = -1"),
            ("scene = \"a\"\nseed = 1\nreplicates = 0\n", "replicates = 0"),
            ("scene = \"a\"\nseed = 1\nbogus = 2\n", "bogus = 2: unknown key"),
            ("scene = \"a\"\nseed = 1\n[grid]\n\"lid.stress\" = []\n", "grid.\"lid.stress\" = []"),
            ("scene = \"a\"\nseed = 1\n[grid]\n\"lid.stress\" = 5\n", "non-empty list"),
            ("scene = \"a\"\nseed = 1\n[grid]\n\"lid.stress\" = [1, 1.0]\n", "appears twice"),
            ("scene = \"a\"\nseed = 1\n[set]\n\"run.seed\" = 3\n", "run.seed is derived"),
            (
                "scene = \"a\"\nseed = 1\n[set]\n\"lid.stress\" = 3\n[grid]\n\"lid.stress\" = [1]\n",
                "also in [grid]",
            ),
        ];
        for (text, want) in cases {
            let e = parse(text).unwrap_err().to_string();
            assert!(e.starts_with("s.toml: "), "{e}");
            assert!(e.contains(want), "{want:?} not in {e:?}");
        }
    }
}
