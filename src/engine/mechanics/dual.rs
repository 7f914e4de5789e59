//! The coupled solve in contact space (the Schur complement of the filament blocks).
//!
//! The step's matrix is A = B + G·K·Gᵀ: B holds every filament's own block (drag, bending,
//! axial penalty, walls; block diagonal, banded, factorised exactly as L·Lᵀ) and each column
//! g_c of G one rank-one coupling of stiffness k_c (a steric contact, an angular spring, or one
//! Cartesian component of a branch's zero-length spring), with its start-of-step residual ρ_c.
//! The step (B + G·K·Gᵀ)·Δx = b − G·K·ρ is solved exactly through the column forces
//! μ = K·(Gᵀ·Δx + ρ):
//!
//!   S·μ = Gᵀ·B⁻¹·b + ρ,  S = K⁻¹ + Gᵀ·B⁻¹·G,  Δx = B⁻¹·(b − G·μ).
//!
//! S has one row per column and couples two columns only when they touch a common filament,
//! so it is small and sparse (tens of entries per row); it is built from W_f = L_f⁻¹·G_f per
//! filament (S_f = W_fᵀ·W_f) and solved by conjugate gradient preconditioned by symmetric
//! block Gauss–Seidel, one block per pair of filaments (the contacts of a pair are nearly
//! parallel columns; each block is applied exactly). The rows of a group share their columns
//! below it (each reaches the earlier columns on either of the pair's filaments), so the sweeps
//! serve a group's rows together, one load of each column for all of them.
//! The residual of the full system after any iterate μ is b − A·Δx = −G·K·r_S (r_S the
//! residual of S), so the iteration stops on the full system's own criteria.
//!
//! For threads, the filaments are cut into two sides at the median x of their ends, and the
//! columns ordered in classes: 0 and 1 within side 0 and side 1, then the interface (a
//! filament of each side), itself cut by the median y of the filaments' ends into 2 and 3
//! (both filaments below, both above) and the mixed rest, 4. Classes 0 and 1 share no
//! filament, so S does not couple them: their rows of every sweep are independent and run at
//! once; so do 2 and 3, which reach only the interiors and themselves; class 4 (a few per cent
//! of the columns) runs on one thread.
//! The order is fixed by the positions, not by the threads, so the arithmetic is the same on
//! one thread or two.

use super::team::{self, Criterion, Split};
use super::{run_jobs, split_lengths, Block};
use crate::engine::coupling::{Coupling, CouplingKind};
use crate::solver::cg::CgInfo;
use nalgebra::Vector3;
use std::sync::atomic::{AtomicUsize, Ordering};

/// One column of G.
#[derive(Debug, Clone, Copy, Default)]
struct Column {
    coupling: u32,
    /// Cartesian component of an isotropic coupling; 0 for a rank-one coupling.
    axis: u8,
    k: f64,
    /// Start-of-step residual ρ_c.
    rho: f64,
    /// The filaments it touches (the second equals the first when it touches only one) and
    /// its slot in each filament's column list.
    filaments: [u32; 2],
    slots: [u32; 2],
}

/// The gradient of column `axis` of coupling `cp` on its vertex `a`.
#[inline]
fn entry(cp: &Coupling, axis: u8, a: usize) -> Vector3<f64> {
    match cp.kind {
        CouplingKind::RankOne => cp.grad[a],
        CouplingKind::Isotropic => {
            let mut e = Vector3::zeros();
            e[axis as usize] = cp.grad[a].x;
            e
        }
    }
}

/// rhs ← rhs − G·K·ρ over `columns`: adds the couplings' start-of-step forces to the own
/// forces, column by column.
fn add_column_forces(columns: &[Column], couplings: &[Coupling], rhs: &mut [f64]) {
    for col in columns {
        let cp = &couplings[col.coupling as usize];
        let coef = -col.k * col.rho;
        for a in 0..cp.len as usize {
            let i = 3 * cp.vertex[a] as usize;
            let e = entry(cp, col.axis, a) * coef;
            rhs[i] += e.x;
            rhs[i + 1] += e.y;
            rhs[i + 2] += e.z;
        }
    }
}

/// Columns of a coupling: 1 for rank one, 3 (its Cartesian components) for isotropic.
fn column_count(cp: &Coupling) -> u32 {
    match cp.kind {
        CouplingKind::RankOne => 1,
        CouplingKind::Isotropic => 3,
    }
}

/// The class of a column (module doc) from the tags of its two filaments (bit 0: the side of
/// the median x, bit 1: of the median y): 0 or 1 within a side, 2 or 3 across the sides within
/// one half in y, [`team::MIXED`] across both.
fn column_class(tags: [u8; 2]) -> usize {
    let [a, b] = tags.map(usize::from);
    if a & 1 == b & 1 {
        a & 1
    } else if a >> 1 == b >> 1 {
        2 + (a >> 1)
    } else {
        team::MIXED
    }
}

/// Per-filament products of the contact-space solve.
#[derive(Debug, Clone, Default)]
pub(super) struct FilamentProducts {
    /// v = L⁻¹·b (3n).
    v: Vec<f64>,
    /// W = L⁻¹·G_f, one column of 3n per slot.
    w: Vec<f64>,
    /// First row of each W column that can be nonzero.
    first_row: Vec<usize>,
    /// S_f = Wᵀ·W, slots × slots, row-major (full).
    gram: Vec<f64>,
    /// Wᵀ·v per slot.
    wv: Vec<f64>,
}

/// Scratch and result of the contact-space solve, reused from solve to solve.
#[derive(Debug, Default)]
pub(super) struct ContactSpace {
    columns: Vec<Column>,
    /// Per filament, its columns (CSR over `slot_column`, ascending column order).
    slot_start: Vec<u32>,
    slot_column: Vec<u32>,
    products: Vec<FilamentProducts>,
    /// The lower triangle of S in CSR (row c: columns d ≤ c, ascending) and the right-hand
    /// side; the rows of the second thread's half while they are assembled.
    rows: Rows,
    upper_rows: Rows,
    /// Per row, the end of its entries outside its own group (those of the sweeps).
    row_split: Vec<u32>,
    /// The preconditioner's blocks: the columns of one pair of filaments (`group_start`, CSR
    /// over columns), each with the inverse of its diagonal block (row-major, at
    /// `group_offset`).
    group_start: Vec<u32>,
    group_offset: Vec<usize>,
    group_factor: Vec<f64>,
    /// Each group's diagonal block itself (row-major, both triangles, at `group_offset`).
    group_block: Vec<f64>,
    /// Column forces μ (pN, or pN·µm for an angle).
    mu: Vec<f64>,
    /// μ of every coupling after the last solve, the warm start of the next one in the step
    /// (and, through [`crate::engine::warm_start`], of the next step).
    coupling_mu: Vec<[f64; 3]>,
    /// Vertices some column touches (ascending), and per touched vertex the terms k_c·g_c(v)
    /// of its columns (CSR over `terms`), to gather the full-system residual.
    touched: Vec<u32>,
    term_start: Vec<u32>,
    terms: Vec<(u32, Vector3<f64>)>,
    /// Position of a vertex in `touched` while indexing (u32::MAX otherwise).
    vertex_position: Vec<u32>,
    team: team::Workspace,
    /// Scratch, kept to reuse its storage: fill cursors of `index`, its ordering of the
    /// columns (bucket starts, the order, the reordered columns), and per thread the dense
    /// inverse and unit vector of `factor_groups`.
    fill: Vec<u32>,
    bucket_start: Vec<u32>,
    order: Vec<u32>,
    sorted_columns: Vec<Column>,
    /// Per column as listed (coupling order), its position after the ordering.
    sorted_position: Vec<u32>,
    group_scratch: [[Vec<f64>; 2]; 2],
    /// The columns are ordered in five classes (module doc): those coupling only filaments of
    /// side 0, only of side 1, the interface's two parts and its mixed rest. Columns and
    /// groups of the first four.
    class_columns: [usize; 4],
    class_groups: [usize; 4],
}

/// How the solve of S stops: the full system's residual against these bounds.
#[derive(Debug, Clone, Copy)]
pub(super) struct Stop<'a> {
    /// Stop when ‖b − A·Δx‖₂ ≤ `tolerance`·‖b‖₂...
    pub tolerance: f64,
    pub rhs_norm: f64,
    /// ...or when every |r_i|·`mobility`_i ≤ `bound` (µm; 0 = not used).
    pub mobility: &'a [f64],
    pub bound: f64,
    pub max_iterations: u32,
}

