//! What the overlapping star preconditioner of session 11 costs in compiled code, against the
//! engine's block SSOR, on solves dumped by `dump.patch` (README.md here).
//!
//! Build and run (standalone, no crates):
//!   rustc -O -C target-cpu=native benchmarks/preconditioner-study/star_bench.rs -o /tmp/star_bench
//!   /tmp/star_bench DUMP_DIR SOLVE [OMEGA]
//!
//! Every preconditioned CG solves S·μ = b from the dumped warm start and stops on the engine's
//! own test (every coordinate of the full system's residual −G·K·r_S, as a displacement, within
//! the Brownian bound; or the 2-norm tolerance). Printed: iterations, and the time of one
//! application of each preconditioner, of one product with S and of the blocks' setup (min of
//! repeated runs, one thread). The engine's CG (Eisenstat's form) costs about one forward and
//! one backward sweep per iteration (`sweep_bench.rs` times those); a star CG needs its
//! preconditioner and a product with S.
//!
//! Star preconditioner: symmetric multiplicative Schwarz over the filaments, each filament's
//! star (every column on it) solved exactly, forward over the filaments and back; three forms:
//! residuals scattered through S's full rows, residuals gathered from them with the stars'
//! explicit inverses, and S never formed (each star's residual from y_f = W_f·z, the
//! filaments' factors W_f = L_f⁻¹·G_f that the dump holds; checked against S entry by entry).
//!
//! Last line: the engine's CG error after k iterations (against a solve to 1e-14), split into
//! its compliance energy eᵀ·K⁻¹·e and its mobility energy ‖W·e‖².
use std::time::Instant;

fn read<T: Copy>(dir: &str, k: usize, name: &str) -> Vec<T> {
    let bytes = std::fs::read(format!("{dir}/{k}_{name}.bin")).expect("dump file");
    let n = bytes.len() / std::mem::size_of::<T>();
    let mut v = Vec::with_capacity(n);
    unsafe {
        std::ptr::copy_nonoverlapping(bytes.as_ptr(), v.as_mut_ptr() as *mut u8, bytes.len());
        v.set_len(n);
    }
    v
}

/// Symmetric S in full CSR (both triangles, the diagonal included).
struct Full {
    start: Vec<usize>,
    column: Vec<u32>,
    value: Vec<f64>,
}

impl Full {
    fn multiply(&self, p: &[f64], y: &mut [f64]) {
        for (c, yc) in y.iter_mut().enumerate() {
            let (a, b) = (self.start[c], self.start[c + 1]);
            *yc = self.column[a..b]
                .iter()
                .zip(&self.value[a..b])
                .map(|(&d, &v)| v * p[d as usize])
                .sum();
        }
    }
    fn entry(&self, c: usize, d: usize) -> f64 {
        let (a, b) = (self.start[c], self.start[c + 1]);
        match self.column[a..b].binary_search(&(d as u32)) {
            Ok(i) => self.value[a + i],
            Err(_) => 0.0,
        }
    }
}

/// Dense Cholesky in place (row-major m×m, lower factor); a lost pivot gets the diagonal.
fn cholesky(l: &mut [f64], m: usize) {
    for i in 0..m {
        for j in 0..=i {
            let mut s = l[i * m + j];
            for k in 0..j {
                s -= l[i * m + k] * l[j * m + k];
            }
            if i == j {
                let d = l[i * m + i];
                l[i * m + i] = if s > 1e-12 * d { s.sqrt() } else { d.sqrt() };
            } else {
                l[i * m + j] = s / l[j * m + j];
            }
        }
    }
}

