//! Nucleators: creation on the bottom disk, diffusion, binding to filaments, nucleation of
//! daughters at the branch angle (supplement, "Activation of nucleators").
//!
//! Each step, in id order, every existing nucleator makes at most one transition, drawing only
//! from its own stream: a free one (FF) diffuses on the disk (reflected at the rim) and then, if
//! a filament segment passes within `binding_range` of it, binds the closest with probability
//! 1 − exp(−k_on·dt) (AF); a bound one nucleates with probability 1 − exp(−k_nuc·dt) (AA): a
//! daughter of length `initial_length` rooted at the binding point, at `branch_angle` to the
//! mother's local direction around an azimuth uniform in [0, 2π). Then Poisson(k·S·dt) new
//! nucleators appear at uniform positions on the disk (from the creation stream); they act from
//! the next step on.

use crate::model::{BranchLink, Nucleator, NucleatorState, World};
use crate::rng::{self, Purpose};
use crate::scene::{Nucleators, Scene};
use nalgebra::Vector3;

/// Counts of nucleators by state: (FF, AF, AA).
pub fn counts(world: &World) -> (u64, u64, u64) {
    let mut c = (0, 0, 0);
    for n in &world.nucleators {
        match n.state {
            NucleatorState::Free { .. } => c.0 += 1,
            NucleatorState::Bound { .. } => c.1 += 1,
            NucleatorState::Branched { .. } => c.2 += 1,
        }
    }
    c
}

/// Segments lying within reach of the bottom, binned on a 2D grid for binding queries.
#[derive(Debug, Default)]
pub struct BottomSegments {
    cell: f64,
    dims: usize,
    starts: Vec<u32>,
    items: Vec<(u32, u32)>,
    scratch: Vec<(u32, (u32, u32))>,
    /// Daughters `step` nucleates (mother index, arclength, azimuth), kept to reuse storage.
    daughters: Vec<(usize, f64, f64)>,
}

impl BottomSegments {
    fn build(&mut self, world: &World, reach: f64, radius: f64) {
        self.scratch.clear();
        let mut longest: f64 = 0.0;
        for f in &world.filaments {
            longest = longest.max(f.segment_length());
        }
        self.cell = (longest + 2.0 * reach).max(1e-3);
        self.dims = ((2.0 * radius + 2.0 * self.cell) / self.cell).ceil() as usize + 1;
        let d = self.dims;
        for (fi, f) in world.filaments.iter().enumerate() {
            let r = f.range();
            for k in 0..(f.vertex_count - 1) as usize {
                let (p, q) = (
                    &world.positions[r.start + k],
                    &world.positions[r.start + k + 1],
                );
                if p.z.min(q.z) > reach {
                    continue;
                }
                let m = (p + q) * 0.5;
                let c = self.cell_of(m.x, m.y);
                self.scratch.push((c as u32, (fi as u32, k as u32)));
            }
        }
        self.scratch.sort_unstable();
        self.starts.clear();
        self.starts.resize(d * d + 1, 0);
        self.items.clear();
        for &(c, item) in &self.scratch {
            self.starts[c as usize + 1] += 1;
            self.items.push(item);
        }
        for c in 0..d * d {
            self.starts[c + 1] += self.starts[c];
        }
    }

    fn coord(&self, v: f64) -> usize {
        let origin = -(self.dims as f64) * self.cell / 2.0;
        (((v - origin) / self.cell).floor().max(0.0) as usize).min(self.dims - 1)
    }

    fn cell_of(&self, x: f64, y: f64) -> usize {
        self.coord(y) * self.dims + self.coord(x)
    }

    /// Closest segment to (x, y, 0) within `range`: (filament index, segment, fraction).
    fn closest(&self, world: &World, x: f64, y: f64, range: f64) -> Option<(u32, u32, f64)> {
        let p = Vector3::new(x, y, 0.0);
        let (cx, cy) = (self.coord(x) as i64, self.coord(y) as i64);
        let mut best: Option<(f64, u32, u32, f64)> = None;
        for yy in cy - 1..=cy + 1 {
            for xx in cx - 1..=cx + 1 {
                if xx < 0 || yy < 0 || xx >= self.dims as i64 || yy >= self.dims as i64 {
                    continue;
                }
                let c = yy as usize * self.dims + xx as usize;
                for &(fi, k) in &self.items[self.starts[c] as usize..self.starts[c + 1] as usize] {
                    let f = &world.filaments[fi as usize];
                    let a = world.positions[f.first as usize + k as usize];
                    let b = world.positions[f.first as usize + k as usize + 1];
                    let d = b - a;
                    let t = ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
                    let dist = (a + d * t - p).norm();
                    if dist > range {
                        continue;
                    }
                    let key = (dist, fi, k, t);
                    if best.is_none_or(|bb| (key.0, key.1, key.2) < (bb.0, bb.1, bb.2)) {
                        best = Some(key);
                    }
                }
            }
        }
        best.map(|(_, fi, k, t)| (fi, k, t))
    }
}

