//! `actinet analyze DIR`: the estimators of the supplement on one run's `timeseries.csv`,
//! written to `DIR/analysis.json`.
//!
//! * velocity v(t): Savitzky–Golay derivative of the height h(t) (cubic, ±20 samples);
//! * v_s: mean of v(t) over the velocity window (5–7 s); ρ_s: mean density over the last
//!   second of the run (Fig. S6);
//! * drag stress σ_d(t) = Γ(t)·v(t)/S and σ_d/σ0 (Fig. S9);
//! * the load the network felt over the velocity window: the mean of `lid_stress_mean`, beside
//!   σ0;
//! * h = A·t^β and ρ = B·t^γ fitted in log–log space over the fit window (default from 1 s to
//!   the end of the run), with 95 % Student-t intervals and the paper's bootstrap (300
//!   half-samples without replacement, seeded by the run's seed).
//!
//! A run that does not reach a window is an error naming the option that sets it; no estimate
//! is extrapolated or silently narrowed.

use super::bootstrap::{subsample_bootstrap, BootstrapOptions, BootstrapSummary};
use super::fit::{fit_power_law, PowerLawFit};
use super::savgol::SavitzkyGolay;
use super::stationary::{drag_stress, window_mean, WindowMean};
use super::table::Table;
use super::AnalysisError;
use crate::scene::Scene;
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// Settings of `actinet analyze` (defaults: the supplement's).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnalysisOptions {
    /// Velocity window for v_s (s): 5–7 s.
    pub window_start: f64,
    pub window_end: f64,
    /// Length of the final stretch over which ρ_s is averaged (s): 1.
    pub density_window: f64,
    /// Fit window of h(t) and ρ(t) (s); `None` = from 1 s / to the end of the run.
    pub fit_start: Option<f64>,
    pub fit_end: Option<f64>,
    /// Savitzky–Golay half-window (samples) and polynomial order.
    pub sg_half_window: usize,
    pub sg_order: usize,
    /// Bootstrap resamples and subsample share.
    pub bootstrap_resamples: usize,
    pub bootstrap_fraction: f64,
}

/// Default start of the fit window (s): skips the first second, where the lid still sits at
/// its floor `piston.initial_height` and h(t) is not yet a power law.
pub const DEFAULT_FIT_START: f64 = 1.0;

impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions {
            window_start: 5.0,
            window_end: 7.0,
            density_window: 1.0,
            fit_start: None,
            fit_end: None,
            sg_half_window: 20,
            sg_order: 3,
            bootstrap_resamples: 300,
            bootstrap_fraction: 0.5,
        }
    }
}

/// A power-law fit of one observable against time, with its bootstrap.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeFit {
    /// The fit over the whole fit window.
    #[serde(flatten)]
    pub fit: PowerLawFit,
    /// The paper's bootstrap of the exponent.
    pub exponent_bootstrap: BootstrapSummary,
}

/// Drag stress over the run (Fig. S9).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DragStress {
    /// Mean σ_d = Γ·v/S over the velocity window (Pa).
    pub mean_in_window: f64,
    /// σ_d at the last sample (Pa).
    pub final_value: f64,
    /// Mean of σ_d/σ0 over the velocity window; null at σ0 = 0 (or without a lid).
    pub ratio_mean_in_window: Option<f64>,
    /// σ_d/σ0 at the last sample.
    pub ratio_final: Option<f64>,
    /// Largest σ_d/σ0 over the run.
    pub ratio_max: Option<f64>,
    /// First time σ_d exceeds σ0 (s); null if it never does (Fig. S9's equality threshold).
    pub first_time_above_stress: Option<f64>,
}

/// Contents of `analysis.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Analysis {
    /// actinet version that made the analysis.
    pub actinet_version: String,
    /// The settings used.
    pub options: AnalysisOptions,
    /// σ0 of the run (Pa); null without a lid.
    pub stress: Option<f64>,
    /// Piston area S = πR² (µm²).
    pub area: f64,
    /// Stationary velocity (µm/s) and its window.
    pub v_s: f64,
    pub v_s_stats: WindowMean,
    /// Stationary density (µm⁻²) and its window.
    pub rho_s: f64,
    pub rho_s_stats: WindowMean,
    /// h = A·t^β over the fit window: β, its 95 % interval, A (µm/s^β) and its interval.
    pub height_exponent: f64,
    pub height_exponent_ci: [f64; 2],
    pub height_prefactor: f64,
    pub height_prefactor_ci: [f64; 2],
    /// The fit window used (s).
    pub fit_window: [f64; 2],
    pub height_fit: TimeFit,
    /// ρ = B·t^γ over the same window.
    pub density_fit: TimeFit,
    pub drag_stress: DragStress,
    /// Mean over the velocity window of `lid_stress_mean`, the load the network felt (Pa);
    /// null for runs written without that column.
    pub applied_stress: Option<WindowMean>,
    /// The lid sat on its floor (`piston.initial_height`) at every sample of the velocity
    /// window: v_s there is not growth under load (the network had not reached the lid).
    pub lid_on_floor_in_window: bool,
}

