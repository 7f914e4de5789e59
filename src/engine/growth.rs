//! Plus-end growth: the length changes by v(f)·dt, the chain is extended along its last segment
//! (or cut back along itself) and resampled at equal spacing, adding or removing a vertex when
//! the spacing leaves [2/3, 4/3] of the target segmentation. The minus end does not move; a
//! clamped filament keeps its first segment along the clamp direction.
//!
//! The load in the law v = v0·e^(−f/f0) − v_dep is the plus-end load averaged over the time of
//! one monomer addition ([`averaged_load`]), not the instantaneous force of the step.

use crate::model::filament::vertices_for;
use nalgebra::Vector3;

/// Shortest filament kept (µm): a filament that shrinks below this is removed.
pub const MIN_LENGTH: f64 = 1e-3;

/// Ratchet step a (µm): the length one monomer adds in the growth model, "half a G-actin"
/// (docs/model.md §3: f0 = kT/a = 1.68 pN at kT = 0.0042 pN·µm).
pub const RATCHET_STEP: f64 = 0.0025;

/// Memory τ (s) of the load the growth law sees: the time a/v0 a free plus end takes to add
/// one monomer ([`RATCHET_STEP`]; 2.5 ms at v0 = 1 µm/s, 1/k₊ of docs/model.md §4a). 0 (the
/// instantaneous load) when kT = 0 (nothing to average), f0 = ∞ (the law ignores the load)
/// or v0 = 0.
///
/// Why: the ratchet law is itself a thermal average. With f0 = kT/a, e^(−f/f0) is the fraction
/// of time the thermally fluctuating gap at the tip is open by a under a mean load f (the
/// Brownian ratchet), so its f is the load averaged over the tip's fast fluctuations. Fed the
/// instantaneous force of each step, the simulation averages the exponential a second time over
/// the fluctuations it resolves: at stall ⟨e^(−f/f0)⟩ = v_dep/v0 then holds the mean load above
/// f_s = f0·ln(v0/v_dep) by about var(f)/(2·f0) (Jensen), and the finer dt resolves more of the
/// tip's fluctuations, the larger the bias. Against a 1000 pN/µm wall (r.m.s. tip force 0.43 pN,
/// correlation time ~30 µs) the mean stall load was +0.04% of f_s at dt = 5e-4 s, +1.6% at
/// 1e-5 s and +1.9% at 2.5e-6 s. Averaged over τ ≫ 30 µs the variance the law sees falls by
/// ~30 µs/τ and the mean load is f_s within 2e-4 at every dt from 5e-3 to 2.5e-6 s
/// (ACCURACY.md, `stall` family; τ/10 leaves +0.2% at 1e-5 s, 10·τ the same as τ), while loads
/// that change slower than τ (the approach to a wall, a moving lid) are followed.
///
/// τ uses the model's step a, not kT/f0: the two agree at the reference f0, but a scene's f0
/// may be phenomenological (the stall-force scans of `actinet figure fig4` go down to
/// f_s = 0.02 pN, where kT/f0 would be 0.48 µm and τ half a second); a/v0 keeps the memory at
/// the time of one monomer, the time over which a plus end can grow by a at most.
///
/// Rejected by measurement: a rate from the work of adding a against the contact,
/// v0·e^(−ΔE/kT) with ΔE = a·f + K·a²/2, which has the thermodynamic stall only when the length
/// itself fluctuates thermally (discrete monomers); with deterministic growth the K·a²/2 term
/// shifts the stall load by −K·a/2 (2.62 pN, −32%, against a 1000 pN/µm wall). Averaging over
/// the step alone tends to the instantaneous load as dt → 0 and keeps the bias.
pub fn load_memory(kt: f64, f0: f64, v0: f64) -> f64 {
    if kt > 0.0 && f0.is_finite() && v0 > 0.0 {
        RATCHET_STEP / v0
    } else {
        0.0
    }
}

/// The growth law's load (pN) after a step of `dt` (s) at the instantaneous load `load`: the
/// exponential moving average of memory `tau` (s) of the loads of the steps so far, starting
/// from `previous`, exact for a load constant over the step. `tau = 0` returns `load` itself.
/// It keeps the mean of the load; the growth–force feedback it delays stays stable wherever
/// the instantaneous one was (its per-step gain K·dt·|v'(f)| may reach (4 − 2w)/w ≥ 2, with
/// w = 1 − e^(−dt/τ)).
pub fn averaged_load(previous: f64, load: f64, dt: f64, tau: f64) -> f64 {
    if tau == 0.0 {
        return load;
    }
    previous + (load - previous) * -(-dt / tau).exp_m1()
}

