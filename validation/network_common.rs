//! Shared network runs of the network suites (`network.rs`): a small piston (R = 0.2 µm,
//! S = 0.1257 µm², kS = 80 s⁻¹) with every other parameter at its reference value
//! (docs/model.md §3, infinite stall force), at two stresses with the same seed.
//!
//! A network step costs tens of µs per vertex, so each run is made once per test binary
//! (`OnceLock`) and everything the suites assert is recorded along the way: per-step growth
//! and bookkeeping checks, per-sample observables, and the largest steric overlap among
//! non-bonded segment pairs at every step, found by an all-pairs sweep independent of the
//! engine's contact grid.

#![allow(dead_code)]

use actinet::engine::coupling::junction_segment;
use actinet::engine::simulation::{Counters, Observables};
use actinet::engine::Simulation;
use actinet::model::World;
use actinet::physics::steric::closest_points;
use actinet::scene::Scene;
use std::collections::HashMap;
use std::sync::OnceLock;
use std::time::Instant;

/// Piston radius of the network runs (µm).
pub const RADIUS: f64 = 0.2;
/// Simulated time of each network run (s).
pub const DURATION: f64 = 1.2;
/// Master seed shared by both runs (so their nucleator creation is identical).
pub const SEED: u64 = 11;
/// σ0 = 50 pN/S_ref (Pa), the seed paper's lowest stress.
pub const LOW_STRESS: f64 = 63.66;
/// σ0 = 1000 pN/S_ref (Pa), the seed paper's highest growing stress.
pub const HIGH_STRESS: f64 = 1273.2;
/// Steps between two samples (0.01 s at dt = 5e-4 s).
pub const SAMPLE_EVERY: u64 = 20;
/// Upper edges of the overlap histogram bins (µm); the last bin is [5 nm, 2r].
pub const OVERLAP_BINS: [f64; 8] = [0.0001, 0.0005, 0.001, 0.002, 0.003, 0.005, 0.0075, 0.01];

/// The scene of a network run: reference parameters, small piston, loose CG tolerance.
pub fn network_toml(stress: f64, seed: u64, duration: f64) -> String {
    format!(
        r#"
[run]
seed = {seed}
dt = 0.0005
duration = {duration}
sample_interval = 0.01
threads = 1

[medium]
viscosity = 0.1
kT = 0.0042

[solver]
tolerance = 1e-4

[piston]
radius = {RADIUS}
initial_height = 0.1
confine_stiffness = 1000.0

[lid]
stress = {stress}
attenuation = 1.0
max_step = 0.002

[filament]
rigidity = 0.04
radius = 0.005
segmentation = 0.03
max_length = 0.3
growth_speed = 1.0
depolymerization_speed = 0.1
growth_force = inf
initial_count = 5

[steric]
stiffness = 5000.0

[nucleators]
surface_rate = 636.6
diffusion = 0.1
binding_rate = 1000.0
binding_range = 0.01
nucleation_rate = 1000.0
branch_angle = 70.0
angular_stiffness = 0.5
"#
    )
}

/// Parses and validates a scene written inline; panics with the error otherwise.
pub fn scene(toml: &str) -> Scene {
    match Scene::from_toml_str(toml, "network validation scene") {
        Ok((s, _)) => s,
        Err(e) => panic!("invalid validation scene: {e}\n{toml}"),
    }
}

/// One sample (every 0.01 s).
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub obs: Observables,
    /// Nucleators created so far (the id the next one gets).
    pub created: u64,
    /// Nucleator records held by the world.
    pub held: u64,
    /// Σ_i min(ℓm, ℓ_i(birth) + vm·(t − t_i)) over the filaments, from their birth times and
    /// birth lengths (ℓm for primers, `nucleators.initial_length` for daughters).
    pub predicted_length: f64,
    /// Filaments with t − t_i ≥ (ℓm − ℓ_init)/vm that are not at exactly ℓm and capped.
    pub old_not_capped: u64,
    /// Filaments born within the last (ℓm − ℓ_init)/vm.
    pub young: u64,
}

/// One growth step seen from outside.
#[derive(Debug, Clone, Copy, Default)]
pub struct StepGrowth {
    /// Filaments below ℓm at the start of the step.
    pub growing: u32,
    /// Filaments created during the step.
    pub born: u32,
    /// Measured change of the polymer length (µm).
    pub dl: f64,
    /// Σ_growing min(vm·dt, ℓm − ℓ) + Σ_born min(ℓm, ℓ_init + vm·dt) (µm).
    pub expected: f64,
}

