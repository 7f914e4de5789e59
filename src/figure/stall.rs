//! Finite stall force: the stall study (σ0 × f_s) for Fig. 4 (v_s against f_s, and the
//! rescaled v_s·σ0^(2/7) against f_s/σ0 with the threshold s) and the stall-stress study for
//! S13 (v_s against σ0 at f_s = 3.87 pN).

use super::csv::{f, opt, per_run};
use super::panels::{extent, fit_series, high_exponent, log_fit, loglog, points, vline};
use super::study::{levels, options_for, Study, StudyRun};
use super::{num, save, Comparison, Scale, Written};
use crate::plot::{Axis, Figure, Panel};
use std::path::Path;

/// The stall force key (pN); the base scene's `growth_force = inf` is removed so that it can
/// be set.
pub const FS: &str = "filament.stall_force";

/// The paper's effective cross-section at the transition (µm²).
pub const PAPER_S: f64 = 2.0e-3;

/// The reference scene with `filament.stall_force` free to set.
fn scene() -> String {
    super::stress::PISTON
        .lines()
        .filter(|l| !l.trim_start().starts_with("growth_force"))
        .map(|l| format!("{l}\n"))
        .collect()
}

/// `n` values log-spaced over [a, b], 3 significant digits.
fn logspace(a: f64, b: f64, n: usize) -> Vec<String> {
    (0..n)
        .map(|i| {
            let v = a * (b / a).powf(i as f64 / (n - 1) as f64);
            format!("{:e}", format!("{v:.2e}").parse::<f64>().expect("a number"))
        })
        .map(|s| s.parse::<f64>().expect("a number").to_string())
        .collect()
}

/// The stall sweep. Paper: σ0 ∈ {63.66, 318.3, 636.6, 1273.2} Pa × 25 stall forces log-spaced
/// over 0.05–50 pN × 10 replicates = 1000 runs of 15 s at R = 0.5 µm (the paper: 300 runs for
/// Fig. 4A, 1000 for 4B). Quick: σ0 ∈ {20, 100} × f_s ∈ {0.02, 0.1, 0.5, 2.5} pN, 1 replicate of
/// 1.5 s at R = 0.2 µm. Smoke: σ0 = 50 Pa, f_s ∈ {0.05, 1} pN.
pub fn study(scale: Scale) -> Study {
    let (stresses, forces, replicates): (Vec<String>, Vec<String>, u64) = match scale {
        Scale::Smoke => (vec!["50".into()], vec!["0.05".into(), "1".into()], 1),
        Scale::Quick => (
            vec!["20".into(), "100".into()],
            ["0.02", "0.1", "0.5", "2.5"].map(String::from).to_vec(),
            1,
        ),
        Scale::Paper => (
            ["63.66", "318.3", "636.6", "1273.2"]
                .map(String::from)
                .to_vec(),
            logspace(0.05, 50.0, 25),
            10,
        ),
    };
    Study {
        name: "stall",
        scale,
        scene: scene(),
        seed: 2026,
        replicates,
        set: scale.set(),
        grid: vec![(FS.into(), forces), (super::stress::KEY.into(), stresses)],
        options: options_for(scale, scale.geometry().1),
    }
}

/// The S13 sweep: σ0 swept at f_s = 3.868 pN. Paper: 12 stresses over 10–1273 Pa × 10
/// replicates; quick: 4 stresses × 1; smoke: 2.
pub fn stress_study(scale: Scale) -> Study {
    let (stresses, replicates): (&[&str], u64) = match scale {
        Scale::Smoke => (&["20", "200"], 1),
        Scale::Quick => (&["10", "50", "200", "500"], 1),
        Scale::Paper => (
            &[
                "10", "20", "30", "50", "80", "100", "200", "300", "500", "636.6", "1000", "1273.2",
            ],
            10,
        ),
    };
    let mut set = scale.set();
    set.push((FS.into(), "3.868".into()));
    Study {
        name: "stall_stress",
        scale,
        scene: scene(),
        seed: 2026,
        replicates,
        set,
        grid: vec![(
            super::stress::KEY.into(),
            stresses.iter().map(|s| s.to_string()).collect(),
        )],
        options: options_for(scale, scale.geometry().1),
    }
}

