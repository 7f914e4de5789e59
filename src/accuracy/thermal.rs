//! Free thermal filaments (docs/model.md §4b, §4c): centre-of-mass diffusion against kT/Γ(L),
//! and the variance of a bending mode against the continuum kT/(κ·q²).
//!
//! kT = 0.0042 pN·µm, η = 0.1 pN·s/µm², r = 5 nm, κ = 0.04 pN·µm², growth off, no piston.

use super::stats::mean_se;
use super::study::{Cost, Family, Knobs, Sample, Scale, Setting, TimedSim, Value};
use crate::engine::Simulation;
use crate::physics::drag;
use nalgebra::Vector3;
use std::f64::consts::PI;

const KT: f64 = 0.0042;
const ETA: f64 = 0.1;
const R: f64 = 0.005;
const KAPPA: f64 = 0.04;
/// Length of the drag filaments (µm).
const DRAG_L: f64 = 0.3;
/// Length of the bending filaments (µm).
const BEND_L: f64 = 1.0;
/// The bending mode measured.
pub const MODE: usize = 2;

/// `n` free filaments of length `l`, `gap` µm apart along x, in assorted directions.
fn free_scene(l: f64, n: usize, gap: f64) -> String {
    let mut s = format!(
        "[run]\ndt = 5e-4\n[medium]\nkT = {KT}\nviscosity = {ETA}\n[filament]\nrigidity = {KAPPA}\n\
         radius = {R}\nmax_length = inf\ngrowth_speed = 0\ndepolymerization_speed = 0\n"
    );
    for i in 0..n {
        let a = i as f64 * 0.7;
        s += &format!(
            "[[filaments]]\nminus_end = [{}, 0, 0]\ndirection = [{}, {}, {}]\nlength = {l}\n",
            gap * i as f64,
            a.cos(),
            a.sin(),
            0.5 + (i % 3) as f64
        );
    }
    s
}

fn dt_grid(scale: Scale) -> Vec<f64> {
    match scale {
        Scale::Quick => vec![1e-4, 2.5e-4, 5e-4, 2.5e-3],
        Scale::Full => vec![1e-5, 2.5e-5, 5e-5, 1e-4, 2.5e-4, 5e-4, 1e-3, 2.5e-3, 5e-3],
    }
}

fn ds_grid(scale: Scale) -> Vec<f64> {
    match scale {
        Scale::Quick => vec![0.03, 0.1],
        Scale::Full => vec![0.01, 0.02, 0.03, 0.05, 0.1],
    }
}

/// Centre of mass of every filament (µm), in filament order.
pub fn centres(sim: &Simulation) -> Vec<Vector3<f64>> {
    sim.world
        .filaments
        .iter()
        .map(|f| {
            let p = &sim.world.positions[f.range()];
            p.iter().sum::<Vector3<f64>>() / p.len() as f64
        })
        .collect()
}

fn drag_plan(scale: Scale) -> (u64, usize, usize) {
    match scale {
        Scale::Quick => (3, 20, 100),
        Scale::Full => (4, 20, 400),
    }
}

/// COM diffusion Σ(Δx_c²)/(2·dt·M) per filament (SE over filaments and seeds), against kT/Γ(L). The COM moves by
/// dt/Γ·Σξ exactly whatever dt and stiffness, so this error is statistical at every setting.
fn measure_drag(k: &Knobs, scale: Scale) -> Result<Sample, String> {
    let (seeds, n, steps) = drag_plan(scale);
    let mut d = Vec::new();
    let mut cost = Cost::default();
    for seed in 1..=seeds {
        let mut t = TimedSim::new(&free_scene(DRAG_L, n, 2.0), k, seed)?;
        let mut prev = centres(&t.sim);
        let mut sum = vec![0.0; n];
        t.advance(steps, |sim, _| {
            let cur = centres(sim);
            for ((a, b), s) in cur.iter().zip(&prev).zip(sum.iter_mut()) {
                *s += (a - b).norm_squared();
            }
            prev = cur;
        })?;
        // one independent estimate per filament (3·steps component increments each)
        d.extend(sum.iter().map(|s| s / (2.0 * k.dt * 3.0 * steps as f64)));
        cost += t.cost();
    }
    let (mean, stderr) = mean_se(&d);
    Ok(Sample {
        values: vec![Value {
            observable: "com_diffusion",
            mean,
            stderr,
            expected: Some(KT / drag::filament_drag(DRAG_L, R, ETA)),
            scale: None,
        }],
        cost,
    })
}

/// The drag family.
pub const DRAG: Family = Family {
    name: "drag",
    describe: |scale| {
        let (seeds, n, steps) = drag_plan(scale);
        format!(
            "{n} free {DRAG_L} µm filaments, {steps} steps, {seeds} seeds: centre-of-mass diffusion \
             (SE over filaments) vs kT/Γ(L) = {:.5} µm²/s",
            KT / drag::filament_drag(DRAG_L, R, ETA)
        )
    },
    observables: &["com_diffusion"],
    grid: |s, scale| match s {
        Setting::Dt => dt_grid(scale),
        Setting::Segmentation => ds_grid(scale),
        _ => vec![],
    },
    base: |_| Knobs::DEFAULT,
    reference: None,
    measure: measure_drag,
};