/// Everything a network run recorded.
#[derive(Debug, Clone)]
pub struct NetworkRun {
    pub stress: f64,
    pub seed: u64,
    /// kS (s⁻¹).
    pub creation_rate: f64,
    pub max_length: f64,
    pub initial_length: f64,
    /// vm = v0 − v_dep (µm/s).
    pub vm: f64,
    pub dt: f64,
    pub contact: f64,
    pub steric_stiffness: f64,
    pub initial_filaments: u64,
    pub samples: Vec<Sample>,
    pub steps: Vec<StepGrowth>,
    /// Creation time of every nucleator, in id order: the end of the step that made it (s).
    pub creation_times: Vec<f64>,
    /// Largest |ℓ_new − expected| of one filament in one step (µm).
    pub max_filament_growth_error: f64,
    /// Steps where N ≠ N0 + N_AA, or FF + AF + AA ≠ created.
    pub count_violations: u64,
    /// Largest overlaps 2r − d among non-bonded segment pairs, at the end of every step.
    pub step_overlaps: Vec<Overlaps>,
    /// All positive pair overlaps of every step, binned by [`OVERLAP_BINS`]: established pairs.
    pub established_histogram: [u64; 8],
    /// The same for pairs involving a newborn daughter's only segment.
    pub newborn_histogram: [u64; 8],
    /// Wall-clock seconds of the run (including the measurements).
    pub wall_seconds: f64,
    pub counters: Counters,
}

impl NetworkRun {
    /// Index of the sample at time `t` (s).
    pub fn sample_at(&self, t: f64) -> &Sample {
        let i = (t / (self.dt * SAMPLE_EVERY as f64)).round() as usize;
        let s = &self.samples[i - 1];
        assert!((s.obs.time - t).abs() < 1e-9, "no sample at {t}");
        s
    }
}

/// Bonded segment pairs the engine excludes from steric contacts: segments of one filament,
/// and a daughter's first segment against the mother segments next to its junction.
pub fn bonded(world: &World, fa: usize, la: usize, fb: usize, lb: usize) -> bool {
    if fa == fb {
        return true;
    }
    let junction = |d: usize, m: usize| -> Option<usize> {
        let link = world.filaments[d].branch?;
        let mi = world.filament_index(link.mother)?;
        if mi != m {
            return None;
        }
        let mf = &world.filaments[mi];
        Some(junction_segment(mf.length, mf.vertex_count, link.arclength).0 as usize)
    };
    let near = |lm: usize, j: usize| lm + 1 >= j && lm <= j + 1;
    (la == 0 && junction(fa, fb).is_some_and(|j| near(lb, j)))
        || (lb == 0 && junction(fb, fa).is_some_and(|j| near(la, j)))
}

/// Largest overlaps found at one instant (µm).
#[derive(Debug, Clone, Copy, Default)]
pub struct Overlaps {
    /// Over pairs where neither segment is a newborn daughter's only segment.
    pub established: f64,
    /// Over pairs involving the only segment of a daughter not yet resampled (2 vertices,
    /// ℓ < 4/3·segmentation): it starts on its mother's axis, so anything touching the mother
    /// there overlaps it from birth, and for ℓ < √(k_θ/K) = 10 nm its angular spring
    /// (k_θ/ℓ²) is stiffer than the steric spring.
    pub newborn: f64,
}

/// Overlaps 2r − d > 0 of all non-bonded segment pairs (sweep and prune along x, then the
/// exact closest points): the largest of each class, and every positive one added to the
/// histogram of its class ([`OVERLAP_BINS`]).
pub fn overlaps(
    world: &World,
    contact: f64,
    established: &mut [u64; 8],
    newborn: &mut [u64; 8],
) -> Overlaps {
    struct Seg {
        lo: [f64; 3],
        hi: [f64; 3],
        f: usize,
        l: usize,
        v: usize,
        newborn: bool,
    }
    let mut segs = Vec::with_capacity(world.positions.len());
    for (fi, f) in world.filaments.iter().enumerate() {
        for k in 0..(f.vertex_count - 1) as usize {
            let v = f.first as usize + k;
            let (p, q) = (world.positions[v], world.positions[v + 1]);
            segs.push(Seg {
                lo: [p.x.min(q.x), p.y.min(q.y), p.z.min(q.z)],
                hi: [p.x.max(q.x), p.y.max(q.y), p.z.max(q.z)],
                f: fi,
                l: k,
                v,
                newborn: f.branch.is_some() && f.vertex_count == 2,
            });
        }
    }
    segs.sort_by(|a, b| a.lo[0].total_cmp(&b.lo[0]));
    let mut out = Overlaps::default();
    for i in 0..segs.len() {
        let a = &segs[i];
        for b in &segs[i + 1..] {
            if b.lo[0] > a.hi[0] + contact {
                break;
            }
            if (1..3).any(|k| b.lo[k] > a.hi[k] + contact || a.lo[k] > b.hi[k] + contact) {
                continue;
            }
            if bonded(world, a.f, a.l, b.f, b.l) {
                continue;
            }
            let x = &world.positions;
            let (_, _, d2) = closest_points(&x[a.v], &x[a.v + 1], &x[b.v], &x[b.v + 1]);
            let overlap = contact - d2.sqrt();
            if overlap > 0.0 {
                let (largest, hist) = if a.newborn || b.newborn {
                    (&mut out.newborn, &mut *newborn)
                } else {
                    (&mut out.established, &mut *established)
                };
                *largest = largest.max(overlap);
                let bin = OVERLAP_BINS
                    .iter()
                    .position(|&e| overlap < e)
                    .unwrap_or(OVERLAP_BINS.len() - 1);
                hist[bin] += 1;
            }
        }
    }
    out
}

