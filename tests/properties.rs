//! Property tests of the physics terms, the stepper, the scene format and the random streams.
//!
//! * forces are minus the gradient of the energy (central finite differences) for bending,
//!   the axial penalty and the piston walls;
//! * bending and axial energies are invariant under rigid motions, the wall energy under
//!   rotations about the piston axis;
//! * after every `Simulation::step` all segments have their target length;
//! * scenes round-trip through `to_resolved_toml`;
//! * a filament's thermal stream does not depend on the other filaments, and results do not
//!   depend on `run.threads`.
//!
//! Case counts are set explicitly (not from `PROPTEST_CASES`) to keep the suite fast.

use actinet::engine::Simulation;
use actinet::physics::confinement::Walls;
use actinet::physics::{axial, bending, drag};
use actinet::scene::Scene;
use nalgebra::{Rotation3, Unit, Vector3};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

type V3 = Vector3<f64>;

const EPS: f64 = f64::EPSILON;

// ------------------------------------------------------------------------------------------
// strategies

/// A random chain: `n` vertices, nominal segment `b`, each segment of length b·[0.5, 1.5]
/// turning by a random amount (`spread` 0 gives a straight chain), starting anywhere in the
/// unit box. Returns (positions, b).
fn chain() -> impl Strategy<Value = (Vec<V3>, f64)> {
    (3usize..=16, 0.005f64..0.2, 0.0f64..1.5)
        .prop_flat_map(|(n, b, spread)| {
            (
                Just(b),
                Just(spread),
                prop::array::uniform3(-1.0f64..1.0),
                prop::array::uniform3(-1.0f64..1.0),
                prop::collection::vec((prop::array::uniform3(-1.0f64..1.0), 0.5f64..1.5), n - 1),
            )
        })
        .prop_map(|(b, spread, start, dir0, steps)| {
            let mut dir = V3::from(dir0);
            dir = if dir.norm() > 1e-3 {
                dir.normalize()
            } else {
                V3::z()
            };
            let mut pos = vec![V3::from(start)];
            for (turn, stretch) in steps {
                let d = dir + V3::from(turn) * spread;
                if d.norm() > 1e-3 {
                    dir = d.normalize();
                }
                let next = pos[pos.len() - 1] + dir * (b * stretch);
                pos.push(next);
            }
            (pos, b)
        })
}

/// Log-uniform in [lo, hi].
fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.ln()..hi.ln()).prop_map(f64::exp)
}

/// A random rigid motion: rotation (axis, angle) and translation.
fn rigid_motion() -> impl Strategy<Value = (Rotation3<f64>, V3)> {
    (
        prop::array::uniform3(-1.0f64..1.0),
        -std::f64::consts::PI..std::f64::consts::PI,
        prop::array::uniform3(-2.0f64..2.0),
    )
        .prop_filter("axis not degenerate", |(a, _, _)| {
            V3::from(*a).norm() > 1e-3
        })
        .prop_map(|(axis, angle, t)| {
            (
                Rotation3::from_axis_angle(&Unit::new_normalize(V3::from(axis)), angle),
                V3::from(t),
            )
        })
}

// ------------------------------------------------------------------------------------------
// finite differences

/// Checks `forces == −∇energy` at `pos` by central differences with step `h`. The tolerance is
/// `rtol` of the largest force component, plus `floor` (pN), plus the rounding error of the
/// difference quotient (a few ε of the energy over h).
fn check_gradient(
    pos: &[V3],
    energy: impl Fn(&[V3]) -> f64,
    forces: &[V3],
    h: f64,
    rtol: f64,
    floor: f64,
) -> Result<(), TestCaseError> {
    let fmax = forces
        .iter()
        .flat_map(|f| f.iter().copied())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let mut p = pos.to_vec();
    for i in 0..pos.len() {
        for a in 0..3 {
            let x = pos[i][a];
            p[i][a] = x + h;
            let e_plus = energy(&p);
            let x_plus = p[i][a];
            p[i][a] = x - h;
            let e_minus = energy(&p);
            let x_minus = p[i][a];
            p[i][a] = x;
            let fd = (e_plus - e_minus) / (x_plus - x_minus);
            let rounding = 16.0 * pos.len() as f64 * EPS * e_plus.abs().max(e_minus.abs()) / h;
            let tol = rtol * fmax + floor + rounding;
            let err = (fd + forces[i][a]).abs();
            prop_assert!(
                err <= tol,
                "vertex {i} coordinate {a}: -dE/dx = {} but force = {} (error {err:e} > tol {tol:e})",
                -fd,
                forces[i][a]
            );
        }
    }
    Ok(())
}