/// Where the rescaled velocity first reaches half its largest mean, interpolated in log x
/// between the bins of equal f_s/σ0 that bracket it: (estimate, bracket).
pub fn threshold(pts: &[(f64, f64)]) -> Result<(f64, [f64; 2]), String> {
    let mut xs: Vec<f64> = pts.iter().map(|p| p.0).filter(|x| *x > 0.0).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup_by(|a, b| (*a / *b - 1.0).abs() < 1e-9);
    let bins: Vec<(f64, f64)> = xs
        .iter()
        .map(|x| {
            let v: Vec<f64> = pts
                .iter()
                .filter(|p| (p.0 / x - 1.0).abs() < 1e-9)
                .map(|p| p.1)
                .collect();
            (*x, v.iter().sum::<f64>() / v.len() as f64)
        })
        .collect();
    let top = bins.iter().map(|b| b.1).fold(f64::NEG_INFINITY, f64::max);
    if bins.len() < 2 || top <= 0.0 {
        return Err(format!(
            "{} value(s) of f_s/σ0 and a largest mean rescaled velocity of {}: no step to locate",
            bins.len(),
            num(top)
        ));
    }
    let half = top / 2.0;
    let j = bins.iter().position(|b| b.1 >= half).expect("top ≥ half");
    if j == 0 {
        return Err(format!(
            "every f_s/σ0 ≥ {} µm² already grows at half speed: the threshold lies below the grid",
            num(bins[0].0)
        ));
    }
    let (a, b) = (bins[j - 1], bins[j]);
    let w = (half - a.1) / (b.1 - a.1);
    let x = (a.0.ln() + w * (b.0.ln() - a.0.ln())).exp();
    Ok((x, [a.0, b.0]))
}

/// Fig. 4: (A) v_s against f_s (x-log) for each σ0; (B) v_s·σ0^(2/7) against f_s/σ0 with the
/// paper's s = 2.0·10⁻³ µm² and our threshold.
pub fn fig4(dir: &Path, study: &Study, runs: &[StudyRun]) -> Result<Written, String> {
    let key = super::stress::KEY;
    let ok: Vec<(&StudyRun, f64)> = runs
        .iter()
        .filter_map(|r| Some((r, r.analysis.as_ref().ok()?.v_s)))
        .collect();
    let stresses = levels(runs, key);
    let mut a = Vec::new();
    let mut b = Vec::new();
    let mut all_b = Vec::new();
    for (i, s0) in stresses.iter().enumerate() {
        let at: Vec<(f64, f64)> = ok
            .iter()
            .filter(|(r, _)| r.param(key) == *s0)
            .map(|(r, v)| (r.param(FS), *v))
            .collect();
        let resc: Vec<(f64, f64)> = at
            .iter()
            .map(|(fs, v)| (fs / s0, v * s0.powf(2.0 / 7.0)))
            .collect();
        all_b.extend(resc.iter().copied());
        a.push(points(&format!("σ₀ = {} Pa", num(*s0)), at, i + 1));
        b.push(points(&format!("σ₀ = {} Pa", num(*s0)), resc, i + 1));
    }
    let th = threshold(&all_b);
    if let Some((y0, y1)) = extent(all_b.iter().map(|p| p.1), false) {
        b.push(vline(
            PAPER_S,
            y0,
            y1,
            Some("paper: s = 2.0×10⁻³ µm²".into()),
            0,
        ));
        if let Ok((x, _)) = &th {
            b.push(vline(
                *x,
                y0,
                y1,
                Some(format!("half height: {} µm²", num(*x))),
                5,
            ));
        }
    }
    let fig = Figure {
        panels: vec![
            Panel {
                title: Some("(A) stationary velocity against stall force".into()),
                x: Axis::log("stall force f_s (pN)"),
                y: Axis::linear("stationary velocity vₛ (µm/s)"),
                series: a,
            },
            Panel {
                title: Some("(B) rescaled by entanglement theory".into()),
                x: Axis::log("f_s/σ₀ (µm²)"),
                y: Axis::linear("vₛ·σ₀²ᐟ⁷ (µm s⁻¹ Pa²ᐟ⁷)"),
                series: b,
            },
        ],
        columns: 2,
        panel_size: (900, 640),
        caption: Some(format!(
            "Fig. 4.\n{}\nPaper: 300 (A) and 1000 (B) runs of 15 s at R = 0.5 µm.",
            study.caption(runs)
        )),
    };
    let table = per_run(
        runs,
        &[("stress", key), ("stall_force", FS)],
        &["v_s", "fs_over_stress", "v_s_rescaled"],
        |r| {
            let v = r.analysis.as_ref().ok().map(|a| a.v_s);
            let (s0, fs) = (r.param(key), r.param(FS));
            vec![opt(v), f(fs / s0), opt(v.map(|v| v * s0.powf(2.0 / 7.0)))]
        },
    );
    let cmp = vec![Comparison {
        quantity: "effective cross-section s (µm²): step of v_s·σ0^(2/7) in f_s/σ0".into(),
        ours: th.as_ref().ok().copied(),
        how: match &th {
            Ok(_) => "half-height crossing of the binned means, interpolated in log x; the \
                      interval is the bracketing pair of grid values (not a statistical interval)"
                .into(),
            Err(e) => e.clone(),
        },
        paper: "2.0×10⁻³".into(),
        theory: "unexplained (≈ 25 s0)".into(),
    }];
    save(dir, "fig4", &fig, &table, cmp)
}

