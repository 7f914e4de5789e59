//! Brownian-ratchet growth against load, docs/model.md §4a (tests 1–3), with the lid-controller
//! bias of §2e (identity 1).
//!
//! Every test here is deterministic (kT = 0): the filaments are anchored (vertices 0 and 1
//! clamped), vertical (x = y = 0 exactly, so no lateral force ever arises and nothing can
//! buckle) and inextensible, so a tip moves only by growth. The tolerances are therefore
//! numerical, not statistical.
//!
//! The force–velocity law is v(f) = v0·exp(−f/f0) − v_dep with v0 = 1 µm/s, v_dep = 0.1 µm/s,
//! f0 = 1.68 pN, f_s = f0·ln(v0/v_dep) = 3.868 pN.
//!
//! Order of operations in one step (src/engine/simulation.rs): mechanics; growth with the tip
//! load K·(z_tip − h_n); σ_top measured after growth; then the lid moves by
//! (σ_top − σ0)·S/(α·K). At constant velocity v the measured force is therefore
//! F = F0 + α·K·v·dt (identity 1 of §2e) while the tip felt F − K·v·dt = F0 + (α − 1)·K·v·dt:
//! exactly the target load at α = 1.

use crate::common::{run, sim};
use actinet::engine::Simulation;
use std::f64::consts::PI;

const V0: f64 = 1.0;
const VDEP: f64 = 0.1;
const F0_GROWTH: f64 = 1.68;
const K_C: f64 = 1000.0;
const DT: f64 = 5e-4;
const RADIUS: f64 = 0.5;
const AREA: f64 = PI * RADIUS * RADIUS;
const LENGTH: f64 = 0.1;

/// Closed form v(f) (µm/s).
fn v_law(f: f64) -> f64 {
    V0 * (-f / F0_GROWTH).exp() - VDEP
}

/// f_s = f0·ln(v0/v_dep) = 3.868 pN.
fn stall_force() -> f64 {
    F0_GROWTH * (V0 / VDEP).ln()
}

fn filament_params() -> String {
    format!(
        "[filament]\nrigidity = 0.04\nradius = 0.005\nsegmentation = 0.03\nmax_length = inf\n\
         growth_speed = {V0}\ndepolymerization_speed = {VDEP}\ngrowth_force = {F0_GROWTH}\n"
    )
}

/// `n` anchored vertical filaments of length `LENGTH` + `extra[i]` on a circle of radius 0.25 µm
/// (one on the axis when n = 1), all with their minus end at `base`, pushing an AFM lid that holds
/// `force` pN (σ0 = force/S) with attenuation `alpha`. The lid starts at `h0` (its floor).
fn afm_scene(n: usize, extra: &[f64], base: f64, h0: f64, force: f64, alpha: f64) -> String {
    let mut s = format!(
        "[run]\nseed = 1\ndt = {DT}\nsample_interval = {DT}\n[medium]\nkT = 0\nviscosity = 0.1\n\
         [piston]\nradius = {RADIUS}\ninitial_height = {h0}\nconfine_stiffness = {K_C}\n\
         [lid]\nstress = {}\nattenuation = {alpha}\nmax_step = 0.002\n{}",
        force / AREA,
        filament_params()
    );
    for i in 0..n {
        let (x, y) = if n == 1 {
            (0.0, 0.0)
        } else {
            let a = 2.0 * PI * i as f64 / n as f64;
            (0.25 * a.cos(), 0.25 * a.sin())
        };
        s += &format!(
            "[[filaments]]\nminus_end = [{x}, {y}, {base}]\ndirection = [0, 0, 1]\nlength = {}\n\
             anchored = true\n",
            LENGTH + extra.get(i).copied().unwrap_or(0.0)
        );
    }
    s
}

/// Plus-end heights of all filaments (µm).
fn tips(sim: &Simulation) -> Vec<f64> {
    sim.world
        .filaments
        .iter()
        .map(|f| sim.world.positions[f.range().end - 1].z)
        .collect()
}

