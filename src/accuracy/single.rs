//! Single clamped filament against the lid (docs/model.md §4a, §4e): the AFM lid held at a load
//! (deterministic and thermal) and the fixed stiff wall with thermal noise.
//!
//! Shared parameters: v0 = 1 µm/s, v_dep = 0.1 µm/s, f0 = 1.68 pN, K_c = 1000 pN/µm, R = 0.5 µm,
//! vertical anchored filament of 0.1 µm (vertices 0 and 1 clamped).

use super::stats::{batch_mean_se, mean_se};
use super::study::{Family, Knobs, Sample, Scale, Setting, TimedSim, Value};
use crate::physics::ratchet;
use std::f64::consts::PI;

const V0: f64 = 1.0;
const VDEP: f64 = 0.1;
const F0_GROWTH: f64 = 1.68;
const K_C: f64 = 1000.0;
const AREA: f64 = PI * 0.5 * 0.5;
/// Load held by the AFM lid (pN).
pub const LOAD: f64 = 2.0;
/// A low load (pN): the growth–force feedback is fastest, |v'(F)|·K·dt = 2 at dt = 3.9e-3 s.
pub const LOW_LOAD: f64 = 0.25;

/// v(F) = v0·e^(−F/f0) − v_dep (µm/s).
pub fn v_law(f: f64) -> f64 {
    ratchet::growth_speed(f, V0, VDEP, F0_GROWTH)
}

/// f_s = f0·ln(v0/v_dep) = 3.868 pN.
pub fn stall_force() -> f64 {
    F0_GROWTH * (V0 / VDEP).ln()
}

/// κ of the thermal AFM run (pN·µm²): a stiff rod, so that the clamped filament (0.1 → 0.5 µm
/// in the run) never buckles under the load (π²κ/(4L²) = 39 pN at 0.5 µm, against 0.39 pN
/// for actin's 0.04, which buckles beyond 0.22 µm and stops pushing: v ≈ 0.01 µm/s measured).
const STIFF_ROD: f64 = 4.0;

fn filament(rigidity: f64) -> String {
    format!(
        "[filament]\nrigidity = {rigidity}\nradius = 0.005\nmax_length = inf\ngrowth_speed = {V0}\n\
         depolymerization_speed = {VDEP}\ngrowth_force = {F0_GROWTH}\n"
    )
}

/// One anchored vertical filament pushing the AFM lid held at `load`, α = 1; the tip starts
/// 20 nm deeper than its equilibrium penetration below a lid at 0.3 µm. Thermal runs use a
/// stiff rod ([`STIFF_ROD`]).
fn afm_scene(kt: f64, load: f64) -> String {
    let rigidity = if kt > 0.0 { STIFF_ROD } else { 0.04 };
    let h0 = 0.3;
    let base = h0 + load / K_C + 0.02 - 0.1;
    format!(
        "[run]\ndt = 5e-4\n[medium]\nkT = {kt}\nviscosity = 0.1\n\
         [piston]\nradius = 0.5\ninitial_height = {h0}\nconfine_stiffness = {K_C}\n\
         [lid]\nstress = {}\nattenuation = 1.0\nmax_step = 0.002\n{}\
         [[filaments]]\nminus_end = [0, 0, {base}]\ndirection = [0, 0, 1]\nlength = 0.1\n\
         anchored = true\n",
        load / AREA,
        filament(rigidity)
    )
}

fn dt_grid(scale: Scale) -> Vec<f64> {
    match scale {
        Scale::Quick => vec![1e-4, 5e-4, 2.5e-3, 5e-3],
        Scale::Full => vec![1e-5, 2.5e-5, 5e-5, 1e-4, 2.5e-4, 5e-4, 1e-3, 2.5e-3, 5e-3],
    }
}

/// The grid of the families that touch a wall: dt and the contact iterations.
fn dt_and_contacts(s: Setting, scale: Scale) -> Vec<f64> {
    match (s, scale) {
        (Setting::Dt, _) => dt_grid(scale),
        (Setting::ContactIterations, Scale::Quick) => vec![1.0, 16.0],
        (Setting::ContactIterations, Scale::Full) => vec![1.0, 2.0, 4.0, 16.0],
        _ => vec![],
    }
}

