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
    (s, t, ((p0 + d1 * s) - (q0 + d2 * t)).norm_squared())
}

/// The closest points of two segments [p0, p1] and [q0, q1] and the vector between them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Separation {
    /// Closest-point parameters along each segment, in [0, 1].
    pub s: f64,
    pub t: f64,
    /// From the second segment's closest point to the first's (µm).
    pub vector: Vector3<f64>,
}

impl Separation {
    /// The separation of segments [p0, p1] and [q0, q1].
    pub fn of(
        p0: &Vector3<f64>,
        p1: &Vector3<f64>,
        q0: &Vector3<f64>,
        q1: &Vector3<f64>,
    ) -> Separation {
        let (s, t, _) = closest_points(p0, p1, q0, q1);
        Separation {
            s,
            t,
            vector: (p0 + (p1 - p0) * s) - (q0 + (q1 - q0) * t),
        }
    }

    /// Both closest points lie strictly inside their segments: the separation is then along
    /// the common normal of the two lines, and its direction tells on which side of each
    /// other the segments lie.
    pub fn interior(&self) -> bool {
        self.s > 0.0 && self.s < 1.0 && self.t > 0.0 && self.t < 1.0
    }

    /// The reference of a pair's side: the unit separation when [`Separation::interior`],
    /// else zero (a closest point at a segment end has no side: a segment can pass around
    /// another's end without crossing it).
    pub fn side(&self) -> Vector3<f64> {
        let d = self.vector.norm();
        if self.interior() && d > 0.0 {
            self.vector / d
        } else {
            Vector3::zeros()
        }
    }

    /// The segments passed through each other since the separation whose [`Separation::side`]
    /// is `side`: both closest points are inside their segments and the separation now points
    /// against the reference.
    pub fn crossed(&self, side: &Vector3<f64>) -> bool {
        self.interior() && self.vector.dot(side) < 0.0
    }

    /// Distance (µm), negative when the segments [`Separation::crossed`] relative to `side`,
    /// and the unit normal that keeps that side (along `side` after a crossing).
    pub fn signed(&self, side: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let d = self.vector.norm();
        if d == 0.0 {
            return (0.0, *side);
        }
        if self.crossed(side) {
            (-d, -self.vector / d)
        } else {
            (d, self.vector / d)
        }
    }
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
