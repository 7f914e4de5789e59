//! Property tests of the network's force kernels (docs/model.md §4f): steric contacts between
//! segments and the angular spring of branch junctions.
//!
//! * steric forces are −∇ of the steric energy (central finite differences), away from the
//!   contact distance d = 2r (where the force has a kink) and from d = 0 and parallel
//!   segments (where the closest points, hence the normal, are not unique);
//! * angular-spring forces are −∇ of the angular energy, away from θ = 0 and π;
//! * both sets of forces sum to zero and carry no torque (internal forces);
//! * the steric energy is invariant, and its forces covariant, under rigid motions;
//! * the steric force never exceeds the barrier 2r·K = 50 pN;
//! * the closest-point routine agrees with brute-force sampling of both segments.
//!
//! Units: µm, pN. Scales are those of the network: segments of 5–50 nm, 2r = 10 nm,
//! K = 5000 pN/µm.

use actinet::physics::{branch, steric};
use nalgebra::{Rotation3, Vector3};
use proptest::prelude::*;

const CONTACT: f64 = 0.01;
const K: f64 = 5000.0;

type V = Vector3<f64>;

fn vec3(range: f64) -> impl Strategy<Value = V> {
    [-range..range, -range..range, -range..range].prop_map(|[x, y, z]| V::new(x, y, z))
}

fn unit() -> impl Strategy<Value = V> {
    vec3(1.0).prop_filter_map("away from zero", |v| {
        let n = v.norm();
        (n > 0.1).then(|| v / n)
    })
}

/// Two segments (p0, p1, q0, q1) of lengths 5–50 nm, not within ~11° of parallel, whose
/// closest distance is `frac`·2r with `frac` in [0.05, 0.95]: random segments, then q moved
/// along the common normal (which keeps the closest points, since the distance problem is
/// convex and its optimality conditions are unchanged by that move).
fn overlapping_pair() -> impl Strategy<Value = [V; 4]> {
    (
        vec3(0.05),
        unit(),
        0.005..0.05f64,
        vec3(0.05),
        unit(),
        0.005..0.05f64,
        0.05..0.95f64,
    )
        .prop_filter_map("non-parallel, separated", |(p0, u, lu, q0, v, lv, frac)| {
            if u.cross(&v).norm() < 0.2 {
                return None;
            }
            let (p1, q1) = (p0 + u * lu, q0 + v * lv);
            let (s, t, d2) = steric::closest_points(&p0, &p1, &q0, &q1);
            let d = d2.sqrt();
            if d < 1e-3 {
                return None;
            }
            let n = ((p0 + (p1 - p0) * s) - (q0 + (q1 - q0) * t)) / d;
            let shift = n * (d - frac * CONTACT);
            Some([p0, p1, q0 + shift, q1 + shift])
        })
}

/// Generic segment pairs, including exactly parallel and zero-length ones.
fn any_pair() -> impl Strategy<Value = [V; 4]> {
    prop_oneof![
        4 => (vec3(0.05), vec3(0.05), vec3(0.05), vec3(0.05)).prop_map(|(a, b, c, d)| [a, b, c, d]),
        1 => (vec3(0.05), vec3(0.05), vec3(0.05), -2.0..2.0f64)
            .prop_map(|(a, b, off, k)| [a, b, a + off, a + off + (b - a) * k]),
        1 => (vec3(0.05), vec3(0.05), vec3(0.05)).prop_map(|(a, b, c)| [a, b, c, c]),
        1 => (vec3(0.05), vec3(0.05)).prop_map(|(a, c)| [a, a, c, c]),
    ]
}

fn energy(x: &[V; 4]) -> f64 {
    steric::energy(&x[0], &x[1], &x[2], &x[3], CONTACT, K)
}

fn forces(x: &[V; 4]) -> [V; 4] {
    steric::forces(&x[0], &x[1], &x[2], &x[3], CONTACT, K)
}

