//! `actinet export DIR --vtk`: command-line arguments and the command.

use std::path::PathBuf;

/// Arguments of `actinet export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// Run folder (holds positions.csv).
    pub dir: PathBuf,
    /// Write VTK XML PolyData (.vtp per sample + positions.pvd) for ParaView.
    #[arg(long)]
    pub vtk: bool,
    /// Output folder [default: DIR/vtk].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `actinet export`.
pub fn export_command(args: ExportArgs) -> Result<(), String> {
    if !args.vtk {
        return Err("export: choose a format (--vtk)".into());
    }
    let out = args.out.clone().unwrap_or_else(|| args.dir.join("vtk"));
    let e = super::export_vtk(&args.dir, &out).map_err(|e| e.to_string())?;
    println!(
        "{} samples -> {} (open it in ParaView)",
        e.files.len(),
        e.collection.display()
    );
    Ok(())
}
