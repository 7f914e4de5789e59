//! The supplement's bootstrap (Sec. II.A, Fig. S7): the fitting set is resampled *without
//! replacement* 300 times and the same fit is repeated on each resample. Without replacement a
//! resample must be smaller than the set; we draw `m = round(fraction·n)` distinct points
//! (half of them by default, the paper does not say how many). Such m-out-of-n subsamples
//! spread more than the full-set estimate does: for a smooth estimator the subsample variance
//! is (n − m)/m times the full-set variance (the delete-d jackknife, Shao & Wu 1989), so the
//! standard error reported is √(m/(n − m))·sd of the subsample estimates (at m = n/2 the
//! factor is 1). Draws come from the seeded stream `(Purpose::Bootstrap, entity)`.

use super::AnalysisError;
use crate::rng::{stream, uniform, Purpose};
use serde::Serialize;

/// How to resample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BootstrapOptions {
    /// Number of resamples (the paper: 300).
    pub resamples: usize,
    /// m/n, the share of the fitting set in each resample, in (0, 1).
    pub fraction: f64,
    /// Master seed of the stream.
    pub seed: u64,
    /// Entity of the stream: one per fit, so two fits never share draws.
    pub entity: u64,
}

impl Default for BootstrapOptions {
    fn default() -> Self {
        BootstrapOptions {
            resamples: 300,
            fraction: 0.5,
            seed: 0,
            entity: 0,
        }
    }
}

/// Summary of the resampled estimates.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BootstrapSummary {
    /// Resamples whose fit succeeded.
    pub resamples: usize,
    /// Points per resample (m) out of the fitting set (n).
    pub subsample_size: usize,
    pub set_size: usize,
    /// Mean of the subsample estimates (Fig. S7's orange line).
    pub mean: f64,
    /// Standard deviation of the subsample estimates.
    pub sd: f64,
    /// √(m/(n − m))·sd: the standard error of the full-set estimate.
    pub standard_error: f64,
    /// 2.5 % and 97.5 % quantiles of the subsample estimates (the spread of Fig. S7's box plot).
    pub quantiles_95: [f64; 2],
}

