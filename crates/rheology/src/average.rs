//! Running means with block-averaged standard errors (Flyvbjerg & Petersen, J. Chem.
//! Phys. 91, 461 (1989)): samples are grouped into blocks that double in length until the
//! standard error of the block means stops growing; the largest error over levels with
//! at least 8 blocks is reported.

use serde::{Deserialize, Serialize};

/// A mean and its standard error.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Mean.
    pub mean: f64,
    /// Standard error of the mean.
    pub se: f64,
}

/// Accumulates a time series of samples (kept, so that blocking can be done at the end).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BlockAverage {
    samples: Vec<f64>,
}

impl BlockAverage {
    /// Empty accumulator.
    pub fn new() -> Self {
        Self::default()
    }
    /// Adds a sample.
    pub fn push(&mut self, x: f64) {
        self.samples.push(x);
    }
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }
    /// Whether no sample was added.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }
    /// Mean and block-averaged standard error (NaN mean when empty, zero error with one sample).
    pub fn estimate(&self) -> Estimate {
        let n = self.samples.len();
        if n == 0 {
            return Estimate {
                mean: f64::NAN,
                se: f64::NAN,
            };
        }
        let mean = self.samples.iter().sum::<f64>() / n as f64;
        let mut level: Vec<f64> = self.samples.clone();
        let mut se: f64 = 0.0;
        while level.len() >= 8 {
            let m = level.len();
            let var = level.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>()
                / (m as f64 * (m as f64 - 1.0));
            se = se.max(var.sqrt());
            level = level.chunks_exact(2).map(|c| 0.5 * (c[0] + c[1])).collect();
        }
        if se == 0.0 && n > 1 {
            let var = self
                .samples
                .iter()
                .map(|x| (x - mean) * (x - mean))
                .sum::<f64>()
                / (n as f64 * (n as f64 - 1.0));
            se = var.sqrt();
        }
        Estimate { mean, se }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uncorrelated_samples_give_sigma_over_root_n() {
        let mut rng = oddflow_geometry::SplitMix64::new(9);
        let mut acc = BlockAverage::new();
        let n = 4096;
        for _ in 0..n {
            // uniform on [−1, 1): variance 1/3
            acc.push(2.0 * rng.uniform() - 1.0);
        }
        let e = acc.estimate();
        let expected = (1.0f64 / 3.0 / n as f64).sqrt();
        assert!(e.mean.abs() < 4.0 * expected);
        assert!(
            e.se > 0.8 * expected && e.se < 1.5 * expected,
            "{} vs {expected}",
            e.se
        );
    }

    #[test]
    fn correlated_samples_get_a_larger_error() {
        // blocks of 64 identical values: naive error underestimates by √64
        let mut rng = oddflow_geometry::SplitMix64::new(5);
        let mut acc = BlockAverage::new();
        for _ in 0..64 {
            let v = rng.uniform();
            for _ in 0..64 {
                acc.push(v);
            }
        }
        let e = acc.estimate();
        let naive = {
            let m = e.mean;
            let s: f64 = (0..4096).map(|_| 0.0).sum::<f64>();
            let _ = s;
            let n = 4096.0;
            let var = acc.samples.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n * (n - 1.0));
            var.sqrt()
        };
        assert!(e.se > 5.0 * naive, "{} vs naive {naive}", e.se);
    }
}
