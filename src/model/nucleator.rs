//! Branching nucleators (Arp2/3-like complexes activated on the bottom disk).

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The state of a nucleator (supplement, "Activation of nucleators").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum NucleatorState {
    /// FF: free, diffusing on the bottom disk at (x, y) (µm).
    Free { x: f64, y: f64 },
    /// AF: bound to filament `mother` at arc length `arclength` from its minus end (µm); it
    /// bound at (x, y) on the disk, where it is released if the mother disappears.
    Bound {
        mother: u64,
        arclength: f64,
        x: f64,
        y: f64,
    },
    /// AA: bound and nucleated; the daughter filament carries the branch link.
    Branched { mother: u64, daughter: u64 },
}

/// One nucleator.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Nucleator {
    /// Stable identity in creation order; addresses the nucleator's random stream.
    pub id: u64,
    pub state: NucleatorState,
    /// Its own random stream (diffusion, binding, nucleation, branch azimuth).
    pub rng: ChaCha8Rng,
}

/// The branch junction held by an AA nucleator, stored on the daughter: its minus end is tied
/// to the mother's point at `arclength` by a zero-length spring, and the angle between the two
/// filaments is held at the branch angle by an angular spring.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BranchLink {
    /// Id of the mother filament.
    pub mother: u64,
    /// Arc length of the junction on the mother, from its minus end (µm).
    pub arclength: f64,
}
