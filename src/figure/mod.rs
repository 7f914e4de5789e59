//! `actinet figure NAME --out DIR`: the seed paper's figures, each regenerated from pinned
//! seeds by one command (`docs/figures.md`).
//!
//! A figure is a [`study::Study`] (a sweep over scene keys times replicates, at one of three
//! [`Scale`]s) run through the sweep machinery into `DIR/<study>/` (so it resumes and can go to
//! SLURM), the analysis of each run by [`crate::analysis::analyze_run`], and a plot
//! (`DIR/NAME.png`, `DIR/NAME.svg`) with `DIR/NAME.csv`, the points behind it. Figures that
//! share a study (Fig. 2 and S5–S9 all come from the stress sweep) share its runs.
//!
//! Families: [`stress`] (Fig. 2, S5–S9), [`free`] (Fig. 3, S12), [`stall`] (Fig. 4, S13),
//! [`layers`] (S10, S11), [`sensitivity`] (S1–S4). [`reproduce`] writes REPRODUCTION.md from all of them.

pub mod cli;
pub mod csv;
pub mod free;
pub mod layers;
pub mod panels;
pub mod reproduce;
pub mod sensitivity;
pub mod stall;
pub mod stress;
pub mod study;

use crate::plot::Figure;
use std::path::{Path, PathBuf};
use study::{Execution, Study, StudyRun};

/// How big a figure's sweep is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Scale {
    /// Seconds: a tiny piston and a fraction of a second per run (tests; the numbers mean
    /// nothing).
    Smoke,
    /// Under an hour per figure on 2 cores: a smaller piston, runs of 1.5 s, few points.
    Quick,
    /// The paper's parameters and counts (cluster: see docs/figures.md for the cost).
    Paper,
}

impl Scale {
    /// Lower-case name, as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Scale::Smoke => "smoke",
            Scale::Quick => "quick",
            Scale::Paper => "paper",
        }
    }

    /// Piston radius R (µm), run length T (s) and sample interval (s) of the scale.
    pub fn geometry(self) -> (f64, f64, f64) {
        match self {
            Scale::Smoke => (0.12, 0.6, 0.005),
            Scale::Quick => (0.2, 1.5, 0.01),
            Scale::Paper => (0.5, 15.0, 0.01),
        }
    }

    /// The `[set]` overrides of R, T and the sample interval.
    pub fn set(self) -> Vec<(String, String)> {
        let (r, t, dt) = self.geometry();
        vec![
            ("piston.radius".into(), r.to_string()),
            ("run.duration".into(), t.to_string()),
            ("run.sample_interval".into(), dt.to_string()),
        ]
    }
}

/// The figures, with the family that draws each.
pub const FIGURES: [(&str, &str); 17] = [
    (
        "fig2",
        "h(t), ρ(t), v_s(σ0) and ρ_s(σ0) with the two-regime fit (f_s = ∞)",
    ),
    ("fig3", "free growth: h(t) ∝ t^β for several k, and v_d(k)"),
    (
        "fig4",
        "stall threshold: v_s against f_s, and rescaled against f_s/σ0",
    ),
    (
        "s1",
        "lid and bottom stress σ_top(t), σ_bottom(t) for several K_confine",
    ),
    ("s2", "h(t) for several K_confine at three stresses"),
    ("s3", "h(t) and σ_top(t) for several K_steric"),
    ("s4", "h(t) and σ_top(t) for several lid attenuations α"),
    ("s5", "nucleator states FF, AF, AA against time"),
    (
        "s6",
        "Savitzky–Golay velocity and density against time, with the estimation windows",
    ),
    ("s7", "bootstrap distribution of the exponents η_v and η_ρ"),
    ("s8", "actin volume and mean filament length against time"),
    ("s9", "drag stress σ_d(t) and σ_d/σ0"),
    (
        "s10",
        "layers at high k: segment heights and local densities, coloured by birth time",
    ),
    ("s11", "layers at low k (as S10)"),
    ("s12", "free growth: ρ(t) ∝ t^γ for several k, and ρ_d(k)"),
    ("s13", "v_s against σ0 at f_s = 3.87 pN, linear and log–log"),
    (
        "all",
        "every figure above (each study run once), as `actinet reproduce` does",
    ),
];

