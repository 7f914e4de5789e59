//! `actinet analyze DIR`: command-line arguments and the command.

use super::{analyze_run, AnalysisOptions};
use std::path::PathBuf;

/// Arguments of `actinet analyze`.
#[derive(Debug, clap::Args)]
pub struct AnalyzeArgs {
    /// Run folder (holds timeseries.csv and scene.toml).
    pub dir: PathBuf,
    /// Start of the velocity window for v_s (s).
    #[arg(long, default_value_t = 5.0)]
    pub window_start: f64,
    /// End of the velocity window for v_s (s).
    #[arg(long, default_value_t = 7.0)]
    pub window_end: f64,
    /// ρ_s is the mean density over this last stretch of the run (s).
    #[arg(long, default_value_t = 1.0)]
    pub density_window: f64,
    /// Start of the power-law fit window of h(t) and ρ(t) (s) [default: 1].
    #[arg(long)]
    pub fit_start: Option<f64>,
    /// End of the fit window (s) [default: the end of the run].
    #[arg(long)]
    pub fit_end: Option<f64>,
    /// Savitzky–Golay half-window (samples on each side).
    #[arg(long, default_value_t = 20)]
    pub sg_half_window: usize,
    /// Savitzky–Golay polynomial order.
    #[arg(long, default_value_t = 3)]
    pub sg_order: usize,
    /// Bootstrap resamples (without replacement) of each fit.
    #[arg(long, default_value_t = 300)]
    pub bootstrap: usize,
}

impl AnalyzeArgs {
    /// The library options these arguments stand for.
    pub fn options(&self) -> AnalysisOptions {
        AnalysisOptions {
            window_start: self.window_start,
            window_end: self.window_end,
            density_window: self.density_window,
            fit_start: self.fit_start,
            fit_end: self.fit_end,
            sg_half_window: self.sg_half_window,
            sg_order: self.sg_order,
            bootstrap_resamples: self.bootstrap,
            ..AnalysisOptions::default()
        }
    }
}

/// Runs `actinet analyze`: writes DIR/analysis.json and prints the table on stdout.
pub fn analyze_command(args: AnalyzeArgs) -> Result<(), String> {
    let a = analyze_run(&args.dir, &args.options()).map_err(|e| e.to_string())?;
    a.write(&args.dir).map_err(|e| e.to_string())?;
    print!("{}", a.table());
    println!("-> {}", args.dir.join("analysis.json").display());
    Ok(())
}
