//! The numerical AFM (integral lid controller), docs/model.md §4e.
//!
//! Bed: N anchored, straight, vertical, non-growing filaments (growth_speed = v_dep = 0) with
//! their tips at the same height z_t inside the lid, kT = 0. Clamped and inextensible, the tips
//! cannot move, so only the tip vertices touch the lid and σ_top = N·K_c·(z_t − h)/S is exactly
//! linear in the lid height h: the load path is rigid, K_path = N·K_c, and the controller
//! h ← h + (σ_top − σ0)·S/(α·K_c) maps the error e = σ_top − σ0 to (1 − g)·e with g = N/α.
//! Everything here is deterministic; tolerances are rounding-level.

use crate::common::{run, sim};
use actinet::engine::Simulation;
use std::f64::consts::PI;

const K_C: f64 = 1000.0;
const RADIUS: f64 = 0.5;
const AREA: f64 = PI * RADIUS * RADIUS;
/// Tip height of the bed (µm).
const TIP: f64 = 0.2;
/// Filament length (µm): 4 vertices, segment 33 nm, so a tip penetration below 33 nm leaves
/// every other vertex under the lid.
const LENGTH: f64 = 0.1;

/// The bed: `n` filaments on a circle of radius 0.3 µm (one on the axis when n = 1), the lid at
/// `TIP − p0` (its floor), the target load `force` pN, attenuation `alpha`, cap `max_step`.
fn bed(n: usize, p0: f64, force: f64, alpha: f64, max_step: f64) -> Simulation {
    let mut s = format!(
        "[run]\nseed = 1\ndt = 5e-4\nsample_interval = 5e-4\n[medium]\nkT = 0\nviscosity = 0.1\n\
         [piston]\nradius = {RADIUS}\ninitial_height = {}\nconfine_stiffness = {K_C}\n\
         [lid]\nstress = {}\nattenuation = {alpha}\nmax_step = {max_step}\n\
         [filament]\nrigidity = 0.04\nmax_length = inf\ngrowth_speed = 0\n\
         depolymerization_speed = 0\n",
        TIP - p0,
        force / AREA
    );
    for i in 0..n {
        let (x, y) = if n == 1 {
            (0.0, 0.0)
        } else {
            let a = 2.0 * PI * i as f64 / n as f64;
            (0.3 * a.cos(), 0.3 * a.sin())
        };
        s += &format!(
            "[[filaments]]\nminus_end = [{x}, {y}, {}]\ndirection = [0, 0, 1]\nlength = {LENGTH}\n\
             anchored = true\n",
            TIP - LENGTH
        );
    }
    sim(&s)
}

/// Lid stress σ_top of each of `steps` steps (Pa), asserting the tips never move (< 1e-14 µm).
fn errors(sim: &mut Simulation, steps: usize, target: f64) -> Vec<f64> {
    let tips0: Vec<f64> = tip_heights(sim);
    let e = (0..steps)
        .map(|_| sim.step().expect("numerics").lid_stress - target)
        .collect();
    for (a, b) in tips0.iter().zip(tip_heights(sim)) {
        assert!((a - b).abs() < 1e-14, "a clamped tip moved by {}", a - b);
    }
    e
}

/// One anchored vertical filament growing (thermal, f0 = 1.68 pN) into the lid from 2.5 nm
/// inside it, the lid at its floor `h0`; `lid` holds the keys of `[lid]`.
fn growing_filament(h0: f64, lid: &str) -> Simulation {
    sim(&format!(
        "[run]\nseed = 7\ndt = 5e-4\nsample_interval = 5e-4\n[medium]\nkT = 0.0042\nviscosity = 0.1\n\
         [piston]\nradius = {RADIUS}\ninitial_height = {h0}\nconfine_stiffness = {K_C}\n\
         [lid]\n{lid}[filament]\nrigidity = 0.04\nmax_length = inf\ngrowth_speed = 1\n\
         depolymerization_speed = 0.1\ngrowth_force = 1.68\n\
         [[filaments]]\nminus_end = [0, 0, {}]\ndirection = [0, 0, 1]\nlength = {LENGTH}\n\
         anchored = true\n",
        h0 + 0.0025 - LENGTH
    ))
}

/// Σ(σ_top − σ0) and Σ|σ_top − σ0| (Pa) over the next `steps` steps, σ0 = `target`.
fn stress_errors(sim: &mut Simulation, steps: usize, target: f64) -> (f64, f64) {
    let (mut sum, mut abs_sum) = (0.0, 0.0);
    for _ in 0..steps {
        let e = sim.step().expect("numerics").lid_stress - target;
        sum += e;
        abs_sum += e.abs();
    }
    (sum, abs_sum)
}

fn tip_heights(sim: &Simulation) -> Vec<f64> {
    sim.world
        .filaments
        .iter()
        .map(|f| sim.world.positions[f.range().end - 1].z)
        .collect()
}