/// One of our numbers beside the paper's, for REPRODUCTION.md.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// What is compared (e.g. "η_v, v_s ∝ σ0^η above the transition").
    pub quantity: String,
    /// Our estimate and its interval, when there is one.
    pub ours: Option<(f64, [f64; 2])>,
    /// How the interval was made, or why there is no estimate.
    pub how: String,
    /// The paper's value.
    pub paper: String,
    /// The theory's value.
    pub theory: String,
}

/// What a figure command wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// Figure name (`fig2`, `s9`, ...).
    pub name: String,
    /// `DIR/NAME.png`, `.svg`, `.csv`.
    pub png: PathBuf,
    pub svg: PathBuf,
    pub csv: PathBuf,
    /// Rows of the CSV.
    pub rows: usize,
    /// The figure's caption line (scale, parameters, counts).
    pub caption: String,
    /// Numbers for REPRODUCTION.md.
    pub comparisons: Vec<Comparison>,
}

/// Draws a finished figure: `DIR/NAME.png`, `.svg` and `.csv`.
pub fn save(
    dir: &Path,
    name: &str,
    fig: &Figure,
    table: &csv::Csv,
    comparisons: Vec<Comparison>,
) -> Result<Written, String> {
    let stem = dir.join(name);
    fig.save(&stem).map_err(|e| e.to_string())?;
    let csv = stem.with_extension("csv");
    table.write(&csv)?;
    Ok(Written {
        name: name.into(),
        png: stem.with_extension("png"),
        svg: stem.with_extension("svg"),
        csv,
        rows: table.rows.len(),
        caption: fig.caption.clone().unwrap_or_default(),
        comparisons,
    })
}

/// The study behind figure `name` at `scale`.
pub fn study_of(name: &str, scale: Scale) -> Result<Study, String> {
    Ok(match name {
        "fig2" | "s5" | "s6" | "s7" | "s8" | "s9" => stress::study(scale),
        "fig3" | "s12" => free::study(scale),
        "fig4" => stall::study(scale),
        "s13" => stall::stress_study(scale),
        "s10" | "s11" => layers::study(scale),
        "s1" | "s2" => sensitivity::confinement(scale),
        "s3" => sensitivity::steric(scale),
        "s4" => sensitivity::attenuation(scale),
        _ => return Err(unknown(name)),
    })
}

fn unknown(name: &str) -> String {
    let names: Vec<&str> = FIGURES.iter().map(|(n, _)| *n).collect();
    format!(
        "figure {name:?}: unknown; the figures are {}",
        names.join(", ")
    )
}

/// Runs the study of figure `name` (what is not done yet) and draws it into `dir`. Returns
/// `None` when the runs were handed to SLURM instead.
pub fn make(
    name: &str,
    dir: &Path,
    scale: Scale,
    exec: &Execution,
) -> Result<Option<Written>, String> {
    let study = study_of(name, scale)?;
    let Some(runs) = study.execute(dir, exec)? else {
        return Ok(None);
    };
    draw(name, dir, &study, &runs).map(Some)
}

/// Draws figure `name` from the analysed runs of its study.
pub fn draw(name: &str, dir: &Path, study: &Study, runs: &[StudyRun]) -> Result<Written, String> {
    match name {
        "fig2" => stress::fig2(dir, study, runs),
        "s5" => stress::s5(dir, study, runs),
        "s6" => stress::s6(dir, study, runs),
        "s7" => stress::s7(dir, study, runs),
        "s8" => stress::s8(dir, study, runs),
        "s9" => stress::s9(dir, study, runs),
        "fig3" => free::fig3(dir, study, runs),
        "s12" => free::s12(dir, study, runs),
        "fig4" => stall::fig4(dir, study, runs),
        "s13" => stall::s13(dir, study, runs),
        "s10" | "s11" => layers::figure(name, dir, study, runs),
        "s1" => sensitivity::s1(dir, study, runs),
        "s2" => sensitivity::s2(dir, study, runs),
        "s3" => sensitivity::s3(dir, study, runs),
        "s4" => sensitivity::s4(dir, study, runs),
        _ => Err(unknown(name)),
    }
}