/// −∇E by central differences, step `h`, over the 12 coordinates.
fn numerical_forces(e: impl Fn(&[V; 4]) -> f64, x: &[V; 4], h: f64) -> [V; 4] {
    let mut out = [V::zeros(); 4];
    for a in 0..4 {
        for c in 0..3 {
            let (mut plus, mut minus) = (*x, *x);
            plus[a][c] += h;
            minus[a][c] -= h;
            out[a][c] = -(e(&plus) - e(&minus)) / (2.0 * h);
        }
    }
    out
}

fn max_norm(f: &[V; 4]) -> f64 {
    f.iter().map(|v| v.amax()).fold(0.0, f64::max)
}

/// Net force and net torque about the origin.
fn net(x: &[V; 4], f: &[V; 4]) -> (V, V) {
    let force = f.iter().sum::<V>();
    let torque = x.iter().zip(f).map(|(p, q)| p.cross(q)).sum::<V>();
    (force, torque)
}

/// Four points for the angular spring: segments of 10–50 nm at an angle in [0.15, π − 0.15].
fn branch_pair() -> impl Strategy<Value = [V; 4]> {
    (
        vec3(0.05),
        unit(),
        0.01..0.05f64,
        vec3(0.05),
        unit(),
        0.01..0.05f64,
    )
        .prop_filter_map("angle away from 0 and π", |(x0, u, lu, y0, v, lv)| {
            let c = u.dot(&v);
            (c.abs() < (0.15f64).cos()).then(|| [x0, x0 + u * lu, y0, y0 + v * lv])
        })
}

