//! The free-growth study (σ0 = 0, f_s = ∞, nucleation rate k swept) and its figures: Fig. 3
//! (h(t) ∝ t^β with fits, and the prefactor v_d(k)) and S12 (ρ(t) ∝ t^γ, and ρ_d(k)).
//!
//! The prefactors follow the theory's fixed exponents (supplement Sec. III.C):
//! h(t) = (9/7)·v_d·t^(7/9) and ρ(t) = ρ_d·t^(2/9), so v_d = (7/9)·exp⟨ln h − (7/9) ln t⟩ and
//! ρ_d = exp⟨ln ρ − (2/9) ln t⟩, the means over the fit window (least squares in log space
//! with the slope held at the theory's).

use super::csv::{opt, per_run};
use super::panels::{column, extent, fit_series, guide, high_exponent, log_fit, loglog, points};
use super::study::{levels, options_for, Study, StudyRun};
use super::{num, save, spread, Comparison, Scale, Written};
use crate::plot::{power_law_line, Figure, Mark, Series};
use std::path::Path;

/// The free-growth scene (`scenes/free_growth.toml`).
pub const FREE: &str = include_str!("../../scenes/free_growth.toml");

/// The swept key: the nucleator creation rate k (µm⁻²·s⁻¹).
pub const KEY: &str = "nucleators.surface_rate";

/// The free-growth sweep. Paper: k ∈ {200, 300, 390, 637, 1000, 1378} × 10 replicates of 15 s
/// at R = 0.5 µm, fits over 2–15 s. Quick: 4 values of k × 1 replicate of 1.5 s at R = 0.2 µm.
/// Smoke: 2 values of 0.6 s at R = 0.12 µm.
pub fn study(scale: Scale) -> Study {
    let (ks, replicates): (&[&str], u64) = match scale {
        Scale::Smoke => (&["300", "1000"], 1),
        Scale::Quick => (&["200", "400", "800", "1378"], 1),
        Scale::Paper => (&["200", "300", "390", "636.6", "1000", "1378"], 10),
    };
    let mut options = options_for(scale, scale.geometry().1);
    if scale == Scale::Paper {
        options.fit_start = Some(2.0);
    }
    Study {
        name: "free",
        scale,
        scene: FREE.into(),
        seed: 2026,
        replicates,
        set: scale.set(),
        grid: vec![(KEY.into(), ks.iter().map(|s| s.to_string()).collect())],
        options,
    }
}

/// exp of the mean of ln y − slope·ln t over the run's fit window (positive samples).
fn prefactor(run: &StudyRun, col: &str, slope: f64) -> Option<f64> {
    let a = run.analysis.as_ref().ok()?;
    let ts = run.timeseries().ok()?;
    let logs: Vec<f64> = column(&ts, col)
        .into_iter()
        .filter(|(t, y)| *t >= a.fit_window[0] && *t <= a.fit_window[1] && *t > 0.0 && *y > 0.0)
        .map(|(t, y)| y.ln() - slope * t.ln())
        .collect();
    (!logs.is_empty()).then(|| (logs.iter().sum::<f64>() / logs.len() as f64).exp())
}

/// The prefactor v_d (µm/s^(7/9)) of h = (9/7)·v_d·t^(7/9).
pub fn v_d(run: &StudyRun) -> Option<f64> {
    prefactor(run, "height", 7.0 / 9.0).map(|a| a * 7.0 / 9.0)
}

/// The prefactor ρ_d (µm⁻²·s^(−2/9)) of ρ = ρ_d·t^(2/9).
pub fn rho_d(run: &StudyRun) -> Option<f64> {
    prefactor(run, "density", 2.0 / 9.0)
}

/// Mean of per-run time exponents with a 95 % interval: Student t over runs when there are
/// two or more, else the single run's own fit interval.
fn mean_exponent(
    runs: &[StudyRun],
    pick: impl Fn(&crate::analysis::Analysis) -> (f64, [f64; 2]),
) -> Option<(f64, [f64; 2], usize)> {
    let v: Vec<(f64, [f64; 2])> = runs
        .iter()
        .filter(|r| r.param(KEY) >= 200.0)
        .filter_map(|r| r.analysis.as_ref().ok().map(&pick))
        .collect();
    match v.len() {
        0 => None,
        1 => Some((v[0].0, v[0].1, 1)),
        n => {
            let values: Vec<f64> = v.iter().map(|p| p.0).collect();
            let (m, sd) = crate::stats::mean_sd(&values, crate::stats::Spread::Sample);
            let h = crate::analysis::fit::student_t_quantile(n - 1) * sd / (n as f64).sqrt();
            Some((m, [m - h, m + h], n))
        }
    }
}

/// A drawn family figure, the exponent of its prefactor fit and how it was made.
type Family = (Written, Option<(f64, [f64; 2])>, String);

