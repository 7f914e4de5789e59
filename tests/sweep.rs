//! `actinet sweep` through the built binary: validation of the sweep file before anything
//! runs, the manifest, seeds that depend on a run's parameters only, results independent of
//! `--jobs`, resume, failed runs, a run reproduced alone from its scene.toml, and the SLURM
//! path (`--slurm`, `sweep-task`, `--collect`) driven by hand.

mod sweep_common;

use std::path::Path;
use sweep_common::*;

/// A sweep folder with the tiny sweep run in it.
fn setup(tag: &str, sweep: &str) -> TempDir {
    let dir = TempDir::new(tag);
    dir.write("scene.toml", SCENE);
    dir.write("sweep.toml", sweep);
    dir
}

fn run_sweep(dir: &TempDir, out: &str, extra: &[&str]) -> std::process::Output {
    let sweep = dir.join("sweep.toml");
    let out = dir.join(out);
    let mut args = vec!["sweep", s(&sweep), "--out", s(&out)];
    args.extend_from_slice(extra);
    actinet(&args)
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn bad_sweep_files_fail_before_anything_runs_naming_file_key_and_value() {
    let dir = TempDir::new("errors");
    dir.write("scene.toml", SCENE);
    let head = "scene = \"scene.toml\"\nseed = 7\n";
    let cases: [(&str, &[&str]); 8] = [
        (
            "scene = \"scene.toml\"\nseed = 7\nreplicate = 2\n",
            &["replicate = 2", "unknown key; did you mean replicates?"],
        ),
        (
            "scene = \"scene.toml\"\nseed = 7\nreplicates = 0\n",
            &["replicates = 0", "[1, 1000000]"],
        ),
        (
            "scene = \"scene.toml\"\nseed = \"x\"\n",
            &["seed = \"x\"", "integer"],
        ),
        (
            "scene = \"nothere.toml\"\nseed = 1\n",
            &["scene = ", "nothere.toml", "cannot read"],
        ),
        (
            &format!("{head}[grid]\n\"lid.stres\" = [1, 2]\n"),
            &["lid.stres", "unknown key", "stress"],
        ),
        (
            &format!("{head}[grid]\n\"lid.stress\" = [1, -5]\n"),
            &["\"lid.stress\" = -5", "lid.stress = -5", "must lie in"],
        ),
        (
            &format!("{head}[grid]\n\"lid.stress\" = []\n"),
            &["grid.\"lid.stress\" = []", "non-empty list"],
        ),
        (
            &format!("{head}[set]\n\"run.dt\" = \"fast\"\n"),
            &["run.dt", "\"fast\"", "must be a number"],
        ),
    ];
    for (i, (text, wants)) in cases.iter().enumerate() {
        let name = format!("bad{i}.toml");
        let path = dir.write(&name, text);
        let out = dir.join(&format!("out{i}"));
        let o = actinet(&["sweep", s(&path), "--out", s(&out)]);
        assert!(!o.status.success(), "{}", describe(&o));
        let err = stderr(&o);
        let lines: Vec<&str> = err.lines().collect();
        assert_eq!(lines.len(), 1, "not one line: {err}");
        assert!(lines[0].starts_with("actinet: error: "), "{err}");
        assert!(lines[0].contains(&name), "file not named in {err}");
        for w in *wants {
            assert!(lines[0].contains(w), "{w:?} missing in {err}");
        }
        assert!(!out.exists(), "case {i} wrote {}", out.display());
    }
    // --dry-run validates the same way and writes nothing either
    let path = dir.join("bad5.toml");
    let o = actinet(&["sweep", s(&path), "--out", s(&dir.join("o")), "--dry-run"]);
    assert!(!o.status.success() && stderr(&o).contains("lid.stress = -5"));
}

#[test]
fn local_sweep_writes_the_manifest_with_parameter_seeds_and_reproducible_runs() {
    let dir = setup("local", SWEEP);
    let o = run_sweep(&dir, "a", &["--jobs", "2"]);
    assert_success(&o);
    assert!(
        stderr(&o).contains("4 runs: 4 completed, 0 failed"),
        "{}",
        describe(&o)
    );
    let (header, rows) = read_csv(&dir.join("a/manifest.csv"));
    assert_eq!(
        header,
        [
            "run",
            "seed",
            "status",
            "lid.stress",
            "simulated_time",
            "final_height",
            "final_filaments",
            "final_density",
            "mean_velocity",
            "error"
        ]
    );
    let names: Vec<&str> = rows.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(
        names,
        [
            "lid.stress=1_rep0",
            "lid.stress=1_rep1",
            "lid.stress=20_rep0",
            "lid.stress=20_rep1"
        ]
    );
    let mut seeds: Vec<u64> = rows.iter().map(|r| r[1].parse().unwrap()).collect();
    for r in &rows {
        assert_eq!(r[2], "completed");
        let run = dir.join("a/runs").join(&r[0]);
        // the run's own files agree with its row
        let (scene, _) = actinet::scene::Scene::load(&run.join("scene.toml"), &[]).unwrap();
        assert_eq!(scene.run.seed.0.to_string(), r[1]);
        assert_eq!(scene.lid.as_ref().unwrap().stress.to_string(), r[3]);
        assert_eq!(scene.run.threads, 1);
        assert_eq!(scene.run.sample_interval, 0.02, "[set] applied");
        let summary = summary_sans_wall(&run.join("summary.json"));
        assert_eq!(summary["final_state"]["height"].to_string(), r[5]);
        let (_, series) = read_csv(&run.join("timeseries.csv"));
        assert_eq!(series.len(), 26, "0.5 s sampled every 0.02 s, plus t = 0");
        let (h0, h1): (f64, f64) = (series[0][1].parse().unwrap(), r[5].parse().unwrap());
        let v: f64 = r[8].parse().unwrap();
        assert!((v - (h1 - h0) / 0.5).abs() < 1e-12, "mean velocity {v}");
    }
    // the lid rises more slowly under 20 Pa than under 1 Pa (both replicates)
    let v = |i: usize| rows[i][8].parse::<f64>().unwrap();
    assert!(v(0) > v(2) && v(0) > v(3) && v(1) > v(2) && v(1) > v(3));
    seeds.sort_unstable();
    seeds.dedup();
    assert_eq!(seeds.len(), 4, "every run has its own seed");

    // a run's scene.toml alone reproduces it bit for bit
    let run = dir.join("a/runs/lid.stress=20_rep1");
    let again = dir.join("again");
    assert_success(&actinet(&[
        "run",
        s(&run.join("scene.toml")),
        "--out",
        s(&again),
        "--quiet",
    ]));
    assert_same_run(&run, &again);

    // adding a stress (first in the list) and a replicate changes no existing run's seed
    let bigger = SWEEP
        .replace("[1, 20]", "[5, 1, 20]")
        .replace("replicates = 2", "replicates = 3");
    dir.write("sweep.toml", &bigger);
    let o = run_sweep(&dir, "b", &["--dry-run"]);
    assert_success(&o);
    assert!(!dir.join("b").exists(), "--dry-run wrote nothing");
    let listed: Vec<(String, String)> = String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            (f[1].to_string(), f[2].to_string())
        })
        .collect();
    assert_eq!(listed.len(), 9);
    assert_eq!(listed[0].0, "lid.stress=5_rep0");
    for r in &rows {
        let same = listed.iter().find(|(n, _)| *n == r[0]).unwrap();
        assert_eq!(same.1, r[1], "seed of {} changed", r[0]);
    }
}