/// Deterministic AFM runs (kT = 0) at `LOAD` and `LOW_LOAD`: lid velocity against v(F0) and
/// the mean measured lid force against F0. At α = 1 the tip feels exactly F0, so the velocity error is rounding; the
/// measured force exceeds F0 by the controller lag α·K·v·dt (§2e identity 1), first order in dt.
/// Counted in steps (150 of transient, 200 measured), since the controller contracts per step.
/// The growth–force feedback contracts the tip error by 1 − K·dt·|v'(F)| per step: beyond
/// K·dt·v0·e^(−F/f0)/f0 = 2 it diverges into the ±max_step cycle (at the low load, dt > 3.9e-3 s).
fn measure_lid(k: &Knobs, _: Scale) -> Result<Sample, String> {
    let mut values = Vec::new();
    let mut cost = super::study::Cost::default();
    for (load, names) in [
        (LOAD, ["lid_force", "ratchet_velocity_kT0"]),
        (LOW_LOAD, ["lid_force_low", "ratchet_velocity_kT0_low"]),
    ] {
        let mut t = TimedSim::new(&afm_scene(0.0, load), k, 1)?;
        t.advance(150, |_, _| {})?;
        let h0 = t.sim.world.lid_height.unwrap_or(0.0);
        let mut force = 0.0;
        t.advance(200, |_, r| force += r.lid_stress * AREA)?;
        let v = (t.sim.world.lid_height.unwrap_or(0.0) - h0) / (200.0 * k.dt);
        values.push(Value {
            observable: names[0],
            mean: force / 200.0,
            stderr: 0.0,
            expected: Some(load),
            scale: None,
        });
        values.push(Value {
            observable: names[1],
            mean: v,
            stderr: 0.0,
            expected: Some(v_law(load)),
            scale: None,
        });
        cost += t.cost();
    }
    Ok(Sample { values, cost })
}

/// The deterministic AFM family.
pub const LID: Family = Family {
    name: "lid",
    describe: |_| {
        format!(
            "one clamped filament pushing the AFM lid held at F0 = {LOAD} pN and {LOW_LOAD} pN \
             (`_low`) (α = 1, K = {K_C} pN/µm, kT = 0): mean measured lid force vs F0 and lid \
             velocity vs v(F0) = {:.4} and {:.4} µm/s; 150 transient + 200 measured steps",
            v_law(LOAD),
            v_law(LOW_LOAD)
        )
    },
    observables: &[
        "lid_force",
        "ratchet_velocity_kT0",
        "lid_force_low",
        "ratchet_velocity_kT0_low",
    ],
    grid: |s, scale| match s {
        Setting::Dt => dt_grid(scale),
        _ => vec![],
    },
    base: |_| Knobs::DEFAULT,
    reference: None,
    measure: measure_lid,
};

/// Thermal AFM run: lid velocity over a window against v(F0), seeded replicates.
fn measure_ratchet(k: &Knobs, scale: Scale) -> Result<Sample, String> {
    let (seeds, window) = match scale {
        Scale::Quick => (2, 0.5),
        Scale::Full => (4, 2.0),
    };
    let mut v = Vec::new();
    let mut cost = super::study::Cost::default();
    for seed in 1..=seeds {
        let mut t = TimedSim::new(&afm_scene(0.0042, LOAD), k, seed)?;
        let warm = t.steps_for(0.1);
        t.advance(warm, |_, _| {})?;
        let h0 = t.sim.world.lid_height.unwrap_or(0.0);
        let n = t.steps_for(window);
        t.advance(n, |_, _| {})?;
        v.push((t.sim.world.lid_height.unwrap_or(0.0) - h0) / (n as f64 * k.dt));
        cost += t.cost();
    }
    let (mean, stderr) = mean_se(&v);
    Ok(Sample {
        values: vec![Value {
            observable: "ratchet_velocity",
            mean,
            stderr,
            expected: Some(v_law(LOAD)),
            scale: None,
        }],
        cost,
    })
}

/// The thermal ratchet family.
pub const RATCHET: Family = Family {
    name: "ratchet",
    describe: |scale| {
        let (seeds, w) = match scale {
            Scale::Quick => (2, 0.5),
            Scale::Full => (4, 2.0),
        };
        format!(
            "one clamped stiff rod (κ = {STIFF_ROD} pN·µm², so it cannot buckle) pushing the AFM \
             lid held at {LOAD} pN (α = 1) at kT = 0.0042 pN·µm: lid velocity over {w} s after 0.1 s vs v(F0) = {:.4} µm/s; {seeds} seeds",
            v_law(LOAD)
        )
    },
    observables: &["ratchet_velocity"],
    grid: dt_and_contacts,
    base: |_| Knobs::DEFAULT,
    reference: None,
    measure: measure_ratchet,
};

/// kT of the thermal stall run (pN·µm).
const STALL_KT: f64 = 0.0042;
/// κ of the thermal stall run (pN·µm², actin).
const STALL_RIGIDITY: f64 = 0.04;

/// The scene of validation/stall_thermal.rs: a clamped filament growing into the fixed lid
/// (no `[lid]`) of a closed piston with thermal noise.
pub fn stall_scene() -> String {
    format!(
        "[run]\ndt = 5e-4\n[medium]\nkT = {STALL_KT}\nviscosity = 0.1\n\
         [piston]\nradius = 0.5\ninitial_height = 0.1\nconfine_stiffness = {K_C}\n{}\
         [[filaments]]\nminus_end = [0, 0, 0]\ndirection = [0, 0, 1]\nlength = 0.095\n\
         anchored = true\n",
        filament(STALL_RIGIDITY)
    )
}

