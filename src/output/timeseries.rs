//! `timeseries.csv` and `positions.csv`.

use crate::engine::simulation::Observables;
use crate::error::RunError;
use crate::model::World;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Column names of `timeseries.csv`, in order.
pub const TIMESERIES_COLUMNS: [&str; 12] = [
    "time",
    "height",
    "filaments",
    "polymer_length",
    "mean_length",
    "density",
    "lid_stress",
    "bottom_stress",
    "drag",
    "nucleators_free",
    "nucleators_bound",
    "nucleators_branched",
];

/// Appends one row per sample to `timeseries.csv`, flushed as it is written.
pub struct TimeseriesWriter {
    path: PathBuf,
    out: BufWriter<File>,
}

impl TimeseriesWriter {
    /// Creates the file and writes the header.
    pub fn create(dir: &Path) -> Result<Self, RunError> {
        let path = dir.join("timeseries.csv");
        let file = File::create(&path).map_err(|e| RunError::output(&path, e))?;
        let mut w = TimeseriesWriter {
            path,
            out: BufWriter::new(file),
        };
        let header = TIMESERIES_COLUMNS.join(",");
        writeln!(w.out, "{header}").map_err(|e| RunError::output(&w.path, e))?;
        Ok(w)
    }

    /// Writes one row.
    pub fn write(&mut self, o: &Observables) -> Result<(), RunError> {
        writeln!(
            self.out,
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            o.time,
            o.height,
            o.filaments,
            o.polymer_length,
            o.mean_length,
            o.density,
            o.lid_stress,
            o.bottom_stress,
            o.drag,
            o.nucleators_free,
            o.nucleators_bound,
            o.nucleators_branched
        )
        .map_err(|e| RunError::output(&self.path, e))?;
        // flushed per row, so a long run can be followed (`tail -f`) and a killed one keeps
        // every sample it reached
        self.out
            .flush()
            .map_err(|e| RunError::output(&self.path, e))
    }

    /// Flushes to disk, reporting any write error.
    pub fn finish(self) -> Result<(), RunError> {
        flush_and_sync(self.out, &self.path)
    }
}

/// Appends every vertex at every sample to `positions.csv`.
pub struct PositionsWriter {
    path: PathBuf,
    out: BufWriter<File>,
}

impl PositionsWriter {
    /// Creates the file and writes the header `time,filament,vertex,x,y,z,birth_time` (SCENE.md's
    /// columns, then the filament's creation time in s, added for `actinet export`).
    pub fn create(dir: &Path) -> Result<Self, RunError> {
        let path = dir.join("positions.csv");
        let file = File::create(&path).map_err(|e| RunError::output(&path, e))?;
        let mut w = PositionsWriter {
            path,
            out: BufWriter::new(file),
        };
        writeln!(w.out, "time,filament,vertex,x,y,z,birth_time")
            .map_err(|e| RunError::output(&w.path, e))?;
        Ok(w)
    }

    /// Writes all vertices of `world` at time `time`; vertex 0 is the minus end.
    pub fn write(&mut self, time: f64, world: &World) -> Result<(), RunError> {
        for f in &world.filaments {
            for (k, p) in world.positions[f.range()].iter().enumerate() {
                writeln!(
                    self.out,
                    "{time},{},{k},{},{},{},{}",
                    f.id, p.x, p.y, p.z, f.birth_time
                )
                .map_err(|e| RunError::output(&self.path, e))?;
            }
        }
        Ok(())
    }

    /// Flushes to disk, reporting any write error.
    pub fn finish(self) -> Result<(), RunError> {
        flush_and_sync(self.out, &self.path)
    }
}

/// Flushes a buffered file and syncs it to disk, naming the file in any error.
fn flush_and_sync(mut out: BufWriter<File>, path: &Path) -> Result<(), RunError> {
    out.flush().map_err(|e| RunError::output(path, e))?;
    out.get_ref()
        .sync_all()
        .map_err(|e| RunError::output(path, e))
}
