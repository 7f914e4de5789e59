//! The semi-implicit mechanics step of all filaments together.
//!
//! Overdamped Langevin dynamics γ_v·dx/dt = F(x) + ξ with isotropic vertex drag γ_v = Γ(L)/n and
//! Brownian force ξ of variance 2kTγ_v/dt per coordinate (fluctuation–dissipation).
//! Linearised backward Euler: (γ_v/dt·I + K)·Δx = F(x_n) + ξ, K = −∂F/∂x, with bending, the
//! axial penalty, wall contacts, steric contacts and branch junctions all in K.
//!
//! The matrix is one band block per filament (drag, bending, axial penalty, walls), factorised
//! by banded Cholesky, plus the couplings (steric contacts, branch junctions), each a sum of
//! rank-one terms; the coupled system is solved exactly in the space of the couplings' forces
//! (module `dual`), by conjugate gradient on their Schur complement. Contacts (walls and steric) are chosen from the end-of-step
//! positions: those touching at the start of the step are in the first solve; any other found
//! penetrated at the end of a solve joins, and the step is solved again (at most
//! `solver.contact_iterations` solves). Contacts join but do not leave within a step, so the
//! iteration is monotone and cannot chatter.

mod dual;
mod team;

use super::coupling::{Candidate, Coupling};
use crate::model::Filament;
use crate::physics::confinement::Walls;
use crate::physics::constraints::{restore_lengths, ConstraintWorkspace};
use crate::physics::{axial, bending, drag};
use crate::solver::cg::CgParams;
use crate::solver::BandedSpd;
use dual::{ContactSpace, Stop};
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
    /// `solver.relaxation`: ω of the block SSOR preconditioner (1 = Gauss–Seidel).
    pub relaxation: f64,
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
}

/// Scratch of the mechanics stage, reused from step to step.
#[derive(Debug, Default)]
pub struct Mechanics {
    blocks: Vec<Block>,
    start: Vec<Vector3<f64>>,
    forces: Vec<Vector3<f64>>,
    noise: Vec<f64>,
    /// The filaments' own right-hand sides: internal, wall and thermal forces (3 per vertex).
    own: Vec<f64>,
    /// The full right-hand side, `own` plus the couplings' start-of-step forces.
    rhs: Vec<f64>,
    dx: Vec<f64>,
    mask: Vec<u8>,
    new_mask: Vec<u8>,
    pinned: Vec<bool>,
    contact_space: ContactSpace,
    /// Per candidate of the step, whether it has joined the solve.
    joined: Vec<bool>,
    /// |Δx| of every vertex after the last solve (µm).
    moved: Vec<f64>,
    /// Per filament, for the next solve of the step: its block must be assembled again (a
    /// wall touches it), and its contact-space products recomputed (that, or one of its
    /// couplings joined or was re-linearised). The others are unchanged, bit for bit.
    refactor: Vec<bool>,
    dirty: Vec<bool>,
    /// Filaments of the couplings re-linearised in the last solve.
    relinearized: Vec<u32>,
    /// Per coupling, whether its linear model missed the end-of-step distance.
    missed: Vec<bool>,
    /// Per filament, its sides of the median x (bit 0) and y (bit 1) of the filaments' ends at
    /// the start of the step (the contact-space solve orders its columns by them), and the
    /// scratch that finds them.
    side: Vec<u8>,
    side_key: Vec<f64>,
    /// dt/γ_v per coordinate (µm/pN): turns a force residual into a displacement.
    mobility: Vec<f64>,
    /// `brownian_tolerance` × the smallest Brownian displacement of the step (µm); 0 = none.
    brownian_bound: f64,
}

/// The steric candidates of a step: segment pairs within the search reach, not touching at
/// its start, that join the solve if they come within `contact` (2r).
#[derive(Debug, Clone, Copy)]
pub struct Candidates<'a> {
    pub list: &'a [Candidate],
    /// K_steric (pN/µm).
    pub stiffness: f64,
    /// 2r (µm).
    pub contact: f64,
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