/// x ← (L·Lᵀ)⁻¹·x: the engine's `dual::dense_solve`, copied because this file builds without
/// the crate.
fn cholesky_solve(l: &[f64], m: usize, x: &mut [f64]) {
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

/// Blocks of columns (groups or stars), each with its dense Cholesky factor.
struct Blocks {
    start: Vec<usize>,
    member: Vec<usize>,
    offset: Vec<usize>,
    factor: Vec<f64>,
}

impl Blocks {
    fn new(s: &Full, sets: &[Vec<usize>]) -> Blocks {
        let (mut start, mut member, mut offset, mut factor) = (vec![0], vec![], vec![], vec![]);
        for set in sets {
            let m = set.len();
            offset.push(factor.len());
            for &c in set {
                for &d in set {
                    factor.push(s.entry(c, d));
                }
            }
            let off = *offset.last().unwrap();
            cholesky(&mut factor[off..off + m * m], m);
            member.extend_from_slice(set);
            start.push(member.len());
        }
        Blocks { start, member, offset, factor }
    }

    /// x += correction of block b against the residual `res`, and `res` updated.
    #[inline]
    fn relax(&self, b: usize, s: &Full, x: &mut [f64], res: &mut [f64], local: &mut Vec<f64>) {
        let cols = &self.member[self.start[b]..self.start[b + 1]];
        let m = cols.len();
        local.clear();
        local.extend(cols.iter().map(|&c| res[c]));
        cholesky_solve(&self.factor[self.offset[b]..self.offset[b] + m * m], m, local);
        for (&c, &delta) in cols.iter().zip(local.iter()) {
            x[c] += delta;
            let (a, e) = (s.start[c], s.start[c + 1]);
            for (&d, &v) in s.column[a..e].iter().zip(&s.value[a..e]) {
                res[d as usize] -= v * delta;
            }
        }
    }

    /// The explicit inverse of each block (row-major), from its factor.
    fn inverses(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.factor.len()];
        for b in 0..self.start.len() - 1 {
            let m = self.start[b + 1] - self.start[b];
            let off = self.offset[b];
            let mut e = vec![0.0; m];
            for j in 0..m {
                e.fill(0.0);
                e[j] = 1.0;
                cholesky_solve(&self.factor[off..off + m * m], m, &mut e);
                for i in 0..m {
                    out[off + i * m + j] = e[i];
                }
            }
        }
        out
    }

    /// The same Schwarz sweeps with each block's residual gathered from z (full rows, no
    /// scattered updates) and its explicit inverse `inv`: the iterates of [`Blocks::apply`].
    fn apply_gather(&self, s: &Full, inv: &[f64], r: &[f64], z: &mut [f64], local: &mut Vec<f64>) {
        z.fill(0.0);
        let n = self.start.len() - 1;
        let mut relax = |b: usize, z: &mut [f64]| {
            let cols = &self.member[self.start[b]..self.start[b + 1]];
            let m = cols.len();
            local.clear();
            local.extend(cols.iter().map(|&c| {
                let (a, e) = (s.start[c], s.start[c + 1]);
                r[c] - s.column[a..e]
                    .iter()
                    .zip(&s.value[a..e])
                    .map(|(&d, &v)| v * z[d as usize])
                    .sum::<f64>()
            }));
            let inv = &inv[self.offset[b]..self.offset[b] + m * m];
            for (i, &c) in cols.iter().enumerate() {
                z[c] += inv[i * m..(i + 1) * m].iter().zip(local.iter()).map(|(a, b)| a * b).sum::<f64>();
            }
        };
        for b in 0..n {
            relax(b, z);
        }
        for b in (0..n).rev() {
            relax(b, z);
        }
    }

    /// z = M⁻¹·r: the blocks forward, then back (symmetric multiplicative Schwarz).
    fn apply(&self, s: &Full, r: &[f64], z: &mut [f64], res: &mut Vec<f64>, local: &mut Vec<f64>) {
        z.fill(0.0);
        res.clear();
        res.extend_from_slice(r);
        let n = self.start.len() - 1;
        for b in 0..n {
            self.relax(b, s, z, res, local);
        }
        for b in (0..n).rev() {
            self.relax(b, s, z, res, local);
        }
    }
}

