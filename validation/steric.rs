//! docs/model.md §4f **[exact]**, kT = 0: two perpendicular crossing filaments pressed together
//! by a known force F, one held, settle at the centreline distance d* = 2r − F/K.
//!
//! The arrangement, built only from the engine's own parts:
//! * filament A: one segment of 0.04 µm along x at z = 0.05 µm, anchored (both of its vertices
//!   are clamped), so it is held rigidly;
//! * filament B: one free segment of 0.04 µm along y, crossing A at the midpoints of both
//!   segments;
//! * the numerical AFM lid (σ0 = F/S) presses B's two vertices down onto A.
//!
//! Why it is exact: with kT = 0 and no growth, a fixed point of the step has Δx = 0, so the net
//! force on each vertex of B vanishes (the linearised contact is then the exact contact), and a
//! fixed point of the lid controller has σ_top = σ0, i.e. a lid force of exactly F. B is the
//! only thing the lid touches and touches nothing else but A, so its force balance along z
//! reads K·(2r − d) = F. By symmetry (a crossing at both midpoints, normal along z) no force
//! acts sideways, and the contact's barycentric weights ½, ½ on B's vertices match the lid's
//! equal push on them.
//!
//! Two constraints shape the numbers. (1) The lid must not touch A: B's vertices sit F/(2K_c)
//! above the lid, so the lid is above A's centreline only if F/(2K_c) < d*; with F = 40 pN
//! (d* = 2 nm) that needs K_c ≫ 10⁴ pN/µm, hence `piston.confine_stiffness` = 1e5 (lid
//! penetration 0.2 nm at 40 pN). (2) The lid never goes below its start (l_eq), so it must
//! start below its equilibrium height: B starts over-pressed, at d0 = 2r − 1.2·F/K (contact
//! force 1.2·F, lid force F), and the system relaxes to d* with the lid rising 0.2·F/K. The load
//! path is the contact (K) in series with the two lid contacts (2·K_c): K_path = 4878 pN/µm,
//! so `lid.attenuation` α = 0.05 gives the controller gain g = K_path/(α·K_c) = 0.98, near
//! deadbeat (docs/model.md §4e).
//!
//! Tolerance |d − d*| ≤ 1e-3·F/K (the REFERENCE's), after 400 steps; the last 50 steps must
//! agree to 1e-9 µm (converged, not passing through d* by chance).

use actinet::engine::Simulation;
use actinet::physics::steric::closest_points;
use actinet::scene::Scene;
use std::f64::consts::PI;

const K: f64 = 5000.0;
/// Lid (and wall) stiffness of the equilibrium cases (pN/µm).
const K_STIFF_LID: f64 = 1e5;
/// The reference confinement stiffness, used for the pass-through case (pN/µm).
const K_SOFT_LID: f64 = 1000.0;
const CONTACT: f64 = 0.01;
const RADIUS: f64 = 0.25;
const Z_A: f64 = 0.05;

struct Pressed {
    /// Centreline distance at the end of every step (µm).
    d: Vec<f64>,
    /// z of B's midpoint at the end (µm).
    z_b: f64,
    /// Largest sideways (x, y) drift of B's midpoint (µm).
    drift: f64,
    /// Lid stress at the end (Pa).
    lid_stress: f64,
}

/// Presses B onto A with the lid at σ0 = F/S for `steps` steps, B starting at height `z_b0`
/// and the lid at `h0`, with lid stiffness `k_lid` and attenuation `alpha`.
fn press(force: f64, steps: usize, z_b0: f64, h0: f64, k_lid: f64, alpha: f64) -> Pressed {
    let area = PI * RADIUS * RADIUS;
    let toml = format!(
        r#"
[run]
seed = 1
dt = 0.0005
duration = {duration}
sample_interval = 0.0005
threads = 1

[medium]
viscosity = 0.1
kT = 0.0

[solver]
tolerance = 1e-12

[piston]
radius = {RADIUS}
initial_height = {h0}
confine_stiffness = {k_lid}

[lid]
stress = {stress}
attenuation = {alpha}
max_step = 0.002

[filament]
rigidity = 0.04
radius = 0.005
segmentation = 0.03
max_length = 0.3
growth_speed = 0.0
depolymerization_speed = 0.0

[[filaments]]
minus_end = [-0.02, 0.0, {Z_A}]
direction = [1.0, 0.0, 0.0]
length = 0.04
anchored = true

[[filaments]]
minus_end = [0.0, -0.02, {z_b0}]
direction = [0.0, 1.0, 0.0]
length = 0.04

[steric]
stiffness = {K}
"#,
        duration = steps as f64 * 0.0005,
        stress = force / area,
    );
    let (scene, _) = Scene::from_toml_str(&toml, "steric crossing").expect("valid scene");
    let mut sim = Simulation::new(scene);
    assert_eq!(sim.world.filaments.len(), 2);
    assert!(sim.world.filaments.iter().all(|f| f.vertex_count == 2));
    let mut d = Vec::with_capacity(steps);
    let mut drift: f64 = 0.0;
    for _ in 0..steps {
        sim.step().expect("numerics");
        let x = &sim.world.positions;
        let (_, _, d2) = closest_points(&x[0], &x[1], &x[2], &x[3]);
        d.push(d2.sqrt());
        let mid = (x[2] + x[3]) * 0.5;
        drift = drift.max(mid.x.abs()).max(mid.y.abs());
    }
    let x = &sim.world.positions;
    Pressed {
        d,
        z_b: 0.5 * (x[2].z + x[3].z),
        drift,
        lid_stress: sim.last_report().lid_stress,
    }
}

