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
#[derive(Debug, Default, Serialize, Deserialize)]
pub struct ContactForces {
    /// (key, column force in pN, or pN·µm for an angular spring), ascending by key; stored as
    /// flat JSON arrays `[id_a, vertex_a, id_b, vertex_b, component, force]`.
    entries: Vec<Entry>,
    /// Scratch of [`ContactForces::replace`] (the unsorted forces, the counts per first id
    /// and their fill cursors), kept for its storage only.
    #[serde(skip)]
    scratch: Vec<Entry>,
    #[serde(skip)]
    starts: Vec<u32>,
    #[serde(skip)]
    fill: Vec<u32>,
}

impl PartialEq for ContactForces {
    fn eq(&self, other: &Self) -> bool {
        self.entries == other.entries
    }
}

/// A kept force: its key's five fields, then the force.
type Entry = (u64, u32, u64, u32, u8, f64);

impl Clone for ContactForces {
    fn clone(&self) -> Self {
        ContactForces {
            entries: self.entries.clone(),
            ..Default::default()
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
    /// Forces whose filament ids are dense enough to index (as a run's are) are sorted by a
    /// counting pass over the first id, then within each id: the same order as one sort.
    pub fn replace(
        &mut self,
        forces: impl Iterator<Item = (ForceKey, f64)>,
        pool: Option<&rayon::ThreadPool>,
    ) {
        self.scratch.clear();
        self.scratch
            .extend(forces.map(|((a, i, b, j, c), f)| (a, i, b, j, c, f)));
        let ids = self.scratch.iter().map(|e| e.0 + 1).max().unwrap_or(0);
        if ids <= (MAX_INDEX_PER_ENTRY * self.scratch.len() + 1024) as u64 {
            self.sort_by_first_id(ids as usize);
        } else {
            std::mem::swap(&mut self.entries, &mut self.scratch);
            match pool {
                Some(p) => p.install(|| self.entries.par_sort_unstable_by(order)),
                None => self.entries.sort_unstable_by(order),
            }
        }
        self.entries.dedup_by_key(|e| key(e));
    }

    /// Sorts `scratch` into `entries`: counted by the first id (below `ids`), then each id's
    /// few entries sorted in place.
    fn sort_by_first_id(&mut self, ids: usize) {
        let starts = &mut self.starts;
        starts.clear();
        starts.resize(ids + 1, 0);
        for e in &self.scratch {
            starts[e.0 as usize + 1] += 1;
        }
        for i in 0..ids {
            starts[i + 1] += starts[i];
        }
        self.entries.clear();
        self.entries
            .resize(self.scratch.len(), (0, 0, 0, 0, 0, 0.0));
        let fill = &mut self.fill;
        fill.clear();
        fill.extend_from_slice(&starts[..ids]);
        for e in &self.scratch {
            let slot = &mut fill[e.0 as usize];
            self.entries[*slot as usize] = *e;
            *slot += 1;
        }
        for w in starts.windows(2) {
            self.entries[w[0] as usize..w[1] as usize].sort_unstable_by(order);
        }
    }

    /// The force kept under `k`, if any.
    pub fn get(&self, k: ForceKey) -> Option<f64> {
        find(&self.entries, k)
    }

    /// The forces indexed by the filament id of their first end, the index built into
    /// `starts` (its storage reused): each lookup then searches only that filament's few
    /// forces instead of all of them, and finds what [`ContactForces::get`] finds.
    pub fn lookup<'a>(&'a self, starts: &'a mut Vec<u32>) -> Lookup<'a> {
        starts.clear();
        // filament ids are handed out in sequence, so the index is as long as the ids a
        // run has created; past that (ids from elsewhere) every lookup searches everything
        let ids = self.entries.last().map_or(0, |e| e.0 + 1);
        if ids <= (MAX_INDEX_PER_ENTRY * self.entries.len() + 1024) as u64 {
            starts.reserve(ids as usize + 1);
            let mut next = 0;
            for (i, e) in self.entries.iter().enumerate() {
                while next <= e.0 {
                    starts.push(i as u32);
                    next += 1;
                }
            }
            starts.push(self.entries.len() as u32);
        }
        Lookup {
            entries: &self.entries,
            starts,
        }
    }
}

/// Longest index of [`ContactForces::lookup`], in ids per kept force.
const MAX_INDEX_PER_ENTRY: usize = 16;

/// The kept forces with an index by the filament id of their first end
/// ([`ContactForces::lookup`]).
pub struct Lookup<'a> {
    entries: &'a [Entry],
    /// Per filament id, where its forces begin (and, last, the end of all): empty when the
    /// ids are too sparse to index.
    starts: &'a [u32],
}

impl Lookup<'_> {
    /// The force kept under `k`, if any.
    pub fn get(&self, k: ForceKey) -> Option<f64> {
        if self.starts.is_empty() {
            return find(self.entries, k);
        }
        let id = usize::try_from(k.0).ok()?;
        if id + 1 >= self.starts.len() {
            return None;
        }
        let range = self.starts[id] as usize..self.starts[id + 1] as usize;
        find(&self.entries[range], k)
    }
}

