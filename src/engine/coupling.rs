//! Linear couplings between vertices for the implicit step: steric contacts and branch
//! junctions. Each is frozen at start-of-step positions into the form
//!
//! * rank one: force on vertex a = −k·(ρ + Σ_b g_b·Δx_b)·g_a, stiffness k·g_a g_bᵀ
//!   (steric contact, angular spring);
//! * isotropic: force on a = −k·w_a·(R + Σ_b w_b·Δx_b), stiffness k·w_a w_b·I
//!   (zero-length spring),
//!
//! so the step stays a symmetric positive-definite linear solve.

use crate::model::World;
use crate::physics::branch;
use crate::physics::steric::Separation;
use crate::spatial::SegmentGrid;
use nalgebra::Vector3;

/// How a coupling acts; see the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CouplingKind {
    /// k·g gᵀ; `residual.x` is the scalar ρ.
    RankOne,
    /// k·w wᵀ ⊗ I; `grad[a].x` is the weight w_a, `residual` the vector R.
    Isotropic,
}

/// One coupling over up to four vertices.
#[derive(Debug, Clone, Copy)]
pub struct Coupling {
    pub kind: CouplingKind,
    /// Stiffness (pN/µm, or pN·µm/rad for an angle).
    pub k: f64,
    /// Number of vertices used.
    pub len: u8,
    /// Global vertex indices.
    pub vertex: [u32; 4],
    /// Index (in `World::filaments`) of each vertex's filament.
    pub filament: [u32; 4],
    /// Gradients (rank one) or weights in `.x` (isotropic); zero for clamped vertices.
    pub grad: [Vector3<f64>; 4],
    /// Residual at start-of-step positions.
    pub residual: Vector3<f64>,
    /// A contact that pushes only (active while its linearised residual is negative).
    pub unilateral: bool,
    /// Currently in the solve.
    pub active: bool,
    /// Contact distance 2r of a steric contact (µm); 0 for other couplings.
    pub contact: f64,
    /// Side of a steric contact: the unit separation of its segments at the start of the
    /// step (first segment minus second), zero when a closest point was at a segment end
    /// ([`Separation::side`]). The contact's gap is signed by it, so that a step cannot
    /// settle a pair on the far side of each other.
    pub side: Vector3<f64>,
    /// Times this contact was re-linearised in the current step.
    pub relinearized: u8,
}

impl Coupling {
    /// Closest-point separation of a steric contact's two segments at positions `pos`.
    pub fn separation(&self, pos: &[Vector3<f64>]) -> Separation {
        let [a0, a1, b0, b1] = self.vertex.map(|v| v as usize);
        Separation::of(&pos[a0], &pos[a1], &pos[b0], &pos[b1])
    }

    /// Closest distance of a steric contact's two segments at positions `pos` (µm), negative
    /// when they crossed relative to the contact's side.
    pub fn signed_distance(&self, pos: &[Vector3<f64>]) -> f64 {
        self.separation(pos).signed(&self.side).0
    }

    /// Re-linearises a steric contact about the candidate positions `pos` = start + `dx`:
    /// closest points, normal and signed distance d* there (the normal kept on the contact's
    /// side, d* < 0 for a pair that passed through each other), so that the linear model is
    /// exact at the candidate (residual ρ = d* − 2r − g·Δx*) and pushes a crossed pair back.
    /// Returns d*.
    pub fn relinearize_steric(&mut self, pos: &[Vector3<f64>], dx: &[f64], pinned: &[bool]) -> f64 {
        let sep = self.separation(pos);
        let (d, n) = sep.signed(&self.side);
        if n == Vector3::zeros() {
            return d;
        }
        let (s, t) = (sep.s, sep.t);
        let w = [1.0 - s, s, -(1.0 - t), -t];
        let mut moved = 0.0;
        for a in 0..4 {
            let v = self.vertex[a] as usize;
            self.grad[a] = if pinned[v] {
                Vector3::zeros()
            } else {
                n * w[a]
            };
            moved += self.grad[a].dot(&Vector3::new(dx[3 * v], dx[3 * v + 1], dx[3 * v + 2]));
        }
        self.residual.x = d - self.contact - moved;
        self.relinearized = self.relinearized.saturating_add(1);
        d
    }

    /// Linearised residual after displacements `dx` (3 per vertex, global).
    pub fn residual_after(&self, dx: &[f64]) -> f64 {
        let mut r = self.residual.x;
        for a in 0..self.len as usize {
            let v = 3 * self.vertex[a] as usize;
            r += self.grad[a].dot(&Vector3::new(dx[v], dx[v + 1], dx[v + 2]));
        }
        r
    }

