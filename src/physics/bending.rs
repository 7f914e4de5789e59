//! Bending elasticity. With equal segments b the discrete energy
//! E = κ/(2b³)·Σ|x_{i−1} − 2x_i + x_{i+1}|² equals (κ/b)·Σ(1 − cos θ_i), the discretisation of
//! κ/2·∫C² ds; it is quadratic in the positions, so its stiffness is constant (Cytosim's
//! (1, −4, 6, −4, 1) stencil).

use crate::solver::BandedSpd;
use nalgebra::Vector3;

/// Bending energy (pN·µm) of a chain with segment length `b` (µm) and rigidity `kappa`
/// (pN·µm²).
pub fn energy(pos: &[Vector3<f64>], b: f64, kappa: f64) -> f64 {
    let c = kappa / (b * b * b);
    pos.windows(3)
        .map(|w| (w[0] - 2.0 * w[1] + w[2]).norm_squared())
        .sum::<f64>()
        * 0.5
        * c
}

/// Adds the bending forces −∂E/∂x (pN) to `forces`.
pub fn add_forces(pos: &[Vector3<f64>], b: f64, kappa: f64, forces: &mut [Vector3<f64>]) {
    let c = kappa / (b * b * b);
    for i in 1..pos.len().saturating_sub(1) {
        let s = (pos[i - 1] - 2.0 * pos[i] + pos[i + 1]) * c;
        forces[i - 1] -= s;
        forces[i] += 2.0 * s;
        forces[i + 1] -= s;
    }
}

/// Adds the bending stiffness ∂²E/∂x² to the filament block (coordinates interleaved, vertex
/// i at rows 3i..3i+3).
pub fn add_stiffness(n: usize, b: f64, kappa: f64, m: &mut BandedSpd) {
    let c = kappa / (b * b * b);
    const W: [f64; 3] = [1.0, -2.0, 1.0];
    for i in 1..n.saturating_sub(1) {
        for (a, wa) in W.iter().enumerate() {
            for (bb, wb) in W.iter().enumerate().take(a + 1) {
                let v = c * wa * wb;
                let (va, vb) = (i - 1 + a, i - 1 + bb);
                for k in 0..3 {
                    m.add(3 * va + k, 3 * vb + k, v);
                }
            }
        }
    }
}