/// S = K⁻¹ + Σ_f W_fᵀ·W_f without S: per filament W_f = L_f⁻¹·G_f (one column of `dim` per
/// slot, nonzero from its first row), and per column its one or two (filament, slot).
struct Factored {
    dim: Vec<usize>,
    slots: Vec<Vec<usize>>,
    first: Vec<Vec<usize>>,
    w: Vec<Vec<f64>>,
    /// per column: compliance 1/k and its (filament, slot) on each side (the second may repeat
    /// the first)
    compliance: Vec<f64>,
    sides: Vec<[(usize, usize); 2]>,
}

#[inline]
fn dot_from(a: &[f64], b: &[f64], from: usize) -> f64 {
    a[from..].iter().zip(&b[from..]).map(|(x, y)| x * y).sum()
}

impl Factored {
    fn load(dir: &str, k: usize, cols: &[f64], n: usize) -> Factored {
        let raw: Vec<f64> = read(dir, k, "W");
        let (mut dim, mut slots, mut first, mut w) = (vec![], vec![], vec![], vec![]);
        let mut i = 0;
        while i < raw.len() {
            let (d, m) = (raw[i] as usize, raw[i + 1] as usize);
            i += 2;
            slots.push(raw[i..i + m].iter().map(|&c| c as usize).collect::<Vec<_>>());
            i += m;
            first.push(raw[i..i + m].iter().map(|&c| c as usize).collect::<Vec<_>>());
            i += m;
            w.push(raw[i..i + m * d].to_vec());
            i += m * d;
            dim.push(d);
        }
        let mut sides = vec![[(usize::MAX, 0); 2]; n];
        for (f, sl) in slots.iter().enumerate() {
            for (s, &c) in sl.iter().enumerate() {
                let side = if sides[c][0].0 == usize::MAX { 0 } else { 1 };
                sides[c][side] = (f, s);
            }
        }
        for sd in &mut sides {
            if sd[1].0 == usize::MAX {
                sd[1] = sd[0];
            }
        }
        let compliance = (0..n).map(|c| 1.0 / cols[4 * c + 2]).collect();
        Factored { dim, slots, first, w, compliance, sides }
    }

    fn column(&self, f: usize, s: usize) -> &[f64] {
        &self.w[f][s * self.dim[f]..(s + 1) * self.dim[f]]
    }

    /// S_cd from the factors (the check that they are S).
    fn entry(&self, c: usize, d: usize) -> f64 {
        let mut v = if c == d { self.compliance[c] } else { 0.0 };
        let sc = self.sides[c];
        let sd = self.sides[d];
        let nc = if sc[1] == sc[0] { 1 } else { 2 };
        let nd = if sd[1] == sd[0] { 1 } else { 2 };
        for &(f, s) in &sc[..nc] {
            for &(g, t) in &sd[..nd] {
                if f == g {
                    let from = self.first[f][s].max(self.first[f][t]);
                    v += dot_from(self.column(f, s), self.column(f, t), from);
                }
            }
        }
        v
    }

    /// y_f = W_f·x_f for every filament.
    fn spread(&self, x: &[f64], y: &mut [Vec<f64>]) {
        for f in 0..self.dim.len() {
            let yf = &mut y[f];
            yf.iter_mut().for_each(|v| *v = 0.0);
            for (s, &c) in self.slots[f].iter().enumerate() {
                let from = self.first[f][s];
                let xc = x[c];
                for (yi, wi) in yf[from..].iter_mut().zip(&self.column(f, s)[from..]) {
                    *yi += xc * wi;
                }
            }
        }
    }

    /// (S·x)_c given y = W·x.
    #[inline]
    fn row_product(&self, c: usize, x: &[f64], y: &[Vec<f64>]) -> f64 {
        let sd = self.sides[c];
        let mut v = self.compliance[c] * x[c];
        let (f, s) = sd[0];
        v += dot_from(self.column(f, s), &y[f], self.first[f][s]);
        if sd[1] != sd[0] {
            let (g, t) = sd[1];
            v += dot_from(self.column(g, t), &y[g], self.first[g][t]);
        }
        v
    }

