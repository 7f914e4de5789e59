//! The couplings' forces at the end of the last step, kept as the start of the next step's
//! contact-space solve (`solver.warm_start`). They decide nothing but where the conjugate
//! gradient starts, yet that decides the bits of every later state, so they are part of the
//! state a checkpoint stores.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Which coupling a force belongs to, independent of the step's vertex numbering: the
/// filament id and the vertex (counted from the minus end) of each of its two ends, the
/// smaller end first, and the component (0 a steric contact, 3–5 the x, y, z components of a
/// branch's zero-length spring, 6 its angular spring).
pub type ForceKey = (u64, u32, u64, u32, u8);

/// The forces, sorted by key, each key once.
#[derive(Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactForces {
    /// (key, column force in pN, or pN·µm for an angular spring), ascending by key; stored as
    /// flat JSON arrays `[id_a, vertex_a, id_b, vertex_b, component, force]`.
    entries: Vec<Entry>,
}

/// A kept force: its key's five fields, then the force.
type Entry = (u64, u32, u64, u32, u8, f64);

impl Clone for ContactForces {
    fn clone(&self) -> Self {
        ContactForces {
            entries: self.entries.clone(),
        }
    }

    /// Copies into the existing storage (no allocation where it suffices).
    fn clone_from(&mut self, source: &Self) {
        self.entries.clone_from(&source.entries);
    }
}

impl ContactForces {
    /// Forgets every force.
    pub fn clear(&mut self) {
        self.entries.clear();
    }

    /// Number of forces kept.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when no force is kept.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Replaces the forces by `forces` (any order; of a repeated key the smallest force is
    /// kept), reusing the storage; sorts them on `pool` if given. Entries the order cannot
    /// tell apart are bit-identical, so the result does not depend on the threads.
    pub fn replace(
        &mut self,
        forces: impl Iterator<Item = (ForceKey, f64)>,
        pool: Option<&rayon::ThreadPool>,
    ) {
        self.entries.clear();
        self.entries
            .extend(forces.map(|((a, i, b, j, c), f)| (a, i, b, j, c, f)));
        let order = |x: &Entry, y: &Entry| key(x).cmp(&key(y)).then(x.5.total_cmp(&y.5));
        match pool {
            Some(p) => p.install(|| self.entries.par_sort_unstable_by(order)),
            None => self.entries.sort_unstable_by(order),
        }
        self.entries.dedup_by_key(|e| key(e));
    }

    /// The force kept under `k`, if any.
    pub fn get(&self, k: ForceKey) -> Option<f64> {
        self.entries
            .binary_search_by(|e| key(e).cmp(&k))
            .ok()
            .map(|i| self.entries[i].5)
    }
}

fn key(e: &Entry) -> ForceKey {
    (e.0, e.1, e.2, e.3, e.4)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_kept_force_is_found_under_its_key_and_only_there() {
        let mut f = ContactForces::default();
        f.replace(
            [
                ((3, 1, 7, 2, 0), -0.5),
                ((1, 0, 2, 4, 6), 2.0),
                ((1, 0, 2, 4, 3), 1.0),
            ]
            .into_iter(),
            None,
        );
        assert_eq!(f.len(), 3);
        assert_eq!(f.get((3, 1, 7, 2, 0)), Some(-0.5));
        assert_eq!(f.get((1, 0, 2, 4, 6)), Some(2.0));
        assert_eq!(f.get((1, 0, 2, 4, 3)), Some(1.0));
        assert_eq!(f.get((1, 0, 2, 4, 4)), None);
        assert_eq!(f.get((7, 2, 3, 1, 0)), None);
    }

    #[test]
    fn a_repeated_key_keeps_one_force_whatever_the_order() {
        let forces = [((1, 0, 2, 0, 0), 3.0), ((1, 0, 2, 0, 0), -1.0)];
        let mut a = ContactForces::default();
        a.replace(forces.into_iter(), None);
        let mut b = ContactForces::default();
        b.replace(forces.into_iter().rev(), None);
        assert_eq!(a, b);
        assert_eq!(a.len(), 1);
        assert_eq!(a.get((1, 0, 2, 0, 0)), Some(-1.0));
    }
}