/// Largest coordinate magnitude of a set of points (for rounding bounds).
fn magnitude(pos: &[V3]) -> f64 {
    pos.iter()
        .flat_map(|p| p.iter().copied())
        .fold(1e-300f64, |m, x| m.max(x.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn bending_force_is_minus_gradient((pos, b) in chain(), kappa in log_uniform(1e-4, 1.0)) {
        let mut f = vec![V3::zeros(); pos.len()];
        bending::add_forces(&pos, b, kappa, &mut f);
        // the energy is quadratic: central differences are exact up to rounding
        check_gradient(
            &pos,
            |p| bending::energy(p, b, kappa),
            &f,
            1e-6 * b,
            1e-6,
            1e-9 * kappa / (b * b),
        )?;
    }

    #[test]
    fn axial_force_is_minus_gradient((pos, b) in chain(), k in log_uniform(1.0, 1e8)) {
        let mut f = vec![V3::zeros(); pos.len()];
        axial::add_forces(&pos, b, k, &mut f);
        check_gradient(&pos, |p| axial::energy(p, b, k), &f, 1e-6 * b, 1e-6, 1e-9 * k * b)?;
    }

    #[test]
    fn wall_force_is_minus_gradient(
        radius in 0.05f64..2.0,
        lid in 0.05f64..3.0,
        k in log_uniform(1.0, 1e5),
        u in prop::array::uniform3(0.0f64..1.0),
    ) {
        let walls = Walls { radius, lid, stiffness: k };
        let p = V3::new(
            (3.0 * u[0] - 1.5) * radius,
            (3.0 * u[1] - 1.5) * radius,
            (2.0 * u[2] - 0.5) * lid,
        );
        let h = 1e-7 * radius.min(lid);
        // stay away from the kinks of the piecewise-quadratic potential
        let margin = 1e3 * h;
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        prop_assume!(p.z.abs() > margin && (p.z - lid).abs() > margin);
        prop_assume!((rho - radius).abs() > margin);
        let f = [walls.force(&p)];
        check_gradient(&[p], |q| walls.energy(&q[0]), &f, h, 1e-6, 1e-12 * k * radius)?;
    }

    #[test]
    fn bending_energy_is_invariant_under_rigid_motions(
        (pos, b) in chain(),
        kappa in log_uniform(1e-4, 1.0),
        (rot, t) in rigid_motion(),
    ) {
        let moved: Vec<V3> = pos.iter().map(|x| rot * x + t).collect();
        let e0 = bending::energy(&pos, b, kappa);
        let e1 = bending::energy(&moved, b, kappa);
        // rounding: each second difference s_i = x_{i-1} − 2x_i + x_{i+1} is off by at most
        // ~8ε·M (M the largest coordinate), so E = c/2·Σ|s|² moves by c·Σ|s|·δ + c/2·n·δ²
        let c = kappa / (b * b * b);
        let delta = 8.0 * EPS * (magnitude(&pos) + magnitude(&moved)) * 3f64.sqrt();
        let sum_s: f64 = pos.windows(3).map(|w| (w[0] - 2.0 * w[1] + w[2]).norm()).sum();
        let tol = 1e-12 * e0 + c * (sum_s * delta + pos.len() as f64 * delta * delta);
        prop_assert!((e1 - e0).abs() <= tol, "E = {e0:e} before, {e1:e} after (tol {tol:e})");
    }

    #[test]
    fn axial_energy_is_invariant_under_rigid_motions(
        (pos, b) in chain(),
        k in log_uniform(1.0, 1e8),
        (rot, t) in rigid_motion(),
    ) {
        let moved: Vec<V3> = pos.iter().map(|x| rot * x + t).collect();
        let e0 = axial::energy(&pos, b, k);
        let e1 = axial::energy(&moved, b, k);
        let delta = 4.0 * EPS * (magnitude(&pos) + magnitude(&moved)) * 3f64.sqrt();
        let sum_e: f64 = pos.windows(2).map(|w| ((w[1] - w[0]).norm() - b).abs()).sum();
        let tol = 1e-12 * e0 + k * (sum_e * delta + pos.len() as f64 * delta * delta);
        prop_assert!((e1 - e0).abs() <= tol, "E = {e0:e} before, {e1:e} after (tol {tol:e})");
    }

    #[test]
    fn wall_energy_is_invariant_under_rotations_about_z(
        radius in 0.05f64..2.0,
        lid in 0.05f64..3.0,
        k in log_uniform(1.0, 1e5),
        points in prop::collection::vec(prop::array::uniform3(0.0f64..1.0), 1..20),
        angle in -std::f64::consts::PI..std::f64::consts::PI,
    ) {
        let walls = Walls { radius, lid, stiffness: k };
        let pts: Vec<V3> = points
            .iter()
            .map(|u| V3::new(
                (3.0 * u[0] - 1.5) * radius,
                (3.0 * u[1] - 1.5) * radius,
                (2.0 * u[2] - 0.5) * lid,
            ))
            .collect();
        let (s, c) = angle.sin_cos();
        let rotated: Vec<V3> =
            pts.iter().map(|p| V3::new(c * p.x - s * p.y, s * p.x + c * p.y, p.z)).collect();
        let e0: f64 = pts.iter().map(|p| walls.energy(p)).sum();
        let e1: f64 = rotated.iter().map(|p| walls.energy(p)).sum();
        // z is untouched; ρ moves by a few ε·ρ, so each side-wall term by K·|ρ − R|·δ + K·δ²
        let delta = 8.0 * EPS * magnitude(&pts);
        let side: f64 = pts
            .iter()
            .map(|p| k * (((p.x * p.x + p.y * p.y).sqrt() - radius).abs() * delta + delta * delta))
            .sum();
        let tol = 1e-12 * e0 + side;
        prop_assert!((e1 - e0).abs() <= tol, "E = {e0:e} before, {e1:e} after (tol {tol:e})");
    }
}

// ------------------------------------------------------------------------------------------
// random free scenes

/// How the filaments of a random scene change length.
#[derive(Debug, Clone, Copy)]
enum Growth {
    /// growth_speed = depolymerization_speed = 0.
    Off,
    /// Net growth (v0 > v_dep), never reaching max_length within the test.
    Grow { v0: f64, vdep: f64 },
    /// Only depolymerisation: filaments shrink, lose vertices, may vanish.
    Shrink { vdep: f64 },
}

#[derive(Debug, Clone)]
struct FilamentSpec {
    minus_end: [f64; 3],
    direction: [f64; 3],
    length: f64,
    anchored: bool,
}

#[derive(Debug, Clone)]
struct FreeScene {
    seed: u64,
    kt: f64,
    viscosity: f64,
    rigidity: f64,
    segmentation: f64,
    growth: Growth,
    /// dt as a fraction of the largest dt that keeps the thermal step below 0.1 segment.
    dt_fraction: f64,
    filaments: Vec<FilamentSpec>,
}

fn growth() -> impl Strategy<Value = Growth> {
    prop_oneof![
        Just(Growth::Off),
        (0.1f64..10.0, 0.0f64..1.0).prop_map(|(v0, frac)| Growth::Grow {
            v0,
            vdep: v0 * frac * 0.9
        }),
        (0.1f64..10.0).prop_map(|vdep| Growth::Shrink { vdep }),
    ]
}

fn filament_spec(segmentation: f64) -> impl Strategy<Value = FilamentSpec> {
    (
        prop::array::uniform3(-2.0f64..2.0),
        prop::array::uniform3(-1.0f64..1.0),
        0.0f64..1.0,
        any::<bool>(),
    )
        .prop_filter("direction not degenerate", |(_, d, _, _)| {
            V3::from(*d).norm() > 1e-2
        })
        .prop_map(move |(minus_end, direction, frac, anchored)| {
            // from a third of a segment (2 vertices) up to 1 µm (up to 100 segments)
            let shortest = 0.3 * segmentation;
            FilamentSpec {
                minus_end,
                direction,
                length: shortest + frac * (1.0 - shortest),
                anchored,
            }
        })
}

fn free_scene(max_filaments: usize) -> impl Strategy<Value = FreeScene> {
    (
        any::<u64>(),
        prop_oneof![Just(0.0), log_uniform(1e-4, 0.02)],
        log_uniform(0.01, 1.0),
        log_uniform(1e-3, 1.0),
        0.01f64..0.1,
        growth(),
        log_uniform(0.02, 1.0),
    )
        .prop_flat_map(
            move |(seed, kt, viscosity, rigidity, segmentation, growth, dt_fraction)| {
                prop::collection::vec(filament_spec(segmentation), 1..=max_filaments).prop_map(
                    move |filaments| FreeScene {
                        seed,
                        kt,
                        viscosity,
                        rigidity,
                        segmentation,
                        growth,
                        dt_fraction,
                        filaments,
                    },
                )
            },
        )
}

impl FreeScene {
    /// dt such that the rms thermal displacement per step, sqrt(2kT·dt/γ_v), is at most
    /// 0.1 segment for the lightest vertex of the scene, times `dt_fraction`, at most 1 ms.
    fn dt(&self) -> f64 {
        let radius = 0.005;
        let gamma_min = self
            .filaments
            .iter()
            .map(|f| {
                let n = actinet::model::filament::vertices_for(f.length, self.segmentation);
                drag::vertex_drag(f.length, n, radius, self.viscosity)
            })
            .fold(f64::INFINITY, f64::min);
        let b = self.segmentation;
        let limit = if self.kt > 0.0 {
            (0.1 * b).powi(2) * gamma_min / (2.0 * self.kt)
        } else {
            1e-3
        };
        self.dt_fraction * limit.min(1e-3)
    }

    fn toml(&self) -> String {
        self.toml_with_dt(self.dt())
    }

    fn toml_with_dt(&self, dt: f64) -> String {
        let (v0, vdep) = match self.growth {
            Growth::Off => (0.0, 0.0),
            Growth::Grow { v0, vdep } => (v0, vdep),
            Growth::Shrink { vdep } => (0.0, vdep),
        };
        let mut s = format!(
            "[run]\nseed = {}\ndt = {dt:?}\nduration = {:?}\nsample_interval = {dt:?}\n\n\
             [medium]\nkT = {:?}\nviscosity = {:?}\n\n\
             [filament]\nrigidity = {:?}\nsegmentation = {:?}\nradius = 0.005\n\
             max_length = 100.0\ngrowth_speed = {v0:?}\ndepolymerization_speed = {vdep:?}\n",
            self.seed as i64 & i64::MAX,
            100.0 * dt,
            self.kt,
            self.viscosity,
            self.rigidity,
            self.segmentation,
        );
        for f in &self.filaments {
            s += &filament_toml(f);
        }
        s
    }
}

fn filament_toml(f: &FilamentSpec) -> String {
    format!(
        "\n[[filaments]]\nminus_end = {:?}\ndirection = {:?}\nlength = {:?}\nanchored = {}\n",
        f.minus_end, f.direction, f.length, f.anchored
    )
}

fn parse(text: &str) -> Scene {
    match Scene::from_toml_str(text, "generated.toml") {
        Ok((s, _)) => s,
        Err(e) => panic!("generated scene rejected: {e}\n{text}"),
    }
}

/// Largest |segment − b|/b over all filaments, b = length/(n − 1).
fn segment_error(sim: &Simulation) -> (f64, u64) {
    let w = &sim.world;
    let mut worst = (0.0f64, 0);
    for f in &w.filaments {
        let b = f.segment_length();
        for s in w.positions[f.range()].windows(2) {
            let e = ((s[1] - s[0]).norm() - b).abs() / b;
            if e > worst.0 {
                worst = (e, f.id);
            }
        }
    }
    worst
}

fn bits(p: &[V3]) -> Vec<[u64; 3]> {
    p.iter()
        .map(|v| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()])
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn segment_lengths_stay_at_target(scene in free_scene(4)) {
        let text = scene.toml();
        let mut sim = Simulation::new(parse(&text));
        for k in 1..=30 {
            if let Err(e) = sim.step() {
                return Err(TestCaseError::fail(format!("step {k} failed: {e}\n{text}")));
            }
            let (err, id) = segment_error(&sim);
            prop_assert!(
                err <= 1e-9,
                "after step {k}: filament {id} has a segment off its target by {err:e} (relative)\n{text}"
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// A free filament (no piston, no steric: nothing couples filaments) follows the same
    /// trajectory, bit for bit, whether or not other filaments exist: its thermal stream is its
    /// own. It is listed first so that its id (0) is the same in both scenes.
    #[test]
    fn thermal_stream_is_independent_of_other_filaments(
        scene in free_scene(1),
        others in prop::collection::vec(filament_spec(0.05), 1..6),
    ) {
        let mut scene = scene;
        scene.kt = scene.kt.max(1e-3);
        let alone = scene.clone();
        scene.filaments.extend(others);
        // one dt for both, small enough for the lightest vertex of the crowded scene
        let dt = scene.dt();
        let (alone, crowded) = (alone.toml_with_dt(dt), scene.toml_with_dt(dt));
        let mut a = Simulation::new(parse(&alone));
        let mut b = Simulation::new(parse(&crowded));
        for k in 1..=15 {
            a.step().map_err(|e| TestCaseError::fail(format!("step {k}: {e}")))?;
            b.step().map_err(|e| TestCaseError::fail(format!("step {k}: {e}")))?;
        }
        prop_assume!(!a.world.filaments.is_empty());
        let (fa, fb) = (&a.world.filaments[0], &b.world.filaments[0]);
        prop_assert_eq!(fa.id, 0);
        prop_assert_eq!(fb.id, 0);
        prop_assert_eq!(fa.length.to_bits(), fb.length.to_bits());
        prop_assert_eq!(
            bits(&a.world.positions[fa.range()]),
            bits(&b.world.positions[fb.range()])
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// The state after a few dozen steps of a piston scene (lid, walls, growth, thermal noise,
    /// several filaments; the anchored one grows into the lid within the run) is bit-identical for run.threads = 1, 2, 3 and 0 (all cores).
    #[test]
    fn results_do_not_depend_on_threads(
        seed in 0u64..1_000_000,
        count in 2u32..10,
        stress in 0.0f64..2000.0,
        kt in 0.0f64..0.01,
    ) {
        let base = format!(
            "[run]\nseed = {seed}\ndt = 0.0005\n\n[medium]\nkT = {kt:?}\n\n\
             [piston]\nradius = 0.3\ninitial_height = 0.1\n\n[lid]\nstress = {stress:?}\n\n\
             [filament]\nmax_length = 0.3\ninitial_count = {count}\n\n\
             [[filaments]]\nminus_end = [0.0, 0.0, 0.0]\ndirection = [0.1, 0.0, 1.0]\n\
             length = 0.09\nanchored = true\n"
        );
        let mut reference: Option<(u64, Vec<[u64; 3]>)> = None;
        for threads in [1, 2, 3, 0] {
            let (s, _) = Scene::from_toml_with_overrides(
                &base,
                "threads.toml",
                &[format!("run.threads={threads}")],
            )
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert_eq!(s.run.threads, threads);
            let mut sim = Simulation::new(s);
            for k in 1..=60 {
                sim.step().map_err(|e| TestCaseError::fail(format!("step {k}: {e}")))?;
            }
            if threads == 1 {
                // the scene must exercise the lid contact, or this test proves little
                prop_assert!(sim.last_report().lid_stress > 0.0 || sim.world.lid_height > Some(0.1));
            }
            let got = (sim.world.digest(), bits(&sim.world.positions));
            match &reference {
                None => reference = Some(got),
                Some(r) => prop_assert!(*r == got, "run.threads = {threads} differs from 1"),
            }
        }
    }
}

// ------------------------------------------------------------------------------------------
// scene round trip

/// A random valid scene as TOML text: every section and key optional, values inside their
/// valid ranges, the cross-key rules respected.
fn scene_text() -> impl Strategy<Value = String> {
    let run = (
        prop_oneof![
            Just(None),
            (0u64..=i64::MAX as u64).prop_map(|s| Some(s.to_string())),
            (i64::MAX as u64 + 1..=u64::MAX).prop_map(|s| Some(format!("\"{s}\""))),
        ],
        log_uniform(1e-6, 1e-2),
        1u32..50,
        0u32..2000,
        prop::option::of(0u32..=64),
    )
        .prop_map(|(seed, dt, every, steps, threads)| {
            let mut s = String::from("[run]\n");
            if let Some(seed) = seed {
                s += &format!("seed = {seed}\n");
            }
            s += &format!(
                "dt = {dt:?}\nsample_interval = {:?}\nduration = {:?}\n",
                dt * every as f64,
                dt * steps as f64
            );
            if let Some(t) = threads {
                s += &format!("threads = {t}\n");
            }
            s
        });
    let medium = prop::option::of((log_uniform(1e-3, 10.0), 0.0f64..0.1)).prop_map(|m| match m {
        None => String::new(),
        Some((eta, kt)) => format!("[medium]\nviscosity = {eta:?}\nkT = {kt:?}\n"),
    });
    let solver = prop::option::of((log_uniform(1e-12, 1e-2), 1u32..10_000, 1u32..=100)).prop_map(
        |s| match s {
            None => String::new(),
            Some((tol, it, ci)) => format!(
                "[solver]\ntolerance = {tol:?}\nmax_iterations = {it}\ncontact_iterations = {ci}\n"
            ),
        },
    );
    let piston = prop::option::of((0.05f64..5.0, 0.01f64..5.0, log_uniform(1.0, 1e6)));
    let lid = prop::option::of((
        0.0f64..5000.0,
        log_uniform(0.1, 10.0),
        log_uniform(1e-4, 0.1),
    ));
    let filament = (
        log_uniform(1e-4, 1.0),
        0.001f64..0.01,
        0.02f64..0.1,
        prop_oneof![Just(f64::INFINITY), 0.05f64..2.0],
        0.0f64..5.0,
        0.0f64..1.0,
        0u8..3,
        prop_oneof![Just(f64::INFINITY), 0.1f64..10.0],
        0u32..20,
    );
    let filaments = prop::collection::vec(
        (
            prop::array::uniform3(-1.0f64..1.0),
            prop::array::uniform3(-1.0f64..1.0),
            0.01f64..1.0,
            prop::option::of(any::<bool>()),
        )
            .prop_filter("direction", |(_, d, _, _)| V3::from(*d).norm() > 1e-3),
        0..4,
    );
    let steric = prop::option::of(log_uniform(1.0, 1e6));
    let nucleators = prop::option::of((
        0.0f64..2000.0,
        0.0f64..1.0,
        0.0f64..5000.0,
        0.001f64..0.1,
        0.0f64..5000.0,
        1.0f64..179.0,
        0.0f64..5.0,
    ));
    let output = prop::option::of(any::<bool>());
    (
        run,
        medium,
        solver,
        (piston, lid),
        filament,
        filaments,
        (steric, nucleators, output),
    )
        .prop_map(
            |(run, medium, solver, (piston, lid), f, filaments, (steric, nuc, output))| {
                let mut s = run + &medium + &solver;
                let has_piston = piston.is_some();
                if let Some((r, h, k)) = piston {
                    s += &format!(
                        "[piston]\nradius = {r:?}\ninitial_height = {h:?}\nconfine_stiffness = {k:?}\n"
                    );
                    if let Some((stress, att, max)) = lid {
                        s += &format!(
                            "[lid]\nstress = {stress:?}\nattenuation = {att:?}\nmax_step = {max:?}\n"
                        );
                    }
                }
                let (kappa, radius, seg, lmax, v0, dep_frac, force_kind, force, count) = f;
                let vdep = v0 * dep_frac;
                s += &format!(
                    "[filament]\nrigidity = {kappa:?}\nradius = {radius:?}\nsegmentation = {seg:?}\n\
                     max_length = {lmax:?}\ngrowth_speed = {v0:?}\ndepolymerization_speed = {vdep:?}\n"
                );
                match force_kind {
                    1 => s += &format!("growth_force = {force:?}\n"),
                    2 if force.is_infinite() || (vdep > 0.0 && v0 > vdep) => {
                        s += &format!("stall_force = {force:?}\n")
                    }
                    _ => {}
                }
                if has_piston && lmax.is_finite() {
                    s += &format!("initial_count = {count}\n");
                }
                for (m, d, len, anchored) in filaments {
                    s += &format!(
                        "[[filaments]]\nminus_end = {m:?}\ndirection = {d:?}\nlength = {len:?}\n"
                    );
                    if let Some(a) = anchored {
                        s += &format!("anchored = {a}\n");
                    }
                }
                if let Some(k) = steric {
                    s += &format!("[steric]\nstiffness = {k:?}\n");
                }
                if let (true, Some((rate, diff, kon, ron, knuc, angle, stiff))) = (has_piston, nuc) {
                    s += &format!(
                        "[nucleators]\nsurface_rate = {rate:?}\ndiffusion = {diff:?}\n\
                         binding_rate = {kon:?}\nbinding_range = {ron:?}\n\
                         nucleation_rate = {knuc:?}\nbranch_angle = {angle:?}\n\
                         angular_stiffness = {stiff:?}\n"
                    );
                }
                if let Some(p) = output {
                    s += &format!("[output]\npositions = {p}\n");
                }
                s
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn scenes_round_trip_through_resolved_toml(text in scene_text()) {
        let first = parse(&text);
        let resolved = first.to_resolved_toml();
        let (second, _) = Scene::from_toml_str(&resolved, "resolved.toml")
            .map_err(|e| TestCaseError::fail(format!("resolved scene rejected: {e}\n{resolved}")))?;
        prop_assert_eq!(second.actinet_version.as_deref(), Some(actinet::VERSION));
        // resolution fills defaults, resolves stall_force into growth_force and stamps the
        // version: nothing else may change
        let mut expected = first.clone();
        expected.actinet_version = Some(actinet::VERSION.to_string());
        prop_assert_eq!(&second, &expected, "\n--- input\n{}\n--- resolved\n{}", text, resolved);
        prop_assert!(second.filament.stall_force.is_none());
        prop_assert!(second.filament.growth_force.is_some());
        let again = second.to_resolved_toml();
        prop_assert_eq!(&again, &resolved, "resolving twice changed the text");
    }
}

#[test]
fn shipped_scenes_round_trip() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).expect("scenes/") {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        seen += 1;
        let (s, _) = Scene::load(&path, &[]).unwrap_or_else(|e| panic!("{e}"));
        let resolved = s.to_resolved_toml();
        let (back, _) = Scene::from_toml_str(&resolved, "resolved.toml").unwrap();
        let mut expected = s.clone();
        expected.actinet_version = Some(actinet::VERSION.to_string());
        assert_eq!(back, expected, "{}", path.display());
        assert_eq!(back.to_resolved_toml(), resolved, "{}", path.display());
    }
    assert!(
        seen >= 2,
        "expected the shipped scenes in {}",
        dir.display()
    );
}
