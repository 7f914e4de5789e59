//! `actinet plot DIR`: redraws a run's `overview.png` from its `timeseries.csv`.

use std::path::PathBuf;

/// Arguments of `actinet plot`.
#[derive(Debug, clap::Args)]
pub struct PlotArgs {
    /// Run folder (holds timeseries.csv).
    pub dir: PathBuf,
    /// Also write overview.svg.
    #[arg(long)]
    pub svg: bool,
}

/// Runs `actinet plot`.
pub fn plot_command(args: PlotArgs) -> Result<(), String> {
    let fig = super::overview::overview_figure(&args.dir).map_err(|e| e.to_string())?;
    let png = args.dir.join("overview.png");
    fig.save_png(&png).map_err(|e| e.to_string())?;
    println!("-> {}", png.display());
    if args.svg {
        let svg = args.dir.join("overview.svg");
        fig.save_svg(&svg).map_err(|e| e.to_string())?;
        println!("-> {}", svg.display());
    }
    Ok(())
}
