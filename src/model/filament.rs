//! One filament: a chain of vertices at equal spacing, minus end first.

use nalgebra::Vector3;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A filament. Its vertices live in [`crate::model::World::positions`], from index `first`,
/// `vertex_count` of them, vertex 0 at the minus end; all segments have length
/// `length / (vertex_count − 1)`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Filament {
    /// Stable identity, assigned in creation order; also addresses the thermal stream.
    pub id: u64,
    /// Index of vertex 0 in the world's vertex arrays (rebuilt at each topology change).
    pub first: u32,
    /// Number of vertices (≥ 2).
    pub vertex_count: u32,
    /// Contour length (µm).
    pub length: f64,
    /// Clamped minus end: unit direction of the first segment (vertices 0 and 1 are fixed).
    pub anchor: Option<Vector3<f64>>,
    /// Reached `filament.max_length`: neither grows nor shrinks any more.
    pub capped: bool,
    /// Simulated time of creation (s).
    pub birth_time: f64,
    /// The branch junction tying this filament's minus end to its mother, if it is a daughter.
    pub branch: Option<crate::model::BranchLink>,
    /// The filament's own thermal-noise stream.
    pub noise: ChaCha8Rng,
    /// Load the growth law sees (pN): the plus-end load averaged over the time of one
    /// monomer addition ([`crate::engine::growth::averaged_load`]); 0 for a new filament.
    #[serde(default)]
    pub growth_load: f64,
}

impl Filament {
    /// Segment length b = L/(n − 1) (µm).
    pub fn segment_length(&self) -> f64 {
        self.length / (self.vertex_count - 1) as f64
    }

    /// Range of this filament's vertices in the world arrays.
    pub fn range(&self) -> std::ops::Range<usize> {
        self.first as usize..(self.first + self.vertex_count) as usize
    }

    /// Number of vertices held fixed by the clamp (0 or 2).
    pub fn fixed_vertices(&self) -> usize {
        if self.anchor.is_some() {
            2
        } else {
            0
        }
    }
}

/// Number of vertices for a contour length at a target segmentation: segments as close to
/// `segmentation` as possible, at least one.
pub fn vertices_for(length: f64, segmentation: f64) -> u32 {
    ((length / segmentation).round().max(1.0) as u32) + 1
}