impl<'a> FilamentInput<'a> {
    /// The input of filament `f` of the world: its vertex range, length, clamped vertices and
    /// thermal stream (drawn from by [`Mechanics::prepare`]).
    pub fn of(f: &'a mut Filament) -> FilamentInput<'a> {
        FilamentInput {
            first: f.first as usize,
            count: f.vertex_count as usize,
            length: f.length,
            fixed: f.fixed_vertices(),
            noise: &mut f.noise,
        }
    }
}

/// Fewer filaments than this run their jobs on the calling thread (dispatch would cost more).
const MIN_PARALLEL_JOBS: usize = 256;

/// Runs independent per-filament jobs `f` over `jobs` (of a step with `filaments`
/// filaments): on `pool` when there are enough filaments, else on the calling thread without
/// allocating. Each job touches only its own data and `reduce` receives the results in job
/// order either way, so nothing depends on the threads.
fn run_jobs<T: Send, R: Send>(
    pool: Option<&rayon::ThreadPool>,
    filaments: usize,
    jobs: impl Iterator<Item = T>,
    f: impl Fn(T) -> R + Sync + Send,
    mut reduce: impl FnMut(R),
) {
    match pool {
        Some(p) if filaments >= MIN_PARALLEL_JOBS => {
            let items: Vec<T> = jobs.collect();
            let results: Vec<R> = p.install(|| items.into_par_iter().map(f).collect());
            results.into_iter().for_each(reduce);
        }
        _ => jobs.for_each(|job| reduce(f(job))),
    }
}

/// The largest of |x_i − start_i| (µm) over one filament's vertices: the first NaN if any.
fn largest_displacement(x: &[Vector3<f64>], start: &[Vector3<f64>]) -> f64 {
    let mut largest = 0.0;
    for (p, q) in x.iter().zip(start) {
        let d = (p - q).norm();
        if !(d <= largest) {
            largest = d;
            if d.is_nan() {
                break;
            }
        }
    }
    largest
}

/// Vertices per job of [`move_vertices`].
const MOVE_CHUNK: usize = 4096;

/// positions = start + Δx and `moved` = |Δx| per vertex, on `pool` in chunks when there are
/// several (each vertex on its own).
fn move_vertices(
    pool: Option<&rayon::ThreadPool>,
    positions: &mut [Vector3<f64>],
    start: &[Vector3<f64>],
    dx: &[f64],
    moved: &mut Vec<f64>,
) {
    moved.clear();
    moved.resize(positions.len(), 0.0);
    let run = |(x, (s, (d, m))): (&mut [Vector3<f64>], (&[Vector3<f64>], (&[f64], &mut [f64])))| {
        for (i, (x, s)) in x.iter_mut().zip(s).enumerate() {
            let d = Vector3::new(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
            *x = s + d;
            m[i] = d.norm();
        }
    };
    match pool {
        Some(p) if positions.len() > MOVE_CHUNK => p.install(|| {
            positions
                .par_chunks_mut(MOVE_CHUNK)
                .zip(
                    start.par_chunks(MOVE_CHUNK).zip(
                        dx.par_chunks(3 * MOVE_CHUNK)
                            .zip(moved.par_chunks_mut(MOVE_CHUNK)),
                    ),
                )
                .for_each(run)
        }),
        _ => run((positions, (start, (dx, moved)))),
    }
}

/// Items per job of [`flag_each`].
const FLAG_CHUNK: usize = 2048;

/// `flags[i] = test(items[i])` for every item: on `pool` in chunks when there are several
/// (each flag is computed on its own, so they do not depend on the threads).
fn flag_each<T: Sync>(
    pool: Option<&rayon::ThreadPool>,
    items: &[T],
    flags: &mut Vec<bool>,
    test: impl Fn(&T) -> bool + Sync,
) {
    flags.clear();
    flags.resize(items.len(), false);
    let run = |(flags, items): (&mut [bool], &[T])| {
        for (f, item) in flags.iter_mut().zip(items) {
            *f = test(item);
        }
    };
    match pool {
        Some(p) if items.len() > FLAG_CHUNK => p.install(|| {
            flags
                .par_chunks_mut(FLAG_CHUNK)
                .zip(items.par_chunks(FLAG_CHUNK))
                .for_each(run)
        }),
        _ => run((flags, items)),
    }
}

/// Consecutive mutable chunks of `data` of the given lengths, cut as they are asked for.
fn split_lengths<T>(
    data: &mut [T],
    lengths: impl Iterator<Item = usize>,
) -> impl Iterator<Item = &mut [T]> {
    let mut rest = data;
    lengths.map(move |l| {
        let (head, tail) = std::mem::take(&mut rest).split_at_mut(l);
        rest = tail;
        head
    })
}

/// Cuts the next `n` elements off the front of `rest`.
fn take_front<'a, T>(rest: &mut &'a mut [T], n: usize) -> &'a mut [T] {
    let (head, tail) = std::mem::take(rest).split_at_mut(n);
    *rest = tail;
    head
}

