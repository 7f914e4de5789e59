//! Stall against a stiff fixed wall **with thermal noise** (REFERENCE.md §2a test 2 with
//! kT > 0; the contact-convergence case of the speed–accuracy study). A clamped vertical
//! filament grows into the fixed lid of a closed piston (no `[lid]` section) until it stalls;
//! the mean wall force must tend to f_s = f0·ln(v0/v_dep) = 3.868 pN and must not depend on dt.
//! The C++ engine fails this (16.5 pN at dt = 5e-4 s, 7.2 pN at 1e-4 s, DESIGN.md), because it
//! switches contacts explicitly from start-of-step positions; here the wall contact is implicit,
//! chosen from the end-of-step positions, and the growth law uses the force at those positions.
//!
//! Statistics: the mean of σ_top·S over 2–8 s (after the approach) with a batch-means standard
//! error (20 batches). Besides the statistical error, the thermal fluctuation of the tip force
//! biases the stall mean upward (⟨e^(−f/f0)⟩ = v_dep/v0 gives ⟨f⟩ ≈ f_s + σ_f²/(2 f0), with σ_f
//! the r.m.s. tip force, damped by the implicit step), which is below 0.2 pN at these dt. The
//! assertion is |⟨F⟩ − f_s| < 5% of f_s at each dt, and the two dt agree within 3% of f_s.

use actinet::accuracy::single::stall_force_with_noise as study_stall;
use actinet::accuracy::study::Knobs;

/// Mean wall force over 2–8 s and its batch-means standard error (pN): the scene and estimator
/// of the speed–accuracy study (`actinet::accuracy::single`), seed 3, default solver settings.
fn stall_force_with_noise(dt: f64) -> (f64, f64) {
    let knobs = Knobs {
        dt,
        ..Knobs::DEFAULT
    };
    let (mean, se, _) = study_stall(&knobs, 3, 2.0, 8.0).expect("numerics");
    (mean, se)
}

#[test]
fn thermal_stall_force_tends_to_fs_and_does_not_depend_on_dt() {
    let fs = 1.68 * 10f64.ln();
    let mut means = Vec::new();
    for dt in [5e-4, 1e-4] {
        let (mean, se) = stall_force_with_noise(dt);
        println!("dt = {dt}: stall force {mean:.4} ± {se:.4} pN (f_s = {fs:.4})");
        assert!(
            se < 0.05,
            "dt = {dt}: standard error {se} pN too large for the test"
        );
        assert!(
            (mean - fs).abs() < 0.05 * fs,
            "dt = {dt}: stall force {mean} pN vs f_s = {fs}"
        );
        means.push(mean);
    }
    assert!(
        (means[0] - means[1]).abs() < 0.03 * fs,
        "stall force depends on dt: {means:?}"
    );
}
