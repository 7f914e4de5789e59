//! The command line of docs/scene.md, through the built binary: `actinet run` writes every file
//! with every column, `--set` is applied, bad input fails with one line naming the key,
//! `actinet check` prints the resolved scene, an existing run is not overwritten without
//! `--force`, and nothing is drawn on a stderr that is not a terminal.

use actinet::scene::Scene;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

const BIN: &str = env!("CARGO_BIN_EXE_actinet");

/// The columns docs/scene.md requires in timeseries.csv (any order, more allowed).
const SCENE_MD_COLUMNS: [&str; 12] = [
    "time",
    "height",
    "filaments",
    "polymer_length",
    "mean_length",
    "density",
    "lid_stress",
    "bottom_stress",
    "drag",
    "nucleators_free",
    "nucleators_bound",
    "nucleators_branched",
];

/// A fresh directory under the system temp dir, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let path =
            std::env::temp_dir().join(format!("actinet-cli-{tag}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).unwrap();
        TempDir(path)
    }

    fn join(&self, p: &str) -> PathBuf {
        self.0.join(p)
    }

    fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn piston_toml() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/piston.toml")
}

/// Runs the binary with stdout and stderr captured (so stderr is not a terminal).
fn actinet(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("cannot start the actinet binary")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8(bytes.to_vec()).expect("output is UTF-8")
}

fn describe(out: &Output) -> String {
    format!(
        "status {:?}\n--- stdout\n{}\n--- stderr\n{}",
        out.status,
        text(&out.stdout),
        text(&out.stderr)
    )
}

fn assert_success(out: &Output) {
    assert!(out.status.success(), "expected success: {}", describe(out));
}

/// Non-zero exit with exactly one line on stderr containing every `want`.
fn assert_one_line_error(out: &Output, wants: &[&str]) -> String {
    assert!(!out.status.success(), "expected failure: {}", describe(out));
    let err = text(&out.stderr);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "stderr is not one line: {err:?}");
    for want in wants {
        assert!(lines[0].contains(want), "stderr lacks {want:?}: {err:?}");
    }
    lines[0].to_string()
}

/// Header and data rows of a CSV file.
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let body = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let mut lines = body.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(
            r.len(),
            header.len(),
            "{} row {}: {r:?}",
            path.display(),
            i + 1
        );
    }
    (header, rows)
}

fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

