//! The `actinet` command line: `run`, `resume` and `check` (see `docs/scene.md` and the README).

use actinet::run::{report_line, resume, run, ResumeOptions, RunOptions};
use actinet::scene::Scene;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "actinet",
    version,
    about = "Simulate branched actin networks growing under load"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene and write scene.toml, timeseries.csv, summary.json (and positions.csv).
    Run {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Override a scene key: --set lid.stress=1273 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Write into a folder that already holds a run.
        #[arg(long)]
        force: bool,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Write checkpoint.actinet every SECONDS of simulated time (see `actinet resume`).
        #[arg(long, value_name = "SECONDS")]
        checkpoint_every: Option<f64>,
        /// Also keep every checkpoint as DIR/checkpoints/step-NNNNNNNNN.actinet.
        #[arg(long, requires = "checkpoint_every")]
        keep_checkpoints: bool,
    },
    /// Continue a killed run from the last checkpoint in its output folder.
    Resume {
        /// Output folder of a run started with --checkpoint-every.
        dir: PathBuf,
        /// Worker threads from here on, instead of the scene's run.threads (0 = all cores):
        /// the outputs do not depend on it.
        #[arg(long, value_name = "N")]
        threads: Option<u32>,
        /// Also keep every checkpoint as DIR/checkpoints/step-NNNNNNNNN.actinet.
        #[arg(long)]
        keep_checkpoints: bool,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Validate a scene, print it fully resolved, and warn about the time step.
    Check {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Override a scene key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Run a grid of scene overrides times replicate seeds (locally or as a SLURM array).
    Sweep(actinet::sweep::cli::SweepArgs),
    /// Run one row of a sweep's manifest.csv (the task of a SLURM job array).
    #[command(hide = true)]
    SweepTask(actinet::sweep::cli::TaskArgs),
    /// Estimate v_s, rho_s, power-law exponents and drag stress of a run (writes analysis.json).
    Analyze(actinet::analysis::cli::AnalyzeArgs),
    /// Redraw a run's overview.png from its timeseries.csv.
    Plot(actinet::plot::cli::PlotArgs),
    /// Export a run's positions.csv (--vtk: VTK PolyData per sample + .pvd time index).
    Export(actinet::export::cli::ExportArgs),
    /// Measure the speed–accuracy trade of dt, segmentation and solver settings (ACCURACY.md).
    Accuracy {
        /// Short runs and few settings (seconds), for a smoke test; written to
        /// target/accuracy-quick unless --out says otherwise.
        #[arg(long)]
        quick: bool,
        /// Output folder for accuracy.csv, the plots and ACCURACY.md [default: accuracy (the
        /// shipped study); with --quick: target/accuracy-quick, so that a smoke test never
        /// overwrites the shipped study].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Run only these observable families (lid, ratchet, stall, drag, bending, network).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
        /// Instead, the network study: the reference scene at R = 0.2 µm for 3.5 s at 127.3 and
        /// 1273.2 Pa, one solver setting changed at a time (about 2.5 min per run on one core;
        /// 20 runs per seed); resumes, skipping finished runs [default --out: accuracy/network].
        #[arg(long, conflicts_with_all = ["quick", "only", "shape"])]
        network: bool,
        /// Instead, the thermal shape of a free filament (⟨R²⟩ against the discrete worm-like
        /// chain) at eight time steps [default --out: accuracy/shape].
        #[arg(long, conflicts_with_all = ["quick", "only"])]
        shape: bool,
        /// --network: seeds per setting and stress.
        #[arg(long, default_value_t = 3, requires = "network", value_parser = clap::value_parser!(u64).range(1..=1000))]
        seeds: u64,
        /// --network: run nothing, write the report from the runs completed so far.
        #[arg(long, requires = "network")]
        collect: bool,
        /// --network: runs at a time.
        #[arg(long, default_value_t = 1, requires = "network", value_parser = clap::value_parser!(u64).range(1..=256))]
        jobs: u64,
    },
    /// Regenerate a figure of the paper (sweep, analysis, PNG + SVG + CSV); see docs/figures.md.
    Figure(actinet::figure::cli::FigureArgs),
    /// Regenerate every figure and REPRODUCTION.md (our exponents beside the paper's).
    Reproduce(actinet::figure::cli::ReproduceArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match execute(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("actinet: error: {msg}");
            ExitCode::FAILURE
        }
    }
}

fn execute(cmd: Command) -> Result<(), String> {
    match cmd {
        Command::Sweep(args) => actinet::sweep::cli::sweep(args),
        Command::SweepTask(args) => actinet::sweep::cli::task(args),
        Command::Analyze(a) => actinet::analysis::cli::analyze_command(a),
        Command::Plot(a) => actinet::plot::cli::plot_command(a),
        Command::Export(a) => actinet::export::cli::export_command(a),
        Command::Accuracy {
            network: true,
            seeds,
            jobs,
            collect,
            out,
            ..
        } => actinet::accuracy::network_command(seeds, jobs as usize, collect, out.as_deref()),
        Command::Accuracy {
            shape: true, out, ..
        } => actinet::accuracy::shape_command(out.as_deref()),
        Command::Accuracy {
            quick, out, only, ..
        } => actinet::accuracy::command(quick, &only, out.as_deref()),
        Command::Figure(a) => actinet::figure::cli::figure_command(a),
        Command::Reproduce(a) => actinet::figure::cli::reproduce_command(a),
        Command::Check { scene, set } => {
            let (s, warnings) = Scene::load(&scene, &set).map_err(|e| e.to_string())?;
            print!("{}", s.to_resolved_toml());
            for w in &warnings {
                eprintln!("actinet: warning: {}: {}", w.key, w.message);
            }
            Ok(())
        }
        Command::Run {
            scene,
            out,
            set,
            force,
            quiet,
            checkpoint_every,
            keep_checkpoints,
        } => {
            let (s, warnings) = Scene::load(&scene, &set).map_err(|e| e.to_string())?;
            if out.exists() && !out.is_dir() {
                return Err(format!(
                    "--out {}: is not a folder; --out must be a folder (a new one is created)",
                    out.display()
                ));
            }
            if out.join("summary.json").exists() && !force {
                return Err(format!(
                    "{} already holds a run (summary.json); choose another --out or pass --force",
                    out.display()
                ));
            }
            if actinet::checkpoint::path(&out).exists() && !force {
                return Err(format!(
                    "{} holds the checkpoint of an unfinished run; continue it with `actinet \
                     resume {}`, or pass --force to start over",
                    out.display(),
                    out.display()
                ));
            }
            for w in &warnings {
                eprintln!("actinet: warning: {}: {}", w.key, w.message);
            }
            let opts = RunOptions {
                progress: !quiet,
                checkpoint_every,
                keep_checkpoints,
                report_peak_memory: true,
            };
            let summary = run(s, warnings, &out, &opts).map_err(|e| e.to_string())?;
            if !quiet {
                eprintln!("{}", report_line(&summary, &out));
            }
            Ok(())
        }
        Command::Resume {
            dir,
            threads,
            keep_checkpoints,
            quiet,
        } => {
            let opts = ResumeOptions {
                threads,
                progress: !quiet,
                keep_checkpoints,
                report_peak_memory: true,
            };
            let summary = resume(&dir, &opts).map_err(|e| e.to_string())?;
            if !quiet {
                eprintln!("{}", report_line(&summary, &dir));
            }
            Ok(())
        }
    }
}
