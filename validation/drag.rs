//! Free-filament drag and diffusion, docs/model.md §4b.
//!
//! Free filaments (no piston), kT = 0.0042 pN·µm, η = 0.1 pN·s/µm², r = 5 nm, κ = 0.04 pN·µm²,
//! growth off. Each vertex has drag γ_v = Γ(L)/N_v with Γ = 3πηL/(ln(L/2r) + 0.312).
//!
//! Centre of mass: the internal forces (bending, axial penalty) and their stiffness matrix sum to
//! zero over the vertices and the length restoration moves no centre of mass, so the step moves
//! the COM by dt/Γ·Σξ_i exactly: per component a Gaussian of variance 2·(kT/Γ)·dt, independent
//! from step to step, **for any dt and any stiffness**. The COM test therefore uses a large
//! dt = 0.05 s (the REFERENCE's lag), and once the reference dt = 5e-4 s, to show the
//! independence. Each step is one independent lag increment.

use crate::common::{mean_se, sim};
use actinet::accuracy::thermal::centres;
use actinet::engine::Simulation;
use nalgebra::Vector3;
use std::f64::consts::PI;

const KT: f64 = 0.0042;
const ETA: f64 = 0.1;
const R: f64 = 0.005;

/// Γ(L) of REFERENCE §2b (pN·s/µm), written out here independently of the crate.
fn gamma(l: f64) -> f64 {
    3.0 * PI * ETA * l / ((l / (2.0 * R)).ln() + 0.312)
}

/// `n` free filaments of length `l`, 2 µm apart along x (they never interact: no steric),
/// in assorted directions.
fn free(l: f64, n: usize, dt: f64, seed: u64) -> Simulation {
    let mut s = format!(
        "[run]\nseed = {seed}\ndt = {dt}\nsample_interval = {dt}\n[medium]\nkT = {KT}\n\
         viscosity = {ETA}\n[filament]\nrigidity = 0.04\nradius = {R}\nsegmentation = 0.03\n\
         max_length = inf\ngrowth_speed = 0\ndepolymerization_speed = 0\n"
    );
    for i in 0..n {
        let a = i as f64 * 0.7;
        s += &format!(
            "[[filaments]]\nminus_end = [{}, 0, 0]\ndirection = [{}, {}, {}]\nlength = {l}\n",
            2.0 * i as f64,
            a.cos(),
            a.sin(),
            0.5 + (i % 3) as f64
        );
    }
    sim(&s)
}

/// Pooled D = Σ(Δx_c²)/(2·dt·M) over all filaments, steps and components c.
fn com_diffusion(sim: &mut Simulation, steps: usize, dt: f64) -> (f64, usize) {
    let mut prev = centres(sim);
    let (mut sum, mut m) = (0.0, 0);
    for _ in 0..steps {
        sim.step().expect("numerics");
        let cur = centres(sim);
        for (a, b) in cur.iter().zip(&prev) {
            sum += (a - b).norm_squared();
            m += 3;
        }
        prev = cur;
    }
    (sum / (2.0 * dt * m as f64), m)
}

/// §2b table: Γ = 0.03605, 0.07615, 0.19167 pN·s/µm for L = 0.1, 0.3, 1 µm (the closed form
/// itself, to the table's rounding), and COM diffusion D = kT/Γ = 0.1165, 0.05516, 0.02191 µm²/s.
/// Plan: 200 filaments × 300 steps of dt = 0.05 s per length, M = 180 000 component increments,
/// relative SE √(2/M) = 0.333% (the REFERENCE's √(2/(3M)) with M = 60 000 3D lags); the
/// tolerance 1% is 3σ. Then L = 0.3 again at the reference dt = 5e-4 s with the same M (the
/// COM update does not depend on dt): 1% at 3σ as well.
#[test]
fn com_diffusion_matches_drag_formula() {
    for (l, table) in [(0.1, 0.03605), (0.3, 0.07615), (1.0, 0.19167)] {
        assert!(
            (gamma(l) / table - 1.0).abs() < 2e-4,
            "Γ({l}) = {}",
            gamma(l)
        );
    }
    let cases = [
        (0.1, 0.05, 11),
        (0.3, 0.05, 12),
        (1.0, 0.05, 13),
        (0.3, 5e-4, 14),
    ];
    for (l, dt, seed) in cases {
        let mut s = free(l, 200, dt, seed);
        let (d, m) = com_diffusion(&mut s, 300, dt);
        let d_pred = KT / gamma(l);
        let se = (2.0 / m as f64).sqrt();
        println!(
            "L = {l}, dt = {dt}: D = {d:.6} µm²/s vs kT/Γ = {d_pred:.6} ({:+.2}%, SE {:.2}%)",
            100.0 * (d / d_pred - 1.0),
            100.0 * se
        );
        assert!(3.0 * se <= 0.01 + 1e-12);
        assert!(
            (d / d_pred - 1.0).abs() < 0.01,
            "L = {l}, dt = {dt}: D = {d} vs {d_pred}"
        );
    }
}

