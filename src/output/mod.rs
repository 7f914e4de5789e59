//! The files a run writes (docs/scene.md): `scene.toml`, `timeseries.csv`, `positions.csv`,
//! `layers.csv`, `summary.json`. Floats are written in Rust's shortest round-trip form, so the files are
//! exact and diffable.

pub mod atomic;
pub mod layers;
pub mod summary;
pub mod timeseries;

pub use layers::LayersWriter;
pub use summary::Summary;
pub use timeseries::{PositionsWriter, TimeseriesWriter};

/// What to change when a command given a run folder (`actinet analyze`, `plot`, `export`)
/// finds none of a run's files in `dir`.
pub fn not_a_run_folder(dir: &std::path::Path) -> String {
    format!(
        "{} must be the output folder of a run (the --out of `actinet run`)",
        dir.display()
    )
}
