//! S1–S4: how the piston scheme's numerical parameters shape a run (the supplement's
//! "Confinement potential stiffness", "Steric potential stiffness" and "Attenuation
//! parameter").
//!
//! The lid measures σ_top from the penetration of the filaments into its confinement
//! potential (stiffness K_confine, pN/µm) and moves by δz = (σ_top − σ0)·S/(α·K_confine) per
//! step: an integral controller of gain g = K_path/(α·K_confine) (K_path: stiffness of the
//! network under the lid), stable only for g < 2 (docs/model.md §4e). A soft K_confine or
//! a small α raises g, so some grid values may oscillate (bounded by `lid.max_step`) or stop
//! on a numerical-health error: the sweep records such a run as failed, and the figures draw
//! what it wrote before failing and name it in the legend and the caption.
//!
//! Three studies: `confinement` (K_confine × σ0: S1 at σ0 = 636.6 Pa, S2 at three stresses),
//! `steric` (K_steric at 636.6 Pa: S3) and `attenuation` (α at 891.3 Pa: S4), each with
//! independent seeds per run (derived from the master seed, `docs/sweep.md`).

use super::csv::{f, opt, per_run};
use super::panels::{column, hline};
use super::study::{levels, options_for, Study, StudyRun};
use super::{num, save, Comparison, Scale, Written};
use crate::analysis::Table;
use crate::plot::{Axis, Figure, Mark, Panel, Series};
use crate::stats::{mean_sd, Spread::Population};
use std::path::Path;

/// Stiffness of the lid's and the bottom's confinement potential (pN/µm), swept by S1, S2.
pub const CONFINE: &str = "piston.confine_stiffness";
/// Stiffness of the steric repulsion between filaments (pN/µm), swept by S3.
pub const STERIC: &str = "steric.stiffness";
/// The lid law's attenuation α (dimensionless), swept by S4.
pub const ATTENUATION: &str = "lid.attenuation";
/// The applied stress (Pa).
const STRESS: &str = super::stress::KEY;

/// σ0 of S1 and S3: 500 pN on the paper's S = 0.785 µm² (the paper's 637 Pa).
pub const S1_STRESS: f64 = 636.6;
/// σ0 of S4: 700 pN on S = 0.785 µm² (the paper's 891 Pa).
pub const S4_STRESS: f64 = 891.3;

/// One of three lists of grid values, by scale.
fn by_scale(scale: Scale, smoke: &[&str], quick: &[&str], paper: &[&str]) -> Vec<String> {
    match scale {
        Scale::Smoke => smoke,
        Scale::Quick => quick,
        Scale::Paper => paper,
    }
    .iter()
    .map(|s| s.to_string())
    .collect()
}

/// Replicates per grid point: 10 at paper scale (as S13 and Fig. 3), 1 below.
fn replicates(scale: Scale) -> u64 {
    match scale {
        Scale::Paper => 10,
        Scale::Quick | Scale::Smoke => 1,
    }
}

fn sensitivity_study(
    name: &'static str,
    scale: Scale,
    fixed: &[(&str, &str)],
    grid: Vec<(String, Vec<String>)>,
) -> Study {
    let mut set = scale.set();
    set.extend(fixed.iter().map(|(k, v)| (k.to_string(), v.to_string())));
    Study {
        name,
        scale,
        scene: super::stress::PISTON.into(),
        seed: 2026,
        replicates: replicates(scale),
        set,
        grid,
        options: options_for(scale, scale.geometry().1),
    }
}

/// The confinement sweep (S1, S2): K_confine × σ0 at K_steric = 5000 pN/µm, f_s = ∞. Paper:
/// K_confine ∈ {50, 250, 1000, 2000, 4000} pN/µm (the paper's "50–2000" bracketed) × σ0 ∈
/// {63.66, 636.6, 1273.2} Pa × 10 replicates = 150 runs of 15 s at R = 0.5 µm. Quick:
/// {250, 1000, 4000} × the same three stresses × 1 = 9 runs. Smoke: {250, 4000} × {63.66,
/// 636.6} Pa.
pub fn confinement(scale: Scale) -> Study {
    let k = by_scale(
        scale,
        &["250", "4000"],
        &["250", "1000", "4000"],
        &["50", "250", "1000", "2000", "4000"],
    );
    let s = by_scale(
        scale,
        &["63.66", "636.6"],
        &["63.66", "636.6", "1273.2"],
        &["63.66", "636.6", "1273.2"],
    );
    sensitivity_study(
        "confinement",
        scale,
        &[(STERIC, "5000.0")],
        vec![(CONFINE.into(), k), (STRESS.into(), s)],
    )
}

