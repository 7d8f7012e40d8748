//! The stress by source, the mean spin and the antisymmetric contact stress
//! (docs/physics.md §4.1): what each stress sample records beside the total, the columns
//! of the time series that hold it, and their means over the production window.
//!
//! The parts sum to the total stress to rounding: the imposed term 2E∞, the lubrication
//! stresslets of pairs apart, the normal contact part (the normal spring's virial and the
//! contact dashpot's stresslet) and the tangential contact part (the tangential spring's
//! virial), split into engaged (stuck) and free (sliding) contacts.

use crate::series::TimeSeries;
use oddflow_geometry::{PairGeometry, Sym2, Vec2, Vec2Ext};
use oddflow_rheology::steady::mean_and_error;
use oddflow_rheology::{Estimate, FlowBasis, Rheology};
use serde::{Deserialize, Serialize};

/// Parts of a sample's stress by source, in units of η0|ṡ|, and its chirality-odd
/// observables.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub(crate) struct Sources {
    /// The imposed-flow term 2E∞.
    pub(crate) imposed: Sym2,
    /// Lubrication stresslets of pairs apart.
    pub(crate) lubrication: Sym2,
    /// Normal contact part: spring virial r ⊗ F_n plus the dashpot's stresslet.
    pub(crate) contact_normal: Sym2,
    /// Tangential contact part r ⊗ F_t (symmetrised) of engaged (stuck) contacts.
    pub(crate) tangential_engaged: Sym2,
    /// The same of free (sliding) contacts.
    pub(crate) tangential_free: Sym2,
    /// Antisymmetric part of the contact virial, (6π/A) Σ (r_x F_y − r_y F_x)/2, which
    /// the symmetrised stress drops.
    pub(crate) contact_antisymmetric: f64,
    /// Mean spin relative to the imposed vorticity, ⟨Ω − Ω∞⟩ (units of |ṡ|), of the small
    /// and of the large particles.
    pub(crate) spin: [f64; 2],
}

/// The parts, in the order of [`SOURCE_COLUMNS`]' stress triples.
const PARTS: [&str; 5] = [
    "imposed",
    "lubrication",
    "contact_normal",
    "tangential_engaged",
    "tangential_free",
];

/// Columns the time series holds for [`Sources`], after the main ones: each part's
/// σ_xx, σ_xy, σ_yy, then the antisymmetric contact stress and the two mean spins.
pub const SOURCE_COLUMNS: [&str; 18] = [
    "imposed_xx",
    "imposed_xy",
    "imposed_yy",
    "lubrication_xx",
    "lubrication_xy",
    "lubrication_yy",
    "contact_normal_xx",
    "contact_normal_xy",
    "contact_normal_yy",
    "tangential_engaged_xx",
    "tangential_engaged_xy",
    "tangential_engaged_yy",
    "tangential_free_xx",
    "tangential_free_xy",
    "tangential_free_yy",
    "contact_antisymmetric",
    "spin_small",
    "spin_large",
];

impl Sources {
    /// Files a contact of geometry `g`: its dashpot stresslet `s` and the spring force
    /// `force` on i, split along n and t when the law has `tangential` forces (else the
    /// force is filed whole as normal), the tangential part under engaged or free by
    /// `stuck`.
    #[inline]
    pub(crate) fn add_contact(
        &mut self,
        s: Sym2,
        g: &PairGeometry,
        force: Vec2,
        stuck: bool,
        tangential: bool,
    ) {
        let r = g.separation;
        if !tangential {
            self.contact_normal += s + r.sym_outer(force);
            return;
        }
        let (n, t) = (g.normal, g.tangent());
        let ft = t * force.dot(&t);
        self.contact_normal += s + r.sym_outer(n * force.dot(&n));
        if stuck {
            self.tangential_engaged += r.sym_outer(ft);
        } else {
            self.tangential_free += r.sym_outer(ft);
        }
        // r × F: the normal force along r adds nothing but rounding
        self.contact_antisymmetric += 0.5 * (r.x * ft.y - r.y * ft.x);
    }

    /// Scales the contact sums by `scale` (6π/A) and sets the imposed term, the
    /// lubrication (the sum the total is made of, scaled alike) and the spins.
    pub(crate) fn finish(&mut self, scale: f64, imposed: Sym2, lubrication: Sym2, spin: [f64; 2]) {
        self.imposed = imposed;
        self.lubrication = lubrication * scale;
        self.contact_normal = self.contact_normal * scale;
        self.tangential_engaged = self.tangential_engaged * scale;
        self.tangential_free = self.tangential_free * scale;
        self.contact_antisymmetric *= scale;
        self.spin = spin;
    }

    /// The values of [`SOURCE_COLUMNS`], in order.
    pub(crate) fn values(&self) -> [f64; 18] {
        let s = [
            self.imposed,
            self.lubrication,
            self.contact_normal,
            self.tangential_engaged,
            self.tangential_free,
        ];
        let mut v = [0.0; 18];
        for (k, p) in s.iter().enumerate() {
            v[3 * k..3 * k + 3].copy_from_slice(&[p.xx, p.xy, p.yy]);
        }
        v[15] = self.contact_antisymmetric;
        v[16] = self.spin[0];
        v[17] = self.spin[1];
        v
    }
}