#[test]
fn results_do_not_depend_on_jobs_and_resume_redoes_only_unfinished_runs() {
    let dir = setup("jobs", SWEEP);
    assert_success(&run_sweep(&dir, "one", &["--jobs", "1"]));
    assert_success(&run_sweep(&dir, "two", &["--jobs", "2"]));
    assert_same_sweep(&dir.join("one"), &dir.join("two"));

    // interrupt one run (no summary.json, a truncated series and a stray file) and make a
    // second one stale (its scene is not the planned one)
    let runs = dir.join("two/runs");
    let cut = runs.join("lid.stress=1_rep1");
    std::fs::remove_file(cut.join("summary.json")).unwrap();
    std::fs::write(cut.join("timeseries.csv"), "time,height\n0,").unwrap();
    std::fs::write(cut.join("stray.txt"), "left by the interrupted run").unwrap();
    let stale = runs.join("lid.stress=20_rep0");
    let scene = std::fs::read_to_string(stale.join("scene.toml")).unwrap();
    std::fs::write(
        stale.join("scene.toml"),
        scene.replace("stress = 20", "stress = 21"),
    )
    .unwrap();
    let mtime = |run: &str| {
        std::fs::metadata(runs.join(run).join("summary.json"))
            .unwrap()
            .modified()
            .unwrap()
    };
    let kept = ["lid.stress=1_rep0", "lid.stress=20_rep1"];
    let before: Vec<_> = kept.iter().map(|r| mtime(r)).collect();

    // --collect runs nothing and reports what is left
    let o = run_sweep(&dir, "two", &["--collect"]);
    assert!(!o.status.success(), "{}", describe(&o));
    assert!(
        stderr(&o).contains("4 runs: 2 completed"),
        "{}",
        describe(&o)
    );
    let (_, rows) = read_csv(&dir.join("two/manifest.csv"));
    let status: Vec<&str> = rows.iter().map(|r| r[2].as_str()).collect();
    assert_eq!(status, ["completed", "incomplete", "stale", "completed"]);

    let o = run_sweep(&dir, "two", &["--jobs", "2"]);
    assert_success(&o);
    let err = stderr(&o);
    assert!(
        err.contains("4 runs: 4 completed (2 already done)"),
        "{err}"
    );
    let ran: Vec<&str> = err.lines().filter(|l| l.contains("/2] ")).collect();
    assert_eq!(ran.len(), 2, "{err}");
    assert!(
        ran.iter()
            .any(|l| l.contains("lid.stress=1_rep1: completed")),
        "{err}"
    );
    assert!(
        ran.iter()
            .any(|l| l.contains("lid.stress=20_rep0: completed")),
        "{err}"
    );
    let after: Vec<_> = kept.iter().map(|r| mtime(r)).collect();
    assert_eq!(before, after, "completed runs were not touched");
    assert!(
        !cut.join("stray.txt").exists(),
        "the interrupted run was redone from scratch"
    );
    assert_same_sweep(&dir.join("one"), &dir.join("two"));
}