impl Mechanics {
    /// Displacements of the last solve (3 per vertex).
    pub fn displacements(&self) -> &[f64] {
        &self.dx
    }

    /// Per coupling of the last step, its column force after the last solve (pN, or pN·µm for
    /// an angular spring; the 3 components of an isotropic coupling, 1 of a rank-one).
    pub fn coupling_forces(&self) -> &[[f64; 3]] {
        self.contact_space.coupling_forces()
    }

    /// ‖b − A·Δx‖₂/‖b‖₂ of the last solve with the full operator (a check of the solver).
    pub fn true_relative_residual(&self, couplings: &[Coupling]) -> f64 {
        let mut ax = vec![0.0; self.dx.len()];
        apply_system(&self.blocks, couplings, &self.dx, &mut ax);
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

    /// The positions at the start of the last step (valid after [`Mechanics::prepare`]).
    pub fn start_positions(&self) -> &[Vector3<f64>] {
        &self.start
    }

    /// The vertices clamped in place this step (valid after [`Mechanics::prepare`]).
    pub fn pinned(&self) -> &[bool] {
        &self.pinned
    }

    /// First half of a step: drags, thermal forces, explicit forces, clamp flags. Call before
    /// building couplings (they need [`Mechanics::pinned`]). The filaments' vertices must be
    /// consecutive, in filament order, and cover `positions`.
    pub fn prepare<'f>(
        &mut self,
        positions: &[Vector3<f64>],
        filaments: impl ExactSizeIterator<Item = FilamentInput<'f>>,
        c: &StepConstants,
        pool: Option<&rayon::ThreadPool>,
    ) {
        let nv = positions.len();
        let nf = filaments.len();
        self.start.clear();
        self.start.extend_from_slice(positions);
        self.forces.clear();
        self.forces.resize(nv, Vector3::zeros());
        self.noise.clear();
        self.noise.resize(3 * nv, 0.0);
        self.pinned.clear();
        self.pinned.resize(nv, false);
        self.blocks.resize_with(nf, Block::default);
        let (mut forces, mut noise, mut pinned) = (
            self.forces.as_mut_slice(),
            self.noise.as_mut_slice(),
            self.pinned.as_mut_slice(),
        );
        let jobs = filaments.zip(self.blocks.iter_mut()).map(move |(f, blk)| {
            let n = f.count;
            (
                f,
                blk,
                take_front(&mut forces, n),
                take_front(&mut noise, 3 * n),
                take_front(&mut pinned, n),
            )
        });
        let start = &self.start;
        run_jobs(
            pool,
            nf,
            jobs,
            |(f, blk, forces, noise, pinned)| {
                blk.first = f.first;
                blk.n = f.count;
                blk.fixed = f.fixed.min(f.count);
                blk.b = f.length / (f.count - 1) as f64;
                blk.gamma = drag::vertex_drag(f.length, f.count as u32, c.radius, c.viscosity);
                blk.ka = axial_stiffness(c, blk.gamma, blk.b);
                pinned[..blk.fixed].fill(true);
                let x = &start[f.first..f.first + f.count];
                bending::add_forces(x, blk.b, c.rigidity, forces);
                axial::add_forces(x, blk.b, blk.ka, forces);
                if c.kt > 0.0 {
                    crate::rng::fill_gaussian(f.noise, noise);
                    let amp = (2.0 * c.kt * blk.gamma / c.dt).sqrt();
                    noise.iter_mut().for_each(|x| *x *= amp);
                }
            },
            |()| {},
        );
        debug_assert!(self
            .blocks
            .windows(2)
            .all(|w| w[1].first == w[0].first + w[0].n));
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
    }

