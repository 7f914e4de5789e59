//! Arguments and entry points of `actinet figure` and `actinet reproduce`.

use super::study::Execution;
use super::{make, make_all, Scale, Written, FIGURES};
use std::path::PathBuf;

/// Options shared by `actinet figure` and `actinet reproduce`.
#[derive(Debug, clap::Args)]
pub struct Common {
    /// Folder for NAME.png/.svg/.csv and the studies' sweeps (DIR/<study>/runs/...).
    #[arg(long)]
    pub out: PathBuf,
    /// smoke (seconds), quick (under an hour per figure on 2 cores) or paper (a cluster).
    #[arg(long, value_enum, default_value = "quick")]
    pub scale: Scale,
    /// Runs at once on this machine (default: the number of cores). Results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// No line per finished run.
    #[arg(long)]
    pub quiet: bool,
}

/// `actinet figure NAME --out DIR`.
#[derive(Debug, clap::Args)]
pub struct FigureArgs {
    /// fig2, fig3, fig4, s1 … s13, or all (see docs/figures.md).
    pub name: String,
    #[command(flatten)]
    pub common: Common,
    /// Write each study's SLURM job array (DIR/<study>/sweep.sbatch) instead of running; run
    /// the same command without --slurm once the arrays are done to draw the figures.
    #[arg(long)]
    pub slurm: bool,
}

/// `actinet reproduce --out DIR`.
#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    #[command(flatten)]
    pub common: Common,
    /// Where to write the report (default DIR/REPRODUCTION.md); figures are linked relative
    /// to it.
    #[arg(long)]
    pub markdown: Option<PathBuf>,
    /// Only these figures (comma-separated, e.g. fig2,fig3); the report names the others as
    /// not made.
    #[arg(long, value_delimiter = ',')]
    pub figures: Vec<String>,
}

fn execution(c: &Common, slurm: bool) -> Result<Execution, String> {
    if c.jobs == Some(0) {
        return Err("--jobs = 0: must be at least 1".into());
    }
    Ok(Execution {
        jobs: c
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        slurm,
        quiet: c.quiet,
    })
}

fn report(w: &Written) {
    eprintln!(
        "actinet: figure: {} -> {}, {}, {} ({} rows)",
        w.name,
        w.png.display(),
        w.svg.display(),
        w.csv.display(),
        w.rows
    );
}

/// Runs `actinet figure`.
pub fn figure_command(a: FigureArgs) -> Result<(), String> {
    let exec = execution(&a.common, a.slurm)?;
    let (out, scale) = (&a.common.out, a.common.scale);
    if a.name == "all" {
        let (written, _, failed) = make_all(out, scale, &exec, None)?;
        written.iter().for_each(report);
        if a.slurm {
            eprintln!(
                "actinet: figure: all: submit the scripts above, then rerun this command \
                 without --slurm to draw the figures"
            );
        }
        return match failed.len() {
            0 => Ok(()),
            n => Err(format!("{n} figure(s) not drawn (see above)")),
        };
    }
    if !FIGURES.iter().any(|(n, _)| *n == a.name) {
        super::study_of(&a.name, scale)?;
    }
    match make(&a.name, out, scale, &exec)? {
        Some(w) => report(&w),
        None => eprintln!(
            "actinet: figure: {}: submit the script(s) above, then rerun this command without \
             --slurm to draw it",
            a.name
        ),
    }
    Ok(())
}

/// Runs `actinet reproduce`.
pub fn reproduce_command(a: ReproduceArgs) -> Result<(), String> {
    let exec = execution(&a.common, false)?;
    let (out, scale) = (&a.common.out, a.common.scale);
    let markdown = a
        .markdown
        .clone()
        .unwrap_or_else(|| out.join("REPRODUCTION.md"));
    let started = std::time::Instant::now();
    let only = (!a.figures.is_empty()).then_some(a.figures.as_slice());
    let (written, times, failed) = make_all(out, scale, &exec, only)?;
    let skipped: Vec<&str> = super::FIGURES
        .iter()
        .map(|(n, _)| *n)
        .filter(|n| *n != "all" && only.is_some_and(|o| !o.iter().any(|x| x == n)))
        .collect();
    let text = super::reproduce::render(
        &written,
        &skipped,
        &times,
        &failed,
        scale,
        out,
        &markdown,
        started.elapsed().as_secs_f64(),
    );
    crate::output::atomic::write_atomic(&markdown, text.as_bytes()).map_err(|e| e.to_string())?;
    eprintln!(
        "actinet: reproduce: {} figures, {} -> {}",
        written.len(),
        out.display(),
        markdown.display()
    );
    Ok(())
}
