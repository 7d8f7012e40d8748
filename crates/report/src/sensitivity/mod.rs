//! The sensitivity page (`oddflow report --sensitivity`): how λ/η, its chirality-even and
//! -odd parts and their split by source depend on the parameters the paper fixes loosely
//! (k_n, k_t/k_n, the lubrication cut-off δ, μ_lock), from a campaign that varies them
//! one at a time about the baseline (`campaigns/sensitivity.toml`). Everything is read
//! from the stored results; runs that are not steady are counted and left out.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use oddflow_runner::{Model, RunResult};

pub(crate) mod page;

use crate::db::StoredRun;
use crate::steady::mean_se;
use crate::{Database, ReportError};

/// The sources of λ/η the page splits the odd part into (`stress_by_source` keys).
pub const SOURCES: [&str; 5] = [
    "lubrication",
    "contact_normal",
    "contact_tangential",
    "contact_tangential_engaged",
    "contact_tangential_free",
];

/// A mean over seeds and its standard error (`None` for one seed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stat {
    /// Mean.
    pub mean: f64,
    /// Standard error of the mean over seeds.
    pub se: Option<f64>,
    /// Seeds.
    pub n: usize,
}

impl Stat {
    fn of(v: &[f64]) -> Option<Stat> {
        (!v.is_empty()).then(|| {
            let (mean, se) = mean_se(v);
            Stat {
                mean,
                se,
                n: v.len(),
            }
        })
    }

    /// ½(a ± b) with the error √(se_a² + se_b²)/2 (`None` when either lacks one).
    pub fn half(a: Stat, b: Stat, sign: f64) -> Stat {
        Stat {
            mean: 0.5 * (a.mean + sign * b.mean),
            se: a.se.zip(b.se).map(|(x, y)| 0.5 * x.hypot(y)),
            n: a.n.min(b.n),
        }
    }

    /// mean / se, the distance from zero in standard errors.
    pub fn t(&self) -> Option<f64> {
        self.se.filter(|s| *s > 0.0).map(|s| self.mean / s)
    }
}

/// One model at one (φ, setting): λ/η and its parts by source, over the steady seeds.
#[derive(Clone, Debug, Default)]
pub struct Cell {
    /// λ/η.
    pub lambda_over_eta: Option<Stat>,
    /// Each source's contribution to λ/η, in the order of [`SOURCES`].
    pub sources: Vec<Option<Stat>>,
    /// The largest overlap and stretch (fractions of the smaller radius) over the seeds.
    pub max_overlap: f64,
    /// See `max_overlap`.
    pub max_stretch: f64,
    /// Seeds whose run was not steady (left out).
    pub unsteady: usize,
    /// Seeds finished.
    pub runs: usize,
}

impl Cell {
    fn of(runs: &[&StoredRun]) -> Cell {
        let steady: Vec<&RunResult> = runs
            .iter()
            .map(|r| &r.result)
            .filter(|r| r.steady_state.as_ref().is_none_or(|s| s.steady))
            .collect();
        let lambda: Vec<f64> = steady.iter().map(|r| r.lambda_over_eta).collect();
        let sources = SOURCES
            .iter()
            .map(|s| {
                let v: Vec<f64> = steady
                    .iter()
                    .filter_map(|r| r.stress_by_source.as_ref())
                    .filter_map(|b| b.parts().into_iter().find(|(n, _)| n == s))
                    .map(|(_, p)| p.lambda_over_eta)
                    .collect();
                Stat::of(&v)
            })
            .collect();
        Cell {
            lambda_over_eta: Stat::of(&lambda),
            sources,
            max_overlap: runs
                .iter()
                .map(|r| r.result.max_overlap)
                .fold(0.0, f64::max),
            max_stretch: runs
                .iter()
                .map(|r| r.result.max_stretch)
                .fold(0.0, f64::max),
            unsteady: runs.len() - steady.len(),
            runs: runs.len(),
        }
    }
}

/// The models of the page, in column order.
pub const MODELS: [Model; 4] = [
    Model::Smooth,
    Model::Gear,
    Model::RatchetCw,
    Model::RatchetCcw,
];

/// Every (φ, setting) of the campaign: the cells per model.
#[derive(Clone, Debug, Default)]
pub struct Sensitivity {
    /// φ (×1000, rounded) → setting label ("" the baseline) → model → cell.
    pub cells: BTreeMap<i64, BTreeMap<String, BTreeMap<Model, Cell>>>,
    /// Jobs of the campaign, finished and in all.
    pub done: i64,
    /// See `done`.
    pub jobs: i64,
    /// Numerics revision and builds of the results.
    pub revision: String,
    /// See `revision`.
    pub builds: Vec<String>,
}

impl Sensitivity {
    /// Groups the runs by φ, setting and model.
    pub fn of(runs: &[StoredRun]) -> Sensitivity {
        let mut g: BTreeMap<(i64, String, Model), Vec<&StoredRun>> = BTreeMap::new();
        for r in runs {
            let phi = (r.scene.phi * 1000.0).round() as i64;
            g.entry((phi, r.variant.clone(), r.model))
                .or_default()
                .push(r);
        }
        let mut s = Sensitivity::default();
        for ((phi, variant, model), runs) in g {
            s.cells
                .entry(phi)
                .or_default()
                .entry(variant)
                .or_default()
                .insert(model, Cell::of(&runs));
        }
        s
    }

