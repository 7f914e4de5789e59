//! Inextensibility of segments. The implicit solve uses a stiff axial penalty
//! E = k_a/2·Σ(|d_j| − b)², whose stiffness k_a·t tᵀ (the Gauss–Newton part, always positive
//! semi-definite) keeps the linearised step tangent to the constraints; after the solve
//! [`crate::physics::constraints::restore_lengths`] puts every segment back at length b
//! exactly. With k_a → ∞ this is the projected (constrained) step of Cytosim.

use crate::solver::BandedSpd;
use nalgebra::Vector3;

/// Penalty energy (pN·µm).
pub fn energy(pos: &[Vector3<f64>], b: f64, k: f64) -> f64 {
    pos.windows(2)
        .map(|w| {
            let e = (w[1] - w[0]).norm() - b;
            0.5 * k * e * e
        })
        .sum()
}

/// Adds the penalty forces −∂E/∂x (pN).
pub fn add_forces(pos: &[Vector3<f64>], b: f64, k: f64, forces: &mut [Vector3<f64>]) {
    for j in 0..pos.len().saturating_sub(1) {
        let d = pos[j + 1] - pos[j];
        let len = d.norm();
        if len == 0.0 {
            continue;
        }
        let f = d * (k * (len - b) / len);
        forces[j] += f;
        forces[j + 1] -= f;
    }
}

/// Adds k·t tᵀ coupling the two vertices of every segment.
pub fn add_stiffness(pos: &[Vector3<f64>], k: f64, m: &mut BandedSpd) {
    for j in 0..pos.len().saturating_sub(1) {
        let d = pos[j + 1] - pos[j];
        let len = d.norm();
        if len == 0.0 {
            continue;
        }
        let t = d / len;
        for a in 0..3 {
            for c in 0..3 {
                let v = k * t[a] * t[c];
                // diagonal blocks (j, j) and (j+1, j+1): lower triangle only within a block
                if c <= a {
                    m.add(3 * j + a, 3 * j + c, v);
                    m.add(3 * (j + 1) + a, 3 * (j + 1) + c, v);
                }
                // off-diagonal block (j+1, j)
                m.add(3 * (j + 1) + a, 3 * j + c, -v);
            }
        }
    }
}
