//! Least-squares fits in log–log space: a power law y = A·x^β (ordinary least squares of
//! ln y on ln x, so the noise is taken as multiplicative) and a two-regime (broken) power law
//! whose breakpoint is located by profile least squares. Confidence intervals are Student-t
//! intervals from the residual variance (95 % by default) for the coefficients, and the
//! profile (F-test) interval for the breakpoint.

use super::AnalysisError;
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor, StudentsT};

/// Confidence level of every interval this module reports.
pub const CONFIDENCE: f64 = 0.95;

/// y = intercept + slope·x fitted by ordinary least squares.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LinearFit {
    pub slope: f64,
    pub intercept: f64,
    /// Standard error of the slope.
    pub slope_se: f64,
    /// Standard error of the intercept.
    pub intercept_se: f64,
    /// Residual sum of squares.
    pub rss: f64,
    /// Points used.
    pub n: usize,
}

impl LinearFit {
    /// Half-width of the `CONFIDENCE` Student-t interval for `se` at n − 2 degrees of freedom.
    pub fn half_width(&self, se: f64) -> f64 {
        student_t_quantile(self.n - 2) * se
    }
}

/// Two-sided Student-t quantile at `CONFIDENCE` for `df` degrees of freedom (df ≥ 1).
pub fn student_t_quantile(df: usize) -> f64 {
    let t = StudentsT::new(0.0, 1.0, df as f64).expect("df ≥ 1");
    t.inverse_cdf(0.5 + CONFIDENCE / 2.0)
}

/// Ordinary least squares of `y` on `x` (at least 3 points, x not all equal).
pub fn linear_fit(x: &[f64], y: &[f64]) -> Result<LinearFit, AnalysisError> {
    assert_eq!(x.len(), y.len());
    let n = x.len();
    if n < 3 {
        return Err(AnalysisError::TooShort {
            what: "a straight-line fit with an error estimate".into(),
            needed: "3 points".into(),
            got: format!("{n} points"),
        });
    }
    let nf = n as f64;
    let mx = x.iter().sum::<f64>() / nf;
    let my = y.iter().sum::<f64>() / nf;
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    if !(sxx.is_finite() && sxx > 0.0 && sxy.is_finite()) {
        return Err(AnalysisError::Data(
            "fit abscissae are all equal or not finite".into(),
        ));
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let rss: f64 = x
        .iter()
        .zip(y)
        .map(|(a, b)| {
            let r = b - intercept - slope * a;
            r * r
        })
        .sum();
    let s2 = rss / (nf - 2.0);
    Ok(LinearFit {
        slope,
        intercept,
        slope_se: (s2 / sxx).sqrt(),
        intercept_se: (s2 * (1.0 / nf + mx * mx / sxx)).sqrt(),
        rss,
        n,
    })
}

/// y = A·x^β fitted as ln y = ln A + β·ln x.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PowerLawFit {
    /// β.
    pub exponent: f64,
    /// Standard error of β.
    pub exponent_se: f64,
    /// 95 % confidence interval of β.
    pub exponent_ci: [f64; 2],
    /// A (units of y / units of x^β).
    pub prefactor: f64,
    /// 95 % confidence interval of A (exp of the interval of ln A; asymmetric).
    pub prefactor_ci: [f64; 2],
    /// Points used.
    pub n: usize,
}

/// Fits y = A·x^β to the points with x > 0 and y > 0 (others are an error: a logarithm of
/// them has no meaning).
pub fn fit_power_law(x: &[f64], y: &[f64]) -> Result<PowerLawFit, AnalysisError> {
    let (lx, ly) = logs(x, y)?;
    let f = linear_fit(&lx, &ly)?;
    let hb = f.half_width(f.slope_se);
    let ha = f.half_width(f.intercept_se);
    Ok(PowerLawFit {
        exponent: f.slope,
        exponent_se: f.slope_se,
        exponent_ci: [f.slope - hb, f.slope + hb],
        prefactor: f.intercept.exp(),
        prefactor_ci: [(f.intercept - ha).exp(), (f.intercept + ha).exp()],
        n: f.n,
    })
}