#[test]
fn run_writes_every_file_of_scene_md() {
    let tmp = TempDir::new("files");
    let out_dir = tmp.join("run");
    let piston = piston_toml();
    let out = actinet(&[
        "run",
        piston.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--set",
        "run.duration=0.05",
        "--set",
        "output.positions=true",
        "--quiet",
    ]);
    assert_success(&out);
    assert_eq!(
        text(&out.stderr),
        "",
        "a successful --quiet run prints nothing on stderr"
    );
    for f in [
        "scene.toml",
        "timeseries.csv",
        "summary.json",
        "positions.csv",
    ] {
        assert!(out_dir.join(f).is_file(), "{f} not written");
    }

    // timeseries.csv: every column of docs/scene.md, one row per sample, t = 0 to duration
    let (header, rows) = csv(&out_dir.join("timeseries.csv"));
    for c in SCENE_MD_COLUMNS {
        assert!(
            header.iter().any(|h| h == c),
            "timeseries.csv lacks column {c}: {header:?}"
        );
    }
    let samples = (0.05f64 / 0.01).round() as usize + 1;
    assert_eq!(rows.len(), samples, "rows = duration/sample_interval + 1");
    let t = column(&header, "time");
    let times: Vec<f64> = rows.iter().map(|r| r[t].parse().unwrap()).collect();
    assert_eq!(times[0], 0.0);
    for (k, &time) in times.iter().enumerate() {
        assert!(
            (time - 0.01 * k as f64).abs() < 1e-12,
            "row {k}: time {time}"
        );
    }
    let n = column(&header, "filaments");
    let branched = column(&header, "nucleators_branched");
    for r in &rows {
        for cell in r {
            let x: f64 = cell
                .parse()
                .unwrap_or_else(|_| panic!("not a number: {cell:?}"));
            assert!(x.is_finite(), "non-finite value in {r:?}");
        }
        // no filament is removed at infinite stall force: N = N0 + N_AA (REFERENCE §2g)
        let (nf, naa): (u64, u64) = (r[n].parse().unwrap(), r[branched].parse().unwrap());
        assert_eq!(nf, 5 + naa, "N = 5 + N_AA: {r:?}");
    }
    assert_eq!(rows[0][n], "5", "piston.toml starts with 5 filaments");
    let filaments_at: Vec<usize> = rows.iter().map(|r| r[n].parse().unwrap()).collect();

    // positions.csv: its header, every vertex of every filament at every sample
    let (header, rows) = csv(&out_dir.join("positions.csv"));
    assert_eq!(header.join(","), "time,filament,vertex,x,y,z,birth_time");
    let mut per_time = std::collections::BTreeMap::<String, usize>::new();
    for r in &rows {
        *per_time.entry(r[0].clone()).or_default() += 1;
        assert!(r[2].parse::<u32>().is_ok(), "vertex index {:?}", r[2]);
    }
    assert_eq!(
        per_time.len(),
        samples,
        "positions.csv samples: {:?}",
        per_time.keys()
    );
    // at t = 0: 5 filaments of ℓm = 0.3 µm at 0.03 µm segmentation, 11 vertices each
    assert_eq!(per_time.get("0"), Some(&55), "{per_time:?}");
    // one vertex 0 (minus end) per filament per sample, as many as timeseries.csv counts
    let mut minus_ends = std::collections::BTreeMap::<String, usize>::new();
    for r in rows.iter().filter(|r| r[2] == "0") {
        *minus_ends.entry(r[0].clone()).or_default() += 1;
    }
    for (k, &time) in times.iter().enumerate() {
        assert_eq!(
            minus_ends.get(&time.to_string()).copied(),
            Some(filaments_at[k]),
            "minus ends at t = {time}"
        );
    }

    // summary.json: wall time, steps, final counts, warnings (in 0.05 s the network cannot
    // reach the lid, and the summary says so)
    let summary = std::fs::read_to_string(out_dir.join("summary.json")).unwrap();
    assert!(
        summary.contains("the lid never left its floor"),
        "no warning that the lid never moved:\n{summary}"
    );
    for key in [
        "\"wall_time_s\"",
        "\"steps\": 100",
        "\"final_state\"",
        "\"warnings\"",
        &format!("\"filaments\": {}", filaments_at[filaments_at.len() - 1]),
    ] {
        assert!(
            summary.contains(key),
            "summary.json lacks {key}:\n{summary}"
        );
    }
    // the process's peak resident memory, where the system reports it
    if cfg!(target_os = "linux") {
        let json: serde_json::Value = serde_json::from_str(&summary).unwrap();
        let mib = json["peak_memory_mib"]
            .as_f64()
            .expect("peak_memory_mib on Linux");
        assert!(mib > 1.0 && mib < 4096.0, "peak_memory_mib = {mib}");
    }

    // scene.toml: the resolved scene, version-stamped, equal to the scene that ran
    let resolved = std::fs::read_to_string(out_dir.join("scene.toml")).unwrap();
    let (written, _) = Scene::from_toml_str(&resolved, "scene.toml").unwrap();
    let (mut ran, _) = Scene::load(
        &piston,
        &["run.duration=0.05".into(), "output.positions=true".into()],
    )
    .unwrap();
    ran.actinet_version = Some(actinet::VERSION.into());
    assert_eq!(written, ran);
}