/// The steric sweep (S3): K_steric at σ0 = 636.6 Pa, K_confine = 1000 pN/µm, f_s = ∞. Paper:
/// {1250, 2500, 5000, 10000, 20000} pN/µm × 10 replicates; quick {1250, 5000, 20000} × 1;
/// smoke {1250, 20000}.
pub fn steric(scale: Scale) -> Study {
    let k = by_scale(
        scale,
        &["1250", "20000"],
        &["1250", "5000", "20000"],
        &["1250", "2500", "5000", "10000", "20000"],
    );
    sensitivity_study(
        "steric",
        scale,
        &[(STRESS, "636.6"), (CONFINE, "1000.0")],
        vec![(STERIC.into(), k)],
    )
}

/// The attenuation sweep (S4): α at σ0 = 891.3 Pa, K_confine = 1000 and K_steric = 5000
/// pN/µm, f_s = ∞. Paper: α ∈ {0.25, 0.5, 1, 2, 4} × 10 replicates; quick {0.25, 0.5, 1} × 1;
/// smoke {0.25, 1}.
pub fn attenuation(scale: Scale) -> Study {
    let a = by_scale(
        scale,
        &["0.25", "1"],
        &["0.25", "0.5", "1"],
        &["0.25", "0.5", "1", "2", "4"],
    );
    sensitivity_study(
        "attenuation",
        scale,
        &[(STRESS, "891.3"), (CONFINE, "1000.0"), (STERIC, "5000.0")],
        vec![(ATTENUATION.into(), a)],
    )
}

/// What one run's time series says about the lid controller.
#[derive(Debug, Clone, Copy)]
struct Summary {
    /// Time of the last sample (s): the run's length, or where a failed run stopped.
    end: f64,
    /// Lid height at the last sample (µm).
    height: f64,
    /// Mean and standard deviation of σ_top over the velocity window (Pa).
    top: (f64, f64),
    /// Mean and standard deviation of σ_bottom over the velocity window (Pa).
    bottom: (f64, f64),
    /// First sample time with σ_top ≥ σ0 (s).
    reach: Option<f64>,
}

fn summarise(ts: &Table, window: (f64, f64), sigma0: f64) -> Option<Summary> {
    let t = ts.column("time").ok()?;
    let h = ts.column("height").ok()?;
    let top = ts.column("lid_stress").ok()?;
    let bottom = ts.column("bottom_stress").ok()?;
    let inside = |c: &[f64]| -> Vec<f64> {
        t.iter()
            .zip(c)
            .filter(|(t, _)| **t >= window.0 && **t <= window.1)
            .map(|(_, v)| *v)
            .collect()
    };
    Some(Summary {
        end: *t.last()?,
        height: *h.last()?,
        top: mean_sd(&inside(top), Population),
        bottom: mean_sd(&inside(bottom), Population),
        reach: t.iter().zip(top).find(|(_, s)| **s >= sigma0).map(|p| *p.0),
    })
}

/// σ0 of a run: swept, or the study's fixed value.
fn stress_of(study: &Study, r: &StudyRun) -> f64 {
    let s = r.param(STRESS);
    if s.is_finite() {
        s
    } else {
        study.fixed_f64(STRESS)
    }
}

fn summary_of(study: &Study, r: &StudyRun) -> Option<Summary> {
    let w = (study.options.window_start, study.options.window_end);
    summarise(&r.timeseries().ok()?, w, stress_of(study, r))
}

/// A grid value, the run drawn for it and its time series.
type Drawn<'a> = (f64, &'a StudyRun, Table);