fn logs(x: &[f64], y: &[f64]) -> Result<(Vec<f64>, Vec<f64>), AnalysisError> {
    assert_eq!(x.len(), y.len());
    if let Some((a, b)) = x.iter().zip(y).find(|(a, b)| !(**a > 0.0 && **b > 0.0)) {
        return Err(AnalysisError::Data(format!(
            "a log–log fit needs positive values; got the point ({a}, {b})"
        )));
    }
    Ok((
        x.iter().map(|a| a.ln()).collect(),
        y.iter().map(|b| b.ln()).collect(),
    ))
}

/// A continuous broken power law: y = A·(x/x_b)^β₁ below the breakpoint x_b and
/// A·(x/x_b)^β₂ above it (a hinge in log–log space).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BrokenPowerLawFit {
    /// x_b (units of x).
    pub breakpoint: f64,
    /// 95 % profile confidence interval of x_b: the breakpoints whose residual sum of squares
    /// stays below RSS_min·(1 + F(1, n − 4; 0.95)/(n − 4)).
    pub breakpoint_ci: [f64; 2],
    /// β₁, the exponent below x_b.
    pub exponent_low: f64,
    /// β₂, the exponent above x_b.
    pub exponent_high: f64,
    /// Standard errors of β₁ and β₂ at the best x_b (conditional on it).
    pub exponent_low_se: f64,
    pub exponent_high_se: f64,
    /// A, the value at the breakpoint.
    pub value_at_breakpoint: f64,
    /// Residual sum of squares in ln y.
    pub rss: f64,
    pub n: usize,
}

/// Candidate breakpoints per data point in the profile scan (then refined by golden section).
const SCAN_PER_POINT: usize = 20;

/// Fits a broken power law to points with x, y > 0 (at least 6; at least 2 on each side of
/// the breakpoint, which is searched between the 2nd and the (n−1)th smallest x).
pub fn fit_broken_power_law(x: &[f64], y: &[f64]) -> Result<BrokenPowerLawFit, AnalysisError> {
    let (lx, ly) = logs(x, y)?;
    let n = lx.len();
    if n < 6 {
        return Err(AnalysisError::TooShort {
            what: "a two-regime power-law fit".into(),
            needed: "6 points".into(),
            got: format!("{n} points"),
        });
    }
    let mut sorted = lx.clone();
    sorted.sort_by(f64::total_cmp);
    let (lo, hi) = (sorted[1], sorted[n - 2]);
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Err(AnalysisError::Data(
            "a two-regime fit needs distinct abscissae".into(),
        ));
    }
    // profile scan on a fine grid, then golden-section refinement around the best cell
    let cells = SCAN_PER_POINT * n;
    let grid: Vec<f64> = (0..=cells)
        .map(|i| lo + (hi - lo) * i as f64 / cells as f64)
        .collect();
    let profile: Vec<f64> = grid
        .iter()
        .map(|&b| hinge(&lx, &ly, b).map_or(f64::INFINITY, |h| h.rss))
        .collect();
    let best = (0..profile.len())
        .min_by(|&i, &j| profile[i].total_cmp(&profile[j]))
        .expect("non-empty grid");
    let step = (hi - lo) / cells as f64;
    let mut a = (grid[best] - step).max(lo);
    let mut b = (grid[best] + step).min(hi);
    let rss_at = |v: f64| hinge(&lx, &ly, v).map_or(f64::INFINITY, |h| h.rss);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if rss_at(c) < rss_at(d) {
            b = d;
        } else {
            a = c;
        }
    }
    let lb = 0.5 * (a + b);
    let h = hinge(&lx, &ly, lb).ok_or_else(|| {
        AnalysisError::Data("two-regime fit: degenerate design at the breakpoint".into())
    })?;
    // profile-likelihood interval (Hudson 1966): breakpoints whose RSS passes the F test
    let dof = (n - 4) as f64;
    let f = FisherSnedecor::new(1.0, dof)
        .expect("dof ≥ 2")
        .inverse_cdf(CONFIDENCE);
    let limit = h.rss * (1.0 + f / dof);
    let inside: Vec<f64> = grid
        .iter()
        .zip(&profile)
        .filter(|(_, r)| **r <= limit)
        .map(|(g, _)| *g)
        .chain(std::iter::once(lb))
        .collect();
    let ci_lo = inside.iter().copied().fold(f64::INFINITY, f64::min);
    let ci_hi = inside.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Ok(BrokenPowerLawFit {
        breakpoint: lb.exp(),
        breakpoint_ci: [ci_lo.exp(), ci_hi.exp()],
        exponent_low: h.coef[1],
        exponent_high: h.coef[2],
        exponent_low_se: h.se[1],
        exponent_high_se: h.se[2],
        value_at_breakpoint: h.coef[0].exp(),
        rss: h.rss,
        n,
    })
}

