//! Where a time series becomes stationary, and how many independent samples it holds there.
//!
//! - The statistical inefficiency g = 1 + 2 Σ_t ρ(t) (the integrated autocorrelation time
//!   in samples, times two) by Geyer's initial monotone sequence estimator (Geyer,
//!   Statistical Science 7, 473 (1992), §3.3): the sums Γ_k = γ(2k) + γ(2k+1) of adjacent
//!   autocovariances are kept while positive and forced to decrease; g = (2 Σ Γ_k − γ(0))/γ(0).
//! - The start of the production window by maximising the effective number of samples
//!   N_eff(t0) = (N − t0)/g(t0) over candidate starts t0 (Chodera, J. Chem. Theory Comput.
//!   12, 1799 (2016), the `detect_equilibration` of pymbar): cutting more of the transient
//!   lowers g faster than it lowers N − t0, until the rest is stationary.
//! - A stationarity check on the window found: the means of its two halves, each with the
//!   error its own g gives, must agree within [`HALVES_Z_MAX`] standard errors, the start
//!   must lie in the first half of the series (a transient that takes more than half the
//!   run has not been shown to end), and the window must hold [`MIN_EFFECTIVE_SAMPLES`].
//!
//! Everything here is a pure function of the samples, so a decision made from it (where to
//! average, when to stop a run) is the same bits wherever and however often it is made.

use crate::Estimate;
use serde::{Deserialize, Serialize};

/// Candidate starts tried by [`detect_start`] (evenly spaced over the first
/// [`MAX_START_FRACTION`] of the series).
pub const START_CANDIDATES: usize = 100;
/// Largest start tried, as a fraction of the series.
pub const MAX_START_FRACTION: f64 = 0.75;
/// Largest start of a window called steady, as a fraction of the series.
pub const STEADY_START_FRACTION: f64 = 0.5;
/// Largest difference of the halves' means, in standard errors, of a steady window
/// (two-sided p ≈ 0.003 per observable for a stationary Gaussian series).
pub const HALVES_Z_MAX: f64 = 3.0;
/// Fewest effective samples of a window called steady.
pub const MIN_EFFECTIVE_SAMPLES: f64 = 10.0;

/// Autocovariance at lag `t` about `mean` (normalised by N, the positive-definite choice
/// Geyer's estimator needs).
fn autocovariance(x: &[f64], mean: f64, t: usize) -> f64 {
    let n = x.len();
    let mut s = 0.0;
    for i in 0..n - t {
        s += (x[i] - mean) * (x[i + t] - mean);
    }
    s / n as f64
}

/// Statistical inefficiency g ≥ 1 of a series (1 for fewer than 4 samples or a constant
/// series): the variance of its mean is g times that of as many independent samples.
pub fn statistical_inefficiency(x: &[f64]) -> f64 {
    let n = x.len();
    if n < 4 {
        return 1.0;
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let g0 = autocovariance(x, mean, 0);
    if !(g0 > 0.0) || !g0.is_finite() {
        return 1.0;
    }
    let mut sum = 0.0;
    let mut last = f64::INFINITY;
    let mut k = 0;
    while 2 * k + 1 < n {
        let pair = autocovariance(x, mean, 2 * k) + autocovariance(x, mean, 2 * k + 1);
        if pair <= 0.0 {
            break;
        }
        let pair = pair.min(last);
        sum += pair;
        last = pair;
        k += 1;
    }
    ((2.0 * sum - g0) / g0).max(1.0)
}

/// Mean of a series and its standard error √(s² g / n), with g its statistical inefficiency.
pub fn mean_and_error(x: &[f64]) -> Estimate {
    let n = x.len();
    if n == 0 {
        return Estimate {
            mean: f64::NAN,
            se: f64::NAN,
        };
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return Estimate { mean, se: 0.0 };
    }
    let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n as f64 - 1.0);
    let g = statistical_inefficiency(x);
    Estimate {
        mean,
        se: (var * g / n as f64).sqrt(),
    }
}