    fn multiply(&self, x: &[f64], out: &mut [f64], y: &mut [Vec<f64>]) {
        self.spread(x, y);
        for (c, o) in out.iter_mut().enumerate() {
            *o = self.row_product(c, x, y);
        }
    }

    /// Symmetric multiplicative Schwarz over the filaments' stars from the factors: each
    /// star's residual from y = W·z, its correction by the star's inverse `inv` (at the
    /// offsets of `stars`), and y updated; returns z = M⁻¹·r.
    fn apply_stars(&self, stars: &Blocks, star_of: &[usize], inv: &[f64], r: &[f64], z: &mut [f64], y: &mut [Vec<f64>], local: &mut Vec<f64>, delta: &mut Vec<f64>) {
        z.fill(0.0);
        for yf in y.iter_mut() {
            yf.iter_mut().for_each(|v| *v = 0.0);
        }
        let order: Vec<usize> = (0..star_of.len()).chain((0..star_of.len()).rev()).collect();
        for &b in &order {
            let cols = &stars.member[stars.start[b]..stars.start[b + 1]];
            let m = cols.len();
            local.clear();
            local.extend(cols.iter().map(|&c| r[c] - self.row_product(c, z, y)));
            let inv = &inv[stars.offset[b]..stars.offset[b] + m * m];
            delta.clear();
            delta.extend((0..m).map(|i| inv[i * m..(i + 1) * m].iter().zip(local.iter()).map(|(a, b)| a * b).sum::<f64>()));
            for (&c, &dc) in cols.iter().zip(delta.iter()) {
                z[c] += dc;
                let sd = self.sides[c];
                let n = if sd[1] == sd[0] { 1 } else { 2 };
                for &(f, s) in &sd[..n] {
                    let from = self.first[f][s];
                    let dim = self.dim[f];
                    let w = &self.w[f][s * dim + from..(s + 1) * dim];
                    for (yi, wi) in y[f][from..].iter_mut().zip(w) {
                        *yi += dc * wi;
                    }
                }
            }
        }
    }
}

/// The engine's preconditioner written out: block SSOR over the pair groups, ω.
struct Ssor {
    groups: Vec<usize>,
    blocks: Blocks,
    omega: f64,
    /// group of each column
    group_of: Vec<usize>,
}

impl Ssor {
    /// Group g's rows of (D + ω·L)·z = rhs (`later` false: the groups before g) or of
    /// (D + ω·Lᵀ)·z = rhs (`later` true: the groups after g), the other groups' z given.
    fn sweep_group(&self, g: usize, s: &Full, rhs: &[f64], z: &mut [f64], later: bool, local: &mut Vec<f64>) {
        let (a, b) = (self.groups[g], self.groups[g + 1]);
        for c in a..b {
            let (ra, re) = (s.start[c], s.start[c + 1]);
            let mut sum = rhs[c];
            for (&d, &v) in s.column[ra..re].iter().zip(&s.value[ra..re]) {
                let h = self.group_of[d as usize];
                if (later && h > g) || (!later && h < g) {
                    sum -= self.omega * v * z[d as usize];
                }
            }
            z[c] = sum;
        }
        let m = b - a;
        local.clear();
        local.extend_from_slice(&z[a..b]);
        let off = self.blocks.offset[g];
        cholesky_solve(&self.blocks.factor[off..off + m * m], m, local);
        z[a..b].copy_from_slice(local);
    }

    fn apply(&self, s: &Full, r: &[f64], z: &mut [f64], local: &mut Vec<f64>) {
        let ng = self.groups.len() - 1;
        for g in 0..ng {
            self.sweep_group(g, s, r, z, false, local);
        }
        // y ← D·y (the scale (2 − ω)/ω does not change CG's iterates)
        let mut dy = vec![0.0; z.len()];
        for g in 0..ng {
            for c in self.groups[g]..self.groups[g + 1] {
                dy[c] = (self.groups[g]..self.groups[g + 1]).map(|d| s.entry(c, d) * z[d]).sum();
            }
        }
        for g in (0..ng).rev() {
            self.sweep_group(g, s, &dy, z, true, local);
        }
    }
}

