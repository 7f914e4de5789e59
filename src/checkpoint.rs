//! Checkpoints: the complete state of a run, written every `--checkpoint-every` seconds of
//! simulated time into `checkpoint.actinet` of the run folder, from which `actinet resume`
//! continues so that the outputs are byte-identical to an uninterrupted run's.
//!
//! **What is stored**: the [`World`] (positions, filaments, nucleators, lid, clock, every
//! ChaCha stream with its word position, and the couplings' forces of the last step where the
//! next step's solve starts), the counters and last wall stresses of the
//! [`crate::engine::Simulation`], the byte lengths of `timeseries.csv` and `positions.csv` at
//! the checkpoint, the wall time so far, the scene warnings and the resolved scene itself.
//! Everything else the stepper holds is scratch rebuilt within a step.
//!
//! **Format** (`checkpoint.actinet`): a magic line `actinet-checkpoint 1`, a one-line JSON header
//! (`actinet_version`, `scene_hash` = FNV-1a-64 of the resolved scene TOML, `step`,
//! `body_bytes`, `body_fnv1a`), then the body as JSON. serde_json with `float_roundtrip`
//! writes every f64 in shortest round-trip form and reads it back to the same bits; the state
//! is finite by construction (the health stage stops a run before a non-finite value exists).
//! Resume refuses a file with another magic, another crate version, a body of another length
//! (truncated) or checksum (corrupted), or a scene that differs from the run folder's
//! `scene.toml`.
//!
//! **Atomicity**: the file is written to `checkpoint.actinet.tmp`, synced and renamed (see
//! [`crate::output::atomic`]), after the output files have been flushed and synced to the
//! lengths it records; so a kill at any instant leaves either the previous checkpoint or the
//! new one, and the outputs at least as long as it says. Resume cuts them back to those
//! lengths, which removes any rows written after the checkpoint.

use crate::engine::simulation::{Counters, SampleWindow, StepReport};
use crate::error::RunError;
use crate::model::World;
use crate::output::atomic::{temporary_path, write_atomic};
use crate::scene::{Scene, Warning};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// File name of the checkpoint in the run folder.
pub const FILE: &str = "checkpoint.actinet";

/// First line of every checkpoint (magic and format version).
pub const MAGIC: &str = "actinet-checkpoint 1";

/// The state of a run at a checkpoint: what decides everything the run writes afterwards.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunState {
    /// The simulation state (clock, vertices, filaments, nucleators, lid, random streams).
    pub world: World,
    /// Health and cost counters so far (they go into `summary.json`).
    pub counters: Counters,
    /// σ_top and σ_bottom of the last step (the next `timeseries.csv` row may show them).
    pub last: StepReport,
    /// Sums of the sample interval under way (its `timeseries.csv` row is not yet written).
    #[serde(default)]
    pub window: SampleWindow,
    /// Length of `timeseries.csv` at the checkpoint (bytes).
    pub timeseries_bytes: u64,
    /// Length of `positions.csv` at the checkpoint (bytes), when the scene writes it.
    pub positions_bytes: Option<u64>,
    /// Length of `layers.csv` at the checkpoint (bytes), when the scene writes it.
    #[serde(default)]
    pub layers_bytes: Option<u64>,
    /// Wall time of the simulation loop so far, over all processes (s).
    pub wall_time_s: f64,
    /// Warnings about the scene (kept in `summary.json`).
    pub warnings: Vec<Warning>,
    /// Steps between checkpoints.
    pub checkpoint_steps: u64,
    /// The resolved scene, as written to `scene.toml`.
    pub scene_toml: String,
}

#[derive(Debug, Serialize, Deserialize)]
struct Header {
    actinet_version: String,
    scene_hash: String,
    step: u64,
    body_bytes: u64,
    body_fnv1a: String,
}

/// FNV-1a, 64 bits, as 16 hex digits: a checksum against torn or altered bytes (not against
/// an adversary).
pub fn fnv1a_hex(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Steps between checkpoints for `--checkpoint-every seconds` at time step `dt` (at least 1).
pub fn interval_steps(seconds: f64, dt: f64) -> Result<u64, RunError> {
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(RunError::Argument {
            arg: "--checkpoint-every".into(),
            value: seconds.to_string(),
            allowed: "must be a positive number of seconds of simulated time".into(),
        });
    }
    Ok(((seconds / dt).round() as u64).max(1))
}

/// The checkpoint path of a run folder.
pub fn path(dir: &Path) -> PathBuf {
    dir.join(FILE)
}

/// Removes a checkpoint (and a torn temporary one) left in `dir` by an earlier run.
pub fn remove(dir: &Path) -> Result<(), RunError> {
    let p = path(dir);
    for f in [temporary_path(&p), p] {
        match std::fs::remove_file(&f) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(RunError::output(&f, e))
            }
            _ => {}
        }
    }
    Ok(())
}