/// The two panels of Fig. 3 or S12: the observable against time (log–log) with each run's
/// power-law fit, and the prefactor against k with its fit and the theory's slope.
#[allow(clippy::too_many_arguments)]
fn family(
    dir: &Path,
    name: &str,
    study: &Study,
    runs: &[StudyRun],
    col: &str,
    ylabel: &str,
    fit_of: impl Fn(&crate::analysis::Analysis) -> &crate::analysis::PowerLawFit,
    pre: impl Fn(&StudyRun) -> Option<f64>,
    pre_label: &str,
    theory: (f64, &str),
) -> Result<Family, String> {
    let lv = spread(&levels(runs, KEY), 6);
    let mut left = Vec::new();
    for (i, k) in lv.iter().enumerate() {
        let Some(run) = runs
            .iter()
            .find(|r| r.param(KEY) == *k && r.analysis.is_ok())
        else {
            continue;
        };
        let (Ok(a), Ok(ts)) = (run.analysis.as_ref(), run.timeseries()) else {
            continue;
        };
        let fit = fit_of(a);
        left.push(Series {
            label: Some(format!("k = {}: exponent {}", num(*k), num(fit.exponent))),
            points: column(&ts, col).into_iter().filter(|p| p.0 > 0.0).collect(),
            mark: Mark::Line,
            color: i + 1,
        });
        left.push(Series {
            label: None,
            points: power_law_line(
                fit.prefactor,
                fit.exponent,
                a.fit_window[0],
                a.fit_window[1],
                20,
            ),
            mark: Mark::Dashed,
            color: i + 1,
        });
    }
    let pts: Vec<(f64, f64)> = runs
        .iter()
        .filter_map(|r| Some((r.param(KEY), pre(r)?)))
        .collect();
    let fit = log_fit(&pts, false);
    let (x0, x1) = extent(pts.iter().map(|p| p.0), true).unwrap_or((100.0, 1000.0));
    let mut right = vec![points("simulations", pts.clone(), 1)];
    right.extend(fit_series(&fit, x0, x1, 2));
    right.extend(guide(
        &pts,
        theory.0,
        &format!("theory, slope {}", theory.1),
        0,
    ));
    let fig = Figure {
        panels: vec![
            loglog(
                &format!("(A) {col} against time"),
                "time t (s)",
                ylabel,
                left,
            ),
            loglog(
                &format!("(B) prefactor {pre_label} against k"),
                "nucleation rate k (µm⁻² s⁻¹)",
                pre_label,
                right,
            ),
        ],
        columns: 2,
        panel_size: (900, 640),
        caption: Some(format!(
            "Fig. {}, σ₀ = 0, f_s = ∞; fits over [{}, {}] s, dashed.\n{}",
            name.trim_start_matches("fig").to_uppercase(),
            study.options.fit_start.unwrap_or(1.0),
            study.fixed("run.duration").unwrap_or_default(),
            study.caption(runs)
        )),
    };
    let table = per_run(
        runs,
        &[("k", KEY)],
        &["height_exponent", "density_exponent", "v_d", "rho_d"],
        |r| {
            let a = r.analysis.as_ref().ok();
            vec![
                opt(a.map(|a| a.height_exponent)),
                opt(a.map(|a| a.density_fit.fit.exponent)),
                opt(v_d(r)),
                opt(rho_d(r)),
            ]
        },
    );
    let how = match &fit {
        super::panels::LogFit::Single(s) => {
            format!("log–log fit over {} runs; 95 % Student-t", s.n)
        }
        super::panels::LogFit::None(e) => e.clone(),
        super::panels::LogFit::Broken(_) => unreachable!("single fits only"),
    };
    let w = save(dir, name, &fig, &table, Vec::new())?;
    Ok((w, high_exponent(&fit), how))
}

/// Fig. 3: h(t) with power-law fits for several k, and v_d(k) with exponent 5/9.
pub fn fig3(dir: &Path, study: &Study, runs: &[StudyRun]) -> Result<Written, String> {
    let (mut w, e, how) = family(
        dir,
        "fig3",
        study,
        runs,
        "height",
        "height h (µm)",
        |a| &a.height_fit.fit,
        v_d,
        "v_d (µm s⁻⁷ᐟ⁹)",
        (5.0 / 9.0, "5/9"),
    )?;
    let beta = mean_exponent(runs, |a| (a.height_exponent, a.height_exponent_ci));
    w.comparisons = vec![
        Comparison {
            quantity: "β: h ∝ t^β, free growth (σ0 = 0, k ≥ 200)".into(),
            ours: beta.map(|b| (b.0, b.1)),
            how: match beta {
                Some((_, _, 1)) => "one run: its own fit's 95 % Student-t interval".into(),
                Some((_, _, n)) => format!("mean of {n} runs' fits; 95 % Student-t over runs"),
                None => "no analysed run".into(),
            },
            paper: "agrees with 7/9".into(),
            theory: "7/9 = 0.778".into(),
        },
        Comparison {
            quantity: "v_d ∝ k^a (prefactor of h = (9/7) v_d t^(7/9))".into(),
            ours: e,
            how,
            paper: "agrees with 5/9".into(),
            theory: "5/9 = 0.556".into(),
        },
    ];
    Ok(w)
}

/// S12: ρ(t) with power-law fits for several k, and ρ_d(k) with exponent 4/9.
pub fn s12(dir: &Path, study: &Study, runs: &[StudyRun]) -> Result<Written, String> {
    let (mut w, e, how) = family(
        dir,
        "s12",
        study,
        runs,
        "density",
        "density ρ (µm⁻²)",
        |a| &a.density_fit.fit,
        rho_d,
        "ρ_d (µm⁻² s⁻²ᐟ⁹)",
        (4.0 / 9.0, "4/9"),
    )?;
    w.comparisons = vec![Comparison {
        quantity: "ρ_d ∝ k^a (prefactor of ρ = ρ_d t^(2/9))".into(),
        ours: e,
        how,
        paper: "agrees with 4/9".into(),
        theory: "4/9 = 0.444".into(),
    }];
    Ok(w)
}
