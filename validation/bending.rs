//! Thermal bending fluctuations of free filaments, docs/model.md §4c, and the implicit-Euler
//! attenuation of §3.3.
//!
//! Estimator (§2c): for a snapshot of a chain of N segments of length b, take the end-to-end
//! axis e and two unit vectors p1, p2 ⟂ e; θ_i is the angle of segment i in the plane (e, p_k)
//! and a_n = √(2/L)·Σ_i θ_i·cos(nπ(i+½)/N)·b (DCT-II). For the discrete bending energy
//! κ/(2b)·Σ(θ_{i+1} − θ_i)² the cosines are the exact energy eigenvectors and, at small angles,
//! ⟨a_n²⟩ = kT/(κ·q_eff²) per plane with q_eff = (2/b)·sin(nπ/(2N)).
//!
//! Implicit-Euler attenuation (§3.3): for a linear mode of stiffness k and relaxation rate
//! λ = k/γ_v, linearised backward Euler keeps the stationary variance (kT/k)/(1 + λ·dt/2). The
//! cosine modes are *not* the dynamic eigenmodes of a free–free chain (those are close to the
//! beam modes βL = 4.73, 7.85, 11.0, …), so the prediction is built here mode by mode from the
//! exact discrete problem: transverse displacements y with stiffness matrix
//! K = (κ/b³)·D2ᵀD2 (D2 the second difference) and isotropic vertex drag γ_v, whose implicit-Euler
//! stationary covariance is kT·(K + (dt/2γ_v)·K²)⁺; then ⟨a_n²⟩ = wₙᵀ·C·wₙ with wₙ the linear map
//! y → a_n (θ_i = (y_{i+1} − y_i)/b). At dt = 0 this reproduces kT/(κ q_eff²) (asserted to 1e-9).

use crate::common::{mean_se, run, sim};
// the mode estimator of docs/model.md §4c, shared with the speed–accuracy study
use actinet::accuracy::thermal::{add_mode_squares, dct_table};
use actinet::engine::Simulation;
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

const KAPPA: f64 = 0.04;
const L: f64 = 1.0;
const ETA: f64 = 0.1;
const R: f64 = 0.005;
const KT_PHYS: f64 = 0.0042;

/// `n` free filaments of length L = 1 µm at segmentation `ds`, 3 µm apart, growth off.
fn free(n: usize, dt: f64, ds: f64, kt: f64, seed: u64) -> Simulation {
    let mut s = format!(
        "[run]\nseed = {seed}\ndt = {dt}\nsample_interval = {dt}\n[medium]\nkT = {kt}\n\
         viscosity = {ETA}\n[filament]\nrigidity = {KAPPA}\nradius = {R}\nsegmentation = {ds}\n\
         max_length = inf\ngrowth_speed = 0\ndepolymerization_speed = 0\n"
    );
    for i in 0..n {
        let a = i as f64 * 0.9;
        s += &format!(
            "[[filaments]]\nminus_end = [{}, 0, 0]\ndirection = [{}, {}, 0.7]\nlength = {L}\n",
            3.0 * i as f64,
            a.cos(),
            a.sin()
        );
    }
    sim(&s)
}

/// Static discrete prediction kT/(κ·q_eff²) per plane (µm).
fn static_variance(nseg: usize, n: usize, kt: f64) -> f64 {
    let b = L / nseg as f64;
    let q = 2.0 / b * (n as f64 * PI / (2.0 * nseg as f64)).sin();
    kt / (KAPPA * q * q)
}