/// Runs the nucleator stage of one step at simulated time `time`; returns whether it ran (a
/// scene without `[nucleators]` or `[piston]` has no nucleator stage and pays nothing).
pub fn step(world: &mut World, scene: &Scene, time: f64, bottom: &mut BottomSegments) -> bool {
    let Some(np) = &scene.nucleators else {
        return false;
    };
    let Some(piston) = &scene.piston else {
        return false;
    };
    let dt = scene.run.dt;
    let radius = piston.radius;
    let any_free = world
        .nucleators
        .iter()
        .any(|n| matches!(n.state, NucleatorState::Free { .. }));
    if any_free && np.binding_rate > 0.0 {
        bottom.build(world, np.binding_range, radius);
    }
    let mut daughters = std::mem::take(&mut bottom.daughters);
    daughters.clear();
    let mut nucleators = std::mem::take(&mut world.nucleators);
    for n in &mut nucleators {
        match n.state {
            NucleatorState::Free { mut x, mut y } => {
                if np.diffusion > 0.0 {
                    let (gx, gy) = rng::gaussian_pair(&mut n.rng);
                    let s = (2.0 * np.diffusion * dt).sqrt();
                    x += s * gx;
                    y += s * gy;
                    (x, y) = reflect_into_disk(x, y, radius);
                }
                n.state = NucleatorState::Free { x, y };
                if np.binding_rate > 0.0 && rng::event_happens(&mut n.rng, np.binding_rate, dt) {
                    if let Some((fi, k, t)) = bottom.closest(world, x, y, np.binding_range) {
                        let f = &world.filaments[fi as usize];
                        let arclength = (k as f64 + t) * f.segment_length();
                        n.state = NucleatorState::Bound {
                            mother: f.id,
                            arclength,
                            x,
                            y,
                        };
                    }
                }
            }
            NucleatorState::Bound {
                mother,
                arclength,
                x,
                y,
            } => {
                let Some(mi) = world
                    .filament_index(mother)
                    .filter(|&mi| arclength <= world.filaments[mi].length)
                else {
                    n.state = NucleatorState::Free { x, y };
                    continue;
                };
                if rng::event_happens(&mut n.rng, np.nucleation_rate, dt) {
                    let phi = std::f64::consts::TAU * rng::uniform(&mut n.rng);
                    daughters.push((mi, arclength, phi));
                    let id = world.next_filament_id + daughters.len() as u64 - 1;
                    n.state = NucleatorState::Branched {
                        mother,
                        daughter: id,
                    };
                }
            }
            NucleatorState::Branched { .. } => {}
        }
    }
    world.nucleators = nucleators;
    for &(mi, arclength, phi) in &daughters {
        add_daughter(world, scene, np, mi, arclength, phi, time);
    }
    bottom.daughters = daughters;
    create_nucleators(world, scene, np, radius);
    true
}

fn reflect_into_disk(x: f64, y: f64, radius: f64) -> (f64, f64) {
    let r = (x * x + y * y).sqrt();
    if r <= radius {
        return (x, y);
    }
    // reflect radially; a step longer than the diameter ends at the centre side
    let back = (2.0 * radius - r).max(0.0);
    (x * back / r, y * back / r)
}

/// A unit vector perpendicular to `t`, built deterministically.
fn perpendicular(t: &Vector3<f64>) -> Vector3<f64> {
    let helper = if t.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    t.cross(&helper).normalize()
}

fn add_daughter(
    world: &mut World,
    scene: &Scene,
    np: &Nucleators,
    mother_index: usize,
    arclength: f64,
    phi: f64,
    time: f64,
) {
    let m = &world.filaments[mother_index];
    let (j, u) = super::coupling::junction_segment(m.length, m.vertex_count, arclength);
    let a = world.positions[(m.first + j) as usize];
    let b = world.positions[(m.first + j + 1) as usize];
    let root = a + (b - a) * u;
    let t = (b - a).normalize();
    let e1 = perpendicular(&t);
    let e2 = t.cross(&e1);
    let theta = np.branch_angle.to_radians();
    let dir = t * libm::cos(theta) + (e1 * libm::cos(phi) + e2 * libm::sin(phi)) * libm::sin(theta);
    let branch = BranchLink {
        mother: m.id,
        arclength,
    };
    let length = np.initial_length.min(scene.filament.max_length);
    super::setup::add_straight_filament(world, scene, root, dir, length, None, Some(branch), time);
}

fn create_nucleators(world: &mut World, scene: &Scene, np: &Nucleators, radius: f64) {
    let Some(creation) = world.creation_rng.as_mut() else {
        return;
    };
    let area = std::f64::consts::PI * radius * radius;
    let count = rng::poisson(creation, np.surface_rate * area * scene.run.dt);
    for _ in 0..count {
        let r = radius * rng::uniform(creation).sqrt();
        let th = std::f64::consts::TAU * rng::uniform(creation);
        let id = world.next_nucleator_id;
        world.next_nucleator_id += 1;
        world.nucleators.push(Nucleator {
            id,
            state: NucleatorState::Free {
                x: r * libm::cos(th),
                y: r * libm::sin(th),
            },
            rng: rng::stream(scene.run.seed.0, Purpose::Nucleator, id),
        });
    }
}
