//! Preconditioned conjugate gradient for the symmetric positive-definite system of the implicit
//! step. Dot products are summed serially in index order, so the iterates are a pure function of
//! the inputs (no dependence on threads).

/// Stopping rule of [`solve`].
#[derive(Debug, Clone, Copy)]
pub struct CgParams {
    /// Stop when ‖r‖₂ ≤ `tolerance`·‖b‖₂.
    pub tolerance: f64,
    /// Give up after this many iterations.
    pub max_iterations: u32,
}

/// What a solve achieved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CgInfo {
    /// Iterations performed (matrix–vector products beyond the initial residual).
    pub iterations: u32,
    /// Final ‖r‖₂/‖b‖₂.
    pub relative_residual: f64,
    /// Whether the tolerance was reached.
    pub converged: bool,
}

/// Scratch vectors of the iteration, reused from step to step.
#[derive(Debug, Clone, Default)]
pub struct CgWorkspace {
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Solves A·x = b from the initial guess in `x`. `apply(v, out)` computes out = A·v and
/// `precondition(r, out)` computes out = M⁻¹·r for an SPD approximation M of A.
pub fn solve(
    params: CgParams,
    b: &[f64],
    x: &mut [f64],
    ws: &mut CgWorkspace,
    apply: impl FnMut(&[f64], &mut [f64]),
    precondition: impl FnMut(&[f64], &mut [f64]),
) -> CgInfo {
    solve_until(params, b, x, ws, apply, precondition, |_| false)
}

/// [`solve`] that also stops as soon as `good_enough(r)` holds for the residual r = b − A·x
/// (an absolute criterion in the problem's own units, tested after each iteration).
pub fn solve_until(
    params: CgParams,
    b: &[f64],
    x: &mut [f64],
    ws: &mut CgWorkspace,
    apply: impl FnMut(&[f64], &mut [f64]),
    precondition: impl FnMut(&[f64], &mut [f64]),
    good_enough: impl Fn(&[f64]) -> bool,
) -> CgInfo {
    let bnorm = dot(b, b).sqrt();
    let measure = |r: &[f64]| {
        let rel = if bnorm == 0.0 {
            0.0
        } else {
            dot(r, r).sqrt() / bnorm
        };
        (rel, rel <= params.tolerance || good_enough(r))
    };
    solve_measured(
        params.max_iterations,
        b,
        x,
        ws,
        apply,
        precondition,
        measure,
    )
}

/// Conjugate gradient with a caller's stopping rule: `measure(r)` returns the residual to
/// report (any scale) and whether r = b − A·x is good enough. Used when the residual that
/// matters is not that of the system being iterated (a Schur complement's, for instance).
/// A zero right-hand side returns x = 0 at once.
pub fn solve_measured(
    max_iterations: u32,
    b: &[f64],
    x: &mut [f64],
    ws: &mut CgWorkspace,
    mut apply: impl FnMut(&[f64], &mut [f64]),
    mut precondition: impl FnMut(&[f64], &mut [f64]),
    mut measure: impl FnMut(&[f64]) -> (f64, bool),
) -> CgInfo {
    let n = b.len();
    for v in [&mut ws.r, &mut ws.z, &mut ws.p, &mut ws.q] {
        v.clear();
        v.resize(n, 0.0);
    }
    if b.iter().all(|&v| v == 0.0) {
        x.fill(0.0);
        return CgInfo {
            iterations: 0,
            relative_residual: 0.0,
            converged: true,
        };
    }
    apply(x, &mut ws.q);
    for i in 0..n {
        ws.r[i] = b[i] - ws.q[i];
    }
    let (mut rel, done) = measure(&ws.r);
    if done {
        return CgInfo {
            iterations: 0,
            relative_residual: rel,
            converged: true,
        };
    }
    precondition(&ws.r, &mut ws.z);
    ws.p.copy_from_slice(&ws.z);
    let mut rz = dot(&ws.r, &ws.z);
    for it in 1..=max_iterations {
        apply(&ws.p, &mut ws.q);
        let pq = dot(&ws.p, &ws.q);
        if !(pq > 0.0) {
            return CgInfo {
                iterations: it,
                relative_residual: rel,
                converged: false,
            };
        }
        let alpha = rz / pq;
        for i in 0..n {
            x[i] += alpha * ws.p[i];
            ws.r[i] -= alpha * ws.q[i];
        }
        let (r, done) = measure(&ws.r);
        rel = r;
        if done {
            return CgInfo {
                iterations: it,
                relative_residual: rel,
                converged: true,
            };
        }
        precondition(&ws.r, &mut ws.z);
        let rz_new = dot(&ws.r, &ws.z);
        let beta = rz_new / rz;
        rz = rz_new;
        for i in 0..n {
            ws.p[i] = ws.z[i] + beta * ws.p[i];
        }
    }
    CgInfo {
        iterations: max_iterations,
        relative_residual: rel,
        converged: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The absolute stop ends the iteration early, at a residual that meets it, and never
    /// later than the relative tolerance alone.
    #[test]
    fn absolute_criterion_stops_early_and_is_met() {
        let n = 80;
        let apply = |v: &[f64], out: &mut [f64]| {
            for i in 0..n {
                out[i] = 2.01 * v[i]
                    - if i > 0 { v[i - 1] } else { 0.0 }
                    - if i + 1 < n { v[i + 1] } else { 0.0 };
            }
        };
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).sin()).collect();
        let params = CgParams {
            tolerance: 1e-12,
            max_iterations: 500,
        };
        let mut ws = CgWorkspace::default();
        let mut x = vec![0.0; n];
        let strict = solve(params, &b, &mut x, &mut ws, apply, |r, z| {
            z.copy_from_slice(r)
        });
        let bound = 1e-3;
        let mut y = vec![0.0; n];
        let loose = solve_until(
            params,
            &b,
            &mut y,
            &mut ws,
            apply,
            |r, z| z.copy_from_slice(r),
            |r| r.iter().all(|v| v.abs() <= bound),
        );
        assert!(strict.converged && loose.converged);
        assert!(
            loose.iterations < strict.iterations,
            "{loose:?} vs {strict:?}"
        );
        let mut ay = vec![0.0; n];
        apply(&y, &mut ay);
        let worst = (0..n).map(|i| (ay[i] - b[i]).abs()).fold(0.0, f64::max);
        assert!(worst <= bound * (1.0 + 1e-9), "max residual {worst}");
    }

    #[test]
    fn solves_a_laplacian() {
        let n = 50;
        let apply = |v: &[f64], out: &mut [f64]| {
            for i in 0..n {
                let mut s = 2.1 * v[i];
                if i > 0 {
                    s -= v[i - 1];
                }
                if i + 1 < n {
                    s -= v[i + 1];
                }
                out[i] = s;
            }
        };
        let b: Vec<f64> = (0..n).map(|i| (i as f64).cos()).collect();
        let mut x = vec![0.0; n];
        let mut ws = CgWorkspace::default();
        let info = solve(
            CgParams {
                tolerance: 1e-12,
                max_iterations: 200,
            },
            &b,
            &mut x,
            &mut ws,
            apply,
            |r, z| z.copy_from_slice(r),
        );
        assert!(info.converged);
        let mut ax = vec![0.0; n];
        apply(&x, &mut ax);
        for i in 0..n {
            assert!((ax[i] - b[i]).abs() < 1e-10);
        }
    }
}