/// The run drawn for each level of `key`: the first analysed replicate, else the first one
/// whose time series can be read (a failed run, drawn up to where it stopped).
fn drawn<'a>(runs: &[&'a StudyRun], key: &str) -> Vec<Drawn<'a>> {
    let mut lv: Vec<f64> = runs.iter().map(|r| r.param(key)).collect();
    lv.sort_by(f64::total_cmp);
    lv.dedup();
    lv.into_iter()
        .filter_map(|v| {
            let at = || runs.iter().filter(move |r| r.param(key) == v);
            let run = at()
                .find(|r| r.analysis.is_ok())
                .or_else(|| at().find(|r| r.dir.join("timeseries.csv").exists()))?;
            Some((v, *run, run.timeseries().ok()?))
        })
        .collect()
}

/// One line per drawn run of `col` against time, labelled by `label`, with "failed at t = …"
/// for a run that stopped on an error (the caption gives the error).
fn lines(drawn: &[Drawn], label: &dyn Fn(f64) -> String, col: &str) -> Vec<Series> {
    drawn
        .iter()
        .enumerate()
        .map(|(i, (v, run, ts))| {
            let points = column(ts, col);
            let mut l = label(*v);
            if run.analysis.is_err() {
                let end = points.last().map_or(f64::NAN, |p| p.0);
                if run.status().starts_with("failed") {
                    l.push_str(&format!(" — failed at t = {} s", num(end)));
                } else {
                    l.push_str(" — not analysed");
                }
            }
            Series {
                label: Some(l),
                points,
                mark: Mark::Line,
                color: i + 1,
            }
        })
        .collect()
}

/// A caption line naming each run that has no analysis and why, or nothing.
fn failures(runs: &[&StudyRun], keys: &[(&str, &str)]) -> String {
    let bad: Vec<String> = runs
        .iter()
        .filter(|r| r.analysis.is_err())
        .map(|r| {
            let at: Vec<String> = keys
                .iter()
                .map(|(label, k)| format!("{label} = {}", r.param(k)))
                .collect();
            format!(
                "{} ({}): {}",
                at.join(", "),
                r.name,
                crate::text::shorten(&r.status(), 110)
            )
        })
        .collect();
    if bad.is_empty() {
        String::new()
    } else {
        format!("\nNot analysed: {}.", bad.join("; "))
    }
}

/// The drawn runs as ("SYMBOL = value" + `suffix`, time series), for [`resting`].
fn named<'a>(drawn: &'a [Drawn], symbol: &str, suffix: &str) -> Vec<(String, &'a Table)> {
    drawn
        .iter()
        .map(|(v, _, ts)| (format!("{symbol} = {v}{suffix}"), ts))
        .collect()
}

/// The lid's initial height of the study (µm).
fn h0(study: &Study) -> f64 {
    study.fixed_f64("piston.initial_height")
}

/// A caption line naming the drawn runs whose lid never rose above its initial height `h0`
/// (µm), or nothing: σ_top never exceeded σ0 there, so the lid law (and α, K_confine's part in
/// it) had nothing to act on before the run ended.
fn resting(drawn: &[(String, &Table)], h0: f64) -> String {
    let flat: Vec<&str> = drawn
        .iter()
        .filter(|(_, ts)| {
            ts.column("height")
                .is_ok_and(|h| h.iter().all(|h| *h <= h0 + 1e-9))
        })
        .map(|(what, _)| what.as_str())
        .collect();
    if flat.is_empty() {
        String::new()
    } else {
        format!(
            "\nThe lid stayed at its initial h = {h0} µm at every sample (σ_top below σ₀) at {}: \
             the run ends before the network can hold σ₀, so the lid law had nothing to act on.",
            flat.join("; ")
        )
    }
}

/// Legend entry of a stiffness grid value, written as in the grid (20000, not 2.00e4).
fn k_label(name: &'static str) -> impl Fn(f64) -> String {
    move |v| format!("{name} = {v} pN/µm")
}

fn alpha_label(v: f64) -> String {
    format!("α = {v}")
}

fn time_panel(title: &str, y: &str, mut series: Vec<Series>, target: Option<(f64, f64)>) -> Panel {
    if let Some((s0, t_end)) = target {
        series.push(hline(
            s0,
            0.0,
            t_end,
            Some(format!("target σ₀ = {} Pa", num(s0))),
            0,
        ));
    }
    Panel {
        title: Some(title.into()),
        x: Axis::linear("time t (s)"),
        y: Axis::linear(y),
        series,
    }
}

