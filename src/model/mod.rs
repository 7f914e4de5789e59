//! The state of a simulation: filaments, their vertices, the lid. Only this is persisted
//! (checkpoints); the engine's matrices and buffers are scratch rebuilt from it.

pub mod contact_forces;
pub mod filament;
pub mod nucleator;
mod world;

pub use contact_forces::ContactForces;
pub use filament::Filament;
pub use nucleator::{BranchLink, Nucleator, NucleatorState};
pub use world::World;
