//! Error types of the library. Every error a user can cause names what to change.

use std::path::PathBuf;
use thiserror::Error;

/// A scene file (or a `--set` override) that cannot be run.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{file}: cannot read the scene: {reason}")]
    Io { file: String, reason: String },
    /// TOML syntax, an unknown key or a wrong type, as reported by the parser.
    #[error("{file}: {message}")]
    Parse { file: String, message: String },
    /// A value outside its allowed range, or keys that contradict each other.
    #[error("{file}: {key} = {value}: {allowed}")]
    Invalid {
        file: String,
        key: String,
        value: String,
        allowed: String,
    },
    /// A malformed `--set KEY=VALUE` argument.
    #[error("--set {arg}: {reason}")]
    Override { arg: String, reason: String },
}

/// The run became numerically unstable or the solver failed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum NumericsError {
    /// A position or force is not finite, or a vertex moved absurdly far in one step.
    #[error(
        "numerically unstable at t = {time} s (step {step}): {what} (filament {filament}); \
         likely cause: {cause}; try run.dt = {suggested_dt}"
    )]
    Unstable {
        time: f64,
        step: u64,
        filament: u64,
        what: String,
        cause: String,
        suggested_dt: f64,
    },
    /// An observable of `timeseries.csv` came out infinite or NaN (it is not written).
    #[error(
        "timeseries column {column} = {value} at t = {time} s (step {step}) is not finite; \
         likely cause: {cause}"
    )]
    NonFinite {
        time: f64,
        step: u64,
        column: String,
        value: f64,
        cause: String,
    },
    /// The iterative solver did not reach its tolerance.
    #[error(
        "solver did not converge at t = {time} s (step {step}): the conjugate gradient over the \
         filaments coupled by contacts and branch links left residual {residual:e} after \
         {iterations} iterations (solver.tolerance = {tolerance:e}); likely cause: stiff \
         couplings for the time step; try a smaller run.dt or a larger solver.max_iterations"
    )]
    NoConvergence {
        time: f64,
        step: u64,
        iterations: u32,
        residual: f64,
        tolerance: f64,
    },
}

/// Anything that stops `actinet run`.
#[derive(Debug, Error)]
pub enum RunError {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Numerics(#[from] NumericsError),
    /// Output could not be written (full disk, read-only folder, ...).
    #[error("cannot write {path}: {reason}")]
    Output { path: PathBuf, reason: String },
    /// A checkpoint that cannot be resumed (missing, torn, foreign, or the run is over).
    #[error("cannot resume from {path}: {reason}")]
    Checkpoint { path: PathBuf, reason: String },
    /// A command-line argument outside its allowed range.
    #[error("{arg} {value}: {allowed}")]
    Argument {
        arg: String,
        value: String,
        allowed: String,
    },
}

impl RunError {
    /// Wraps an I/O error with the path it concerns.
    pub fn output(path: impl Into<PathBuf>, err: impl std::fmt::Display) -> Self {
        RunError::Output {
            path: path.into(),
            reason: err.to_string(),
        }
    }
}
