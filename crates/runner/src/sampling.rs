//! Stress samples: taken every `sample_every` strain (never between), kept as a time
//! series, and averaged over the steady-state window (detected, or from an explicit
//! strain) with errors from each observable's statistical inefficiency (crate::series).

use crate::angles::AngleBlocks;
use crate::result::RunResult;
use crate::series::{SERIES_COLUMNS, TimeSeries, Window};
use crate::sources::{SOURCE_COLUMNS, Sources, summarise_sources};
use oddflow_geometry::Sym2;
use oddflow_rheology::{FlowBasis, Rheology};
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
    /// The stress by source and the chirality-odd observables ([`Sources`]).
    #[serde(default)]
    pub(crate) sources: Sources,
}

/// Samples so far and the averages over the window.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub(crate) struct Sampler {
    pub(crate) every: f64,
    pub(crate) next: f64,
    /// Explicit start of the averaging window; `None`: detected from the series.
    pub(crate) average_from: Option<f64>,
    pub(crate) series: Vec<Sample>,
    /// Contacts by angle, in blocks of strain ([`AngleBlocks`]).
    #[serde(default)]
    pub(crate) angles: AngleBlocks,
}

impl Sampler {
    pub(crate) fn new(every: f64, average_from: Option<f64>) -> Self {
        Sampler {
            every,
            next: 0.0,
            average_from,
            series: Vec::new(),
            angles: AngleBlocks::default(),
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

    /// η averaged over the samples of the last `span` strain (for progress lines; `None`
    /// before the first sample).
    pub(crate) fn recent_eta(&self, basis: &FlowBasis, rate: f64, span: f64) -> Option<f64> {
        let last = self.series.last()?.strain;
        let (sum, n) = self
            .series
            .iter()
            .rev()
            .take_while(|s| s.strain >= last - span)
            .fold((0.0, 0usize), |(sum, n), s| {
                (sum + Rheology::of(s.stress, basis, rate).eta, n + 1)
            });
        Some(sum / n as f64)
    }

    /// Sets the step length of the last sample (known only after the step).
    pub(crate) fn set_last_dt(&mut self, dt: f64) {
        if let Some(s) = self.series.last_mut() {
            if s.dt == 0.0 {
                s.dt = dt;
            }
        }
    }

    /// The samples column by column, as a campaign stores them.
    pub(crate) fn time_series(&self) -> TimeSeries {
        let pick: [fn(&Sample) -> f64; 12] = [
            |s| s.strain,
            |s| s.stress.xx,
            |s| s.stress.xy,
            |s| s.stress.yy,
            |s| s.z,
            |s| s.stuck_fraction,
            |s| s.max_overlap,
            |s| s.max_stretch,
            |s| s.dt,
            |s| s.fabric.xx,
            |s| s.fabric.xy,
            |s| s.fabric.yy,
        ];
        let mut columns: Vec<Vec<f64>> = pick
            .iter()
            .map(|f| self.series.iter().map(f).collect())
            .collect();
        let sources: Vec<[f64; 18]> = self.series.iter().map(|s| s.sources.values()).collect();
        columns.extend((0..SOURCE_COLUMNS.len()).map(|k| sources.iter().map(|v| v[k]).collect()));
        TimeSeries {
            names: SERIES_COLUMNS
                .iter()
                .chain(&SOURCE_COLUMNS)
                .map(|n| (*n).to_owned())
                .collect(),
            columns,
        }
    }

    /// The production window: the explicit `average_from` when the scene gives one (from
    /// strain 0 when the run ends before it; the flag says so), else detected.
    pub(crate) fn window(&self, total: f64) -> (Window, bool) {
        match self.average_from {
            Some(from) if total <= from => (Window::From(0.0), true),
            Some(from) => (Window::From(from), false),
            None => (Window::Detected, false),
        }
    }

    /// Summary over the production window; returns the result and whether an explicit
    /// window had to start at 0 because the run ended before it.
    pub(crate) fn summarise(
        &self,
        basis: &FlowBasis,
        rate: f64,
        shear: bool,
        total: f64,
        engaged_and_free: bool,
    ) -> (RunResult, bool) {
        let (window, short) = self.window(total);
        let series = self.time_series();
        let w = series.summarise(basis, rate, window);
        let from = series.len() - w.samples as usize;
        let sources = summarise_sources(&series, from, basis, rate, engaged_and_free);
        let [eta, lambda, loe, sxx, sxy, syy, p, z, stuck, fd, fg] = w.estimates;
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
            max_overlap: w.max_overlap,
            max_stretch: w.max_stretch,
            kn: 0.0,
            kt: 0.0,
            steps: 0,
            strain: total,
            average_from: match window {
                Window::From(from) => from,
                Window::Detected => w.steady.from_strain,
            },
            samples: w.samples,
            wall_seconds: 0.0,
            engagement: None,
            fabric_d: fd.mean,
            fabric_g: fg.mean,
            steady_state: Some(w.steady),
            stress_by_source: sources.as_ref().map(|s| s.stress.clone()),
            mean_spin: sources.as_ref().map(|s| s.spin),
            contact_antisymmetric: sources.as_ref().map(|s| s.antisymmetric),
            contacts_by_angle: None,
            series: None,
        };
        (result, short)
    }
}

#[cfg(test)]
mod tests {
    use crate::series::fabric_part;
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