/// The failure scene: one filament at z = 5 µm, above the lid unless the piston is 6 µm
/// high; outside, the stiff wall throws it back in one step and the run is unstable.
const UNSTABLE: &str = "\
[run]\ndt = 0.01\nduration = 0.1\nsample_interval = 0.01\n\
[piston]\nradius = 0.5\ninitial_height = 0.1\nconfine_stiffness = 1e6\n\
[filament]\nmax_length = inf\n\
[[filaments]]\nminus_end = [0, 0, 5]\ndirection = [1, 0, 0]\nlength = 0.1\n";

#[test]
fn a_failed_run_is_recorded_and_the_others_complete() {
    let dir = TempDir::new("failed");
    dir.write("scene.toml", UNSTABLE);
    let sweep = dir.write(
        "sweep.toml",
        "scene = \"scene.toml\"\nseed = 3\n[grid]\n\"piston.initial_height\" = [0.1, 6]\n",
    );
    let out = dir.join("out");
    let o = actinet(&["sweep", s(&sweep), "--out", s(&out), "--jobs", "2"]);
    assert!(!o.status.success(), "{}", describe(&o));
    let err = stderr(&o);
    let last = err.lines().last().unwrap();
    assert!(
        last.starts_with("actinet: error: 2 runs: 1 completed, 1 failed"),
        "{err}"
    );
    assert!(
        err.contains("piston.initial_height=0.1_rep0: failed: numerically unstable"),
        "{err}"
    );
    let (header, rows) = read_csv(&out.join("manifest.csv"));
    let (st, er) = (column(&header, "status"), column(&header, "error"));
    assert_eq!(rows[0][st], "failed");
    assert!(
        rows[0][er].contains("numerically unstable at t = 0 s"),
        "{:?}",
        rows[0]
    );
    assert_eq!(
        rows[0][column(&header, "final_height")],
        "",
        "no results for a failed run"
    );
    assert_eq!(rows[1][st], "completed");
    assert_eq!(rows[1][er], "");
    let summary = summary_sans_wall(&out.join("runs/piston.initial_height=0.1_rep0/summary.json"));
    assert_eq!(summary["status"], "failed");
}