/// Wall time of one study in [`make_all`].
#[derive(Debug, Clone, PartialEq)]
pub struct StudyTime {
    /// Study (folder) name.
    pub study: String,
    /// Runs in it.
    pub runs: usize,
    /// Wall-clock seconds this call spent on it (runs already done cost nothing).
    pub seconds: f64,
    /// The single-core estimate of [`Study::estimated_cost`] (s).
    pub estimated: f64,
    /// Sum of the runs' own wall times (`summary.json`'s `wall_time_s`, s), whenever they ran.
    pub run_seconds: f64,
}

/// What [`make_all`] made: the figures drawn, the time of each study, and the figures that
/// could not be drawn with why (too few runs for an estimate, say).
pub type All = (Vec<Written>, Vec<StudyTime>, Vec<(String, String)>);

/// Every figure (or those named in `only`), each study run once (in the order of
/// [`FIGURES`]), with the time each study took; a figure that cannot be drawn is reported,
/// not fatal to the others. After `--slurm` (nothing run) the lists are empty.
pub fn make_all(
    dir: &Path,
    scale: Scale,
    exec: &Execution,
    only: Option<&[String]>,
) -> Result<All, String> {
    if let Some(names) = only {
        for n in names {
            if n == "all" || !FIGURES.iter().any(|(f, _)| f == n) {
                return Err(unknown(n));
            }
        }
    }
    let mut done: Vec<(Study, Vec<StudyRun>)> = Vec::new();
    let mut times = Vec::new();
    let mut out = Vec::new();
    let mut failed = Vec::new();
    // studies handed to SLURM (each written once)
    let mut submitted: Vec<&str> = Vec::new();
    let wanted = |n: &str| n != "all" && only.is_none_or(|o| o.iter().any(|x| x == n));
    for (name, _) in FIGURES.iter().filter(|(n, _)| wanted(n)) {
        let study = study_of(name, scale)?;
        let key = study.name;
        if submitted.contains(&key) {
            continue;
        }
        if !done.iter().any(|(s, _)| s.name == key) {
            let started = std::time::Instant::now();
            let Some(runs) = study.execute(dir, exec)? else {
                submitted.push(key);
                continue;
            };
            times.push(StudyTime {
                study: study.name.into(),
                runs: runs.len(),
                seconds: started.elapsed().as_secs_f64(),
                estimated: study.estimated_cost(),
                run_seconds: runs.iter().map(study::wall_time).sum(),
            });
            done.push((study, runs));
        }
        if let Some((study, runs)) = done.iter().find(|(s, _)| s.name == key) {
            match draw(name, dir, study, runs) {
                Ok(w) => out.push(w),
                Err(e) => {
                    eprintln!("actinet: figure: {name}: not drawn: {e}");
                    failed.push((name.to_string(), e));
                }
            }
        }
    }
    Ok((out, times, failed))
}

/// Up to `n` values of `levels`, evenly spread over it (first and last kept).
pub fn spread(levels: &[f64], n: usize) -> Vec<f64> {
    if levels.len() <= n || n < 2 {
        return levels.to_vec();
    }
    (0..n)
        .map(|i| levels[(i * (levels.len() - 1) + (n - 1) / 2) / (n - 1)])
        .collect()
}

/// A number for a legend: 3 significant digits; powers of ten in superscripts (5.45×10⁻³).
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if (0.01..10000.0).contains(&a) {
        let digits = (2 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{v:.2e}");
        match s.split_once('e').map(|(m, e)| (m, e.parse::<i32>())) {
            Some((m, Ok(e))) => format!("{m}×10{}", crate::text::superscript(e)),
            _ => s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn legend_numbers_write_powers_of_ten_in_superscripts() {
        assert_eq!(num(0.00545), "5.45×10⁻³");
        assert_eq!(num(-2.0e5), "-2.00×10⁵");
        assert_eq!(num(636.6), "637");
        assert_eq!(num(0.05), "0.05");
        assert_eq!(num(f64::NAN), "–");
    }
}