#[test]
fn rows_follow_duration_and_sample_interval() {
    let tmp = TempDir::new("rows");
    let scene = tmp.write(
        "free.toml",
        "[run]\ndt = 0.001\n\n[[filaments]]\nminus_end = [0, 0, 0]\ndirection = [0, 0, 1]\n\
         length = 0.1\n",
    );
    for (duration, interval, rows_expected) in [
        ("0.1", "0.02", 6),
        ("0.05", "0.001", 51),
        ("0.03", "0.03", 2),
        ("0", "0.01", 1),
    ] {
        let dir = tmp.join(&format!("run-{duration}-{interval}"));
        let out = actinet(&[
            "run",
            scene.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--set",
            &format!("run.duration={duration}"),
            "--set",
            &format!("run.sample_interval={interval}"),
            "--quiet",
        ]);
        assert_success(&out);
        let (_, rows) = csv(&dir.join("timeseries.csv"));
        assert_eq!(
            rows.len(),
            rows_expected,
            "duration {duration}, sample_interval {interval}"
        );
        assert!(
            !dir.join("positions.csv").exists(),
            "positions.csv written without output.positions"
        );
    }
}

#[test]
fn set_is_applied_and_recorded_in_scene_toml() {
    let tmp = TempDir::new("set");
    let dir = tmp.join("run");
    let piston = piston_toml();
    let sets = [
        "run.duration=0.02",
        "lid.stress=1273",
        "run.seed=7",
        "filament.growth_force=1.68",
    ];
    let mut args = vec![
        "run",
        piston.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
    ];
    for s in &sets {
        args.extend(["--set", s]);
    }
    assert_success(&actinet(&args));
    let resolved = std::fs::read_to_string(dir.join("scene.toml")).unwrap();
    let (s, _) = Scene::from_toml_str(&resolved, "scene.toml").unwrap();
    assert_eq!(s.run.duration, 0.02);
    assert_eq!(s.lid.as_ref().unwrap().stress, 1273.0);
    assert_eq!(s.run.seed.0, 7);
    assert_eq!(s.filament.growth_force, Some(1.68));
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(summary.contains("\"seed\": 7"), "{summary}");

    // `check` with the same overrides prints exactly what `run` wrote
    let mut args = vec!["check", piston.to_str().unwrap()];
    for s in &sets {
        args.extend(["--set", s]);
    }
    let out = actinet(&args);
    assert_success(&out);
    assert_eq!(text(&out.stdout), resolved);
}

#[test]
fn check_prints_the_resolved_scene() {
    let piston = piston_toml();
    let out = actinet(&["check", piston.to_str().unwrap()]);
    assert_success(&out);
    let printed = text(&out.stdout);
    let (from_stdout, _) = Scene::from_toml_str(&printed, "stdout").unwrap();
    let (mut from_file, _) = Scene::load(&piston, &[]).unwrap();
    from_file.actinet_version = Some(actinet::VERSION.into());
    assert_eq!(from_stdout, from_file);
    // fully resolved: defaults filled in, the force law resolved, the version stamped
    for key in [
        "[solver]",
        "growth_force = inf",
        "actinet_version",
        "seed = 1",
        "[nucleators]",
    ] {
        assert!(
            printed.contains(key),
            "check output lacks {key:?}:\n{printed}"
        );
    }

    // an empty scene resolves to every default
    let tmp = TempDir::new("check");
    let empty = tmp.write("empty.toml", "");
    let out = actinet(&["check", empty.to_str().unwrap()]);
    assert_success(&out);
    let printed = text(&out.stdout);
    for key in [
        "[run]",
        "dt = 0.0005",
        "[medium]",
        "kT = 0.0042",
        "[filament]",
        "[output]",
    ] {
        assert!(
            printed.contains(key),
            "check output lacks {key:?}:\n{printed}"
        );
    }

    // and a bad one fails like `run`
    let out = actinet(&[
        "check",
        piston.to_str().unwrap(),
        "--set",
        "piston.radius=-1",
    ]);
    assert_one_line_error(&out, &["piston.radius = -1", "piston.toml"]);
}

