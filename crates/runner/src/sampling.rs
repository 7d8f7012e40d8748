//! Stress samples: taken every `sample_every` strain (never between), kept as a time
//! series, and averaged over the steady-state window with block-averaged errors.

use crate::result::RunResult;
use oddflow_geometry::Sym2;
use oddflow_rheology::{BlockAverage, FlowBasis, Rheology};
use serde::{Deserialize, Serialize};

/// One sample, stress in units of η0|ṡ|.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub(crate) struct Sample {
    pub(crate) strain: f64,
    pub(crate) stress: Sym2,
    pub(crate) z: f64,
    pub(crate) stuck_fraction: f64,
    pub(crate) max_overlap: f64,
    pub(crate) max_stretch: f64,
    pub(crate) dt: f64,
    /// Fabric ⟨n n⟩ over the active contacts (zero without contacts).
    #[serde(default)]
    pub(crate) fabric: Sym2,
}

/// Samples so far and the averages over the window.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub(crate) struct Sampler {
    pub(crate) every: f64,
    pub(crate) next: f64,
    pub(crate) average_from: f64,
    pub(crate) series: Vec<Sample>,
}

/// Column names of the time series file, in order.
pub(crate) const SERIES_HEADER: &str =
    "strain,sxx,sxy,syy,p,eta,lambda,theta,n1,z,stuck_fraction,max_overlap,max_stretch,dt";

impl Sampler {
    pub(crate) fn new(every: f64, average_from: f64) -> Self {
        Sampler {
            every,
            next: 0.0,
            average_from,
            series: Vec::new(),
        }
    }

    /// Whether a sample is due at this strain.
    #[inline]
    pub(crate) fn due(&self, strain: f64) -> bool {
        strain >= self.next - 1e-12
    }

    pub(crate) fn record(&mut self, s: Sample) {
        self.series.push(s);
        while self.next <= s.strain + 1e-12 {
            self.next += self.every;
        }
    }

    /// Sets the step length of the last sample (known only after the step).
    pub(crate) fn set_last_dt(&mut self, dt: f64) {
        if let Some(s) = self.series.last_mut() {
            if s.dt == 0.0 {
                s.dt = dt;
            }
        }
    }

    /// One CSV line per sample.
    pub(crate) fn csv(&self, basis: &FlowBasis, rate: f64, shear: bool) -> String {
        let mut out = String::from(SERIES_HEADER);
        out.push('\n');
        for s in &self.series {
            let r = Rheology::of(s.stress, basis, rate);
            let theta = Rheology::theta(r.eta, r.lambda);
            let n1 = if shear {
                format!("{:e}", s.stress.xx - s.stress.yy)
            } else {
                String::new()
            };
            out.push_str(&format!(
                "{:.6},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{},{:e},{:e},{:e},{:e},{:e}\n",
                s.strain,
                s.stress.xx,
                s.stress.xy,
                s.stress.yy,
                r.pressure,
                r.eta,
                r.lambda,
                theta,
                n1,
                s.z,
                s.stuck_fraction,
                s.max_overlap,
                s.max_stretch,
                s.dt
            ));
        }
        out
    }

