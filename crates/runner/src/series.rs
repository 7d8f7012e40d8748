//! A run's time series as a compact, versioned blob (what a campaign stores for each job),
//! and the steady-state summary made from it: the same function summarises a run as it
//! ends and a stored series read back later, so a window can be re-chosen and the analysis
//! redone without re-running anything.
//!
//! Blob format 1: the bytes `OFTS`, the format (u16), the number of columns (u16) and of
//! rows (u32), each column's name (u8 length, UTF-8), then the deflated (RFC 1951)
//! column-major f64 values, little-endian, byte-shuffled (byte k of every value together,
//! as Blosc does: the exponent bytes of a smooth series then compress well). All integers
//! little-endian. The values are kept exactly.

use crate::result::{ObservableSteady, SteadyState};
use oddflow_geometry::Sym2;
use oddflow_rheology::steady::analyse;
use oddflow_rheology::{Estimate, FlowBasis, Rheology, mean_and_error};
use std::io::{Read, Write};

/// Version of the blob layout written by [`TimeSeries::encode`].
pub const SERIES_FORMAT: u16 = 1;

/// Columns of a stored series, in order: strain, the stress σ_xx, σ_xy, σ_yy (units of
/// η0|ṡ|), the coordination number Z, the stuck fraction, the largest overlap and stretch,
/// the step length dt (strain) at the sample, and the contact fabric ⟨nn⟩.
pub const SERIES_COLUMNS: [&str; 12] = [
    "strain",
    "sxx",
    "sxy",
    "syy",
    "z",
    "stuck_fraction",
    "max_overlap",
    "max_stretch",
    "dt",
    "fabric_xx",
    "fabric_xy",
    "fabric_yy",
];

/// Observables whose transient and stationarity decide the production window.
pub const DECIDING: [&str; 3] = ["eta", "lambda", "z"];

/// Strain of the first check of a run of automatic length.
pub const AUTO_FIRST_CHECK: f64 = 5.0;
/// Strain between two checks of a run of automatic length.
pub const AUTO_CHECK_EVERY: f64 = 1.0;
/// Fewest effective samples of the window a run of automatic length stops on: stricter
/// than a steady verdict's ([`oddflow_rheology::steady::MIN_EFFECTIVE_SAMPLES`]), since a
/// run checked again at every strain until it passes stops at its luckiest check, and the
/// statistical inefficiency of a short window is underestimated. 25 effective samples is
/// a window of 50 integrated autocorrelation times, the length from which that time is
/// itself estimated reliably (Foreman-Mackey et al., PASP 125, 306 (2013), after Sokal,
/// "Monte Carlo methods in statistical mechanics" (1997)); the replay of this rule on the
/// stored series of docs/results/steady_state.md shows what 10, 25 and 50 cost and buy.
pub const AUTO_MIN_EFFECTIVE_SAMPLES: f64 = 25.0;

const MAGIC: &[u8; 4] = b"OFTS";

/// A run's samples, column by column ([`SERIES_COLUMNS`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TimeSeries {
    /// Column names.
    pub names: Vec<String>,
    /// Values, one vector per column, all of one length.
    pub columns: Vec<Vec<f64>>,
}

/// How the production window is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Window {
    /// Detected from the series.
    Detected,
    /// From this strain (an explicit `average_from`).
    From(f64),
}

/// The means of a window and its steady-state record.
#[derive(Clone, Debug, PartialEq)]
pub struct WindowSummary {
    /// η, λ, λ/η, σ_xx, σ_xy, σ_yy, p, Z, stuck fraction, F:D̂, F:Ĝ: means and errors.
    pub estimates: [Estimate; 11],
    /// Largest overlap and stretch over the window.
    pub max_overlap: f64,
    /// Largest stretch over the window.
    pub max_stretch: f64,
    /// Samples in the window.
    pub samples: u64,
    /// The window's steady-state record (`ended_by` is left as "strain").
    pub steady: SteadyState,
}

impl WindowSummary {
    /// Whether a run of automatic length stops on this (detected) window: it is steady,
    /// holds at least [`AUTO_MIN_EFFECTIVE_SAMPLES`], and the relative standard error of η
    /// there is at most `target`.
    pub fn stops(&self, target: f64) -> bool {
        self.steady.steady
            && self.steady.effective_samples >= AUTO_MIN_EFFECTIVE_SAMPLES
            && self.steady.eta_relative_se <= target
    }
}