    /// Stiffness entry block (a, b) applied to `x` (a 3-vector).
    #[inline]
    pub fn block_apply(&self, a: usize, b: usize, x: &Vector3<f64>) -> Vector3<f64> {
        match self.kind {
            CouplingKind::RankOne => self.grad[a] * (self.k * self.grad[b].dot(x)),
            CouplingKind::Isotropic => x * (self.k * self.grad[a].x * self.grad[b].x),
        }
    }

    /// Entry (c, d) of the 3×3 stiffness block (a, b).
    #[inline]
    pub fn entry(&self, a: usize, b: usize, c: usize, d: usize) -> f64 {
        match self.kind {
            CouplingKind::RankOne => self.k * self.grad[a][c] * self.grad[b][d],
            CouplingKind::Isotropic => {
                if c == d {
                    self.k * self.grad[a].x * self.grad[b].x
                } else {
                    0.0
                }
            }
        }
    }

    /// Force on vertex a at start-of-step positions.
    #[inline]
    pub fn force(&self, a: usize) -> Vector3<f64> {
        match self.kind {
            CouplingKind::RankOne => self.grad[a] * (-self.k * self.residual.x),
            CouplingKind::Isotropic => self.residual * (-self.k * self.grad[a].x),
        }
    }
}

/// A pair of segments of different filaments within the search reach of each other but not
/// touching at the start of the step: it joins the step's solve as a steric contact if it comes
/// within 2r (engine::mechanics). Kept compact: most never join.
#[derive(Debug, Clone, Copy)]
pub struct Candidate {
    /// First vertex of each segment (segment = vertex, vertex + 1).
    pub vertex: [u32; 2],
    /// Filament index of each segment.
    pub filament: [u32; 2],
    /// Closest distance at the start of the step (µm), ≥ 2r.
    pub distance: f64,
    /// The pair's side at the start of the step ([`Separation::side`]).
    pub side: Vector3<f64>,
}

impl Candidate {
    /// The steric contact of this pair (stiffness `k`, contact distance `contact`, the side
    /// it started the step on), active, with its linearisation still to be made
    /// ([`Coupling::relinearize_steric`]).
    pub fn contact(&self, k: f64, contact: f64) -> Coupling {
        let [a, b] = self.vertex;
        let [fa, fb] = self.filament;
        Coupling {
            kind: CouplingKind::RankOne,
            k,
            len: 4,
            vertex: [a, a + 1, b, b + 1],
            filament: [fa, fa, fb, fb],
            grad: [Vector3::zeros(); 4],
            residual: Vector3::zeros(),
            unilateral: true,
            active: true,
            contact,
            side: self.side,
            relinearized: 0,
        }
    }

    /// Closest-point separation of the two segments at positions `pos`.
    pub fn separation(&self, pos: &[Vector3<f64>]) -> Separation {
        let [a, b] = self.vertex.map(|v| v as usize);
        Separation::of(&pos[a], &pos[a + 1], &pos[b], &pos[b + 1])
    }
}

/// Steric settings of a step.
#[derive(Debug, Clone, Copy)]
pub struct StericConstants {
    /// K_steric (pN/µm).
    pub stiffness: f64,
    /// Contact distance 2r (µm).
    pub contact: f64,
    /// Pairs closer than `contact + margin` at the start of a step are candidate contacts.
    pub margin: f64,
}

/// Scratch for the contact search.
#[derive(Debug, Clone, Default)]
pub struct ContactSearch {
    grid: SegmentGrid,
    midpoints: Vec<Vector3<f64>>,
    segment_vertex: Vec<u32>,
    segment_filament: Vec<u32>,
    segment_local: Vec<u32>,
    /// Per filament: (mother index, mother segment of the junction) for daughters.
    junction: Vec<Option<(u32, u32)>>,
    /// The segments in the grid's cell order, with what a pair test reads of them.
    sorted: Vec<SortedSegment>,
    /// Per cell layer of the parallel search, what it found (kept to reuse the storage).
    found: Vec<(Vec<Coupling>, Vec<Candidate>)>,
}

/// A segment as the pair search reads it: its ends, its first vertex, its filament and its
/// place on it, and its index in the search's segment order.
#[derive(Debug, Clone, Copy, Default)]
struct SortedSegment {
    ends: [Vector3<f64>; 2],
    vertex: u32,
    filament: u32,
    local: u32,
    id: u32,
}

