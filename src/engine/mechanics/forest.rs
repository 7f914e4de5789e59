//! The forest preconditioner: every filament block plus a spanning forest of the couplings
//! between filaments (branch junctions first, then steric contacts that close no cycle),
//! eliminated exactly. Children are factorised before their parents and pass them the Schur
//! complement of their coupling, which lands inside the parent's band (both sides of a tree
//! coupling are two consecutive vertices). Without couplings that close cycles this is the
//! exact solve of the step; otherwise it preconditions the conjugate gradient.

use super::{run_par, split_lengths, Block, Mechanics};
use crate::engine::coupling::Coupling;

/// The coupling of a filament with its parent in the spanning forest of couplings (branch
/// junctions first, then steric contacts that close no cycle), eliminated exactly by the
/// preconditioner. Both sides of such a coupling are two consecutive vertices.
#[derive(Debug, Clone, Default)]
pub(super) struct TreeLink {
    pub(super) parent: u32,
    /// First coordinate of the parent's coupled pair within the parent's block.
    pub(super) parent_offset: usize,
    /// First coordinate of this filament's coupled pair within its block.
    pub(super) child_offset: usize,
    /// C[r][p]: child coordinate r (< 6) against parent coordinate p (< 6).
    pub(super) c: [[f64; 6]; 6],
    /// W = A'⁻¹·C, 3n × 6, column-major.
    pub(super) w: Vec<f64>,
}

/// A tree edge under construction: filaments (a, b), the first local vertex of each side's
/// pair, and the couplings it gathers.
#[derive(Debug, Clone)]
struct TreeEdge {
    a: u32,
    b: u32,
    window_a: u32,
    window_b: u32,
    couplings: Vec<u32>,
}

/// Disjoint sets over filament indices (path halving, union by index: deterministic).
fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        parent[x as usize] = parent[parent[x as usize] as usize];
        x = parent[x as usize];
    }
    x
}

impl Mechanics {
    /// Builds the spanning forest of cross-filament couplings (branch junctions first, then
    /// steric contacts, each in list order; a coupling joining two filaments already connected
    /// stays with the conjugate gradient), and the elimination order: children before parents.
    pub(super) fn build_forest(&mut self, couplings: &[Coupling]) {
        let nf = self.blocks.len();
        for blk in &mut self.blocks {
            blk.tree = None;
            blk.is_parent = false;
        }
        let mut uf: Vec<u32> = (0..nf as u32).collect();
        let mut edges: Vec<TreeEdge> = Vec::new();
        let mut edge_of = std::collections::BTreeMap::<(u32, u32), usize>::new();
        self.loose = 0;
        let pass = |unilateral: bool| {
            self.cross
                .iter()
                .copied()
                .filter(move |&ci| couplings[ci as usize].unilateral == unilateral)
        };
        let order: Vec<u32> = pass(false).chain(pass(true)).collect();
        for ci in order {
            let cp = &couplings[ci as usize];
            let len = cp.len as usize;
            let a = *cp.filament[..len].iter().min().unwrap();
            let b = *cp.filament[..len].iter().max().unwrap();
            let window = |f: u32| {
                let first = self.blocks[f as usize].first;
                let locals = (0..len)
                    .filter(|&k| cp.filament[k] == f)
                    .map(|k| (cp.vertex[k] as usize - first) as u32);
                let (lo, hi) = locals.fold((u32::MAX, 0), |(lo, hi), v| (lo.min(v), hi.max(v)));
                (lo, hi - lo)
            };
            let ((wa, spread_a), (wb, spread_b)) = (window(a), window(b));
            let fits = spread_a <= 1
                && spread_b <= 1
                && (0..len).all(|k| cp.filament[k] == a || cp.filament[k] == b);
            let (ra, rb) = (find(&mut uf, a), find(&mut uf, b));
            if fits && ra != rb {
                uf[ra.max(rb) as usize] = ra.min(rb);
                edge_of.insert((a, b), edges.len());
                edges.push(TreeEdge {
                    a,
                    b,
                    window_a: wa,
                    window_b: wb,
                    couplings: vec![ci],
                });
            } else if let Some(&e) = edge_of
                .get(&(a, b))
                .filter(|&&e| fits && edges[e].window_a == wa && edges[e].window_b == wb)
            {
                edges[e].couplings.push(ci);
            } else {
                self.loose += 1;
            }
        }
        // orient: breadth-first from the smallest filament of each component
        let mut adj_start = vec![0u32; nf + 1];
        for e in &edges {
            adj_start[e.a as usize + 1] += 1;
            adj_start[e.b as usize + 1] += 1;
        }
        for f in 0..nf {
            adj_start[f + 1] += adj_start[f];
        }
        let mut adj = vec![0u32; adj_start[nf] as usize];
        let mut fill = adj_start[..nf].to_vec();
        for (k, e) in edges.iter().enumerate() {
            for f in [e.a, e.b] {
                adj[fill[f as usize] as usize] = k as u32;
                fill[f as usize] += 1;
            }
        }
        let mut seen = vec![false; nf];
        self.order.clear();
        for root in 0..nf {
            if seen[root] || adj_start[root] == adj_start[root + 1] {
                continue;
            }
            seen[root] = true;
            let head = self.order.len();
            self.order.push(root as u32);
            let mut k = head;
            while k < self.order.len() {
                let f = self.order[k];
                k += 1;
                for &ei in &adj[adj_start[f as usize] as usize..adj_start[f as usize + 1] as usize]
                {
                    let e = &edges[ei as usize];
                    let (child, wc, wp) = if e.a == f {
                        (e.b, e.window_b, e.window_a)
                    } else {
                        (e.a, e.window_a, e.window_b)
                    };
                    if seen[child as usize] {
                        continue;
                    }
                    seen[child as usize] = true;
                    self.order.push(child);
                    let (cfirst, pfirst) = (
                        self.blocks[child as usize].first,
                        self.blocks[f as usize].first,
                    );
                    let mut link = TreeLink {
                        parent: f,
                        parent_offset: 3 * wp as usize,
                        child_offset: 3 * wc as usize,
                        ..TreeLink::default()
                    };
                    for &ci in &e.couplings {
                        let cp = &couplings[ci as usize];
                        let len = cp.len as usize;
                        for x in (0..len).filter(|&x| cp.filament[x] == child) {
                            let lx = cp.vertex[x] as usize - cfirst - wc as usize;
                            for y in (0..len).filter(|&y| cp.filament[y] == f) {
                                let ly = cp.vertex[y] as usize - pfirst - wp as usize;
                                for r in 0..3 {
                                    for q in 0..3 {
                                        link.c[3 * lx + r][3 * ly + q] += cp.entry(x, y, r, q);
                                    }
                                }
                            }
                        }
                    }
                    self.blocks[child as usize].tree = Some(link);
                    self.blocks[f as usize].is_parent = true;
                }
            }
        }
        // isolated filaments anywhere in the order; children before parents
        for f in 0..nf {
            if !seen[f] {
                self.order.push(f as u32);
            }
        }
        self.order.reverse();
    }

