//! The numerical AFM (supplement Sec. I.A.1): an integral controller on the lid height.
//!
//! Each step σ_top = Σ_{z_i > z_top} K·(z_i − z_top)/S is measured at the end of the step (after
//! the mechanics and the plus-end growth) and the lid moves by δz = (σ_top − σ0)·S/(α·K),
//! clipped to |δz| ≤ δz_max, never below l_eq. With a load path of stiffness K_path the error
//! shrinks by (1 − g) per step, g = K_path/(α·K): monotone for g < 1, oscillating for
//! 1 < g < 2, unstable beyond (bounded only by δz_max).
//!
//! Measuring after growth makes the lid follow what the plus ends added in the step: for a lid
//! rising at v the mean measured σ_top exceeds σ0 by α·K·v·dt/S (the integral controller's
//! lag, exact identity), but the load the tips feel during the next step's mechanics is
//! σ0·S + (α − 1)·K·v·dt, i.e. exactly σ0·S at α = 1. Measured before growth, every tip
//! touching the lid would feel an extra α·K·v·dt (0.36 pN for a free filament at the reference
//! K and dt).

/// Controller settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidControl {
    /// σ0 (Pa).
    pub target_stress: f64,
    /// α.
    pub attenuation: f64,
    /// δz_max (µm).
    pub max_step: f64,
    /// l_eq (µm).
    pub floor: f64,
    /// S (µm²).
    pub area: f64,
    /// K_confine (pN/µm).
    pub stiffness: f64,
}

impl LidControl {
    /// New lid height after measuring `lid_stress` (Pa) with the lid at `height` (µm).
    pub fn next_height(&self, height: f64, lid_stress: f64) -> f64 {
        let dz =
            (lid_stress - self.target_stress) * self.area / (self.attenuation * self.stiffness);
        let dz = dz.clamp(-self.max_step, self.max_step);
        (height + dz).max(self.floor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moves_towards_target_clipped_and_floored() {
        let c = LidControl {
            target_stress: 100.0,
            attenuation: 1.0,
            max_step: 0.002,
            floor: 0.1,
            area: 1.0,
            stiffness: 1000.0,
        };
        assert!((c.next_height(1.0, 101.0) - 1.001).abs() < 1e-15);
        assert_eq!(c.next_height(1.0, 1e6), 1.002);
        assert_eq!(c.next_height(0.1005, 0.0), 0.1);
    }
}