#[test]
fn bad_input_fails_with_one_line_naming_the_key() {
    let tmp = TempDir::new("bad");
    let piston = piston_toml();
    let p = piston.to_str().unwrap();
    let unknown = tmp.write("unknown.toml", "[run]\ndt = 0.0005\n[lid]\nstres = 1.0\n");
    let syntax = tmp.write("syntax.toml", "[run]\ndt = = 0.1\n");
    let wrong_type = tmp.write("type.toml", "[medium]\nviscosity = \"thick\"\n");
    let missing = tmp.join("no-such-scene.toml");
    let cases: Vec<(Vec<String>, Vec<&str>)> = vec![
        (
            vec![p.into(), "--set".into(), "lid.stress=-1".into()],
            vec!["lid.stress", "piston.toml"],
        ),
        (
            vec![p.into(), "--set".into(), "run.dt=0".into()],
            vec!["run.dt = 0", "piston.toml"],
        ),
        (
            vec![p.into(), "--set".into(), "foo".into()],
            vec!["--set foo", "KEY=VALUE"],
        ),
        (
            vec![p.into(), "--set".into(), "a..b=1".into()],
            vec!["--set a..b=1"],
        ),
        (
            vec![
                p.into(),
                "--set".into(),
                "run.sample_interval=0.0007".into(),
            ],
            vec!["run.sample_interval"],
        ),
        (
            vec![unknown.display().to_string()],
            vec!["unknown.toml", "lid.stres", "unknown key"],
        ),
        (
            vec![syntax.display().to_string()],
            vec!["syntax.toml", "line 2"],
        ),
        (
            vec![wrong_type.display().to_string()],
            vec!["type.toml", "medium.viscosity"],
        ),
        (
            vec![missing.display().to_string()],
            vec!["no-such-scene.toml", "cannot read"],
        ),
    ];
    for (k, (args, wants)) in cases.into_iter().enumerate() {
        let dir = tmp.join(&format!("out-{k}"));
        let mut all = vec![
            "run".to_string(),
            args[0].clone(),
            "--out".into(),
            dir.display().to_string(),
        ];
        all.extend(args[1..].iter().cloned());
        let refs: Vec<&str> = all.iter().map(String::as_str).collect();
        let line = assert_one_line_error(&actinet(&refs), &wants);
        assert!(line.starts_with("actinet: error: "), "{line}");
        assert!(
            !dir.exists(),
            "a rejected scene created its output folder: {line}"
        );
    }
    // a thread count out of range for resume is named before the folder is read
    let out = actinet(&[
        "resume",
        tmp.join("none").to_str().unwrap(),
        "--threads",
        "5000",
    ]);
    let line = assert_one_line_error(&out, &["--threads 5000", "[0, 1024]"]);
    assert!(line.starts_with("actinet: error: "), "{line}");
}

#[test]
fn an_existing_run_is_not_overwritten_without_force() {
    let tmp = TempDir::new("force");
    let dir = tmp.join("run");
    let piston = piston_toml();
    let run = |seed: &str, force: bool| {
        let seed = format!("run.seed={seed}");
        let mut args = vec![
            "run",
            piston.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--set",
            "run.duration=0.02",
            "--set",
            &seed,
            "--quiet",
        ];
        if force {
            args.push("--force");
        }
        actinet(&args)
    };
    assert_success(&run("1", false));
    let first = std::fs::read(dir.join("timeseries.csv")).unwrap();
    let first_scene = std::fs::read_to_string(dir.join("scene.toml")).unwrap();

    let out = run("2", false);
    assert_one_line_error(&out, &["already holds a run", "--force"]);
    assert_eq!(
        std::fs::read(dir.join("timeseries.csv")).unwrap(),
        first,
        "the old run was touched"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("scene.toml")).unwrap(),
        first_scene
    );

    assert_success(&run("2", true));
    let scene = std::fs::read_to_string(dir.join("scene.toml")).unwrap();
    assert!(
        scene.contains("seed = 2"),
        "--force did not replace the run:\n{scene}"
    );
    assert_ne!(std::fs::read(dir.join("timeseries.csv")).unwrap(), first);
}