/// Velocity v(t) (µm/s) from `h(t)` by the Savitzky–Golay derivative.
pub fn velocity(t: &[f64], h: &[f64], sg: &SavitzkyGolay) -> Result<Vec<f64>, AnalysisError> {
    Ok(sg.apply(t, h)?.derivative)
}

/// Analyses the run in `dir` (its `timeseries.csv` and `scene.toml`).
pub fn analyze_run(dir: &Path, opts: &AnalysisOptions) -> Result<Analysis, AnalysisError> {
    let scene_path = dir.join("scene.toml");
    let (scene, _) = Scene::load(&scene_path, &[]).map_err(|e| {
        let hint = match e {
            crate::error::SceneError::Io { .. } => {
                format!("; {}", crate::output::not_a_run_folder(dir))
            }
            _ => String::new(),
        };
        AnalysisError::Data(format!("{e}{hint}"))
    })?;
    let piston = scene.piston.as_ref().ok_or_else(|| {
        AnalysisError::Data(format!(
            "{}: the run has no [piston], so no area S for densities and stresses",
            scene_path.display()
        ))
    })?;
    let area = std::f64::consts::PI * piston.radius * piston.radius;
    let stress = scene.lid.as_ref().map(|l| l.stress);
    let ts = Table::read(&dir.join("timeseries.csv"))?;
    let t = ts.column("time")?;
    let h = ts.column("height")?;
    let rho = ts.column("density")?;
    let drag = ts.column("drag")?;
    let t_last = t.last().copied().unwrap_or(0.0);

    let sg = SavitzkyGolay {
        half_window: opts.sg_half_window,
        order: opts.sg_order,
    };
    let v = velocity(t, h, &sg)?;
    let v_s = window_mean(
        t,
        &v,
        opts.window_start,
        opts.window_end,
        "the stationary velocity v_s",
        "--window-start/--window-end",
    )?;
    if !(opts.density_window.is_finite() && opts.density_window > 0.0) {
        return Err(AnalysisError::Option {
            option: "--density-window".into(),
            value: opts.density_window.to_string(),
            allowed: "must be positive (s)".into(),
        });
    }
    let rho_s = window_mean(
        t,
        rho,
        t_last - opts.density_window,
        t_last,
        "the stationary density rho_s",
        "--density-window",
    )?;

    let fit_window = [
        opts.fit_start.unwrap_or(DEFAULT_FIT_START),
        opts.fit_end.unwrap_or(t_last),
    ];
    let fit_ok = fit_window[0].is_finite()
        && fit_window[0] > 0.0
        && fit_window[1] > fit_window[0]
        && fit_window[1] <= t_last;
    if !fit_ok {
        return Err(AnalysisError::Option {
            option: "--fit-start/--fit-end".into(),
            value: format!("[{}, {}] s", fit_window[0], fit_window[1]),
            allowed: format!("need 0 < start < end ≤ {t_last} s (the end of the run)"),
        });
    }
    let in_fit: Vec<usize> = (0..t.len())
        .filter(|&i| t[i] >= fit_window[0] && t[i] <= fit_window[1])
        .collect();
    let seed = scene.run.seed.0;
    let height_fit = time_fit(t, h, &in_fit, opts, seed, 0)?;
    let density_fit = time_fit(t, rho, &in_fit, opts, seed, 1)?;

    let sd = drag_stress(drag, &v, area);
    let in_window = |i: &usize| t[*i] >= opts.window_start && t[*i] <= opts.window_end;
    let idx: Vec<usize> = (0..t.len()).filter(in_window).collect();
    let mean_in_window = idx.iter().map(|&i| sd[i]).sum::<f64>() / idx.len() as f64;
    let applied_stress = match ts.column("lid_stress_mean") {
        Ok(felt) => Some(window_mean(
            t,
            felt,
            opts.window_start,
            opts.window_end,
            "the applied load",
            "--window-start/--window-end",
        )?),
        Err(_) => None,
    };
    let lid_on_floor_in_window =
        scene.lid.is_some() && idx.iter().all(|&i| h[i] <= piston.initial_height);
    let s0 = stress.filter(|s| *s > 0.0);
    let drag_stress = DragStress {
        mean_in_window,
        final_value: *sd.last().expect("non-empty"),
        ratio_mean_in_window: s0.map(|s| mean_in_window / s),
        ratio_final: s0.map(|s| sd[sd.len() - 1] / s),
        ratio_max: s0.map(|s| sd.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b)) / s),
        first_time_above_stress: s0.and_then(|s| (0..t.len()).find(|&i| sd[i] > s).map(|i| t[i])),
    };

    Ok(Analysis {
        actinet_version: crate::VERSION.into(),
        options: opts.clone(),
        stress,
        area,
        v_s: v_s.mean,
        v_s_stats: v_s,
        rho_s: rho_s.mean,
        rho_s_stats: rho_s,
        height_exponent: height_fit.fit.exponent,
        height_exponent_ci: height_fit.fit.exponent_ci,
        height_prefactor: height_fit.fit.prefactor,
        height_prefactor_ci: height_fit.fit.prefactor_ci,
        fit_window,
        height_fit,
        density_fit,
        drag_stress,
        applied_stress,
        lid_on_floor_in_window,
    })
}

