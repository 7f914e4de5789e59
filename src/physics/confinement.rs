//! The piston: a cylinder of radius R around the z axis, closed by the bottom (z = 0) and the
//! lid (z = z_top). A vertex outside feels the quadratic potential K/2·(penetration)², applied
//! only outside. Each wall is a half-space n·x ≤ c (the side wall is linearised as the plane
//! tangent at the vertex's azimuth), so the force −K·(n·x − c)·n is linear in x and its stiffness
//! K·n nᵀ is exact for the step.

use crate::solver::BandedSpd;
use nalgebra::Vector3;

/// The walls of the piston at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Walls {
    /// Cylinder radius R (µm).
    pub radius: f64,
    /// Lid height z_top (µm).
    pub lid: f64,
    /// K_confine (pN/µm).
    pub stiffness: f64,
}

/// Bit of the bottom in a wall mask.
pub const BOTTOM: u8 = 1;
/// Bit of the lid in a wall mask.
pub const LID: u8 = 2;
/// Bit of the side wall in a wall mask.
pub const SIDE: u8 = 4;

/// One active wall for one vertex: the half-space n·x ≤ c.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfSpace {
    pub normal: Vector3<f64>,
    pub offset: f64,
}

impl Walls {
    /// Which walls the point `p` is outside of (a mask of [`BOTTOM`], [`LID`], [`SIDE`]).
    pub fn mask(&self, p: &Vector3<f64>) -> u8 {
        let mut m = 0;
        if p.z < 0.0 {
            m |= BOTTOM;
        }
        if p.z > self.lid {
            m |= LID;
        }
        if p.x * p.x + p.y * p.y > self.radius * self.radius {
            m |= SIDE;
        }
        m
    }

    /// The half-spaces of `mask`, the side wall's normal taken at the azimuth of `at`.
    pub fn half_spaces(&self, mask: u8, at: &Vector3<f64>) -> impl Iterator<Item = HalfSpace> {
        let bottom = (mask & BOTTOM != 0).then_some(HalfSpace {
            normal: Vector3::new(0.0, 0.0, -1.0),
            offset: 0.0,
        });
        let lid = (mask & LID != 0).then_some(HalfSpace {
            normal: Vector3::new(0.0, 0.0, 1.0),
            offset: self.lid,
        });
        let rho = (at.x * at.x + at.y * at.y).sqrt();
        let side = (mask & SIDE != 0 && rho > 0.0).then(|| HalfSpace {
            normal: Vector3::new(at.x / rho, at.y / rho, 0.0),
            offset: self.radius,
        });
        bottom.into_iter().chain(lid).chain(side)
    }

    /// Confinement energy of one point (pN·µm), exact cylinder.
    pub fn energy(&self, p: &Vector3<f64>) -> f64 {
        let k = self.stiffness;
        let mut e = 0.0;
        if p.z < 0.0 {
            e += 0.5 * k * p.z * p.z;
        }
        if p.z > self.lid {
            e += 0.5 * k * (p.z - self.lid).powi(2);
        }
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        if rho > self.radius {
            e += 0.5 * k * (rho - self.radius).powi(2);
        }
        e
    }

    /// Confinement force on one point (pN), −∇ of [`Walls::energy`].
    pub fn force(&self, p: &Vector3<f64>) -> Vector3<f64> {
        let mask = self.mask(p);
        self.half_spaces(mask, p)
            .map(|h| h.normal * (-self.stiffness * (h.normal.dot(p) - h.offset)))
            .sum()
    }

    /// Adds, for vertex `i` with active walls `mask` (normals at `at`), the linear wall force
    /// evaluated at `x` to `force` and the stiffness K·n nᵀ to the block.
    pub fn add_linearised(
        &self,
        i: usize,
        mask: u8,
        at: &Vector3<f64>,
        x: &Vector3<f64>,
        force: &mut Vector3<f64>,
        m: &mut BandedSpd,
    ) {
        for h in self.half_spaces(mask, at) {
            *force -= h.normal * (self.stiffness * (h.normal.dot(x) - h.offset));
            for a in 0..3 {
                for c in 0..=a {
                    let v = self.stiffness * h.normal[a] * h.normal[c];
                    if v != 0.0 {
                        m.add(3 * i + a, 3 * i + c, v);
                    }
                }
            }
        }
    }
}

/// The longest straight filament that fits in a cylinder of `radius` and `height` with both
/// ends `margin` from the walls (µm): the diagonal of its axial cross-section, 0 if none fits.
pub fn longest_chord(radius: f64, height: f64, margin: f64) -> f64 {
    let (w, h) = (2.0 * (radius - margin), height - 2.0 * margin);
    if w < 0.0 || h < 0.0 {
        return 0.0;
    }
    w.hypot(h)
}
