//! The time stepper: a fixed sequence of stages per step.
//!
//! 1. **nucleation** ([`nucleation`]): nucleators are created, diffuse, bind and nucleate
//!    daughters;
//! 2. **mechanics** ([`mechanics`]): the semi-implicit (linearised backward Euler) step of all
//!    filaments together, with wall and steric contacts iterated until consistent with the
//!    end-of-step positions, then exact segment lengths restored;
//! 3. **health**: non-finite values, runaway displacements or a failed solve stop the run with
//!    an error;
//! 4. **crossings** ([`crossings`]): the steric pairs that passed through each other in the
//!    mechanics are counted;
//! 5. **growth** ([`growth`]): Brownian-ratchet assembly at the load each plus end felt in the
//!    mechanics, capping, re-segmentation, removal;
//! 6. **measure**: σ_top and σ_bottom from the wall penetrations at the end of the step;
//! 7. **lid** ([`lid`]): the numerical AFM or the force-loaded lid moves it.

pub mod coupling;
pub mod crossings;
pub mod growth;
pub mod lid;
pub mod mechanics;
pub mod nucleation;
pub mod setup;
pub mod simulation;
pub mod warm_start;

pub use simulation::{Simulation, StepReport};