/// §2e error map e_{n+1} = (1 − g)·e_n, g = N/α, for the table's rigid-bed cases: 1 contact
/// with α = 1 (deadbeat), α = 2 (0.5), α = 5 (0.8); 3 contacts with α = 2 (g = 1.5, oscillating
/// at −0.5); 10 contacts with α = 10 (deadbeat) and α = 5 (g = 2, marginal: −1). Ratios of
/// successive errors are asserted to 1e-9 while |e| > 1e-4 Pa (σ rounding there ≤ 1e-10
/// relative), deadbeat cases to |e_1| < 1e-9·|e_0|. The lid starts 20 nm below the tips
/// (e_0 = 8 pN·N/S, no clipping: max_step = 1 µm).
#[test]
fn error_shrinks_by_one_minus_g() {
    for (n, alpha) in [
        (1, 1.0),
        (1, 2.0),
        (1, 5.0),
        (3, 2.0),
        (10, 10.0),
        (10, 5.0),
    ] {
        let g = n as f64 / alpha;
        // equilibrium penetration 12 nm (12 pN per filament): deep enough that the overshoot
        // (g − 1)·8 nm of the oscillating cases never lifts the lid off the tips
        let p_star = 0.012;
        let force = n as f64 * K_C * p_star;
        let mut s = bed(n, 0.02, force, alpha, 1.0);
        let e = errors(&mut s, 80, force / AREA);
        let e0 = n as f64 * K_C * (0.02 - p_star) / AREA;
        assert!((e[0] / e0 - 1.0).abs() < 1e-9, "e0 = {} vs {e0}", e[0]);
        if (g - 1.0).abs() < 1e-15 {
            println!(
                "N = {n}, α = {alpha}: deadbeat, e1/e0 = {:.2e}",
                e[1] / e[0]
            );
            assert!(
                e[1..].iter().all(|x| x.abs() < 1e-9 * e0),
                "not deadbeat: {:?}",
                &e[..3]
            );
            continue;
        }
        let ratios: Vec<f64> = e
            .windows(2)
            .take_while(|w| w[1].abs() > 1e-4)
            .map(|w| w[1] / w[0])
            .collect();
        let worst = ratios
            .iter()
            .map(|r| (r - (1.0 - g)).abs())
            .fold(0.0, f64::max);
        println!(
            "N = {n}, α = {alpha}: g = {g}, {} ratios, first {:.12}, worst |Δ| {worst:.1e}",
            ratios.len(),
            ratios[0]
        );
        assert!(ratios.len() >= 10.min(e.len() - 1));
        assert!(worst < 1e-9, "N = {n}, α = {alpha}: ratio off by {worst}");
        // §2e identity 2 at the end: Σ penetrations = σ_top·S/K_c (one contact per filament)
        let h = s.world.lid_height.unwrap() - e.last().unwrap() * AREA / (alpha * K_C);
        let pen: f64 = s.world.positions.iter().map(|p| (p.z - h).max(0.0)).sum();
        let sigma = s.last_report().lid_stress;
        assert!(
            (pen - sigma * AREA / K_C).abs() < 1e-12,
            "Σ penetration {pen}"
        );
    }
}

/// §2e: with α = 1 a rigid bed of 10 contacts has g = 10, beyond the stability bound g < 2. Only
/// δz_max bounds the lid, and it settles into the cap-limited 2-cycle: every step is clipped,
/// δz alternates exactly between +δz_max and −δz_max, and σ_top alternates with peak-to-peak
/// N·K_c·δz_max/S = 25.46 Pa (asserted to 1e-9 Pa), centred within ±(1 − 2/g)·N·K_c·δz_max/(2S)
/// of σ0 (any 2-cycle with both moves clipped).
#[test]
fn unstable_bed_settles_into_max_step_cycle() {
    let (n, alpha, m) = (10, 1.0, 0.002);
    let force = n as f64 * K_C * 0.005; // 50 pN, p* = 5 nm
    let mut s = bed(n, 0.01, force, alpha, m);
    run(&mut s, 20);
    let c0 = s.counters().lid_clipped_steps;
    let target = force / AREA;
    let mut h = vec![s.world.lid_height.unwrap()];
    let mut sigma = Vec::new();
    for _ in 0..200 {
        sigma.push(s.step().expect("numerics").lid_stress);
        h.push(s.world.lid_height.unwrap());
    }
    assert_eq!(
        s.counters().lid_clipped_steps - c0,
        200,
        "every step must be clipped"
    );
    let swing = n as f64 * K_C * m / AREA;
    for (k, w) in h.windows(2).enumerate() {
        let dz = w[1] - w[0];
        assert!((dz.abs() - m).abs() < 1e-15, "step {k}: δz = {dz}");
        if k > 0 {
            assert!(
                dz * (h[k] - h[k - 1]) < 0.0,
                "δz does not alternate at step {k}"
            );
        }
    }
    for w in sigma.windows(2) {
        assert!(
            ((w[0] - w[1]).abs() - swing).abs() < 1e-9,
            "σ swing {}",
            w[0] - w[1]
        );
    }
    let centre = 0.5 * (sigma[0] + sigma[1]) - target;
    let g = n as f64 / alpha;
    println!("limit cycle: σ swing {swing:.6} Pa, centre offset {centre:.6} Pa");
    assert!(centre.abs() <= (1.0 - 2.0 / g) * swing / 2.0 + 1e-9);
}