impl ContactSpace {
    /// Sets the warm starts at the start of a step: per coupling of the step, `warm` (0 for
    /// the couplings beyond it).
    pub(super) fn begin_step(&mut self, couplings: usize, warm: &[[f64; 3]]) {
        self.coupling_mu.clear();
        self.coupling_mu
            .extend_from_slice(&warm[..warm.len().min(couplings)]);
        self.coupling_mu.resize(couplings, [0.0; 3]);
    }

    /// μ of every coupling of the step after its last solve (pN, or pN·µm for an angle; 3
    /// components for an isotropic coupling, 1 for a rank-one).
    pub(super) fn coupling_forces(&self) -> &[[f64; 3]] {
        &self.coupling_mu
    }

    /// Number of columns (0: the blocks alone are the exact solve).
    pub(super) fn columns(&self) -> usize {
        self.columns.len()
    }

    /// Lists the columns of the active couplings, ordered by class (the side, 0 or 1, shared
    /// by both filaments of a column, or the interface), and indexes them by filament.
    /// `side` gives each filament's side; it must not change within a step (re-solves reuse
    /// the products of untouched filaments, whose columns must keep their relative order).
    pub(super) fn index(&mut self, couplings: &[Coupling], side: &[u8], vertices: usize) {
        let filaments = side.len();
        // couplings that joined since the start of the step have no force yet
        self.coupling_mu.resize(couplings.len(), [0.0; 3]);
        self.columns.clear();
        self.slot_start.clear();
        self.slot_start.resize(filaments + 1, 0);
        for (ci, cp) in couplings.iter().enumerate().filter(|(_, c)| c.active) {
            let first = cp.filament[0];
            let other = (1..cp.len as usize)
                .map(|a| cp.filament[a])
                .find(|&f| f != first)
                .unwrap_or(first);
            let (f0, f1) = (first.min(other), first.max(other));
            for axis in 0..column_count(cp) as u8 {
                self.columns.push(Column {
                    coupling: ci as u32,
                    axis,
                    k: cp.k,
                    rho: cp.residual[axis as usize],
                    filaments: [f0, f1],
                    slots: [0, 0],
                });
                self.slot_start[f0 as usize + 1] += 1;
                if f1 != f0 {
                    self.slot_start[f1 as usize + 1] += 1;
                }
            }
        }
        for f in 0..filaments {
            self.slot_start[f + 1] += self.slot_start[f];
        }
        // by class, then the columns of one pair of filaments consecutive, in coupling order:
        // they form one block of the preconditioner
        let class = |c: &Column| column_class(c.filaments.map(|f| side[f as usize]));
        self.order_by_class_and_pair(&class, filaments);
        self.group_start.clear();
        self.class_columns = [0; 4];
        self.class_groups = [0; 4];
        for (c, col) in self.columns.iter().enumerate() {
            let k = class(col);
            let first = c == 0 || self.columns[c - 1].filaments != col.filaments;
            if first {
                self.group_start.push(c as u32);
            }
            if k < team::MIXED {
                self.class_columns[k] += 1;
                self.class_groups[k] += first as usize;
            }
        }
        self.group_start.push(self.columns.len() as u32);
        self.slot_column.clear();
        self.slot_column
            .resize(self.slot_start[filaments] as usize, 0);
        let fill = &mut self.fill;
        fill.clear();
        fill.extend_from_slice(&self.slot_start[..filaments]);
        for (c, col) in self.columns.iter_mut().enumerate() {
            for side in 0..2 {
                let f = col.filaments[side] as usize;
                if side == 1 && col.filaments[1] == col.filaments[0] {
                    col.slots[1] = col.slots[0];
                    continue;
                }
                col.slots[side] = fill[f] - self.slot_start[f];
                self.slot_column[fill[f] as usize] = c as u32;
                fill[f] += 1;
            }
        }
        const NONE: u32 = u32::MAX;
        // the vertices and terms come from the active couplings in their own order (read in
        // sequence, where the sorted columns would reach them at random), each column known
        // by its sorted position
        self.sorted_position.clear();
        self.sorted_position.resize(self.columns.len(), 0);
        for (c, &listed) in self.order.iter().enumerate() {
            self.sorted_position[listed as usize] = c as u32;
        }
        let active = || couplings.iter().filter(|c| c.active);
        self.vertex_position.resize(vertices, NONE);
        for cp in active() {
            for &v in &cp.vertex[..cp.len as usize] {
                self.vertex_position[v as usize] = 0;
            }
        }
        // ascending by a scan of the marks (cheaper than sorting the touched vertices)
        self.touched.clear();
        self.touched
            .extend((0..vertices as u32).filter(|&v| self.vertex_position[v as usize] != NONE));
        self.term_start.clear();
        self.term_start.resize(self.touched.len() + 1, 0);
        for (i, &v) in self.touched.iter().enumerate() {
            self.vertex_position[v as usize] = i as u32;
        }
        for cp in active() {
            let axes = column_count(cp);
            for &v in &cp.vertex[..cp.len as usize] {
                self.term_start[self.vertex_position[v as usize] as usize + 1] += axes;
            }
        }
        for i in 0..self.touched.len() {
            self.term_start[i + 1] += self.term_start[i];
        }
        self.terms.clear();
        self.terms.resize(
            self.term_start[self.touched.len()] as usize,
            (0, Vector3::zeros()),
        );
        let fill = &mut self.fill;
        fill.clear();
        fill.extend_from_slice(&self.term_start[..self.touched.len()]);
        let mut listed = 0;
        for cp in active() {
            for axis in 0..column_count(cp) as u8 {
                let c = self.sorted_position[listed];
                listed += 1;
                for a in 0..cp.len as usize {
                    let i = self.vertex_position[cp.vertex[a] as usize] as usize;
                    self.terms[fill[i] as usize] = (c, entry(cp, axis, a) * cp.k);
                    fill[i] += 1;
                }
            }
        }
        // each vertex's terms by column, as the stopping test sums them
        for w in self.term_start.windows(2) {
            let terms = &mut self.terms[w[0] as usize..w[1] as usize];
            for k in 1..terms.len() {
                let mut j = k;
                while j > 0 && terms[j - 1].0 > terms[j].0 {
                    terms.swap(j - 1, j);
                    j -= 1;
                }
            }
        }
        for &v in &self.touched {
            self.vertex_position[v as usize] = NONE;
        }
        self.mu.clear();
        self.mu.extend(
            self.columns
                .iter()
                .map(|c| self.coupling_mu[c.coupling as usize][c.axis as usize]),
        );
    }

    /// Orders the columns, listed in coupling order (and axis order within a coupling), by
    /// (`class`, first filament, second filament, coupling, axis): a stable counting sort on
    /// (class, first filament), then each bucket by its second filament, stably. Linear in the
    /// columns (plus the buckets), and the same order as a full sort on that key.
    fn order_by_class_and_pair(&mut self, class: &impl Fn(&Column) -> usize, filaments: usize) {
        let bucket = |c: &Column| class(c) * filaments + c.filaments[0] as usize;
        let starts = &mut self.bucket_start;
        starts.clear();
        starts.resize((team::MIXED + 1) * filaments + 1, 0);
        for col in &self.columns {
            starts[bucket(col) + 1] += 1;
        }
        for b in 1..starts.len() {
            starts[b] += starts[b - 1];
        }
        let fill = &mut self.fill;
        fill.clear();
        fill.extend_from_slice(&starts[..starts.len() - 1]);
        self.order.clear();
        self.order.resize(self.columns.len(), 0);
        for (i, col) in self.columns.iter().enumerate() {
            let b = bucket(col);
            self.order[fill[b] as usize] = i as u32;
            fill[b] += 1;
        }
        let columns = &self.columns;
        for b in starts.windows(2) {
            // the index in the key keeps the coupling order (the columns were listed in it)
            self.order[b[0] as usize..b[1] as usize]
                .sort_unstable_by_key(|&i| (columns[i as usize].filaments[1], i));
        }
        self.sorted_columns.clear();
        self.sorted_columns
            .extend(self.order.iter().map(|&i| columns[i as usize]));
        std::mem::swap(&mut self.columns, &mut self.sorted_columns);
    }