/// The CSV of `runs`: their swept values, status and [`Summary`] (window statistics of
/// σ_top and σ_bottom, where the run ended, its final height, v_s and when σ_top first
/// reached σ0).
fn table(study: &Study, runs: &[StudyRun], params: &[(&str, &str)]) -> super::csv::Csv {
    per_run(
        runs,
        params,
        &[
            "end_time",
            "final_height",
            "v_s",
            "sigma_top_mean",
            "sigma_top_sd",
            "sigma_bottom_mean",
            "sigma_bottom_sd",
            "first_time_sigma_top_at_target",
        ],
        |r| {
            let s = summary_of(study, r);
            let g = |pick: fn(&Summary) -> f64| opt(s.as_ref().map(pick));
            vec![
                g(|s| s.end),
                g(|s| s.height),
                opt(r.analysis.as_ref().ok().map(|a| a.v_s)),
                g(|s| s.top.0),
                g(|s| s.top.1),
                g(|s| s.bottom.0),
                g(|s| s.bottom.1),
                s.and_then(|s| s.reach).map_or_else(String::new, f),
            ]
        },
    )
}

/// Per level of `key` over the analysed runs: the mean of `value` over replicates.
fn level_means(
    study: &Study,
    runs: &[&StudyRun],
    key: &str,
    value: fn(&Summary) -> f64,
) -> Vec<(f64, f64)> {
    let owned: Vec<StudyRun> = runs.iter().map(|r| (*r).clone()).collect();
    levels(&owned, key)
        .into_iter()
        .filter_map(|v| {
            let x: Vec<f64> = runs
                .iter()
                .filter(|r| r.param(key) == v && r.analysis.is_ok())
                .filter_map(|r| summary_of(study, r).map(|s| value(&s)))
                .filter(|x| x.is_finite())
                .collect();
            (!x.is_empty()).then(|| (v, mean_sd(&x, Population).0))
        })
        .collect()
}

/// (max − min)/mean of the final heights' level means over the grid of `key`.
fn height_range(
    study: &Study,
    runs: &[&StudyRun],
    key: &str,
    what: &str,
    paper: &str,
) -> Comparison {
    let m = level_means(study, runs, key, |s| s.height);
    // the lid never left its initial height in any analysed run: the parameter had nothing to
    // act on, and a range of 0 would read as "no effect"
    let pinned = m.iter().all(|p| p.1 <= h0(study) + 1e-9);
    let ours = (m.len() >= 2 && !pinned).then(|| {
        let v: Vec<f64> = m.iter().map(|p| p.1).collect();
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(*x), b.max(*x))
            });
        (hi - lo) / mean_sd(&v, Population).0
    });
    Comparison {
        quantity: format!("(max − min)/mean of h(T) over {what}"),
        ours: ours.map(|x| (x, [f64::NAN, f64::NAN])),
        how: match ours {
            Some(_) => format!(
                "{} grid values, each the mean over its analysed replicates; no interval",
                m.len()
            ),
            None if m.len() >= 2 => format!(
                "the lid stayed at its initial {} µm in every run: nothing to compare at this \
                 scale",
                h0(study)
            ),
            None => format!("{} grid value(s) with an analysed run: need 2", m.len()),
        },
        paper: paper.into(),
        theory: "–".into(),
    }
}

fn with_stress(runs: &[StudyRun], s0: f64) -> Vec<&StudyRun> {
    runs.iter().filter(|r| r.param(STRESS) == s0).collect()
}