fn brute_distance(x: &[V; 4], n: usize) -> f64 {
    let mut best = f64::INFINITY;
    for i in 0..=n {
        let a = x[0] + (x[1] - x[0]) * (i as f64 / n as f64);
        for j in 0..=n {
            let b = x[2] + (x[3] - x[2]) * (j as f64 / n as f64);
            best = best.min((a - b).norm_squared());
        }
    }
    best.sqrt()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// F = −∇E to 1e-6 of the largest force component (plus 1e-6 pN). The step h = 1e-9 µm
    /// is small because the closest-point parameters switch between interior and clamped
    /// (s or t at 0 or 1) where the energy is C¹ but its curvature jumps, and at small d the
    /// switch lies close to a clamped configuration (its multiplier scales with d): a central
    /// difference straddling it errs by O(h). Rounding costs ε·E/h ≈ 5e-8 pN.
    #[test]
    fn steric_forces_are_minus_the_energy_gradient(x in overlapping_pair()) {
        let f = forces(&x);
        let g = numerical_forces(energy, &x, 1e-9);
        let tol = 1e-6 * max_norm(&f) + 1e-6;
        for a in 0..4 {
            prop_assert!((f[a] - g[a]).amax() <= tol, "vertex {a}: {:?} vs {:?}", f[a], g[a]);
        }
        prop_assert!(max_norm(&f) > 0.0);
    }

    /// Internal forces: no net force, no net torque; magnitude K·(2r − d) ≤ 2r·K = 50 pN.
    #[test]
    fn steric_forces_are_internal_and_bounded(x in any_pair()) {
        let f = forces(&x);
        let (force, torque) = net(&x, &f);
        prop_assert!(force.amax() <= 1e-12, "net force {force:?}");
        prop_assert!(torque.amax() <= 1e-13, "net torque {torque:?}");
        let total = f[0] + f[1];
        prop_assert!(total.norm() <= CONTACT * K * (1.0 + 1e-12), "{} pN", total.norm());
        let (_, _, d2) = steric::closest_points(&x[0], &x[1], &x[2], &x[3]);
        let d = d2.sqrt();
        let expected = if d < CONTACT && d > 0.0 { K * (CONTACT - d) } else { 0.0 };
        prop_assert!((total.norm() - expected).abs() <= 1e-9, "{} vs {expected}", total.norm());
    }

    /// E(R·x + c) = E(x) (compared as the overlap √(2E/K), to 1e-12 µm) and
    /// F(R·x + c) = R·F(x) (to 1e-7 pN), for rotations of any angle and shifts up to 1 µm.
    #[test]
    fn steric_energy_is_invariant_under_rigid_motions(
        x in prop_oneof![overlapping_pair(), any_pair()],
        axis in vec3(std::f64::consts::PI),
        shift in vec3(1.0),
    ) {
        let r = Rotation3::new(axis);
        let y = x.map(|p| r * p + shift);
        let overlap = |e: f64| (2.0 * e / K).sqrt();
        prop_assert!((overlap(energy(&y)) - overlap(energy(&x))).abs() <= 1e-12,
            "{} vs {}", energy(&y), energy(&x));
        let (fx, fy) = (forces(&x), forces(&y));
        // the direction of a near-zero-overlap force is fine; only d → 0 is ill-conditioned
        let (_, _, d2) = steric::closest_points(&x[0], &x[1], &x[2], &x[3]);
        if d2.sqrt() > 1e-4 {
            for a in 0..4 {
                prop_assert!((fy[a] - r * fx[a]).amax() <= 1e-7, "{:?} vs {:?}", fy[a], r * fx[a]);
            }
        }
    }

    /// closest_points: parameters in [0, 1], the returned squared distance is that of the two
    /// returned points, it is symmetric in the two segments, and brute-force sampling at
    /// n = 300 points per segment is never closer and at most (|p1−p0| + |q1−q0|)/(2n) farther
    /// (the sampled points nearest the true closest points are within half a step of them).
    #[test]
    fn closest_points_match_brute_force(x in any_pair()) {
        let (s, t, d2) = steric::closest_points(&x[0], &x[1], &x[2], &x[3]);
        prop_assert!((0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t), "s {s} t {t}");
        let c1 = x[0] + (x[1] - x[0]) * s;
        let c2 = x[2] + (x[3] - x[2]) * t;
        prop_assert!(((c1 - c2).norm_squared() - d2).abs() <= 1e-15);
        let (_, _, e2) = steric::closest_points(&x[2], &x[3], &x[0], &x[1]);
        prop_assert!((e2.sqrt() - d2.sqrt()).abs() <= 1e-12, "asymmetric: {e2} vs {d2}");
        let n = 300;
        let brute = brute_distance(&x, n);
        let d = d2.sqrt();
        let slack = ((x[1] - x[0]).norm() + (x[3] - x[2]).norm()) / (2.0 * n as f64);
        prop_assert!(d <= brute + 1e-12, "routine {d} farther than sampled {brute}");
        prop_assert!(brute <= d + slack + 1e-12, "routine {d} too close vs sampled {brute}");
    }

    /// Angular spring, k_θ = 0.5 pN·µm/rad, θ0 = 70°: F = −∇E to 1e-6 of the largest
    /// component (plus 1e-6 pN), h = 1e-8 µm; no net force or torque.
    #[test]
    fn angular_forces_are_minus_the_energy_gradient(x in branch_pair()) {
        let (k, theta0) = (0.5, 70f64.to_radians());
        let e = |y: &[V; 4]| branch::angular_energy(&y[0], &y[1], &y[2], &y[3], k, theta0);
        let f = branch::angular_forces(&x[0], &x[1], &x[2], &x[3], k, theta0);
        let g = numerical_forces(e, &x, 1e-8);
        let tol = 1e-6 * max_norm(&f) + 1e-6;
        for a in 0..4 {
            prop_assert!((f[a] - g[a]).amax() <= tol, "vertex {a}: {:?} vs {:?}", f[a], g[a]);
        }
        let (force, torque) = net(&x, &f);
        prop_assert!(force.amax() <= 1e-9 * max_norm(&f).max(1.0), "net force {force:?}");
        prop_assert!(torque.amax() <= 1e-10 * max_norm(&f).max(1.0), "net torque {torque:?}");
    }
}