impl TimeSeries {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// A column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let i = self.names.iter().position(|n| n == name)?;
        Some(&self.columns[i])
    }

    /// The first `n` samples.
    pub fn prefix(&self, n: usize) -> TimeSeries {
        TimeSeries {
            names: self.names.clone(),
            columns: self
                .columns
                .iter()
                .map(|c| c[..n.min(c.len())].to_vec())
                .collect(),
        }
    }

    /// The compact blob (format [`SERIES_FORMAT`]).
    pub fn encode(&self) -> Vec<u8> {
        let rows = self.len();
        let mut out = Vec::with_capacity(16 + 8 * rows * self.names.len() / 3);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&SERIES_FORMAT.to_le_bytes());
        out.extend_from_slice(&(self.names.len() as u16).to_le_bytes());
        out.extend_from_slice(&(rows as u32).to_le_bytes());
        for n in &self.names {
            out.push(n.len() as u8);
            out.extend_from_slice(n.as_bytes());
        }
        let count = rows * self.columns.len();
        let mut shuffled = vec![0u8; 8 * count];
        for (k, v) in self.columns.iter().flatten().enumerate() {
            for (b, byte) in v.to_le_bytes().into_iter().enumerate() {
                shuffled[b * count + k] = byte;
            }
        }
        let mut enc = flate2::write::DeflateEncoder::new(out, flate2::Compression::default());
        enc.write_all(&shuffled).expect("writing to memory");
        enc.finish().expect("writing to memory")
    }

    /// Reads a blob back; the error says what is wrong with it.
    pub fn decode(bytes: &[u8]) -> Result<TimeSeries, String> {
        let bad = |what: &str| format!("time series blob: {what}");
        if bytes.len() < 12 || &bytes[..4] != MAGIC {
            return Err(bad("not a time series (no OFTS header)"));
        }
        let format = u16::from_le_bytes([bytes[4], bytes[5]]);
        if format != SERIES_FORMAT {
            return Err(bad(&format!(
                "format {format}, this build reads format {SERIES_FORMAT}"
            )));
        }
        let ncols = usize::from(u16::from_le_bytes([bytes[6], bytes[7]]));
        let rows = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize;
        let mut at = 12;
        let mut names = Vec::with_capacity(ncols);
        for _ in 0..ncols {
            let len = usize::from(*bytes.get(at).ok_or_else(|| bad("truncated names"))?);
            let name = bytes
                .get(at + 1..at + 1 + len)
                .ok_or_else(|| bad("truncated names"))?;
            names.push(String::from_utf8(name.to_vec()).map_err(|_| bad("name not UTF-8"))?);
            at += 1 + len;
        }
        let count = rows * ncols;
        let mut shuffled = Vec::with_capacity(8 * count);
        flate2::read::DeflateDecoder::new(&bytes[at..])
            .read_to_end(&mut shuffled)
            .map_err(|e| bad(&format!("deflate: {e}")))?;
        if shuffled.len() != 8 * count {
            return Err(bad(&format!(
                "{} value bytes, expected {}",
                shuffled.len(),
                8 * count
            )));
        }
        let value = |k: usize| {
            let mut b = [0u8; 8];
            for (j, byte) in b.iter_mut().enumerate() {
                *byte = shuffled[j * count + k];
            }
            f64::from_le_bytes(b)
        };
        let columns = (0..ncols)
            .map(|c| (0..rows).map(|r| value(c * rows + r)).collect())
            .collect();
        Ok(TimeSeries { names, columns })
    }

    fn col(&self, name: &str) -> &[f64] {
        self.column(name).unwrap_or(&[])
    }

    fn stress(&self, i: usize) -> Sym2 {
        Sym2::new(self.col("sxx")[i], self.col("sxy")[i], self.col("syy")[i])
    }

    /// The contact fabric ⟨nn⟩ of sample `i`.
    pub fn fabric(&self, i: usize) -> Sym2 {
        Sym2::new(
            self.col("fabric_xx")[i],
            self.col("fabric_xy")[i],
            self.col("fabric_yy")[i],
        )
    }

    /// η and λ of every sample.
    pub fn eta_lambda(&self, basis: &FlowBasis, rate: f64) -> (Vec<f64>, Vec<f64>) {
        (0..self.len())
            .map(|i| {
                let r = Rheology::of(self.stress(i), basis, rate);
                (r.eta, r.lambda)
            })
            .unzip()
    }

    /// The CSV of `oddflow run --out` (timeseries.csv) and `oddflow results --timeseries`:
    /// the stored columns and η, λ, θ, p, N1 (shear) derived from them.
    pub fn csv(&self, basis: &FlowBasis, rate: f64, shear: bool) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        // the columns as their sidecar names them (crate::describe)
        w.write_record(crate::SERIES_UNITS.map(|c| c.0))
            .expect("a CSV record written to memory");
        for i in 0..self.len() {
            let s = self.stress(i);
            let r = Rheology::of(s, basis, rate);
            let theta = Rheology::theta(r.eta, r.lambda);
            let n1 = if shear {
                format!("{:e}", s.xx - s.yy)
            } else {
                String::new()
            };
            let e = |x: f64| format!("{x:e}");
            let col = |name: &str| e(self.col(name)[i]);
            let row = [
                format!("{:.6}", self.col("strain")[i]),
                e(s.xx),
                e(s.xy),
                e(s.yy),
                e(r.pressure),
                e(r.eta),
                e(r.lambda),
                e(theta),
                n1,
                col("z"),
                col("stuck_fraction"),
                col("max_overlap"),
                col("max_stretch"),
                col("dt"),
            ];
            w.write_record(row).expect("a CSV record written to memory");
        }
        let bytes = w.into_inner().expect("a CSV flushed to memory");
        String::from_utf8(bytes).expect("CSV of numbers is UTF-8")
    }

    /// Means, errors (from each observable's statistical inefficiency) and the steady-state
    /// record over the production window: detected from η, λ and Z
    /// ([`oddflow_rheology::steady::analyse`]) or from an explicit strain. A window that
    /// would be empty (an explicit start at or beyond the last sample) starts at 0.
    pub fn summarise(&self, basis: &FlowBasis, rate: f64, window: Window) -> WindowSummary {
        let n = self.len();
        let strain = self.col("strain");
        let (eta, lambda) = self.eta_lambda(basis, rate);
        let z = self.col("z");
        let forced = match window {
            Window::Detected => None,
            Window::From(from) => {
                let i = strain.iter().position(|s| *s >= from - 1e-12).unwrap_or(n);
                Some(if i >= n { 0 } else { i })
            }
        };
        let st = analyse(&[("eta", &eta), ("lambda", &lambda), ("z", z)], forced);
        let w = st.start.min(n);
        let at = |i: usize| strain.get(i).copied().unwrap_or(0.0);
        let loe: Vec<f64> = eta.iter().zip(&lambda).map(|(e, l)| l / e).collect();
        let mut cols: Vec<Vec<f64>> = vec![
            eta[w..].to_vec(),
            lambda[w..].to_vec(),
            loe[w..].to_vec(),
            self.col("sxx")[w..].to_vec(),
            self.col("sxy")[w..].to_vec(),
            self.col("syy")[w..].to_vec(),
        ];
        let p: Vec<f64> = (w..n)
            .map(|i| Rheology::of(self.stress(i), basis, rate).pressure)
            .collect();
        cols.push(p);
        cols.push(z[w..].to_vec());
        cols.push(self.col("stuck_fraction")[w..].to_vec());
        let (fd, fg): (Vec<f64>, Vec<f64>) = (w..n)
            .map(|i| fabric_part(self.fabric(i), basis, rate))
            .unzip();
        cols.push(fd);
        cols.push(fg);
        let estimates: [Estimate; 11] = std::array::from_fn(|k| mean_and_error(&cols[k]));
        let max_of = |name: &str| self.col(name)[w..].iter().fold(0.0f64, |a, b| a.max(*b));
        let rel = estimates[0].se / estimates[0].mean.abs();
        let steady = SteadyState {
            from_strain: at(w),
            window: match window {
                Window::Detected => "detected".into(),
                Window::From(_) => "average_from".into(),
            },
            statistical_inefficiency: st.statistical_inefficiency,
            effective_samples: st.effective_samples,
            steady: st.steady,
            reason: st.reason,
            ended_by: "strain".into(),
            target_se: None,
            eta_relative_se: if rel.is_finite() { rel } else { f64::NAN },
            observables: st
                .observables
                .iter()
                .map(|o| ObservableSteady {
                    name: o.name.clone(),
                    from_strain: at(o.start),
                    statistical_inefficiency: o.statistical_inefficiency,
                    halves_z: o.halves_z,
                })
                .collect(),
        };
        WindowSummary {
            estimates,
            max_overlap: max_of("max_overlap"),
            max_stretch: max_of("max_stretch"),
            samples: (n - w) as u64,
            steady,
        }
    }

    /// [`TimeSeries::csv`] in the scene's flow and rate.
    pub fn scene_csv(&self, scene: &crate::Scene) -> String {
        self.csv(
            &basis_of(scene.flow),
            scene.rate_sign(),
            scene.flow == crate::Flow::Shear,
        )
    }

    /// [`TimeSeries::summarise`] in the scene's flow and rate.
    pub fn scene_summary(&self, scene: &crate::Scene, window: Window) -> WindowSummary {
        self.summarise(&basis_of(scene.flow), scene.rate_sign(), window)
    }

    /// Whether a run of automatic length may stop here: see [`WindowSummary::stops`].
    pub fn target_met(&self, basis: &FlowBasis, rate: f64, target: f64) -> bool {
        self.summarise(basis, rate, Window::Detected).stops(target)
    }
}

