//! Single clamped filament against the lid (REFERENCE.md §2a, §2e): the AFM lid held at a load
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

/// The scene of validation/stall_thermal.rs: a clamped filament growing into the fixed lid
/// (no `[lid]`) of a closed piston with thermal noise.
pub fn stall_scene() -> String {
    format!(
        "[run]\ndt = 5e-4\n[medium]\nkT = 0.0042\nviscosity = 0.1\n\
         [piston]\nradius = 0.5\ninitial_height = 0.1\nconfine_stiffness = {K_C}\n{}\
         [[filaments]]\nminus_end = [0, 0, 0]\ndirection = [0, 0, 1]\nlength = 0.095\n\
         anchored = true\n",
        filament(0.04)
    )
}

/// Mean wall force σ_top·S (pN) over [`start`, `end`] s with its batch-means standard error
/// (20 batches), sampled every 0.01 s (or every step when dt is longer).
pub fn stall_force_with_noise(
    k: &Knobs,
    seed: u64,
    start: f64,
    end: f64,
) -> Result<(f64, f64, TimedSim), String> {
    let mut t = TimedSim::new(&stall_scene(), k, seed)?;
    let every = ((0.01 / k.dt).round() as usize).max(1);
    let first = t.steps_for(start);
    let steps = t.steps_for(end);
    let mut samples = Vec::new();
    let mut n = 0;
    t.advance(steps, |_, r| {
        if n >= first && n % every == 0 {
            samples.push(r.lid_stress * AREA);
        }
        n += 1;
    })?;
    let (mean, se) = batch_mean_se(&samples, 20);
    Ok((mean, se, t))
}

fn stall_window(scale: Scale) -> (f64, f64) {
    match scale {
        Scale::Quick => (1.0, 3.0),
        Scale::Full => (2.0, 8.0),
    }
}

fn measure_stall(k: &Knobs, scale: Scale) -> Result<Sample, String> {
    let (start, end) = stall_window(scale);
    let (mean, stderr, t) = stall_force_with_noise(k, 3, start, end)?;
    Ok(Sample {
        values: vec![Value {
            observable: "stall_force_thermal",
            mean,
            stderr,
            expected: Some(stall_force()),
            scale: None,
        }],
        cost: t.cost(),
    })
}

/// The thermal stall family (validation/stall_thermal.rs).
pub const STALL: Family = Family {
    name: "stall",
    describe: |scale| {
        let (a, b) = stall_window(scale);
        format!(
            "clamped filament growing into a fixed stiff wall (K = {K_C} pN/µm) at kT = 0.0042: \
             mean wall force over {a}–{b} s (batch-means SE, 20 batches) vs f0·ln(v0/v_dep) = \
             {:.3} pN",
            stall_force()
        )
    },
    observables: &["stall_force_thermal"],
    grid: dt_and_contacts,
    base: |_| Knobs::DEFAULT,
    reference: None,
    measure: measure_stall,
};
