//! Plus-end assembly by the Brownian-ratchet law.

/// Net growth speed v = v0·exp(−f/f0) − v_dep (µm/s) under an opposing load `load` ≥ 0 (pN);
/// negative loads count as zero. `f0 = inf` gives the constant speed v0 − v_dep.
#[inline]
pub fn growth_speed(load: f64, v0: f64, v_dep: f64, f0: f64) -> f64 {
    if f0.is_infinite() {
        return v0 - v_dep;
    }
    v0 * libm::exp(-load.max(0.0) / f0) - v_dep
}

/// Stall force f_s = f0·ln(v0/v_dep) (pN).
pub fn stall_force(v0: f64, v_dep: f64, f0: f64) -> f64 {
    f0 * libm::log(v0 / v_dep)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/model.md §4a numbers, f0 = 1.68 pN.
    #[test]
    fn reference_values() {
        for (f, v) in [
            (0.0, 0.9),
            (0.5, 0.643),
            (1.0, 0.451),
            (2.0, 0.204),
            (3.0, 0.0677),
        ] {
            assert!((growth_speed(f, 1.0, 0.1, 1.68) - v).abs() < 6e-4, "{f}");
        }
        let fs = stall_force(1.0, 0.1, 1.68);
        assert!((fs - 3.868).abs() < 1e-3);
        assert!(growth_speed(fs, 1.0, 0.1, 1.68).abs() < 1e-12);
        assert_eq!(growth_speed(100.0, 1.0, 0.1, f64::INFINITY), 0.9);
    }
}
