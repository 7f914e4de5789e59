//! The limits of the method measured by the speed–accuracy study (ACCURACY.md), used by
//! `actinet check` (engine::stability) for its warnings and printed in ACCURACY.md. One place
//! for both, so the document and the check cannot disagree.

/// The explicit growth law contracts a plus end's load error by 1 − K·dt·|v'(F)| per step,
/// |v'(F)| = v0·e^(−F/f0)/f0: the feedback diverges once K·dt·v0/f0 passes this value (worst
/// case F = 0). Measured: the AFM ratchet at 0.25 pN is exact (1e-14) at K·dt·|v'| = 1.28
/// (dt = 2.5e-3 s) and 47% off at 2.57 (dt = 5e-3 s).
pub const GROWTH_FEEDBACK_LIMIT: f64 = 2.0;

/// `actinet check` also warns when dt is above this fraction of the growth-feedback limit
/// (the stall approach then oscillates).
pub const GROWTH_FEEDBACK_WARN_FRACTION: f64 = 0.5;

/// The recommended settings section of ACCURACY.md.
pub fn recommendations_markdown() -> String {
    String::from("(to be measured)\n")
}

/// The limits section of ACCURACY.md.
pub fn limits_markdown() -> String {
    String::from("(to be measured)\n")
}