/// One source's share of the stress over the window: its mean stress components and its
/// contributions to η, λ and λ/η (each with its standard error). The contributions of all
/// sources sum to the run's η, λ and λ/η.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SourcePart {
    /// Mean σ_xx of this source (units η0|ṡ|).
    pub sxx: f64,
    /// Mean σ_xy.
    pub sxy: f64,
    /// Mean σ_yy.
    pub syy: f64,
    /// Its part of η: σ_s:D̂/(2ṡ).
    pub eta: f64,
    /// Standard error of `eta`.
    pub eta_se: f64,
    /// Its part of λ: σ_s:Ĝ/(2ṡ).
    pub lambda: f64,
    /// Standard error of `lambda`.
    pub lambda_se: f64,
    /// Its part of λ/η: the mean over samples of λ_s/η (η the sample's total).
    pub lambda_over_eta: f64,
    /// Standard error of `lambda_over_eta`.
    pub lambda_over_eta_se: f64,
}

/// The stress by source over the production window (`stress_by_source` in the summary).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StressBySource {
    /// The imposed-flow term 2E∞.
    pub imposed: SourcePart,
    /// Lubrication between pairs apart.
    pub lubrication: SourcePart,
    /// Normal contact forces: springs and the contact dashpot.
    pub contact_normal: SourcePart,
    /// Tangential contact forces.
    pub contact_tangential: SourcePart,
    /// Of those, contacts whose teeth are engaged (ratchets only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_tangential_engaged: Option<SourcePart>,
    /// Of those, free (sliding) contacts (ratchets only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_tangential_free: Option<SourcePart>,
}

impl StressBySource {
    /// The parts by name, as the results tables list them (`part` in the quantity names).
    pub fn parts(&self) -> Vec<(&'static str, &SourcePart)> {
        let mut v = vec![
            ("imposed", &self.imposed),
            ("lubrication", &self.lubrication),
            ("contact_normal", &self.contact_normal),
            ("contact_tangential", &self.contact_tangential),
        ];
        if let Some(p) = &self.contact_tangential_engaged {
            v.push(("contact_tangential_engaged", p));
        }
        if let Some(p) = &self.contact_tangential_free {
            v.push(("contact_tangential_free", p));
        }
        v
    }
}

/// The mean spin relative to the imposed vorticity, ⟨Ω − Ω∞⟩ in units of |ṡ|, by size
/// (`mean_spin` in the summary).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MeanSpin {
    /// Small particles (radius 1).
    pub small: f64,
    /// Standard error of `small`.
    pub small_se: f64,
    /// Large particles (radius 1.4).
    pub large: f64,
    /// Standard error of `large`.
    pub large_se: f64,
}

/// What a window of a series says of the sources, when the series holds them (series
/// stored before they existed do not).
pub(crate) struct SourceSummary {
    pub(crate) stress: StressBySource,
    pub(crate) spin: MeanSpin,
    pub(crate) antisymmetric: Estimate,
}

/// The sources' means over the samples from `w` on, in the flow `basis` at rate sign
/// `rate`; `engaged_and_free` keeps the split of the tangential part (ratchets).
pub(crate) fn summarise_sources(
    series: &TimeSeries,
    w: usize,
    basis: &FlowBasis,
    rate: f64,
    engaged_and_free: bool,
) -> Option<SourceSummary> {
    let col = |name: &str| series.column(name).map(|c| &c[w.min(c.len())..]);
    let stress_of = |part: &str| -> Option<Vec<Sym2>> {
        let (xx, xy, yy) = (
            col(&format!("{part}_xx"))?,
            col(&format!("{part}_xy"))?,
            col(&format!("{part}_yy"))?,
        );
        Some(
            (0..xx.len())
                .map(|i| Sym2::new(xx[i], xy[i], yy[i]))
                .collect(),
        )
    };
    let parts: Vec<Vec<Sym2>> = PARTS.iter().map(|p| stress_of(p)).collect::<Option<_>>()?;
    let (eta, _) = series.eta_lambda(basis, rate);
    let eta = &eta[w.min(eta.len())..];
    let part = |s: &[Sym2]| share(s, eta, basis, rate);
    let tangential: Vec<Sym2> = parts[3]
        .iter()
        .zip(&parts[4])
        .map(|(a, b)| *a + *b)
        .collect();
    let stress = StressBySource {
        imposed: part(&parts[0]),
        lubrication: part(&parts[1]),
        contact_normal: part(&parts[2]),
        contact_tangential: part(&tangential),
        contact_tangential_engaged: engaged_and_free.then(|| part(&parts[3])),
        contact_tangential_free: engaged_and_free.then(|| part(&parts[4])),
    };
    let (small, large) = (
        mean_and_error(col("spin_small")?),
        mean_and_error(col("spin_large")?),
    );
    Some(SourceSummary {
        stress,
        spin: MeanSpin {
            small: small.mean,
            small_se: small.se,
            large: large.mean,
            large_se: large.se,
        },
        antisymmetric: mean_and_error(col("contact_antisymmetric")?),
    })
}

/// One source's share from its samples `s`, with `eta` the samples' total η.
fn share(s: &[Sym2], eta: &[f64], basis: &FlowBasis, rate: f64) -> SourcePart {
    let r: Vec<Rheology> = s.iter().map(|x| Rheology::of(*x, basis, rate)).collect();
    let e = mean_and_error(&r.iter().map(|x| x.eta).collect::<Vec<_>>());
    let l = mean_and_error(&r.iter().map(|x| x.lambda).collect::<Vec<_>>());
    let loe: Vec<f64> = r.iter().zip(eta).map(|(x, e)| x.lambda / e).collect();
    let loe = mean_and_error(&loe);
    let mean = |f: fn(&Sym2) -> f64| s.iter().map(f).sum::<f64>() / s.len() as f64;
    SourcePart {
        sxx: mean(|x| x.xx),
        sxy: mean(|x| x.xy),
        syy: mean(|x| x.yy),
        eta: e.mean,
        eta_se: e.se,
        lambda: l.mean,
        lambda_se: l.se,
        lambda_over_eta: loe.mean,
        lambda_over_eta_se: loe.se,
    }
}
