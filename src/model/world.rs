//! The world: all filaments and their vertices in flat arrays, the lid, the clock.

use super::Filament;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Complete simulation state (what a checkpoint stores).
#[derive(Debug, Serialize, Deserialize)]
pub struct World {
    /// Steps taken.
    pub step: u64,
    /// Vertex positions of all filaments (µm), filament after filament in `filaments` order.
    pub positions: Vec<Vector3<f64>>,
    /// Filaments, sorted by id.
    pub filaments: Vec<Filament>,
    /// Id the next new filament gets.
    pub next_filament_id: u64,
    /// Lid height z_top (µm), when the scene has a piston.
    pub lid_height: Option<f64>,
    /// Nucleators, sorted by id.
    pub nucleators: Vec<crate::model::Nucleator>,
    /// Id the next new nucleator gets.
    pub next_nucleator_id: u64,
    /// The nucleator-creation stream.
    pub creation_rng: Option<rand_chacha::ChaCha8Rng>,
    /// The couplings' forces at the end of the last step, where the next step's solve starts
    /// (`solver.warm_start`; empty without it, and in checkpoints written before it existed).
    #[serde(default)]
    pub contact_forces: crate::model::ContactForces,
}

impl Clone for World {
    fn clone(&self) -> Self {
        let mut w = World {
            step: 0,
            positions: Vec::new(),
            filaments: Vec::new(),
            next_filament_id: 0,
            lid_height: None,
            nucleators: Vec::new(),
            next_nucleator_id: 0,
            creation_rng: None,
            contact_forces: Default::default(),
        };
        w.clone_from(self);
        w
    }

    /// Copies field by field into the existing storage (no allocation where it suffices).
    fn clone_from(&mut self, source: &Self) {
        self.step = source.step;
        self.positions.clone_from(&source.positions);
        self.filaments.clone_from(&source.filaments);
        self.next_filament_id = source.next_filament_id;
        self.lid_height = source.lid_height;
        self.nucleators.clone_from(&source.nucleators);
        self.next_nucleator_id = source.next_nucleator_id;
        self.creation_rng.clone_from(&source.creation_rng);
        self.contact_forces.clone_from(&source.contact_forces);
    }
}

impl World {
    /// Total contour length of all filaments (µm), summed in filament order; +0 without
    /// filaments (`Iterator::sum` of no f64 gives −0, written "-0").
    pub fn polymer_length(&self) -> f64 {
        self.filaments.iter().fold(0.0, |a, f| a + f.length)
    }

    /// Highest vertex z (µm), 0 without vertices.
    pub fn top(&self) -> f64 {
        self.positions.iter().map(|p| p.z).fold(0.0, f64::max)
    }

    /// Index of the filament with id `id` in `filaments` (they are sorted by id).
    pub fn filament_index(&self, id: u64) -> Option<usize> {
        self.filaments.binary_search_by_key(&id, |f| f.id).ok()
    }

    /// Recomputes `first` of every filament from the vertex counts (after a topology change).
    pub fn reindex(&mut self) {
        let mut first = 0u32;
        for f in &mut self.filaments {
            f.first = first;
            first += f.vertex_count;
        }
        debug_assert_eq!(first as usize, self.positions.len());
    }

    /// FNV-1a digest of the bit patterns of the state (positions, lengths, lid): two runs
    /// that agree bit for bit have equal digests.
    pub fn digest(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |x: u64| {
            for b in x.to_le_bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        };
        eat(self.step);
        for p in &self.positions {
            eat(p.x.to_bits());
            eat(p.y.to_bits());
            eat(p.z.to_bits());
        }
        for f in &self.filaments {
            eat(f.id);
            eat(f.length.to_bits());
        }
        eat(self.lid_height.unwrap_or(f64::NAN).to_bits());
        h
    }
}