    /// Steady-state summary. Returns the result and whether the window had to start at 0.
    pub(crate) fn summarise(
        &self,
        basis: &FlowBasis,
        rate: f64,
        shear: bool,
        total: f64,
    ) -> (RunResult, bool) {
        let short = total <= self.average_from;
        let from = if short { 0.0 } else { self.average_from };
        let window: Vec<&Sample> = self
            .series
            .iter()
            .filter(|s| s.strain >= from - 1e-12)
            .collect();
        let mut acc: [BlockAverage; 11] = Default::default();
        let (mut max_overlap, mut max_stretch): (f64, f64) = (0.0, 0.0);
        for s in &window {
            let r = Rheology::of(s.stress, basis, rate);
            let (fd, fg) = fabric_part(s.fabric, basis, rate);
            for (a, v) in acc.iter_mut().zip([
                r.eta,
                r.lambda,
                r.lambda / r.eta,
                s.stress.xx,
                s.stress.xy,
                s.stress.yy,
                r.pressure,
                s.z,
                s.stuck_fraction,
                fd,
                fg,
            ]) {
                a.push(v);
            }
            max_overlap = max_overlap.max(s.max_overlap);
            max_stretch = max_stretch.max(s.max_stretch);
        }
        let [eta, lambda, loe, sxx, sxy, syy, p, z, stuck, fd, fg] = acc.map(|a| a.estimate());
        let n1 = sxx.mean - syy.mean;
        let result = RunResult {
            eta: eta.mean,
            eta_se: eta.se,
            lambda: lambda.mean,
            lambda_se: lambda.se,
            lambda_over_eta: loe.mean,
            lambda_over_eta_se: loe.se,
            theta: Rheology::theta(eta.mean, lambda.mean),
            n1: shear.then_some(n1),
            psi1: shear.then_some(n1),
            p: p.mean,
            sxx: sxx.mean,
            sxy: sxy.mean,
            syy: syy.mean,
            z: z.mean,
            stuck_fraction: stuck.mean,
            max_overlap,
            max_stretch,
            kn: 0.0,
            kt: 0.0,
            steps: 0,
            strain: total,
            average_from: from,
            samples: window.len() as u64,
            wall_seconds: 0.0,
            engagement: None,
            fabric_d: fd.mean,
            fabric_g: fg.mean,
        };
        (result, short)
    }
}

/// The fabric's projections (F:D̂, F:Ĝ)/sgn(ṡ): taken relative to the rate's sign, as η
/// and λ are, so that they do not flip with the rate; F:Ĝ is odd under a reflection.
fn fabric_part(f: Sym2, basis: &FlowBasis, rate: f64) -> (f64, f64) {
    let r = Rheology::of(f, basis, rate.signum());
    // Rheology divides by 2ṡ: η = F:D̂/(2 sgn ṡ), λ = F:Ĝ/(2 sgn ṡ)
    (2.0 * r.eta, 2.0 * r.lambda)
}

#[cfg(test)]
mod tests {
    use super::fabric_part;
    use oddflow_geometry::{Sym2, Vec2, Vec2Ext};
    use oddflow_rheology::FlowBasis;

    fn nn(n: Vec2) -> Sym2 {
        let n = n * (1.0 / n.norm());
        n.sym_outer(n)
    }

    #[test]
    fn fabric_projections_follow_the_compression_axis_and_the_mirror() {
        let basis = FlowBasis::shear();
        // every contact along the compression axis of positive shear, e_con = (1, −1)/√2:
        // F:D̂ = (n·e_ext)² − (n·e_con)² = −1, F:Ĝ = 2 (n·e_ext)(n·e_con) = 0
        let (d, g) = fabric_part(nn(Vec2::new(1.0, -1.0)), &basis, 1.0);
        assert!((d + 1.0).abs() < 1e-15 && g.abs() < 1e-15, "{d} {g}");
        // at negative rate the compression axis is (1, 1)/√2: the same −1, relative to
        // the rate's sign
        let (d, g) = fabric_part(nn(Vec2::new(1.0, 1.0)), &basis, -1.0);
        assert!((d + 1.0).abs() < 1e-15 && g.abs() < 1e-15, "{d} {g}");
        // isotropic fabric: nothing
        let iso = Sym2::new(0.5, 0.0, 0.5);
        let (d, g) = fabric_part(iso, &basis, 1.0);
        assert!(d.abs() < 1e-15 && g.abs() < 1e-15);
        // contacts turned off the compression axis: the reflection x → −x with ṡ → −ṡ
        // keeps F:D̂ and flips F:Ĝ
        let n = Vec2::new(0.3f64.cos(), -(0.3f64.sin()));
        let (d1, g1) = fabric_part(nn(n), &basis, 1.0);
        let (d2, g2) = fabric_part(nn(Vec2::new(-n.x, n.y)), &basis, -1.0);
        assert!(g1.abs() > 0.1, "{g1}");
        assert!(
            (d1 - d2).abs() < 1e-15 && (g1 + g2).abs() < 1e-15,
            "{d1} {d2} {g1} {g2}"
        );
    }
}