/// The force under `k` among `entries` (sorted by key, each key once).
fn find(entries: &[Entry], k: ForceKey) -> Option<f64> {
    entries
        .binary_search_by(|e| key(e).cmp(&k))
        .ok()
        .map(|i| entries[i].5)
}

fn key(e: &Entry) -> ForceKey {
    (e.0, e.1, e.2, e.3, e.4)
}

/// The order of the kept forces: by key, then by force (of a repeated key the first, the
/// smallest, stays).
fn order(x: &Entry, y: &Entry) -> std::cmp::Ordering {
    key(x).cmp(&key(y)).then(x.5.total_cmp(&y.5))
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

    use proptest::prelude::*;

    proptest! {
        /// The indexed lookup finds exactly what the search over all forces finds, for kept
        /// keys and for keys that are not kept (ids beyond the last, between, and before).
        #[test]
        fn the_index_finds_what_the_full_search_finds(
            kept in prop::collection::vec(((0u64..40, 0u32..4, 0u64..40, 0u32..4, 0u8..7), -5.0..5.0f64), 0..200),
            probes in prop::collection::vec((0u64..45, 0u32..4, 0u64..45, 0u32..4, 0u8..7), 1..100),
        ) {
            let mut f = ContactForces::default();
            f.replace(kept.iter().copied(), None);
            let mut starts = Vec::new();
            let lookup = f.lookup(&mut starts);
            for (k, _) in &kept {
                prop_assert_eq!(lookup.get(*k), f.get(*k));
                prop_assert!(lookup.get(*k).is_some());
            }
            for k in probes {
                prop_assert_eq!(lookup.get(k), f.get(k));
            }
        }
    }

    proptest! {
        /// The sort by first id keeps what one sort of all the forces keeps, repeated keys
        /// (with different or equal forces) and sparse ids included.
        #[test]
        fn the_counting_sort_keeps_what_one_sort_keeps(
            forces in prop::collection::vec(((0u64..30, 0u32..3, 0u64..30, 0u32..3, 0u8..7), -2i8..3), 0..300),
            sparse in any::<bool>(),
        ) {
            let shift = if sparse { 1u64 << 40 } else { 0 };
            let forces: Vec<(ForceKey, f64)> = forces
                .into_iter()
                .map(|((a, i, b, j, c), f)| ((a + shift, i, b, j, c), f as f64 * 0.5))
                .collect();
            let mut f = ContactForces::default();
            f.replace(forces.iter().copied(), None);
            let mut expected: Vec<Entry> = forces
                .iter()
                .map(|&((a, i, b, j, c), x)| (a, i, b, j, c, x))
                .collect();
            expected.sort_by(order);
            expected.dedup_by_key(|e| key(e));
            prop_assert_eq!(&f.entries, &expected);
        }
    }

    /// Ids too sparse to index fall back to the full search.
    #[test]
    fn sparse_ids_are_found_without_an_index() {
        let mut f = ContactForces::default();
        f.replace([((1 << 40, 0, 1 << 41, 0, 0), 2.5)].into_iter(), None);
        let mut starts = Vec::new();
        let lookup = f.lookup(&mut starts);
        assert_eq!(lookup.get((1 << 40, 0, 1 << 41, 0, 0)), Some(2.5));
        assert_eq!(lookup.get((3, 0, 4, 0, 0)), None);
    }
}
