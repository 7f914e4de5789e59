//! The linear algebra of the implicit step.
//!
//! - `banded/*`: one filament's 3n×3n block, built as the engine's mechanics builds
//!   it (γ_v/dt·I + bending + axial penalty), for n = 11 (0.3 µm) and n = 34 (≈1 µm) vertices:
//!   assembly, Cholesky factorisation, the two triangular solves, and factor + solve.
//! - `cg/*`: `solver::cg::solve` on a representative steric-coupled system: the filament blocks
//!   of BENCHMARKS.md's bench scene (N = 250, 1000) plus a Hookean contact K_steric·(wᵀu)²/2 along
//!   the common normal of every pair of segments of different filaments closer than 2r, spread
//!   on the four vertices by the closest-point weights (the form of docs/method.md §9.1). The
//!   preconditioner is block-Jacobi (an exact banded Cholesky solve per filament block, contacts
//!   within a filament included); point-Jacobi is tried too and timed only if it converges. Right-hand side: Brownian
//!   forces. Tolerance and iteration cap are the scene defaults (`[solver]`).
//!
//! `cargo bench --bench solver`.

mod common;

use actinet::engine::mechanics::{axial_stiffness, StepConstants, HALF_BANDWIDTH};
use actinet::model::filament::vertices_for;
use actinet::physics::steric::closest_points;
use actinet::physics::{axial, bending, drag};
use actinet::rng::{self, Purpose};
use actinet::scene::{Scene, SolverParams};
use actinet::solver::cg::{self, CgParams, CgWorkspace};
use actinet::solver::BandedSpd;
use criterion::{
    criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use nalgebra::Vector3;
use std::hint::black_box;
use std::time::Duration;

/// Step constants of a scene, as `Simulation` derives them (walls left out unless asked).
fn constants(scene: &Scene, walls: bool) -> StepConstants {
    let walls =
        scene
            .piston
            .as_ref()
            .filter(|_| walls)
            .map(|p| actinet::physics::confinement::Walls {
                radius: p.radius,
                lid: p.initial_height,
                stiffness: p.confine_stiffness,
            });
    StepConstants {
        dt: scene.run.dt,
        kt: scene.medium.kt,
        viscosity: scene.medium.viscosity,
        radius: scene.filament.radius,
        rigidity: scene.filament.rigidity,
        walls,
        contact_iterations: scene.solver.contact_iterations,
        contact_stiffness: scene.piston.as_ref().map_or(0.0, |p| p.confine_stiffness)
            + scene.steric.as_ref().map_or(0.0, |s| s.stiffness),
        cg: CgParams {
            tolerance: scene.solver.tolerance,
            max_iterations: scene.solver.max_iterations,
        },
        brownian_tolerance: scene.solver.brownian_tolerance,
        relaxation: scene.solver.relaxation,
    }
}

/// The block of one filament (γ_v/dt·I + bending + axial penalty), as the engine's mechanics builds it.
fn filament_block(pos: &[Vector3<f64>], length: f64, c: &StepConstants, band: &mut BandedSpd) {
    let n = pos.len();
    let b = length / (n - 1) as f64;
    let gamma = drag::vertex_drag(length, n as u32, c.radius, c.viscosity);
    let ka = axial_stiffness(c, gamma, b);
    band.reset(3 * n, HALF_BANDWIDTH);
    for i in 0..3 * n {
        band.add(i, i, gamma / c.dt);
    }
    bending::add_stiffness(n, b, c.rigidity, band);
    axial::add_stiffness(pos, ka, band);
}

/// A gently bent filament of `n` vertices at spacing `b`.
fn chain(n: usize, b: f64) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|i| {
            let s = i as f64 * b;
            Vector3::new(s, 0.002 * (9.0 * s).sin(), 0.001 * (5.0 * s).cos())
        })
        .collect()
}

