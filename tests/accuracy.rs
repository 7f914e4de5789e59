//! The speed–accuracy study in quick mode (`actinet accuracy --quick`) as a smoke test: it runs
//! every family, writes every output, and its numbers obey the relations the method promises.
//! About 30–60 s in release mode on one core.

use actinet::accuracy::report::{orders, write};
use actinet::accuracy::{run_study, Row, Scale, Setting, StudyTime, FAMILIES};
use actinet::scene::limits::GROWTH_FEEDBACK_LIMIT;
use std::sync::OnceLock;

fn study() -> &'static Vec<Row> {
    static ROWS: OnceLock<Vec<Row>> = OnceLock::new();
    ROWS.get_or_init(|| {
        let (rows, time) = run_study(Scale::Quick, &[], &mut |_| {}).expect("quick study");
        println!(
            "quick study: {:.1} s ({:.1} s of CPU)",
            time.wall_s, time.cpu_s
        );
        rows
    })
}

fn rows<'a>(setting: Setting, observable: &'a str) -> impl Iterator<Item = &'static Row> + 'a {
    study()
        .iter()
        .filter(move |r| r.setting == setting && r.observable == observable)
}

/// Every family has a row per grid value and observable, and the files are written.
#[test]
fn csv_has_every_setting_and_the_files_are_written() {
    let all = study();
    for f in FAMILIES {
        for s in Setting::ALL {
            for v in (f.grid)(s, Scale::Quick) {
                for o in f.observables {
                    assert!(
                        all.iter()
                            .any(|r| r.setting == s && r.value == v && r.observable == *o),
                        "{}: no row for {} = {v}, {o}",
                        f.name,
                        s.key()
                    );
                }
            }
        }
    }
    for s in Setting::ALL {
        assert!(
            all.iter().any(|r| r.setting == s),
            "no row varies {}",
            s.key()
        );
    }
    let dir = std::env::temp_dir().join(format!("actinet-accuracy-{}", std::process::id()));
    write(&dir, Scale::Quick, all, &StudyTime::default()).expect("outputs");
    let csv = std::fs::read_to_string(dir.join("accuracy.csv")).unwrap();
    assert_eq!(csv.lines().count(), all.len() + 1);
    for s in Setting::ALL {
        assert!(csv.contains(s.key()), "{} missing from the CSV", s.key());
    }
    for f in [
        "ACCURACY.md",
        "error_vs_dt.svg",
        "error_vs_cost_dt.svg",
        "error_vs_segmentation.svg",
    ] {
        let text = std::fs::read_to_string(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(!text.is_empty(), "{f} empty");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The AFM measures the lid force after growth, so it reads F0 + α·K·v·dt (REFERENCE §2e
/// identity 1): an error exactly first order in dt; the fitted order must lie in [0.95, 1.05].
#[test]
fn lid_force_error_is_first_order_in_dt() {
    let ord = orders(study(), Setting::Dt);
    let lid = ord
        .iter()
        .find(|o| o.observable == "lid_force")
        .expect("lid order");
    assert!(lid.used.len() >= 3, "{lid:?}");
    assert!((0.95..=1.05).contains(&lid.slope), "{lid:?}");
}

/// At α = 1 the tip feels exactly F0, so the deterministic ratchet velocity equals v(F0) to
/// rounding (1e-9) at every dt where the growth–force feedback is stable; at the low load
/// (0.25 pN) K·dt·v0·e^(−F/f0)/f0 passes the limit at dt = 5e-3 s and the velocity is wrong by
/// more than 10%, at 2.5e-3 s it is still exact: the limit constant of `actinet check` is the
/// one measured.
#[test]
fn deterministic_ratchet_is_exact_below_the_growth_feedback_limit() {
    for r in rows(Setting::Dt, "ratchet_velocity_kT0") {
        assert!(r.ok() && r.error.abs() < 1e-9, "{r:?}");
    }
    let feedback = |dt: f64| 1000.0 * dt * (-0.25f64 / 1.68).exp() / 1.68;
    for r in rows(Setting::Dt, "ratchet_velocity_kT0_low") {
        if feedback(r.value) < GROWTH_FEEDBACK_LIMIT {
            assert!(r.ok() && r.error.abs() < 1e-9, "{r:?}");
        } else {
            assert!(!r.ok() || r.error.abs() > 0.1, "{r:?}");
        }
    }
    assert!(rows(Setting::Dt, "ratchet_velocity_kT0_low").any(|r| feedback(r.value) > 2.0));
}

/// Thermal ratchet (stiff rod at kT = 0.0042) at the finest quick dt: within 1e-3 of v(F0)
/// (measured ~5e-5). Thermal stall at every quick dt: the plus-end load within 3 SE (99.7%)
/// plus the averaged load's bias 5e-4 of f0·ln(v0/v_dep), and the wall force between f_s and
/// its dt → 0 limit f_s/⟨cos θ⟩ (3 SE), approaching that limit as dt falls
/// (validation/stall_thermal.rs checks the same over 2–8 s).
#[test]
fn thermal_ratchet_and_stall_match_their_closed_forms() {
    let finest = rows(Setting::Dt, "ratchet_velocity")
        .min_by(|a, b| a.value.total_cmp(&b.value))
        .unwrap();
    assert!(finest.ok() && finest.error.abs() < 1e-3, "{finest:?}");
    for r in rows(Setting::Dt, "stall_load_thermal") {
        assert!(r.ok() && r.error.abs() < 3.0 * r.stderr + 5e-4, "{r:?}");
    }
    let wall: Vec<&Row> = rows(Setting::Dt, "stall_force_thermal").collect();
    for r in &wall {
        let floor = 1.68 * 10f64.ln() / r.expected - 1.0; // f_s relative to the limit
        assert!(
            r.ok() && r.error > floor - 3.0 * r.stderr && r.error < 3.0 * r.stderr,
            "{r:?}"
        );
    }
    let finest = wall
        .iter()
        .min_by(|a, b| a.value.total_cmp(&b.value))
        .unwrap();
    let default = wall.iter().find(|r| r.value == 5e-4).unwrap();
    assert!(
        finest.error > default.error + 3.0 * finest.stderr.hypot(default.stderr),
        "the wall force does not approach its limit as dt falls: {finest:?} {default:?}"
    );
}

/// The implicit step keeps 1/(1 + λ·dt/2) of a bending mode's variance: first order while
/// λ·dt ≪ 1, flattening as it saturates (λ ≈ 724 s⁻¹ for mode 2 of the 1 µm chain). The fitted
/// order over 1e-4 … 5e-4 s must lie in [0.6, 1.2] (exact model: 0.92), and the variance is
/// always below the continuum value there.
#[test]
fn bending_variance_converges_at_first_order() {
    for r in rows(Setting::Dt, "bending_mode2_variance") {
        assert!(r.ok() && r.error < 0.0, "{r:?}");
    }
    let ord = orders(study(), Setting::Dt);
    let b = ord
        .iter()
        .find(|o| o.observable == "bending_mode2_variance")
        .expect("bending order");
    assert!(b.used.len() >= 2, "{b:?}");
    assert!((0.6..=1.2).contains(&b.slope), "{b:?}");
}

/// The centre of mass moves by dt/Γ·Σξ exactly: the drag error is statistical at every
/// setting, within 3 standard errors (99.7%, fixed seeds).
#[test]
fn drag_error_is_noise() {
    for s in [Setting::Dt, Setting::Segmentation] {
        for r in rows(s, "com_diffusion") {
            assert!(r.ok() && r.error.abs() < 3.0 * r.stderr, "{r:?}");
        }
    }
}

/// The small network runs at every quick setting without a numerical failure.
#[test]
fn network_runs_at_every_quick_setting() {
    let net: Vec<&Row> = study().iter().filter(|r| r.family == "network").collect();
    assert!(!net.is_empty());
    for r in net {
        assert!(r.ok() && r.measured.is_finite(), "{r:?}");
    }
}