/// Branch settings of a step.
#[derive(Debug, Clone, Copy)]
pub struct BranchConstants {
    /// Zero-length spring stiffness (pN/µm).
    pub link_stiffness: f64,
    /// Angular stiffness (pN·µm/rad).
    pub angular_stiffness: f64,
    /// Rest angle (rad).
    pub angle: f64,
}

/// Segment of the mother holding arc length `s`, and the fraction along it.
pub fn junction_segment(mother_len: f64, vertices: u32, s: f64) -> (u32, f64) {
    let b = mother_len / (vertices - 1) as f64;
    let s = s.clamp(0.0, mother_len);
    let j = ((s / b).floor() as u32).min(vertices - 2);
    (j, ((s - j as f64 * b) / b).clamp(0.0, 1.0))
}

impl ContactSearch {
    /// Appends to `out` the steric contacts among the segments of `world` (pairs of different
    /// filaments closer than 2r; a daughter's first segment and the mother segments next to its
    /// junction are excluded), and to `candidates` the pairs between 2r and 2r + margin.
    /// `pinned(v)` tells clamped vertices. On `pool` the cell layers are searched in parallel
    /// and their findings appended in layer order: the same lists as a serial search.
    pub fn steric_couplings(
        &mut self,
        world: &World,
        c: &StericConstants,
        pinned: &[bool],
        out: &mut Vec<Coupling>,
        candidates: &mut Vec<Candidate>,
        pool: Option<&rayon::ThreadPool>,
    ) {
        self.midpoints.clear();
        self.segment_vertex.clear();
        self.segment_filament.clear();
        self.segment_local.clear();
        let mut longest: f64 = 0.0;
        for (fi, f) in world.filaments.iter().enumerate() {
            let r = f.range();
            for k in 0..(f.vertex_count - 1) as usize {
                let (p, q) = (
                    &world.positions[r.start + k],
                    &world.positions[r.start + k + 1],
                );
                self.midpoints.push((p + q) * 0.5);
                self.segment_vertex.push((r.start + k) as u32);
                self.segment_filament.push(fi as u32);
                self.segment_local.push(k as u32);
            }
            longest = longest.max(f.segment_length());
        }
        self.junction.clear();
        for f in &world.filaments {
            self.junction.push(f.branch.and_then(|l| {
                let mi = world.filament_index(l.mother)?;
                let m = &world.filaments[mi];
                Some((
                    mi as u32,
                    junction_segment(m.length, m.vertex_count, l.arclength).0,
                ))
            }));
        }
        let reach = c.contact + c.margin;
        // two segments within `reach` have midpoints within `cell` (each end is at most half
        // a segment from its midpoint): the grid visits only those pairs
        let cell = longest + reach;
        self.grid.build(&self.midpoints, cell);
        let pos = &world.positions;
        // the pairs come cell by cell: their segments' data in that order is read from
        // nearby memory, not from all over the positions
        self.sorted.clear();
        self.sorted.extend(self.grid.sorted().iter().map(|&i| {
            let v = self.segment_vertex[i as usize];
            SortedSegment {
                ends: [pos[v as usize], pos[v as usize + 1]],
                vertex: v,
                filament: self.segment_filament[i as usize],
                local: self.segment_local[i as usize],
                id: i,
            }
        }));
        let (sorted, junction) = (&self.sorted, &self.junction);
        let excluded = |fa: u32, la: u32, fb: u32, lb: u32| -> bool {
            if la == 0 {
                if let Some((m, j)) = junction[fa as usize] {
                    if m == fb && lb + 1 >= j && lb <= j + 1 {
                        return true;
                    }
                }
            }
            false
        };
        // sorted positions k, l; the pair is (i, j) = the lower segment index first
        let visit =
            |k: usize, l: usize, out: &mut Vec<Coupling>, candidates: &mut Vec<Candidate>| {
                let (si, sj) = match sorted[k].id < sorted[l].id {
                    true => (&sorted[k], &sorted[l]),
                    false => (&sorted[l], &sorted[k]),
                };
                if si.filament == sj.filament {
                    return;
                }
                if excluded(si.filament, si.local, sj.filament, sj.local)
                    || excluded(sj.filament, sj.local, si.filament, si.local)
                {
                    return;
                }
                let (a0, b0) = (si.vertex as usize, sj.vertex as usize);
                let ([p0, p1], [q0, q1]) = (&si.ends, &sj.ends);
                let sep = Separation::of(p0, p1, q0, q1);
                let (s, t, d2) = (sep.s, sep.t, sep.vector.norm_squared());
                if d2 >= reach * reach {
                    return;
                }
                let d = d2.sqrt();
                if d >= c.contact {
                    candidates.push(Candidate {
                        vertex: [a0 as u32, b0 as u32],
                        filament: [si.filament, sj.filament],
                        distance: d,
                        side: sep.side(),
                    });
                    return;
                }
                let n = if d > 0.0 {
                    sep.vector / d
                } else {
                    Vector3::z()
                };
                let w = [1.0 - s, s, -(1.0 - t), -t];
                let verts = [a0 as u32, a0 as u32 + 1, b0 as u32, b0 as u32 + 1];
                let grad = [0, 1, 2, 3].map(|a| {
                    if pinned[verts[a] as usize] {
                        Vector3::zeros()
                    } else {
                        n * w[a]
                    }
                });
                out.push(Coupling {
                    kind: CouplingKind::RankOne,
                    k: c.stiffness,
                    len: 4,
                    vertex: verts,
                    filament: [si.filament, si.filament, sj.filament, sj.filament],
                    grad,
                    residual: Vector3::new(d - c.contact, 0.0, 0.0),
                    unilateral: true,
                    active: true,
                    contact: c.contact,
                    side: sep.side(),
                    relinearized: 0,
                });
            };
        let grid = &self.grid;
        match pool {
            Some(p) if grid.slabs() > 1 => {
                use rayon::prelude::*;
                let slabs = grid.slabs();
                if self.found.len() < slabs {
                    self.found.resize_with(slabs, Default::default);
                }
                p.install(|| {
                    self.found[..slabs]
                        .par_iter_mut()
                        .enumerate()
                        .for_each(|(z, (o, k))| {
                            o.clear();
                            k.clear();
                            grid.for_each_sorted_pair_from_slabs(z..z + 1, |a, b| {
                                visit(a, b, o, k)
                            });
                        })
                });
                for (o, k) in &self.found[..slabs] {
                    out.extend_from_slice(o);
                    candidates.extend_from_slice(k);
                }
            }
            _ => grid.for_each_sorted_pair_from_slabs(0..grid.slabs(), |a, b| {
                visit(a, b, out, candidates)
            }),
        }
    }
}

