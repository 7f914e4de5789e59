//! Savitzky–Golay smoothing and first derivative (supplement Sec. II.A): around every sample a
//! polynomial of degree `order` is fitted by least squares to the `2·half_window + 1` samples
//! centred on it, and the smoothed value and the slope are those of the polynomial at that
//! sample. Near the ends, where no centred window fits, the first (last) `2·half_window + 1`
//! samples are used and the polynomial is evaluated at the sample itself (SciPy's
//! `mode = "interp"`), so every sample gets a value and a polynomial of degree ≤ `order` is
//! reproduced exactly everywhere. Sample times need not be equally spaced (the last row of a
//! run may fall off the sampling grid).

use super::AnalysisError;
use nalgebra::{DMatrix, DVector};

/// Filter settings: the paper uses a cubic (`order = 3`) over ±20 samples (`half_window = 20`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SavitzkyGolay {
    /// ℓ: samples on each side of the centre.
    pub half_window: usize,
    /// Degree of the local polynomial (< 2ℓ + 1).
    pub order: usize,
}

impl Default for SavitzkyGolay {
    fn default() -> Self {
        SavitzkyGolay {
            half_window: 20,
            order: 3,
        }
    }
}

/// Smoothed values and first derivative (d/dt, units of y per unit of t) at every sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Smoothed {
    /// P*(t_i).
    pub value: Vec<f64>,
    /// dP*/dt at t_i.
    pub derivative: Vec<f64>,
}

impl SavitzkyGolay {
    /// Checks the settings against a series of `n` samples.
    pub fn check(&self, n: usize) -> Result<(), AnalysisError> {
        let width = 2 * self.half_window + 1;
        if self.half_window == 0 {
            return Err(AnalysisError::Option {
                option: "--sg-half-window".into(),
                value: "0".into(),
                allowed: format!(
                    "must be at least 1, and more than half the order (--sg-order {})",
                    self.order
                ),
            });
        }
        if self.order >= width {
            return Err(AnalysisError::Option {
                option: "--sg-order".into(),
                value: self.order.to_string(),
                allowed: format!(
                    "must be below 2·half_window + 1 = {width} (--sg-half-window {})",
                    self.half_window
                ),
            });
        }
        if n < width {
            // the widest window that fits the series and still exceeds the order
            let fits = n.saturating_sub(1) / 2;
            let fix = if fits >= 1 && 2 * fits + 1 > self.order {
                format!(
                    "pass --sg-half-window {fits} or less, or sample more often \
                     (run.sample_interval)"
                )
            } else {
                format!(
                    "too few for any window of order {} (--sg-order): run longer or sample \
                     more often (run.sample_interval)",
                    self.order
                )
            };
            return Err(AnalysisError::TooShort {
                what: format!(
                    "the Savitzky–Golay window (--sg-half-window {}: 2·{} + 1 samples)",
                    self.half_window, self.half_window
                ),
                needed: format!("{width} samples"),
                got: format!("{n} samples; {fix}"),
            });
        }
        Ok(())
    }

    /// Applies the filter to `y(t)`; `t` strictly increasing.
    pub fn apply(&self, t: &[f64], y: &[f64]) -> Result<Smoothed, AnalysisError> {
        assert_eq!(t.len(), y.len(), "t and y differ in length");
        let n = t.len();
        self.check(n)?;
        let width = 2 * self.half_window + 1;
        let mut value = Vec::with_capacity(n);
        let mut derivative = Vec::with_capacity(n);
        for i in 0..n {
            let start = i.saturating_sub(self.half_window).min(n - width);
            let (c0, c1) =
                self.local_fit(&t[start..start + width], &y[start..start + width], t[i])?;
            value.push(c0);
            derivative.push(c1);
        }
        Ok(Smoothed { value, derivative })
    }

