//! The contact-space CG's two sweeps alone, on a solve dumped by `dump.patch` (README.md
//! here), in variants, to see what bounds their cost per entry of S. Standalone (no crate):
//!
//! ```sh
//! rustc -O benchmarks/preconditioner-study/sweep_bench.rs -o /tmp/sweep_bench
//! /tmp/sweep_bench /tmp/dump 5 [DIVISOR]   # DIVISOR > 1 keeps the first 1/DIVISOR of the rows
//! ```
//!
//! The group inverses are stand-ins (the timing does not depend on their values); the loops
//! are the engine's `Lower::forward` and `Lower::backward` on one thread.
use std::time::Instant;
fn read<T: Copy>(p: &str) -> Vec<T> {
    let b = std::fs::read(p).unwrap();
    let n = b.len() / std::mem::size_of::<T>();
    let mut v = Vec::with_capacity(n);
    unsafe { std::ptr::copy_nonoverlapping(b.as_ptr(), v.as_mut_ptr() as *mut u8, b.len()); v.set_len(n); }
    v
}
struct M { start: Vec<u32>, column: Vec<u32>, value: Vec<f64>, scaled: Vec<f64>, split: Vec<u32>, groups: Vec<u32>, inv: Vec<f64>, off: Vec<usize>, omega: f64 }

#[inline(always)]
fn inv_apply(inv: &[f64], x: &mut [f64]) {
    match x.len() {
        1 => x[0] *= inv[0],
        2 => { let (a, b) = (x[0], x[1]); x[0] = inv[0]*a + inv[1]*b; x[1] = inv[2]*a + inv[3]*b; }
        m => { let v: Vec<f64> = x.to_vec(); for i in 0..m { x[i] = (0..m).map(|j| inv[i*m+j]*v[j]).sum(); } }
    }
}

