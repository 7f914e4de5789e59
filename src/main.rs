//! The `actinet` command line: `run` and `check` (see `../shared/SCENE.md` and the README).

use actinet::run::{run, RunOptions};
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
    },
    /// Validate a scene, print it fully resolved, and warn about the time step.
    Check {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Override a scene key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Measure the speed–accuracy trade of dt, segmentation and solver settings (ACCURACY.md).
    Accuracy {
        /// Short runs and few settings (about a minute), for a smoke test.
        #[arg(long)]
        quick: bool,
        /// Output folder for accuracy.csv, the plots and ACCURACY.md.
        #[arg(long, default_value = "accuracy")]
        out: PathBuf,
        /// Run only these observable families (lid, ratchet, stall, drag, bending, network).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
    },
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
        Command::Accuracy { quick, out, only } => actinet::accuracy::command(quick, &only, &out),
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
        } => {
            let (s, warnings) = Scene::load(&scene, &set).map_err(|e| e.to_string())?;
            if out.join("summary.json").exists() && !force {
                return Err(format!(
                    "{} already holds a run (summary.json); choose another --out or pass --force",
                    out.display()
                ));
            }
            for w in &warnings {
                eprintln!("actinet: warning: {}: {}", w.key, w.message);
            }
            let summary = run(s, warnings, &out, &RunOptions { progress: !quiet })
                .map_err(|e| e.to_string())?;
            if !quiet {
                eprintln!(
                    "actinet: {} steps in {:.1} s ({:.2} µs per vertex-step); N = {}, h = {:.4} µm -> {}",
                    summary.steps,
                    summary.wall_time_s,
                    summary.us_per_vertex_step,
                    summary.final_state.filaments,
                    summary.final_state.height,
                    out.display()
                );
            }
            Ok(())
        }
    }
}
