//! # actinet
//!
//! Deterministic Brownian-dynamics simulation of branched actin networks growing under load, after
//! Badaoui & Dmitrieff, *Force–velocity relationship in branched actin networks*.
//!
//! Filaments are chains of vertices with bending elasticity and inextensible segments, moving by
//! overdamped Langevin dynamics solved with a linearised backward-Euler (semi-implicit) step. They
//! are confined in a piston whose lid is moved by a numerical AFM to hold a constant stress, and
//! grow at their plus end by the Brownian-ratchet law.
//!
//! **Units**: µm, s, pN throughout (stress Pa = pN/µm², stiffness pN/µm, rigidity pN·µm²).
//!
//! **Reproducibility contract**: a run is a pure function of its resolved scene and seed. Every
//! random number comes from a ChaCha8 stream owned by one entity ([`rng`]); transcendental
//! functions in the physics use `libm`; reductions run in a fixed order; so outputs are
//! byte-identical for any `run.threads`.

pub mod accuracy;
pub mod analysis;
pub mod checkpoint;
pub mod engine;
pub mod error;
pub mod export;
pub mod figure;
pub mod model;
pub mod output;
pub mod physics;
pub mod plot;
pub mod rng;
pub mod run;
pub mod scene;
pub mod solver;
pub mod spatial;
pub mod stats;
pub mod sweep;
pub mod text;

/// This crate's version, stamped into every output.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