#[test]
fn the_slurm_path_driven_by_hand_equals_the_local_sweep() {
    let dir = setup("slurm-by-hand", SWEEP);
    let o = run_sweep(
        &dir,
        "slurm",
        &[
            "--slurm",
            "--slurm-time",
            "00:10:00",
            "--slurm-max-running",
            "2",
        ],
    );
    assert_success(&o);
    let out = dir.join("slurm");
    let (_, rows) = read_csv(&out.join("manifest.csv"));
    assert_eq!(rows.len(), 4);
    assert!(rows.iter().all(|r| r[2] == "pending"), "{rows:?}");
    let script = std::fs::read_to_string(out.join("sweep.sbatch")).unwrap();
    let abs = std::path::absolute(&out).unwrap();
    for want in [
        "#SBATCH --array=0-3%2\n".to_string(),
        "#SBATCH --time=00:10:00\n".into(),
        "#SBATCH --mem=2G\n".into(),
        format!("#SBATCH --output={}/slurm/%A_%a.out\n", abs.display()),
        format!(
            "sweep-task {} --index \"$SLURM_ARRAY_TASK_ID\"\n",
            abs.display()
        ),
    ] {
        assert!(script.contains(&want), "{want:?} missing in\n{script}");
    }
    assert!(
        out.join("slurm").is_dir(),
        "the log folder exists before submission"
    );
    // the tasks, in an order of their own; each writes only its own run folder
    for i in [3, 0, 2, 1] {
        let o = actinet(&["sweep-task", s(&out), "--index", &i.to_string()]);
        assert_success(&o);
        assert_eq!(
            read_csv(&out.join("manifest.csv")).1,
            rows,
            "a task rewrote the manifest"
        );
    }
    let o = actinet(&["sweep-task", s(&out), "--index", "4"]);
    assert!(!o.status.success() && stderr(&o).contains("--index = 4: must lie in [0, 3]"));
    assert_success(&run_sweep(&dir, "slurm", &["--collect"]));
    assert_success(&run_sweep(&dir, "local", &[]));
    assert_same_sweep(&dir.join("local"), &out);
}

#[test]
fn sweep_flags_are_checked() {
    let dir = setup("flags", SWEEP);
    let o = run_sweep(&dir, "x", &["--jobs", "0"]);
    assert!(
        !o.status.success() && stderr(&o).contains("--jobs = 0"),
        "{}",
        describe(&o)
    );
    let o = run_sweep(&dir, "x", &["--slurm", "--slurm-mem", "lots"]);
    assert!(
        !o.status.success() && stderr(&o).contains("--slurm-mem = lots"),
        "{}",
        describe(&o)
    );
    assert!(!Path::new(&dir.join("x")).exists());
}

#[test]
fn shipped_sweep_files_are_valid() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let o = actinet(&["sweep", s(&path), "--out", "/nonexistent", "--dry-run"]);
            assert_success(&o);
            n += 1;
        }
    }
    assert!(n > 0, "no sweep files in {}", dir.display());
}