/// The start that maximises N_eff = (N − t0)/g(t0) for one series, with g and N_eff there.
pub fn detect_start(x: &[f64]) -> (usize, f64, f64) {
    let n = x.len();
    let last = ((n as f64) * MAX_START_FRACTION) as usize;
    let step = (last / START_CANDIDATES).max(1);
    let mut best = (0, 1.0, 0.0);
    let mut t0 = 0;
    while t0 <= last && n - t0 >= 4 {
        let g = statistical_inefficiency(&x[t0..]);
        let neff = (n - t0) as f64 / g;
        if neff > best.2 {
            best = (t0, g, neff);
        }
        t0 += step;
    }
    if best.2 == 0.0 {
        (0, 1.0, n as f64)
    } else {
        best
    }
}

/// The halves test of one observable on its window: |m₁ − m₂| / √(se₁² + se₂²), both
/// errors with the statistical inefficiency of the later half. Under the hypothesis tested
/// (a stationary window) the halves share one g; a transient left in the first half would
/// inflate its own g and hide itself, so the later half's is used for both.
pub fn halves_z(x: &[f64]) -> f64 {
    if x.len() < 8 {
        return 0.0;
    }
    let (a, b) = x.split_at(x.len() / 2);
    let g = statistical_inefficiency(b);
    let part = |h: &[f64]| {
        let n = h.len() as f64;
        let m = h.iter().sum::<f64>() / n;
        let var = h.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0);
        (m, var * g / n)
    };
    let ((ma, va), (mb, vb)) = (part(a), part(b));
    let se = (va + vb).sqrt();
    let d = (ma - mb).abs();
    if se > 0.0 {
        d / se
    } else if d > 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

/// One observable's part in the decision.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObservableCheck {
    /// Name (`eta`, `lambda`, `z`).
    pub name: String,
    /// Start that this observable alone would choose, in samples.
    pub start: usize,
    /// Its statistical inefficiency on the common window.
    pub statistical_inefficiency: f64,
    /// Its halves test on the common window.
    pub halves_z: f64,
}

/// Where a set of series (sampled together) is steady, and whether it is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stationarity {
    /// First sample of the production window.
    pub start: usize,
    /// Largest statistical inefficiency of the observables on the window.
    pub statistical_inefficiency: f64,
    /// Samples in the window over that g.
    pub effective_samples: f64,
    /// Whether the window passes every check.
    pub steady: bool,
    /// Why it does not (empty when steady).
    pub reason: String,
    /// Each observable's part.
    pub observables: Vec<ObservableCheck>,
}

