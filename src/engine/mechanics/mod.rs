//! The semi-implicit mechanics step of all filaments together.
//!
//! Overdamped Langevin dynamics γ_v·dx/dt = F(x) + ξ with isotropic vertex drag γ_v = Γ(L)/n and
//! Brownian force ξ of variance 2kTγ_v/dt per coordinate (fluctuation–dissipation).
//! Linearised backward Euler: (γ_v/dt·I + K)·Δx = F(x_n) + ξ, K = −∂F/∂x, with bending, the
//! axial penalty, wall contacts, steric contacts and branch junctions all in K.
//!
//! The matrix is one band block per filament plus the couplings between filaments. Each block
//! (with the parts of couplings that fall inside it) is factorised by banded Cholesky; when no
//! coupling crosses filaments that is the exact solve, otherwise it preconditions a conjugate
//! gradient on the whole system. Contacts (walls and steric) are chosen from the end-of-step
//! positions: those touching at the start of the step are in the first solve; any other found
//! penetrated at the end of a solve joins, and the step is solved again (at most
//! `solver.contact_iterations` solves). Contacts join but do not leave within a step, so the
//! iteration is monotone and cannot chatter.

mod forest;

use super::coupling::Coupling;
use crate::physics::confinement::Walls;
use crate::physics::constraints::{restore_lengths, ConstraintWorkspace};
use crate::physics::{axial, bending, drag};
use crate::solver::cg::{self, CgParams, CgWorkspace};
use crate::solver::BandedSpd;
use forest::{forest_solve, TreeLink};
use nalgebra::Vector3;
use rayon::prelude::*;

/// Half-bandwidth of a filament block: second neighbours, 3 coordinates interleaved.
pub const HALF_BANDWIDTH: usize = 8;

/// The axial penalty is this many times stiffer than everything else acting on a vertex.
pub const AXIAL_PENALTY_RATIO: f64 = 1e4;

/// An active steric contact is re-solved while the linear model's distance at the end of the
/// step differs from the true distance by more than this fraction of 2r.
pub const CONTACT_TOLERANCE: f64 = 0.01;

/// Relative residual of the solves that only search the contact set within a step (their
/// contacts change afterwards); the solve that stands meets `solver.tolerance`.
pub const INEXACT_TOLERANCE: f64 = 1e-3;

/// Most re-linearisations of one active contact in one step.
pub const MAX_RELINEARIZATIONS: u8 = 3;

/// Whether a candidate contact's predicted distance is close enough to 2r that the true
/// distance may be below it (worth computing).
fn near(predicted: f64, contact: f64) -> bool {
    predicted < contact * 1.5
}

/// Segment lengths are restored to this relative accuracy after each solve.
pub const LENGTH_TOLERANCE: f64 = 1e-12;

/// Constants of one step shared by all filaments.
#[derive(Debug, Clone, Copy)]
pub struct StepConstants {
    pub dt: f64,
    pub kt: f64,
    pub viscosity: f64,
    pub radius: f64,
    pub rigidity: f64,
    pub walls: Option<Walls>,
    pub contact_iterations: u32,
    /// Largest other stiffness a vertex can feel (pN/µm), to size the axial penalty.
    pub contact_stiffness: f64,
    pub cg: CgParams,
    /// `solver.brownian_tolerance`: also stop a solve when every residual, as a displacement,
    /// is below this fraction of the smallest Brownian displacement.
    pub brownian_tolerance: Option<f64>,
}

/// What the mechanics stage did in one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MechanicsOutcome {
    /// Linear solves (1 + re-solves for contact changes).
    pub solves: u32,
    /// Conjugate-gradient iterations over all solves of the step.
    pub cg_iterations: u32,
    /// Largest relative residual of the last solve.
    pub cg_residual: f64,
    /// The conjugate gradient failed to converge.
    pub cg_failed: bool,
    /// The contact set still changed on the last allowed solve.
    pub contacts_unsettled: bool,
    /// Active couplings in the last solve.
    pub active_couplings: u32,
    /// Largest vertex displacement (µm) and the filament index where it happened.
    pub max_displacement: f64,
    pub max_displacement_filament: u32,
    /// Largest relative segment-length error left after restoration.
    pub length_error: f64,
    /// Filament index of a block that was not positive definite.
    pub not_positive_definite: Option<u32>,
}

