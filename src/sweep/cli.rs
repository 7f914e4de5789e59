//! Arguments and entry points of `actinet sweep` and the hidden `actinet sweep-task`.

use super::slurm::SlurmSettings;
use super::{collect, run_local, run_task, Outcome, Prepared};
use std::path::PathBuf;

/// `actinet sweep SWEEP.toml --out DIR`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// Sweep file (TOML; see docs/sweep.md).
    pub sweep: PathBuf,
    /// Sweep folder: plan/, runs/<run>/, manifest.csv (and sweep.sbatch with --slurm).
    #[arg(long)]
    pub out: PathBuf,
    /// Runs at once on this machine (default: the number of cores). Results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Write DIR/sweep.sbatch (a SLURM job array, one task per manifest row) instead of running.
    #[arg(long, conflicts_with_all = ["collect", "dry_run"])]
    pub slurm: bool,
    /// Rebuild DIR/manifest.csv from the run folders without running anything.
    #[arg(long, conflicts_with = "dry_run")]
    pub collect: bool,
    /// Validate the sweep and list its runs (name, seed) without writing anything.
    #[arg(long)]
    pub dry_run: bool,
    /// No line per finished run.
    #[arg(long)]
    pub quiet: bool,
    /// With --slurm: time limit of one task (SLURM format).
    #[arg(long, default_value = "04:00:00")]
    pub slurm_time: String,
    /// With --slurm: memory of one task.
    #[arg(long, default_value = "2G")]
    pub slurm_mem: String,
    /// With --slurm: partition (default: the cluster's).
    #[arg(long)]
    pub slurm_partition: Option<String>,
    /// With --slurm: most tasks running at once.
    #[arg(long)]
    pub slurm_max_running: Option<u32>,
    /// With --slurm: an extra sbatch option, e.g. --slurm-option=--account=lab (repeatable).
    #[arg(long, value_name = "OPTION", allow_hyphen_values = true)]
    pub slurm_option: Vec<String>,
}

/// `actinet sweep-task DIR --index I`: runs data row I of DIR/manifest.csv (a SLURM task).
#[derive(Debug, clap::Args)]
pub struct TaskArgs {
    /// Sweep folder written by `actinet sweep --slurm`.
    pub dir: PathBuf,
    /// Data row of manifest.csv, 0-based ($SLURM_ARRAY_TASK_ID).
    #[arg(long)]
    pub index: usize,
}

/// Runs `actinet sweep`; an error (or any failed run) gives a message and a non-zero exit.
pub fn sweep(a: SweepArgs) -> Result<(), String> {
    if a.jobs == Some(0) {
        return Err("--jobs = 0: must be at least 1".into());
    }
    if a.dry_run {
        let spec = super::spec::SweepSpec::load(&a.sweep).map_err(|e| e.to_string())?;
        let runs = super::plan::plan(&spec).map_err(|e| e.to_string())?;
        for (i, r) in runs.iter().enumerate() {
            println!("{i}\t{}\t{}", r.name, r.seed);
        }
        eprintln!(
            "actinet: sweep: {} runs, all valid; nothing written",
            runs.len()
        );
        return Ok(());
    }
    let settings = SlurmSettings {
        time: a.slurm_time.clone(),
        mem: a.slurm_mem.clone(),
        partition: a.slurm_partition.clone(),
        max_running: a.slurm_max_running,
        cpus_per_task: 1,
        extra: a.slurm_option.clone(),
    };
    if a.slurm {
        settings.check().map_err(|e| e.to_string())?;
    }
    let p = Prepared::new(&a.sweep, &a.out).map_err(|e| e.to_string())?;
    let outcome = if a.slurm {
        return write_slurm(&p, settings);
    } else if a.collect {
        collect(&p)
    } else {
        let jobs = a
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
        let quiet = a.quiet;
        run_local(&p, jobs, &|line| {
            if !quiet {
                eprintln!("actinet: sweep: {line}");
            }
        })
    }
    .map_err(|e| e.to_string())?;
    finish(&p, &outcome)
}

fn finish(p: &Prepared, o: &Outcome) -> Result<(), String> {
    let line = format!("{} -> {}", o.line(), p.manifest_path().display());
    if o.failed > 0 || o.pending > 0 {
        return Err(line);
    }
    eprintln!("actinet: sweep: {line}");
    Ok(())
}

fn write_slurm(p: &Prepared, mut settings: SlurmSettings) -> Result<(), String> {
    let states = p.states();
    p.write_manifest(&states).map_err(|e| e.to_string())?;
    let abs = |path: &std::path::Path| {
        std::path::absolute(path).map_err(|e| format!("{}: {e}", path.display()))
    };
    let out = abs(&p.out)?;
    let exe = std::env::current_exe().map_err(|e| format!("cannot locate actinet: {e}"))?;
    // a run's threads are fixed in its scene; give each task that many CPUs
    settings.cpus_per_task = p
        .runs
        .iter()
        .filter_map(|r| {
            crate::scene::Scene::from_toml_str(&r.resolved, "plan")
                .ok()
                .map(|(s, _)| s.run.threads.max(1))
        })
        .max()
        .unwrap_or(1);
    let logs = out.join("slurm");
    std::fs::create_dir_all(&logs).map_err(|e| format!("cannot create {}: {e}", logs.display()))?;
    let script = super::slurm::script(&out, &exe, p.runs.len(), &settings);
    let path = out.join("sweep.sbatch");
    crate::output::atomic::write_atomic(&path, script.as_bytes()).map_err(|e| e.to_string())?;
    let o = Outcome::tally(&states, 0);
    eprintln!(
        "actinet: sweep: {} ({} to run); submit with: sbatch {}; then collect with: actinet sweep {} --out {} --collect",
        o.line(),
        o.total - o.completed,
        path.display(),
        p.spec.file,
        p.out.display()
    );
    Ok(())
}

/// Runs `actinet sweep-task`.
pub fn task(a: TaskArgs) -> Result<(), String> {
    let line = run_task(&a.dir, a.index)?;
    eprintln!("actinet: sweep-task: {line}");
    Ok(())
}
