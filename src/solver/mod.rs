//! Linear algebra of the implicit step: banded Cholesky for one filament's block, and the
//! preconditioned conjugate gradient over the whole (steric-coupled) system.

pub mod banded;
pub mod cg;

pub use banded::BandedSpd;