/// Axial penalty stiffness k_a (pN/µm) for a vertex of drag `gamma_v` at segment `b`.
pub fn axial_stiffness(c: &StepConstants, gamma_v: f64, b: f64) -> f64 {
    let bending = 16.0 * c.rigidity / (b * b * b);
    AXIAL_PENALTY_RATIO * (gamma_v / c.dt + bending + c.contact_stiffness)
}

/// Per-filament data of one step.
#[derive(Debug, Clone, Default)]
struct Block {
    first: usize,
    n: usize,
    fixed: usize,
    gamma: f64,
    b: f64,
    ka: f64,
    matrix: BandedSpd,
    factor: BandedSpd,
    constraints: ConstraintWorkspace,
    /// Coupling to the parent in the forest eliminated exactly by the preconditioner.
    tree: Option<TreeLink>,
    /// Some child's Schur complement lands in this block (so it is factorised after them).
    is_parent: bool,
    /// Factorised (and W computed) in the parallel phase.
    factored: bool,
}

impl Block {
    /// Neither child nor parent in the forest: solved on its own.
    fn independent(&self) -> bool {
        self.tree.is_none() && !self.is_parent
    }

    /// Factorises the (updated) block and, for a child, computes W = A'⁻¹·C.
    fn factor_own(&mut self) -> bool {
        if self.factor.factorize().is_err() {
            return false;
        }
        let dim = 3 * self.n;
        if let Some(link) = self.tree.as_mut() {
            let co = link.child_offset;
            link.w.clear();
            link.w.resize(6 * dim, 0.0);
            for q in 0..6 {
                let col = &mut link.w[q * dim..(q + 1) * dim];
                for r in 0..6 {
                    col[co + r] = link.c[r][q];
                }
                self.factor.solve_factored(col);
            }
        }
        self.factored = true;
        true
    }
}

/// Scratch of the mechanics stage, reused from step to step.
#[derive(Debug, Default)]
pub struct Mechanics {
    blocks: Vec<Block>,
    start: Vec<Vector3<f64>>,
    forces: Vec<Vector3<f64>>,
    noise: Vec<f64>,
    rhs: Vec<f64>,
    dx: Vec<f64>,
    mask: Vec<u8>,
    new_mask: Vec<u8>,
    pinned: Vec<bool>,
    /// Per filament, the active couplings touching it (CSR over `coupling_index`).
    coupling_start: Vec<u32>,
    coupling_index: Vec<u32>,
    fill: Vec<u32>,
    cross: Vec<u32>,
    cg: CgWorkspace,
    /// Elimination order of the forest preconditioner: children before parents.
    order: Vec<u32>,
    /// Cross couplings the forest does not hold (they close cycles): left to CG.
    loose: u32,
    /// dt/γ_v per coordinate (µm/pN): turns a force residual into a displacement.
    mobility: Vec<f64>,
    /// `brownian_tolerance` × the smallest Brownian displacement of the step (µm); 0 = none.
    brownian_bound: f64,
}

/// The filaments a coupling touches, each once, in vertex order.
fn distinct_filaments(cp: &Coupling) -> impl Iterator<Item = u32> + '_ {
    let len = cp.len as usize;
    (0..len)
        .filter(move |&a| !cp.filament[..a].contains(&cp.filament[a]))
        .map(move |a| cp.filament[a])
}

/// Input of one mechanics step: vertex positions (updated in place), filament layout,
/// thermal streams.
pub struct FilamentInput<'a> {
    pub first: usize,
    pub count: usize,
    pub length: f64,
    pub fixed: usize,
    pub noise: &'a mut rand_chacha::ChaCha8Rng,
}

/// Fewer independent jobs than this run on the calling thread (dispatch would cost more).
const MIN_PARALLEL_JOBS: usize = 256;

/// Maps `f` over independent per-filament jobs, in parallel on `pool` when there are enough of
/// them. Each job touches only its own data, so the results do not depend on the threads.
fn run_par<T: Send, R: Send>(
    pool: Option<&rayon::ThreadPool>,
    items: Vec<T>,
    f: impl Fn(T) -> R + Sync + Send,
) -> Vec<R> {
    match pool {
        Some(p) if items.len() >= MIN_PARALLEL_JOBS => {
            p.install(|| items.into_par_iter().map(f).collect())
        }
        _ => items.into_iter().map(f).collect(),
    }
}