/// Vertex count after a length change, with hysteresis around the target segmentation.
pub fn next_vertex_count(current: u32, length: f64, segmentation: f64) -> u32 {
    let b = length / (current - 1) as f64;
    if b > segmentation * 4.0 / 3.0 || (b < segmentation * 2.0 / 3.0 && current > 2) {
        vertices_for(length, segmentation)
    } else {
        current
    }
}

/// Writes into `out` the `new_count` vertices of the chain `old` (contour length `old_length`)
/// changed to contour length `new_length`, at equal arc-length spacing.
pub fn resample(
    old: &[Vector3<f64>],
    old_length: f64,
    new_length: f64,
    new_count: u32,
    anchor: Option<Vector3<f64>>,
    out: &mut Vec<Vector3<f64>>,
) {
    let n = old.len();
    let b = old_length / (n - 1) as f64;
    let tip_dir = {
        let d = old[n - 1] - old[n - 2];
        let l = d.norm();
        if l > 0.0 {
            d / l
        } else {
            Vector3::z()
        }
    };
    let m = new_count as usize;
    let spacing = new_length / (m - 1) as f64;
    let start = out.len();
    // point at arc length s along the old chain (segment length b), extended past the tip
    let at = |s: f64| -> Vector3<f64> {
        if s >= old_length {
            return old[n - 1] + tip_dir * (s - old_length);
        }
        let k = ((s / b).floor() as usize).min(n - 2);
        let u = (s - k as f64 * b) / b;
        old[k] + (old[k + 1] - old[k]) * u
    };
    for k in 0..m {
        out.push(at(k as f64 * spacing));
    }
    out[start] = old[0];
    if let Some(u) = anchor {
        out[start + 1] = old[0] + u * spacing;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_chain_grows_straight_with_equal_spacing() {
        let old: Vec<_> = (0..4)
            .map(|i| Vector3::new(0.0, 0.0, 0.03 * i as f64))
            .collect();
        let mut out = Vec::new();
        let n = next_vertex_count(4, 0.13, 0.03);
        assert_eq!(n, 5);
        resample(&old, 0.09, 0.13, n, None, &mut out);
        assert_eq!(out.len(), 5);
        for (k, p) in out.iter().enumerate() {
            assert!((p.z - 0.13 / 4.0 * k as f64).abs() < 1e-15);
        }
    }

    /// A constant load is approached as 1 − e^(−t/τ) whatever dt; τ = 0 passes the load through.
    #[test]
    fn averaged_load_relaxes_exponentially_at_any_dt() {
        let tau = load_memory(0.0042, 1.68, 1.0);
        assert!((tau - 2.5e-3).abs() < 1e-15, "{tau}");
        for steps in [1, 10, 1000] {
            let dt = 5e-3 / steps as f64;
            let mut f = 1.0;
            for _ in 0..steps {
                f = averaged_load(f, 3.0, dt, tau);
            }
            let exact = 3.0 - 2.0 * (-2.0f64).exp();
            assert!((f - exact).abs() < 1e-12, "{steps}: {f} vs {exact}");
        }
        assert_eq!(averaged_load(1.0, 0.3, 5e-4, 0.0), 0.3);
        assert_eq!(load_memory(0.0, 1.68, 1.0), 0.0);
        assert_eq!(load_memory(0.0042, f64::INFINITY, 1.0), 0.0);
        assert_eq!(load_memory(0.0042, 1.68, 0.0), 0.0);
        // the reference f0 = kT/a: the same memory as kT/(f0·v0), to the bit
        assert_eq!(load_memory(0.0042, 1.68, 1.0), 0.0042 / 1.68);
        assert_eq!(load_memory(0.0042, 0.0087, 2.0), 1.25e-3);
    }

    #[test]
    fn hysteresis_keeps_count_inside_band() {
        assert_eq!(next_vertex_count(11, 0.3, 0.03), 11);
        assert_eq!(next_vertex_count(11, 0.39, 0.03), 11);
        assert_eq!(next_vertex_count(11, 0.41, 0.03), 15);
        assert_eq!(next_vertex_count(3, 0.02, 0.03), 2);
        assert_eq!(next_vertex_count(2, 0.001, 0.03), 2);
    }
}
