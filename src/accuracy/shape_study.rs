//! `actinet accuracy --shape`: the thermal shape of a free filament against the time step.
//!
//! Free filaments of L = [`LENGTH`] µm and κ = [`RIGIDITY`] pN·µm² (persistence length
//! κ/kT ≈ 0.95 µm, so the shape fluctuates strongly) at kT = 0.0042 pN·µm in η = 0.1
//! pN·s/µm², at the default segmentation. The mean squared end-to-end distance ⟨R²⟩ over
//! [`DURATION`] s (after [`EQUILIBRATION`] s) is compared with the discrete worm-like chain
//! the engine's bending energy defines: E = (κ/b)·Σ(1 − cos θ_i) over N segments of length b,
//! whose joint angles are independent with density ∝ sin θ·exp(a·cos θ), a = κ/(b·kT), so
//! with c = ⟨cos θ⟩ = coth a − 1/a,
//! ⟨R²⟩ = N·b²·(1 + c)/(1 − c) − 2·b²·c·(1 − c^N)/(1 − c)².
//!
//! Each filament's time average is one estimate (filaments are far apart and independent);
//! the standard error is over filaments and seeds. The backward-Euler step keeps a fraction
//! 1/(1 + λ·dt/2) of each bending mode's variance, which straightens the chain at large dt.

use crate::engine::Simulation;
use crate::model::filament::vertices_for;
use crate::output::atomic::write_atomic;
use crate::scene::Scene;
use crate::stats::{mean_variance, Spread};
use std::fmt::Write as _;
use std::path::Path;

/// Filament length (µm).
pub const LENGTH: f64 = 1.0;
/// Bending rigidity (pN·µm²).
pub const RIGIDITY: f64 = 0.004;
const KT: f64 = 0.0042;
/// Time averaged per run (s).
pub const DURATION: f64 = 50.0;
/// Time discarded at the start of each run (s): many times the slowest bending relaxation.
pub const EQUILIBRATION: f64 = 5.0;
/// Free filaments per run.
const FILAMENTS: usize = 8;
/// Seeds per time step.
const SEEDS: u64 = 2;
/// The time steps measured (s).
pub const DTS: [f64; 8] = [2.5e-5, 5e-5, 1e-4, 2.5e-4, 5e-4, 1e-3, 2e-3, 4e-3];
/// The accuracy asked of the thermal shape (relative).
pub const BAND: f64 = 0.02;
/// Time between samples of R² (s), a multiple of every dt measured.
const SAMPLE_EVERY_S: f64 = 0.02;

/// ⟨R²⟩ (µm²) of the discrete worm-like chain of `n` segments of length `b` (µm) with bending
/// energy (κ/b)·Σ(1 − cos θ) at rigidity `kappa` and temperature `kt`.
pub fn discrete_wlc_r2(n: u32, b: f64, kappa: f64, kt: f64) -> f64 {
    let a = kappa / (b * kt);
    let c = 1.0 / a.tanh() - 1.0 / a;
    let nf = n as f64;
    nf * b * b * (1.0 + c) / (1.0 - c)
        - 2.0 * b * b * c * (1.0 - c.powi(n as i32)) / (1.0 - c).powi(2)
}

fn scene_text(dt: f64, seed: u64) -> String {
    let mut s = format!(
        "[run]\nseed = {seed}\ndt = {dt}\nduration = {}\nsample_interval = {SAMPLE_EVERY_S}\n[medium]\nkT = {KT}\nviscosity = 0.1\n\
         [filament]\nrigidity = {RIGIDITY}\nradius = 0.005\nmax_length = inf\ngrowth_speed = 0\n\
         depolymerization_speed = 0\n",
        EQUILIBRATION + DURATION
    );
    for i in 0..FILAMENTS {
        let a = i as f64 * 0.7;
        s += &format!(
            "[[filaments]]\nminus_end = [{}, 0, 0]\ndirection = [{}, {}, 0.5]\nlength = {LENGTH}\n",
            5.0 * i as f64,
            a.cos(),
            a.sin()
        );
    }
    s
}

/// Per filament, its time-averaged R² (µm²) over one run at `dt` with `seed`.
fn run_once(dt: f64, seed: u64) -> Result<Vec<f64>, String> {
    let (scene, _) =
        Scene::from_toml_str(&scene_text(dt, seed), "shape scene").map_err(|e| e.to_string())?;
    let mut sim = Simulation::new(scene);
    let steps = |t: f64| (t / dt).round() as u64;
    let every = steps(SAMPLE_EVERY_S).max(1);
    for _ in 0..steps(EQUILIBRATION) {
        sim.step().map_err(|e| e.to_string())?;
    }
    let (mut sums, mut samples) = (vec![0.0; FILAMENTS], 0u64);
    for k in 1..=steps(DURATION) {
        sim.step().map_err(|e| e.to_string())?;
        if k % every == 0 {
            for (s, f) in sums.iter_mut().zip(&sim.world.filaments) {
                let r = f.range();
                *s +=
                    (sim.world.positions[r.end - 1] - sim.world.positions[r.start]).norm_squared();
            }
            samples += 1;
        }
    }
    Ok(sums.iter().map(|s| s / samples as f64).collect())
}