/// Splits `data` into consecutive mutable chunks of the given lengths.
fn split_lengths<'a, T>(
    mut data: &'a mut [T],
    lengths: impl Iterator<Item = usize>,
) -> Vec<&'a mut [T]> {
    let mut out = Vec::new();
    for l in lengths {
        let (head, tail) = std::mem::take(&mut data).split_at_mut(l);
        out.push(head);
        data = tail;
    }
    out
}

impl Mechanics {
    /// Displacements of the last solve (3 per vertex).
    pub fn displacements(&self) -> &[f64] {
        &self.dx
    }

    /// ‖b − A·Δx‖₂/‖b‖₂ of the last solve with the full operator (a check of the solver).
    pub fn true_relative_residual(&self, couplings: &[Coupling]) -> f64 {
        let mut ax = vec![0.0; self.dx.len()];
        apply_system(
            &self.blocks,
            self.by_filament(),
            couplings,
            &self.dx,
            &mut ax,
            None,
        );
        let r2: f64 = ax
            .iter()
            .zip(&self.rhs)
            .map(|(a, b)| (a - b) * (a - b))
            .sum();
        let b2: f64 = self.rhs.iter().map(|b| b * b).sum();
        if b2 == 0.0 {
            0.0
        } else {
            (r2 / b2).sqrt()
        }
    }

    /// Cross-filament couplings left to the conjugate gradient in the last solve.
    pub fn loose_couplings(&self) -> u32 {
        self.loose
    }

    /// The vertices clamped in place this step (valid after [`Mechanics::prepare`]).
    pub fn pinned(&self) -> &[bool] {
        &self.pinned
    }

    /// First half of a step: drags, thermal forces, explicit forces, clamp flags. Call before
    /// building couplings (they need [`Mechanics::pinned`]).
    pub fn prepare(
        &mut self,
        positions: &[Vector3<f64>],
        filaments: Vec<FilamentInput<'_>>,
        c: &StepConstants,
        pool: Option<&rayon::ThreadPool>,
    ) {
        let nv = positions.len();
        self.start.clear();
        self.start.extend_from_slice(positions);
        self.forces.clear();
        self.forces.resize(nv, Vector3::zeros());
        self.noise.clear();
        self.noise.resize(3 * nv, 0.0);
        self.pinned.clear();
        self.pinned.resize(nv, false);
        self.blocks.resize_with(filaments.len(), Block::default);
        for (blk, f) in self.blocks.iter_mut().zip(&filaments) {
            blk.first = f.first;
            blk.n = f.count;
            blk.fixed = f.fixed.min(f.count);
            blk.b = f.length / (f.count - 1) as f64;
            blk.gamma = drag::vertex_drag(f.length, f.count as u32, c.radius, c.viscosity);
            blk.ka = axial_stiffness(c, blk.gamma, blk.b);
            for v in 0..blk.fixed {
                self.pinned[f.first + v] = true;
            }
        }
        self.mobility.clear();
        let mut smallest = f64::INFINITY;
        for blk in &self.blocks {
            let m = c.dt / blk.gamma;
            self.mobility.extend(std::iter::repeat_n(m, 3 * blk.n));
            smallest = smallest.min((2.0 * c.kt * m).sqrt());
        }
        self.brownian_bound = match c.brownian_tolerance {
            Some(t) if c.kt > 0.0 && smallest.is_finite() => t * smallest,
            _ => 0.0,
        };
        let counts: Vec<usize> = filaments.iter().map(|f| f.count).collect();
        let forces = split_lengths(&mut self.forces, counts.iter().copied());
        let noise = split_lengths(&mut self.noise, counts.iter().map(|n| 3 * n));
        let start = &self.start;
        let jobs: Vec<_> = filaments
            .into_iter()
            .zip(forces)
            .zip(noise)
            .zip(self.blocks.iter())
            .collect();
        run_par(pool, jobs, |(((f, forces), noise), blk)| {
            let x = &start[f.first..f.first + f.count];
            bending::add_forces(x, blk.b, c.rigidity, forces);
            axial::add_forces(x, blk.b, blk.ka, forces);
            if c.kt > 0.0 {
                crate::rng::fill_gaussian(f.noise, noise);
                let amp = (2.0 * c.kt * blk.gamma / c.dt).sqrt();
                noise.iter_mut().for_each(|x| *x *= amp);
            }
        });
    }

