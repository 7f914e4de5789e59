//! Checkpoints through the built binary: a branched network under a lid (nucleators, steric
//! contacts, positions.csv, layers.csv) killed with SIGKILL at seeded-random instants and resumed — also
//! killed again while resuming — ends with outputs byte-identical to a run never interrupted;
//! damaged, foreign and other-scene checkpoints and finished runs are refused with a clear
//! error; a read-only folder and a full disk are errors.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_actinet");

/// A fresh directory under the system temp dir, removed on drop.
struct Scratch(PathBuf);

impl Scratch {
    fn new(tag: &str) -> Scratch {
        let path = std::env::temp_dir().join(format!("actinet-ckpt-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).unwrap();
        Scratch(path)
    }

    fn join(&self, p: &str) -> PathBuf {
        self.0.join(p)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The reference scene shrunk to a 0.2 µm piston for 0.3 s (600 steps, about 1 s of wall
/// time here): nucleators branch, filaments touch (steric) and push the lid.
fn run_args(out: &Path, seed: u64) -> Vec<String> {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/piston.toml");
    let mut a: Vec<String> = vec![
        "run".into(),
        scene.display().to_string(),
        "--out".into(),
        out.display().to_string(),
        "--quiet".into(),
        // not a multiple of the 0.01 s sample interval, so that kills leave rows written after
        // the last checkpoint, which resume must cut away
        "--checkpoint-every".into(),
        "0.025".into(),
    ];
    for s in [
        "piston.radius=0.2".to_string(),
        "run.duration=0.3".to_string(),
        format!("run.seed={seed}"),
        "output.positions=true".to_string(),
        "output.layers=true".to_string(),
    ] {
        a.push("--set".into());
        a.push(s);
    }
    a
}

fn actinet<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("start actinet")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Starts `args`, sends SIGKILL after `after`; None when it was killed, else how it ended.
fn run_until<S: AsRef<std::ffi::OsStr>>(args: &[S], after: Duration) -> Option<ExitStatus> {
    let mut child = Command::new(BIN)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start actinet");
    let start = Instant::now();
    while start.elapsed() < after {
        if let Some(status) = child.try_wait().unwrap() {
            return Some(status);
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    None
}

/// Starts `args`, sends SIGKILL after `after`; true when it was killed (false: it finished,
/// which it must do successfully).
fn kill_after<S: AsRef<std::ffi::OsStr>>(args: &[S], after: Duration) -> bool {
    match run_until(args, after) {
        None => true,
        Some(status) => {
            assert!(status.success(), "run failed before the kill: {status:?}");
            false
        }
    }
}

/// The files that must be identical, with `summary.json` less what depends on the machine
/// (wall clock, memory, threads).
fn outputs(dir: &Path) -> Vec<(String, String)> {
    let read = |n: &str| {
        std::fs::read_to_string(dir.join(n))
            .unwrap_or_else(|e| panic!("{}/{n}: {e}", dir.display()))
    };
    let summary: String = read("summary.json")
        .lines()
        .filter(|l| {
            ![
                "\"wall_time_s\"",
                "\"us_per_vertex_step\"",
                "\"peak_memory_mib\"",
                "\"threads\"",
            ]
            .iter()
            .any(|k| l.contains(k))
        })
        .collect::<Vec<_>>()
        .join("\n");
    vec![
        ("scene.toml".into(), read("scene.toml")),
        ("timeseries.csv".into(), read("timeseries.csv")),
        ("positions.csv".into(), read("positions.csv")),
        ("layers.csv".into(), read("layers.csv")),
        ("summary.json".into(), summary),
    ]
}

fn assert_same_outputs(a: &Path, b: &Path, what: &str) {
    for ((name, x), (_, y)) in outputs(a).into_iter().zip(outputs(b)) {
        assert!(
            x == y,
            "{what}: {name} differs from the uninterrupted run ({} vs {} bytes)",
            x.len(),
            y.len()
        );
    }
}

/// xorshift64*: seeded kill instants, reproducible from run to run.
fn next_uniform(state: &mut u64) -> f64 {
    *state ^= *state >> 12;
    *state ^= *state << 25;
    *state ^= *state >> 27;
    (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
}

/// Resumes `dir` until the run completes, killing the first resume after `second_kill` when
/// given, the last with `threads` when given. A kill that came before the first checkpoint
/// must be reported as such; the run is then started again (what a user would do). A run that
/// was not killed must be refused as completed.
fn finish(
    dir: &Path,
    seed: u64,
    was_killed: bool,
    second_kill: Option<Duration>,
    threads: Option<&str>,
) {
    if !was_killed {
        let o = actinet(&["resume", dir.to_str().unwrap(), "--quiet"]);
        assert!(stderr(&o).contains("already completed"), "{}", stderr(&o));
        return;
    }
    if let Some(after) = second_kill {
        match run_until(&["resume", dir.to_str().unwrap(), "--quiet"], after) {
            Some(status) if status.success() => return, // it finished before its kill
            // killed, or refused because the first kill came before the first checkpoint
            // (a loaded machine): either way the resume below sees what a user would
            _ => {}
        }
    }
    let mut args = vec!["resume", dir.to_str().unwrap(), "--quiet"];
    if let Some(t) = threads {
        args.extend(["--threads", t]);
    }
    let o = actinet(&args);
    let e = stderr(&o);
    if o.status.success() {
        if let Some(t) = threads {
            let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
            let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
            assert_eq!(
                v["threads"].as_u64(),
                t.parse().ok(),
                "resume --threads {t}"
            );
        }
    }
    // done, or killed after summary.json was written (the comparison checks the files)
    if o.status.success() || e.contains("already completed") {
        return;
    }
    assert!(e.contains("no checkpoint.actinet"), "resume failed: {e}");
    let again = actinet(&run_args(dir, seed));
    assert!(again.status.success(), "{}", stderr(&again));
}

#[test]
fn killed_and_resumed_runs_equal_an_uninterrupted_one() {
    let tmp = Scratch::new("kill");
    let seed = 3;
    let reference = tmp.join("reference");
    let started = Instant::now();
    let o = actinet(&run_args(&reference, seed));
    assert!(o.status.success(), "{}", stderr(&o));
    let full = started.elapsed();
    // the scene is what it claims: branched, touching, under the lid
    let summary = std::fs::read_to_string(reference.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert!(v["final_state"]["nucleators_branched"].as_u64().unwrap() > 0);
    assert!(v["counters"]["active_couplings"].as_u64().unwrap() > 0);
    // the lid holds the network: σ_top > 0 in most samples (it fluctuates to 0 at instants)
    let series = std::fs::read_to_string(reference.join("timeseries.csv")).unwrap();
    let column = series
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|h| h == "lid_stress")
        .unwrap();
    let stresses: Vec<f64> = series
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(column).unwrap().parse().unwrap())
        .collect();
    let pushed = stresses.iter().filter(|&&s| s > 0.0).count();
    assert!(
        2 * pushed > stresses.len(),
        "{pushed} of {}",
        stresses.len()
    );

    let mut rng = 0x9E37_79B9_7F4A_7C15u64;
    let mut killed = 0;
    for trial in 0..4 {
        let dir = tmp.join(&format!("trial{trial}"));
        let at = full.mul_f64(0.05 + 0.85 * next_uniform(&mut rng));
        let was_killed = kill_after(&run_args(&dir, seed), at);
        killed += was_killed as u32;
        // trials 1 and 3 are killed a second time, while resuming
        let second = (trial % 2 == 1).then(|| full.mul_f64(0.1 + 0.5 * next_uniform(&mut rng)));
        // trials 2 and 3 finish on two threads (outputs do not depend on threads)
        let threads = (trial >= 2).then_some("2");
        finish(&dir, seed, was_killed, second, threads);
        assert_same_outputs(&reference, &dir, &format!("trial {trial} (kill at {at:?})"));
    }
    assert!(
        killed >= 2,
        "only {killed} of 4 runs were still running at their kill"
    );
}

/// Runs the test scene to completion in `dir` (checkpointing), for the refusal tests.
fn completed_run(dir: &Path, seed: u64) {
    let mut args = run_args(dir, seed);
    let at = args.iter().position(|a| a == "run.duration=0.3").unwrap();
    args[at] = "run.duration=0.05".into();
    let o = actinet(&args);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `actinet resume` fails with one error line containing every `want`.
fn assert_refused(dir: &Path, wants: &[&str]) {
    let o = actinet(&["resume", dir.to_str().unwrap()]);
    let e = stderr(&o);
    assert!(!o.status.success(), "resume of {} succeeded", dir.display());
    assert_eq!(e.lines().count(), 1, "{e}");
    for w in wants {
        assert!(e.contains(w), "error lacks {w:?}: {e}");
    }
}

#[test]
fn bad_checkpoints_and_finished_runs_are_refused() {
    let tmp = Scratch::new("refuse");
    let a = tmp.join("a");
    completed_run(&a, 1);
    assert_refused(&a, &["already completed"]);
    std::fs::remove_file(a.join("summary.json")).unwrap();
    let good = std::fs::read(a.join("checkpoint.actinet")).unwrap();
    let ckpt = a.join("checkpoint.actinet");

    let mut flipped = good.clone();
    let n = flipped.len();
    flipped[n - 20] ^= 0x04;
    std::fs::write(&ckpt, &flipped).unwrap();
    assert_refused(&a, &["checkpoint.actinet", "checksum mismatch"]);

    std::fs::write(&ckpt, &good[..good.len() / 2]).unwrap();
    assert_refused(&a, &["checkpoint.actinet", "truncated"]);

    std::fs::write(&ckpt, b"PK\x03\x04 some zip file").unwrap();
    assert_refused(&a, &["not an actinet checkpoint"]);

    let text = String::from_utf8(good.clone()).unwrap();
    let other = text.replacen(
        &format!("\"actinet_version\":\"{}\"", env!("CARGO_PKG_VERSION")),
        "\"actinet_version\":\"9.9.9\"",
        1,
    );
    std::fs::write(&ckpt, other).unwrap();
    assert_refused(&a, &["written by actinet 9.9.9"]);

    // a checkpoint of another scene (seed 2) dropped into this run folder
    let b = tmp.join("b");
    completed_run(&b, 2);
    std::fs::copy(b.join("checkpoint.actinet"), &ckpt).unwrap();
    assert_refused(&a, &["another scene"]);

    // rows the checkpoint counts are gone from timeseries.csv
    std::fs::write(&ckpt, &good).unwrap();
    std::fs::write(a.join("timeseries.csv"), "time\n").unwrap();
    assert_refused(&a, &["timeseries.csv", "missing"]);

    // `actinet run` into the folder of an unfinished run does not wipe its checkpoint
    let o = actinet(&run_args(&a, 1));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("actinet resume"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&ckpt).unwrap(), good);

    // no checkpoint at all
    std::fs::remove_file(&ckpt).unwrap();
    assert_refused(&a, &["no checkpoint.actinet"]);

    // --checkpoint-every must be positive
    let mut args = run_args(&tmp.join("c"), 1);
    let at = args.iter().position(|x| x == "0.025").unwrap();
    args[at] = "0".into();
    let o = actinet(&args);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--checkpoint-every"), "{}", stderr(&o));
}

/// A folder nothing can be written to: a mode-0555 folder, or sysfs when running as root
/// (root ignores the mode).
fn read_only_folder(tmp: &Scratch) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let ro = tmp.join("read-only");
    std::fs::create_dir_all(&ro).unwrap();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    if std::fs::write(ro.join("probe"), b"x").is_ok() {
        PathBuf::from("/sys")
    } else {
        ro
    }
}

#[cfg(target_os = "linux")]
#[test]
fn write_errors_stop_the_run_with_the_file_named() {
    let tmp = Scratch::new("write");
    let ro = read_only_folder(&tmp);
    let o = actinet(&run_args(&ro, 1));
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("cannot write") && e.contains(ro.to_str().unwrap()),
        "{e}"
    );

    // a full disk: the output files are /dev/full, which refuses every write (ENOSPC)
    for name in ["timeseries.csv", "positions.csv", "layers.csv"] {
        let dir = tmp.join(&format!("full-{name}"));
        std::fs::create_dir_all(&dir).unwrap();
        std::os::unix::fs::symlink("/dev/full", dir.join(name)).unwrap();
        let o = actinet(&run_args(&dir, 1));
        assert!(
            !o.status.success(),
            "{name}: the run succeeded on a full disk"
        );
        let e = stderr(&o);
        assert!(
            e.contains(name) && e.contains("No space left on device"),
            "{name}: {e}"
        );
        assert!(!dir.join("summary.json").exists());
    }
}

/// `--keep-checkpoints` keeps one complete checkpoint per interval beside the rolling one:
/// each decodes to the state of its step, and a run folder made from one of them resumes, on
/// two threads, to the same outputs as the uninterrupted one-thread run, keeping the later
/// checkpoints.
#[test]
fn kept_checkpoints_are_complete_and_each_resumes_to_the_same_run() {
    let tmp = Scratch::new("keep");
    let seed = 5;
    let reference = tmp.join("reference");
    let mut args = run_args(&reference, seed);
    args.push("--keep-checkpoints".into());
    let o = actinet(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let kept = reference.join("checkpoints");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&kept)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    // t = 0, then every 0.025 s (50 steps) before the end at 0.3 s: steps 0, 50, …, 550
    let steps: Vec<u64> = files
        .iter()
        .map(|f| {
            let bytes = std::fs::read(f).unwrap();
            actinet::checkpoint::decode(&bytes, f).unwrap().world.step
        })
        .collect();
    assert_eq!(steps, (0..12).map(|k| 50 * k).collect::<Vec<u64>>());
    for (i, f) in files.iter().enumerate() {
        assert_eq!(
            f.file_name().unwrap().to_str().unwrap(),
            format!("step-{:09}.actinet", steps[i])
        );
    }
    // a later --force run into the same folder starts with no stale copies, and leaves a
    // file of the user's there alone
    std::fs::write(kept.join("step-999999999.actinet"), "stale").unwrap();
    std::fs::write(kept.join("notes.txt"), "mine").unwrap();
    let again = actinet(&[args.clone(), vec!["--force".into()]].concat());
    assert!(again.status.success(), "{}", stderr(&again));
    assert!(!kept.join("step-999999999.actinet").exists());
    assert!(kept.join("notes.txt").exists());
    assert_eq!(std::fs::read_dir(&kept).unwrap().count(), files.len() + 1);
    // resume from a middle one, as from the rolling checkpoint of a killed run
    let partial = tmp.join("from-kept");
    std::fs::create_dir_all(&partial).unwrap();
    let uninterrupted = tmp.join("uninterrupted");
    let o = actinet(&run_args(&uninterrupted, seed));
    assert!(o.status.success(), "{}", stderr(&o));
    let middle = &files[files.len() / 2];
    let state = actinet::checkpoint::decode(&std::fs::read(middle).unwrap(), middle).unwrap();
    std::fs::write(partial.join("scene.toml"), &state.scene_toml).unwrap();
    std::fs::copy(middle, partial.join("checkpoint.actinet")).unwrap();
    for (name, len) in [
        ("timeseries.csv", Some(state.timeseries_bytes)),
        ("positions.csv", state.positions_bytes),
        ("layers.csv", state.layers_bytes),
    ] {
        let bytes = std::fs::read(reference.join(name)).unwrap();
        std::fs::write(partial.join(name), &bytes[..len.unwrap() as usize]).unwrap();
    }
    // on two threads, keeping its own checkpoints from there on
    let p = partial.to_str().unwrap();
    let o = actinet(&[
        "resume",
        p,
        "--quiet",
        "--threads",
        "2",
        "--keep-checkpoints",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_same_outputs(&uninterrupted, &partial, "resumed from a kept checkpoint");
    let summary = std::fs::read_to_string(partial.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert_eq!(v["threads"].as_u64(), Some(2));
    let after: Vec<u64> = std::fs::read_dir(partial.join("checkpoints"))
        .unwrap()
        .map(|e| {
            let f = e.unwrap().path();
            actinet::checkpoint::decode(&std::fs::read(&f).unwrap(), &f)
                .unwrap()
                .world
                .step
        })
        .collect();
    let mut after = after;
    after.sort();
    let from = state.world.step;
    assert_eq!(
        after,
        steps
            .iter()
            .copied()
            .filter(|&s| s > from)
            .collect::<Vec<_>>()
    );
}
