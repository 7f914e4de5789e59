//! The time stepper: a fixed sequence of stages per step.
//!
//! 1. **mechanics** ([`mechanics`]): the semi-implicit (linearised backward Euler) step of every
//!    filament, with wall contacts re-solved until the set of touching vertices is consistent
//!    with the end-of-step positions, then exact segment lengths restored;
//! 2. **measure**: σ_top and σ_bottom from the wall forces at the new positions, the load on
//!    every plus end;
//! 3. **growth** ([`growth`]): Brownian-ratchet assembly, capping, re-segmentation, removal;
//! 4. **lid** ([`lid`]): the numerical AFM moves the lid;
//! 5. **health**: non-finite values or runaway displacements stop the run with an error.

pub mod coupling;
pub mod growth;
pub mod lid;
pub mod mechanics;
pub mod nucleation;
pub mod setup;
pub mod simulation;
pub mod stability;

pub use simulation::{Simulation, StepReport};
