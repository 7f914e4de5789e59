//! The initial state: explicit `[[filaments]]` first (ids 0, 1, …), then
//! `filament.initial_count` filaments of length ℓ_m at random in the piston.

use crate::model::filament::vertices_for;
use crate::model::{BranchLink, Filament, World};
use crate::rng::{self, Purpose};
use crate::scene::Scene;
use nalgebra::Vector3;

/// Builds the world at t = 0.
pub fn initial_world(scene: &Scene) -> World {
    let seed = scene.run.seed.0;
    let mut world = World {
        step: 0,
        positions: Vec::new(),
        filaments: Vec::new(),
        next_filament_id: 0,
        lid_height: scene.piston.as_ref().map(|p| p.initial_height),
        nucleators: Vec::new(),
        next_nucleator_id: 0,
        creation_rng: scene
            .nucleators
            .as_ref()
            .map(|_| rng::stream(seed, Purpose::NucleatorCreation, 0)),
        contact_forces: Default::default(),
    };
    for f in &scene.filaments {
        let dir = Vector3::from(f.direction).normalize();
        let start = Vector3::from(f.minus_end);
        let anchor = f.anchored.then_some(dir);
        add_straight_filament(&mut world, scene, start, dir, f.length, anchor, None, 0.0);
    }
    if let Some(p) = &scene.piston {
        let mut r = rng::stream(seed, Purpose::Placement, 0);
        let len = scene.filament.max_length;
        let h = p.initial_height;
        for _ in 0..scene.filament.initial_count {
            let (start, dir) = place_one(&mut r, p.radius, h, len, scene.filament.radius);
            add_straight_filament(&mut world, scene, start, dir, len, None, None, 0.0);
        }
    }
    world
}

/// Appends a straight filament from `start` along the unit vector `dir` at the scene's
/// segmentation; returns its id. Its thermal stream is `(Thermal, id)`.
pub fn add_straight_filament(
    world: &mut World,
    scene: &Scene,
    start: Vector3<f64>,
    dir: Vector3<f64>,
    length: f64,
    anchor: Option<Vector3<f64>>,
    branch: Option<BranchLink>,
    birth_time: f64,
) -> u64 {
    let n = vertices_for(length, scene.filament.segmentation);
    let b = length / (n - 1) as f64;
    let id = world.next_filament_id;
    world.next_filament_id += 1;
    let first = world.positions.len() as u32;
    for k in 0..n {
        world.positions.push(start + dir * (b * k as f64));
    }
    world.filaments.push(Filament {
        id,
        first,
        vertex_count: n,
        length,
        anchor,
        capped: length >= scene.filament.max_length,
        birth_time,
        branch,
        noise: rng::stream(scene.run.seed.0, Purpose::Thermal, id),
        growth_load: 0.0,
    });
    id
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

/// A straight filament of length `len` with both ends inside the cylinder (radius `radius`,
/// height `height`), keeping a margin of one filament radius: isotropic direction and uniform
/// centre, by rejection; if nothing fits in 1000 tries, one through the centre: tilted from
/// the horizontal just enough to fit when it is no longer than the longest chord, else
/// horizontal (sticking out; scene validation warns).
fn place_one(
    r: &mut rand_chacha::ChaCha8Rng,
    radius: f64,
    height: f64,
    len: f64,
    margin: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let inside = |p: &Vector3<f64>| {
        p.z >= margin && p.z <= height - margin && (p.x * p.x + p.y * p.y).sqrt() <= radius - margin
    };
    for _ in 0..1000 {
        let cz = 2.0 * rng::uniform(r) - 1.0;
        let phi = std::f64::consts::TAU * rng::uniform(r);
        let sz = (1.0 - cz * cz).sqrt();
        let dir = Vector3::new(sz * libm::cos(phi), sz * libm::sin(phi), cz);
        let rr = radius * rng::uniform(r).sqrt();
        let th = std::f64::consts::TAU * rng::uniform(r);
        let centre = Vector3::new(
            rr * libm::cos(th),
            rr * libm::sin(th),
            height * rng::uniform(r),
        );
        let a = centre - dir * (len / 2.0);
        let b = centre + dir * (len / 2.0);
        if inside(&a) && inside(&b) {
            return (a, dir);
        }
    }
    let phi = std::f64::consts::TAU * rng::uniform(r);
    // horizontal when it fits that way or not at all (then it sticks out: scene validation
    // warns), else tilted just enough
    let across = if len <= longest_chord(radius, height, margin) {
        (2.0 * (radius - margin) / len).min(1.0)
    } else {
        1.0
    };
    let up = (1.0 - across * across).sqrt();
    let dir = Vector3::new(across * libm::cos(phi), across * libm::sin(phi), up);
    (
        Vector3::new(0.0, 0.0, height / 2.0) - dir * (len / 2.0),
        dir,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filaments_up_to_the_longest_chord_are_placed_inside() {
        let (radius, height, margin) = (0.5, 0.1, 0.005);
        let chord = longest_chord(radius, height, margin);
        assert!((chord - (0.99f64.powi(2) + 0.09f64.powi(2)).sqrt()).abs() < 1e-12);
        let mut r = rng::stream(7, Purpose::Placement, 0);
        for len in [0.3, 0.9, 0.98, 0.99, chord] {
            for _ in 0..20 {
                let (a, dir) = place_one(&mut r, radius, height, len, margin);
                for p in [a, a + dir * len] {
                    let rho = (p.x * p.x + p.y * p.y).sqrt();
                    let tol = 1e-12;
                    assert!(
                        rho <= radius - margin + tol
                            && p.z >= margin - tol
                            && p.z <= height - margin + tol,
                        "length {len}: end {p:?} outside"
                    );
                }
                assert!((dir.norm() - 1.0).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn initial_filaments_longer_than_the_chord_are_warned_about() {
        let scene = std::fs::read_to_string("scenes/piston.toml").unwrap();
        let warned = |len: &str| {
            let set = [format!("filament.max_length={len}")];
            let (_, w) = Scene::from_toml_with_overrides(&scene, "piston.toml", &set).unwrap();
            w.iter()
                .any(|w| w.key == "filament.max_length" && w.message.contains("chord"))
        };
        assert!(!warned("0.3"));
        assert!(!warned("0.99"));
        assert!(warned("2.0"));
    }
}
