//! The limits of the method that `actinet check` warns about ([`super::stability`]),
//! measured by the speed–accuracy study (`actinet accuracy`, src/accuracy) and printed in its
//! ACCURACY.md from here: one place for both, so the document and the check cannot disagree.

/// The explicit growth law contracts a plus end's load error by 1 − K·dt·|v'(F)| per step,
/// |v'(F)| = v0·e^(−F/f0)/f0: the feedback diverges once K·dt·v0/f0 passes this value (worst
/// case F = 0). Measured: the AFM ratchet at 0.25 pN is exact (1e-14) at K·dt·|v'| = 1.28
/// (dt = 2.5e-3 s) and 47% off at 2.57 (dt = 5e-3 s). With kT > 0 the growth law's load is
/// averaged over τ = a/v0 (engine::growth::load_memory), which only raises the limit,
/// to (4 − 2w)/w with w = 1 − e^(−dt/τ): this one stays on the safe side.
pub const GROWTH_FEEDBACK_LIMIT: f64 = 2.0;

/// `actinet check` also warns when dt is above this fraction of the growth-feedback limit
/// (the stall approach then oscillates).
pub const GROWTH_FEEDBACK_WARN_FRACTION: f64 = 0.5;

/// Largest dt (s) for a scene with steric contacts. Measured on the small network (R = 0.1
/// µm, 0.6 s, 3 seeds, reference dt = 2.5e-4 s): up to 1e-3 s every observable is within two
/// standard errors of the reference (velocity at 64 Pa +0.09 ± 0.17 v0 at 1e-3 s); at 2e-3 s
/// the velocity at 64 Pa is 0.21 ± 0.09 v0 low, at 5e-3 s 0.35 ± 0.06 v0 low and the density
/// at 1273 Pa 51 ± 9% low (study of the current solver; the first, slower one gave 0.47 ± 0.19,
/// 0.53 ± 0.10 and 41 ± 13%).
pub const MAX_STERIC_DT: f64 = 1e-3;

/// Fewest `solver.contact_iterations` for a scene with steric contacts: with fewer, contact
/// sets are still changing after the last solve in most steps of a dense network
/// (validation/network.rs: 87% of steps at 4, < 0.5% at 16), and the contacts missed let
/// filaments pass through each other. Not from the study's observables: on its small network
/// 1 and 4 iterations are within noise of 16.
pub const MIN_STERIC_CONTACT_ITERATIONS: u32 = 8;

/// Loosest `solver.tolerance` the study tested on the network without a measurable effect.
pub const MAX_NETWORK_TOLERANCE: f64 = 1e-2;