/// Steady growth against the lid: lid velocity over the window and mean measured lid force.
struct Steady {
    /// Lid velocity over the window (µm/s).
    v: f64,
    /// Mean σ_top·S over the window (pN).
    force: f64,
    /// Largest |tip height − lid height − mean penetration| over filaments at the end (µm).
    tip_spread: f64,
}

/// Runs `warmup` steps, then measures over `window` steps. Asserts the lid was neither clipped
/// nor at its floor during the window (identity 1 needs neither).
fn steady(sim: &mut Simulation, warmup: usize, window: usize) -> Steady {
    run(sim, warmup);
    let c0 = sim.counters();
    let h0 = sim.world.lid_height.unwrap();
    let mut sum = 0.0;
    for _ in 0..window {
        sum += sim.step().expect("numerics").lid_stress;
    }
    let c1 = sim.counters();
    assert_eq!(
        c1.lid_clipped_steps, c0.lid_clipped_steps,
        "lid clipped in the window"
    );
    assert_eq!(
        c1.lid_floor_steps, c0.lid_floor_steps,
        "lid at its floor in the window"
    );
    let h1 = sim.world.lid_height.unwrap();
    let t = tips(sim);
    let mean = t.iter().sum::<f64>() / t.len() as f64;
    Steady {
        v: (h1 - h0) / (window as f64 * DT),
        force: sum / window as f64 * AREA,
        tip_spread: t.iter().map(|z| (z - mean).abs()).fold(0.0, f64::max),
    }
}

/// One clamped filament pushing the lid held at `force` (pN) with attenuation `alpha`. The tip
/// starts 20 nm deeper than the equilibrium penetration, so the lid first rises (clipped at
/// max_step for ~10 steps) and has 20 nm of headroom above its floor for loads beyond stall.
fn single(force: f64, alpha: f64) -> Steady {
    let h0 = 0.3;
    let p0 = force / K_C + 0.02;
    let mut s = sim(&afm_scene(1, &[], h0 + p0 - LENGTH, h0, force, alpha));
    // transient: ≤ 13 clipped steps, then the error contracts by (1 − 1/α) − K·dt·|v'(F)|, at
    // most 0.3 in magnitude for α = 1 and 0.5 for α = 2, per step: 150 steps bring it far below
    // 1e-15
    steady(&mut s, 150, 200)
}

/// §2a test 1 with the AFM lid as the force clamp: for each load F0 the lid (= tip) velocity
/// equals v(F0) — exactly at α = 1, v(F0 + (α − 1)·K·v·dt) otherwise — (deterministic: asserted
/// to 1e-9 µm/s, i.e. ≤ 1e-6 relative wherever |v| > 1e-3 µm/s). The lid measures after growth,
/// so the mean measured lid force F exceeds F0 by α·K·v·dt (§2e identity 1, asserted to
/// 1e-9 pN) while the tip feels F − K·v·dt.
#[test]
fn force_velocity_against_afm_lid() {
    for (force, alpha) in [
        (0.0, 1.0),
        (0.5, 1.0),
        (1.0, 1.0),
        (2.0, 1.0),
        (3.0, 1.0),
        (3.5, 1.0),
        (4.0, 1.0),
        (5.0, 1.0),
        (2.0, 2.0),
    ] {
        let m = single(force, alpha);
        // the lid measures after growth, so the tip felt the measured force less K·v·dt
        let expect = v_law(m.force - K_C * m.v * DT);
        // equivalently, the closed form at the target load (exact at α = 1)
        let at_target = v_law(force + (alpha - 1.0) * K_C * m.v * DT);
        let bias = m.force - force;
        println!(
            "F0 = {force} pN, α = {alpha}: v = {:.9} µm/s, v(F) = {expect:.9}, F = {:.9} pN, \
             bias {bias:.3e} vs αKv·dt {:.3e}",
            m.v,
            m.force,
            alpha * K_C * m.v * DT
        );
        assert!(
            (m.v - expect).abs() < 1e-9,
            "F0 = {force}: v = {} vs v(F − K·v·dt) = {expect}",
            m.v
        );
        assert!(
            (m.v - at_target).abs() < 1e-9,
            "F0 = {force}: v = {} vs v(F0 + (α − 1)·K·v·dt) = {at_target}",
            m.v
        );
        assert!(
            (bias - alpha * K_C * m.v * DT).abs() < 1e-9,
            "F0 = {force}: bias {bias}"
        );
    }
}