/// The flow's basis (D̂, Ĝ).
pub fn basis_of(flow: crate::Flow) -> FlowBasis {
    match flow {
        crate::Flow::Shear => FlowBasis::shear(),
        crate::Flow::Extension => FlowBasis::extension(),
    }
}

/// Whether a step from strain `before` to `after` passes a check of a run of automatic
/// length (at [`AUTO_FIRST_CHECK`] and every [`AUTO_CHECK_EVERY`] after it).
pub fn crosses_check(before: f64, after: f64) -> bool {
    let k = |s: f64| ((s + 1e-9) / AUTO_CHECK_EVERY).floor();
    after >= AUTO_FIRST_CHECK - 1e-9 && k(after) > k(before)
}

/// The fabric's projections (F:D̂, F:Ĝ)/sgn(ṡ): taken relative to the rate's sign, as η
/// and λ are, so that they do not flip with the rate; F:Ĝ is odd under a reflection.
pub fn fabric_part(f: Sym2, basis: &FlowBasis, rate: f64) -> (f64, f64) {
    let r = Rheology::of(f, basis, rate.signum());
    // Rheology divides by 2ṡ: η = F:D̂/(2 sgn ṡ), λ = F:Ĝ/(2 sgn ṡ)
    (2.0 * r.eta, 2.0 * r.lambda)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_series(n: usize) -> TimeSeries {
        let mut rng = oddflow_geometry::SplitMix64::new(3);
        let names = SERIES_COLUMNS.iter().map(|s| (*s).to_owned()).collect();
        let columns = SERIES_COLUMNS
            .iter()
            .enumerate()
            .map(|(c, name)| {
                (0..n)
                    .map(|i| match *name {
                        "strain" => 0.01 * i as f64,
                        _ => c as f64 + rng.uniform() * 1e-3 * (i as f64).sin(),
                    })
                    .collect()
            })
            .collect();
        TimeSeries { names, columns }
    }

    #[test]
    fn a_series_reads_back_bit_for_bit_and_smaller() {
        for n in [0, 1, 7, 3000] {
            let s = sample_series(n);
            let blob = s.encode();
            let back = TimeSeries::decode(&blob).expect("decode");
            assert_eq!(back.names, s.names);
            assert_eq!(back.len(), n);
            for (a, b) in back.columns.iter().zip(&s.columns) {
                assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()));
            }
            if n == 3000 {
                assert!(blob.len() < 8 * 12 * n * 3 / 4, "{} bytes", blob.len());
            }
        }
    }

    #[test]
    fn a_damaged_or_foreign_blob_is_refused_with_its_reason() {
        let blob = sample_series(50).encode();
        let e = TimeSeries::decode(b"PNG\x00......").unwrap_err();
        assert!(e.contains("no OFTS header"), "{e}");
        let mut future = blob.clone();
        future[4] = 9;
        let e = TimeSeries::decode(&future).unwrap_err();
        assert!(e.contains("format 9"), "{e}");
        let e = TimeSeries::decode(&blob[..blob.len() - 10]).unwrap_err();
        assert!(e.contains("time series blob"), "{e}");
    }

    #[test]
    fn checks_of_an_automatic_length_fall_on_whole_strains_from_the_first() {
        assert!(!crosses_check(3.99, 4.01));
        assert!(crosses_check(4.99, 5.0));
        assert!(!crosses_check(5.0, 5.5));
        assert!(crosses_check(5.5, 6.2));
        assert!(!crosses_check(6.2, 6.9));
    }
}