    /// Second half of a step: solves with contacts iterated to consistency, moves `positions`
    /// and restores segment lengths. `couplings` come from the start-of-step positions.
    pub fn solve(
        &mut self,
        positions: &mut [Vector3<f64>],
        couplings: &mut [Coupling],
        c: &StepConstants,
        pool: Option<&rayon::ThreadPool>,
    ) -> MechanicsOutcome {
        let nv = positions.len();
        let mut out = MechanicsOutcome::default();
        for cp in couplings.iter_mut() {
            for a in 0..cp.len as usize {
                if self.pinned[cp.vertex[a] as usize] {
                    cp.grad[a] = Vector3::zeros();
                }
            }
        }
        self.mask.clear();
        match &c.walls {
            Some(w) => self.mask.extend(self.start.iter().map(|p| w.mask(p))),
            None => self.mask.resize(nv, 0),
        }
        let iterations = c.contact_iterations.max(1);
        // solves that only search the contact set stop early; the one that stands does not
        let mut precise = c.cg.tolerance >= INEXACT_TOLERANCE;
        for solve in 0..iterations {
            out.solves = solve + 1;
            let last = solve + 1 == iterations;
            self.index_couplings(couplings);
            if let Some(bad) = self.assemble_and_factor(positions, couplings, c, pool) {
                out.not_positive_definite = Some(bad);
                return out;
            }
            // preconditioner solve (exact unless some coupling closes a cycle between
            // filaments), then CG on the coupled system; a re-solve after a contact change
            // starts from the last solution, which differs only near the changed contacts
            if solve == 0 || self.loose == 0 {
                self.dx.clear();
                self.dx.extend_from_slice(&self.rhs);
                self.block_solve_in_place(pool);
            }
            if self.loose > 0 {
                let mut params = c.cg;
                if !precise && !last {
                    params.tolerance = INEXACT_TOLERANCE;
                }
                let info = self.conjugate_gradient(couplings, params, pool);
                out.cg_iterations += info.iterations;
                out.cg_residual = info.relative_residual;
                if !info.converged {
                    out.cg_failed = true;
                    return out;
                }
            }
            for i in 0..nv {
                positions[i] = self.start[i]
                    + Vector3::new(self.dx[3 * i], self.dx[3 * i + 1], self.dx[3 * i + 2]);
            }
            // contact consistency: a wall or steric contact penetrated at the end of the step
            // joins the solve; steric contacts are re-linearised about the end of the step
            // (semi-smooth Newton) while their linear model misses the true distance by more
            // than CONTACT_TOLERANCE; contacts join but never leave within a step
            let mut changed = false;
            if let Some(w) = &c.walls {
                self.new_mask.clear();
                self.new_mask.extend(positions.iter().map(|p| w.mask(p)));
                for (new, old) in self.new_mask.iter_mut().zip(&self.mask) {
                    *new |= *old;
                }
                if self.new_mask != self.mask {
                    changed = true;
                    if !last {
                        std::mem::swap(&mut self.mask, &mut self.new_mask);
                    }
                }
            }
            for cp in couplings.iter_mut().filter(|cp| cp.unilateral) {
                // a steric contact whose linear model misses the true end-of-step distance by
                // more than CONTACT_TOLERANCE·2r (or that may have started touching) is
                // re-linearised about the end of the step and the step solved again
                let predicted = cp.residual_after(&self.dx) + cp.contact;
                if !cp.active && !near(predicted, cp.contact) {
                    continue;
                }
                let d = cp.true_distance(positions);
                let off = (d - predicted).abs() > CONTACT_TOLERANCE * cp.contact;
                let joins = !cp.active && d < cp.contact;
                // a contact whose linearisation keeps moving (a closest point hopping between
                // segment ends) is frozen after MAX_RELINEARIZATIONS in a step
                let refine = cp.active && off && cp.relinearized < MAX_RELINEARIZATIONS;
                if joins || refine {
                    changed = true;
                    // the last solve stands: its contacts must stay those it was solved with
                    if !last {
                        cp.relinearize_steric(positions, &self.dx, &self.pinned);
                        cp.active = true;
                    }
                }
            }
            if !changed {
                // an inexact solve with no change is finished to the tolerance from where it
                // stopped (contacts unchanged)
                if precise || last || self.loose == 0 {
                    break;
                }
                precise = true;
                continue;
            }
            precise = c.cg.tolerance >= INEXACT_TOLERANCE;
            if last {
                out.contacts_unsettled = true;
            }
        }
        out.active_couplings = couplings.iter().filter(|c| c.active).count() as u32;
        // exact segment lengths
        let counts: Vec<usize> = self.blocks.iter().map(|b| b.n).collect();
        let parts = split_lengths(positions, counts.into_iter());
        let jobs: Vec<_> = parts.into_iter().zip(self.blocks.iter_mut()).collect();
        let errors = run_par(pool, jobs, |(x, blk)| {
            restore_lengths(
                x,
                blk.b,
                blk.fixed,
                LENGTH_TOLERANCE,
                20,
                &mut blk.constraints,
            )
            .max_relative_error
        });
        out.length_error = errors.into_iter().fold(0.0, f64::max);
        for (fi, blk) in self.blocks.iter().enumerate() {
            for v in blk.first..blk.first + blk.n {
                let d = (positions[v] - self.start[v]).norm();
                if !(d <= out.max_displacement) {
                    out.max_displacement = d;
                    out.max_displacement_filament = fi as u32;
                    if d.is_nan() {
                        return out;
                    }
                }
            }
        }
        out
    }