#[test]
fn no_progress_drawing_when_stderr_is_not_a_terminal() {
    let tmp = TempDir::new("progress");
    let piston = piston_toml();
    // long enough that a progress bar would be drawn (it updates every 200 steps)
    let common = [
        "--set",
        "run.duration=0.5",
        "--set",
        "filament.initial_count=2",
    ];

    let dir = tmp.join("quiet");
    let mut args = vec![
        "run",
        piston.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
    ];
    args.extend(common);
    let out = actinet(&args);
    assert_success(&out);
    assert_eq!(text(&out.stderr), "", "stderr of a successful --quiet run");
    assert_eq!(text(&out.stdout), "", "stdout of a successful --quiet run");

    let dir = tmp.join("loud");
    let mut args = vec![
        "run",
        piston.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ];
    args.extend(common);
    let out = actinet(&args);
    assert_success(&out);
    let err = text(&out.stderr);
    assert!(
        !err.contains('\r'),
        "carriage returns (progress drawing) on a non-terminal: {err:?}"
    );
    assert!(
        !err.contains('\x1b'),
        "terminal escapes on a non-terminal: {err:?}"
    );
    for line in err.lines() {
        assert!(
            line.starts_with("actinet: "),
            "unexpected stderr line {line:?}"
        );
    }
}

