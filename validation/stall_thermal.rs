//! Stall against a stiff fixed wall **with thermal noise** (docs/model.md §4a test 2 with
//! kT > 0; the contact-convergence case of the speed–accuracy study). A clamped vertical
//! filament grows into the fixed lid of a closed piston (no `[lid]` section) until it stalls;
//! the load on its plus end must tend to f_s = f0·ln(v0/v_dep) = 3.868 pN and must not depend
//! on dt. The C++ engine fails this (16.5 pN at dt = 5e-4 s, 7.2 pN at 1e-4 s;
//! docs/method.md §9.1), because it switches contacts explicitly from start-of-step positions; here the wall contact
//! is implicit, chosen from the end-of-step positions, and the growth law uses the load at
//! those positions averaged over the time of one monomer addition (engine::growth::load_memory;
//! with the instantaneous load the stall load rose with the resolved tip fluctuations: +0.4% of
//! f_s at dt = 1e-4 s, +1.2% at 2.5e-5 s, where this test fails).
//!
//! Two observables, both means over 2–8 s (after the approach) with batch-means standard
//! errors (20 batches, seed 3): the load along the plus end F·cos θ (the growth law's input)
//! and the wall force F. The wall force exceeds the load by the thermal tilt θ of the tip:
//! it lies between f_s (tilt damped by the implicit step at large dt) and its dt → 0 limit
//! f_s/⟨cos θ⟩ (`stall_wall_force`, +0.87%), and approaches that limit as dt falls.

use actinet::accuracy::single::{stall_run, stall_wall_force};
use actinet::accuracy::study::Knobs;

#[test]
fn thermal_stall_load_is_fs_at_every_dt_and_the_wall_force_converges() {
    let fs = 1.68 * 10f64.ln();
    let mut wall_errors = Vec::new();
    for dt in [5e-4, 1e-4, 2.5e-5] {
        let knobs = Knobs {
            dt,
            ..Knobs::DEFAULT
        };
        let run = stall_run(&knobs, 3, 2.0, 8.0).expect("numerics");
        let ((load, load_se), (wall, wall_se)) = (run.load, run.wall);
        let limit = stall_wall_force(run.free_length);
        println!(
            "dt = {dt}: load {load:.4} ± {load_se:.4} pN (f_s = {fs:.4}), wall {wall:.4} ± \
             {wall_se:.4} pN (dt → 0 limit {limit:.4})"
        );
        assert!(
            load_se < 1e-3 * fs && wall_se < 1e-3 * fs,
            "dt = {dt}: SE too large"
        );
        // 3 SE (99.7%) plus the bias left by the averaged load, var(f̄)/(2·f0) ≈ 2e-4·f_s
        assert!(
            (load - fs).abs() < 3.0 * load_se + 5e-4 * fs,
            "dt = {dt}: stall load {load} pN vs f_s = {fs}"
        );
        assert!(
            wall > fs - 3.0 * wall_se && wall < limit + 3.0 * wall_se,
            "dt = {dt}: wall force {wall} pN outside [f_s, {limit}]"
        );
        wall_errors.push(limit - wall);
    }
    // the tilt the implicit step damps shrinks with dt (measured 0.73%, 0.46%, 0.21% of the
    // limit, standard errors below 0.01%)
    assert!(
        wall_errors.windows(2).all(|w| w[1] < w[0]),
        "wall force does not converge as dt falls: {wall_errors:?}"
    );
}
