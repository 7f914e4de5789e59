//! Steric repulsion between filaments: a Hookean contact between two segments whose closest
//! distance d is below 2r, energy K/2·(d − 2r)², acting along the common normal n at the
//! closest points and shared by the segment ends with the barycentric weights of those points.
//! For the implicit step the closest-point parameters and the normal are frozen at the start
//! of the step, which makes the contact force linear in the positions with stiffness
//! K·g gᵀ, g = (w_a·n) over the four vertices.

use nalgebra::Vector3;

/// Closest points of segments [p0, p1] and [q0, q1]: parameters (s, t) in [0, 1] and the
/// squared distance.
pub fn closest_points(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
) -> (f64, f64, f64) {
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    let (s, t);
    if a <= f64::MIN_POSITIVE && e <= f64::MIN_POSITIVE {
        return (0.0, 0.0, r.norm_squared());
    }
    if a <= f64::MIN_POSITIVE {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(&r);
        if e <= f64::MIN_POSITIVE {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            // parallel segments: any s works; take 0 and let the clamps below fix t
            let mut s0 = if denom > 1e-14 * a * e {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    let c1 = p0 + d1 * s;
    let c2 = q0 + d2 * t;
    (s, t, (c1 - c2).norm_squared())
}

/// Steric energy of two segments (pN·µm) for contact distance `contact` = 2r and stiffness `k`.
pub fn energy(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
    contact: f64,
    k: f64,
) -> f64 {
    let (_, _, d2) = closest_points(p0, p1, q0, q1);
    let d = d2.sqrt();
    if d < contact {
        0.5 * k * (d - contact) * (d - contact)
    } else {
        0.0
    }
}

/// Steric forces on the four vertices (p0, p1, q0, q1), −∇ of [`energy`].
pub fn forces(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
    contact: f64,
    k: f64,
) -> [Vector3<f64>; 4] {
    let (s, t, d2) = closest_points(p0, p1, q0, q1);
    let d = d2.sqrt();
    if d >= contact || d == 0.0 {
        return [Vector3::zeros(); 4];
    }
    let c1 = p0 + (p1 - p0) * s;
    let c2 = q0 + (q1 - q0) * t;
    let n = (c1 - c2) / d;
    let f = n * (k * (contact - d));
    [f * (1.0 - s), f * s, -f * (1.0 - t), -f * t]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(p0: &Vector3<f64>, p1: &Vector3<f64>, q0: &Vector3<f64>, q1: &Vector3<f64>) -> f64 {
        let mut best = f64::INFINITY;
        let n = 400;
        for i in 0..=n {
            for j in 0..=n {
                let a = p0 + (p1 - p0) * (i as f64 / n as f64);
                let b = q0 + (q1 - q0) * (j as f64 / n as f64);
                best = best.min((a - b).norm_squared());
            }
        }
        best
    }

    #[test]
    fn matches_brute_force() {
        let cases = [
            [
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.5, -1.0, 0.3],
                [0.5, 1.0, 0.3],
            ],
            [
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [2.0, 0.5, 0.0],
                [3.0, 0.5, 0.0],
            ],
            [
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.2, 0.1, 0.0],
                [0.8, 0.1, 0.0],
            ],
            [
                [0.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.2],
                [1.0, 0.0, -0.1],
            ],
        ];
        for c in cases {
            let v: Vec<Vector3<f64>> = c.iter().map(|x| Vector3::from(*x)).collect();
            let (_, _, d2) = closest_points(&v[0], &v[1], &v[2], &v[3]);
            let b = brute(&v[0], &v[1], &v[2], &v[3]);
            assert!(d2 <= b + 1e-12 && d2 >= b - 1e-4, "{c:?}: {d2} vs {b}");
        }
    }
}