/// S1: σ_top(t) and σ_bottom(t) for each K_confine at σ0 = 636.6 Pa, with the target σ0.
pub fn s1(dir: &Path, study: &Study, runs: &[StudyRun]) -> Result<Written, String> {
    let at = with_stress(runs, S1_STRESS);
    if at.is_empty() {
        return Err(format!("s1: no run at σ0 = {S1_STRESS} Pa"));
    }
    let d = drawn(&at, CONFINE);
    let t_end = study.fixed_f64("run.duration");
    let label = k_label("K_confine");
    let fig = Figure {
        panels: vec![
            time_panel(
                "(A) lid stress from the penetration into the lid",
                "lid stress σ_top (Pa)",
                lines(&d, &label, "lid_stress"),
                Some((S1_STRESS, t_end)),
            ),
            time_panel(
                "(B) bottom stress from the penetration into the base",
                "bottom stress σ_bottom (Pa)",
                lines(&d, &label, "bottom_stress"),
                Some((S1_STRESS, t_end)),
            ),
        ],
        columns: 2,
        panel_size: (900, 640),
        caption: Some(format!(
            "Fig. S1, σ₀ = {} Pa, f_s = ∞, K_steric = 5000 pN/µm; one run per K_confine (the \
             first analysed replicate).\n{}{}{}",
            num(S1_STRESS),
            study.caption(runs),
            failures(&at, &[("K_confine", CONFINE)]),
            resting(&named(&d, "K_confine", ""), h0(study))
        )),
    };
    let owned: Vec<StudyRun> = at.iter().map(|r| (*r).clone()).collect();
    let csv = table(
        study,
        &owned,
        &[("confine_stiffness", CONFINE), ("stress", STRESS)],
    );
    let sd = level_means(study, &at, CONFINE, |s| s.top.1);
    let cmp = vec![Comparison {
        quantity: format!(
            "sd of σ_top in the v_s window, largest over smallest K_confine (σ0 = {} Pa)",
            num(S1_STRESS)
        ),
        ours: (sd.len() >= 2 && sd[0].1 > 0.0)
            .then(|| (sd[sd.len() - 1].1 / sd[0].1, [f64::NAN, f64::NAN])),
        how: format!(
            "K_confine = {} against {} pN/µm, each the mean over its analysed replicates; no \
             interval",
            sd.last().map_or("–".into(), |p| num(p.0)),
            sd.first().map_or("–".into(), |p| num(p.0))
        ),
        paper: "> 1 (a stiffer potential fluctuates more)".into(),
        theory: "–".into(),
    }];
    save(dir, "s1", &fig, &csv, cmp)
}

/// S2: h(t) for each K_confine at each σ0 of the confinement study (highest stress first).
pub fn s2(dir: &Path, study: &Study, runs: &[StudyRun]) -> Result<Written, String> {
    let mut stresses = levels(runs, STRESS);
    stresses.reverse();
    let label = k_label("K_confine");
    let per: Vec<(f64, Vec<Drawn>)> = stresses
        .iter()
        .map(|s0| (*s0, drawn(&with_stress(runs, *s0), CONFINE)))
        .collect();
    let flat: Vec<(String, &Table)> = per
        .iter()
        .flat_map(|(s0, d)| named(d, "K_confine", &format!(", σ₀ = {s0} Pa")))
        .collect();
    let rest = resting(&flat, h0(study));
    let panels: Vec<Panel> = per
        .iter()
        .enumerate()
        .map(|(i, (s0, d))| {
            time_panel(
                &format!("({}) σ₀ = {} Pa", (b'A' + i as u8) as char, num(*s0)),
                "height h (µm)",
                lines(d, &label, "height"),
                None,
            )
        })
        .collect();
    let all: Vec<&StudyRun> = runs.iter().collect();
    let columns = panels.len().max(1);
    let fig = Figure {
        panels,
        columns,
        panel_size: (800, 640),
        caption: Some(format!(
            "Fig. S2, f_s = ∞, K_steric = 5000 pN/µm; one run per K_confine and σ₀ (the first \
             analysed replicate).\n{}{}{rest}",
            study.caption(runs),
            failures(&all, &[("K_confine", CONFINE), ("σ₀", STRESS)])
        )),
    };
    let csv = table(
        study,
        runs,
        &[("confine_stiffness", CONFINE), ("stress", STRESS)],
    );
    let top = stresses.first().copied().unwrap_or(f64::NAN);
    let cmp = vec![height_range(
        study,
        &with_stress(runs, top),
        CONFINE,
        &format!("K_confine at σ0 = {} Pa", num(top)),
        "small for K_confine in 50–2000 pN/µm at high stress",
    )];
    save(dir, "s2", &fig, &csv, cmp)
}