/// Implicit-Euler stationary ⟨a_n²⟩ per plane of the linearised chain (see module docs).
fn implicit_euler_variance(nseg: usize, n: usize, kt: f64, dt: f64) -> f64 {
    let nv = nseg + 1;
    let b = L / nseg as f64;
    let gamma_v = 3.0 * PI * ETA * L / ((L / (2.0 * R)).ln() + 0.312) / nv as f64;
    let mut d2 = DMatrix::<f64>::zeros(nseg - 1, nv);
    for i in 0..nseg - 1 {
        d2[(i, i)] = 1.0;
        d2[(i, i + 1)] = -2.0;
        d2[(i, i + 2)] = 1.0;
    }
    let k = d2.transpose() * &d2 * (KAPPA / (b * b * b));
    let mut m = &k + &k * &k * (dt / (2.0 * gamma_v));
    // the null space of K (rigid translation and rotation of the line) is invisible to a_n:
    // fill it with the identity so that M is invertible, leaving wᵀM⁻¹w unchanged
    let u1 = DVector::from_element(nv, 1.0 / (nv as f64).sqrt());
    let u2 = DVector::from_fn(nv, |i, _| i as f64 - nseg as f64 / 2.0).normalize();
    m += &u1 * u1.transpose() + &u2 * u2.transpose();
    let c: Vec<f64> = dct_table(nseg, n, L)[n].clone();
    let w = DVector::from_fn(nv, |j, _| {
        let left = if j >= 1 { c[j - 1] } else { 0.0 };
        let right = if j < nseg { c[j] } else { 0.0 };
        (left - right) / b
    });
    assert!(w.dot(&u1).abs() < 1e-9 && w.dot(&u2).abs() < 1e-9);
    let x = m.lu().solve(&w).expect("invertible");
    kt * w.dot(&x)
}

/// Runs `burn` steps, then accumulates per filament the mean over `samples` snapshots (one
/// every `every` steps) of a_n² summed over both planes, divided by 2 (per plane).
fn sample_modes(
    sim: &mut Simulation,
    burn: usize,
    samples: usize,
    every: usize,
    nmax: usize,
) -> Vec<Vec<f64>> {
    run(sim, burn);
    let nseg = sim.world.filaments[0].vertex_count as usize - 1;
    let table = dct_table(nseg, nmax, L);
    let nf = sim.world.filaments.len();
    let mut acc = vec![vec![0.0; nmax + 1]; nf];
    for _ in 0..samples {
        run(sim, every);
        for (k, f) in sim.world.filaments.iter().enumerate() {
            assert_eq!(f.vertex_count as usize, nseg + 1);
            add_mode_squares(&sim.world.positions[f.range()], &table, &mut acc[k]);
        }
    }
    for a in &mut acc {
        a.iter_mut().for_each(|x| *x /= 2.0 * samples as f64);
    }
    acc
}