/// A run that cannot be stepped stops with exit status 1, one `error` line on stderr naming the
/// time, the filament, the cause and a smaller dt, keeps what it wrote, and marks
/// `summary.json` as failed with the same reason.
#[test]
fn an_unstable_run_stops_with_a_clear_error_and_a_failed_summary() {
    let dir = TempDir::new("unstable");
    // a filament 5 µm above a very stiff lid: the wall throws it 4.9 µm back in one step
    let scene = dir.write(
        "unstable.toml",
        "[run]\ndt = 0.01\nduration = 0.1\nsample_interval = 0.01\n\
         [piston]\nradius = 0.5\ninitial_height = 0.1\nconfine_stiffness = 1e6\n\
         [filament]\nmax_length = inf\n\
         [[filaments]]\nminus_end = [0, 0, 5]\ndirection = [1, 0, 0]\nlength = 0.1\n",
    );
    let out_dir = dir.join("out");
    let out = actinet(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(!out.status.success(), "{}", describe(&out));
    let err = text(&out.stderr);
    let line = err
        .lines()
        .find(|l| l.starts_with("actinet: error:"))
        .unwrap_or_else(|| panic!("no error line: {err}"));
    for want in [
        "numerically unstable",
        "t = 0 s",
        "filament 0",
        "run.dt = 0.001",
    ] {
        assert!(line.contains(want), "{want:?} missing in {line:?}");
    }
    let summary = std::fs::read_to_string(out_dir.join("summary.json")).unwrap();
    assert!(summary.contains("\"status\": \"failed\""), "{summary}");
    assert!(summary.contains("numerically unstable"), "{summary}");
    let (_, rows) = csv(&out_dir.join("timeseries.csv"));
    assert_eq!(
        rows.len(),
        1,
        "only the t = 0 row was written before the failure"
    );
}

/// Non-ASCII and non-UTF-8 input (keys, values, files, `--set` arguments, paths) is refused
/// with exit status 1 and one line naming what to change, never a panic (status 101).
#[test]
fn non_ascii_and_non_utf8_input_is_refused_cleanly() {
    use std::os::unix::ffi::OsStrExt;
    let tmp = TempDir::new("utf8");
    let long = tmp.write(
        "long.toml",
        &format!("[medium]\nviscosity = \"{}\"\n", "µσ".repeat(50)),
    );
    let key = tmp.write("key.toml", "[lid]\n\"strèss\" = 100\n[piston]\n");
    let bytes = tmp.join("bytes.toml");
    std::fs::write(&bytes, b"[run]\ndt = 0.001 # \xb5s\n").unwrap();
    let cases: Vec<(Vec<String>, Vec<&str>)> = vec![
        (
            vec![long.display().to_string()],
            vec![
                "long.toml",
                "medium.viscosity = \"µσµσ",
                "…",
                "must be a number",
            ],
        ),
        (
            vec![key.display().to_string()],
            vec![
                "key.toml",
                "lid.\"strèss\" = 100",
                "did you mean lid.stress?",
            ],
        ),
        (
            vec![bytes.display().to_string()],
            vec![
                "bytes.toml",
                "byte 0xB5 at line 2, column 14",
                "save the file as UTF-8",
            ],
        ),
        (
            vec![
                piston_toml().display().to_string(),
                "--set".into(),
                format!("lid.stress={}", "σ".repeat(80)),
            ],
            vec!["lid.stress = \"σσσ", "…", "must be a number"],
        ),
        (
            vec![
                piston_toml().display().to_string(),
                "--set".into(),
                "µ.x=1".into(),
            ],
            vec!["--set µ.x=1", "\"µ\" = { x = 1 }: unknown key"],
        ),
    ];
    for (args, wants) in cases {
        let mut all = vec!["check"];
        all.extend(args.iter().map(String::as_str));
        let out = actinet(&all);
        assert_eq!(out.status.code(), Some(1), "{}", describe(&out));
        let line = assert_one_line_error(&out, &wants);
        assert!(line.starts_with("actinet: error: "), "{line}");
    }

    // a `--set` argument that is not UTF-8 is a usage error of the command line (status 2)
    let out = Command::new(BIN)
        .arg("check")
        .arg(piston_toml())
        .arg("--set")
        .arg(std::ffi::OsStr::from_bytes(b"lid.stress=\xff"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", describe(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("invalid UTF-8"),
        "{}",
        describe(&out)
    );
    // a scene path that is not UTF-8 is named (lossily) in the error
    let out = Command::new(BIN)
        .arg("check")
        .arg(tmp.0.join(std::ffi::OsStr::from_bytes(b"sc\xe9ne.toml")))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(
        err.contains("sc\u{fffd}ne.toml: cannot read the scene: No such file"),
        "{err}"
    );
}

/// Errors of the commands that take a folder or a flag name the folder or the flag and what to
/// pass instead.
#[test]
fn errors_point_at_the_argument_to_change() {
    let tmp = TempDir::new("pointers");
    let empty = tmp.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let e = empty.to_str().unwrap();
    let afile = tmp.write("afile", "not a folder\n");
    let f = afile.to_str().unwrap();
    let piston = piston_toml();
    let p = piston.to_str().unwrap();

    // `plot` of a folder without a run reads, it does not write
    let line = assert_one_line_error(
        &actinet(&["plot", e]),
        &[
            &format!("cannot read {e}/timeseries.csv"),
            &format!("{e} must be the output folder of a run"),
        ],
    );
    assert!(!line.contains("cannot write"), "{line}");
    // so do `analyze` and `export`
    assert_one_line_error(
        &actinet(&["analyze", e]),
        &[
            "scene.toml",
            &format!("{e} must be the output folder of a run"),
        ],
    );
    assert_one_line_error(
        &actinet(&["export", e, "--vtk"]),
        &[
            "positions.csv",
            &format!("{e} must be the output folder of a run"),
        ],
    );

    // `--out` that is a file
    let sweep = tmp.write(
        "sweep.toml",
        &format!("scene = {p:?}\nseed = 1\n[set]\n\"run.duration\" = 0.01\n"),
    );
    let line = assert_one_line_error(
        &actinet(&["sweep", sweep.to_str().unwrap(), "--out", f, "--quiet"]),
        &[
            &format!("--out {f}: is not a folder"),
            "--out must be a folder",
        ],
    );
    assert!(!line.contains("plan"), "{line}");
    assert_one_line_error(
        &actinet(&["run", p, "--out", f, "--quiet"]),
        &[
            &format!("--out {f}: is not a folder"),
            "--out must be a folder",
        ],
    );
    assert_eq!(std::fs::read_to_string(&afile).unwrap(), "not a folder\n");
    // a sweep file that is not there
    let missing = tmp.join("missing.toml");
    assert_one_line_error(
        &actinet(&["sweep", missing.to_str().unwrap(), "--out", e]),
        &["missing.toml: cannot read the sweep file: No such file"],
    );

    // `--set` with an unknown key blames the argument and suggests the key
    for cmd in ["check", "run"] {
        let run_dir = tmp.join("never");
        let mut args = vec![cmd, p, "--set", "lid.stres=100"];
        if cmd == "run" {
            args.extend(["--out", run_dir.to_str().unwrap()]);
        }
        let line = assert_one_line_error(
            &actinet(&args),
            &[
                "--set lid.stres=100:",
                "unknown key",
                "did you mean lid.stress?",
            ],
        );
        assert!(
            !line.contains("piston.toml"),
            "the scene file is blamed: {line}"
        );
        assert!(!run_dir.exists());
    }

    // `analyze` of a run too short for the Savitzky–Golay window names the flag and a value
    // that fits (0.3 s sampled every 0.01 s: 31 samples, so a half-window of at most 15)
    let run = tmp.join("short");
    assert_success(&actinet(&[
        "run",
        p,
        "--out",
        run.to_str().unwrap(),
        "--set",
        "run.duration=0.3",
        "--quiet",
    ]));
    assert_one_line_error(
        &actinet(&["analyze", run.to_str().unwrap()]),
        &[
            "--sg-half-window 20",
            "needs 41 samples; got 31 samples",
            "pass --sg-half-window 15 or less",
        ],
    );
    // a run without positions.csv: `export` says how to get one
    assert_one_line_error(
        &actinet(&["export", run.to_str().unwrap(), "--vtk"]),
        &["positions.csv", "--set output.positions=true"],
    );
}

/// `actinet accuracy --quick` run from a repository root never writes over the shipped study
/// in `accuracy/`: by default it writes `target/accuracy-quick/`, and its --help says so.
#[test]
fn a_quick_accuracy_study_does_not_overwrite_the_shipped_one() {
    let root = TempDir::new("accuracy");
    let shipped = root.join("accuracy");
    std::fs::create_dir_all(&shipped).unwrap();
    std::fs::write(shipped.join("ACCURACY.md"), "the shipped study\n").unwrap();
    let out = Command::new(BIN)
        .args(["accuracy", "--quick", "--only", "lid"])
        .current_dir(&root.0)
        .output()
        .unwrap();
    assert_success(&out);
    assert!(
        text(&out.stderr).contains("-> target/accuracy-quick/ACCURACY.md"),
        "{}",
        describe(&out)
    );
    assert_eq!(
        std::fs::read_to_string(shipped.join("ACCURACY.md")).unwrap(),
        "the shipped study\n"
    );
    assert_eq!(
        std::fs::read_dir(&shipped).unwrap().count(),
        1,
        "accuracy/ written"
    );
    let quick = root.join("target/accuracy-quick");
    for f in ["ACCURACY.md", "accuracy.csv"] {
        assert!(
            quick.join(f).is_file(),
            "{f} not written in {}",
            quick.display()
        );
    }
    let help = text(&actinet(&["accuracy", "--help"]).stdout);
    assert!(
        help.contains("with --quick: target/accuracy-quick"),
        "--help does not name the quick default: {help}"
    );
}