/// The swept key of S3 or S4 and how its figure names it.
struct OneKey<'a> {
    /// CSV column.
    column: &'a str,
    /// Swept scene key.
    key: &'a str,
    /// Symbol for captions.
    symbol: &'a str,
    /// Legend entry of a value.
    label: &'a dyn Fn(f64) -> String,
    /// The fixed parameters, for the caption.
    lead: &'a str,
    /// What the paper says, for REPRODUCTION.md.
    paper: &'a str,
}

/// S3 (K_steric) or S4 (α): (A) h(t), as in the paper, and (B) σ_top(t) with the target σ0,
/// which shows whether the lid controller settles or oscillates.
fn one_key(
    name: &str,
    dir: &Path,
    study: &Study,
    runs: &[StudyRun],
    k: OneKey,
) -> Result<Written, String> {
    let all: Vec<&StudyRun> = runs.iter().collect();
    let d = drawn(&all, k.key);
    let s0 = study.fixed_f64(STRESS);
    let fig = Figure {
        panels: vec![
            time_panel(
                "(A) network height",
                "height h (µm)",
                lines(&d, k.label, "height"),
                None,
            ),
            time_panel(
                "(B) lid stress from the penetration into the lid",
                "lid stress σ_top (Pa)",
                lines(&d, k.label, "lid_stress"),
                Some((s0, study.fixed_f64("run.duration"))),
            ),
        ],
        columns: 2,
        panel_size: (900, 640),
        caption: Some(format!(
            "Fig. {}, σ₀ = {} Pa, f_s = ∞, {}; one run per value (the first analysed \
             replicate).\n{}{}{}",
            name.to_uppercase(),
            num(s0),
            k.lead,
            study.caption(runs),
            failures(&all, &[(k.symbol, k.key)]),
            resting(&named(&d, k.symbol, ""), h0(study))
        )),
    };
    let csv = table(study, runs, &[(k.column, k.key)]);
    let cmp = vec![height_range(study, &all, k.key, k.symbol, k.paper)];
    save(dir, name, &fig, &csv, cmp)
}

/// S3: h(t) and σ_top(t) for each K_steric at σ0 = 636.6 Pa, K_confine = 1000 pN/µm.
pub fn s3(dir: &Path, study: &Study, runs: &[StudyRun]) -> Result<Written, String> {
    let label = k_label("K_steric");
    let k = OneKey {
        column: "steric_stiffness",
        key: STERIC,
        symbol: "K_steric",
        label: &label,
        lead: "K_confine = 1000 pN/µm",
        paper: "h(t) depends on K_steric; 5000 pN/µm a compromise (not quantified)",
    };
    one_key("s3", dir, study, runs, k)
}