    /// Least-squares polynomial through the window, in the scaled variable u = (t − t0)/scale
    /// (keeps the normal equations well conditioned); returns P(t0) and P'(t0).
    fn local_fit(&self, t: &[f64], y: &[f64], t0: f64) -> Result<(f64, f64), AnalysisError> {
        let scale = (t[t.len() - 1] - t[0]) / 2.0;
        if !(scale.is_finite() && scale > 0.0) {
            return Err(AnalysisError::Data(format!(
                "sample times are not increasing near t = {t0} s"
            )));
        }
        let cols = self.order + 1;
        let a = DMatrix::from_fn(t.len(), cols, |r, c| ((t[r] - t0) / scale).powi(c as i32));
        let b = DVector::from_column_slice(y);
        let ata = a.transpose() * &a;
        let atb = a.transpose() * b;
        let coef = ata.cholesky().map(|ch| ch.solve(&atb)).ok_or_else(|| {
            AnalysisError::Data(format!(
                "Savitzky–Golay window around t = {t0} s is degenerate (repeated sample times)"
            ))
        })?;
        let slope = if cols > 1 { coef[1] / scale } else { 0.0 };
        Ok((coef[0], slope))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cubic(t: f64) -> f64 {
        0.3 - 1.2 * t + 0.7 * t * t - 0.05 * t * t * t
    }
    fn cubic_slope(t: f64) -> f64 {
        -1.2 + 1.4 * t - 0.15 * t * t
    }

    #[test]
    fn cubic_and_its_derivative_are_exact_everywhere_including_the_ends() {
        // 0.01 s sampling like timeseries.csv, with an off-grid last sample
        let mut t: Vec<f64> = (0..300).map(|i| i as f64 * 0.01).collect();
        t.push(2.995);
        let y: Vec<f64> = t.iter().map(|&x| cubic(x)).collect();
        let s = SavitzkyGolay::default().apply(&t, &y).unwrap();
        for (i, &x) in t.iter().enumerate() {
            assert!((s.value[i] - cubic(x)).abs() < 1e-10, "value at {x}");
            assert!(
                (s.derivative[i] - cubic_slope(x)).abs() < 1e-8,
                "slope at {x}: {} vs {}",
                s.derivative[i],
                cubic_slope(x)
            );
        }
    }

    #[test]
    fn quartic_is_not_exact_for_a_cubic_filter_but_is_for_order_four() {
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.05).collect();
        let y: Vec<f64> = t.iter().map(|&x| x.powi(4)).collect();
        let cubic = SavitzkyGolay::default().apply(&t, &y).unwrap();
        let worst = t
            .iter()
            .zip(&cubic.derivative)
            .map(|(&x, d)| (d - 4.0 * x.powi(3)).abs())
            .fold(0.0, f64::max);
        assert!(worst > 1e-3, "a cubic fit cannot follow x⁴ exactly");
        let quartic = SavitzkyGolay {
            half_window: 20,
            order: 4,
        }
        .apply(&t, &y)
        .unwrap();
        for (&x, d) in t.iter().zip(&quartic.derivative) {
            assert!((d - 4.0 * x.powi(3)).abs() < 1e-7 * (1.0 + x.powi(3)));
        }
    }

    #[test]
    fn matches_the_published_five_point_quadratic_smoothing_coefficients() {
        // Savitzky & Golay (1964), quadratic/cubic, 5 points: (−3, 12, 17, 12, −3)/35, and
        // first derivative (−2, −1, 0, 1, 2)/10 for the quadratic
        let t: Vec<f64> = (0..5).map(|i| i as f64).collect();
        for k in 0..5 {
            let mut y = vec![0.0; 5];
            y[k] = 1.0;
            let s = SavitzkyGolay {
                half_window: 2,
                order: 2,
            }
            .apply(&t, &y)
            .unwrap();
            let smooth = [-3.0, 12.0, 17.0, 12.0, -3.0][k] / 35.0;
            let slope = [-2.0, -1.0, 0.0, 1.0, 2.0][k] / 10.0;
            assert!((s.value[2] - smooth).abs() < 1e-12);
            assert!((s.derivative[2] - slope).abs() < 1e-12);
        }
    }

    #[test]
    fn too_short_a_series_or_too_high_an_order_is_an_error() {
        let t: Vec<f64> = (0..10).map(|i| i as f64).collect();
        let err = SavitzkyGolay::default()
            .apply(&t, &t)
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with(
                "the Savitzky–Golay window (--sg-half-window 20: 2·20 + 1 samples) \
                             needs 41 samples; got 10 samples; pass --sg-half-window 4 or less"
            ),
            "{err}"
        );
        // a series too short for any window above the order says so
        let err = SavitzkyGolay::default()
            .apply(&t[..3], &t[..3])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("got 3 samples; too few for any window of order 3 (--sg-order)"),
            "{err}"
        );
        let err = SavitzkyGolay {
            half_window: 2,
            order: 5,
        }
        .apply(&t, &t)
        .unwrap_err();
        assert!(
            err.to_string().starts_with("--sg-order = 5: must be below"),
            "{err}"
        );
        let err = SavitzkyGolay {
            half_window: 0,
            order: 3,
        }
        .apply(&t, &t)
        .unwrap_err();
        assert!(
            err.to_string()
                .starts_with("--sg-half-window = 0: must be at least 1"),
            "{err}"
        );
    }
}
