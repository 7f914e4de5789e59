//! The semi-implicit step of one filament.
//!
//! Overdamped Langevin dynamics γ_v·dx/dt = F(x) + ξ with isotropic vertex drag γ_v = Γ(L)/n and
//! Brownian force ξ of variance 2kTγ_v/dt per coordinate (fluctuation–dissipation). Linearised
//! backward Euler: (γ_v/dt·I + K)·Δx = F(x_n) + ξ, K = −∂F/∂x, with bending, the axial penalty
//! and the wall contacts in K. The wall contacts are chosen from the end-of-step positions:
//! solve, look which vertices are outside, re-solve if that set changed (at most
//! `solver.contact_iterations` solves), so a vertex entering a wall during the step feels it
//! within the same step.

use crate::physics::confinement::Walls;
use crate::physics::constraints::{restore_lengths, ConstraintWorkspace};
use crate::physics::{axial, bending, drag};
use crate::solver::BandedSpd;
use nalgebra::Vector3;

/// Half-bandwidth of a filament block: second neighbours, 3 coordinates interleaved.
pub const HALF_BANDWIDTH: usize = 8;

/// The axial penalty is this many times stiffer than everything else acting on a vertex.
pub const AXIAL_PENALTY_RATIO: f64 = 1e4;

/// Segment lengths are restored to this relative accuracy after each solve.
pub const LENGTH_TOLERANCE: f64 = 1e-12;

/// Constants of one step shared by all filaments.
#[derive(Debug, Clone, Copy)]
pub struct StepConstants {
    pub dt: f64,
    pub kt: f64,
    pub viscosity: f64,
    pub radius: f64,
    pub rigidity: f64,
    pub walls: Option<Walls>,
    pub contact_iterations: u32,
    /// Largest other stiffness a vertex can feel (pN/µm), to size the axial penalty.
    pub contact_stiffness: f64,
}

/// Per-filament scratch, reused from step to step.
#[derive(Debug, Clone, Default)]
pub struct FilamentScratch {
    band: BandedSpd,
    rhs: Vec<f64>,
    noise: Vec<f64>,
    mask: Vec<u8>,
    new_mask: Vec<u8>,
    start: Vec<Vector3<f64>>,
    forces: Vec<Vector3<f64>>,
    constraints: ConstraintWorkspace,
}

/// What happened to one filament in one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FilamentStep {
    /// Linear solves (1 + re-solves for contact changes).
    pub solves: u32,
    /// The wall-contact set still changed on the last allowed solve.
    pub contacts_unsettled: bool,
    /// Largest vertex displacement (µm).
    pub max_displacement: f64,
    /// Relative segment-length error left after restoration.
    pub length_error: f64,
    /// A pivot of the block was not positive (should never happen).
    pub not_positive_definite: bool,
}

/// Axial penalty stiffness k_a (pN/µm) for a vertex of drag `gamma_v` at segment `b`.
pub fn axial_stiffness(c: &StepConstants, gamma_v: f64, b: f64) -> f64 {
    let bending = 16.0 * c.rigidity / (b * b * b);
    AXIAL_PENALTY_RATIO * (gamma_v / c.dt + bending + c.contact_stiffness)
}

/// Advances one filament by one step: `pos` are its vertices, `noise_rng` its thermal stream,
/// `fixed` the number of clamped vertices at the minus end.
pub fn step_filament(
    pos: &mut [Vector3<f64>],
    length: f64,
    fixed: usize,
    noise_rng: &mut rand_chacha::ChaCha8Rng,
    c: &StepConstants,
    s: &mut FilamentScratch,
) -> FilamentStep {
    let n = pos.len();
    let dim = 3 * n;
    let b = length / (n - 1) as f64;
    let gamma = drag::vertex_drag(length, n as u32, c.radius, c.viscosity);
    let ka = axial_stiffness(c, gamma, b);
    let mut out = FilamentStep::default();

    s.noise.clear();
    s.noise.resize(dim, 0.0);
    if c.kt > 0.0 {
        crate::rng::fill_gaussian(noise_rng, &mut s.noise);
        let amp = (2.0 * c.kt * gamma / c.dt).sqrt();
        s.noise.iter_mut().for_each(|x| *x *= amp);
    }
    s.start.clear();
    s.start.extend_from_slice(pos);
    // forces that do not depend on the contact set
    s.forces.clear();
    s.forces.resize(n, Vector3::zeros());
    bending::add_forces(&s.start, b, c.rigidity, &mut s.forces);
    axial::add_forces(&s.start, b, ka, &mut s.forces);

    s.mask.clear();
    match &c.walls {
        Some(w) => s.mask.extend(s.start.iter().map(|p| w.mask(p))),
        None => s.mask.resize(n, 0),
    }
    for solve in 0..c.contact_iterations.max(1) {
        s.band.reset(dim, HALF_BANDWIDTH);
        for i in 0..dim {
            s.band.add(i, i, gamma / c.dt);
        }
        bending::add_stiffness(n, b, c.rigidity, &mut s.band);
        axial::add_stiffness(&s.start, ka, &mut s.band);
        s.rhs.clear();
        for i in 0..n {
            let mut f = s.forces[i];
            if let (Some(w), m) = (&c.walls, s.mask[i]) {
                if m != 0 {
                    // normals at the current candidate position of the vertex
                    w.add_linearised(i, m, &pos[i], &s.start[i], &mut f, &mut s.band);
                }
            }
            s.rhs
                .extend_from_slice(&[f.x + s.noise[3 * i], f.y + s.noise[3 * i + 1], f.z + s.noise[3 * i + 2]]);
        }
        for i in 0..3 * fixed.min(n) {
            s.band.pin(i);
            s.rhs[i] = 0.0;
        }
        out.solves = solve + 1;
        if s.band.factorize().is_err() {
            out.not_positive_definite = true;
            return out;
        }
        s.band.solve_factored(&mut s.rhs);
        for i in 0..n {
            pos[i] = s.start[i] + Vector3::new(s.rhs[3 * i], s.rhs[3 * i + 1], s.rhs[3 * i + 2]);
        }
        let Some(w) = &c.walls else { break };
        s.new_mask.clear();
        s.new_mask.extend(pos.iter().map(|p| w.mask(p)));
        if s.new_mask == s.mask {
            break;
        }
        if solve + 1 == c.contact_iterations.max(1) {
            out.contacts_unsettled = true;
            break;
        }
        std::mem::swap(&mut s.mask, &mut s.new_mask);
    }
    let r = restore_lengths(pos, b, fixed, LENGTH_TOLERANCE, 20, &mut s.constraints);
    out.length_error = r.max_relative_error;
    out.max_displacement = pos
        .iter()
        .zip(&s.start)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    out
}