/// The bytes of a checkpoint of `state`.
pub fn encode(state: &RunState) -> Vec<u8> {
    let body = serde_json::to_vec(state).expect("a finite run state serialises");
    let header = Header {
        actinet_version: crate::VERSION.into(),
        scene_hash: fnv1a_hex(state.scene_toml.as_bytes()),
        step: state.world.step,
        body_bytes: body.len() as u64,
        body_fnv1a: fnv1a_hex(&body),
    };
    let mut out = format!(
        "{MAGIC}\n{}\n",
        serde_json::to_string(&header).expect("header serialises")
    )
    .into_bytes();
    out.extend_from_slice(&body);
    out
}

/// Reads back [`encode`]'s bytes, refusing anything that is not an intact checkpoint of this
/// version; `file` names the checkpoint in errors.
pub fn decode(bytes: &[u8], file: &Path) -> Result<RunState, RunError> {
    let refuse = |reason: String| RunError::Checkpoint {
        path: file.to_path_buf(),
        reason,
    };
    let (magic, rest) = split_line(bytes)
        .ok_or_else(|| refuse("not an actinet checkpoint (no header line)".into()))?;
    if magic != MAGIC.as_bytes() {
        return Err(refuse(format!(
            "not an actinet checkpoint (first line is not `{MAGIC}`)"
        )));
    }
    let (header, body) =
        split_line(rest).ok_or_else(|| refuse("the header is torn (file truncated)".into()))?;
    let header: Header = serde_json::from_slice(header)
        .map_err(|e| refuse(format!("the header is unreadable ({e})")))?;
    if header.actinet_version != crate::VERSION {
        return Err(refuse(format!(
            "it was written by actinet {} and this is actinet {}; resume it with that version",
            header.actinet_version,
            crate::VERSION
        )));
    }
    if body.len() as u64 != header.body_bytes {
        return Err(refuse(format!(
            "the state holds {} bytes but the header says {} (file truncated or appended to)",
            body.len(),
            header.body_bytes
        )));
    }
    let sum = fnv1a_hex(body);
    if sum != header.body_fnv1a {
        return Err(refuse(format!(
            "checksum mismatch (fnv1a {sum}, header says {}): the file is corrupted",
            header.body_fnv1a
        )));
    }
    let state: RunState = serde_json::from_slice(body)
        .map_err(|e| refuse(format!("the state is unreadable ({e})")))?;
    if fnv1a_hex(state.scene_toml.as_bytes()) != header.scene_hash
        || state.world.step != header.step
    {
        return Err(refuse(
            "the header does not match the state it carries".into(),
        ));
    }
    Ok(state)
}

fn split_line(bytes: &[u8]) -> Option<(&[u8], &[u8])> {
    let at = bytes.iter().position(|&b| b == b'\n')?;
    Some((&bytes[..at], &bytes[at + 1..]))
}

/// Writes `state` as the checkpoint of `dir`, atomically; with `keep`, also as
/// `dir/checkpoints/step-NNNNNNNNN.actinet` (one file per checkpoint, never overwritten by a
/// later one: for restarting from an earlier time or measuring a run's cost along its way).
pub fn write(dir: &Path, state: &RunState, keep: bool) -> Result<(), RunError> {
    let bytes = encode(state);
    if keep {
        let kept = kept_dir(dir);
        std::fs::create_dir_all(&kept).map_err(|e| RunError::output(&kept, e))?;
        let file = kept.join(format!("step-{:09}.actinet", state.world.step));
        write_atomic(&file, &bytes)?;
    }
    write_atomic(&path(dir), &bytes)
}

/// The folder of the checkpoints kept by `--keep-checkpoints`.
pub fn kept_dir(dir: &Path) -> PathBuf {
    dir.join("checkpoints")
}

/// Removes the checkpoints an earlier run kept in `dir` (`step-*.actinet` in the kept folder,
/// then the folder if nothing else is in it; anything else there is left alone).
pub fn remove_kept(dir: &Path) -> Result<(), RunError> {
    let kept = kept_dir(dir);
    let entries = match std::fs::read_dir(&kept) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(RunError::output(&kept, e)),
    };
    for entry in entries {
        let path = entry.map_err(|e| RunError::output(&kept, e))?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if name.starts_with("step-") && (name.ends_with(".actinet") || name.ends_with(".tmp")) {
            std::fs::remove_file(&path).map_err(|e| RunError::output(&path, e))?;
        }
    }
    // not empty: something of the user's is in it
    let _ = std::fs::remove_dir(&kept);
    Ok(())
}

/// A refusal to resume `dir`.
pub fn refused(dir: &Path, reason: &str) -> RunError {
    RunError::Checkpoint {
        path: dir.to_path_buf(),
        reason: reason.to_string(),
    }
}