/// §2a: the lid velocity changes sign at f_s = f0·ln(v0/v_dep) = 3.868 pN. On the load grid
/// 0…5 pN, v is positive up to 3.5 pN and negative from 4 pN; bisection of the load on the sign
/// of v then locates the stall to 1e-4 pN. Asserted within 1% of f_s (REFERENCE tolerance); the
/// deterministic rule makes the bisection exact up to its bracket width.
#[test]
fn single_filament_stall_force() {
    let grid = [0.0, 0.5, 1.0, 2.0, 3.0, 3.5, 4.0, 5.0];
    let v: Vec<f64> = grid.iter().map(|&f| single(f, 1.0).v).collect();
    let k = v
        .iter()
        .position(|&x| x < 0.0)
        .expect("the filament never stalls");
    assert!(k > 0 && v[..k].iter().all(|&x| x > 0.0) && v[k..].iter().all(|&x| x < 0.0));
    assert_eq!((grid[k - 1], grid[k]), (3.5, 4.0));
    let (mut lo, mut hi) = (grid[k - 1], grid[k]);
    while hi - lo > 1e-4 {
        let mid = 0.5 * (lo + hi);
        if single(mid, 1.0).v > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let fs = 0.5 * (lo + hi);
    println!("stall at {fs:.5} pN (f_s = {:.5})", stall_force());
    assert!((fs / stall_force() - 1.0).abs() < 0.01, "stall at {fs} pN");
}

/// §2a test 2: growth into a fixed elastic wall (piston without [lid], lid fixed at
/// initial_height, K_c = 1000 pN/µm). The tip stalls at penetration δ_s = f_s/K_c = 3.868 nm
/// (asserted to 1e-6 relative), approached geometrically with the per-step factor
/// r = 1 − K_c·dt·v_dep/f0 = 0.97024 (the exact linearisation of p ← p + v(K_c·p)·dt at stall;
/// asserted, with the map's quadratic term, to 1e-6 of 1 − r), i.e. τ = dt/(1 − r) =
/// f0/(K_c·v_dep) = 16.8 ms (asserted to 1%). Note −dt/ln r = 16.55 ms: the continuous-time τ is
/// reached only as dt → 0 (offset dt/2).
#[test]
fn stall_against_fixed_wall() {
    let wall = 0.3;
    let text = format!(
        "[run]\nseed = 1\ndt = {DT}\nsample_interval = {DT}\n[medium]\nkT = 0\nviscosity = 0.1\n\
         [piston]\nradius = {RADIUS}\ninitial_height = {wall}\nconfine_stiffness = {K_C}\n{}\
         [[filaments]]\nminus_end = [0, 0, {}]\ndirection = [0, 0, 1]\nlength = {LENGTH}\n\
         anchored = true\n",
        filament_params(),
        wall - LENGTH - 0.005
    );
    let mut s = sim(&text);
    let delta_s = stall_force() / K_C;
    let mut pen = Vec::new();
    for _ in 0..2000 {
        s.step().expect("numerics");
        pen.push(tips(&s)[0] - wall);
    }
    assert_eq!(
        s.world.lid_height,
        Some(wall),
        "the wall must not move without [lid]"
    );
    let last = *pen.last().unwrap();
    println!(
        "penetration {:.9} nm (f_s/K = {:.9} nm)",
        last * 1e3,
        delta_s * 1e3
    );
    assert!((last / delta_s - 1.0).abs() < 1e-6);
    // successive-error ratios where the error e is between 1e-5 and 1e-4 of δ_s (rounding of z ≈ 0.3 µm is ≤ 1.4e-9 relative there). The map
    // e ← e + [v(K(δ_s + e)) − v(K δ_s)]·dt gives e_{n+1}/e_n = r + ½·K²·dt·(v_dep/f0²)·e_n + O(e²):
    // the quadratic term is at most 3.4e-6 here, so compare with the expansion to second order
    let r_pred = 1.0 - K_C * DT * VDEP / F0_GROWTH;
    let curv = 0.5 * K_C * K_C * DT * VDEP / (F0_GROWTH * F0_GROWTH);
    let mut ratios = Vec::new();
    let mut worst: f64 = 0.0;
    for w in pen.windows(2) {
        let (e0, e1) = (w[0] - delta_s, w[1] - delta_s);
        if (1e-5..1e-4).contains(&(e0.abs() / delta_s)) {
            ratios.push(e1 / e0);
            worst = worst.max((e1 / e0 - r_pred - curv * e0).abs());
        }
    }
    assert!(ratios.len() > 50, "only {} ratios in range", ratios.len());
    let tau = DT / (1.0 - ratios[ratios.len() / 2]);
    let tau_pred = F0_GROWTH / (K_C * VDEP);
    println!(
        "ratio {:.7} vs {r_pred:.7} (worst |Δ| {worst:.1e}), τ = {:.3} ms",
        ratios[0],
        tau * 1e3
    );
    assert!(worst < 1e-6 * (1.0 - r_pred), "ratio off by {worst}");
    assert!((tau / tau_pred - 1.0).abs() < 0.01, "τ = {tau}");
    // the approach is monotone from below (no overshoot): the explicit growth feedback is well
    // inside its stability bound 2 f0/(K v0) = 3.4 ms
    assert!(pen.iter().all(|&p| p < delta_s * (1.0 + 1e-12)));
}

/// §2a test 3: N = 10 equal anchored filaments pushing the AFM lid share the load equally
/// (identical arithmetic: their tips stay equal to rounding), so v(F) = v0·exp(−F/(N·f0)) − v_dep
/// at the total force F the tips feel, the measured lid force less N·K·v·dt, which with α = N
/// is exactly F0 (both asserted to 1e-9) and the stall is N·f_s = 38.68 pN
/// (bisection, asserted within 1%).
///
/// The lid sees a rigid load path of stiffness N·K_c, so its per-step gain is g = N/α
/// (§2e): α = 1 would give g = 10, unstable (only max_step bounds it; see lid.rs), so this test
/// uses α = N, the deadbeat setting. The controller bias is then F − F0 = α·K·v·dt.
#[test]
fn ten_equal_filaments_share_the_load() {
    let n = 10;
    let alpha = n as f64;
    let run_at = |force: f64| {
        let h0 = 0.3;
        let p0 = force / (n as f64 * K_C) + 0.01;
        let mut s = sim(&afm_scene(n, &[], h0 + p0 - LENGTH, h0, force, alpha));
        steady(&mut s, 150, 200)
    };
    for force in [0.0, 10.0, 20.0, 30.0, 40.0] {
        let m = run_at(force);
        // each tip feels the measured force less its growth in the step, K·v·dt; with α = N
        // the total is F0 exactly
        let felt = m.force - n as f64 * K_C * m.v * DT;
        let expect = V0 * (-felt / (n as f64 * F0_GROWTH)).exp() - VDEP;
        assert!((felt - force).abs() < 1e-9, "felt {felt} vs F0 {force}");
        println!(
            "N = {n}, F0 = {force}: v = {:.9}, law {expect:.9}, F = {:.6}",
            m.v, m.force
        );
        assert!(m.tip_spread < 1e-12, "tips differ by {}", m.tip_spread);
        assert!(
            (m.v - expect).abs() < 1e-9,
            "F0 = {force}: v = {} vs {expect}",
            m.v
        );
        assert!((m.force - force - alpha * K_C * m.v * DT).abs() < 1e-9);
    }
    let (mut lo, mut hi) = (30.0, 40.0);
    assert!(run_at(lo).v > 0.0 && run_at(hi).v < 0.0);
    while hi - lo > 1e-3 {
        let mid = 0.5 * (lo + hi);
        if run_at(mid).v > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let fs = 0.5 * (lo + hi);
    println!(
        "N = {n}: stall at {fs:.4} pN (N·f_s = {:.4})",
        n as f64 * stall_force()
    );
    assert!((fs / (n as f64 * stall_force()) - 1.0).abs() < 0.01);
}

/// §2a test 3 with unequal lengths (0 to 18 nm longer, in 2 nm steps): at first only the
/// longest filament touches the lid and the others grow freely at v0 − v_dep; a loaded tip is
/// slower, so the others catch up, and in this deterministic model a steady state has every tip
/// at the same penetration (v(K·p_i) = V for all i forces equal p_i). Load sharing thus becomes
/// exactly equal: after the transient the tip spread is below 1e-9 µm and the law
/// v0·exp(−F/(N f0)) − v_dep holds at the measured F (1e-9 µm/s).
///
/// The stall force does not depend on the initial lengths: against a fixed wall every tip ends
/// at f_s, so the total wall force is N·f_s (asserted to 1e-6 relative); with the AFM lid,
/// v > 0 at 0.99·N·f_s, while at 1.01·N·f_s the filaments cannot lift the lid off its floor.
#[test]
fn ten_unequal_filaments_equalise() {
    let n = 10;
    let alpha = n as f64;
    let extra: Vec<f64> = (0..n).map(|i| 0.002 * i as f64).collect();
    let h0 = 0.3;
    // the longest tip starts 1 nm inside the lid, the shortest 17 nm below it
    let base = h0 + 0.001 - LENGTH - extra[n - 1];
    let afm = |force: f64| sim(&afm_scene(n, &extra, base, h0, force, alpha));

    let m = steady(&mut afm(20.0), 1000, 200);
    let felt = m.force - n as f64 * K_C * m.v * DT;
    let expect = V0 * (-felt / (n as f64 * F0_GROWTH)).exp() - VDEP;
    println!(
        "unequal, F0 = 20: v = {:.9}, law {expect:.9}, spread {:.2e}",
        m.v, m.tip_spread
    );
    assert!(m.tip_spread < 1e-9, "tips differ by {}", m.tip_spread);
    assert!((m.v - expect).abs() < 1e-9);

    // fixed wall: drop the [lid] section. Near stall the differential mode contracts by
    // 1 − K·dt·v_dep/f0 = 0.97 per step: 2000 steps take any spread below 1e-20 of its start.
    let text = afm_scene(n, &extra, base, h0, 0.0, alpha);
    let start = text.find("[lid]").unwrap();
    let end = text.find("[filament]").unwrap();
    let mut wall = sim(&format!("{}{}", &text[..start], &text[end..]));
    let mut last = 0.0;
    for _ in 0..2000 {
        last = wall.step().expect("numerics").lid_stress * AREA;
    }
    let nfs = n as f64 * stall_force();
    println!("fixed wall: total force {last:.9} pN (N·f_s = {nfs:.9})");
    assert!((last / nfs - 1.0).abs() < 1e-6, "total stall force {last}");

    let mut below = afm(0.99 * nfs);
    let m = steady(&mut below, 2000, 200);
    assert!(m.v > 0.0, "v = {} at 0.99 N f_s", m.v);
    let mut above = afm(1.01 * nfs);
    run(&mut above, 2000);
    assert_eq!(
        above.world.lid_height,
        Some(h0),
        "the lid left its floor above N f_s"
    );
    let f = above.last_report().lid_stress * AREA;
    assert!((f / nfs - 1.0).abs() < 1e-6, "force {f} at the floor");
}
