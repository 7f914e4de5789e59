//! Validation suites: each test checks the simulator against a closed form of
//! `docs/model.md` (section named in the module docs), with fixed seeds and a tolerance
//! derived from the stated confidence.
//!
//! Run with `cargo test --release --test validation`.

mod common;

mod bending;
mod drag;
mod lid;
mod network;
mod network_common;
mod ratchet;
mod stall_thermal;
mod steric;