fn check_equilibrium(force: f64) {
    let clock = std::time::Instant::now();
    // B over-pressed by 0.2·F/K; the lid touching it with force F
    let z_b0 = Z_A + CONTACT - 1.2 * force / K;
    let h0 = z_b0 - force / (2.0 * K_STIFF_LID);
    let p = press(force, 400, z_b0, h0, K_STIFF_LID, 0.05);
    let expected = CONTACT - force / K;
    let d = *p.d.last().unwrap();
    let tail = &p.d[p.d.len() - 50..];
    let spread = tail.iter().cloned().fold(f64::MIN, f64::max)
        - tail.iter().cloned().fold(f64::MAX, f64::min);
    eprintln!(
        "steric F = {force} pN: d = {:.6} nm (d* = {:.6} nm, error {:.2e} nm), last-50 spread \
         {spread:.1e} µm, lid stress {:.4} Pa (σ0 {:.4}), drift {:.1e} µm, {:.2} s",
        d * 1e3,
        expected * 1e3,
        (d - expected) * 1e3,
        p.lid_stress,
        force / (PI * RADIUS * RADIUS),
        p.drift,
        clock.elapsed().as_secs_f64()
    );
    assert!(
        (d - expected).abs() <= 1e-3 * force / K,
        "F = {force} pN: d = {d} µm, d* = {expected} µm"
    );
    assert!(
        spread <= 1e-9,
        "F = {force} pN: not converged, spread {spread} µm"
    );
    assert!(
        p.drift <= 1e-9,
        "F = {force} pN: B drifted sideways by {} µm",
        p.drift
    );
}

/// F = 5 pN → d* = 9.0 nm.
#[test]
fn crossing_pair_settles_at_d_star_5_pn() {
    check_equilibrium(5.0);
}

/// F = 20 pN → d* = 6.0 nm.
#[test]
fn crossing_pair_settles_at_d_star_20_pn() {
    check_equilibrium(20.0);
}

/// F = 40 pN → d* = 2.0 nm.
#[test]
fn crossing_pair_settles_at_d_star_40_pn() {
    check_equilibrium(40.0);
}

/// Above the barrier 2r·K = 50 pN there is no equilibrium with B above A. With the reference
/// lid stiffness (K_c = 1000 pN/µm) and σ0 = 60 pN/S, B starts just touching A with the lid
/// 36 nm + F/K below it (an initial press of 2·K_c·(F/K + 0.036) = 96 pN, of which the contact
/// takes K/(K + 2K_c) ≈ 70 pN within the first step): B is pushed through A and ends below it,
/// clear of it. (The soft lid also rests on the clamped A, which only adds to σ_top; this case
/// checks the barrier, not the controller.)
#[test]
fn crossing_pair_passes_through_above_the_50_pn_barrier() {
    let force = 60.0;
    let z_b0 = Z_A + CONTACT;
    let h0 = z_b0 - force / K - 1.2 * force / (2.0 * K_SOFT_LID);
    let p = press(force, 400, z_b0, h0, K_SOFT_LID, 1.0);
    let d = *p.d.last().unwrap();
    let min_d = p.d.iter().cloned().fold(f64::MAX, f64::min);
    eprintln!(
        "steric F = 60 pN: B ends at z = {:.4} µm (A at {Z_A}), final d = {:.2} nm, closest \
         approach {:.2} nm",
        p.z_b,
        d * 1e3,
        min_d * 1e3
    );
    assert!(
        p.z_b < Z_A - CONTACT,
        "B did not pass through A: z_B = {}",
        p.z_b
    );
    assert!(d >= CONTACT, "B still overlaps A after passing: d = {d}");
}
