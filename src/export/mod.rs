//! `actinet export DIR --vtk`: a run's `positions.csv` as VTK XML PolyData for ParaView.
//!
//! One `.vtp` file per sample in `DIR/vtk/` (`positions_000000.vtp`, …), each filament a
//! polyline cell through its vertices (minus end first), with cell data `filament_id` and
//! `birth_time` (s), and `DIR/vtk/positions.pvd`, the collection that gives every file its
//! simulated time, which ParaView opens as a time series. Values are written as ASCII in
//! Rust's shortest round-trip form, so a reader gets back exactly the numbers of
//! `positions.csv`. Each file is written under a temporary name and renamed.

pub mod cli;
mod vtk;

pub use vtk::{export_vtk, VtkExport};

use thiserror::Error;

/// Why an export failed.
#[derive(Debug, Error)]
pub enum ExportError {
    /// A file could not be read or written.
    #[error("{path}: {reason}")]
    Io { path: String, reason: String },
    /// `positions.csv` is missing a column or holds a malformed row.
    #[error("{path}: {reason}")]
    Data { path: String, reason: String },
}