/// Draws `opts.resamples` subsets of `0..n` without replacement and evaluates `estimate` on
/// each (index lists sorted ascending); a resample on which `estimate` fails is skipped and
/// not counted.
pub fn subsample_bootstrap(
    n: usize,
    opts: &BootstrapOptions,
    mut estimate: impl FnMut(&[usize]) -> Option<f64>,
) -> Result<BootstrapSummary, AnalysisError> {
    if !(opts.fraction > 0.0 && opts.fraction < 1.0) {
        return Err(AnalysisError::Option {
            option: "bootstrap fraction".into(),
            value: opts.fraction.to_string(),
            allowed: "must lie in (0, 1)".into(),
        });
    }
    let m = ((opts.fraction * n as f64).round() as usize).clamp(1, n.saturating_sub(1));
    if n < 4 || m < 3 {
        return Err(AnalysisError::TooShort {
            what: "a bootstrap without replacement".into(),
            needed: "a fitting set whose subsamples keep 3 points".into(),
            got: format!("{n} points"),
        });
    }
    let mut rng = stream(opts.seed, Purpose::Bootstrap, opts.entity);
    let mut pool: Vec<usize> = (0..n).collect();
    let mut values = Vec::with_capacity(opts.resamples);
    for _ in 0..opts.resamples {
        // partial Fisher–Yates: the first m entries are a uniform m-subset
        for i in 0..m {
            let j = i + ((uniform(&mut rng) * (n - i) as f64) as usize).min(n - i - 1);
            pool.swap(i, j);
        }
        let mut pick = pool[..m].to_vec();
        pick.sort_unstable();
        if let Some(v) = estimate(&pick).filter(|v| v.is_finite()) {
            values.push(v);
        }
    }
    if values.len() < 2 {
        return Err(AnalysisError::Data(
            "the fit failed on almost every bootstrap resample".into(),
        ));
    }
    let k = values.len() as f64;
    let (mean, sd) = crate::stats::mean_sd(&values, crate::stats::Spread::Sample);
    let mut sorted = values.clone();
    sorted.sort_by(f64::total_cmp);
    let q = |p: f64| sorted[((p * (k - 1.0)).round() as usize).min(sorted.len() - 1)];
    Ok(BootstrapSummary {
        resamples: values.len(),
        subsample_size: m,
        set_size: n,
        mean,
        sd,
        standard_error: sd * (m as f64 / (n - m) as f64).sqrt(),
        quantiles_95: [q(0.025), q(0.975)],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::fit::fit_power_law;
    use crate::rng::fill_gaussian;

    #[test]
    fn subsamples_are_distinct_points_of_the_set_and_the_draws_are_seeded() {
        let opts = BootstrapOptions {
            resamples: 50,
            fraction: 0.3,
            seed: 5,
            entity: 1,
        };
        let mut seen = Vec::new();
        let s = subsample_bootstrap(40, &opts, |idx| {
            assert_eq!(idx.len(), 12);
            assert!(idx.windows(2).all(|w| w[0] < w[1]), "distinct and sorted");
            assert!(idx.iter().all(|&i| i < 40));
            seen.push(idx.to_vec());
            Some(idx.iter().sum::<usize>() as f64)
        })
        .unwrap();
        assert_eq!(s.resamples, 50);
        let mut again = Vec::new();
        subsample_bootstrap(40, &opts, |idx| {
            again.push(idx.to_vec());
            Some(0.0)
        })
        .unwrap();
        assert_eq!(seen, again, "same seed, same resamples");
        // a uniform 12-subset of 0..40 has mean index sum 12·19.5 = 234, sd ≈ 34.6·√(28/39)
        // ≈ 29.3 per draw; the mean of 50 draws lies within 4 sd/√50 = 16.6 of 234
        assert!((s.mean - 234.0).abs() < 16.6, "mean index sum {}", s.mean);
    }

    #[test]
    fn half_sample_standard_error_matches_the_analytic_one() {
        // y = 2·x^0.34·exp(ε), σ = 0.1, 60 points: the analytic SE of β and the bootstrap SE
        // estimate the same quantity; with 300 resamples their ratio lies within 0.75..1.33
        // (the half-sampling estimate has a few % noise; checked for 3 seeds)
        for seed in 0..3 {
            let n = 60;
            let x: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
            let mut e = vec![0.0; n];
            fill_gaussian(&mut stream(seed, Purpose::Bootstrap, 77), &mut e);
            let y: Vec<f64> = x
                .iter()
                .zip(&e)
                .map(|(x, e)| 2.0 * x.powf(0.34) * (0.1 * e).exp())
                .collect();
            let full = fit_power_law(&x, &y).unwrap();
            let opts = BootstrapOptions {
                seed,
                ..Default::default()
            };
            let b = subsample_bootstrap(n, &opts, |idx| {
                let xs: Vec<f64> = idx.iter().map(|&i| x[i]).collect();
                let ys: Vec<f64> = idx.iter().map(|&i| y[i]).collect();
                fit_power_law(&xs, &ys).ok().map(|f| f.exponent)
            })
            .unwrap();
            let ratio = b.standard_error / full.exponent_se;
            assert!(
                (0.75..1.33).contains(&ratio),
                "seed {seed}: SE ratio {ratio}"
            );
            // the bootstrap mean overlaps the full-set estimate (Fig. S7's check)
            assert!((b.mean - full.exponent).abs() < 2.0 * full.exponent_se);
        }
    }

    #[test]
    fn a_fraction_outside_zero_one_is_an_error() {
        let opts = BootstrapOptions {
            fraction: 1.0,
            ..Default::default()
        };
        assert!(subsample_bootstrap(10, &opts, |_| Some(0.0)).is_err());
    }
}