/// The engine's forward sweep; `PRESCALED`: ω folded into the values beforehand.
fn fwd<const PRESCALED: bool>(m: &M, r: &[f64], own: &mut [f64]) {
    let values = if PRESCALED { &m.scaled } else { &m.value };
    for g in 0..m.groups.len() - 1 {
        let (a, b) = (m.groups[g] as usize, m.groups[g + 1] as usize);
        for c in a..b {
            let (ra, rs) = (m.start[c] as usize, m.split[c] as usize);
            let mut s = r[c];
            for (&d, &v) in m.column[ra..rs].iter().zip(&values[ra..rs]) {
                s -= if PRESCALED { v * own[d as usize] } else { m.omega * v * own[d as usize] };
            }
            own[c] = s;
        }
        inv_apply(&m.inv[m.off[g]..], &mut own[a..b]);
    }
}
fn fwd_c(m: &M, r: &[f64], own: &mut [f64]) {
    for g in 0..m.groups.len() - 1 {
        let (a, b) = (m.groups[g] as usize, m.groups[g + 1] as usize);
        for c in a..b {
            let (ra, rs) = (m.start[c] as usize, m.split[c] as usize);
            let mut s = r[c];
            unsafe {
                for k in ra..rs {
                    s -= m.omega * *m.value.get_unchecked(k) * *own.get_unchecked(*m.column.get_unchecked(k) as usize);
                }
            }
            own[c] = s;
        }
        inv_apply(&m.inv[m.off[g]..], &mut own[a..b]);
    }
}
fn fwd_sums_only(m: &M, r: &[f64], own: &mut [f64]) {
    // no inverse: the sums alone
    for c in 0..m.start.len() - 1 {
        let (ra, rs) = (m.start[c] as usize, m.split[c] as usize);
        let mut s = r[c];
        for (&d, &v) in m.column[ra..rs].iter().zip(&m.value[ra..rs]) { s -= m.omega * v * own[d as usize]; }
        own[c] = s * 1e-3;
    }
}
fn fwd_e(m: &M, r: &[f64], own: &mut [f64]) {
    // 4 partial sums, unchecked
    for g in 0..m.groups.len() - 1 {
        let (a, b) = (m.groups[g] as usize, m.groups[g + 1] as usize);
        for c in a..b {
            let (ra, rs) = (m.start[c] as usize, m.split[c] as usize);
            let mut acc = [0.0f64; 4];
            let n = rs - ra; let q = n / 4 * 4;
            unsafe {
                let mut k = ra;
                while k < ra + q {
                    for j in 0..4 { acc[j] += *m.scaled.get_unchecked(k + j) * *own.get_unchecked(*m.column.get_unchecked(k + j) as usize); }
                    k += 4;
                }
                while k < rs { acc[0] += *m.scaled.get_unchecked(k) * *own.get_unchecked(*m.column.get_unchecked(k) as usize); k += 1; }
            }
            own[c] = r[c] - ((acc[0] + acc[1]) + (acc[2] + acc[3]));
        }
        inv_apply(&m.inv[m.off[g]..], &mut own[a..b]);
    }
}
fn fwd_f(m: &M, r: &[f64], own: &mut [f64]) {
    let w = m.omega;
    for g in 0..m.groups.len() - 1 {
        let (a, b) = (m.groups[g] as usize, m.groups[g + 1] as usize);
        let mut c = a;
        while c + 1 < b {
            let (r0, e0) = (m.start[c] as usize, m.split[c] as usize);
            let (r1, e1) = (m.start[c + 1] as usize, m.split[c + 1] as usize);
            let (d0, v0) = (&m.column[r0..e0], &m.value[r0..e0]);
            let (d1, v1) = (&m.column[r1..e1], &m.value[r1..e1]);
            let common = d0.len().min(d1.len());
            let (mut s0, mut s1) = (r[c], r[c + 1]);
            for k in 0..common {
                s0 -= w * v0[k] * own[d0[k] as usize];
                s1 -= w * v1[k] * own[d1[k] as usize];
            }
            for k in common..d0.len() { s0 -= w * v0[k] * own[d0[k] as usize]; }
            for k in common..d1.len() { s1 -= w * v1[k] * own[d1[k] as usize]; }
            own[c] = s0; own[c + 1] = s1;
            c += 2;
        }
        if c < b {
            let (ra, rs) = (m.start[c] as usize, m.split[c] as usize);
            let mut s = r[c];
            for (&d, &v) in m.column[ra..rs].iter().zip(&m.value[ra..rs]) { s -= w * v * own[d as usize]; }
            own[c] = s;
        }
        inv_apply(&m.inv[m.off[g]..], &mut own[a..b]);
    }
}
/// The rows of a group share their column list below the group: one gather per column for
/// all of them, each row's sum in its own order (bit-identical to row after row).
fn fwd_grouped(m: &M, r: &[f64], own: &mut [f64]) {
    let w = m.omega;
    for g in 0..m.groups.len() - 1 {
        let (a, b) = (m.groups[g] as usize, m.groups[g + 1] as usize);
        let (ra, rs) = (m.start[a] as usize, m.split[a] as usize);
        let cols = &m.column[ra..rs];
        let len = cols.len();
        match b - a {
            2 => {
                let r1 = m.start[a + 1] as usize;
                let (v0, v1) = (&m.value[ra..rs], &m.value[r1..r1 + len]);
                let (mut s0, mut s1) = (r[a], r[a + 1]);
                for k in 0..len {
                    let x = own[cols[k] as usize];
                    s0 -= w * v0[k] * x;
                    s1 -= w * v1[k] * x;
                }
                own[a] = s0;
                own[a + 1] = s1;
            }
            _ => {
                for c in a..b {
                    let (rc, ec) = (m.start[c] as usize, m.split[c] as usize);
                    let mut s = r[c];
                    for (&d, &v) in m.column[rc..ec].iter().zip(&m.value[rc..ec]) { s -= w * v * own[d as usize]; }
                    own[c] = s;
                }
            }
        }
        inv_apply(&m.inv[m.off[g]..], &mut own[a..b]);
    }
}
fn bwd_grouped(m: &M, p: &[f64], t: &mut [f64], later: &mut [f64]) {
    for g in (0..m.groups.len() - 1).rev() {
        let (a, b) = (m.groups[g] as usize, m.groups[g + 1] as usize);
        for c in a..b { t[c] = p[c] - later[c]; }
        inv_apply(&m.inv[m.off[g]..], &mut t[a..b]);
        let (ra, rs) = (m.start[a] as usize, m.split[a] as usize);
        let cols = &m.column[ra..rs];
        let len = cols.len();
        if b - a == 2 {
            let r1 = m.start[a + 1] as usize;
            let (v0, v1) = (&m.value[ra..rs], &m.value[r1..r1 + len]);
            let (w0, w1) = (m.omega * t[a], m.omega * t[a + 1]);
            for k in (0..len).rev() {
                let d = cols[k] as usize;
                later[d] = (later[d] + v0[k] * w0) + v1[k] * w1;
            }
        } else {
            for c in a..b {
                let (rc, ec) = (m.start[c] as usize, m.split[c] as usize);
                let wt = m.omega * t[c];
                for (&d, &v) in m.column[rc..ec].iter().zip(&m.value[rc..ec]).rev() { later[d as usize] += v * wt; }
            }
        }
    }
}
fn backward(m: &M, p: &[f64], t: &mut [f64], later: &mut [f64]) {
    for g in (0..m.groups.len() - 1).rev() {
        let (a, b) = (m.groups[g] as usize, m.groups[g + 1] as usize);
        for c in a..b { t[c] = p[c] - later[c]; }
        inv_apply(&m.inv[m.off[g]..], &mut t[a..b]);
        for c in a..b {
            let (ra, rs) = (m.start[c] as usize, m.split[c] as usize);
            let wt = m.omega * t[c];
            for (&d, &v) in m.column[ra..rs].iter().zip(&m.value[ra..rs]).rev() { later[d as usize] += v * wt; }
        }
    }
}