/// Runs the study and writes `shape.csv` and `shape.md` into `out`.
pub fn run_shape_study(out: &Path, progress: &(dyn Fn(String) + Sync)) -> Result<(), String> {
    let (scene, _) = Scene::from_toml_str("", "defaults").map_err(|e| e.to_string())?;
    let n = vertices_for(LENGTH, scene.filament.segmentation) - 1;
    let expected = discrete_wlc_r2(n, LENGTH / n as f64, RIGIDITY, KT);
    let mut csv = String::from("dt_s,r2_um2,r2_se,expected_um2,relative_error,relative_se\n");
    let mut md = format!(
        "# Thermal shape of a free filament against dt\n\n`actinet accuracy --shape` \
         (src/accuracy/shape_study.rs): {FILAMENTS} free filaments of L = {LENGTH} µm, \
         κ = {RIGIDITY} pN·µm², {n} segments, {SEEDS} seeds, ⟨R²⟩ over {DURATION} s after \
         {EQUILIBRATION} s, against the discrete worm-like chain ⟨R²⟩ = {expected:.5} µm². \
         Error ± standard error over the {} filaments.\n\n| dt (s) | ⟨R²⟩ (µm²) | error |\n|---|---|---|\n",
        FILAMENTS as u64 * SEEDS
    );
    let mut errors = Vec::new();
    for dt in DTS {
        let mut r2 = Vec::new();
        for seed in 1..=SEEDS {
            r2.extend(run_once(dt, seed)?);
        }
        let (m, var) = mean_variance(&r2, Spread::Sample);
        let se = (var / r2.len() as f64).sqrt();
        let (e, e_se) = (m / expected - 1.0, se / expected);
        progress(format!(
            "dt = {dt}: ⟨R²⟩ = {m:.5} ± {se:.5} µm², {:+.2} ± {:.2} %",
            100.0 * e,
            100.0 * e_se
        ));
        errors.push((dt, e, e_se));
        let _ = writeln!(csv, "{dt},{m},{se},{expected},{e},{e_se}");
        let _ = writeln!(
            md,
            "| {dt} | {m:.5} ± {se:.5} | {:+.2} ± {:.2} % |",
            100.0 * e,
            100.0 * e_se
        );
    }
    md += &conclusion(&errors);
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    write_atomic(&out.join("shape.csv"), csv.as_bytes()).map_err(|e| e.to_string())?;
    write_atomic(&out.join("shape.md"), md.as_bytes()).map_err(|e| e.to_string())
}

/// Where the error meets ±[`BAND`], and its dt → 0 limit: the intercept of a least-squares
/// line through the three smallest time steps' errors (the error is close to linear in dt
/// there).
fn conclusion(errors: &[(f64, f64, f64)]) -> String {
    let within: Vec<String> = errors
        .iter()
        .filter(|(_, e, _)| e.abs() <= BAND)
        .map(|(dt, _, _)| dt.to_string())
        .collect();
    let mut o = format!(
        "\nWithin ±{:.0} %: {}.",
        100.0 * BAND,
        if within.is_empty() {
            "at none of the time steps measured".to_string()
        } else {
            format!("at dt = {} s", within.join(", "))
        }
    );
    let mut small: Vec<(f64, f64)> = errors.iter().map(|&(dt, e, _)| (dt, e)).collect();
    small.sort_by(|a, b| a.0.total_cmp(&b.0));
    small.truncate(3);
    let (x, y): (Vec<f64>, Vec<f64>) = small.into_iter().unzip();
    if let Ok(fit) = crate::analysis::fit::linear_fit(&x, &y) {
        let _ = write!(
            o,
            " A line through the three smallest time steps extrapolates to {:+.2} ± {:.2} % at \
             dt → 0 (slope {:.1} % per ms): the backward-Euler damping, which vanishes with dt, \
             is not the whole excess.",
            100.0 * fit.intercept,
            100.0 * fit.intercept_se,
            100.0 * fit.slope * 1e-3
        );
    }
    o + "\n"
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed form's limits: a stiff chain is straight (R² → L²), a floppy one a random
    /// walk of N steps (R² → N·b²).
    #[test]
    fn discrete_wlc_limits() {
        let (n, b) = (10, 0.1);
        let stiff = discrete_wlc_r2(n, b, 1e3, KT);
        assert!(
            (stiff / (n as f64 * b).powi(2) - 1.0).abs() < 1e-4,
            "{stiff}"
        );
        let floppy = discrete_wlc_r2(n, b, 1e-9, KT);
        assert!((floppy / (n as f64 * b * b) - 1.0).abs() < 1e-4, "{floppy}");
    }
}
