//! Restoring exact segment lengths after the linear solve: Newton iterations on the
//! constraints g_j = |x_{j+1} − x_j| − b = 0, each a minimum-norm correction
//! Δx = −W·Jᵀ(J·W·Jᵀ)⁻¹·g (J·W·Jᵀ is tridiagonal). W = 1 for free vertices, 0 for clamped
//! ones. With equal weights the correction does not move the centre of mass.

use nalgebra::Vector3;

/// Scratch of [`restore_lengths`].
#[derive(Debug, Clone, Default)]
pub struct ConstraintWorkspace {
    t: Vec<Vector3<f64>>,
    g: Vec<f64>,
    diag: Vec<f64>,
    off: Vec<f64>,
}

/// Result of [`restore_lengths`]: the largest |g_j|/b left and the iterations used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Restoration {
    pub max_relative_error: f64,
    pub iterations: u32,
}

/// Moves the vertices of one filament so that every segment has length `b`; the first
/// `fixed` vertices do not move. Stops at relative error `tol` or after `max_iter`.
pub fn restore_lengths(
    pos: &mut [Vector3<f64>],
    b: f64,
    fixed: usize,
    tol: f64,
    max_iter: u32,
    ws: &mut ConstraintWorkspace,
) -> Restoration {
    let m = pos.len().saturating_sub(1);
    let w = |i: usize| if i < fixed { 0.0 } else { 1.0 };
    // segments whose two ends are both fixed carry no constraint row
    let first = fixed.saturating_sub(1);
    let mut err = 0.0;
    for it in 0..=max_iter {
        ws.t.clear();
        ws.g.clear();
        err = 0.0f64;
        for j in 0..m {
            let d = pos[j + 1] - pos[j];
            let len = d.norm();
            ws.t.push(if len > 0.0 { d / len } else { Vector3::z() });
            let g = len - b;
            if j >= first {
                err = err.max(g.abs() / b);
            }
            ws.g.push(g);
        }
        if err <= tol || it == max_iter {
            return Restoration {
                max_relative_error: err,
                iterations: it,
            };
        }
        // tridiagonal J W Jᵀ over rows first..m
        let rows = m - first;
        ws.diag.clear();
        ws.off.clear();
        for r in 0..rows {
            let j = first + r;
            ws.diag.push(w(j) + w(j + 1));
            if r + 1 < rows {
                ws.off.push(-w(j + 1) * ws.t[j].dot(&ws.t[j + 1]));
            }
        }
        // Thomas algorithm on (diag, off), right-hand side g[first..]
        let g = &mut ws.g[first..];
        for r in 1..rows {
            let f = ws.off[r - 1] / ws.diag[r - 1];
            ws.diag[r] -= f * ws.off[r - 1];
            g[r] -= f * g[r - 1];
        }
        g[rows - 1] /= ws.diag[rows - 1];
        for r in (0..rows - 1).rev() {
            g[r] = (g[r] - ws.off[r] * g[r + 1]) / ws.diag[r];
        }
        // Δx_i = −w_i·(λ_{i−1}·t_{i−1} − λ_i·t_i)
        for i in fixed..pos.len() {
            let mut d = Vector3::zeros();
            if i >= 1 && i - 1 >= first {
                d -= ws.t[i - 1] * ws.g[i - 1];
            }
            if i < m && i >= first {
                d += ws.t[i] * ws.g[i];
            }
            pos[i] += d;
        }
    }
    Restoration {
        max_relative_error: err,
        iterations: max_iter,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restores_a_perturbed_chain_and_keeps_its_centre() {
        let b = 0.03;
        let mut pos: Vec<Vector3<f64>> = (0..11)
            .map(|i| {
                let s = i as f64 * b;
                Vector3::new(s, 0.004 * (7.0 * s).sin(), 0.003 * (i % 3) as f64)
            })
            .collect();
        let c0: Vector3<f64> = pos.iter().sum::<Vector3<f64>>() / 11.0;
        let mut ws = ConstraintWorkspace::default();
        let r = restore_lengths(&mut pos, b, 0, 1e-12, 20, &mut ws);
        assert!(r.max_relative_error < 1e-12, "{r:?}");
        let c1: Vector3<f64> = pos.iter().sum::<Vector3<f64>>() / 11.0;
        assert!((c1 - c0).norm() < 1e-15);
    }

    #[test]
    fn clamped_vertices_do_not_move() {
        let b = 0.03;
        let mut pos: Vec<Vector3<f64>> = (0..6)
            .map(|i| Vector3::new(0.001 * (i * i) as f64, 0.0, i as f64 * b * 1.05))
            .collect();
        pos[1] = pos[0] + Vector3::new(0.0, 0.0, b);
        let (p0, p1) = (pos[0], pos[1]);
        let mut ws = ConstraintWorkspace::default();
        let r = restore_lengths(&mut pos, b, 2, 1e-12, 20, &mut ws);
        assert!(r.max_relative_error < 1e-12, "{r:?}");
        assert_eq!(pos[0], p0);
        assert_eq!(pos[1], p1);
    }
}