    fn by_filament(&self) -> CouplingsByFilament<'_> {
        CouplingsByFilament {
            start: &self.coupling_start,
            index: &self.coupling_index,
        }
    }

    /// Indexes the active couplings by filament (CSR) and lists those crossing filaments.
    fn index_couplings(&mut self, couplings: &[Coupling]) {
        let nf = self.blocks.len();
        self.coupling_start.clear();
        self.coupling_start.resize(nf + 1, 0);
        self.cross.clear();
        for cp in couplings.iter().filter(|c| c.active) {
            for f in distinct_filaments(cp) {
                self.coupling_start[f as usize + 1] += 1;
            }
        }
        for f in 0..nf {
            self.coupling_start[f + 1] += self.coupling_start[f];
        }
        self.coupling_index.clear();
        self.coupling_index
            .resize(self.coupling_start[nf] as usize, 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.coupling_start[..nf]);
        for (ci, cp) in couplings.iter().enumerate().filter(|(_, c)| c.active) {
            for f in distinct_filaments(cp) {
                self.coupling_index[self.fill[f as usize] as usize] = ci as u32;
                self.fill[f as usize] += 1;
            }
            if cp.is_cross() {
                self.cross.push(ci as u32);
            }
        }
    }

    fn assemble_and_factor(
        &mut self,
        positions: &[Vector3<f64>],
        couplings: &[Coupling],
        c: &StepConstants,
        pool: Option<&rayon::ThreadPool>,
    ) -> Option<u32> {
        let nv = positions.len();
        self.build_forest(couplings);
        self.rhs.clear();
        self.rhs.resize(3 * nv, 0.0);
        let counts: Vec<usize> = self.blocks.iter().map(|b| 3 * b.n).collect();
        let rhs = split_lengths(&mut self.rhs, counts.into_iter());
        let (start, forces, noise, mask) = (&self.start, &self.forces, &self.noise, &self.mask);
        let (cstart, cindex) = (&self.coupling_start, &self.coupling_index);
        let jobs: Vec<_> = self.blocks.iter_mut().zip(rhs).enumerate().collect();
        let results: Vec<bool> = run_par(pool, jobs, |(fi, (blk, rhs))| {
            let (f0, n) = (blk.first, blk.n);
            let x = &start[f0..f0 + n];
            let m = &mut blk.matrix;
            m.reset(3 * n, HALF_BANDWIDTH);
            for i in 0..3 * n {
                m.add(i, i, blk.gamma / c.dt);
            }
            bending::add_stiffness(n, blk.b, c.rigidity, m);
            axial::add_stiffness(x, blk.ka, m);
            for i in 0..n {
                let v = f0 + i;
                let mut f = forces[v];
                if let (Some(w), true) = (&c.walls, mask[v] != 0) {
                    w.add_linearised(i, mask[v], &positions[v], &start[v], &mut f, m);
                }
                rhs[3 * i] = f.x + noise[3 * v];
                rhs[3 * i + 1] = f.y + noise[3 * v + 1];
                rhs[3 * i + 2] = f.z + noise[3 * v + 2];
            }
            let mine = fi as u32;
            for &ci in &cindex[cstart[fi] as usize..cstart[fi + 1] as usize] {
                let cp = &couplings[ci as usize];
                let len = cp.len as usize;
                for a in 0..len {
                    if cp.filament[a] != mine {
                        continue;
                    }
                    let la = cp.vertex[a] as usize - f0;
                    let fa = cp.force(a);
                    rhs[3 * la] += fa.x;
                    rhs[3 * la + 1] += fa.y;
                    rhs[3 * la + 2] += fa.z;
                    for b in 0..len {
                        if cp.filament[b] != mine {
                            continue;
                        }
                        let lb = cp.vertex[b] as usize - f0;
                        for r in 0..3 {
                            for q in 0..3 {
                                let (row, col) = (3 * la + r, 3 * lb + q);
                                if row >= col {
                                    let e = cp.entry(a, b, r, q);
                                    if e != 0.0 {
                                        m.add(row, col, e);
                                    }
                                }
                            }
                        }
                    }
                }
            }
            for i in 0..3 * blk.fixed {
                m.pin(i);
                rhs[i] = 0.0;
            }
            blk.factor.clone_from(&blk.matrix);
            blk.factored = false;
            // a block no child updates can be factorised right away
            blk.is_parent || blk.factor_own()
        });
        if let Some(bad) = results.iter().position(|ok| !ok) {
            return Some(bad as u32);
        }
        self.factor_forest()
    }

    /// dx ← M⁻¹·dx (blocks and branch forest exact).
    fn block_solve_in_place(&mut self, pool: Option<&rayon::ThreadPool>) {
        forest_solve(&self.blocks, &self.order, &mut self.dx, pool);
    }

    fn conjugate_gradient(
        &mut self,
        couplings: &[Coupling],
        params: CgParams,
        pool: Option<&rayon::ThreadPool>,
    ) -> cg::CgInfo {
        let blocks = &self.blocks;
        let by_filament = CouplingsByFilament {
            start: &self.coupling_start,
            index: &self.coupling_index,
        };
        let order = &self.order;
        let (mobility, bound) = (&self.mobility, self.brownian_bound);
        let apply =
            |x: &[f64], out: &mut [f64]| apply_system(blocks, by_filament, couplings, x, out, pool);
        let precondition = |r: &[f64], z: &mut [f64]| {
            z.copy_from_slice(r);
            forest_solve(blocks, order, z, pool);
        };
        // max_i |r_i|·dt/γ_i ≤ bound (µm); never with bound = 0 (no criterion, or kT = 0)
        let good_enough = |r: &[f64]| {
            bound > 0.0
                && r.iter()
                    .zip(mobility)
                    .all(|(ri, m)| (ri * m).abs() <= bound)
        };
        cg::solve_until(
            params,
            &self.rhs,
            &mut self.dx,
            &mut self.cg,
            apply,
            precondition,
            good_enough,
        )
    }
}

