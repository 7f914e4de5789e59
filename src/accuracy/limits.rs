//! The recommended settings measured by the speed–accuracy study, and the ACCURACY.md sections
//! that print them and the limits `actinet check` warns about (`scene::limits`).

use super::study::{Knobs, Row, Setting};
use crate::scene::limits::{
    GROWTH_FEEDBACK_LIMIT, GROWTH_FEEDBACK_WARN_FRACTION, MAX_NETWORK_TOLERANCE, MAX_STERIC_DT,
    MIN_STERIC_CONTACT_ITERATIONS,
};

/// Settings for quick exploration: the network observables are within the study's noise of
/// the reference, thermal bending variances are 30% low for 1 µm filaments (mode 2), the
/// AFM lid reads K·v·dt = 1 pN·(v/1 µm/s) above its target.
pub const QUICK: Knobs = Knobs {
    dt: 1e-3,
    segmentation: 0.05,
    tolerance: 1e-4,
    contact_iterations: 8,
};

/// Settings for publication figures of network observables: half the default dt (the
/// network reference of the study), default segmentation and solver. Studies of thermal
/// bending fluctuations need dt ≤ 1e-4 s (mode-2 variance of a 1 µm filament 2.9 ± 1.4% low;
/// the loss is λ·dt/2 for a mode relaxing at rate λ, 3.6% predicted).
pub const PUBLICATION: Knobs = Knobs {
    dt: 2.5e-4,
    segmentation: 0.03,
    tolerance: 1e-6,
    contact_iterations: 16,
};

fn knobs_line(k: &Knobs) -> String {
    format!(
        "`run.dt = {:e}`, `filament.segmentation = {}`, `solver.tolerance = {:e}`, \
         `solver.contact_iterations = {}`",
        k.dt, k.segmentation, k.tolerance, k.contact_iterations
    )
}

/// "error ± SE" (in %) of `observable` at `setting` = `value` in this study's rows, or "not
/// measured" when the run did not cover it.
fn measured(rows: &[Row], observable: &str, setting: Setting, value: f64) -> String {
    rows.iter()
        .find(|r| r.observable == observable && r.setting == setting && r.value == value && r.ok())
        .map_or("not measured in this run".into(), |r| {
            if r.stderr == 0.0 {
                format!("{:+.1}%, deterministic", 100.0 * r.error)
            } else {
                let d = super::report::percent_decimals(r.stderr);
                format!("{:+.d$} ± {:.d$}%", 100.0 * r.error, 100.0 * r.stderr)
            }
        })
}

/// The recommended settings section of ACCURACY.md, quoting this study's measurements.
pub fn recommendations_markdown(rows: &[Row]) -> String {
    let m = |o: &str, dt: f64| measured(rows, o, Setting::Dt, dt);
    let finest = rows
        .iter()
        .filter(|r| r.observable == "stall_force_thermal" && r.setting == Setting::Dt)
        .map(|r| r.value)
        .fold(f64::INFINITY, f64::min);
    format!(
        "* **Quick exploration**: {}. Network observables stay within the study's noise of the \
         converged reference (velocity at 64 Pa at this dt, relative to v0: {}); thermal bending variances \
         are low by λ·dt/2 per mode (mode 2 of a 1 µm filament: {}); the AFM reads the lid force \
         K·v·dt (1 pN at 1 µm/s) above its target while the tips feel the target exactly \
         (lid force at 2 pN: {}).\n\
         * **Publication figures** (network velocity and density): {}. For thermal bending \
         fluctuations use dt ≤ 1e-4 s (mode 2 of a 1 µm filament: {} at 1e-4 s). Thermal \
         stall against a stiff wall, at any dt: the load on the plus end is {} of f_s at the \
         default 5e-4 s and {} at dt = {finest:e} s (the growth law averages the load over one \
         monomer time, engine::growth::load_memory); the wall force exceeds it by the tip's \
         thermal tilt, which the implicit step damps at large dt: {} of its dt → 0 limit \
         f_s/⟨cos θ⟩ at 5e-4 s, {} at {finest:e} s.\n",
        knobs_line(&QUICK),
        m("network_velocity_64Pa", QUICK.dt),
        m("bending_mode2_variance", QUICK.dt),
        m("lid_force", QUICK.dt),
        knobs_line(&PUBLICATION),
        m("bending_mode2_variance", 1e-4),
        m("stall_load_thermal", 5e-4),
        m("stall_load_thermal", finest),
        m("stall_force_thermal", 5e-4),
        m("stall_force_thermal", finest),
    )
}

/// The limits section of ACCURACY.md.
pub fn limits_markdown() -> String {
    format!(
        "* **Growth–force feedback** (hard): K·dt·v0/f0 < {GROWTH_FEEDBACK_LIMIT} for every stiff \
         obstacle K a plus end can press (walls, steric contacts); `check` warns from \
         {GROWTH_FEEDBACK_WARN_FRACTION} of it. Measured: the AFM ratchet at 0.25 pN is exact at \
         K·dt·|v'(F)| = 1.28 and 47% off at 2.57. With f0 = ∞ (the paper's reference) there is \
         no feedback.\n\
         * **Steric networks**: dt ≤ {MAX_STERIC_DT:e} s (beyond it the network's velocity and \
         density leave the reference by several standard errors), \
         `solver.contact_iterations` ≥ {MIN_STERIC_CONTACT_ITERATIONS} (from the dense network \
         of validation/network.rs: 87% of steps unsettled at 4 iterations, and filaments pass \
         through; the study's small network does not resolve it), `solver.tolerance` ≤ \
         {MAX_NETWORK_TOLERANCE:e} (the loosest tested; no effect above noise).\n\
         * Apart from the growth–force feedback, free and clamped filaments, walls and the AFM \
         ran at every dt tested (to 5e-3 s) and every segmentation down to 0.01 µm: the implicit \
         step damps what it cannot resolve (bending variance kept: 1/(1 + λ·dt/2) per mode) \
         instead of diverging.\n"
    )
}