/// Mean wall force at stall of the thermally bending clamped filament of [`stall_scene`] (pN),
/// the dt → 0 limit. The growth law holds the load along the tip, F·cos θ, at f_s (the
/// Brownian ratchet at an angle: one monomer advances the tip by δ·cos θ against the wall's
/// normal force F, Mogilner & Oster 1996), so the wall force is f_s/⟨cos θ⟩. For a column
/// clamped at one end, free to slide on the wall at the other, of free length ℓ under the dead
/// load f_s (k = √(f_s/κ)), the tip angle has ⟨θ²⟩ = 2·kT·tan(kℓ)/(κ·k) over both planes
/// (the response of the tip angle to a tip moment, M·tan(kℓ)/(κk)), so
/// ⟨cos θ⟩ ≈ 1 − kT·tan(kℓ)/(κ·k). The chain is clamped along its first segment, so ℓ is the
/// length beyond it (0.069 µm in the study's runs: +0.87% over f_s). The implicit step damps
/// the tilt at large dt (bending variance kept 1/(1 + λ·dt/2)), so the wall force lies between
/// f_s and this value, reaching it as dt → 0.
pub fn stall_wall_force(free_length: f64) -> f64 {
    let fs = stall_force();
    let k = (fs / STALL_RIGIDITY).sqrt();
    fs / (1.0 - STALL_KT * (k * free_length).tan() / (STALL_RIGIDITY * k))
}

/// Free length at stall of the chain of [`stall_scene`] (µm): the filament reaches
/// L = 0.1 + f_s/K and keeps 3 segments at the default segmentation, the first clamped.
fn stall_free_length() -> f64 {
    (0.1 + stall_force() / K_C) * 2.0 / 3.0
}

/// What one thermal stall run measured.
pub struct StallRun {
    /// Mean wall force σ_top·S and its batch-means standard error (pN).
    pub wall: (f64, f64),
    /// Mean load along the plus end (the growth law's instantaneous input, F·cos θ) and its
    /// batch-means standard error (pN).
    pub load: (f64, f64),
    /// Free length of the chain beyond its clamped first segment at the end (µm).
    pub free_length: f64,
    /// The run, for its cost.
    pub timed: TimedSim,
}

/// Runs [`stall_scene`] to `end` s and averages the wall force σ_top·S and the plus-end load
/// over [`start`, `end`] s, sampled every step, with batch-means standard errors (20 batches
/// of 0.3 s in the full study, against correlation times of 30 µs for the tip force and
/// f0/(K·v_dep) = 17 ms for the length).
pub fn stall_run(k: &Knobs, seed: u64, start: f64, end: f64) -> Result<StallRun, String> {
    let mut t = TimedSim::new(&stall_scene(), k, seed)?;
    let first = t.steps_for(start);
    let steps = t.steps_for(end);
    let (mut wall, mut load) = (Vec::new(), Vec::new());
    let mut n = 0;
    t.advance(steps, |sim, r| {
        if n >= first {
            wall.push(r.lid_stress * AREA);
            load.push(sim.plus_end_load(&sim.world.filaments[0]));
        }
        n += 1;
    })?;
    let f = &t.sim.world.filaments[0];
    Ok(StallRun {
        wall: batch_mean_se(&wall, 20),
        load: batch_mean_se(&load, 20),
        free_length: f.length - f.segment_length(),
        timed: t,
    })
}

fn stall_window(scale: Scale) -> (f64, f64) {
    match scale {
        Scale::Quick => (1.0, 3.0),
        Scale::Full => (2.0, 8.0),
    }
}

fn measure_stall(k: &Knobs, scale: Scale) -> Result<Sample, String> {
    let (start, end) = stall_window(scale);
    let run = stall_run(k, 3, start, end)?;
    Ok(Sample {
        values: vec![
            Value {
                observable: "stall_load_thermal",
                mean: run.load.0,
                stderr: run.load.1,
                expected: Some(stall_force()),
                scale: None,
            },
            Value {
                observable: "stall_force_thermal",
                mean: run.wall.0,
                stderr: run.wall.1,
                expected: Some(stall_wall_force(run.free_length)),
                scale: None,
            },
        ],
        cost: run.timed.cost(),
    })
}

/// The thermal stall family (validation/stall_thermal.rs).
pub const STALL: Family = Family {
    name: "stall",
    describe: |scale| {
        let (a, b) = stall_window(scale);
        format!(
            "clamped filament growing into a fixed stiff wall (K = {K_C} pN/µm) at kT = \
             {STALL_KT}, means over {a}–{b} s (batch-means SE, 20 batches): the load along the \
             plus end (`stall_load_thermal`, the growth law's input F·cos θ) vs f0·ln(v0/v_dep) = {:.3} \
             pN, and the wall force (`stall_force_thermal`) vs its dt → 0 limit f_s/⟨cos θ⟩ = {:.3} pN \
             for the thermal tilt θ of the tip (clamped column of free length {:.4} µm; the \
             implicit step damps the tilt at large dt, so the wall force falls to f_s there)",
            stall_force(),
            stall_wall_force(stall_free_length()),
            stall_free_length()
        )
    },
    observables: &["stall_load_thermal", "stall_force_thermal"],
    grid: dt_and_contacts,
    base: |_| Knobs::DEFAULT,
    reference: None,
    measure: measure_stall,
};