/// The common production window of several observables: the latest of their detected
/// starts (or `forced`, an explicit start), checked for stationarity.
pub fn analyse(series: &[(&str, &[f64])], forced: Option<usize>) -> Stationarity {
    let n = series.first().map_or(0, |(_, x)| x.len());
    let starts: Vec<usize> = series.iter().map(|(_, x)| detect_start(x).0).collect();
    let start = forced.unwrap_or_else(|| starts.iter().copied().max().unwrap_or(0));
    let start = start.min(n);
    let mut g_max: f64 = 1.0;
    let mut worst: Option<(String, f64)> = None;
    let observables: Vec<ObservableCheck> = series
        .iter()
        .zip(&starts)
        .map(|((name, x), &own)| {
            let w = &x[start..];
            let g = statistical_inefficiency(w);
            let z = halves_z(w);
            g_max = g_max.max(g);
            if z > HALVES_Z_MAX && worst.as_ref().is_none_or(|(_, zw)| z > *zw) {
                worst = Some(((*name).to_owned(), z));
            }
            ObservableCheck {
                name: (*name).to_owned(),
                start: own,
                statistical_inefficiency: g,
                halves_z: z,
            }
        })
        .collect();
    let window = n - start;
    let effective = window as f64 / g_max;
    let reason = if n == 0 {
        "no samples".to_owned()
    } else if (start as f64) > STEADY_START_FRACTION * n as f64 {
        format!(
            "the window starts at {:.0} % of the run (a transient longer than half the run has not been shown to end)",
            100.0 * start as f64 / n as f64
        )
    } else if let Some((name, z)) = worst {
        format!(
            "{name}: the window's halves differ by {z:.1} standard errors (at most {HALVES_Z_MAX})"
        )
    } else if effective < MIN_EFFECTIVE_SAMPLES {
        format!("{effective:.1} effective samples (at least {MIN_EFFECTIVE_SAMPLES})")
    } else {
        String::new()
    };
    Stationarity {
        start,
        statistical_inefficiency: g_max,
        effective_samples: effective,
        steady: reason.is_empty(),
        reason,
        observables,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use oddflow_geometry::SplitMix64;

    /// Standard normal deviates (Box–Muller).
    fn normals(seed: u64, n: usize) -> Vec<f64> {
        let mut rng = SplitMix64::new(seed);
        (0..n)
            .map(|_| {
                let u1 = 1.0 - rng.uniform();
                let u2 = rng.uniform();
                (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
            })
            .collect()
    }

    /// AR(1) x_t = a x_{t−1} + √(1 − a²) ε_t: unit variance, g = (1 + a)/(1 − a).
    fn ar1(seed: u64, n: usize, a: f64) -> Vec<f64> {
        let e = normals(seed, n);
        let mut x = Vec::with_capacity(n);
        let mut prev = e[0];
        for v in e {
            prev = a * prev + (1.0 - a * a).sqrt() * v;
            x.push(prev);
        }
        x
    }

    #[test]
    fn the_inefficiency_of_ar1_noise_is_within_20_percent_of_its_exact_value() {
        for (seed, a) in [(1, 0.0), (2, 0.5), (3, 0.9), (4, 0.95)] {
            let x = ar1(seed, 50_000, a);
            let exact = (1.0 + a) / (1.0 - a);
            let g = statistical_inefficiency(&x);
            assert!(
                (g / exact - 1.0).abs() < 0.2,
                "a = {a}: g = {g}, exact {exact}"
            );
        }
    }

    #[test]
    fn the_error_of_the_mean_matches_the_scatter_of_independent_runs() {
        // 200 AR(1) runs of 2000 samples (a = 0.9): the mean of the estimated errors against
        // the standard deviation of the 200 means
        let (runs, n, a) = (200, 2000, 0.9);
        let mut means = Vec::new();
        let mut ses = Vec::new();
        for seed in 0..runs {
            let e = mean_and_error(&ar1(100 + seed, n, a));
            means.push(e.mean);
            ses.push(e.se);
        }
        let m = means.iter().sum::<f64>() / runs as f64;
        let sd =
            (means.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (runs as f64 - 1.0)).sqrt();
        let se = ses.iter().sum::<f64>() / runs as f64;
        let exact = ((1.0 + a) / (1.0 - a) / n as f64).sqrt();
        // the scatter of 200 means is known to ±5 % (1σ); the estimate to within 15 %
        assert!(
            (sd / exact - 1.0).abs() < 0.15,
            "scatter {sd} against exact {exact}"
        );
        assert!(
            (se / exact - 1.0).abs() < 0.15,
            "mean error {se} against exact {exact}"
        );
    }

    #[test]
    fn an_exponential_transient_is_cut_where_it_has_decayed_below_the_noise() {
        // x_t = A e^{−t/τ} + AR(1) noise of unit variance (a = 0.9), A = 5, τ = 500 samples:
        // the transient falls below the noise's standard deviation at τ ln 5 ≈ 805 samples and
        // below the window's standard error (≈ 0.04) near τ ln(5/0.04) ≈ 2400. The start must
        // lie between 1.5τ and 10τ, the steady mean must be unbiased within 3 standard errors.
        let (tau, amp) = (500.0, 5.0);
        for seed in [11, 12, 13, 14, 15] {
            let noise = ar1(seed, 20_000, 0.9);
            let x: Vec<f64> = noise
                .iter()
                .enumerate()
                .map(|(t, v)| amp * (-(t as f64) / tau).exp() + v)
                .collect();
            let s = analyse(&[("x", &x)], None);
            assert!(
                s.start as f64 >= 1.5 * tau && (s.start as f64) <= 10.0 * tau,
                "seed {seed}: start {} (τ = {tau})",
                s.start
            );
            assert!(s.steady, "seed {seed}: {}", s.reason);
            let e = mean_and_error(&x[s.start..]);
            assert!(
                e.mean.abs() < 3.0 * e.se,
                "seed {seed}: mean {} ± {}",
                e.mean,
                e.se
            );
        }
    }

    #[test]
    fn a_stationary_series_keeps_nearly_all_of_itself() {
        for seed in [21, 22, 23, 24, 25] {
            let x = ar1(seed, 10_000, 0.8);
            let s = analyse(&[("x", &x)], None);
            assert!(s.start <= 500, "seed {seed}: start {}", s.start);
            assert!(s.steady, "seed {seed}: {}", s.reason);
            let g = s.statistical_inefficiency;
            assert!((g / 9.0 - 1.0).abs() < 0.3, "seed {seed}: g {g}");
            assert!((s.effective_samples - (10_000 - s.start) as f64 / g).abs() < 1e-9);
        }
    }

    #[test]
    fn a_series_that_drifts_to_its_end_is_not_steady() {
        // a linear drift of 3 noise standard deviations over the run, on AR(1) noise
        for seed in [31, 32, 33, 34, 35] {
            let n = 10_000;
            let noise = ar1(seed, n, 0.9);
            let x: Vec<f64> = noise
                .iter()
                .enumerate()
                .map(|(t, v)| v - 3.0 * t as f64 / n as f64)
                .collect();
            let s = analyse(&[("x", &x)], None);
            assert!(!s.steady, "seed {seed}: called steady from {}", s.start);
            // and a slow exponential relaxation still under way at the end
            let y: Vec<f64> = noise
                .iter()
                .enumerate()
                .map(|(t, v)| v + 4.0 * (-(t as f64) / (n as f64 / 1.5)).exp())
                .collect();
            let s = analyse(&[("y", &y)], None);
            assert!(
                !s.steady,
                "seed {seed}: relaxation called steady from {}",
                s.start
            );
        }
    }

    #[test]
    fn the_latest_observable_decides_and_a_forced_start_is_kept() {
        let a = ar1(41, 8000, 0.5);
        let b: Vec<f64> = ar1(42, 8000, 0.5)
            .iter()
            .enumerate()
            .map(|(t, v)| v + 6.0 * (-(t as f64) / 300.0).exp())
            .collect();
        let s = analyse(&[("a", &a), ("b", &b)], None);
        assert_eq!(s.start, s.observables[1].start);
        assert!(s.observables[0].start < s.observables[1].start);
        let f = analyse(&[("a", &a), ("b", &b)], Some(100));
        assert_eq!(f.start, 100);
        // the transient left in the forced window shows in its halves
        assert!(!f.steady, "{f:?}");
    }

    #[test]
    fn short_and_constant_series_do_not_break_the_estimators() {
        assert_eq!(statistical_inefficiency(&[]), 1.0);
        assert_eq!(statistical_inefficiency(&[1.0, 1.0, 1.0, 1.0, 1.0]), 1.0);
        let e = mean_and_error(&[2.0; 100]);
        assert_eq!((e.mean, e.se), (2.0, 0.0));
        let s = analyse(&[("c", &[2.0; 100])], None);
        assert!(s.steady && s.start == 0, "{s:?}");
        let s = analyse(&[("x", &[1.0, 2.0])], None);
        assert!(!s.steady);
    }
}