/// The engine's stopping test on the S-space residual r.
struct Test {
    touched: Vec<u32>,
    term_start: Vec<u32>,
    terms: Vec<f64>,
    mobility: Vec<f64>,
    tol: f64,
    rhs_norm: f64,
    bound: f64,
}

impl Test {
    fn converged(&self, r: &[f64]) -> bool {
        let mut sum = 0.0;
        let mut within = self.bound > 0.0;
        for (i, &v) in self.touched.iter().enumerate() {
            let mut e = [0.0; 3];
            for t in self.term_start[i] as usize..self.term_start[i + 1] as usize {
                let c = self.terms[4 * t] as usize;
                for a in 0..3 {
                    e[a] -= self.terms[4 * t + 1 + a] * r[c];
                }
            }
            let m = self.mobility[3 * v as usize];
            for a in 0..3 {
                sum += e[a] * e[a];
                within &= (e[a] * m).abs() <= self.bound;
            }
        }
        within || sum.sqrt() / self.rhs_norm <= self.tol
    }
}

fn pcg(s: &Full, b: &[f64], x0: &[f64], test: &Test, mut precondition: impl FnMut(&[f64], &mut [f64])) -> usize {
    let n = b.len();
    let mut x = x0.to_vec();
    let mut q = vec![0.0; n];
    s.multiply(&x, &mut q);
    let mut r: Vec<f64> = b.iter().zip(&q).map(|(b, q)| b - q).collect();
    if test.converged(&r) {
        return 0;
    }
    let mut z = vec![0.0; n];
    precondition(&r, &mut z);
    let mut p = z.clone();
    let mut rz: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
    for it in 1..=3000 {
        s.multiply(&p, &mut q);
        let alpha = rz / p.iter().zip(&q).map(|(a, b)| a * b).sum::<f64>();
        for i in 0..n {
            x[i] += alpha * p[i];
            r[i] -= alpha * q[i];
        }
        if test.converged(&r) {
            return it;
        }
        precondition(&r, &mut z);
        let rz2: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
        for i in 0..n {
            p[i] = z[i] + rz2 / rz * p[i];
        }
        rz = rz2;
    }
    3000
}

/// PCG for at most `max_it` iterations or to ‖r‖₂ ≤ `rel_tol`·‖b‖₂: (iterations, x).
fn pcg_until(s: &Full, b: &[f64], x0: &[f64], max_it: usize, rel_tol: f64, mut precondition: impl FnMut(&[f64], &mut [f64])) -> (usize, Vec<f64>) {
    let n = b.len();
    let norm = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
    let b_norm = norm(b);
    let mut x = x0.to_vec();
    let mut q = vec![0.0; n];
    s.multiply(&x, &mut q);
    let mut r: Vec<f64> = b.iter().zip(&q).map(|(b, q)| b - q).collect();
    let mut z = vec![0.0; n];
    precondition(&r, &mut z);
    let mut p = z.clone();
    let mut rz: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
    for it in 1..=max_it {
        s.multiply(&p, &mut q);
        let alpha = rz / p.iter().zip(&q).map(|(a, b)| a * b).sum::<f64>();
        for i in 0..n {
            x[i] += alpha * p[i];
            r[i] -= alpha * q[i];
        }
        if norm(&r) <= rel_tol * b_norm {
            return (it, x);
        }
        precondition(&r, &mut z);
        let rz2: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
        for i in 0..n {
            p[i] = z[i] + rz2 / rz * p[i];
        }
        rz = rz2;
    }
    (max_it, x)
}

