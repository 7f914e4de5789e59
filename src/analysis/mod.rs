//! Estimators of the supplement applied to a run's outputs (`actinet analyze`): Savitzky–Golay
//! velocity, stationary velocity and density, drag stress, power-law and two-regime fits with
//! confidence intervals, and the paper's bootstrap without replacement.
//!
//! Units as everywhere: µm, s, pN (stress Pa).

pub mod bootstrap;
pub mod cli;
pub mod fit;
pub mod run;
pub mod savgol;
pub mod stationary;
pub mod table;

pub use bootstrap::{subsample_bootstrap, BootstrapOptions, BootstrapSummary};
pub use fit::{fit_broken_power_law, fit_power_law, BrokenPowerLawFit, PowerLawFit};
pub use run::{analyze_run, Analysis, AnalysisOptions};
pub use savgol::SavitzkyGolay;
pub use table::Table;

use thiserror::Error;

/// Why an analysis could not be made. Each names what to change.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum AnalysisError {
    /// A file could not be read or written.
    #[error("{path}: {reason}")]
    Io { path: String, reason: String },
    /// The data cannot support the estimate (missing column, non-positive values, ...).
    #[error("{0}")]
    Data(String),
    /// The run is too short (or has too few samples) for the estimate asked for.
    #[error("{what} needs {needed}; got {got}")]
    TooShort {
        what: String,
        needed: String,
        got: String,
    },
    /// An option with a value outside its range.
    #[error("{option} = {value}: {allowed}")]
    Option {
        option: String,
        value: String,
        allowed: String,
    },
}
