//! The cost model: per (model, flow), log(CPU seconds per strain) = a + b·log N + c·φ,
//! fitted by least squares to measured runs, with the terms the runs cannot determine
//! (one N: the slope b; one φ: c) fixed instead of fitted, and an uncertainty factor
//! exp(s) from the residual standard deviation s.

use nalgebra::{DMatrix, DVector};
use oddflow_runner::{Flow, Model};

/// One measured run: its CPU seconds per strain at (model, flow, φ, N, numerics revision).
#[derive(Clone, Debug, PartialEq)]
pub struct CostSample {
    /// Friction model.
    pub model: Model,
    /// Flow.
    pub flow: Flow,
    /// Areal fraction.
    pub phi: f64,
    /// Number of particles.
    pub particles: usize,
    /// Numerics revision of the run.
    pub revision: u32,
    /// CPU seconds per unit strain.
    pub cpu_per_strain: f64,
}

/// The uncertainty factor assumed when the runs leave no residual to measure it by
/// (as many runs as fitted terms): a factor of 2 either way.
pub const UNMEASURED_FACTOR: f64 = 2.0;

/// A fitted (model, flow) cost law.
#[derive(Clone, Debug, PartialEq)]
pub struct CostFit {
    /// Intercept a of log(cpu/strain).
    pub a: f64,
    /// Slope b in log N.
    pub b: f64,
    /// Slope c in φ.
    pub c: f64,
    /// Whether b was fitted (false: fixed, see `b_from`).
    pub b_fitted: bool,
    /// Whether c was fitted (false: c = 0, the runs have one φ).
    pub c_fitted: bool,
    /// Runs fitted.
    pub runs: usize,
    /// Range of N and of φ of the runs.
    pub n_range: (usize, usize),
    /// Range of φ of the runs.
    pub phi_range: (f64, f64),
    /// Multiplicative one-σ uncertainty, exp(residual standard deviation) (or
    /// [`UNMEASURED_FACTOR`] without residual degrees of freedom).
    pub factor: f64,
}

impl CostFit {
    /// Predicted CPU seconds per strain.
    pub fn cpu_per_strain(&self, particles: usize, phi: f64) -> f64 {
        (self.a + self.b * (particles as f64).ln() + self.c * phi).exp()
    }

    /// The uncertainty factor at (N, φ): the fitted one, widened to at least
    /// [`UNMEASURED_FACTOR`] where the law extrapolates along a term it did not fit (N or
    /// φ other than the runs' single value).
    pub fn factor_at(&self, particles: usize, phi: f64) -> f64 {
        let off_n = !self.b_fitted && particles != self.n_range.0;
        let off_phi = !self.c_fitted && (phi - self.phi_range.0).abs() > 1e-9;
        if off_n || off_phi {
            self.factor.max(UNMEASURED_FACTOR)
        } else {
            self.factor
        }
    }

    /// One line for the basis: runs, ranges, the law and its uncertainty.
    pub fn describe(&self) -> String {
        let b = if self.b_fitted { "fitted" } else { "fixed" };
        let c = if self.c_fitted {
            format!("{:+.2} φ (fitted)", self.c)
        } else {
            "no φ term (one φ)".into()
        };
        format!(
            "{} runs, N {}…{}, φ {}…{}: log(cpu/strain) = {:.3} + {:.2} log N ({b}) {c}; uncertainty ×/÷ {:.2}",
            self.runs,
            self.n_range.0,
            self.n_range.1,
            self.phi_range.0,
            self.phi_range.1,
            self.a,
            self.b,
            self.factor
        )
    }
}

/// Fits the samples of one (model, flow); `slope` is the log N slope used when the
/// samples have a single N. `None` without usable samples.
pub fn fit(samples: &[&CostSample], slope: f64) -> Option<CostFit> {
    let samples: Vec<&CostSample> = samples
        .iter()
        .copied()
        .filter(|s| s.cpu_per_strain > 0.0 && s.cpu_per_strain.is_finite() && s.particles > 0)
        .collect();
    let pts: Vec<(f64, f64, f64)> = samples
        .iter()
        .map(|s| ((s.particles as f64).ln(), s.phi, s.cpu_per_strain.ln()))
        .collect();
    if pts.is_empty() {
        return None;
    }
    let distinct = |f: fn(&(f64, f64, f64)) -> f64| {
        let mut v: Vec<f64> = pts.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        v.dedup_by(|x, y| (*x - *y).abs() < 1e-9);
        v.len()
    };
    let b_fitted = distinct(|p| p.0) >= 2;
    let c_fitted = distinct(|p| p.1) >= 2;
    // design: y - (b fixed) = a + [b log N] + [c φ]
    let rows: Vec<(Vec<f64>, f64)> = pts
        .iter()
        .map(|&(ln_n, phi, y)| {
            let mut x = vec![1.0];
            if b_fitted {
                x.push(ln_n);
            }
            if c_fitted {
                x.push(phi);
            }
            (x, if b_fitted { y } else { y - slope * ln_n })
        })
        .collect();
    let beta = least_squares(&rows)?;
    let mut k = 1;
    let b = if b_fitted {
        k += 1;
        beta[1]
    } else {
        slope
    };
    let c = if c_fitted { beta[k] } else { 0.0 };
    let dof = pts.len() as f64 - beta.len() as f64;
    let ss: f64 = pts
        .iter()
        .map(|&(ln_n, phi, y)| (y - (beta[0] + b * ln_n + c * phi)).powi(2))
        .sum();
    let factor = if dof >= 1.0 {
        (ss / dof).sqrt().exp().max(1.0)
    } else {
        UNMEASURED_FACTOR
    };
    let ns = samples.iter().map(|s| s.particles);
    let phis = samples.iter().map(|s| s.phi);
    Some(CostFit {
        a: beta[0],
        b,
        c,
        b_fitted,
        c_fitted,
        runs: pts.len(),
        n_range: (ns.clone().min()?, ns.max()?),
        phi_range: (
            phis.clone().fold(f64::INFINITY, f64::min),
            phis.fold(f64::NEG_INFINITY, f64::max),
        ),
        factor,
    })
}

