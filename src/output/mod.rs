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