    /// The chirality-even and -odd parts of λ/η and of each source's contribution at one
    /// (φ, setting): ½(I ± II), or `None` without both ratchets.
    pub fn parity(&self, phi: i64, setting: &str) -> Option<Parity> {
        let cells = self.cells.get(&phi)?.get(setting)?;
        let (i, ii) = (
            cells.get(&Model::RatchetCw)?,
            cells.get(&Model::RatchetCcw)?,
        );
        let both = |a: Option<Stat>, b: Option<Stat>, sign: f64| {
            a.zip(b).map(|(a, b)| Stat::half(a, b, sign))
        };
        Some(Parity {
            even: both(i.lambda_over_eta, ii.lambda_over_eta, 1.0),
            odd: both(i.lambda_over_eta, ii.lambda_over_eta, -1.0),
            even_sources: (0..SOURCES.len())
                .map(|k| both(i.sources[k], ii.sources[k], 1.0))
                .collect(),
            odd_sources: (0..SOURCES.len())
                .map(|k| both(i.sources[k], ii.sources[k], -1.0))
                .collect(),
        })
    }
}

/// The chirality parts of λ/η at one (φ, setting).
#[derive(Clone, Debug)]
pub struct Parity {
    /// ½(I + II).
    pub even: Option<Stat>,
    /// ½(I − II).
    pub odd: Option<Stat>,
    /// ½(I + II) of each source's contribution, in the order of [`SOURCES`].
    pub even_sources: Vec<Option<Stat>>,
    /// ½(I − II) of each source's contribution, in the order of [`SOURCES`].
    pub odd_sources: Vec<Option<Stat>>,
}

/// The campaign's cells (read-only).
pub async fn load(db: &Path, campaign: &str) -> Result<Sensitivity, ReportError> {
    let d = Database::open(db).await?;
    let counts = d.choose_campaign(Some(campaign)).await?;
    let runs = d.stored_runs(campaign).await?;
    let info = d.campaign_info(counts.clone()).await?;
    d.close().await;
    let mut s = Sensitivity::of(&runs);
    s.done = counts.done;
    s.jobs = counts.jobs;
    s.revision = info.campaign.numerics.revision_label();
    s.builds = counts
        .builds
        .iter()
        .map(|(b, n)| format!("{b} ({n} results)"))
        .collect();
    Ok(s)
}

/// Reads the campaign (default "sensitivity") and writes `OUT/sensitivity.md`.
pub fn generate(db: &Path, campaign: &str, out: &Path) -> Result<PathBuf, ReportError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(ReportError::io(db))?;
    let s = runtime.block_on(load(db, campaign))?;
    let figures = out.join("sensitivity");
    std::fs::create_dir_all(&figures).map_err(ReportError::io(&figures))?;
    let figure = sources_figure(&s);
    let drawn = figure.has_data();
    if drawn {
        crate::plot::save(&figure, &figures, &figure.name)?;
    }
    let path = out.join("sensitivity.md");
    let mut text = page::page(&s, &crate::db::shown_db(db), campaign);
    if drawn {
        text.push_str(&format!(
            "![{}](sensitivity/{}.png)\n\n{}\n",
            figure.title, figure.name, figure.caption
        ));
    }
    std::fs::write(&path, text).map_err(ReportError::io(&path))?;
    Ok(path)
}

/// The chirality-even and -odd parts of each source's contribution to λ/η against φ at
/// the baseline (shear): one panel each.
pub fn sources_figure(s: &Sensitivity) -> crate::plot::Figure {
    use crate::plot::{Figure, Panel, Point, Series, SeriesStyle};
    let panel = |title: &str, odd: bool| Panel {
        title: title.into(),
        x_label: "φ".into(),
        y_label: "contribution to λ/η".into(),
        log_x: false,
        log_y: false,
        series: SOURCES
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != 4)
            .map(|(k, name)| {
                // the sources page's colours, λ/η itself first there
                let (r, g, b, marker) = crate::plot::PART_STYLES[k + 1];
                let points = s
                    .cells
                    .keys()
                    .filter_map(|phi| {
                        let p = s.parity(*phi, "")?;
                        let v = if odd {
                            p.odd_sources[k]
                        } else {
                            p.even_sources[k]
                        }?;
                        Some(Point {
                            x: *phi as f64 / 1000.0,
                            y: v.mean,
                            se: v.se,
                        })
                    })
                    .collect();
                Series {
                    label: name.replace('_', " "),
                    style: SeriesStyle {
                        color: plotters::style::RGBColor(r, g, b),
                        marker,
                    },
                    points,
                }
            })
            .collect(),
    };
    Figure {
        name: "sources_shear".into(),
        title: "λ/η by source, shear, baseline: chirality-even and -odd parts".into(),
        caption: "The chirality-even part ½(I + II) and the odd part ½(I − II) of each source's \
                  contribution to λ/η at the baseline, against φ (error bars: one standard error \
                  over seeds). The engaged teeth's part is within the tangential one."
            .into(),
        panels: vec![panel("even ½(I + II)", false), panel("odd ½(I − II)", true)],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_sums_and_differences_carry_the_combined_error() {
        let a = Stat {
            mean: 0.3,
            se: Some(0.03),
            n: 5,
        };
        let b = Stat {
            mean: 0.1,
            se: Some(0.04),
            n: 4,
        };
        let odd = Stat::half(a, b, -1.0);
        assert!((odd.mean - 0.1).abs() < 1e-15);
        assert!((odd.se.unwrap() - 0.025).abs() < 1e-15);
        assert_eq!(odd.n, 4);
        assert!((Stat::half(a, b, 1.0).mean - 0.2).abs() < 1e-15);
        assert!((odd.t().unwrap() - 4.0).abs() < 1e-12);
        let one = Stat {
            mean: 0.3,
            se: None,
            n: 1,
        };
        assert_eq!(Stat::half(one, b, 1.0).se, None);
    }
}