fn banded(c: &mut Criterion) {
    // criterion draws its plots with this crate's plotters, which has no system fonts
    actinet::plot::register_font();
    let (scene, _) = common::bench_scene(1000, 1);
    let k = constants(&scene, false);
    let ds = scene.filament.segmentation;
    let mut group = c.benchmark_group("banded");
    for length in [0.3, 0.99] {
        let n = vertices_for(length, ds) as usize;
        let pos = chain(n, length / (n - 1) as f64);
        let mut block = BandedSpd::default();
        filament_block(&pos, length, &k, &mut block);
        let mut factor = block.clone();
        factor.factorize().expect("SPD");
        let rhs: Vec<f64> = (0..3 * n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut x = rhs.clone();
        group.throughput(Throughput::Elements(n as u64));

        let mut scratch = BandedSpd::default();
        group.bench_function(BenchmarkId::new("assemble", n), |b| {
            b.iter(|| filament_block(black_box(&pos), length, &k, &mut scratch))
        });
        group.bench_function(BenchmarkId::new("factorize", n), |b| {
            b.iter_batched_ref(
                || block.clone(),
                |m| m.factorize().expect("SPD"),
                BatchSize::SmallInput,
            )
        });
        group.bench_function(BenchmarkId::new("solve", n), |b| {
            b.iter(|| {
                x.copy_from_slice(&rhs);
                factor.solve_factored(black_box(&mut x));
            })
        });
        group.bench_function(BenchmarkId::new("factorize+solve", n), |b| {
            b.iter_batched_ref(
                || (block.clone(), rhs.clone()),
                |(m, v)| {
                    m.factorize().expect("SPD");
                    m.solve_factored(v);
                },
                BatchSize::SmallInput,
            )
        });
        group.bench_function(BenchmarkId::new("assemble+factorize+solve", n), |b| {
            b.iter(|| {
                filament_block(black_box(&pos), length, &k, &mut scratch);
                scratch.factorize().expect("SPD");
                x.copy_from_slice(&rhs);
                scratch.solve_factored(&mut x);
            })
        });
    }
    group.finish();
}

/// The steric-coupled system of a bench scene: per-filament blocks (with the intra-filament
/// parts of the contacts) and the inter-filament couplings, 3×3 blocks coeff·n nᵀ.
struct CoupledSystem {
    /// Offset (in coordinates) and matrix block of each filament.
    blocks: Vec<(usize, BandedSpd)>,
    /// Cholesky factors of `blocks` (the block-Jacobi preconditioner).
    factors: Vec<BandedSpd>,
    /// Inverse diagonal (the point-Jacobi preconditioner).
    inv_diag: Vec<f64>,
    /// (vertex p, vertex q, K·w_p·w_q, n): the block (p, q) and its transpose.
    couplings: Vec<(usize, usize, f64, Vector3<f64>)>,
    contacts: usize,
    rhs: Vec<f64>,
}

impl CoupledSystem {
    fn build(n: u32) -> CoupledSystem {
        let (scene, _) = common::bench_scene(n, 1);
        let k = constants(&scene, false);
        let stiffness = scene.steric.as_ref().map_or(5000.0, |s| s.stiffness);
        let contact = 2.0 * scene.filament.radius;
        let world = actinet::engine::setup::initial_world(&scene);
        let pos = &world.positions;
        let mut blocks = Vec::new();
        let mut owner = vec![0usize; pos.len()];
        let mut rhs = vec![0.0; 3 * pos.len()];
        for (fi, f) in world.filaments.iter().enumerate() {
            let r = f.range();
            let mut band = BandedSpd::default();
            filament_block(&pos[r.clone()], f.length, &k, &mut band);
            blocks.push((3 * r.start, band));
            owner[r.clone()].iter_mut().for_each(|o| *o = fi);
            let gamma = drag::vertex_drag(f.length, f.vertex_count, k.radius, k.viscosity);
            let mut noise = rng::stream(1, Purpose::Thermal, f.id);
            let slice = &mut rhs[3 * r.start..3 * r.end];
            rng::fill_gaussian(&mut noise, slice);
            let amp = (2.0 * k.kt * gamma / k.dt).sqrt();
            slice.iter_mut().for_each(|x| *x *= amp);
        }
        // segments (first vertex index), brute force over pairs of different filaments
        let segments: Vec<usize> = world
            .filaments
            .iter()
            .flat_map(|f| f.range().start..f.range().end - 1)
            .collect();
        let reach = scene.filament.segmentation * 4.0 / 3.0 + contact;
        let mut couplings = Vec::new();
        let mut contacts = 0;
        for (ai, &a) in segments.iter().enumerate() {
            let mid_a = (pos[a] + pos[a + 1]) * 0.5;
            for &b in &segments[ai + 1..] {
                if owner[b] == owner[a] {
                    continue;
                }
                let mid_b = (pos[b] + pos[b + 1]) * 0.5;
                if (mid_a - mid_b).norm_squared() > reach * reach {
                    continue;
                }
                let (s, t, _) = closest_points(&pos[a], &pos[a + 1], &pos[b], &pos[b + 1]);
                let pa = pos[a] * (1.0 - s) + pos[a + 1] * s;
                let pb = pos[b] * (1.0 - t) + pos[b + 1] * t;
                let d = (pa - pb).norm();
                if d >= contact || d == 0.0 {
                    continue;
                }
                contacts += 1;
                let normal = (pa - pb) / d;
                let verts = [(a, 1.0 - s), (a + 1, s), (b, -(1.0 - t)), (b + 1, -t)];
                for (i, &(p, wp)) in verts.iter().enumerate() {
                    for &(q, wq) in &verts[..=i] {
                        let coeff = stiffness * wp * wq;
                        if owner[p] == owner[q] {
                            let (fi, o) = (owner[p], blocks[owner[p]].0 / 3);
                            let band = &mut blocks[fi].1;
                            let (lp, lq) = (p - o, q - o);
                            for x in 0..3 {
                                for y in 0..3 {
                                    if lp != lq || y <= x {
                                        band.add(
                                            3 * lp + x,
                                            3 * lq + y,
                                            coeff * normal[x] * normal[y],
                                        );
                                    }
                                }
                            }
                        } else {
                            couplings.push((p, q, coeff, normal));
                        }
                    }
                }
            }
        }
        let mut factors = Vec::with_capacity(blocks.len());
        let mut inv_diag = vec![0.0; rhs.len()];
        for (o, band) in &blocks {
            for i in 0..band.dim() {
                inv_diag[o + i] = 1.0 / band.get(i, i);
            }
            let mut f = band.clone();
            f.factorize().expect("filament block is SPD");
            factors.push(f);
        }
        CoupledSystem {
            blocks,
            factors,
            inv_diag,
            couplings,
            contacts,
            rhs,
        }
    }

    fn apply(&self, x: &[f64], y: &mut [f64]) {
        for (o, band) in &self.blocks {
            let d = band.dim();
            band.mul(&x[*o..o + d], &mut y[*o..o + d]);
        }
        for &(p, q, coeff, n) in &self.couplings {
            let xp = n.x * x[3 * p] + n.y * x[3 * p + 1] + n.z * x[3 * p + 2];
            let xq = n.x * x[3 * q] + n.y * x[3 * q + 1] + n.z * x[3 * q + 2];
            for a in 0..3 {
                y[3 * p + a] += coeff * n[a] * xq;
                y[3 * q + a] += coeff * n[a] * xp;
            }
        }
    }

    fn block_jacobi(&self, r: &[f64], z: &mut [f64]) {
        z.copy_from_slice(r);
        for ((o, _), f) in self.blocks.iter().zip(&self.factors) {
            f.solve_factored(&mut z[*o..o + f.dim()]);
        }
    }

    fn point_jacobi(&self, r: &[f64], z: &mut [f64]) {
        for ((z, r), d) in z.iter_mut().zip(r).zip(&self.inv_diag) {
            *z = r * d;
        }
    }
}

fn conjugate_gradient(c: &mut Criterion) {
    // criterion draws its plots with this crate's plotters, which has no system fonts
    actinet::plot::register_font();
    let defaults = SolverParams::default();
    let params = CgParams {
        tolerance: defaults.tolerance,
        max_iterations: defaults.max_iterations,
    };
    let mut group = c.benchmark_group("cg");
    // a solve takes tens to hundreds of milliseconds: one per sample
    group.sampling_mode(SamplingMode::Flat);
    for n in [250, 1000] {
        let sys = CoupledSystem::build(n);
        let dim = sys.rhs.len();
        let mut x = vec![0.0; dim];
        let mut ws = CgWorkspace::default();
        group.throughput(Throughput::Elements((dim / 3) as u64));
        type Precond = fn(&CoupledSystem, &[f64], &mut [f64]);
        let preconds: [(&str, Precond); 2] = [
            ("block_jacobi", CoupledSystem::block_jacobi),
            ("point_jacobi", CoupledSystem::point_jacobi),
        ];
        for (name, precond) in preconds {
            x.fill(0.0);
            let info = cg::solve(
                params,
                &sys.rhs,
                &mut x,
                &mut ws,
                |v, out| sys.apply(v, out),
                |r, z| precond(&sys, r, z),
            );
            println!(
                "cg N={n}: {} vertices, {} segment contacts (d < 2r), {} coupling blocks; \
                 {name}: {} iterations, relative residual {:.2e}, converged {}",
                dim / 3,
                sys.contacts,
                sys.couplings.len(),
                info.iterations,
                info.relative_residual,
                info.converged
            );
            if info.converged {
                // iterations a looser stopping rule would need (the C++ engine stops at a
                // max-norm residual of 0.05 × the smallest Brownian displacement)
                let counts: Vec<String> = [1e-2, 1e-3, 1e-4, 1e-5]
                    .iter()
                    .map(|&tolerance| {
                        x.fill(0.0);
                        let p = CgParams {
                            tolerance,
                            ..params
                        };
                        let i = cg::solve(
                            p,
                            &sys.rhs,
                            &mut x,
                            &mut ws,
                            |v, out| sys.apply(v, out),
                            |r, z| precond(&sys, r, z),
                        );
                        format!("{tolerance:.0e}: {}", i.iterations)
                    })
                    .collect();
                println!(
                    "cg N={n} {name}: iterations at looser tolerances: {}",
                    counts.join(", ")
                );
            }
            // timing a solve that does not converge says nothing
            if !info.converged {
                continue;
            }
            group.bench_function(BenchmarkId::new(name, n), |b| {
                b.iter(|| {
                    x.fill(0.0);
                    cg::solve(
                        params,
                        black_box(&sys.rhs),
                        &mut x,
                        &mut ws,
                        |v, out| sys.apply(v, out),
                        |r, z| precond(&sys, r, z),
                    )
                })
            });
        }
        group.bench_function(BenchmarkId::new("matvec", n), |b| {
            let mut y = vec![0.0; dim];
            b.iter(|| sys.apply(black_box(&sys.rhs), &mut y))
        });
        group.bench_function(BenchmarkId::new("block_jacobi_apply", n), |b| {
            let mut z = vec![0.0; dim];
            b.iter(|| sys.block_jacobi(black_box(&sys.rhs), &mut z))
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    targets = banded, conjugate_gradient
}
criterion_main!(benches);
