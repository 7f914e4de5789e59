//! Validation suites against the closed forms of REFERENCE.md (see the modules).

mod steric;
