//! The mean and spread of a set of numbers, shared by the analysis, the accuracy study and the
//! figures (one formula, so that their numbers agree to the last bit).

/// Which standard deviation: of the numbers themselves, or estimated for what they sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spread {
    /// Squared deviations averaged over n: the spread of these numbers (e.g. over a run's
    /// replicates as drawn in a band).
    Population,
    /// Over n − 1: the unbiased estimate of the variance of the distribution sampled.
    Sample,
}

/// Mean and variance of `x` (NaN where undefined: no numbers, or one with [`Spread::Sample`]).
pub fn mean_variance(x: &[f64], spread: Spread) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let squares = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>();
    let dof = match spread {
        Spread::Population => n,
        Spread::Sample => n - 1.0,
    };
    (mean, squares / dof)
}

/// Mean and standard deviation of `x` (NaN where undefined, as [`mean_variance`]).
pub fn mean_sd(x: &[f64], spread: Spread) -> (f64, f64) {
    let (mean, var) = mean_variance(x, spread);
    (mean, var.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn population_and_sample_spreads() {
        let x = [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0];
        assert_eq!(mean_sd(&x, Spread::Population), (5.0, 2.0));
        let (m, v) = mean_variance(&x, Spread::Sample);
        assert_eq!((m, v), (5.0, 32.0 / 7.0));
        assert_eq!(mean_sd(&[3.0], Spread::Population), (3.0, 0.0));
        assert!(mean_sd(&[3.0], Spread::Sample).1.is_nan());
        let (m, sd) = mean_sd(&[], Spread::Population);
        assert!(m.is_nan() && sd.is_nan());
    }
}
