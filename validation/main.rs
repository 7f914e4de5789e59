//! Validation suites against the closed forms of REFERENCE.md (see the modules).

mod network;
mod network_common;
mod steric;
