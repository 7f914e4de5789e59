//! The warm start of a step's contact-space solve (`solver.warm_start`): each coupling starts
//! from the force the same coupling had at the end of the last step. A coupling is recognised
//! by its kind and its two ends, each a filament id and a vertex counted from that filament's
//! minus end, which growth, nucleation and the removal of other filaments leave in place (a
//! growing filament's vertices are re-spaced along it, so a contact near its plus end may
//! be matched to a neighbouring segment's: a worse start, never a wrong result).

use super::coupling::{Coupling, CouplingKind};
use crate::model::contact_forces::ForceKey;
use crate::model::{ContactForces, Filament};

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

/// Per coupling of `couplings` (built on `filaments`), the force it had at the end of the last
/// step, or 0 (a new coupling), into `out`.
pub fn recall(
    kept: &ContactForces,
    couplings: &[Coupling],
    filaments: &[Filament],
    out: &mut Vec<[f64; 3]>,
) {
    out.clear();
    out.extend(couplings.iter().map(|cp| {
        let mut force = [0.0; 3];
        for axis in 0..components(cp) {
            force[axis as usize] = kept.get(key(cp, axis, filaments)).unwrap_or(0.0);
        }
        force
    }));
}

/// Keeps the end-of-step `forces` of `couplings` (built on `filaments`) for the next step.
pub fn remember(
    kept: &mut ContactForces,
    couplings: &[Coupling],
    forces: &[[f64; 3]],
    filaments: &[Filament],
) {
    kept.replace(
        couplings
            .iter()
            .zip(forces)
            .filter(|(cp, _)| cp.active)
            .flat_map(|(cp, f)| {
                (0..components(cp)).map(move |axis| (key(cp, axis, filaments), f[axis as usize]))
            }),
    );
}
