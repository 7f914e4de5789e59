//! Two layouts of the contact-space sweeps that session 13 measured and did not adopt, on a
//! synthetic S of a chosen size (no dump needed):
//!
//! - the accumulator form: each filament keeps u_f = W_f·z over the columns swept so far, so
//!   a row's sum is w_{f,c}ᵀ·u_f + w_{h,c}ᵀ·u_h (dense pieces of W instead of the rows of S);
//! - the backward sweep in gather form, over a transposed copy of S's lower triangle.
//!
//! ```sh
//! rustc -O benchmarks/preconditioner-study/sweep_layouts.rs -o /tmp/sweep_layouts
//! /tmp/sweep_layouts 5476 12.8   # filaments, columns per filament: the reference network at t = 11 s
//! /tmp/sweep_layouts 4000 7.5    # bench_N4000
//! ```
//!
//! Filaments have 33 rows (11 vertices); each column joins a filament to another within ±200
//! of it in index and starts at a random row of each (W is zero above, as L⁻¹·g is).
//! Results: BENCHMARKS.md, "Session 13".

use std::time::Instant;
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn f(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let nf: usize = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(5476);
    let cols_per_f: f64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(12.8);
    let dim = 33usize;
    let mut rng = Rng(0x9E3779B97F4A7C15);
    let nc = (nf as f64 * cols_per_f) as usize;
    // columns: pairs (f,h), f<h, h near f
    let mut pairs: Vec<(usize, usize, usize, usize)> = (0..nc)
        .map(|_| {
            let f = (rng.next() as usize) % nf;
            let mut h = (f as i64 + (rng.next() % 400) as i64 - 200).rem_euclid(nf as i64) as usize;
            if h == f {
                h = (f + 1) % nf;
            }
            let (a, b) = (f.min(h), f.max(h));
            (
                a,
                b,
                (rng.next() % dim as u64) as usize,
                (rng.next() % dim as u64) as usize,
            )
        })
        .collect();
    pairs.sort();
    // W pieces in column order: for column c, piece for filament a (rows fa..dim), then b
    let mut woff = vec![0usize; nc + 1];
    let mut w = Vec::new();
    for (c, &(_, _, fa, fb)) in pairs.iter().enumerate() {
        for _ in fa..dim {
            w.push(rng.f() - 0.5);
        }
        for _ in fb..dim {
            w.push(rng.f() - 0.5);
        }
        woff[c + 1] = w.len();
    }
    // per filament slot lists for building S
    let mut slots: Vec<Vec<usize>> = vec![Vec::new(); nf];
    for (c, &(a, b, _, _)) in pairs.iter().enumerate() {
        slots[a].push(c);
        slots[b].push(c);
    }
    let piece = |c: usize, f: usize| -> (usize, &[f64]) {
        let (a, _b, fa, fb) = pairs[c];
        let s = woff[c];
        if f == a {
            (fa, &w[s..s + dim - fa])
        } else {
            (fb, &w[s + dim - fa..woff[c + 1]])
        }
    };
    // S lower CSR (d<c) plus diagonal
    let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); nc];
    let mut diag = vec![1e-3; nc];
    for f in 0..nf {
        for (i, &c) in slots[f].iter().enumerate() {
            for &d in &slots[f][..=i] {
                let (pc, wc) = piece(c, f);
                let (pd, wd) = piece(d, f);
                let lo = pc.max(pd);
                let mut s = 0.0;
                for r in lo..dim {
                    s += wc[r - pc] * wd[r - pd];
                }
                if c == d {
                    diag[c] += s
                } else {
                    let (hi, lo2) = (c.max(d), c.min(d));
                    rows[hi].push((lo2 as u32, s));
                }
            }
        }
    }
    let mut start = vec![0u32];
    let mut col = Vec::new();
    let mut val = Vec::new();
    for r in rows.iter_mut() {
        r.sort_by_key(|x| x.0); // merge duplicates (two shared filaments)
        let mut last = u32::MAX;
        for &(d, v) in r.iter() {
            if d == last {
                *val.last_mut().unwrap() += v;
            } else {
                col.push(d);
                val.push(v);
                last = d;
            }
        }
        start.push(col.len() as u32);
    }
    let nnz = col.len();
    let wlen = w.len();
    println!("filaments {nf}, columns {nc}, S lower nnz {nnz} ({:.1}/row, {:.1} MB), W {:.1} MB ({:.1}/column)", nnz as f64/nc as f64, nnz as f64*12.0/1e6, wlen as f64*8.0/1e6, wlen as f64/nc as f64);
    let r: Vec<f64> = (0..nc).map(|_| rng.f()).collect();
    let omega = 0.7;
    // CSR forward
    let mut z = vec![0.0; nc];
    let reps = 20;
    let mut best_a = f64::MAX;
    for _ in 0..reps {
        let t = Instant::now();
        for c in 0..nc {
            let (a, b) = (start[c] as usize, start[c + 1] as usize);
            let mut s = r[c];
            for (&d, &v) in col[a..b].iter().zip(&val[a..b]) {
                s -= omega * v * z[d as usize];
            }
            z[c] = s / diag[c];
        }
        best_a = best_a.min(t.elapsed().as_secs_f64());
    }
    let za = z.clone();

    // backward scatter (engine-like) vs gather over the transpose
    let mut later = vec![0.0; nc];
    let mut t = vec![0.0; nc];
    let mut best_s = f64::MAX;
    for _ in 0..reps {
        later.fill(0.0);
        let tm = Instant::now();
        for c in (0..nc).rev() {
            let tc = (r[c] - later[c]) / diag[c];
            t[c] = tc;
            let wt = omega * tc;
            let (a, b) = (start[c] as usize, start[c + 1] as usize);
            for (&d, &v) in col[a..b].iter().zip(&val[a..b]).rev() {
                later[d as usize] += v * wt;
            }
        }
        best_s = best_s.min(tm.elapsed().as_secs_f64());
    }
    let ts = t.clone();
    // transpose: upper row d lists (e, v) in processing order: e descending
    let tb = Instant::now();
    let mut ustart = vec![0u32; nc + 1];
    for &d in &col {
        ustart[d as usize + 1] += 1;
    }
    for c in 0..nc {
        ustart[c + 1] += ustart[c];
    }
    let mut fill: Vec<u32> = ustart[..nc].to_vec();
    let mut ucol = vec![0u32; nnz];
    let mut uval = vec![0.0; nnz];
    for e in (0..nc).rev() {
        let (a, b) = (start[e] as usize, start[e + 1] as usize);
        for k in a..b {
            let d = col[k] as usize;
            let p = fill[d] as usize;
            ucol[p] = e as u32;
            uval[p] = val[k];
            fill[d] += 1;
        }
    }
    let build = tb.elapsed().as_secs_f64();
    let mut best_g = f64::MAX;
    let mut wtv = vec![0.0; nc];
    for _ in 0..reps {
        let tm = Instant::now();
        for c in (0..nc).rev() {
            let (a, b) = (ustart[c] as usize, ustart[c + 1] as usize);
            let mut s = 0.0;
            for (&e, &v) in ucol[a..b].iter().zip(&uval[a..b]) {
                s += v * wtv[e as usize];
            }
            let tc = (r[c] - s) / diag[c];
            t[c] = tc;
            wtv[c] = omega * tc;
        }
        best_g = best_g.min(tm.elapsed().as_secs_f64());
    }
    let same = ts.iter().zip(&t).all(|(a, b)| a.to_bits() == b.to_bits());
    println!("backward scatter {:.3} ms ({:.2} ns/entry), gather {:.3} ms ({:.2} ns/entry), ratio {:.2}, transpose build {:.3} ms, bit-identical {same}", best_s*1e3, best_s*1e9/nnz as f64, best_g*1e3, best_g*1e9/nnz as f64, best_s/best_g, build*1e3);
    // u-form forward
    let mut u = vec![0.0; nf * dim];
    let mut best_b = f64::MAX;
    let mut zb = vec![0.0; nc];
    let dot = |x: &[f64], y: &[f64]| -> f64 {
        // 4 lanes
        let mut acc = [0.0; 4];
        let n4 = x.len() / 4 * 4;
        for (xc, yc) in x[..n4].chunks_exact(4).zip(y[..n4].chunks_exact(4)) {
            for k in 0..4 {
                acc[k] += xc[k] * yc[k];
            }
        }
        let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
        for k in n4..x.len() {
            s += x[k] * y[k];
        }
        s
    };
    for _ in 0..reps {
        u.fill(0.0);
        let t = Instant::now();
        for c in 0..nc {
            let (a, b, fa, fb) = pairs[c];
            let s0 = woff[c];
            let la = dim - fa;
            let (wa, wb) = w[s0..woff[c + 1]].split_at(la);
            let s = r[c]
                - omega
                    * (dot(wa, &u[a * dim + fa..(a + 1) * dim])
                        + dot(wb, &u[b * dim + fb..(b + 1) * dim]));
            let zc = s / diag[c];
            zb[c] = zc;
            for (ui, wi) in u[a * dim + fa..(a + 1) * dim].iter_mut().zip(wa) {
                *ui += wi * zc;
            }
            for (ui, wi) in u[b * dim + fb..(b + 1) * dim].iter_mut().zip(wb) {
                *ui += wi * zc;
            }
        }
        best_b = best_b.min(t.elapsed().as_secs_f64());
    }
    let err = za
        .iter()
        .zip(&zb)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let zmax = za.iter().map(|a| a.abs()).fold(0.0, f64::max);
    println!("CSR forward {:.3} ms ({:.2} ns/entry), u-form {:.3} ms ({:.2} ns/W entry), ratio {:.2}, max diff {:.2e} of {:.2e}", best_a*1e3, best_a*1e9/nnz as f64, best_b*1e3, best_b*1e9/wlen as f64, best_a/best_b, err, zmax);
}
