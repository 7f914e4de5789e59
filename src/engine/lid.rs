//! The lid: it holds a constant stress σ0 on the network, by one of two laws (`lid.control`).
//!
//! **`afm`**, the numerical AFM of the supplement (Sec. I.A.1): an integral controller on the
//! lid height. Each step σ_top = Σ_{z_i > z_top} K·(z_i − z_top)/S is measured at the end of
//! the step (after the mechanics and the plus-end growth) and the lid moves by
//! δz = (σ_top − σ0)·S/(α·K), clipped to |δz| ≤ δz_max, never below l_eq. With a load path of
//! stiffness K_path the error shrinks by (1 − g) per step, g = K_path/(α·K): monotone for
//! g < 1, oscillating for 1 < g < 2, unstable beyond (bounded only by δz_max). A network
//! touches the lid with many vertices at once, K_path ≈ n·K, so at α = 1 the law runs
//! bang-bang between the clips and the mean load exceeds σ0.
//!
//! Measuring after growth makes the lid follow what the plus ends added in the step: for a lid
//! rising at v the mean measured σ_top exceeds σ0 by α·K·v·dt/S (the integral controller's
//! lag, exact identity), but the load the tips feel during the next step's mechanics is
//! σ0·S + (α − 1)·K·v·dt, i.e. exactly σ0·S at α = 1.
//!
//! **`force`**, a rigid lid of drag ζ loaded by σ0·S: ζ·dz/dt = F(z) − σ0·S, with
//! F(z) = Σ_i K·(z_i − z)₊ the wall force of the vertices on it. After the mechanics and the
//! growth of a step, its new height z′ solves the backward-Euler equation
//! ζ·(z′ − z)/dt = F(z′) − σ0·S exactly (F is piecewise linear and decreasing, the root is
//! unique), never below l_eq and without a clip. The lid is implicit in its own stiffness n·K
//! (however many vertices touch it), so it cannot chatter; the network's step sees it at the
//! start-of-step height (a staggered scheme, each part implicit in its own variables, which
//! only lowers the energy). After each lid step F = σ0·S + ζ·(z′ − z)/dt, so a lid rising at v
//! holds σ0 + ζ·v/S on the network, plus the n·K·v·dt/S that the next step's growth adds
//! before its mechanics (below 0.3 % at the reference scene). With the default ζ = 0.01
//! pN·s/µm, ζ·v/S is below 0.2 % of σ0 for v ≤ 1 µm/s at σ0 ≥ 6.4 Pa (S = 0.785 µm²).
//!
//! `afm` is the paper's method and the one to reproduce its runs step by step; `force` is the
//! one that holds σ0, the right choice wherever the load itself is the measurement (force–
//! velocity curves, stall).

use crate::scene::LidMode;

/// Lid settings of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidControl {
    /// σ0 (Pa).
    pub target_stress: f64,
    /// Which law moves the lid.
    pub mode: LidMode,
    /// `afm`: α.
    pub attenuation: f64,
    /// `afm`: δz_max (µm).
    pub max_step: f64,
    /// `force`: ζ (pN·s/µm).
    pub drag: f64,
    /// l_eq (µm).
    pub floor: f64,
    /// S (µm²).
    pub area: f64,
    /// K_confine (pN/µm).
    pub stiffness: f64,
}

/// Where one lid step took the lid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidMove {
    /// New height (µm).
    pub height: f64,
    /// `afm`: the move was cut to δz_max.
    pub clipped: bool,
    /// The lid sits at its floor l_eq.
    pub floored: bool,
}

impl LidControl {
    /// `afm`: the new lid height after measuring `lid_stress` (Pa) with the lid at `height`
    /// (µm).
    pub fn afm_move(&self, height: f64, lid_stress: f64) -> LidMove {
        let dz =
            (lid_stress - self.target_stress) * self.area / (self.attenuation * self.stiffness);
        let clipped = dz.abs() > self.max_step;
        let next = (height + dz.clamp(-self.max_step, self.max_step)).max(self.floor);
        LidMove {
            height: next,
            clipped,
            floored: next == self.floor,
        }
    }