    /// rhs ← rhs − G·K·ρ (the couplings' start-of-step forces added to the own forces), and
    /// per filament marked `dirty`: v = L⁻¹·b, W = L⁻¹·G_f, S_f = Wᵀ·W and Wᵀ·v, from the
    /// factorised blocks and the filaments' own right-hand sides `own` (3 per vertex); the
    /// others keep those of the last solve. On `pool` the forces are added on one thread while
    /// the filaments' jobs run on the others (each result as when they run in turn).
    pub(super) fn forces_and_products(
        &mut self,
        blocks: &[Block],
        couplings: &[Coupling],
        own: &[f64],
        dirty: &[bool],
        rhs: &mut [f64],
        pool: Option<&rayon::ThreadPool>,
    ) {
        let ContactSpace {
            columns,
            slot_start,
            slot_column,
            products,
            ..
        } = self;
        let index = ColumnIndex {
            columns,
            slot_start,
            slot_column,
        };
        match pool {
            Some(p) => {
                p.install(|| {
                    rayon::join(
                        || add_column_forces(index.columns, couplings, rhs),
                        || filament_products(products, index, blocks, couplings, own, dirty, pool),
                    )
                });
            }
            None => {
                add_column_forces(index.columns, couplings, rhs);
                filament_products(products, index, blocks, couplings, own, dirty, pool);
            }
        }
    }
}

/// The columns and, per filament, its columns (CSR), as [`filament_products`] reads them.
#[derive(Clone, Copy)]
struct ColumnIndex<'a> {
    columns: &'a [Column],
    slot_start: &'a [u32],
    slot_column: &'a [u32],
}

/// The filaments' products of [`ContactSpace::forces_and_products`].
fn filament_products(
    products: &mut Vec<FilamentProducts>,
    index: ColumnIndex<'_>,
    blocks: &[Block],
    couplings: &[Coupling],
    own: &[f64],
    dirty: &[bool],
    pool: Option<&rayon::ThreadPool>,
) {
    products.resize_with(blocks.len(), Default::default);
    let ColumnIndex {
        columns,
        slot_start,
        slot_column,
    } = index;
    let jobs = products
        .iter_mut()
        .zip(blocks)
        .enumerate()
        .filter(|(fi, _)| dirty[*fi]);
    run_jobs(
        pool,
        blocks.len(),
        jobs,
        |(fi, (p, blk))| {
            let dim = 3 * blk.n;
            let off = 3 * blk.first;
            p.v.clear();
            p.v.extend_from_slice(&own[off..off + dim]);
            blk.factor.forward(&mut p.v, 0);
            let slots = &slot_column[slot_start[fi] as usize..slot_start[fi + 1] as usize];
            let m = slots.len();
            p.w.clear();
            p.w.resize(m * dim, 0.0);
            p.first_row.clear();
            for (s, &c) in slots.iter().enumerate() {
                let col = &columns[c as usize];
                let cp = &couplings[col.coupling as usize];
                let w = &mut p.w[s * dim..(s + 1) * dim];
                for a in 0..cp.len as usize {
                    if cp.filament[a] as usize != fi {
                        continue;
                    }
                    let l = 3 * (cp.vertex[a] as usize - blk.first);
                    let e = entry(cp, col.axis, a);
                    w[l] += e.x;
                    w[l + 1] += e.y;
                    w[l + 2] += e.z;
                }
                // pinned vertices carry zero gradients: the column may vanish here
                let first = w.iter().position(|&x| x != 0.0).unwrap_or(dim);
                if first < dim {
                    blk.factor.forward(w, first);
                }
                p.first_row.push(first);
            }
            p.gram.clear();
            p.gram.resize(m * m, 0.0);
            p.wv.clear();
            for s in 0..m {
                let ws = &p.w[s * dim..(s + 1) * dim];
                let fs = p.first_row[s];
                p.wv.push(dot_from(ws, &p.v, fs));
                // four entries of the row at a time (independent sums, one load of W_s)
                let mut t = 0;
                while t + 4 <= s + 1 {
                    let from: [usize; 4] = std::array::from_fn(|k| fs.max(p.first_row[t + k]));
                    let cols: [&[f64]; 4] =
                        std::array::from_fn(|k| &p.w[(t + k) * dim..(t + k + 1) * dim]);
                    let g = dot4_from(ws, cols, from);
                    for (k, g) in g.into_iter().enumerate() {
                        p.gram[s * m + t + k] = g;
                        p.gram[(t + k) * m + s] = g;
                    }
                    t += 4;
                }
                for t in t..=s {
                    let from = fs.max(p.first_row[t]);
                    let g = dot_from(ws, &p.w[t * dim..(t + 1) * dim], from);
                    p.gram[s * m + t] = g;
                    p.gram[t * m + s] = g;
                }
            }
        },
        |()| {},
    );
}

impl ContactSpace {
    /// Assembles S = K⁻¹ + Σ_f S_f (its lower triangle, CSR: row c holds the columns d ≤ c in
    /// ascending order, the diagonal last) and the right-hand side Gᵀ·B⁻¹·b + ρ, then the
    /// preconditioner's blocks. Large systems do it on the two threads of `pool`, each row and
    /// group computed as on one thread.
    pub(super) fn assemble(&mut self, pool: Option<&rayon::ThreadPool>) {
        let nc = self.columns.len();
        let pool = pool.filter(|p| nc >= MIN_PARALLEL_COLUMNS && p.current_num_threads() >= 2);
        let cut = match pool {
            Some(_) => half_of_the_entries(&self.columns),
            None => nc,
        };
        let rows = RowSource {
            columns: &self.columns,
            slot_start: &self.slot_start,
            slot_column: &self.slot_column,
            products: &self.products,
        };
        let (first, second) = (&mut self.rows, &mut self.upper_rows);
        match pool {
            Some(p) => p.install(|| {
                rayon::join(
                    || rows.assemble(0..cut, first),
                    || rows.assemble(cut..nc, second),
                )
            }),
            None => (rows.assemble(0..cut, first), rows.assemble(cut..nc, second)),
        };
        // the second part's rows follow the first's
        let offset = first.column.len() as u32;
        first
            .start
            .extend(second.start[1..].iter().map(|e| e + offset));
        first.column.extend_from_slice(&second.column);
        first.value.extend_from_slice(&second.value);
        first.rhs.extend_from_slice(&second.rhs);
        debug_assert_eq!(first.rhs.len(), nc);
        self.factor_groups(pool);
    }

    /// The inverse of each group's diagonal block of S (row-major), from its dense Cholesky
    /// factor, and the block itself. A pivot lost to rounding (columns of one pair nearly
    /// parallel) is replaced by the diagonal entry, which keeps the preconditioner positive
    /// definite. On the two threads of `pool` when given, each taking half of the groups.
    fn factor_groups(&mut self, pool: Option<&rayon::ThreadPool>) {
        let groups = self.group_start.len() - 1;
        self.group_offset.clear();
        let mut size = 0;
        for g in 0..groups {
            self.group_offset.push(size);
            let m = (self.group_start[g + 1] - self.group_start[g]) as usize;
            size += m * m;
        }
        for v in [&mut self.group_factor, &mut self.group_block] {
            v.clear();
            v.resize(size, 0.0);
        }
        self.row_split.clear();
        self.row_split.resize(self.columns.len(), 0);
        // the halves' groups hold about half of the rows' entries each (the work of a group
        // is its rows' split and its block's factorisation)
        let cut = match pool {
            Some(_) => {
                let half = self.rows.column.len() as u32 / 2;
                let start = &self.rows.start;
                self.group_start[..groups].partition_point(|&c| start[c as usize] < half)
            }
            None => groups,
        };
        let (first_size, first_columns) = match cut < groups {
            true => (self.group_offset[cut], self.group_start[cut] as usize),
            false => (size, self.columns.len()),
        };
        let (f0, f1) = self.group_factor.split_at_mut(first_size);
        let (b0, b1) = self.group_block.split_at_mut(first_size);
        let (s0, s1) = self.row_split.split_at_mut(first_columns);
        let [w0, w1] = &mut self.group_scratch;
        let blocks = GroupSource {
            rows: &self.rows,
            group_start: &self.group_start,
            group_offset: &self.group_offset,
        };
        match pool {
            Some(p) => p.install(|| {
                rayon::join(
                    || blocks.factor(0..cut, f0, b0, s0, w0),
                    || blocks.factor(cut..groups, f1, b1, s1, w1),
                )
            }),
            None => (
                blocks.factor(0..cut, f0, b0, s0, w0),
                blocks.factor(cut..groups, f1, b1, s1, w1),
            ),
        };
    }