/// DCT-II weights cos(nπ(i+½)/N)·b·√(2/L) of the segment angles of a chain of `nseg`
/// segments of total length `l`, for n = 0..=nmax (docs/model.md §4c estimator).
pub fn dct_table(nseg: usize, nmax: usize, l: f64) -> Vec<Vec<f64>> {
    let b = l / nseg as f64;
    (0..=nmax)
        .map(|n| {
            (0..nseg)
                .map(|i| {
                    (PI * n as f64 * (i as f64 + 0.5) / nseg as f64).cos() * b * (2.0 / l).sqrt()
                })
                .collect()
        })
        .collect()
}

/// Adds Σ over the two planes (e, p1), (e, p2) of a_n² for n = 1..table.len() to `acc[n]`,
/// for the chain `p` (e its end-to-end axis, θ_i the segment angles in each plane).
pub fn add_mode_squares(p: &[Vector3<f64>], table: &[Vec<f64>], acc: &mut [f64]) {
    let nseg = p.len() - 1;
    let e = (p[nseg] - p[0]).normalize();
    let helper = if e.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let p1 = (helper - e * helper.dot(&e)).normalize();
    let p2 = e.cross(&p1);
    let mut a = vec![[0.0; 2]; table.len()];
    for i in 0..nseg {
        let t = p[i + 1] - p[i];
        let (te, t1, t2) = (t.dot(&e), t.dot(&p1), t.dot(&p2));
        let th = [t1.atan2(te), t2.atan2(te)];
        for (n, row) in table.iter().enumerate().skip(1) {
            a[n][0] += th[0] * row[i];
            a[n][1] += th[1] * row[i];
        }
    }
    for n in 1..table.len() {
        acc[n] += a[n][0] * a[n][0] + a[n][1] * a[n][1];
    }
}

fn bend_plan(scale: Scale) -> (usize, f64) {
    match scale {
        Scale::Quick => (16, 0.2),
        Scale::Full => (16, 0.5),
    }
}

/// ⟨a_n²⟩ per plane of mode `MODE` over a run, one estimate per filament (independent), against
/// the continuum kT·L²/(κ·n²π²). The implicit step damps the mode's variance by
/// 1/(1 + λ·dt/2) (λ ≈ 724 s⁻¹ for mode 2 of a 1 µm chain): first order in dt.
fn measure_bending(k: &Knobs, scale: Scale) -> Result<Sample, String> {
    let (n, duration) = bend_plan(scale);
    let mut t = TimedSim::new(&free_scene(BEND_L, n, 3.0), k, 1)?;
    let burn = t.steps_for(0.02);
    t.advance(burn, |_, _| {})?;
    let nseg = t.sim.world.filaments[0].vertex_count as usize - 1;
    let table = dct_table(nseg, MODE, BEND_L);
    let mut acc = vec![vec![0.0; MODE + 1]; n];
    let steps = t.steps_for(duration);
    t.advance(steps, |sim, _| {
        for (f, a) in sim.world.filaments.iter().zip(acc.iter_mut()) {
            add_mode_squares(&sim.world.positions[f.range()], &table, a);
        }
    })?;
    let per_filament: Vec<f64> = acc.iter().map(|a| a[MODE] / (2.0 * steps as f64)).collect();
    let (mean, stderr) = mean_se(&per_filament);
    let q = MODE as f64 * PI / BEND_L;
    Ok(Sample {
        values: vec![Value {
            observable: "bending_mode2_variance",
            mean,
            stderr,
            expected: Some(KT / (KAPPA * q * q)),
            scale: None,
        }],
        cost: t.cost(),
    })
}

/// The bending family.
pub const BENDING: Family = Family {
    name: "bending",
    describe: |scale| {
        let (n, d) = bend_plan(scale);
        format!(
            "{n} free {BEND_L} µm filaments, {d} s after 0.02 s: variance of bending mode {MODE} \
             per plane vs the continuum kT·L²/(κ·n²π²); SE over filaments; the segmentation scan \
             runs at dt = {:e} s",
            bend_base(scale).dt
        )
    },
    observables: &["bending_mode2_variance"],
    grid: |s, scale| match s {
        Setting::Dt => dt_grid(scale),
        Setting::Segmentation => ds_grid(scale),
        _ => vec![],
    },
    base: bend_base,
    reference: None,
    measure: measure_bending,
};

fn bend_base(scale: Scale) -> Knobs {
    Knobs {
        dt: match scale {
            Scale::Quick => 1e-4,
            Scale::Full => 2.5e-5,
        },
        ..Knobs::DEFAULT
    }
}