/// MSD grows linearly in t: the same COM data at a lag of 20 steps (1 s at dt = 0.05 s, 200
/// non-overlapping lags per filament of L = 0.3 µm). MSD per component = 2·(kT/Γ)·t with
/// M = 200 × 15 × 3 = 9000 component lags: relative SE √(2/M) = 1.49%, tolerance 4.5% = 3σ.
#[test]
fn com_msd_is_linear_in_time() {
    let (l, dt, lag, lags) = (0.3, 0.05, 20, 15);
    let mut s = free(l, 200, dt, 21);
    let (mut sum, mut m) = (0.0, 0);
    let mut prev = centres(&s);
    for _ in 0..lags {
        crate::common::run(&mut s, lag);
        let cur = centres(&s);
        for (a, b) in cur.iter().zip(&prev) {
            sum += (a - b).norm_squared();
            m += 3;
        }
        prev = cur;
    }
    let t = lag as f64 * dt;
    let msd = sum / m as f64;
    let pred = 2.0 * KT / gamma(l) * t;
    let se = (2.0 / m as f64).sqrt();
    println!(
        "MSD({t} s) = {msd:.6} µm² per component vs {pred:.6} (SE {:.2}%)",
        se * 100.0
    );
    assert!((msd / pred - 1.0).abs() < 3.0 * se, "MSD {msd} vs {pred}");
}

/// §2b bead-model rotation: for L = 0.3 µm (11 vertices, Σs_i² = 0.099 µm²),
/// D_r = kT/(γ_v·Σs_i²) = 6.128 rad²/s, and ⟨u(t)·u(0)⟩ = exp(−2·D_r·t) for the end-to-end unit
/// vector u. Estimator: D_r = −ln C/(2τ) at the lag τ = 2 ms, C averaged over non-overlapping
/// windows (500 per filament) of 80 independent filaments; SE from the spread of the per-filament
/// means. Plan: per-window relative error on D_r ≈ 1.2, so SE ≈ 1.2/√40 000 ≈ 0.6%; the
/// REFERENCE tolerance 3% is then ≥ 3σ (asserted: empirical SE ≤ 1%).
///
/// Run at dt = 1e-4 s: at the reference dt = 5e-4 s the rotation per step (√(4D_r·dt) = 0.11
/// rad) gives a first-order bias; measured D_r = 5.958 ± 0.038 there (−2.8%, 4.5σ), against
/// 6.116 ± 0.041 at 1e-4 (see the report of the validation branch).
#[test]
fn rotational_diffusion_of_bead_rod() {
    let (l, dt, nf) = (0.3, 1e-4, 80);
    let n_v = 11.0;
    let sum_s2: f64 = (0..11).map(|i| (0.03 * (i as f64 - 5.0)).powi(2)).sum();
    assert!((sum_s2 - 0.099).abs() < 1e-12);
    let d_pred = KT / (gamma(l) / n_v * sum_s2);
    assert!((d_pred - 6.13).abs() < 0.01);
    let mut s = free(l, nf, dt, 31);
    let lag = 20;
    let windows = 500;
    let tau = lag as f64 * dt;
    let dirs = |s: &Simulation| -> Vec<Vector3<f64>> {
        s.world
            .filaments
            .iter()
            .map(|f| {
                let p = &s.world.positions[f.range()];
                (p[p.len() - 1] - p[0]).normalize()
            })
            .collect()
    };
    let mut per = vec![0.0; nf];
    let mut prev = dirs(&s);
    for _ in 0..windows {
        crate::common::run(&mut s, lag);
        let cur = dirs(&s);
        for k in 0..nf {
            per[k] += cur[k].dot(&prev[k]) / windows as f64;
        }
        prev = cur;
    }
    let (c, se_c) = mean_se(&per);
    let d = -c.ln() / (2.0 * tau);
    let se = se_c / c / (2.0 * tau) / d;
    println!(
        "D_r = {d:.4} rad²/s vs {d_pred:.4} ({:+.2}%, SE {:.2}%)",
        100.0 * (d / d_pred - 1.0),
        100.0 * se
    );
    assert!(se < 0.01, "sample too small: SE {se}");
    assert!((d / d_pred - 1.0).abs() < 0.03, "D_r = {d} vs {d_pred}");
}