    /// S and its preconditioner, with the columns' classes, for the team's solve.
    fn split(&self, relaxation: f64) -> Split<'_> {
        Split {
            lower: Lower {
                start: &self.rows.start,
                split: &self.row_split,
                column: &self.rows.column,
                value: &self.rows.value,
                groups: &self.group_start,
                offsets: &self.group_offset,
                inverses: &self.group_factor,
                blocks: &self.group_block,
                relaxation,
            },
            class_columns: self.class_columns,
            class_groups: self.class_groups,
        }
    }

    /// Solves S·μ = rhs from the warm start, stopping on the full system's residual; on two
    /// threads when `pool` has them and there are enough columns (module `team`: the same
    /// arithmetic as on one).
    pub(super) fn solve(
        &mut self,
        stop: Stop<'_>,
        relaxation: f64,
        pool: Option<&rayon::ThreadPool>,
    ) -> CgInfo {
        // the iterate and the workspace leave `self` for the solve (moved, not copied)
        let (mut mu, mut workspace) =
            (std::mem::take(&mut self.mu), std::mem::take(&mut self.team));
        let split = self.split(relaxation);
        let pool = pool.filter(|_| self.columns.len() >= MIN_PARALLEL_COLUMNS);
        let gather = ResidualGather {
            touched: &self.touched,
            term_start: &self.term_start,
            terms: &self.terms,
            stop,
        };
        // per half, where its next scan of the residual starts
        let resume = [AtomicUsize::new(0), AtomicUsize::new(0)];
        let measure = |h: usize, r: &team::Residual<'_>, complete: bool| {
            let half = gather.touched.len() / 2;
            let range = [0..half, half..gather.touched.len()][h].clone();
            let from = resume[h]
                .load(Ordering::Relaxed)
                .clamp(range.start, range.end);
            let (sum, within, violator) = gather.measure(range, |c| r.at(c), complete, from);
            resume[h].store(violator, Ordering::Relaxed);
            (sum, within)
        };
        let judge = |sum: f64, within: bool| gather.judge(sum, within);
        let criterion = Criterion {
            measure,
            judge,
            max_iterations: stop.max_iterations,
        };
        let info = team::solve(
            split,
            &self.rows.rhs,
            &mut mu,
            &mut workspace,
            &criterion,
            pool,
        );
        (self.mu, self.team) = (mu, workspace);
        for (col, &mu) in self.columns.iter().zip(&self.mu) {
            self.coupling_mu[col.coupling as usize][col.axis as usize] = mu;
        }
        info
    }

    /// Δx = B⁻¹·(b − G·μ) = L⁻ᵀ·(v − W·μ), per filament (in parallel), into `dx`.
    pub(super) fn displacements(
        &self,
        blocks: &[Block],
        dx: &mut [f64],
        pool: Option<&rayon::ThreadPool>,
    ) {
        let jobs = split_lengths(dx, blocks.iter().map(|b| 3 * b.n))
            .zip(blocks.iter().zip(&self.products))
            .enumerate();
        let (slot_start, slot_column, mu) = (&self.slot_start, &self.slot_column, &self.mu);
        run_jobs(
            pool,
            blocks.len(),
            jobs,
            |(fi, (x, (blk, p)))| {
                let dim = 3 * blk.n;
                x.copy_from_slice(&p.v);
                let slots = &slot_column[slot_start[fi] as usize..slot_start[fi + 1] as usize];
                for (s, &c) in slots.iter().enumerate() {
                    let m = mu[c as usize];
                    let from = p.first_row[s];
                    for (xi, wi) in x[from..]
                        .iter_mut()
                        .zip(&p.w[s * dim + from..(s + 1) * dim])
                    {
                        *xi -= m * wi;
                    }
                }
                blk.factor.backward(x);
            },
            |()| {},
        );
    }
}

/// The row at which the lower triangle of S is cut so that both parts hold about half of its
/// entries, estimated before it is assembled: row c has at most one entry per earlier column
/// on each of its filaments, which its slots count.
fn half_of_the_entries(columns: &[Column]) -> usize {
    let reach = |col: &Column| {
        let second = match col.filaments[1] != col.filaments[0] {
            true => col.slots[1] as u64,
            false => 0,
        };
        col.slots[0] as u64 + second + 1
    };
    let total: u64 = columns.iter().map(reach).sum();
    let mut sum = 0;
    columns
        .iter()
        .position(|col| {
            sum += reach(col);
            2 * sum >= total
        })
        .map_or(columns.len(), |c| c + 1)
}

/// Rows of S in CSR: `start` (one more than the rows, from 0), their columns and values, and
/// the right-hand side.
#[derive(Debug, Default)]
struct Rows {
    start: Vec<u32>,
    column: Vec<u32>,
    value: Vec<f64>,
    rhs: Vec<f64>,
}

/// What the rows of S are assembled from: the columns, their slots per filament and the
/// filaments' products.
#[derive(Clone, Copy)]
struct RowSource<'a> {
    columns: &'a [Column],
    slot_start: &'a [u32],
    slot_column: &'a [u32],
    products: &'a [FilamentProducts],
}

impl RowSource<'_> {
    /// The rows `rows` of the lower triangle of S (row c: the columns d ≤ c sharing a
    /// filament with c, ascending, the diagonal last) and their right-hand sides, into `out`.
    fn assemble(&self, rows: std::ops::Range<usize>, out: &mut Rows) {
        out.start.clear();
        out.column.clear();
        out.value.clear();
        out.rhs.clear();
        out.start.push(0);
        let list = |f: usize| {
            &self.slot_column[self.slot_start[f] as usize..self.slot_start[f + 1] as usize]
        };
        for c in rows {
            let col = &self.columns[c];
            let [fa, fb] = col.filaments.map(|f| f as usize);
            let [sa, sb] = col.slots.map(|s| s as usize);
            let (la, pa) = (list(fa), &self.products[fa]);
            let ma = la.len();
            let mut rhs = col.rho + pa.wv[sa];
            let diag = 1.0 / col.k;
            let row = out.column.len();
            if fb == fa {
                for (t, &d) in la.iter().enumerate().take_while(|(_, &d)| d as usize <= c) {
                    out.column.push(d);
                    out.value.push(pa.gram[sa * ma + t]);
                }
            } else {
                let (lb, pb) = (list(fb), &self.products[fb]);
                let mb = lb.len();
                rhs += pb.wv[sb];
                // merge the two ascending lists, summing columns on both filaments
                let (mut i, mut j) = (0, 0);
                loop {
                    let (d, v) = match (la.get(i), lb.get(j)) {
                        (Some(&x), Some(&y)) if x == y => {
                            let v = pa.gram[sa * ma + i] + pb.gram[sb * mb + j];
                            i += 1;
                            j += 1;
                            (x, v)
                        }
                        (Some(&x), Some(&y)) if x < y => {
                            i += 1;
                            (x, pa.gram[sa * ma + i - 1])
                        }
                        (Some(&x), None) => {
                            i += 1;
                            (x, pa.gram[sa * ma + i - 1])
                        }
                        (_, Some(&y)) => {
                            j += 1;
                            (y, pb.gram[sb * mb + j - 1])
                        }
                        (None, None) => break,
                    };
                    if d as usize > c {
                        break;
                    }
                    out.column.push(d);
                    out.value.push(v);
                }
            }
            for (d, v) in out.column[row..].iter().zip(&mut out.value[row..]) {
                if *d as usize == c {
                    *v += diag;
                }
            }
            out.rhs.push(rhs);
            out.start.push(out.column.len() as u32);
        }
    }
}

/// What the preconditioner's blocks are built from: the rows of S and the groups.
#[derive(Clone, Copy)]
struct GroupSource<'a> {
    rows: &'a Rows,
    group_start: &'a [u32],
    group_offset: &'a [usize],
}