/// Reads the checkpoint of `dir` for `actinet resume`: refuses a run that has finished, a
/// missing, torn, foreign or corrupted checkpoint, and one whose scene is not the folder's
/// `scene.toml`. Returns the scene to continue and the state.
pub fn load_for_resume(dir: &Path) -> Result<(Scene, RunState), RunError> {
    let summary = dir.join("summary.json");
    if let Ok(text) = std::fs::read_to_string(&summary) {
        let status = serde_json::from_str::<serde_json::Value>(&text)
            .ok()
            .and_then(|v| v.get("status").and_then(|s| s.as_str()).map(str::to_string))
            .unwrap_or_else(|| "unreadable".into());
        let reason = if status == "completed" {
            "the run already completed (summary.json says \"completed\"); nothing to resume"
                .to_string()
        } else {
            format!(
                "the run already ended (summary.json says \"{status}\"); resuming would repeat \
                 it: change the scene and start a new run"
            )
        };
        return Err(refused(dir, &reason));
    }
    let file = path(dir);
    let bytes = std::fs::read(&file).map_err(|e| {
        let reason = if e.kind() == std::io::ErrorKind::NotFound {
            format!(
                "no {FILE} (the run had no --checkpoint-every, or was killed before its first \
                 checkpoint): start it again with `actinet run`"
            )
        } else {
            e.to_string()
        };
        refused(dir, &reason)
    })?;
    let state = decode(&bytes, &file)?;
    let scene_file = dir.join("scene.toml");
    let on_disk = std::fs::read(&scene_file).map_err(|e| refused(&scene_file, &e.to_string()))?;
    if on_disk != state.scene_toml.as_bytes() {
        return Err(RunError::Checkpoint {
            path: file,
            reason: format!(
                "it belongs to another scene (scene hash {} but {} hashes to {})",
                fnv1a_hex(state.scene_toml.as_bytes()),
                scene_file.display(),
                fnv1a_hex(&on_disk)
            ),
        });
    }
    let (scene, _) = Scene::from_toml_str(&state.scene_toml, &scene_file.display().to_string())?;
    if state.world.step > scene.steps() {
        return Err(refused(
            &file,
            "its step lies beyond the end of the scene's run.duration",
        ));
    }
    Ok((scene, state))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Simulation;

    fn state_after(steps: u64) -> (Simulation, RunState) {
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/piston.toml"))
                .unwrap();
        let set = ["piston.radius=0.2".to_string(), "run.seed=5".to_string()];
        let (scene, warnings) =
            Scene::from_toml_with_overrides(&text, "piston.toml", &set).unwrap();
        let scene_toml = scene.to_resolved_toml();
        let mut sim = Simulation::new(scene);
        for _ in 0..steps {
            sim.step().unwrap();
        }
        let state = RunState {
            world: sim.world.clone(),
            counters: sim.counters(),
            last: sim.last_report(),
            window: sim.sample_window(),
            timeseries_bytes: 10,
            positions_bytes: None,
            layers_bytes: None,
            wall_time_s: 0.5,
            warnings,
            checkpoint_steps: 7,
            scene_toml,
        };
        (sim, state)
    }

    /// Encoding then decoding the state of a branched network (nucleators, steric contacts,
    /// lid) and continuing from it gives the same world, bit for bit, as never stopping; so
    /// the checkpoint holds everything that decides the future (RNG word positions included).
    #[test]
    fn a_decoded_state_continues_bit_for_bit() {
        let (mut sim, state) = state_after(150);
        let bytes = encode(&state);
        let back = decode(&bytes, Path::new("c")).unwrap();
        let (scene, _) = Scene::from_toml_str(&back.scene_toml, "c").unwrap();
        let unstamped = Scene {
            actinet_version: None,
            ..scene.clone()
        };
        assert_eq!(&unstamped, sim.scene(), "the resolved scene round-trips");
        let mut resumed =
            Simulation::from_state(scene, back.world, back.counters, back.last, back.window);
        assert_eq!(resumed.world.digest(), sim.world.digest());
        for _ in 0..100 {
            sim.step().unwrap();
            resumed.step().unwrap();
            assert_eq!(resumed.observables(), sim.observables());
        }
        assert_eq!(resumed.world.digest(), sim.world.digest());
        assert_eq!(resumed.counters(), sim.counters());
        assert!(sim.world.nucleators.len() > 1 && sim.world.filaments.len() > 5);
    }

    /// Every kind of damage is refused with a reason that says what is wrong.
    #[test]
    fn damaged_checkpoints_are_refused() {
        let (_, state) = state_after(20);
        let good = encode(&state);
        let p = Path::new("run/checkpoint.actinet");
        let err = |b: &[u8]| decode(b, p).unwrap_err().to_string();

        assert!(err(b"hello\nworld").contains("not an actinet checkpoint"));
        assert!(err(b"").contains("not an actinet checkpoint"));
        let truncated = &good[..good.len() - 100];
        assert!(err(truncated).contains("truncated"), "{}", err(truncated));
        let mut flipped = good.clone();
        let at = flipped.len() - 50;
        flipped[at] ^= 0x01;
        assert!(err(&flipped).contains("checksum mismatch"));
        let text = String::from_utf8(good.clone()).unwrap();
        let other = text.replacen(
            &format!("\"actinet_version\":\"{}\"", crate::VERSION),
            "\"actinet_version\":\"0.0.0-other\"",
            1,
        );
        assert!(err(other.as_bytes()).contains("written by actinet 0.0.0-other"));
        assert!(err(&good[..30]).contains("torn"));
        for e in [err(truncated), err(&flipped)] {
            assert!(e.contains("run/checkpoint.actinet"), "{e}");
        }
    }
}