/// The linear part of the step is exactly linearised backward Euler, at the reference dt.
///
/// kT = 4.2e-5 pN·µm (l_p = 952 µm: the small-angle limit, where the finite-amplitude effects
/// of the length restoration are 100× smaller than at the physical kT), κ = 0.04, L = 1 µm,
/// N = 33 segments (the chain of REFERENCE's §2c table), dt = 5e-4 s. Measured ⟨a_n²⟩ for
/// n = 1..4 against the exact implicit-Euler prediction: 0.9675, 0.8298, 0.5846, 0.3540 of the
/// static value. (REFERENCE's table column 0.995, 0.925, 0.711, 0.441 uses the cosine rates
/// κ·q_n⁴/ζ = 20, 323, 1620, 5080 s⁻¹, slower than the eigenvalues 96, 724, 2767, 7494 s⁻¹ of
/// the discrete free–free chain by 4.7×, 2.2×, 1.7×, 1.5×; it is not what a correct solver
/// gives.)
///
/// Plan: 100 independent filaments × 1 s (a snapshot every step after 0.1 s burn-in; the slowest
/// mode relaxes at ≈ 96 s⁻¹, so ≈ 200 independent a_1² per filament and plane, while modes 3–4
/// decorrelate within a step or two). SE from the spread of the per-filament means: measured
/// 1.1, 0.4, 0.25, 0.24%, capped at 1.2, 0.6, 0.3, 0.3% (asserted); the tolerances are 3× the
/// caps, 3.6%, 1.8%, 0.9%, 0.9%, so ≥ 3σ. The finite-amplitude effects left at this kT are
/// ≤ 0.1% (they scale with kT; see the module docs).
#[test]
fn small_angle_mode_variances_match_implicit_euler() {
    let (nseg, dt, kt) = (33, 5e-4, KT_PHYS / 100.0);
    for n in 1..=4 {
        let s = implicit_euler_variance(nseg, n, kt, 0.0) / static_variance(nseg, n, kt);
        assert!(
            (s - 1.0).abs() < 1e-9,
            "static limit of the prediction, n = {n}: {s}"
        );
    }
    let mut s = free(100, dt, 0.03, kt, 41);
    assert_eq!(s.world.filaments[0].vertex_count, 34);
    let per = sample_modes(&mut s, 200, 2000, 1, 4);
    let mut results = Vec::new();
    for (n, se_cap) in [(1, 0.012), (2, 0.006), (3, 0.003), (4, 0.003)] {
        let pred = implicit_euler_variance(nseg, n, kt, dt);
        let ratios: Vec<f64> = per.iter().map(|a| a[n] / pred).collect();
        let (m, se) = mean_se(&ratios);
        println!(
            "n = {n}: ⟨a²⟩/IE = {m:.4} ± {se:.4}; IE/static = {:.4}",
            pred / static_variance(nseg, n, kt)
        );
        results.push((n, m, se, se_cap));
    }
    for (n, m, se, se_cap) in results {
        assert!(se <= se_cap, "n = {n}: sample too small, SE {se}");
        assert!(
            (m - 1.0).abs() < 3.0 * se_cap,
            "n = {n}: ⟨a²⟩ / implicit-Euler prediction = {m}"
        );
    }
}

/// §2c static variances at the physical kT = 0.0042 (l_p = 9.52 µm), κ = 0.04, L = 1 µm,
/// N = 10 segments (ds = 0.1 µm; the discrete formula holds for any N), dt = 1e-4 s:
/// ⟨a_n²⟩ = kT/(κ q_eff²) × the implicit-Euler factor of the linear chain (0.9948 for n = 1,
/// 0.9693 for n = 2, computed as in the test above), n = 1 and 2.
///
/// Plan: 80 filaments × 1 s (snapshot every 0.5 ms after 0.2 s burn-in); mode 1 relaxes at
/// ≈ 80 s⁻¹, so ≈ 160 independent a_1² samples per filament-second (both planes): SE ≈ 1.4% for
/// n = 1 (≈ 0.6% for n = 2). Tolerance 5% = 3σ plus ≤ 1% for what the linear theory omits at
/// this amplitude (small-angle error of the estimator, REFERENCE: within ±2% at L = 1 µm, and
/// the finite-amplitude damping of the length restoration, measured ≈ −1% for n ≤ 2 at
/// dt = 2.5e-4 s). Asserted: SE ≤ 5%/3.
#[test]
fn thermal_mode_variances_at_physical_kt() {
    let (nseg, dt, kt) = (10, 1e-4, KT_PHYS);
    let mut s = free(80, dt, 0.1, kt, 42);
    assert_eq!(s.world.filaments[0].vertex_count, 11);
    let per = sample_modes(&mut s, 2000, 2000, 5, 2);
    for n in 1..=2 {
        let pred = implicit_euler_variance(nseg, n, kt, dt);
        let ratios: Vec<f64> = per.iter().map(|a| a[n] / pred).collect();
        let (m, se) = mean_se(&ratios);
        println!(
            "n = {n}: ⟨a²⟩ = {:.4e} µm, static {:.4e}, IE factor {:.4}: ratio {m:.4} ± {se:.4}",
            m * pred,
            static_variance(nseg, n, kt),
            pred / static_variance(nseg, n, kt)
        );
        assert!(se <= 0.05 / 3.0, "n = {n}: sample too small, SE {se}");
        assert!((m - 1.0).abs() < 0.05, "n = {n}: ratio {m}");
    }
}