impl GroupSource<'_> {
    /// For the groups `groups`: each diagonal block (into `blocks`) and its inverse (into
    /// `inverses`), both slices starting at the first group's offset, and the end of each of
    /// their rows' entries outside the group (into `split`, from the first group's column).
    fn factor(
        &self,
        groups: std::ops::Range<usize>,
        inverses: &mut [f64],
        blocks: &mut [f64],
        split: &mut [u32],
        scratch: &mut [Vec<f64>; 2],
    ) {
        let Some(&base) = self.group_offset.get(groups.start) else {
            return;
        };
        let first_column = self.group_start[groups.start] as usize;
        let rows = self.rows;
        for g in groups {
            let (a, b) = (
                self.group_start[g] as usize,
                self.group_start[g + 1] as usize,
            );
            let m = b - a;
            let off = self.group_offset[g] - base;
            let l = &mut inverses[off..off + m * m];
            for c in a..b {
                let (ra, rb) = (rows.start[c] as usize, rows.start[c + 1] as usize);
                let outside = rows.column[ra..rb].partition_point(|&d| (d as usize) < a);
                split[c - first_column] = (ra + outside) as u32;
                for (&d, &v) in rows.column[ra..rb].iter().zip(&rows.value[ra..rb]) {
                    let d = d as usize;
                    if d >= a && d <= c {
                        l[(c - a) * m + (d - a)] = v;
                    }
                }
            }
            // the sweeps serve a group's rows together (`Lower::forward`): they must reach the
            // same columns below it, as the assembly makes them (a violation is a bug here)
            let below =
                |c: usize| &rows.column[rows.start[c] as usize..split[c - first_column] as usize];
            assert!(
                (a + 1..b).all(|c| below(c) == below(a)),
                "the rows of a group of S reach different columns below it"
            );
            let block = &mut blocks[off..off + m * m];
            block.copy_from_slice(l);
            for i in 0..m {
                for j in 0..i {
                    block[j * m + i] = block[i * m + j];
                }
            }
            if m == 1 {
                // a single contact: store 1/S_cc
                l[0] = 1.0 / l[0];
                continue;
            }
            for i in 0..m {
                for j in 0..=i {
                    let mut s = l[i * m + j];
                    for k in 0..j {
                        s -= l[i * m + k] * l[j * m + k];
                    }
                    if i == j {
                        let diag = l[i * m + i];
                        let pivot = if s > 1e-12 * diag { s } else { diag };
                        l[i * m + i] = pivot.sqrt();
                    } else {
                        l[i * m + j] = s / l[j * m + j];
                    }
                }
            }
            // the explicit inverse, column by column (applying it is one product, with no
            // chain of divisions)
            let [inverse, e] = scratch;
            inverse.clear();
            inverse.resize(m * m, 0.0);
            e.clear();
            e.resize(m, 0.0);
            for j in 0..m {
                e.fill(0.0);
                e[j] = 1.0;
                dense_solve(l, e);
                for i in 0..m {
                    inverse[i * m + j] = e[i];
                }
            }
            l.copy_from_slice(inverse);
        }
    }
}

/// The stopping test of the contact-space CG: the full system's residual −G·K·r_S gathered
/// per touched vertex (CSR `term_start` over `terms`, the terms k_c·g_c(v) of the columns at
/// each vertex), judged against the bounds of `stop`.
struct ResidualGather<'a> {
    touched: &'a [u32],
    term_start: &'a [u32],
    terms: &'a [(u32, Vector3<f64>)],
    stop: Stop<'a>,
}

impl ResidualGather<'_> {
    /// Over the touched vertices `range`: the squared norm of the residual and whether every
    /// coordinate, as a displacement, is within the Brownian bound. An incomplete measure stops
    /// once its part alone exceeds both criteria (the solve cannot have converged), which most
    /// iterations know after a few vertices: it tests [`ResidualGather::judge`]'s own
    /// expression on a prefix of the sum, which the complete sum can only exceed, so the
    /// decision is the complete measure's, bit for bit.
    /// `r(c)` is entry c of the residual of S. The scan starts at vertex `from` of the range
    /// and wraps around; it also returns the first vertex found outside the bound (`from` if
    /// none), where the next iteration's scan starts: the slow modes of the iteration keep
    /// their place, so the vertex that rules one iterate unconverged usually rules the next.
    fn measure(
        &self,
        range: std::ops::Range<usize>,
        r: impl Fn(usize) -> f64,
        complete: bool,
        from: usize,
    ) -> (f64, bool, usize) {
        let stop = &self.stop;
        let limit = (stop.tolerance * stop.rhs_norm).powi(2);
        let exceeds = |sum: f64| sum > limit && !self.judge(sum, false).1;
        let mut sum = 0.0;
        let mut within = stop.bound > 0.0;
        let mut violator = from;
        for i in (from..range.end).chain(range.start..from) {
            if !complete && !within && exceeds(sum) {
                break;
            }
            let terms = &self.terms[self.term_start[i] as usize..self.term_start[i + 1] as usize];
            let e: Vector3<f64> = terms
                .iter()
                .fold(Vector3::zeros(), |e, (c, kg)| e - kg * r(*c as usize));
            sum += e.norm_squared();
            if within {
                let m = stop.mobility[3 * self.touched[i] as usize];
                within = e.iter().all(|x| (x * m).abs() <= stop.bound);
                if !within {
                    violator = i;
                }
            }
        }
        (sum, within, violator)
    }

    /// The relative residual ‖b − A·Δx‖₂/‖b‖₂ of a squared norm `sum`, and whether the solve
    /// has converged (that, or `within` the Brownian bound everywhere).
    fn judge(&self, sum: f64, within: bool) -> (f64, bool) {
        let rel = if self.stop.rhs_norm > 0.0 {
            sum.sqrt() / self.stop.rhs_norm
        } else {
            0.0
        };
        (rel, rel <= self.stop.tolerance || within)
    }
}

/// Fewer columns than this solve on the calling thread: below it the second thread loses more
/// to the cache lines the two cores exchange than it gains (measured on this project's
/// machine: 0.7–0.9× at 4 900 columns, 1.1–1.45× from 6 500 on; BENCHMARKS.md).
const MIN_PARALLEL_COLUMNS: usize = 6144;

/// The lower triangle of S (CSR; row c holds the columns d ≤ c ascending, the diagonal last)
/// and the preconditioner's groups with the inverses of their diagonal blocks. Each operation
/// works on a range of rows or groups and on slices of the vectors that start at column
/// `base`: the rows of one half only reach columns of that half.
#[derive(Clone, Copy)]
pub(super) struct Lower<'a> {
    start: &'a [u32],
    /// Per row, the end of its entries outside its group.
    split: &'a [u32],
    column: &'a [u32],
    value: &'a [f64],
    groups: &'a [u32],
    offsets: &'a [usize],
    inverses: &'a [f64],
    /// The diagonal blocks themselves (D).
    blocks: &'a [f64],
    /// ω: the sweeps scale the other groups' terms by it (block SSOR; 1 = Gauss–Seidel).
    relaxation: f64,
}