/// S13: v_s against σ0 at f_s = 3.87 pN, linear and log–log with the fit.
pub fn s13(dir: &Path, study: &Study, runs: &[StudyRun]) -> Result<Written, String> {
    let key = super::stress::KEY;
    let pts: Vec<(f64, f64)> = runs
        .iter()
        .filter_map(|r| Some((r.param(key), r.analysis.as_ref().ok()?.v_s)))
        .collect();
    let fit = log_fit(&pts, true);
    let (x0, x1) = extent(pts.iter().map(|p| p.0), true).unwrap_or((1.0, 10.0));
    let mut right = vec![points("simulations", pts.clone(), 1)];
    right.extend(fit_series(&fit, x0, x1, 2));
    let fig = Figure {
        panels: vec![
            Panel {
                title: Some("linear scales".into()),
                x: Axis::linear("applied stress σ₀ (Pa)"),
                y: Axis::linear("stationary velocity vₛ (µm/s)"),
                series: vec![points("simulations", pts.clone(), 1)],
            },
            loglog(
                "log–log scales",
                "applied stress σ₀ (Pa)",
                "stationary velocity vₛ (µm/s)",
                right,
            ),
        ],
        columns: 2,
        panel_size: (900, 640),
        caption: Some(format!(
            "Fig. S13, f_s = {} pN.\n{}",
            study.fixed(FS).unwrap_or_default(),
            study.caption(runs)
        )),
    };
    let table = per_run(runs, &[("stress", key)], &["v_s"], |r| {
        vec![opt(r.analysis.as_ref().ok().map(|a| a.v_s))]
    });
    let cmp = vec![Comparison {
        quantity: "v_s ∝ σ0^η at f_s = 3.87 pN, high stress".into(),
        ours: high_exponent(&fit),
        how: match &fit {
            super::panels::LogFit::None(e) => e.clone(),
            _ => "as η_v, on the S13 sweep; 95 % Student-t".into(),
        },
        paper: "a different exponent (not quoted)".into(),
        theory: "−2/7 above threshold".into(),
    }];
    save(dir, "s13", &fig, &table, cmp)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threshold_of_a_known_step_is_found_between_its_bracketing_values() {
        // a step from 0 to 1 between x = 1e-3 and 4e-3: the half-height crossing lies at the
        // log-midpoint 2e-3, bracketed by the two grid values
        let pts = vec![
            (2.5e-4, 0.0),
            (1e-3, 0.0),
            (4e-3, 1.0),
            (1.6e-2, 1.0),
            (4e-3, 1.0),
        ];
        let (x, br) = threshold(&pts).unwrap();
        assert!((x / 2e-3 - 1.0).abs() < 1e-9, "{x}");
        assert_eq!(br, [1e-3, 4e-3]);
        assert!(
            threshold(&[(1e-3, 1.0), (2e-3, 1.0)]).is_err(),
            "no step below the grid"
        );
    }

    #[test]
    fn the_stall_scene_accepts_a_stall_force() {
        let (s, _) = crate::scene::Scene::from_toml_with_overrides(
            &scene(),
            "stall",
            &["filament.stall_force=1".into()],
        )
        .unwrap();
        let g = s.filament.growth_force.unwrap();
        assert!(
            (g - 1.0 / 10f64.ln()).abs() < 1e-12,
            "f0 = f_s/ln(v0/v_dep): {g}"
        );
        assert_eq!(logspace(0.05, 50.0, 4), ["0.05", "0.5", "5", "50"]);
    }
}