/// The active couplings touching each filament, in coupling order (CSR: those of filament f
/// are `index[start[f]..start[f + 1]]`).
#[derive(Clone, Copy)]
struct CouplingsByFilament<'a> {
    start: &'a [u32],
    index: &'a [u32],
}

/// out = A·x for the whole system: every filament block plus the cross-filament parts of the
/// couplings. Each filament gathers what its own coordinates receive (its block, then its
/// cross couplings in coupling order), so filaments run in parallel and the sums do not
/// depend on the threads.
fn apply_system(
    blocks: &[Block],
    by_filament: CouplingsByFilament<'_>,
    couplings: &[Coupling],
    x: &[f64],
    out: &mut [f64],
    pool: Option<&rayon::ThreadPool>,
) {
    let parts = split_lengths(out, blocks.iter().map(|b| 3 * b.n));
    let jobs: Vec<_> = parts.into_iter().zip(blocks.iter()).enumerate().collect();
    run_par(pool, jobs, |(fi, (y, blk))| {
        let off = 3 * blk.first;
        blk.matrix.mul(&x[off..off + 3 * blk.n], y);
        let mine = fi as u32;
        let range = by_filament.start[fi] as usize..by_filament.start[fi + 1] as usize;
        for &ci in &by_filament.index[range] {
            let cp = &couplings[ci as usize];
            if !cp.is_cross() {
                continue;
            }
            let len = cp.len as usize;
            for a in (0..len).filter(|&a| cp.filament[a] == mine) {
                let mut acc = Vector3::zeros();
                for b in (0..len).filter(|&b| cp.filament[b] != mine) {
                    let vb = 3 * cp.vertex[b] as usize;
                    acc += cp.block_apply(a, b, &Vector3::new(x[vb], x[vb + 1], x[vb + 2]));
                }
                let la = 3 * (cp.vertex[a] as usize - blk.first);
                y[la] += acc.x;
                y[la + 1] += acc.y;
                y[la + 2] += acc.z;
            }
        }
    });
}
