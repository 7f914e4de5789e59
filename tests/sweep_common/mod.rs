//! Helpers shared by `tests/sweep.rs` and `tests/slurm.rs`: a tiny sweep, the binary, and a
//! comparison of two run folders bit for bit (apart from wall-clock fields).
#![allow(dead_code)] // each test binary uses part of it

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

pub const BIN: &str = env!("CARGO_BIN_EXE_actinet");

/// Three anchored filaments growing against a constant-stress lid, no steric contacts, no
/// nucleators: 500 steps, a few tens of milliseconds per run, and a lid speed that falls with
/// the stress (so a mix-up between runs would show).
pub const SCENE: &str = "\
[run]\ndt = 0.001\nduration = 0.5\nsample_interval = 0.01\n\
[piston]\nradius = 0.2\ninitial_height = 0.1\n\
[lid]\nstress = 100.0\n\
[filament]\nmax_length = inf\ngrowth_force = 1.0\n\
[[filaments]]\nminus_end = [0, 0, 0]\ndirection = [0.1, 0, 1]\nlength = 0.05\nanchored = true\n\
[[filaments]]\nminus_end = [0.1, 0, 0]\ndirection = [0, 0.2, 1]\nlength = 0.05\nanchored = true\n\
[[filaments]]\nminus_end = [-0.1, 0.05, 0]\ndirection = [0, -0.1, 1]\nlength = 0.05\nanchored = true\n";

/// 2 stresses × 2 replicates.
pub const SWEEP: &str = "\
scene = \"scene.toml\"\nseed = 7\nreplicates = 2\n\
[set]\n\"run.sample_interval\" = 0.02\n\
[grid]\n\"lid.stress\" = [1, 20]\n";

/// A fresh directory under the system temp dir, removed on drop.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> TempDir {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let path =
            std::env::temp_dir().join(format!("actinet-sweep-{tag}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).unwrap();
        TempDir(path)
    }

    pub fn join(&self, p: &str) -> PathBuf {
        self.0.join(p)
    }

    pub fn write(&self, name: &str, text: &str) -> PathBuf {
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

/// Runs the binary with stdout and stderr captured.
pub fn actinet(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("cannot start the actinet binary")
}

pub fn describe(out: &Output) -> String {
    format!(
        "status {:?}\n--- stdout\n{}\n--- stderr\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

pub fn assert_success(out: &Output) {
    assert!(out.status.success(), "expected success: {}", describe(out));
}

pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Header and rows of a CSV file with RFC 4180 quoting.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let mut rows: Vec<Vec<String>> = text.lines().map(split_csv).collect();
    let header = rows.remove(0);
    for r in &rows {
        assert_eq!(r.len(), header.len(), "{}: {r:?}", path.display());
    }
    (header, rows)
}

fn split_csv(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                out.last_mut().unwrap().push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(String::new()),
            (c, _) => out.last_mut().unwrap().push(c),
        }
    }
    out
}

pub fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

/// summary.json without its wall-clock and memory fields.
pub fn summary_sans_wall(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let m = v.as_object_mut().unwrap();
    assert!(m.remove("wall_time_s").is_some(), "{}", path.display());
    assert!(m.remove("us_per_vertex_step").is_some());
    m.remove("peak_memory_mib");
    v
}

/// The two run folders hold the same files with the same bytes (summary.json: the same
/// JSON apart from the wall-clock and memory fields).
pub fn assert_same_run(a: &Path, b: &Path) {
    let names = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap_or_else(|e| panic!("{}: {e}", d.display()))
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        v.sort();
        v
    };
    let files = names(a);
    assert_eq!(files, names(b), "{} vs {}", a.display(), b.display());
    assert!(files.contains(&"timeseries.csv".to_string()), "{files:?}");
    for f in &files {
        if f == "summary.json" {
            assert_eq!(
                summary_sans_wall(&a.join(f)),
                summary_sans_wall(&b.join(f)),
                "{f} differs: {} vs {}",
                a.display(),
                b.display()
            );
        } else {
            assert!(
                std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(),
                "{f} differs: {} vs {}",
                a.display(),
                b.display()
            );
        }
    }
}

/// Every run folder of two sweep folders, and their manifests, are identical.
pub fn assert_same_sweep(a: &Path, b: &Path) {
    assert_eq!(
        std::fs::read_to_string(a.join("manifest.csv")).unwrap(),
        std::fs::read_to_string(b.join("manifest.csv")).unwrap(),
        "manifests differ"
    );
    let (_, rows) = read_csv(&a.join("manifest.csv"));
    for r in rows {
        assert_same_run(&a.join("runs").join(&r[0]), &b.join("runs").join(&r[0]));
    }
}