impl Lower<'_> {
    /// Rows (columns of G).
    pub(super) fn rows(&self) -> usize {
        self.start.len() - 1
    }

    /// Groups of the preconditioner.
    pub(super) fn groups(&self) -> usize {
        self.groups.len() - 1
    }

    /// y += S·p over the rows in `rows` (both triangles' entries of those rows).
    pub(super) fn multiply_rows(
        &self,
        rows: std::ops::Range<usize>,
        p: &[f64],
        y: &mut [f64],
        base: usize,
    ) {
        for c in rows {
            let (a, b) = (self.start[c] as usize, self.start[c + 1] as usize);
            let (cols, vals) = (&self.column[a..b - 1], &self.value[a..b - 1]);
            let pc = p[c];
            let mut acc = self.value[b - 1] * pc;
            for (&d, &v) in cols.iter().zip(vals) {
                acc += v * p[d as usize];
                y[d as usize - base] += v * pc;
            }
            y[c - base] += acc;
        }
    }

    /// ω of the sweeps.
    pub(super) fn relaxation(&self) -> f64 {
        self.relaxation
    }

    /// (L·x)_c: row c's entries in earlier groups times x.
    pub(super) fn below_group(&self, c: usize, x: &[f64]) -> f64 {
        let (ra, rs) = (self.start[c] as usize, self.split[c] as usize);
        self.column[ra..rs]
            .iter()
            .zip(&self.value[ra..rs])
            .map(|(&d, &v)| v * x[d as usize])
            .sum()
    }

    /// y = D·x over the groups in `groups` (both slices start at column `base`).
    pub(super) fn block_product(
        &self,
        groups: std::ops::Range<usize>,
        x: &[f64],
        y: &mut [f64],
        base: usize,
        spill: &mut Vec<f64>,
    ) {
        for g in groups {
            let (a, b) = (self.groups[g] as usize, self.groups[g + 1] as usize);
            let block = &self.blocks[self.offsets[g]..];
            if b - a == 1 {
                // a single column (most pairs of filaments touch once)
                y[a - base] = block[0] * x[a - base];
                continue;
            }
            let range = a - base..b - base;
            // the common sizes straight from x (a copy of a few entries through `memcpy`
            // costs more than the product)
            match b - a {
                2 => small_product::<2>(block, &x[range.clone()], &mut y[range]),
                3 => small_product::<3>(block, &x[range.clone()], &mut y[range]),
                4 => small_product::<4>(block, &x[range.clone()], &mut y[range]),
                _ => {
                    y[range.clone()].copy_from_slice(&x[range.clone()]);
                    apply_inverse(block, &mut y[range], spill);
                }
            }
        }
    }

    /// Forward sweep (D + ω·L)·z = r over the groups in `groups`, given z of the earlier ones:
    /// those from column `base` on in `own` (with r, from `base`), those before it in `before`
    /// (from column 0; empty when the rows reach only `own`, as within a class of columns; the
    /// interface's two parts also reach the interiors).
    pub(super) fn forward(
        &self,
        groups: std::ops::Range<usize>,
        r: &[f64],
        before: &[f64],
        own: &mut [f64],
        base: usize,
        spill: &mut Vec<f64>,
    ) {
        for g in groups {
            let (a, b) = (self.groups[g] as usize, self.groups[g + 1] as usize);
            let (ra, rs) = (self.start[a] as usize, self.split[a] as usize);
            let cols = &self.column[ra..rs];
            // ascending: the entries before `base` first
            let inside = match before.is_empty() {
                true => 0,
                false => cols.partition_point(|&d| (d as usize) < base),
            };
            // a group's rows share their columns below it (module doc)
            match b - a {
                2 => self.forward_rows::<2>(a, cols, inside, r, before, own, base),
                3 => self.forward_rows::<3>(a, cols, inside, r, before, own, base),
                4 => self.forward_rows::<4>(a, cols, inside, r, before, own, base),
                _ => {
                    for c in a..b {
                        let (ra, rs) = (self.start[c] as usize, self.split[c] as usize);
                        let (cols, vals) = (&self.column[ra..rs], &self.value[ra..rs]);
                        let inside = match c == a || before.is_empty() {
                            true => inside,
                            false => cols.partition_point(|&d| (d as usize) < base),
                        };
                        let mut s = r[c - base];
                        for (&d, &v) in cols[..inside].iter().zip(&vals[..inside]) {
                            s -= self.relaxation * v * before[d as usize];
                        }
                        for (&d, &v) in cols[inside..].iter().zip(&vals[inside..]) {
                            s -= self.relaxation * v * own[d as usize - base];
                        }
                        own[c - base] = s;
                    }
                }
            }
            apply_inverse(
                &self.inverses[self.offsets[g]..],
                &mut own[a - base..b - base],
                spill,
            );
        }
    }

    /// The forward sweep's sums of the `M` rows of the group that starts at row `a`, whose
    /// entries below the group are in the columns `cols` (the same for all of them: each
    /// reaches the columns of earlier groups on either of the group's two filaments), the
    /// first `inside` of them in `before`. One load of each column's z serves every row; each
    /// row's sum runs in its own order, so the result is that of one row after the other.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn forward_rows<const M: usize>(
        &self,
        a: usize,
        cols: &[u32],
        inside: usize,
        r: &[f64],
        before: &[f64],
        own: &mut [f64],
        base: usize,
    ) {
        let omega = self.relaxation;
        let len = cols.len();
        let vals: [&[f64]; M] = std::array::from_fn(|j| {
            let start = self.start[a + j] as usize;
            debug_assert_eq!(self.split[a + j] as usize - start, len);
            &self.value[start..start + len]
        });
        let mut s: [f64; M] = std::array::from_fn(|j| r[a + j - base]);
        for (k, &d) in cols[..inside].iter().enumerate() {
            let z = before[d as usize];
            for j in 0..M {
                s[j] -= omega * vals[j][k] * z;
            }
        }
        for (k, &d) in cols.iter().enumerate().skip(inside) {
            let z = own[d as usize - base];
            for j in 0..M {
                s[j] -= omega * vals[j][k] * z;
            }
        }
        own[a - base..a - base + M].copy_from_slice(&s);
    }

    /// Backward sweep (D + ω·Lᵀ)·t = p over the groups in `groups`, last first (p, t and w
    /// start at column `base`, `later` at `later_base`): once a group's t is final, its rows'
    /// entries below the group carry ω·L·t into `later`, the sums of the earlier groups. It also
    /// sets the forward sweep's input w = p/ω − (2 − ω)/ω·D·t of Eisenstat's form, with
    /// D·t = p − ω·Lᵀ·t read off the sweep.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn backward(
        &self,
        groups: std::ops::Range<usize>,
        p: &[f64],
        t: &mut [f64],
        w: &mut [f64],
        base: usize,
        later: &mut [f64],
        later_base: usize,
        spill: &mut Vec<f64>,
    ) {
        let omega = self.relaxation;
        let (inverse_omega, diagonal_weight) = (1.0 / omega, (2.0 - omega) / omega);
        for g in groups.rev() {
            let (a, b) = (self.groups[g] as usize, self.groups[g + 1] as usize);
            let inverse = &self.inverses[self.offsets[g]..];
            for c in a..b {
                let dt = p[c - base] - later[c - later_base];
                t[c - base] = dt;
                w[c - base] = p[c - base] * inverse_omega - diagonal_weight * dt;
            }
            if b - a == 1 {
                t[a - base] *= inverse[0];
            } else {
                apply_inverse(inverse, &mut t[a - base..b - base], spill);
            }
            // each row's entries last first: the nearest earlier groups, which the sweep
            // needs next, are served first, and the sweep reads memory in one direction
            // (every entry reaches a different column, so the sums are unchanged)
            match b - a {
                2 => self.scatter_rows::<2>(a, t, base, later, later_base),
                3 => self.scatter_rows::<3>(a, t, base, later, later_base),
                4 => self.scatter_rows::<4>(a, t, base, later, later_base),
                _ => {
                    for c in a..b {
                        let (ra, rs) = (self.start[c] as usize, self.split[c] as usize);
                        let wt = self.relaxation * t[c - base];
                        for (&d, &v) in self.column[ra..rs].iter().zip(&self.value[ra..rs]).rev() {
                            later[d as usize - later_base] += v * wt;
                        }
                    }
                }
            }
        }
    }

    /// The backward sweep's hand-over from the `M` rows of the group that starts at row `a`
    /// (their t final) to the sums of the earlier groups: one read and write of each sum for
    /// all rows, which add to it row after row, as one row after the other would.
    #[inline(always)]
    fn scatter_rows<const M: usize>(
        &self,
        a: usize,
        t: &[f64],
        base: usize,
        later: &mut [f64],
        later_base: usize,
    ) {
        let (ra, rs) = (self.start[a] as usize, self.split[a] as usize);
        let cols = &self.column[ra..rs];
        let len = cols.len();
        let vals: [&[f64]; M] = std::array::from_fn(|j| {
            let start = self.start[a + j] as usize;
            debug_assert_eq!(self.split[a + j] as usize - start, len);
            &self.value[start..start + len]
        });
        let wt: [f64; M] = std::array::from_fn(|j| self.relaxation * t[a + j - base]);
        for (k, &d) in cols.iter().enumerate().rev() {
            let sum = &mut later[d as usize - later_base];
            for j in 0..M {
                *sum += vals[j][k] * wt[j];
            }
        }
    }
}

/// x ← M·x for a dense row-major m×m matrix M at the start of `inv` (m = x.len());
/// `scratch` holds the product.
#[inline]
fn apply_inverse(inv: &[f64], x: &mut [f64], scratch: &mut Vec<f64>) {
    // the common sizes with their loops unrolled (the same sums, in the same order)
    match x.len() {
        1 => x[0] *= inv[0],
        2 => apply_small_inverse::<2>(inv, x),
        3 => apply_small_inverse::<3>(inv, x),
        4 => apply_small_inverse::<4>(inv, x),
        _ => apply_any_inverse(inv, x, scratch),
    }
}

/// [`apply_inverse`] for a block of any size m ≥ 1.
fn apply_any_inverse(inv: &[f64], x: &mut [f64], scratch: &mut Vec<f64>) {
    let m = x.len();
    let product = |row: &[f64]| row.iter().zip(x.iter()).map(|(a, b)| a * b).sum::<f64>();
    // small blocks through the stack, larger ones through `scratch`
    const SMALL: usize = 8;
    if m <= SMALL {
        let mut y = [0.0; SMALL];
        for (yi, row) in y.iter_mut().zip(inv[..m * m].chunks_exact(m)) {
            *yi = product(row);
        }
        for (xi, yi) in x.iter_mut().zip(y) {
            *xi = yi;
        }
        return;
    }
    scratch.clear();
    scratch.extend(inv[..m * m].chunks_exact(m).map(product));
    x.copy_from_slice(scratch);
}

/// [`apply_inverse`] for a block of a size `M` known at compile time.
#[inline(always)]
fn apply_small_inverse<const M: usize>(inv: &[f64], x: &mut [f64]) {
    let v: [f64; M] = x[..M].try_into().expect("a block of M columns");
    small_product::<M>(inv, &v, x);
}

/// y = M·x for a dense row-major `M`×`M` matrix at the start of `m` (the sums of
/// [`apply_any_inverse`], in its order).
#[inline(always)]
fn small_product<const M: usize>(m: &[f64], x: &[f64], y: &mut [f64]) {
    let v: [f64; M] = x[..M].try_into().expect("a block of M columns");
    for (yi, row) in y[..M].iter_mut().zip(m[..M * M].chunks_exact(M)) {
        *yi = row.iter().zip(&v).map(|(a, b)| a * b).sum::<f64>();
    }
}

