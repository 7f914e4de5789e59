//! Forces of the model, one term per module. Each term gives its energy (pN·µm), its forces
//! (pN, minus the gradient of the energy) and its stiffness (the Jacobian of minus the force,
//! pN/µm) for the implicit step.

pub mod axial;
pub mod bending;
pub mod branch;
pub mod confinement;
pub mod constraints;
pub mod drag;
pub mod ratchet;
pub mod steric;