    /// Completes the factorisation with the coupling forest eliminated exactly: in elimination
    /// order, each block not yet factorised is, and a child's Schur complement C·A'⁻¹·Cᵀ is
    /// subtracted from its parent's block (within the band: two consecutive vertices).
    pub(super) fn factor_forest(&mut self) -> Option<u32> {
        for &f in &self.order {
            let f = f as usize;
            let blk = &mut self.blocks[f];
            if !blk.factored && !blk.factor_own() {
                return Some(f as u32);
            }
            let Some(link) = blk.tree.as_ref() else {
                continue;
            };
            let dim = 3 * blk.n;
            let co = link.child_offset;
            let mut schur = [[0.0; 6]; 6];
            for p in 0..6 {
                for q in 0..=p {
                    let mut s = 0.0;
                    for r in 0..6 {
                        s += link.c[r][p] * link.w[q * dim + co + r];
                    }
                    schur[p][q] = s;
                }
            }
            let (parent, off) = (link.parent as usize, link.parent_offset);
            let pf = &mut self.blocks[parent].factor;
            for p in 0..6 {
                for q in 0..=p {
                    pf.add(off + p, off + q, -schur[p][q]);
                }
            }
        }
        None
    }
}

/// v ← M⁻¹·v for M = blocks + forest couplings: independent blocks in parallel, then the
/// forest: eliminate in `order` (children before parents), substitute back in reverse.
pub(super) fn forest_solve(
    blocks: &[Block],
    order: &[u32],
    v: &mut [f64],
    pool: Option<&rayon::ThreadPool>,
) {
    {
        let parts = split_lengths(v, blocks.iter().map(|b| 3 * b.n));
        let jobs: Vec<_> = parts
            .into_iter()
            .zip(blocks.iter())
            .filter(|(_, blk)| blk.independent())
            .collect();
        run_par(pool, jobs, |(x, blk)| blk.factor.solve_factored(x));
    }
    for &f in order {
        let blk = &blocks[f as usize];
        if blk.independent() {
            continue;
        }
        let (a, n) = (3 * blk.first, 3 * blk.n);
        blk.factor.solve_factored(&mut v[a..a + n]);
        if let Some(link) = &blk.tree {
            let off = 3 * blocks[link.parent as usize].first + link.parent_offset;
            let co = a + link.child_offset;
            for p in 0..6 {
                let mut s = 0.0;
                for r in 0..6 {
                    s += link.c[r][p] * v[co + r];
                }
                v[off + p] -= s;
            }
        }
    }
    for &f in order.iter().rev() {
        let blk = &blocks[f as usize];
        let Some(link) = &blk.tree else { continue };
        let (a, n) = (3 * blk.first, 3 * blk.n);
        let off = 3 * blocks[link.parent as usize].first + link.parent_offset;
        let xp: [f64; 6] = std::array::from_fn(|p| v[off + p]);
        for (q, xq) in xp.iter().enumerate() {
            let col = &link.w[q * n..(q + 1) * n];
            for r in 0..n {
                v[a + r] -= col[r] * xq;
            }
        }
    }
}