/// x ← (L·Lᵀ)⁻¹·x for a dense row-major Cholesky factor L of size x.len() (at the start of `l`).
#[inline]
fn dense_solve(l: &[f64], x: &mut [f64]) {
    let m = x.len();
    for i in 0..m {
        let mut s = x[i];
        for k in 0..i {
            s -= l[i * m + k] * x[k];
        }
        x[i] = s / l[i * m + i];
    }
    for i in (0..m).rev() {
        let mut s = x[i];
        for k in i + 1..m {
            s -= l[k * m + i] * x[k];
        }
        x[i] = s / l[i * m + i];
    }
}

/// ∑ from index `from` on.
#[inline]
fn dot_from(a: &[f64], b: &[f64], from: usize) -> f64 {
    a[from..].iter().zip(&b[from..]).map(|(x, y)| x * y).sum()
}

/// The four sums `dot_from(a, b[k], from[k])`, bit for bit (each in its own order), side by
/// side: each sum's own first terms, then the rows all four share, with one load of `a` each.
#[inline]
fn dot4_from(a: &[f64], b: [&[f64]; 4], from: [usize; 4]) -> [f64; 4] {
    let n = a.len();
    let common = from.into_iter().max().unwrap_or(0).min(n);
    let mut sum = [-0.0f64; 4];
    for k in 0..4 {
        for i in from[k].min(common)..common {
            sum[k] += a[i] * b[k][i];
        }
    }
    let (b0, b1, b2, b3) = (&b[0][..n], &b[1][..n], &b[2][..n], &b[3][..n]);
    for i in common..n {
        let x = a[i];
        sum[0] += x * b0[i];
        sum[1] += x * b1[i];
        sum[2] += x * b2[i];
        sum[3] += x * b3[i];
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand_core::{Rng, SeedableRng};

    /// A contact space holding the dense symmetric `s` (n × n) with preconditioner groups of
    /// the given sizes, the first columns and groups in classes 0–3 as `classes` counts them.
    fn space_of(
        s: &[f64],
        n: usize,
        sizes: &[usize],
        classes: [(usize, usize); 4],
    ) -> ContactSpace {
        let mut space = ContactSpace::default();
        space.group_start.push(0);
        for &m in sizes {
            let last = *space.group_start.last().unwrap();
            space.group_start.push(last + m as u32);
        }
        // as the engine's assembly does, every row of a group holds the columns below the
        // group that any of its rows reaches (the others as explicit zeros)
        space.rows.start.push(0);
        for g in space.group_start.windows(2) {
            let (a, b) = (g[0] as usize, g[1] as usize);
            for c in a..b {
                for d in 0..=c {
                    let reached = match d < a {
                        true => (a..b).any(|e| s[e * n + d] != 0.0),
                        false => s[c * n + d] != 0.0 || d == c,
                    };
                    if reached {
                        space.rows.column.push(d as u32);
                        space.rows.value.push(s[c * n + d]);
                    }
                }
                space.rows.start.push(space.rows.column.len() as u32);
            }
        }
        space.class_columns = classes.map(|c| c.0);
        space.class_groups = classes.map(|c| c.1);
        space.columns.resize(n, Column::default());
        space.factor_groups(None);
        space
    }

    /// The same PCG written out with the explicit SSOR preconditioner M = E·D⁻¹·Eᵀ,
    /// E = D + ω·L (dense): iterations to ‖b − S·x‖₂ ≤ tol·‖b‖₂ from x, and the solution.
    fn explicit_pcg(
        s: &[f64],
        n: usize,
        groups: &[u32],
        omega: f64,
        b: &[f64],
        x0: &[f64],
        tol: f64,
    ) -> (u32, Vec<f64>) {
        let group_of = |c: usize| groups.partition_point(|&g| g as usize <= c) - 1;
        let mut e = vec![0.0; n * n];
        let mut d = vec![0.0; n * n];
        for c in 0..n {
            for k in 0..n {
                if group_of(c) == group_of(k) {
                    d[c * n + k] = s[c * n + k];
                    e[c * n + k] = s[c * n + k];
                } else if k < c {
                    e[c * n + k] = omega * s[c * n + k];
                }
            }
        }
        let solve = |a: &[f64], rhs: &[f64]| {
            let m = nalgebra::DMatrix::from_row_slice(n, n, a);
            m.lu()
                .solve(&nalgebra::DVector::from_column_slice(rhs))
                .unwrap()
        };
        let et: Vec<f64> = (0..n * n).map(|i| e[(i % n) * n + i / n]).collect();
        let precondition = |r: &[f64]| {
            let y = solve(&e, r);
            let dy = nalgebra::DMatrix::from_row_slice(n, n, &d) * y;
            solve(&et, dy.as_slice()).as_slice().to_vec()
        };
        let sm = nalgebra::DMatrix::from_row_slice(n, n, s);
        let mut x = nalgebra::DVector::from_column_slice(x0);
        let bv = nalgebra::DVector::from_column_slice(b);
        let mut r = &bv - &sm * &x;
        let mut z = nalgebra::DVector::from_vec(precondition(r.as_slice()));
        let mut p = z.clone();
        let mut rz = r.dot(&z);
        for it in 1..=1000 {
            let q = &sm * &p;
            let alpha = rz / p.dot(&q);
            x += alpha * &p;
            r -= alpha * &q;
            if r.norm() <= tol * bv.norm() {
                return (it, x.as_slice().to_vec());
            }
            z = nalgebra::DVector::from_vec(precondition(r.as_slice()));
            let rz_new = r.dot(&z);
            p = &z + (rz_new / rz) * &p;
            rz = rz_new;
        }
        (u32::MAX, x.as_slice().to_vec())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        /// The team's CG (Eisenstat's form, no product with S) takes the iterations of the CG
        /// preconditioned explicitly by M = E·D⁻¹·Eᵀ and solves S·x = b, from a zero or a
        /// warm start, for any ω in (0, 2); its reported residual is the true one; and two
        /// threads give the bits of one. S: random sparse SPD with two interiors and two interface
        /// parts that do not couple, a mixed rest, groups of 1–3 columns.
        #[test]
        fn the_eisenstat_cg_has_the_iterates_of_the_explicit_ssor_cg(
            seed in any::<u64>(),
            omega in 0.2..1.8f64,
            warm in any::<bool>(),
        ) {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let mut uniform = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
            // classes: interior 0, interior 1, interface, as groups of 1–3 columns
            let mut sizes = Vec::new();
            let mut classes = [(0, 0); 4];
            let mut class = Vec::new();
            for (k, count) in [(0usize, 6usize), (1, 6), (2, 3), (3, 3), (4, 2)] {
                for _ in 0..count {
                    let m = 1 + (3.0 * uniform()) as usize % 3;
                    sizes.push(m);
                    class.extend(std::iter::repeat_n(k, m));
                    if k < team::MIXED {
                        classes[k].0 += m;
                        classes[k].1 += 1;
                    }
                }
            }
            let n = class.len();
            // S = K⁻¹-like diagonal + Gᵀ·G with sparse G whose rows never join the interiors
            let mut g = vec![0.0; 3 * n * n];
            for row in 0..3 * n {
                let pick = |u: f64| ((u * n as f64) as usize).min(n - 1);
                let (a, b) = (pick(uniform()), pick(uniform()));
                // the interiors do not couple, nor do the interface's two parts
                if [class[a], class[b]].iter().all(|&k| k < 2) && class[a] != class[b]
                    || [class[a], class[b]].iter().all(|&k| k == 2 || k == 3) && class[a] != class[b]
                {
                    continue;
                }
                g[row * n + a] = 2.0 * uniform() - 1.0;
                g[row * n + b] += 2.0 * uniform() - 1.0;
            }
            let mut s = vec![0.0; n * n];
            for c in 0..n {
                s[c * n + c] = 0.05 + uniform();
                for d in 0..n {
                    s[c * n + d] += (0..3 * n).map(|r| g[r * n + c] * g[r * n + d]).sum::<f64>();
                }
            }
            let space = space_of(&s, n, &sizes, classes);
            let b: Vec<f64> = (0..n).map(|_| 2.0 * uniform() - 1.0).collect();
            let x0: Vec<f64> = (0..n).map(|_| if warm { uniform() - 0.5 } else { 0.0 }).collect();
            let tol = 1e-10;
            let b_norm = b.iter().map(|v| v * v).sum::<f64>().sqrt();
            let criterion = Criterion {
                measure: |h: usize, r: &team::Residual<'_>, _: bool| {
                    let range = [0..n / 2, n / 2..n][h].clone();
                    (range.map(|c| r.at(c) * r.at(c)).sum::<f64>(), false)
                },
                judge: |sum: f64, _: bool| {
                    let rel = sum.sqrt() / b_norm;
                    (rel, rel <= tol)
                },
                max_iterations: 1000,
            };
            let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
            let mut runs = Vec::new();
            for threads in [None, Some(&pool)] {
                let mut x = x0.clone();
                let mut ws = team::Workspace::default();
                let info = team::solve(space.split(omega), &b, &mut x, &mut ws, &criterion, threads);
                runs.push((info, x));
            }
            let (info, x) = &runs[0];
            prop_assert!(info.converged);
            let (explicit_iterations, explicit_x) =
                explicit_pcg(&s, n, &space.group_start, omega, &b, &x0, tol);
            prop_assert!(
                info.iterations.abs_diff(explicit_iterations) <= 1,
                "{} iterations, explicit {}", info.iterations, explicit_iterations
            );
            let true_residual = (0..n)
                .map(|c| b[c] - (0..n).map(|d| s[c * n + d] * x[d]).sum::<f64>())
                .map(|r| r * r)
                .sum::<f64>()
                .sqrt()
                / b_norm;
            prop_assert!(true_residual <= 1.01 * tol, "true residual {true_residual:e}");
            prop_assert!((true_residual - info.relative_residual).abs() <= 1e-3 * tol);
            for (a, e) in x.iter().zip(&explicit_x) {
                prop_assert!((a - e).abs() <= 1e-7 * (1.0 + e.abs()), "{a} vs {e}");
            }
            prop_assert_eq!(runs[0].0.iterations, runs[1].0.iterations);
            let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            prop_assert_eq!(bits(&runs[0].1), bits(&runs[1].1));
        }

        /// The stopping test's early exit never changes a decision: for random residuals,
        /// terms, bounds and starting vertices, the two halves measured incompletely are judged as the complete
        /// measures are, and a converged judgement always comes from the complete sums.
        #[test]
        fn an_incomplete_measure_decides_as_the_complete_one(
            seed in any::<u64>(),
            vertices in 1usize..40,
            columns in 1usize..30,
            tolerance_exp in -8i32..0,
            residual_exp in -8i32..2,
            bound in prop_oneof![Just(0.0), 1e-4..10.0f64],
            start in 0.0..1.0f64,
        ) {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let mut uniform = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
            let touched: Vec<u32> = (0..vertices as u32).collect();
            let mut term_start = vec![0u32];
            let mut terms = Vec::new();
            for _ in 0..vertices {
                for _ in 0..1 + (4.0 * uniform()) as usize {
                    let kg = Vector3::new(uniform(), uniform(), uniform()) * 2.0
                        - Vector3::repeat(1.0);
                    let column = ((columns as f64 * uniform()) as usize).min(columns - 1);
                    terms.push((column as u32, kg));
                }
                term_start.push(terms.len() as u32);
            }
            let scale = 10f64.powi(residual_exp);
            let r: Vec<f64> = (0..columns).map(|_| scale * (2.0 * uniform() - 1.0)).collect();
            let mobility: Vec<f64> = (0..3 * vertices).map(|_| 0.5 + 1.5 * uniform()).collect();
            let gather = ResidualGather {
                touched: &touched,
                term_start: &term_start,
                terms: &terms,
                stop: Stop {
                    tolerance: 10f64.powi(tolerance_exp),
                    rhs_norm: 1.0,
                    mobility: &mobility,
                    bound: bound * scale,
                    max_iterations: 1,
                },
            };
            let half = vertices / 2;
            let from = [
                (start * half as f64) as usize,
                half + (start * (vertices - half) as f64) as usize,
            ];
            let judged = |complete: bool| {
                let (s0, w0, _) = gather.measure(0..half, |c| r[c], complete, from[0]);
                let (s1, w1, _) = gather.measure(half..vertices, |c| r[c], complete, from[1]);
                (gather.judge(s0 + s1, w0 && w1), s0, s1)
            };
            let ((rel, done), s0, s1) = judged(true);
            let ((rel_early, done_early), e0, e1) = judged(false);
            prop_assert_eq!(done, done_early);
            if done {
                prop_assert_eq!(rel.to_bits(), rel_early.to_bits());
                prop_assert_eq!((s0.to_bits(), s1.to_bits()), (e0.to_bits(), e1.to_bits()));
            }
        }

        #[test]
        fn the_unrolled_block_products_are_the_general_ones_bit_for_bit(
            m in 2usize..=4,
            values in proptest::collection::vec(-1e3f64..1e3, 20),
        ) {
            let inv = &values[..m * m];
            let x: Vec<f64> = values[16..16 + m].to_vec();
            let mut scratch = Vec::new();
            let (mut unrolled, mut general) = (x.clone(), x);
            apply_inverse(inv, &mut unrolled, &mut scratch);
            apply_any_inverse(inv, &mut general, &mut scratch);
            let bits = |v: &[f64]| v.iter().map(|e| e.to_bits()).collect::<Vec<_>>();
            prop_assert_eq!(bits(&unrolled), bits(&general));
        }

        #[test]
        fn four_sums_side_by_side_are_the_single_sums_bit_for_bit(
            n in 1usize..40,
            values in proptest::collection::vec(-1e3f64..1e3, 200),
            starts in proptest::collection::vec(0usize..45, 5),
        ) {
            // W columns as the products hold them: zero above their first nonzero row
            let column = |k: usize| -> Vec<f64> {
                (0..n).map(|i| if i < starts[k] { 0.0 } else { values[k * 40 + i] }).collect()
            };
            let a = column(4);
            let b: [Vec<f64>; 4] = std::array::from_fn(column);
            let from: [usize; 4] = std::array::from_fn(|k| starts[4].max(starts[k]).min(n));
            let four = dot4_from(&a, std::array::from_fn(|k| b[k].as_slice()), from);
            for k in 0..4 {
                prop_assert_eq!(four[k].to_bits(), dot_from(&a, &b[k], from[k]).to_bits());
            }
        }

        #[test]
        fn the_counting_sort_orders_the_columns_as_the_full_key_does(
            seed in 0u64..u64::MAX,
            filaments in 1usize..40,
            couplings in 0usize..300,
        ) {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let side: Vec<u8> = (0..filaments).map(|_| (rng.next_u32() % 4) as u8).collect();
            let mut space = ContactSpace::default();
            // listed as `index` lists them: in coupling order, 1 or 3 axes per coupling
            for coupling in 0..couplings as u32 {
                let a = rng.next_u32() % filaments as u32;
                let b = rng.next_u32() % filaments as u32;
                for axis in 0..[1, 3][(rng.next_u32() % 2) as usize] {
                    space.columns.push(Column {
                        coupling,
                        axis,
                        filaments: [a.min(b), a.max(b)],
                        ..Column::default()
                    });
                }
            }
            let class = |c: &Column| column_class(c.filaments.map(|f| side[f as usize]));
            let mut expected = space.columns.clone();
            expected.sort_unstable_by_key(|c| (class(c), c.filaments, c.coupling, c.axis));
            space.order_by_class_and_pair(&class, filaments);
            let key = |c: &Column| (c.coupling, c.axis);
            prop_assert_eq!(
                space.columns.iter().map(key).collect::<Vec<_>>(),
                expected.iter().map(key).collect::<Vec<_>>()
            );
        }

        #[test]
        fn the_assembly_cut_halves_the_rows_reach(
            slots in prop::collection::vec((0u32..60, 0u32..60, any::<bool>()), 0..200),
        ) {
            let columns: Vec<Column> = slots
                .iter()
                .map(|&(a, b, one_filament)| Column {
                    filaments: [0, if one_filament { 0 } else { 1 }],
                    slots: [a, b],
                    ..Column::default()
                })
                .collect();
            let reach = |c: &Column| {
                1 + c.slots[0] as u64 + (c.filaments[1] != c.filaments[0]) as u64 * c.slots[1] as u64
            };
            let total: u64 = columns.iter().map(reach).sum();
            let cut = half_of_the_entries(&columns);
            prop_assert!(cut <= columns.len());
            let before: u64 = columns[..cut].iter().map(reach).sum();
            // the first part holds half of the reach, and not one row more than it needs
            prop_assert!(2 * before >= total);
            if cut > 0 {
                prop_assert!(2 * (before - reach(&columns[cut - 1])) < total);
            }
        }
    }
}
