//! The warm start of a step's contact-space solve (`solver.warm_start`): each coupling starts
//! from the force the same coupling had at the end of the last step. A coupling is recognised
//! by its kind and its two ends, each a filament id and a vertex counted from that filament's
//! minus end, which growth, nucleation and the removal of other filaments leave in place (a
//! growing filament's vertices are re-spaced along it, so a contact near its plus end may
//! be matched to a neighbouring segment's: a worse start, never a wrong result).

use super::coupling::{Coupling, CouplingKind};
use crate::model::contact_forces::ForceKey;
use crate::model::{ContactForces, Filament};
use rayon::prelude::*;

/// Components of a coupling's column force: 1 for rank one, 3 for isotropic.
fn components(cp: &Coupling) -> u8 {
    match cp.kind {
        CouplingKind::RankOne => 1,
        CouplingKind::Isotropic => 3,
    }
}

/// The key of component `axis` of `cp` among `filaments` (the step's layout). The ends are
/// the first vertex and the one before last: the first vertices of a steric contact's two
/// segments and of an angular spring's two segments, the daughter's minus end and the mother
/// segment of a zero-length spring.
fn key(cp: &Coupling, axis: u8, filaments: &[Filament]) -> ForceKey {
    let end = |a: usize| {
        let f = &filaments[cp.filament[a] as usize];
        (f.id, cp.vertex[a] - f.first)
    };
    let (p, q) = (end(0), end(cp.len as usize - 2));
    let ((ia, va), (ib, vb)) = if p <= q { (p, q) } else { (q, p) };
    let component = match (cp.kind, cp.unilateral) {
        (CouplingKind::RankOne, true) => 0,
        (CouplingKind::Isotropic, _) => 3 + axis,
        (CouplingKind::RankOne, false) => 6,
    };
    (ia, va, ib, vb, component)
}

/// Couplings per job of the parallel lookup: enough that dispatch costs little, few enough
/// that the two threads share the work evenly.
const LOOKUP_CHUNK: usize = 2048;

/// Per coupling of `couplings` (built on `filaments`), the force it had at the end of the last
/// step, or 0 (a new coupling), into `out` (`index`: scratch of the lookup); on `pool` when there are several chunks (each
/// entry is looked up on its own, so the result does not depend on the threads).
pub fn recall(
    kept: &ContactForces,
    couplings: &[Coupling],
    filaments: &[Filament],
    out: &mut Vec<[f64; 3]>,
    index: &mut Vec<u32>,
    pool: Option<&rayon::ThreadPool>,
) {
    let kept = kept.lookup(index);
    let force_of = |cp: &Coupling| {
        let mut force = [0.0; 3];
        for axis in 0..components(cp) {
            force[axis as usize] = kept.get(key(cp, axis, filaments)).unwrap_or(0.0);
        }
        force
    };
    out.clear();
    out.resize(couplings.len(), [0.0; 3]);
    let lookup = |(out, couplings): (&mut [[f64; 3]], &[Coupling])| {
        for (o, cp) in out.iter_mut().zip(couplings) {
            *o = force_of(cp);
        }
    };
    match pool {
        Some(p) if couplings.len() > LOOKUP_CHUNK => p.install(|| {
            out.par_chunks_mut(LOOKUP_CHUNK)
                .zip(couplings.par_chunks(LOOKUP_CHUNK))
                .for_each(lookup)
        }),
        _ => lookup((out, couplings)),
    }
}

/// Keeps the end-of-step `forces` of `couplings` (built on `filaments`) for the next step,
/// sorting them on `pool` if given.
pub fn remember(
    kept: &mut ContactForces,
    couplings: &[Coupling],
    forces: &[[f64; 3]],
    filaments: &[Filament],
    pool: Option<&rayon::ThreadPool>,
) {
    kept.replace(
        couplings
            .iter()
            .zip(forces)
            .filter(|(cp, _)| cp.active)
            .flat_map(|(cp, f)| {
                (0..components(cp)).map(move |axis| (key(cp, axis, filaments), f[axis as usize]))
            }),
        pool,
    );
}