/// Runs the network scene at `stress` and records everything the suites assert.
pub fn run_network(stress: f64, seed: u64, duration: f64) -> NetworkRun {
    let clock = Instant::now();
    let sc = scene(&network_toml(stress, seed, duration));
    let np = sc.nucleators.clone().expect("nucleators");
    let fp = sc.filament.clone();
    let piston = sc.piston.clone().expect("piston");
    let (dt, lm, linit) = (sc.run.dt, fp.max_length, np.initial_length);
    let vm = fp.growth_speed - fp.depolymerization_speed;
    let contact = 2.0 * fp.radius;
    let nsteps = sc.steps();
    let mut sim = Simulation::new(sc);
    let n0 = sim.world.filaments.len() as u64;
    let mut rec = NetworkRun {
        stress,
        seed,
        creation_rate: np.surface_rate * piston.area(),
        max_length: lm,
        initial_length: linit,
        vm,
        dt,
        contact,
        steric_stiffness: 5000.0,
        initial_filaments: n0,
        samples: Vec::new(),
        steps: Vec::new(),
        creation_times: Vec::new(),
        max_filament_growth_error: 0.0,
        count_violations: 0,
        step_overlaps: Vec::new(),
        established_histogram: [0; 8],
        newborn_histogram: [0; 8],
        wall_seconds: 0.0,
        counters: Counters::default(),
    };
    for step in 1..=nsteps {
        let before: HashMap<u64, (f64, bool)> = sim
            .world
            .filaments
            .iter()
            .map(|f| (f.id, (f.length, f.capped)))
            .collect();
        let l_before = sim.world.polymer_length();
        sim.step()
            .unwrap_or_else(|e| panic!("σ0 = {stress} Pa, step {step}: {e}"));
        let w = &sim.world;
        let mut g = StepGrowth {
            dl: w.polymer_length() - l_before,
            ..StepGrowth::default()
        };
        for f in &w.filaments {
            let expected = match before.get(&f.id) {
                Some(&(l, true)) => l,
                Some(&(l, false)) => {
                    g.growing += 1;
                    g.expected += (vm * dt).min(lm - l);
                    (l + vm * dt).min(lm)
                }
                None => {
                    g.born += 1;
                    g.expected += (linit + vm * dt).min(lm);
                    (linit + vm * dt).min(lm)
                }
            };
            rec.max_filament_growth_error = rec
                .max_filament_growth_error
                .max((f.length - expected).abs());
        }
        rec.steps.push(g);
        let o = sim.observables();
        let created = w.next_nucleator_id;
        while (rec.creation_times.len() as u64) < created {
            rec.creation_times.push(step as f64 * dt);
        }
        if o.filaments != n0 + o.nucleators_branched
            || o.nucleators_free + o.nucleators_bound + o.nucleators_branched != created
        {
            rec.count_violations += 1;
        }
        let m = overlaps(
            w,
            contact,
            &mut rec.established_histogram,
            &mut rec.newborn_histogram,
        );
        rec.step_overlaps.push(m);
        if step % SAMPLE_EVERY == 0 {
            let t = o.time;
            let growth_time = (lm - linit) / vm;
            let mut predicted = 0.0;
            let (mut old_not_capped, mut young) = (0, 0);
            for f in &w.filaments {
                let l0 = if f.branch.is_some() { linit } else { lm };
                predicted += lm.min(l0 + vm * (t - f.birth_time));
                if t - f.birth_time >= growth_time + dt {
                    if !(f.capped && f.length == lm) {
                        old_not_capped += 1;
                    }
                } else {
                    young += 1;
                }
            }
            rec.samples.push(Sample {
                obs: o,
                created,
                held: w.nucleators.len() as u64,
                predicted_length: predicted,
                old_not_capped,
                young,
            });
        }
    }
    rec.counters = sim.counters();
    rec.wall_seconds = clock.elapsed().as_secs_f64();
    eprintln!(
        "network run σ0 = {stress} Pa, seed {seed}, {duration} s: {:.1} s wall, {} vertex-steps",
        rec.wall_seconds, rec.counters.vertex_steps
    );
    rec
}

static LOW: OnceLock<NetworkRun> = OnceLock::new();
static HIGH: OnceLock<NetworkRun> = OnceLock::new();

/// The shared run at σ0 = 63.66 Pa.
pub fn low() -> &'static NetworkRun {
    LOW.get_or_init(|| run_network(LOW_STRESS, SEED, DURATION))
}

/// The shared run at σ0 = 1273.2 Pa.
pub fn high() -> &'static NetworkRun {
    HIGH.get_or_init(|| run_network(HIGH_STRESS, SEED, DURATION))
}

/// Both shared runs, made in parallel if neither exists yet.
pub fn both() -> (&'static NetworkRun, &'static NetworkRun) {
    std::thread::scope(|s| {
        let l = s.spawn(low);
        let h = high();
        (l.join().expect("low-stress run"), h)
    })
}
