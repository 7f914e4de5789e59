//! Stationary-state estimators of the supplement (Sec. II.A, Fig. S6) and the drag stress of
//! Fig. S9.

use super::AnalysisError;
use serde::Serialize;

/// Mean of a series over a time window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WindowMean {
    /// Mean of the samples with `start ≤ t ≤ end`.
    pub mean: f64,
    /// Their standard deviation (spread in time, not an error of the mean: samples are
    /// correlated).
    pub sd: f64,
    /// Samples in the window.
    pub n: usize,
    /// The window (s).
    pub start: f64,
    pub end: f64,
}

/// Mean of `y` over the samples with `start ≤ t ≤ end` (at least 2). `what` names the quantity
/// and `option` the command-line option that sets the window, for the error.
pub fn window_mean(
    t: &[f64],
    y: &[f64],
    start: f64,
    end: f64,
    what: &str,
    option: &str,
) -> Result<WindowMean, AnalysisError> {
    let t_last = t.last().copied().unwrap_or(0.0);
    if !(start.is_finite() && end > start) {
        return Err(AnalysisError::Option {
            option: option.into(),
            value: format!("[{start}, {end}] s"),
            allowed: "the window must end after it starts".into(),
        });
    }
    // the window may not reach past the run (beyond one part in 1e9 of rounding)
    if end > t_last * (1.0 + 1e-9) + 1e-12 {
        return Err(AnalysisError::TooShort {
            what: format!("{what} over [{start}, {end}] s ({option})"),
            needed: format!("a run reaching t = {end} s"),
            got: format!("a run ending at t = {t_last} s"),
        });
    }
    let vals: Vec<f64> = t
        .iter()
        .zip(y)
        .filter(|(t, _)| **t >= start && **t <= end * (1.0 + 1e-12))
        .map(|(_, y)| *y)
        .collect();
    if vals.len() < 2 {
        return Err(AnalysisError::TooShort {
            what: format!("{what} over [{start}, {end}] s ({option})"),
            needed: "2 samples in the window".into(),
            got: format!("{} samples", vals.len()),
        });
    }
    let (mean, sd) = crate::stats::mean_sd(&vals, crate::stats::Spread::Sample);
    Ok(WindowMean {
        mean,
        sd,
        n: vals.len(),
        start,
        end,
    })
}

/// σ_d(t) = Γ(t)·v(t)/S (Pa): the stress the network's drag Γ (pN·s/µm) opposes to growth at
/// velocity v (µm/s) over the piston area S (µm²).
pub fn drag_stress(drag: &[f64], velocity: &[f64], area: f64) -> Vec<f64> {
    drag.iter()
        .zip(velocity)
        .map(|(g, v)| g * v / area)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_mean_of_a_known_series() {
        let t: Vec<f64> = (0..=1500).map(|i| i as f64 * 0.01).collect();
        let y: Vec<f64> = t.iter().map(|t| 2.0 * t).collect();
        let w = window_mean(&t, &y, 5.0, 7.0, "v_s", "--window-start/--window-end").unwrap();
        // 2t averaged over the 201 samples of [5, 7]: exactly 12
        assert_eq!(w.n, 201);
        assert!((w.mean - 12.0).abs() < 1e-12);
        let last = window_mean(&t, &y, 14.0, 15.0, "rho_s", "--density-window").unwrap();
        assert!((last.mean - 29.0).abs() < 1e-12);
    }

    #[test]
    fn a_window_beyond_the_run_is_an_error_naming_the_option() {
        let t: Vec<f64> = (0..=300).map(|i| i as f64 * 0.01).collect();
        let err = window_mean(&t, &t, 5.0, 7.0, "v_s", "--window-end").unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("--window-end") && msg.contains("t = 3 s"),
            "{msg}"
        );
    }

    #[test]
    fn drag_stress_is_gamma_v_over_s() {
        let s = std::f64::consts::PI * 0.25;
        let d = drag_stress(&[2.0, 4.0], &[0.5, 0.25], s);
        assert!((d[0] - 1.0 / s).abs() < 1e-15 && (d[1] - 1.0 / s).abs() < 1e-15);
    }
}