/// y = A·t^β over the samples `idx`, with the bootstrap stream (seed, entity).
fn time_fit(
    t: &[f64],
    y: &[f64],
    idx: &[usize],
    opts: &AnalysisOptions,
    seed: u64,
    entity: u64,
) -> Result<TimeFit, AnalysisError> {
    let pick = |sel: &[usize]| -> (Vec<f64>, Vec<f64>) {
        (
            sel.iter().map(|&k| t[idx[k]]).collect(),
            sel.iter().map(|&k| y[idx[k]]).collect(),
        )
    };
    let all: Vec<usize> = (0..idx.len()).collect();
    let (x, yy) = pick(&all);
    let fit = fit_power_law(&x, &yy)?;
    let boot = BootstrapOptions {
        resamples: opts.bootstrap_resamples,
        fraction: opts.bootstrap_fraction,
        seed,
        entity,
    };
    let exponent_bootstrap = subsample_bootstrap(idx.len(), &boot, |sel| {
        let (x, yy) = pick(sel);
        fit_power_law(&x, &yy).ok().map(|f| f.exponent)
    })?;
    Ok(TimeFit {
        fit,
        exponent_bootstrap,
    })
}

impl Analysis {
    /// Writes `dir/analysis.json` atomically.
    pub fn write(&self, dir: &Path) -> Result<(), AnalysisError> {
        let text = serde_json::to_string_pretty(self).expect("analysis serialises") + "\n";
        crate::output::atomic::write_atomic_with(&dir.join("analysis.json"), |w| {
            w.write_all(text.as_bytes())
        })
        .map_err(|e| AnalysisError::Io {
            path: e.path.display().to_string(),
            reason: e.source.to_string(),
        })
    }

    /// A short human-readable table of the main results.
    pub fn table(&self) -> String {
        let ci = |c: [f64; 2]| format!("[{:.4}, {:.4}]", c[0], c[1]);
        let opt = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.4}"));
        let when = |v: Option<f64>| v.map_or("never".to_string(), |v| format!("at t = {v} s"));
        let mut s = String::new();
        if self.lid_on_floor_in_window {
            s.push_str(
                "note: the lid sat on its floor through the whole velocity window: the network had \
                 not reached it, so v_s = 0 is not growth under load (run longer, or move the \
                 window with --window-start/--window-end)\n",
            );
        }
        let mut row = |k: &str, v: String, note: String| {
            s.push_str(&format!("{k:<26} {v:>14}  {note}\n"));
        };
        row(
            "v_s (µm/s)",
            format!("{:.4}", self.v_s),
            format!(
                "mean over [{}, {}] s, sd {:.3}",
                self.v_s_stats.start, self.v_s_stats.end, self.v_s_stats.sd
            ),
        );
        row(
            "rho_s (µm⁻²)",
            format!("{:.2}", self.rho_s),
            format!(
                "mean over [{:.3}, {:.3}] s, sd {:.3}",
                self.rho_s_stats.start, self.rho_s_stats.end, self.rho_s_stats.sd
            ),
        );
        row(
            "height exponent β",
            format!("{:.4}", self.height_exponent),
            format!(
                "95% CI {}, bootstrap se {:.4}, fit over [{}, {}] s",
                ci(self.height_exponent_ci),
                self.height_fit.exponent_bootstrap.standard_error,
                self.fit_window[0],
                self.fit_window[1]
            ),
        );
        row(
            "height prefactor A",
            format!("{:.4}", self.height_prefactor),
            format!("95% CI {} (µm/s^β)", ci(self.height_prefactor_ci)),
        );
        row(
            "density exponent γ",
            format!("{:.4}", self.density_fit.fit.exponent),
            format!("95% CI {}", ci(self.density_fit.fit.exponent_ci)),
        );
        if let Some(a) = &self.applied_stress {
            let against = match self.stress.filter(|s| *s > 0.0) {
                Some(s0) => format!(", {:.4} of σ0 = {s0} Pa", a.mean / s0),
                None => String::new(),
            };
            row(
                "applied load σ_top (Pa)",
                format!("{:.3}", a.mean),
                format!(
                    "mean of lid_stress_mean over [{}, {}] s, sd {:.3}{against}",
                    a.start, a.end, a.sd
                ),
            );
        }
        row(
            "drag stress σ_d (Pa)",
            format!("{:.3}", self.drag_stress.mean_in_window),
            "mean over the velocity window".into(),
        );
        let note = if self.drag_stress.ratio_max.is_some() {
            format!(
                "mean over the velocity window; max {}; σ_d > σ0 first {}",
                opt(self.drag_stress.ratio_max),
                when(self.drag_stress.first_time_above_stress)
            )
        } else {
            "undefined without an applied stress (σ0 = 0)".into()
        };
        row("σ_d/σ0", opt(self.drag_stress.ratio_mean_in_window), note);
        s
    }
}
