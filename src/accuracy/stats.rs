//! Small statistics of the study: means with standard errors, batch means, and the fitted
//! convergence order.

/// Mean and standard error of the mean of independent samples (SE = 0 for one sample).
pub fn mean_se(x: &[f64]) -> (f64, f64) {
    let (m, var) = crate::stats::mean_variance(x, crate::stats::Spread::Sample);
    if x.len() < 2 {
        return (m, 0.0);
    }
    (m, (var / x.len() as f64).sqrt())
}

/// Mean of a correlated time series and its batch-means standard error: the series is cut into
/// `batches` consecutive blocks (the tail that does not fill a block is dropped from the error,
/// not from the mean) whose means are treated as independent. Blocks must be much longer than
/// the correlation time for the error to be honest.
pub fn batch_mean_se(samples: &[f64], batches: usize) -> (f64, f64) {
    let n = samples.len();
    let mean = samples.iter().sum::<f64>() / n as f64;
    let size = n / batches.max(1);
    if batches < 2 || size == 0 {
        return (mean, f64::NAN);
    }
    let means: Vec<f64> = (0..batches)
        .map(|b| samples[b * size..(b + 1) * size].iter().sum::<f64>() / size as f64)
        .collect();
    (mean, mean_se(&means).1)
}

/// Least-squares slope of log|y| against log x: the observed convergence order of an error y
/// in a setting x. `None` with fewer than two points.
pub fn log_log_slope(points: &[(f64, f64)]) -> Option<f64> {
    if points.len() < 2 {
        return None;
    }
    let logs: Vec<(f64, f64)> = points
        .iter()
        .map(|&(x, y)| (x.ln(), y.abs().ln()))
        .collect();
    let n = logs.len() as f64;
    let mx = logs.iter().map(|p| p.0).sum::<f64>() / n;
    let my = logs.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    let sxy: f64 = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_of_a_power_law() {
        let pts: Vec<(f64, f64)> = [1e-4, 1e-3, 1e-2]
            .iter()
            .map(|&x| (x, 3.0 * x * x))
            .collect();
        assert!((log_log_slope(&pts).unwrap() - 2.0).abs() < 1e-12);
        assert!(log_log_slope(&pts[..1]).is_none());
    }

    #[test]
    fn batch_means_of_a_constant_have_zero_error() {
        let (m, se) = batch_mean_se(&[2.0; 100], 10);
        assert_eq!((m, se), (2.0, 0.0));
        let (m, se) = mean_se(&[1.0, 3.0]);
        assert_eq!((m, se), (2.0, 1.0));
    }
}