/// §2e exact identity 1: with no clipping and no floor, Σ_{k<n}(σ_top,k − σ0) =
/// α·K_c·(h_n − h_0)/S. Checked with one growing anchored filament (v0 = 1, v_dep = 0.1,
/// f0 = 1.68) with thermal noise (kT = 0.0042, seed 7), σ0 = 1 pN/S, α = 1.5, over 1000 steps,
/// to 1e-9 relative of Σ|σ_top − σ0| (rounding of 1000 additions). max_step = 0.01 µm keeps
/// thermal kicks of the tip from clipping a lid move (the identity holds only unclipped, which
/// is asserted). (Identity 2 is checked on the
/// bed in `error_shrinks_by_one_minus_g`: here growth moves the tip after σ_top is measured.)
#[test]
fn integral_identity_with_growing_filament() {
    let (alpha, force) = (1.5, 1.0);
    let h0 = 0.2;
    // the tip starts 2.5 nm inside: σ_top > σ0, so the lid rises from its floor at step 0
    let mut s = growing_filament(
        h0,
        &format!(
            "stress = {}\nattenuation = {alpha}\nmax_step = 0.01\n",
            force / AREA
        ),
    );
    let target = force / AREA;
    let (sum, abs_sum) = stress_errors(&mut s, 1000, target);
    let c = s.counters();
    assert_eq!(
        (c.lid_clipped_steps, c.lid_floor_steps),
        (0, 0),
        "clipped or floored"
    );
    let rhs = alpha * K_C * (s.world.lid_height.unwrap() - h0) / AREA;
    println!("Σ(σ − σ0) = {sum:.12} Pa, α·K·Δh/S = {rhs:.12} Pa");
    assert!(
        (sum - rhs).abs() < 1e-9 * abs_sum.max(1.0),
        "identity 1: {sum} vs {rhs}"
    );
    assert!(
        s.world.lid_height.unwrap() > h0 + 0.1,
        "the filament should have pushed the lid"
    );
}

/// `lid.control = "force"` on the rigid bed: the lid solves its own backward-Euler step
/// against the wall force, so the load settles on σ0 without clip or chatter even where the
/// AFM law is unstable (10 contacts at α = 1, g = 10). From 20 nm inside the tips the error
/// shrinks each step by (ζ/dt)/(ζ/dt + N·K) (a monotone, non-oscillating decay); after 5
/// steps σ_top = σ0 to 1e-9 relative, and every step's error keeps its sign.
#[test]
fn force_lid_settles_on_the_target_without_chatter() {
    for n in [1, 3, 10] {
        let force = n as f64 * K_C * 0.012;
        let mut s = bed(n, 0.02, force, 1.0, 1e-4);
        s = sim(&s
            .scene()
            .to_resolved_toml()
            .replace("control = \"afm\"", "control = \"force\""));
        let target = force / AREA;
        let e = errors(&mut s, 40, target);
        assert!(
            e.iter().all(|x| *x >= -1e-9 * target),
            "N = {n}: the error changed sign {:?}",
            &e[..4]
        );
        assert!(
            e[5..].iter().all(|x| x.abs() < 1e-9 * target),
            "N = {n}: not settled {:?}",
            &e[..6]
        );
        assert_eq!(s.counters().lid_clipped_steps, 0);
    }
}

/// `lid.control = "force"` with a filament growing into the lid at kT > 0: after every lid
/// step F = σ0·S + ζ·Δz/dt, so over any run that never floors the lid
/// Σ_steps (σ_top − σ0)·S = ζ·(h_end − h_start)/dt exactly (rounding-level), and the mean load
/// exceeds σ0 by only ζ·v/S.
#[test]
fn force_lid_holds_sigma0_plus_its_drag_on_a_growing_filament() {
    let force = 1.0;
    let h0 = 0.2;
    let drag = 0.01;
    let mut s = growing_filament(
        h0,
        &format!(
            "stress = {}\ncontrol = \"force\"\ndrag = {drag}\n",
            force / AREA
        ),
    );
    let target = force / AREA;
    let steps = 2000;
    let (sum, abs_sum) = stress_errors(&mut s, steps, target);
    let c = s.counters();
    assert_eq!((c.lid_clipped_steps, c.lid_floor_steps), (0, 0));
    let rise = s.world.lid_height.unwrap() - h0;
    let rhs = drag * rise / 5e-4 / AREA;
    println!(
        "Σ(σ − σ0) = {sum:.12} Pa, ζ·Δh/(dt·S) = {rhs:.12} Pa; mean load {:.6} of σ0",
        1.0 + sum / (steps as f64 * target)
    );
    assert!(rise > 0.1, "the filament should have pushed the lid");
    assert!(
        (sum - rhs).abs() < 1e-9 * abs_sum.max(1.0),
        "{sum} vs {rhs}"
    );
    assert!((sum / (steps as f64 * target)).abs() < 0.01);
}