/// Appends the couplings of every branch junction (zero-length spring and angular spring).
pub fn branch_couplings(world: &World, c: &BranchConstants, out: &mut Vec<Coupling>) {
    let pos = &world.positions;
    for (di, d) in world.filaments.iter().enumerate() {
        let Some(link) = d.branch else { continue };
        let Some(mi) = world.filament_index(link.mother) else {
            continue;
        };
        let m = &world.filaments[mi];
        let (j, u) = junction_segment(m.length, m.vertex_count, link.arclength);
        let mj = m.first + j;
        let d0 = d.first;
        let anchor = pos[mj as usize] * (1.0 - u) + pos[mj as usize + 1] * u;
        let r = pos[d0 as usize] - anchor;
        out.push(Coupling {
            kind: CouplingKind::Isotropic,
            k: c.link_stiffness,
            len: 3,
            vertex: [d0, mj, mj + 1, 0],
            filament: [di as u32, mi as u32, mi as u32, 0],
            grad: [
                Vector3::new(1.0, 0.0, 0.0),
                Vector3::new(-(1.0 - u), 0.0, 0.0),
                Vector3::new(-u, 0.0, 0.0),
                Vector3::zeros(),
            ],
            residual: r,
            unilateral: false,
            active: true,
            contact: 0.0,
            side: Vector3::zeros(),
            relinearized: 0,
        });
        if c.angular_stiffness > 0.0 {
            let (x0, x1) = (&pos[mj as usize], &pos[mj as usize + 1]);
            let (y0, y1) = (&pos[d0 as usize], &pos[d0 as usize + 1]);
            let (theta, g) = branch::angle_and_gradient(x0, x1, y0, y1);
            out.push(Coupling {
                kind: CouplingKind::RankOne,
                k: c.angular_stiffness,
                len: 4,
                vertex: [mj, mj + 1, d0, d0 + 1],
                filament: [mi as u32, mi as u32, di as u32, di as u32],
                grad: g,
                residual: Vector3::new(theta - c.angle, 0.0, 0.0),
                unilateral: false,
                active: true,
                contact: 0.0,
                side: Vector3::zeros(),
                relinearized: 0,
            });
        }
    }
}