    /// Second half of a step: solves with contacts iterated to consistency, moves `positions`
    /// and restores segment lengths. `couplings` come from the start-of-step positions; the
    /// first solve starts from the column forces `warm` (per coupling, as
    /// [`Mechanics::coupling_forces`] gives them; 0 for those beyond it: `&[]` is a cold
    /// start).
    pub fn solve(
        &mut self,
        positions: &mut [Vector3<f64>],
        couplings: &mut Vec<Coupling>,
        candidates: Candidates<'_>,
        warm: &[[f64; 3]],
        c: &StepConstants,
        pool: Option<&rayon::ThreadPool>,
    ) -> MechanicsOutcome {
        let nv = positions.len();
        self.joined.clear();
        self.joined.resize(candidates.list.len(), false);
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
        self.dx.clear();
        self.dx.resize(3 * nv, 0.0);
        let nf = self.blocks.len();
        self.own.clear();
        for flags in [&mut self.refactor, &mut self.dirty] {
            flags.clear();
            flags.resize(nf, true);
        }
        self.contact_space.begin_step(couplings.len(), warm);
        self.assign_sides();
        for solve in 0..iterations {
            out.solves = solve + 1;
            let last = solve + 1 == iterations;
            if let Some(bad) = self.factor_and_index(positions, couplings, c, pool) {
                out.not_positive_definite = Some(bad);
                return out;
            }
            let space = &mut self.contact_space;
            self.rhs.clone_from(&self.own);
            space.forces_and_products(
                &self.blocks,
                couplings,
                &self.own,
                &self.dirty,
                &mut self.rhs,
                pool,
            );
            // without couplings the blocks are the exact solve; with them, the contact-space
            // solve starts from the forces of the last solve of the step
            if space.columns() > 0 {
                space.assemble(pool);
                let stop = Stop {
                    tolerance: if !precise && !last {
                        INEXACT_TOLERANCE
                    } else {
                        c.cg.tolerance
                    },
                    rhs_norm: self.rhs.iter().map(|b| b * b).sum::<f64>().sqrt(),
                    mobility: &self.mobility,
                    bound: self.brownian_bound,
                    max_iterations: c.cg.max_iterations,
                };
                let info = space.solve(stop, c.relaxation, pool);
                out.cg_iterations += info.iterations;
                out.cg_residual = info.relative_residual;
                if !info.converged {
                    out.cg_failed = true;
                    return out;
                }
            }
            space.displacements(&self.blocks, &mut self.dx, pool);
            move_vertices(pool, positions, &self.start, &self.dx, &mut self.moved);
            // contact consistency: a wall or steric contact penetrated at the end of the step
            // joins the solve; steric contacts are re-linearised about the end of the step
            // (semi-smooth Newton) while their linear model misses the true distance by more
            // than CONTACT_TOLERANCE; contacts join but never leave within a step
            let mut changed = false;
            // couplings from here on are new or re-linearised in this solve
            self.relinearized.clear();
            let changed_from = couplings.len();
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
            // a steric contact whose linear model misses the true end-of-step distance by
            // more than CONTACT_TOLERANCE·2r is re-linearised about the end of the step and
            // the step solved again; one whose linearisation keeps moving (a closest point
            // hopping between segment ends) is frozen after MAX_RELINEARIZATIONS
            let dx = &self.dx;
            let misses = |cp: &Coupling| {
                cp.unilateral && cp.relinearized < MAX_RELINEARIZATIONS && {
                    let predicted = cp.residual_after(dx) + cp.contact;
                    let d = cp.signed_distance(positions);
                    (d - predicted).abs() > CONTACT_TOLERANCE * cp.contact
                }
            };
            flag_each(pool, couplings, &mut self.missed, misses);
            if self.missed.contains(&true) {
                changed = true;
                // the last solve stands: its contacts must stay those it was solved with
                if !last {
                    for (cp, _) in couplings.iter_mut().zip(&self.missed).filter(|(_, &m)| m) {
                        cp.relinearize_steric(positions, &self.dx, &self.pinned);
                        self.relinearized.push(cp.filament[0]);
                        self.relinearized.push(cp.filament[2]);
                    }
                }
            }
            // a candidate that started touching, or passed through its partner, joins,
            // linearised about the end of the step on the side it started on; no point of a
            // segment moved further than its farther end, so two segments are still at least
            // distance − (that of one) − (that of the other) apart, and most candidates need
            // no distance computed
            let moved = &self.moved;
            let reach = |v: u32| moved[v as usize].max(moved[v as usize + 1]);
            for (cand, joined) in candidates.list.iter().zip(&mut self.joined) {
                let [a, b] = cand.vertex;
                if *joined || cand.distance - reach(a) - reach(b) >= candidates.contact {
                    continue;
                }
                if cand.separation(positions).signed(&cand.side).0 < candidates.contact {
                    changed = true;
                    if !last {
                        *joined = true;
                        let mut cp = cand.contact(candidates.stiffness, candidates.contact);
                        cp.relinearize_steric(positions, &self.dx, &self.pinned);
                        couplings.push(cp);
                    }
                }
            }
            self.mark_changes(couplings, changed_from);
            if !changed {
                // an inexact solve with no change is finished to the tolerance from where it
                // stopped (contacts unchanged)
                if precise || last || self.contact_space.columns() == 0 {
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
        // exact segment lengths, and the largest displacement of the step
        let start = &self.start;
        let (mut filament, mut seen_nan) = (0u32, false);
        let mut rest = &mut positions[..];
        let jobs = self
            .blocks
            .iter_mut()
            .map(|blk| (take_front(&mut rest, blk.n), blk));
        run_jobs(
            pool,
            nf,
            jobs,
            |(x, blk)| {
                let error = restore_lengths(
                    x,
                    blk.b,
                    blk.fixed,
                    LENGTH_TOLERANCE,
                    20,
                    &mut blk.constraints,
                )
                .max_relative_error;
                (
                    error,
                    largest_displacement(x, &start[blk.first..blk.first + blk.n]),
                )
            },
            |(e, d)| {
                out.length_error = out.length_error.max(e);
                // the first largest (or NaN) in filament order, as one scan of the vertices
                if !seen_nan && !(d <= out.max_displacement) {
                    out.max_displacement = d;
                    out.max_displacement_filament = filament;
                    seen_nan = d.is_nan();
                }
                filament += 1;
            },
        );
        out
    }

    /// Tags each filament with its side, 0 or 1, of the median of x₀ + x_last over the
    /// filaments (bit 0) and of the median of y₀ + y_last (bit 1), at the start of the step,
    /// for the classes of the contact-space solve's columns.
    fn assign_sides(&mut self) {
        self.side.clear();
        self.side.resize(self.blocks.len(), 0);
        if self.blocks.is_empty() {
            return;
        }
        for axis in 0..2 {
            let key =
                |blk: &Block| self.start[blk.first][axis] + self.start[blk.first + blk.n - 1][axis];
            self.side_key.clear();
            self.side_key.extend(self.blocks.iter().map(key));
            let mid = self.side_key.len() / 2;
            let (_, &mut median, _) = self.side_key.select_nth_unstable_by(mid, f64::total_cmp);
            for (tag, blk) in self.side.iter_mut().zip(&self.blocks) {
                *tag |= ((key(blk) >= median) as u8) << axis;
            }
        }
    }

    /// Flags, for the next solve, the filaments whose block (a wall contact, whose
    /// linearisation follows the candidate positions) or contact-space products (a coupling
    /// that joined, at `couplings[joined_from..]`, or was re-linearised) change.
    fn mark_changes(&mut self, couplings: &[Coupling], joined_from: usize) {
        for (blk, (refactor, dirty)) in self
            .blocks
            .iter()
            .zip(self.refactor.iter_mut().zip(self.dirty.iter_mut()))
        {
            *refactor = self.mask[blk.first..blk.first + blk.n]
                .iter()
                .any(|&m| m != 0);
            *dirty = *refactor;
        }
        for cp in &couplings[joined_from..] {
            for &f in &cp.filament[..cp.len as usize] {
                self.dirty[f as usize] = true;
            }
        }
        for &f in &self.relinearized {
            self.dirty[f as usize] = true;
        }
    }

    /// Assembles and factorises the own block and right-hand side (`own`) of every filament
    /// marked in `refactor` (the others keep theirs). Returns a filament whose block is not
    /// positive definite.
    /// [`Mechanics::assemble_and_factor`] and the contact space's column index, which need
    /// nothing of each other: on `pool` the index runs on one thread while the other starts
    /// on the filaments' factorisations (each result is the same as when they run in turn).
    fn factor_and_index(
        &mut self,
        positions: &[Vector3<f64>],
        couplings: &[Coupling],
        c: &StepConstants,
        pool: Option<&rayon::ThreadPool>,
    ) -> Option<u32> {
        let nv = positions.len();
        let mut space = std::mem::take(&mut self.contact_space);
        let side = std::mem::take(&mut self.side);
        let bad = match pool {
            Some(p) if self.blocks.len() >= MIN_PARALLEL_JOBS => {
                p.install(|| {
                    rayon::join(
                        || space.index(couplings, &side, nv),
                        || self.assemble_and_factor(positions, c, pool),
                    )
                })
                .1
            }
            _ => {
                space.index(couplings, &side, nv);
                self.assemble_and_factor(positions, c, pool)
            }
        };
        self.contact_space = space;
        self.side = side;
        bad
    }

    fn assemble_and_factor(
        &mut self,
        positions: &[Vector3<f64>],
        c: &StepConstants,
        pool: Option<&rayon::ThreadPool>,
    ) -> Option<u32> {
        let nv = positions.len();
        self.own.resize(3 * nv, 0.0);
        let nf = self.blocks.len();
        let mut rest = self.own.as_mut_slice();
        let (start, forces, noise, mask) = (&self.start, &self.forces, &self.noise, &self.mask);
        let jobs = self
            .blocks
            .iter_mut()
            .zip(&self.refactor)
            .enumerate()
            .map(|(fi, (blk, &todo))| {
                let rhs = take_front(&mut rest, 3 * blk.n);
                (fi, blk, rhs, todo)
            })
            .filter(|job| job.3);
        let mut bad = None;
        run_jobs(
            pool,
            nf,
            jobs,
            |(fi, blk, rhs, _)| {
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
                for i in 0..3 * blk.fixed {
                    m.pin(i);
                    rhs[i] = 0.0;
                }
                blk.factor.clone_from(&blk.matrix);
                blk.factor.factorize().is_err().then_some(fi as u32)
            },
            |r| bad = bad.or(r),
        );
        bad
    }
}

/// out = A·x for the whole system: every filament block plus every active coupling (a check of
/// the solver, serial).
fn apply_system(blocks: &[Block], couplings: &[Coupling], x: &[f64], out: &mut [f64]) {
    for blk in blocks {
        let r = 3 * blk.first..3 * (blk.first + blk.n);
        blk.matrix.mul(&x[r.clone()], &mut out[r]);
    }
    for cp in couplings.iter().filter(|c| c.active) {
        let len = cp.len as usize;
        for a in 0..len {
            let mut acc = Vector3::zeros();
            for b in 0..len {
                let vb = 3 * cp.vertex[b] as usize;
                acc += cp.block_apply(a, b, &Vector3::new(x[vb], x[vb + 1], x[vb + 2]));
            }
            let va = 3 * cp.vertex[a] as usize;
            out[va] += acc.x;
            out[va + 1] += acc.y;
            out[va + 2] += acc.z;
        }
    }
}
