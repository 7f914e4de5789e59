//! The runs of a sweep: the Cartesian product of the grid (first key, in sorted order, varies
//! slowest) times the replicates (fastest), each with a stable name, a derived seed and its
//! validated, fully resolved scene.

use super::spec::{canonical_value, SweepSpec};
use super::SweepError;
use crate::error::SceneError;
use crate::scene::Scene;

/// One planned run.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedRun {
    /// Folder name under `runs/`, e.g. `lid.stress=100_rep2` (stable when the grid grows).
    pub name: String,
    /// `run.seed` of this run, derived from the master seed, its grid values and replicate.
    pub seed: u64,
    /// Replicate index, 0-based.
    pub replicate: u64,
    /// The swept keys with the canonical text of this run's values, in grid order.
    pub params: Vec<(String, String)>,
    /// The run's fully resolved scene (what the run writes as `scene.toml`).
    pub resolved: String,
}

/// Derives a run's seed: SplitMix64 of the master seed combined with the FNV-1a hash of the
/// canonical `key=value` lines of its grid point and its replicate index. It depends on the
/// run's parameters only, not on its position in the sweep, so adding a grid value or a
/// replicate leaves every other run's seed unchanged.
pub fn derive_seed(master: u64, params: &[(String, String)], replicate: u64) -> u64 {
    let mut text = String::new();
    for (k, v) in params {
        text.push_str(&format!("{k}={v}\n"));
    }
    text.push_str(&format!("replicate={replicate}\n"));
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    let mut state = master;
    let a = crate::rng::splitmix64(&mut state);
    let mut state = a ^ h;
    crate::rng::splitmix64(&mut state)
}

/// Folder name of a run: `key=value` pairs joined by `_`, then `rep<i>`; characters other
/// than letters, digits and `._+-=` become `-`.
pub fn run_name(params: &[(String, String)], replicate: u64) -> String {
    let mut parts: Vec<String> = params.iter().map(|(k, v)| format!("{k}={v}")).collect();
    parts.push(format!("rep{replicate}"));
    parts
        .join("_")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._+-=".contains(c) {
                c
            } else {
                '-'
            }
        })
        .collect()
}

/// Expands and validates every run of `spec` against its base scene, before anything runs.
/// Each grid point is checked with the scene's own validation (`--set` semantics), so an
/// unknown key or a value out of range is an error naming the sweep file, the key and the
/// value. `run.threads` is set to 1 unless the sweep sets or sweeps it.
pub fn plan(spec: &SweepSpec) -> Result<Vec<PlannedRun>, SweepError> {
    let scene_file = spec.scene.display().to_string();
    let text = crate::text::read_text(&spec.scene).map_err(|e| {
        SweepError::File(SceneError::Invalid {
            file: spec.file.clone(),
            key: "scene".into(),
            value: format!("\"{scene_file}\""),
            allowed: format!("cannot read the scene: {e}"),
        })
    })?;
    let user_threads = spec
        .set
        .iter()
        .map(|(k, _)| k)
        .chain(spec.grid.iter().map(|(k, _)| k))
        .any(|k| k == "run.threads");
    let mut fixed: Vec<String> = spec.set.iter().map(|(k, v)| format!("{k}={v}")).collect();
    if !user_threads {
        fixed.push("run.threads=1".into());
    }
    // the base scene with the fixed overrides alone must be valid
    Scene::from_toml_with_overrides(&text, &scene_file, &fixed).map_err(|e| SweepError::Point {
        file: spec.file.clone(),
        point: "the scene with the [set] overrides".into(),
        error: e.to_string(),
    })?;
    let mut runs = Vec::new();
    let counts: Vec<usize> = spec.grid.iter().map(|(_, v)| v.len()).collect();
    let points: usize = counts.iter().product();
    for p in 0..points {
        // mixed-radix digits of p, the last grid key fastest
        let mut rest = p;
        let mut choice = vec![0; counts.len()];
        for (i, n) in counts.iter().enumerate().rev() {
            choice[i] = rest % n;
            rest /= n;
        }
        let values: Vec<(&String, &toml::Value)> = spec
            .grid
            .iter()
            .zip(&choice)
            .map(|((k, vs), &c)| (k, &vs[c]))
            .collect();
        let params: Vec<(String, String)> = values
            .iter()
            .map(|(k, v)| ((*k).clone(), canonical_value(v)))
            .collect();
        let mut overrides = fixed.clone();
        overrides.extend(values.iter().map(|(k, v)| format!("{k}={v}")));
        let point = if params.is_empty() {
            "(no grid)".to_string()
        } else {
            params
                .iter()
                .map(|(k, v)| format!("\"{k}\" = {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let (base, _) =
            Scene::from_toml_with_overrides(&text, &scene_file, &overrides).map_err(|e| {
                SweepError::Point {
                    file: spec.file.clone(),
                    point: format!("[grid] {point}"),
                    error: e.to_string(),
                }
            })?;
        for replicate in 0..spec.replicates {
            let seed = derive_seed(spec.seed, &params, replicate);
            let mut scene = base.clone();
            scene.run.seed = crate::scene::Seed(seed);
            runs.push(PlannedRun {
                name: run_name(&params, replicate),
                seed,
                replicate,
                params: params.clone(),
                resolved: scene.to_resolved_toml(),
            });
        }
    }
    let mut names: Vec<&str> = runs.iter().map(|r| r.name.as_str()).collect();
    names.sort_unstable();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        return Err(SweepError::File(SceneError::Invalid {
            file: spec.file.clone(),
            key: "grid".into(),
            value: w[0].to_string(),
            allowed: "two grid points give the same run folder name once characters outside \
                      letters, digits and ._+-= are replaced; make the values differ in those"
                .into(),
        }));
    }
    Ok(runs)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(kv: &[(&str, &str)]) -> Vec<(String, String)> {
        kv.iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    }

    #[test]
    fn seeds_depend_on_parameters_not_position() {
        let a = derive_seed(1, &p(&[("lid.stress", "100")]), 0);
        assert_eq!(a, derive_seed(1, &p(&[("lid.stress", "100")]), 0));
        assert_ne!(a, derive_seed(1, &p(&[("lid.stress", "100")]), 1));
        assert_ne!(a, derive_seed(1, &p(&[("lid.stress", "1000")]), 0));
        assert_ne!(a, derive_seed(2, &p(&[("lid.stress", "100")]), 0));
        assert_ne!(a, derive_seed(1, &p(&[("lid.attenuation", "100")]), 0));
    }

    #[test]
    fn names_are_readable_and_sanitised() {
        assert_eq!(
            run_name(&p(&[("lid.stress", "100"), ("run.dt", "0.001")]), 2),
            "lid.stress=100_run.dt=0.001_rep2"
        );
        assert_eq!(run_name(&[], 0), "rep0");
        assert_eq!(
            run_name(&p(&[("a.b", "[0,0.5]"), ("c", "x y/z")]), 1),
            "a.b=-0-0.5-_c=x-y-z_rep1"
        );
    }
}
