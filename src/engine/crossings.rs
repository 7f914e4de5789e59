//! Crossings: steric segment pairs that passed through each other within one step.
//!
//! A pair crossed when its closest points lie strictly inside both segments at the start and
//! at the end of the step and the separation between them (along the lines' common normal)
//! changed sign: the two segments went through each other rather than around an end. Every
//! pair of segments of different filaments that could have met during the step is examined,
//! with the motion taken as the straight line from the start to the end positions: the step's
//! contacts and candidates (within the search reach at its start), and the pairs of a segment
//! that moved more than half that reach with any segment near enough to meet it.

use super::coupling::{Candidate, Coupling};
use crate::model::World;
use crate::physics::steric::Separation;
use nalgebra::Vector3;

/// Scratch of [`Crossings::count`].
#[derive(Debug, Clone, Default)]
pub struct Crossings {
    /// Per vertex, how far it moved in the step (µm).
    moved: Vec<f64>,
    /// First vertex, filament index, and sweep (the farther end's move, µm) of every segment
    /// that moved more than half the search reach.
    fast: Vec<(u32, u32, f64)>,
}

impl Crossings {
    /// Counts the crossings of one step of `world` (its positions at the end of the
    /// mechanics) from the positions `start`, over the steric contacts of the step's search
    /// (`contacts`; other couplings are skipped), its candidates, both found within `reach`
    /// (µm) of each other at the start, and the pairs beyond `reach` that moved enough to
    /// meet.
    pub fn count(
        &mut self,
        start: &[Vector3<f64>],
        world: &World,
        contacts: &[Coupling],
        candidates: &[Candidate],
        reach: f64,
    ) -> u64 {
        let end = &world.positions;
        self.moved.clear();
        self.moved
            .extend(end.iter().zip(start).map(|(e, s)| (e - s).norm()));
        let moved = &self.moved;
        // no point of a segment moves further than its farther end
        let sweep = |v: u32| moved[v as usize].max(moved[v as usize + 1]);
        let mut crossings = 0;
        for cp in contacts.iter().filter(|c| c.unilateral) {
            if cp.side != Vector3::zeros() && cp.separation(end).crossed(&cp.side) {
                crossings += 1;
            }
        }
        for cand in candidates {
            let [a, b] = cand.vertex;
            // to cross, the two segments must meet on the way
            if cand.distance > sweep(a) + sweep(b) {
                continue;
            }
            if cand.side != Vector3::zeros() && cand.separation(end).crossed(&cand.side) {
                crossings += 1;
            }
        }
        // a pair starting beyond `reach` can meet only if one of its segments swept at least
        // half of it
        self.fast.clear();
        let mut largest: f64 = 0.0;
        for (fi, f) in world.filaments.iter().enumerate() {
            for v in f.range().start as u32..f.range().end as u32 - 1 {
                let s = sweep(v);
                largest = largest.max(s);
                if 2.0 * s >= reach {
                    self.fast.push((v, fi as u32, s));
                }
            }
        }
        for &(a, fa, sa) in &self.fast {
            let (p0, p1) = (&start[a as usize], &start[a as usize + 1]);
            let (mid_a, half_a) = ((p0 + p1) * 0.5, (p1 - p0).norm() * 0.5);
            for (fb, f) in world.filaments.iter().enumerate() {
                if fb as u32 == fa {
                    continue;
                }
                for b in f.range().start as u32..f.range().end as u32 - 1 {
                    // a pair of two fast segments is examined once, from the first
                    if b < a && 2.0 * sweep(b) >= reach {
                        continue;
                    }
                    let (q0, q1) = (&start[b as usize], &start[b as usize + 1]);
                    let mid_b = (q0 + q1) * 0.5;
                    let bound = half_a + (q1 - q0).norm() * 0.5 + sa + largest;
                    if (mid_a - mid_b).norm_squared() > bound * bound {
                        continue;
                    }
                    let before = Separation::of(p0, p1, q0, q1);
                    let distance = before.vector.norm();
                    if distance < reach || distance > sa + sweep(b) {
                        continue;
                    }
                    let (e0, e1, e2, e3) = (
                        &end[a as usize],
                        &end[a as usize + 1],
                        &end[b as usize],
                        &end[b as usize + 1],
                    );
                    let side = before.side();
                    if side != Vector3::zeros() && Separation::of(e0, e1, e2, e3).crossed(&side) {
                        crossings += 1;
                    }
                }
            }
        }
        crossings
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::coupling::CouplingKind;
    use crate::scene::Scene;

    fn contact(side: Vector3<f64>) -> Coupling {
        Coupling {
            kind: CouplingKind::RankOne,
            k: 1.0,
            len: 4,
            vertex: [0, 1, 2, 3],
            filament: [0, 0, 1, 1],
            grad: [Vector3::zeros(); 4],
            residual: Vector3::zeros(),
            unilateral: true,
            active: true,
            contact: 0.01,
            side,
            relinearized: 0,
        }
    }

    /// The pair of [`world`] as a candidate of the search, 12 nm apart with a above b.
    const CANDIDATE: Candidate = Candidate {
        vertex: [0, 2],
        filament: [0, 1],
        distance: 0.012,
        side: Vector3::new(0.0, 0.0, 1.0),
    };

    /// Two one-segment filaments: a along x at height `z`, shifted by `dy` along y, and b
    /// along y at height 0.
    fn world(z: f64, dy: f64) -> World {
        let text = "[[filaments]]\nminus_end = [-0.05, 0, 0.2]\ndirection = [1, 0, 0]\n\
                    length = 0.1\n[[filaments]]\nminus_end = [0, -0.05, 0.2]\n\
                    direction = [0, 1, 0]\nlength = 0.1\n[filament]\nsegmentation = 0.1\n";
        let (scene, _) = Scene::from_toml_str(text, "t").unwrap();
        let mut w = crate::engine::setup::initial_world(&scene);
        assert_eq!(w.positions.len(), 4);
        w.positions = vec![
            Vector3::new(-0.05, dy, z),
            Vector3::new(0.05, dy, z),
            Vector3::new(0.0, -0.05, 0.0),
            Vector3::new(0.0, 0.05, 0.0),
        ];
        w
    }

    fn count(start: &World, end: &World, contacts: &[Coupling], candidates: &[Candidate]) -> u64 {
        Crossings::default().count(&start.positions, end, contacts, candidates, 0.02)
    }

    #[test]
    fn a_segment_driven_through_another_counts_once() {
        let (start, end) = (world(0.008, 0.0), world(-0.008, 0.0));
        // as a contact of the search, as a candidate, and as a pair beyond the search reach
        assert_eq!(count(&start, &end, &[contact(Vector3::z())], &[]), 1);
        assert_eq!(count(&world(0.012, 0.0), &end, &[], &[CANDIDATE]), 1);
        assert_eq!(count(&world(0.04, 0.0), &world(-0.03, 0.0), &[], &[]), 1);
    }

    #[test]
    fn a_segment_that_glances_past_counts_nothing() {
        // a moves from above b to beside b's end and below it: around, not through
        let (start, end) = (world(0.012, 0.0), world(-0.008, 0.06));
        assert_eq!(count(&start, &end, &[], &[CANDIDATE]), 0);
        assert_eq!(count(&world(0.04, 0.0), &world(-0.03, 0.1), &[], &[]), 0);
        // a approaches without passing
        assert_eq!(count(&start, &world(0.002, 0.0), &[], &[CANDIDATE]), 0);
        // a contact whose closest point was at an end has no side to lose
        let end = world(-0.008, 0.0);
        assert_eq!(count(&start, &end, &[contact(Vector3::zeros())], &[]), 0);
    }
}
