//! The state of a simulation: filaments, their vertices, the lid. Only this is persisted
//! (checkpoints); the engine's matrices and buffers are scratch rebuilt from it.

pub mod filament;
mod world;

pub use filament::Filament;
pub use world::World;