fn best_of(reps: usize, mut f: impl FnMut()) -> f64 {
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (dir, k) = (&args[1], args[2].parse::<usize>().unwrap());
    let start: Vec<u32> = read(dir, k, "start");
    let column: Vec<u32> = read(dir, k, "column");
    let value: Vec<f64> = read(dir, k, "value");
    let rhs: Vec<f64> = read(dir, k, "rhs");
    let mu: Vec<f64> = read(dir, k, "mu");
    let groups: Vec<usize> = read::<u32>(dir, k, "groups").iter().map(|&g| g as usize).collect();
    let stop: Vec<f64> = read(dir, k, "stop");
    let cols: Vec<f64> = read(dir, k, "cols");
    let omega = args.get(3).map_or(stop[3], |w| w.parse().unwrap());
    let n = rhs.len();
    // full CSR from the lower triangle
    let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
    for c in 0..n {
        for e in start[c] as usize..start[c + 1] as usize {
            let d = column[e] as usize;
            rows[c].push((d as u32, value[e]));
            if d != c {
                rows[d].push((c as u32, value[e]));
            }
        }
    }
    let mut full = Full { start: vec![0], column: vec![], value: vec![] };
    for row in &mut rows {
        row.sort_by_key(|e| e.0);
        full.column.extend(row.iter().map(|e| e.0));
        full.value.extend(row.iter().map(|e| e.1));
        full.start.push(full.column.len());
    }
    let test = Test {
        touched: read(dir, k, "touched"),
        term_start: read(dir, k, "term_start"),
        terms: read(dir, k, "terms"),
        mobility: read(dir, k, "mobility"),
        tol: stop[0],
        rhs_norm: stop[1],
        bound: stop[2],
    };
    // the engine's groups, and the filaments' stars
    let group_sets: Vec<Vec<usize>> = groups.windows(2).map(|w| (w[0]..w[1]).collect()).collect();
    let mut group_of = vec![0; n];
    for (g, set) in group_sets.iter().enumerate() {
        for &c in set {
            group_of[c] = g;
        }
    }
    let filaments = (0..n).map(|c| cols[4 * c].max(cols[4 * c + 1]) as usize + 1).max().unwrap_or(0);
    let mut stars: Vec<Vec<usize>> = vec![Vec::new(); filaments];
    for c in 0..n {
        let (f0, f1) = (cols[4 * c] as usize, cols[4 * c + 1] as usize);
        stars[f0].push(c);
        if f1 != f0 {
            stars[f1].push(c);
        }
    }
    stars.retain(|s| !s.is_empty());
    let star_entries: usize = stars.iter().map(|s| s.len() * s.len()).sum();
    let t_setup_groups = best_of(3, || drop(Blocks::new(&full, &group_sets)));
    let t_setup_stars = best_of(3, || drop(Blocks::new(&full, &stars)));
    let ssor = Ssor { groups: groups.clone(), blocks: Blocks::new(&full, &group_sets), omega, group_of };
    let star = Blocks::new(&full, &stars);
    let mut local = Vec::new();
    let mut res = Vec::new();
    let it_ssor = pcg(&full, &rhs, &mu, &test, |r, z| ssor.apply(&full, r, z, &mut local));
    let it_star = pcg(&full, &rhs, &mu, &test, |r, z| star.apply(&full, r, z, &mut res, &mut local));
    let star_inv = star.inverses();
    let it_gather = pcg(&full, &rhs, &mu, &test, |r, z| star.apply_gather(&full, &star_inv, r, z, &mut local));
    let r: Vec<f64> = rhs.clone();
    let mut z = vec![0.0; n];
    let t_ssor = best_of(30, || ssor.apply(&full, &r, &mut z, &mut local));
    let t_star = best_of(30, || star.apply(&full, &r, &mut z, &mut res, &mut local));
    let t_mul = best_of(30, || full.multiply(&r, &mut z));
    let t_gather = best_of(30, || star.apply_gather(&full, &star_inv, &r, &mut z, &mut local));
    // the same stars from the filaments' factors W (no S)
    let fac = Factored::load(dir, k, &cols, n);
    let mut worst: f64 = 0.0;
    for c in (0..n).step_by(7) {
        let (a, e) = (full.start[c], full.start[c + 1]);
        for (&d, &v) in full.column[a..e].iter().zip(&full.value[a..e]) {
            worst = worst.max((fac.entry(c, d as usize) - v).abs() / v.abs().max(1e-300));
        }
    }
    let mut y: Vec<Vec<f64>> = fac.dim.iter().map(|&d| vec![0.0; d]).collect();
    let star_of: Vec<usize> = (0..stars.len()).collect();
    let mut delta = Vec::new();
    let it_factored = {
        let mut y2 = y.clone();
        pcg(&full, &rhs, &mu, &test, |r, z| {
            fac.apply_stars(&star, &star_of, &star_inv, r, z, &mut y2, &mut local, &mut delta)
        })
    };
    let t_factored = best_of(30, || fac.apply_stars(&star, &star_of, &star_inv, &r, &mut z, &mut y, &mut local, &mut delta));
    let t_fmul = best_of(30, || fac.multiply(&r, &mut z, &mut y));
    let t_inv = best_of(3, || drop(star.inverses()));
    // What the slow error is: the CG's error after k iterations of the engine's preconditioner,
    // split into its compliance energy eᵀ·K⁻¹·e and its mobility energy ‖W·e‖² (S = K⁻¹ + WᵀW).
    // A self-stress (contact forces that move no filament) has mobility energy near zero.
    let (exact_it, exact) = pcg_until(&full, &rhs, &mu, 5000, 1e-14, |r, z| ssor.apply(&full, r, z, &mut local));
    let energies = |e: &[f64], y: &mut [Vec<f64>]| {
        fac.spread(e, y);
        let mobility: f64 = y.iter().flatten().map(|v| v * v).sum();
        let compliance: f64 = e.iter().zip(&fac.compliance).map(|(v, k)| v * v * k).sum();
        (compliance, mobility)
    };
    let mut diagnosis = Vec::new();
    for k in [0usize, 10, 20, 30, 40, 50] {
        let (_, xk) = pcg_until(&full, &rhs, &mu, k, 0.0, |r, z| ssor.apply(&full, r, z, &mut local));
        let e: Vec<f64> = exact.iter().zip(&xk).map(|(a, b)| a - b).collect();
        let (c, m) = energies(&e, &mut y);
        diagnosis.push(format!("{k}: {:.2e} ({:.0} % compliance)", c + m, 100.0 * c / (c + m)));
    }
    // a random vector's split, for scale
    let mut seed = 0x2545F4914F6CDD1Du64;
    let random: Vec<f64> = (0..n)
        .map(|_| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
        .collect();
    let (rc, rm) = energies(&random, &mut y);
    println!(
        "solve {k}: {n} columns, {} lower entries, {} groups, {} stars (mean {:.1} columns, {} dense entries)",
        column.len(),
        groups.len() - 1,
        stars.len(),
        stars.iter().map(|s| s.len()).sum::<usize>() as f64 / stars.len() as f64,
        star_entries
    );
    println!("  CG iterations: block SSOR (ω = {omega}) {it_ssor}, stars {it_star} (gathered: {it_gather})");
    println!(
        "  one application: SSOR as written here {:.3} ms, stars scattered {:.3} ms, stars gathered {:.3} ms, product with S {:.3} ms",
        1e3 * t_ssor,
        1e3 * t_star,
        1e3 * t_gather,
        1e3 * t_mul,
    );
    println!(
        "  setup (Cholesky of every block): groups {:.3} ms, stars {:.3} ms (+ explicit inverses {:.3} ms)",
        1e3 * t_setup_groups,
        1e3 * t_setup_stars,
        1e3 * t_inv
    );
    println!(
        "  from the factors W (S not formed; largest relative difference from S {worst:.1e}): stars {:.3} ms per application, product with S {:.3} ms, CG iterations {it_factored}",
        1e3 * t_factored,
        1e3 * t_fmul
    );
    println!(
        "  the CG's error energy after k iterations (engine's preconditioner; the exact solution from {exact_it} iterations): {}; a random vector: {:.0} % compliance",
        diagnosis.join(", "),
        100.0 * rc / (rc + rm)
    );
}