/// S4: h(t) and σ_top(t) for each α at σ0 = 891.3 Pa (α·K_confine sets the lid's gain).
pub fn s4(dir: &Path, study: &Study, runs: &[StudyRun]) -> Result<Written, String> {
    let k = OneKey {
        column: "attenuation",
        key: ATTENUATION,
        symbol: "α",
        label: &alpha_label,
        lead: "K_confine = 1000, K_steric = 5000 pN/µm; the lid's gain is K_path/(α·K_confine), \
               stable below 2",
        paper: "α does not impact the behaviour",
    };
    one_key("s4", dir, study, runs, k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_studies_are_valid_sweeps_that_cover_s1_and_s2() {
        for scale in [Scale::Smoke, Scale::Quick, Scale::Paper] {
            // every grid point is a valid scene (each key at each of its values, the others
            // at their first)
            for s in [confinement(scale), steric(scale), attenuation(scale)] {
                for (key, values) in &s.grid {
                    for v in values {
                        let mut o: Vec<String> =
                            s.set.iter().map(|(k, v)| format!("{k}={v}")).collect();
                        o.extend(
                            s.grid.iter().map(|(k, vs)| {
                                format!("{k}={}", if k == key { v } else { &vs[0] })
                            }),
                        );
                        crate::scene::Scene::from_toml_with_overrides(&s.scene, s.name, &o)
                            .unwrap_or_else(|e| panic!("{} {}: {e}", s.name, scale.name()));
                    }
                }
            }
            // S1's stress is in the confinement grid, and the paper's K_confine = 1000 lies
            // inside the grid's range
            let c = confinement(scale);
            let grid = |k: &str| -> Vec<f64> {
                c.grid
                    .iter()
                    .find(|g| g.0 == k)
                    .unwrap()
                    .1
                    .iter()
                    .map(|v| v.parse().unwrap())
                    .collect()
            };
            assert!(grid(STRESS).contains(&S1_STRESS));
            let k = grid(CONFINE);
            assert!(k[0] < 1000.0 && *k.last().unwrap() > 1000.0, "{k:?}");
        }
        assert_eq!(confinement(Scale::Paper).runs(), 150);
    }

    #[test]
    fn window_statistics_and_first_crossing() {
        let dir = std::env::temp_dir().join(format!("actinet-sens-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("ts.csv");
        std::fs::write(
            &p,
            "time,height,lid_stress,bottom_stress\n0,0.1,0,0\n1,0.2,10,4\n2,0.3,30,6\n3,0.5,10,8\n",
        )
        .unwrap();
        let t = Table::read(&p).unwrap();
        let s = summarise(&t, (1.0, 3.0), 25.0).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!((s.end, s.height), (3.0, 0.5));
        // σ_top over [1, 3] s: 10, 30, 10 → mean 50/3, sd √((400 + 1600 + 400)/27) = √(800/9)
        assert!((s.top.0 - 50.0 / 3.0).abs() < 1e-12);
        assert!((s.top.1 - (800.0f64 / 9.0).sqrt()).abs() < 1e-12);
        assert_eq!(s.bottom.0, 6.0);
        assert_eq!(s.reach, Some(2.0));
        // that lid rose from 0.1 µm: not named as resting; one pinned at 0.1 µm is
        assert_eq!(resting(&[("α = 1".into(), &t)], 0.1), "");
        assert!(resting(&[("α = 1".into(), &t)], 0.5).contains("at α = 1:"));
    }

    #[test]
    fn a_failed_run_is_drawn_up_to_where_it_stopped_and_named() {
        // two runs that stopped on a numerical-health error, one after 0.02 s and one after
        // 0.03 s: the figure is still drawn, from what they wrote
        let dir = std::env::temp_dir().join(format!("actinet-sens-fail-{}", std::process::id()));
        let study = attenuation(Scale::Smoke);
        let runs: Vec<StudyRun> = [(0.25, 2usize), (1.0, 3)]
            .iter()
            .map(|&(a, n)| {
                let name = format!("lid.attenuation={a}_rep0");
                let run = dir.join("attenuation/runs").join(&name);
                std::fs::create_dir_all(&run).unwrap();
                let mut ts = String::from("time,height,lid_stress,bottom_stress\n");
                for i in 0..=n {
                    let t = i as f64 * 0.01;
                    ts.push_str(&format!("{t},{},{},{}\n", 0.1 + t, 900.0 * a * t, 5.0));
                }
                std::fs::write(run.join("timeseries.csv"), ts).unwrap();
                StudyRun {
                    name,
                    seed: 1,
                    replicate: 0,
                    params: vec![(ATTENUATION.into(), a.to_string())],
                    dir: run,
                    analysis: Err("failed: lid oscillates: step 60 exceeds max_step".into()),
                }
            })
            .collect();
        let w = s4(&dir, &study, &runs).unwrap();
        let csv = std::fs::read_to_string(&w.csv).unwrap();
        let svg = std::fs::read_to_string(&w.svg).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 3, "{csv}");
        assert!(lines[1].contains(",failed: lid oscillates"), "{}", lines[1]);
        let end = |l: &str| l.split(',').nth(5).unwrap().parse::<f64>().unwrap();
        assert_eq!((end(lines[1]), end(lines[2])), (0.02, 0.03), "end_time");
        assert!(svg.contains("α = 0.25 — failed at t = 0.02 s"), "legend");
        assert!(svg.contains("Not analysed: α = 0.25"), "caption");
        assert!(
            w.comparisons[0].ours.is_none(),
            "no analysed run: no estimate"
        );
    }
}
