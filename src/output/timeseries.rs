//! `timeseries.csv` and `positions.csv`.

use crate::engine::simulation::Observables;
use crate::error::RunError;
use crate::model::World;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Column names of `timeseries.csv`, in order.
pub const TIMESERIES_COLUMNS: [&str; 15] = [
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
    "lid_stress_mean",
    "bottom_stress_mean",
    "crossings",
];

/// An output file that grows by whole rows; it can be cut back to a recorded length and
/// continued (a resumed run), and tells its durable length (a checkpoint).
pub(crate) struct Appender {
    pub(crate) path: PathBuf,
    pub(crate) out: BufWriter<File>,
}

impl Appender {
    /// Creates (truncates) `path` and writes `header` as its first line.
    pub(crate) fn create(path: PathBuf, header: &str) -> Result<Self, RunError> {
        let file = File::create(&path).map_err(|e| RunError::output(&path, e))?;
        let mut a = Appender {
            path,
            out: BufWriter::new(file),
        };
        writeln!(a.out, "{header}").map_err(|e| RunError::output(&a.path, e))?;
        Ok(a)
    }

    /// Opens an existing `path`, cuts it back to `len` bytes (the rows a kill left after the
    /// checkpoint go) and continues there. A file shorter than `len` lost rows the checkpoint
    /// counts: an error, never a silent gap.
    pub(crate) fn reopen(path: PathBuf, len: u64) -> Result<Self, RunError> {
        let mut file = std::fs::OpenOptions::new()
            .write(true)
            .open(&path)
            .map_err(|e| RunError::output(&path, e))?;
        let have = file
            .metadata()
            .map_err(|e| RunError::output(&path, e))?
            .len();
        if have < len {
            return Err(RunError::output(
                &path,
                format!(
                    "it holds {have} bytes but the checkpoint recorded {len}: rows written                      before the checkpoint are missing"
                ),
            ));
        }
        file.set_len(len)
            .and_then(|()| file.seek(SeekFrom::Start(len)).map(|_| ()))
            .map_err(|e| RunError::output(&path, e))?;
        Ok(Appender {
            path,
            out: BufWriter::new(file),
        })
    }

    fn flush(&mut self) -> Result<(), RunError> {
        self.out
            .flush()
            .map_err(|e| RunError::output(&self.path, e))
    }

    /// Flushes, syncs the data to disk and returns the file length (bytes).
    pub(crate) fn durable_len(&mut self) -> Result<u64, RunError> {
        self.flush()?;
        let file = self.out.get_mut();
        file.sync_data()
            .and_then(|()| file.stream_position())
            .map_err(|e| RunError::output(&self.path, e))
    }

    /// Flushes to disk, reporting any write error.
    pub(crate) fn finish(mut self) -> Result<(), RunError> {
        self.flush()?;
        self.out
            .get_ref()
            .sync_all()
            .map_err(|e| RunError::output(&self.path, e))
    }
}

/// Appends one row per sample to `timeseries.csv`, flushed as it is written.
pub struct TimeseriesWriter(Appender);

impl TimeseriesWriter {
    /// Creates the file and writes the header.
    pub fn create(dir: &Path) -> Result<Self, RunError> {
        Appender::create(dir.join("timeseries.csv"), &TIMESERIES_COLUMNS.join(",")).map(Self)
    }

    /// Continues an existing file after its first `len` bytes (see [`Self::durable_len`]).
    pub fn reopen(dir: &Path, len: u64) -> Result<Self, RunError> {
        Appender::reopen(dir.join("timeseries.csv"), len).map(Self)
    }

    /// Writes one row.
    pub fn write(&mut self, o: &Observables) -> Result<(), RunError> {
        let a = &mut self.0;
        writeln!(
            a.out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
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
            o.nucleators_branched,
            o.lid_stress_mean,
            o.bottom_stress_mean,
            // empty where crossings are not counted
            o.crossings.map_or(String::new(), |c| c.to_string())
        )
        .map_err(|e| RunError::output(&a.path, e))?;
        // flushed per row, so a long run can be followed (`tail -f`) and a killed one keeps
        // every sample it reached
        a.flush()
    }

    /// Bytes written so far, synced to disk (what a checkpoint records).
    pub fn durable_len(&mut self) -> Result<u64, RunError> {
        self.0.durable_len()
    }

    /// Flushes to disk, reporting any write error.
    pub fn finish(self) -> Result<(), RunError> {
        self.0.finish()
    }
}

/// Appends every vertex at every sample to `positions.csv`.
pub struct PositionsWriter(Appender);

impl PositionsWriter {
    /// Creates the file and writes the header `time,filament,vertex,x,y,z,birth_time`
    /// (docs/scene.md's columns, then the filament's creation time in s, added for
    /// `actinet export`).
    pub fn create(dir: &Path) -> Result<Self, RunError> {
        Appender::create(
            dir.join("positions.csv"),
            "time,filament,vertex,x,y,z,birth_time",
        )
        .map(Self)
    }

    /// Continues an existing file after its first `len` bytes (see [`Self::durable_len`]).
    pub fn reopen(dir: &Path, len: u64) -> Result<Self, RunError> {
        Appender::reopen(dir.join("positions.csv"), len).map(Self)
    }

    /// Writes all vertices of `world` at time `time`; vertex 0 is the minus end.
    pub fn write(&mut self, time: f64, world: &World) -> Result<(), RunError> {
        let a = &mut self.0;
        for f in &world.filaments {
            for (k, p) in world.positions[f.range()].iter().enumerate() {
                writeln!(
                    a.out,
                    "{time},{},{k},{},{},{},{}",
                    f.id, p.x, p.y, p.z, f.birth_time
                )
                .map_err(|e| RunError::output(&a.path, e))?;
            }
        }
        Ok(())
    }

    /// Bytes written so far, synced to disk (what a checkpoint records).
    pub fn durable_len(&mut self) -> Result<u64, RunError> {
        self.0.durable_len()
    }

    /// Flushes to disk, reporting any write error.
    pub fn finish(self) -> Result<(), RunError> {
        self.0.finish()
    }
}
