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

/// A straight filament of length `len` with both ends inside the cylinder (radius `radius`,
/// height `height`), keeping a margin of one filament radius: isotropic direction and uniform
/// centre, by rejection; if nothing fits in 1000 tries, [`place_in_the_feasible_band`].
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
    place_in_the_feasible_band(r, radius - margin, height - 2.0 * margin, len, margin)
}

/// A filament of length `len` that isotropic rejection could not place in the cylinder whose
/// walls are `margin` away (free radius `free_radius`, free height `free_height`, µm): its
/// polar cosine uniform over those that fit (|cos θ|·len ≤ free height, sin θ·len ≤ free
/// diameter), its azimuth uniform, its centre uniform in height over where it fits and uniform
/// in the disc it can move in without leaving the free radius. Filaments longer than the
/// longest chord lie horizontal with their centres anywhere in the free cylinder (they stick
/// out; scene validation warns). Successive filaments are thus spread over the cylinder, not
/// stacked through one point, which would pile all their contacts there.
fn place_in_the_feasible_band(
    r: &mut rand_chacha::ChaCha8Rng,
    free_radius: f64,
    free_height: f64,
    len: f64,
    margin: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let fits = len <= (2.0 * free_radius).hypot(free_height);
    let cos_polar = if fits {
        let low = (1.0 - (2.0 * free_radius / len).powi(2)).max(0.0).sqrt();
        let high = (free_height / len).min(1.0);
        let magnitude = low + (high - low).max(0.0) * rng::uniform(r);
        if rng::uniform(r) < 0.5 {
            -magnitude
        } else {
            magnitude
        }
    } else {
        0.0
    };
    let sin_polar = (1.0 - cos_polar * cos_polar).sqrt();
    let phi = std::f64::consts::TAU * rng::uniform(r);
    let dir = Vector3::new(
        sin_polar * libm::cos(phi),
        sin_polar * libm::sin(phi),
        cos_polar,
    );
    // the centre: anywhere the whole filament fits (if it fits at all)
    let (half_up, half_across) = if fits {
        (cos_polar.abs() * len / 2.0, sin_polar * len / 2.0)
    } else {
        (0.0, 0.0)
    };
    let z = margin + half_up + (free_height - 2.0 * half_up).max(0.0) * rng::uniform(r);
    let disc = (free_radius - half_across).max(0.0) * rng::uniform(r).sqrt();
    let th = std::f64::consts::TAU * rng::uniform(r);
    let centre = Vector3::new(disc * libm::cos(th), disc * libm::sin(th), z);
    (centre - dir * (len / 2.0), dir)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::confinement::longest_chord;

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

    /// Mean and standard deviation.
    fn spread(v: &[f64]) -> (f64, f64) {
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64;
        (mean, var.sqrt())
    }

    #[test]
    fn filaments_rejection_cannot_place_are_spread_over_the_cylinder() {
        // 1 µm filaments in the 1 µm bench cylinder: they fit (the chord is 1.4 µm), but
        // rarely at an isotropic direction; the fallback must not stack them through one point
        let (radius, height, margin) = (0.5, 1.0, 0.005);
        let mut r = rng::stream(3, Purpose::Placement, 0);
        let (mut axis_distance, mut heights) = (Vec::new(), Vec::new());
        for _ in 0..200 {
            let (a, dir) = place_in_the_feasible_band(
                &mut r,
                radius - margin,
                height - 2.0 * margin,
                1.0,
                margin,
            );
            for p in [a, a + dir] {
                let rho = (p.x * p.x + p.y * p.y).sqrt();
                assert!(rho <= radius - margin + 1e-12, "end {p:?} outside the wall");
                assert!(
                    p.z >= margin - 1e-12 && p.z <= height - margin + 1e-12,
                    "end {p:?}"
                );
            }
            let c = a + dir * 0.5;
            axis_distance.push((c.x * c.x + c.y * c.y).sqrt());
            heights.push(c.z);
        }
        // stacked through the centre, both would be 0
        assert!(
            spread(&axis_distance).0 > 0.05,
            "centres off the axis: {:?}",
            spread(&axis_distance)
        );
        assert!(
            spread(&heights).1 > 0.05,
            "centres spread in height: {:?}",
            spread(&heights)
        );
    }

    #[test]
    fn filaments_longer_than_the_chord_lie_flat_at_spread_heights() {
        let (radius, height, margin) = (0.5, 1.0, 0.005);
        let mut r = rng::stream(4, Purpose::Placement, 0);
        let mut heights = Vec::new();
        for _ in 0..100 {
            let (a, dir) = place_in_the_feasible_band(
                &mut r,
                radius - margin,
                height - 2.0 * margin,
                2.0,
                margin,
            );
            assert!(dir.z == 0.0 && (dir.norm() - 1.0).abs() < 1e-12);
            heights.push(a.z);
        }
        let (mean, sd) = spread(&heights);
        assert!(
            (mean - 0.5).abs() < 0.1 && sd > 0.2,
            "heights {mean} ± {sd}"
        );
    }

    #[test]
    fn a_scene_of_filaments_that_cannot_fit_does_not_stack_them_through_one_point() {
        let toml = std::fs::read_to_string("scenes/bench_N1000.toml").unwrap();
        let set = ["filament.initial_count=50", "filament.max_length=2.0"].map(String::from);
        let (scene, _) = Scene::from_toml_with_overrides(&toml, "bench.toml", &set).unwrap();
        let world = initial_world(&scene);
        let heights: Vec<f64> = world
            .filaments
            .iter()
            .map(|f| {
                let ends = (f.first as usize, (f.first + f.vertex_count - 1) as usize);
                (world.positions[ends.0].z + world.positions[ends.1].z) / 2.0
            })
            .collect();
        assert_eq!(heights.len(), 50);
        assert!(
            spread(&heights).1 > 0.2,
            "centre heights {:?}",
            spread(&heights)
        );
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