fn main() {
    let d = std::env::args().nth(1).unwrap();
    let k = std::env::args().nth(2).unwrap();
    let f = |n: &str| format!("{d}/{k}_{n}.bin");
    let start: Vec<u32> = read(&f("start"));
    let column: Vec<u32> = read(&f("column"));
    let value: Vec<f64> = read(&f("value"));
    let mut groups: Vec<u32> = read(&f("groups"));
    let div: usize = std::env::args().nth(3).map(|x| x.parse().unwrap()).unwrap_or(1);
    let cut = (start.len() - 1) / div;
    let keep = groups.iter().take_while(|&&g| (g as usize) <= cut).count();
    groups.truncate(keep);
    let stop: Vec<f64> = read(&f("stop"));
    let omega = stop[3];
    let n = *groups.last().unwrap() as usize;
    let start = start[..=n].to_vec();
    let mut gof = vec![0usize; n];
    for g in 0..groups.len() - 1 { for c in groups[g]..groups[g + 1] { gof[c as usize] = groups[g] as usize; } }
    let split: Vec<u32> = (0..n).map(|c| {
        let (a, b) = (start[c] as usize, start[c + 1] as usize);
        (a + column[a..b].iter().take_while(|&&x| (x as usize) < gof[c]).count()) as u32
    }).collect();
    let mut off = vec![]; let mut inv = vec![];
    for g in 0..groups.len() - 1 {
        let m = (groups[g + 1] - groups[g]) as usize; off.push(inv.len());
        for i in 0..m { for j in 0..m { inv.push(if i == j { 0.5 } else { 0.01 }); } }
    }
    let scaled: Vec<f64> = value.iter().map(|v| omega * v).collect();
    let below: usize = (0..n).map(|c| (split[c] - start[c]) as usize).sum();
    let m = M { start, column, value, scaled, split, groups, inv, off, omega };
    let r: Vec<f64> = (0..n).map(|i| ((i * 7919) % 1000) as f64 * 1e-3).collect();
    let mut own = vec![0.0; n]; let mut later = vec![0.0; n];
    println!("{n} rows, {below} entries below the groups, {:.1} per row, {} groups", below as f64 / n as f64, m.groups.len() - 1);
    let reps = 200;
    let runs: Vec<(&str, Box<dyn Fn(&mut Vec<f64>, &mut Vec<f64>)>)> = vec![
        ("fwd current", Box::new(|o, _| fwd::<false>(&m, &r, o))),
        ("fwd prescaled", Box::new(|o, _| fwd::<true>(&m, &r, o))),
        ("fwd unchecked", Box::new(|o, _| fwd_c(&m, &r, o))),
        ("fwd two rows at once", Box::new(|o, _| fwd_f(&m, &r, o))),
        ("fwd sums only (no inverse)", Box::new(|o, _| fwd_sums_only(&m, &r, o))),
        ("fwd 4 sums prescaled unchecked", Box::new(|o, _| fwd_e(&m, &r, o))),
        ("fwd grouped (pairs)", Box::new(|o, _| fwd_grouped(&m, &r, o))),
        ("bwd grouped (pairs)", Box::new(|o, l| { l.iter_mut().for_each(|x| *x = 0.0); bwd_grouped(&m, &r, o, l) })),
        ("bwd current", Box::new(|o, l| { l.iter_mut().for_each(|x| *x = 0.0); backward(&m, &r, o, l) })),
    ];
    for round in 0..3 {
        for (name, fun) in &runs {
            let t = Instant::now();
            for _ in 0..reps { fun(&mut own, &mut later); }
            let ns = t.elapsed().as_secs_f64() * 1e9 / (reps * below) as f64;
            if round > 0 { println!("{round} {name:34} {ns:.3} ns/entry ({:.2} cycles at 2.6 GHz)  chk {:e}", ns * 2.6, own[n / 2]); }
        }
    }
}