/// Ordinary least squares by the normal equations (at most three unknowns), solved by LU
/// decomposition with partial pivoting; `None` when they are singular (a pivot below 1e-12).
fn least_squares(rows: &[(Vec<f64>, f64)]) -> Option<Vec<f64>> {
    let p = rows.first()?.0.len();
    let x =
        DMatrix::from_row_iterator(rows.len(), p, rows.iter().flat_map(|r| r.0.iter().copied()));
    let y = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.1));
    let xt = x.transpose();
    let lu = (&xt * &x).lu();
    if lu.u().diagonal().iter().any(|d| d.abs() < 1e-12) {
        return None;
    }
    lu.solve(&(xt * y))
        .map(|beta| beta.iter().copied().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(n: usize, phi: f64, cpu: f64) -> CostSample {
        CostSample {
            model: Model::Smooth,
            flow: Flow::Shear,
            phi,
            particles: n,
            revision: 2,
            cpu_per_strain: cpu,
        }
    }

    #[test]
    fn recovers_an_exact_power_law_in_n_and_exponential_in_phi() {
        // cpu = 0.01 N^1.4 exp(3 φ), four points, one residual degree of freedom
        let law = |n: usize, phi: f64| 0.01 * (n as f64).powf(1.4) * (3.0 * phi).exp();
        let s: Vec<CostSample> = [(250, 0.5), (500, 0.7), (1000, 0.5), (3000, 0.6)]
            .iter()
            .map(|&(n, p)| sample(n, p, law(n, p)))
            .collect();
        let refs: Vec<&CostSample> = s.iter().collect();
        let f = fit(&refs, 0.0).unwrap();
        assert!(f.b_fitted && f.c_fitted);
        assert!(
            (f.b - 1.4).abs() < 1e-9 && (f.c - 3.0).abs() < 1e-9,
            "{f:?}"
        );
        assert!((f.cpu_per_strain(2000, 0.65) / law(2000, 0.65) - 1.0).abs() < 1e-9);
        assert!((f.factor - 1.0).abs() < 1e-9);
    }

    #[test]
    fn one_n_uses_the_given_slope_and_no_residual_gives_the_assumed_factor() {
        let s = [sample(500, 0.7, 2.0)];
        let refs: Vec<&CostSample> = s.iter().collect();
        let f = fit(&refs, 1.5).unwrap();
        assert!(!f.b_fitted && !f.c_fitted);
        let expected = 2.0 * 4.0_f64.powf(1.5);
        assert!((f.cpu_per_strain(2000, 0.3) / expected - 1.0).abs() < 1e-12);
        assert_eq!(f.factor, UNMEASURED_FACTOR);
    }

    #[test]
    fn scatter_widens_the_factor_and_unusable_runs_are_left_out() {
        let s = [
            sample(500, 0.7, 2.0),
            sample(500, 0.7, 4.0),
            sample(500, 0.7, 0.0),
        ];
        let refs: Vec<&CostSample> = s.iter().collect();
        let f = fit(&refs, 1.0).unwrap();
        assert_eq!(f.runs, 2);
        // residuals ±ln(2)/2 about the mean log, one degree of freedom
        let expected = (2.0_f64.ln() / 2.0 * 2.0_f64.sqrt()).exp();
        assert!((f.factor - expected).abs() < 1e-12, "{}", f.factor);
        // at the runs' N and φ the measured factor; elsewhere it extrapolates unmeasured
        assert_eq!(f.factor_at(500, 0.7), f.factor);
        assert_eq!(f.factor_at(1000, 0.7), UNMEASURED_FACTOR);
        assert_eq!(f.factor_at(500, 0.5), UNMEASURED_FACTOR);
        assert!(fit(&refs[2..], 1.0).is_none());
    }
}