struct Hinge {
    coef: [f64; 3],
    se: [f64; 3],
    rss: f64,
}

/// Least squares of ly on [1, min(lx − b, 0), max(lx − b, 0)]; None when one side has
/// fewer than 2 points or the design is singular.
fn hinge(lx: &[f64], ly: &[f64], b: f64) -> Option<Hinge> {
    use nalgebra::{Matrix3, Vector3};
    let below = lx.iter().filter(|&&v| v < b).count();
    if below < 2 || lx.len() - below < 2 {
        return None;
    }
    let mut ata = Matrix3::zeros();
    let mut aty = Vector3::zeros();
    for (&x, &y) in lx.iter().zip(ly) {
        let row = Vector3::new(1.0, (x - b).min(0.0), (x - b).max(0.0));
        ata += row * row.transpose();
        aty += row * y;
    }
    let inv = ata.try_inverse()?;
    let coef = inv * aty;
    let rss: f64 = lx
        .iter()
        .zip(ly)
        .map(|(&x, &y)| {
            let r = y - coef[0] - coef[1] * (x - b).min(0.0) - coef[2] * (x - b).max(0.0);
            r * r
        })
        .sum();
    let s2 = rss / (lx.len() - 3) as f64;
    Some(Hinge {
        coef: [coef[0], coef[1], coef[2]],
        se: [
            (s2 * inv[(0, 0)]).sqrt(),
            (s2 * inv[(1, 1)]).sqrt(),
            (s2 * inv[(2, 2)]).sqrt(),
        ],
        rss,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{fill_gaussian, stream, Purpose};

    /// x log-spaced over [x0, x1], y = A·x^β·exp(ε), ε ~ N(0, s²) from a seeded stream.
    fn noisy_power_law(seed: u64, n: usize, a: f64, beta: f64, s: f64) -> (Vec<f64>, Vec<f64>) {
        let x: Vec<f64> = (0..n)
            .map(|i| 10f64.powf(1.0 + 2.0 * i as f64 / (n - 1) as f64))
            .collect();
        let mut e = vec![0.0; n];
        fill_gaussian(&mut stream(seed, Purpose::Bootstrap, 99), &mut e);
        let y = x
            .iter()
            .zip(&e)
            .map(|(&x, &e)| a * x.powf(beta) * (s * e).exp())
            .collect();
        (x, y)
    }

    #[test]
    fn exact_power_law_is_recovered_exactly() {
        let x: Vec<f64> = (1..20).map(|i| i as f64 * 0.5).collect();
        let y: Vec<f64> = x.iter().map(|x| 0.42 * x.powf(7.0 / 9.0)).collect();
        let f = fit_power_law(&x, &y).unwrap();
        assert!((f.exponent - 7.0 / 9.0).abs() < 1e-12);
        assert!((f.prefactor - 0.42).abs() < 1e-12);
        assert!(f.exponent_se < 1e-12);
    }

    #[test]
    fn noisy_power_law_exponent_lies_in_its_ci_at_the_stated_rate() {
        // 400 seeded replicates; a correct 95 % interval covers the truth in 95 % of them:
        // the count is Binomial(400, 0.95), mean 380, sd 4.4; we accept 366..=394 (±3.2 sd)
        let beta = -2.0 / 7.0;
        let mut covered = 0;
        let mut covered_a = 0;
        for seed in 0..400 {
            let (x, y) = noisy_power_law(seed, 25, 3.0, beta, 0.1);
            let f = fit_power_law(&x, &y).unwrap();
            covered += (f.exponent_ci[0] <= beta && beta <= f.exponent_ci[1]) as u32;
            covered_a += (f.prefactor_ci[0] <= 3.0 && 3.0 <= f.prefactor_ci[1]) as u32;
        }
        assert!(
            (366..=394).contains(&covered),
            "exponent coverage {covered}/400"
        );
        assert!(
            (366..=394).contains(&covered_a),
            "prefactor coverage {covered_a}/400"
        );
    }

    #[test]
    fn non_positive_values_are_an_error() {
        let err = fit_power_law(&[1.0, 2.0, 0.0], &[1.0, 2.0, 3.0]).unwrap_err();
        assert!(err.to_string().contains("positive"), "{err}");
    }

    /// Flat below x_b = 80, slope −0.31 above (the paper's Fig. 2C), log-spaced in [10, 2000].
    fn broken(seed: u64, n: usize, s: f64) -> (Vec<f64>, Vec<f64>) {
        let x: Vec<f64> = (0..n)
            .map(|i| 10f64 * 200f64.powf(i as f64 / (n - 1) as f64))
            .collect();
        let mut e = vec![0.0; n];
        fill_gaussian(&mut stream(seed, Purpose::Bootstrap, 98), &mut e);
        let y = x
            .iter()
            .zip(&e)
            .map(|(&x, &e)| {
                0.5 * (x / 80.0).powf(if x < 80.0 { 0.0 } else { -0.31 }) * (s * e).exp()
            })
            .collect();
        (x, y)
    }

    #[test]
    fn noiseless_breakpoint_and_exponents_are_recovered() {
        let (x, y) = broken(0, 30, 0.0);
        let f = fit_broken_power_law(&x, &y).unwrap();
        assert!((f.breakpoint / 80.0 - 1.0).abs() < 1e-6, "{}", f.breakpoint);
        assert!(f.exponent_low.abs() < 1e-9);
        assert!((f.exponent_high + 0.31).abs() < 1e-9);
        assert!((f.value_at_breakpoint - 0.5).abs() < 1e-9);
    }

    #[test]
    fn noisy_breakpoint_lies_in_its_profile_ci_at_the_stated_rate() {
        // 200 seeded replicates of 40 points with 5 % noise: Binomial(200, 0.95), mean 190,
        // sd 3.1; the profile interval is asymptotic, so we accept 176..=200 (−4.5 sd)
        let mut covered = 0;
        let mut widths = Vec::new();
        for seed in 0..200 {
            let (x, y) = broken(seed, 40, 0.05);
            let f = fit_broken_power_law(&x, &y).unwrap();
            covered += (f.breakpoint_ci[0] <= 80.0 && 80.0 <= f.breakpoint_ci[1]) as u32;
            widths.push(f.breakpoint_ci[1] / f.breakpoint_ci[0]);
        }
        assert!(
            (176..=200).contains(&covered),
            "breakpoint coverage {covered}/200"
        );
        widths.sort_by(f64::total_cmp);
        // and the interval is informative: median width below a factor 2 in x
        assert!(widths[100] < 2.0, "median CI width factor {}", widths[100]);
    }
}