    /// `force`: the new lid height after a step of `dt` (s) from `height` (µm), with the
    /// vertices at heights `z` (µm). `above` is scratch.
    pub fn force_move(
        &self,
        height: f64,
        dt: f64,
        z: impl Iterator<Item = f64>,
        above: &mut Vec<f64>,
    ) -> LidMove {
        let (k, load, mobility) = (
            self.stiffness,
            self.target_stress * self.area,
            self.drag / dt,
        );
        // F(z′) ≤ K·Σ(z_i − z′)₊ over the vertices above z′; the root is at least the lower of
        // `height` and the point where the free lid would fall in one step, and no vertex below
        // both (or below the floor) can touch it there
        let fall = height - load / mobility;
        let lowest = fall.min(height).max(self.floor);
        above.clear();
        above.extend(z.filter(|&z| z > lowest));
        above.sort_unstable_by(|a, b| b.total_cmp(a));
        // with the j highest vertices touching: ζ/dt·(z′ − z) = K·Σ_{i<j}(z_i − z′) − σ0·S
        let mut sum = 0.0;
        let mut root = fall;
        for (j, &zj) in above.iter().enumerate() {
            if root >= zj {
                break;
            }
            sum += zj;
            let n = (j + 1) as f64;
            root = (k * sum - load + mobility * height) / (n * k + mobility);
        }
        let next = root.max(self.floor);
        LidMove {
            height: next,
            clipped: false,
            floored: next == self.floor,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn control(mode: LidMode) -> LidControl {
        LidControl {
            target_stress: 100.0,
            mode,
            attenuation: 1.0,
            max_step: 0.002,
            drag: 0.01,
            floor: 0.1,
            area: 1.0,
            stiffness: 1000.0,
        }
    }

    #[test]
    fn afm_moves_towards_target_clipped_and_floored() {
        let c = control(LidMode::Afm);
        let m = c.afm_move(1.0, 101.0);
        assert!((m.height - 1.001).abs() < 1e-15 && !m.clipped && !m.floored);
        let m = c.afm_move(1.0, 1e6);
        assert!(m.height == 1.002 && m.clipped);
        assert!(c.afm_move(0.1005, 0.0).floored);
    }

    /// The force lid's new height balances the wall force against the load and its drag:
    /// ζ/dt·(z′ − z) = K·Σ(z_i − z′)₊ − σ0·S, whichever vertices end up touching.
    #[test]
    fn force_lid_solves_its_backward_euler_step() {
        let c = control(LidMode::Force);
        let dt = 5e-4;
        let residual = |z0: f64, zs: &[f64], z: f64| {
            let f: f64 = zs.iter().map(|&x| c.stiffness * (x - z).max(0.0)).sum();
            f - c.target_stress * c.area - c.drag / dt * (z - z0)
        };
        let mut scratch = Vec::new();
        let cases: [(f64, &[f64]); 4] = [
            // pushed up by several vertices
            (1.0, &[1.2, 1.15, 1.05, 0.9]),
            // one vertex barely touching: the lid sinks onto the rest
            (1.0, &[1.0001, 0.99, 0.98, 0.5]),
            // nothing near: the lid falls at σ0·S/ζ
            (1.0, &[0.2]),
            // many equal heights
            (0.5, &[0.6; 50]),
        ];
        for (z0, zs) in cases {
            let m = c.force_move(z0, dt, zs.iter().copied(), &mut scratch);
            let r = residual(z0, zs, m.height);
            assert!(
                r.abs() < 1e-9 * c.target_stress,
                "{z0} {zs:?}: {m:?} r = {r}"
            );
            assert!(!m.clipped && !m.floored);
        }
        // a lid that would fall through the floor stops on it
        let m = c.force_move(0.1001, dt, [0.05].into_iter(), &mut scratch);
        assert!(m.floored && m.height == c.floor);
    }
}
