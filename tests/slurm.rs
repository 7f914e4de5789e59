//! `actinet sweep --slurm` against a real SLURM: a one-node slurmctld + slurmd (and munged)
//! started by `scripts/slurm-local.sh` in a temporary folder, a 4-run sweep submitted with
//! `sbatch --wait`, collected with `--collect`, and compared bit for bit (apart from wall-clock
//! fields) with the same sweep run locally.
//!
//! Needs root and Debian's `slurm-wlm` and `munge`
//! (`apt-get install -y --no-install-recommends slurm-wlm munge`); it installs nothing itself
//! and skips, loudly, when they are absent. Run it with
//! `cargo test --release --test slurm -- --ignored` (about 15 s once built).

mod sweep_common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};
use sweep_common::*;

const SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/slurm-local.sh");

/// Four runs of about half a second each (4 s of simulated time, 4000 steps).
const SLURM_SWEEP: &str = "\
scene = \"scene.toml\"\nseed = 11\nreplicates = 2\n\
[set]\n\"run.duration\" = 4\n\"run.sample_interval\" = 0.02\n\
[grid]\n\"lid.stress\" = [1, 20]\n";

fn find(prog: &str) -> Option<PathBuf> {
    let path = std::env::var("PATH").unwrap_or_default() + ":/usr/sbin:/sbin";
    path.split(':')
        .map(|d| Path::new(d).join(prog))
        .find(|p| p.is_file())
}

/// Stops the daemons when the test ends, passed or not.
struct Cluster(PathBuf);

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new("bash")
            .args([SCRIPT, "stop", self.0.to_str().unwrap()])
            .status();
    }
}

#[test]
#[ignore = "starts SLURM daemons; run with cargo test --release --test slurm -- --ignored"]
fn a_slurm_job_array_gives_the_local_sweep_bit_for_bit() {
    let missing: Vec<&str> = ["munged", "slurmctld", "slurmd", "sbatch", "sinfo"]
        .into_iter()
        .filter(|p| find(p).is_none())
        .collect();
    if !missing.is_empty() {
        eprintln!(
            "\n*** SKIPPED: SLURM test needs {} (apt-get install -y --no-install-recommends \
             slurm-wlm munge) ***\n",
            missing.join(", ")
        );
        return;
    }
    let started = Instant::now();
    let dir = TempDir::new("slurm");
    dir.write("scene.toml", SCENE);
    let sweep = dir.write("sweep.toml", SLURM_SWEEP);
    let state = dir.join("cluster");
    let up = Command::new("bash")
        .args([SCRIPT, "start", s(&state)])
        .output()
        .unwrap();
    let _cluster = Cluster(state.clone());
    assert!(
        up.status.success(),
        "cluster did not start: {}",
        describe(&up)
    );
    let conf = state.join("slurm.conf");

    let out = dir.join("slurm-sweep");
    assert_success(&actinet(&["sweep", s(&sweep), "--out", s(&out), "--slurm"]));
    let mut job = Command::new(find("sbatch").unwrap())
        .args(["--wait", "--parsable", s(&out.join("sweep.sbatch"))])
        .env("SLURM_CONF", &conf)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(300);
    while job.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = job.kill();
            panic!(
                "the job array did not finish within 300 s; logs in {}",
                state.display()
            );
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    let done = job.wait_with_output().unwrap();
    eprintln!(
        "SLURM test: cluster up and array done after {:.1} s",
        started.elapsed().as_secs_f64()
    );
    assert!(done.status.success(), "sbatch --wait: {}", describe(&done));
    let job_id = String::from_utf8(done.stdout).unwrap().trim().to_string();
    assert!(!job_id.is_empty());

    // every task ran through SLURM: its log names its run
    let (_, rows) = read_csv(&out.join("manifest.csv"));
    assert_eq!(rows.len(), 4);
    for (i, r) in rows.iter().enumerate() {
        let log = out.join(format!("slurm/{job_id}_{i}.err"));
        let text =
            std::fs::read_to_string(&log).unwrap_or_else(|e| panic!("{}: {e}", log.display()));
        assert!(
            text.contains(&format!("sweep-task: {}: completed", r[0])),
            "{}: {text}",
            log.display()
        );
    }
    assert_success(&actinet(&[
        "sweep",
        s(&sweep),
        "--out",
        s(&out),
        "--collect",
    ]));
    let (_, collected) = read_csv(&out.join("manifest.csv"));
    assert!(
        collected.iter().all(|r| r[2] == "completed"),
        "{collected:?}"
    );

    let local = dir.join("local");
    assert_success(&actinet(&[
        "sweep",
        s(&sweep),
        "--out",
        s(&local),
        "--jobs",
        "2",
    ]));
    assert_same_sweep(&local, &out);
    eprintln!(
        "SLURM test: start, submit, wait, collect, local run and compare in {:.1} s",
        started.elapsed().as_secs_f64()
    );
}
