//! The steady-state tables and figures (`oddflow report --steady`), made from the time
//! series a campaign stores for every job, so nothing is re-run: per run the detected
//! start of the production window and its checks (docs/physics.md §5.2), the means over
//! that window against those of a fixed window (strain 3 … 15, what the campaigns of
//! numerics revision 5 averaged over), the run length the automatic rule would have
//! chosen (replayed on the series' prefixes at each whole strain) and the precision it
//! would have reached; and the series themselves, binned in strain, seed-averaged, per
//! φ and model: Z, η, λ/η and the contact fabric F:D̂.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use oddflow_runner::series::{AUTO_CHECK_EVERY, AUTO_FIRST_CHECK};
use oddflow_runner::{Model, TimeSeries, Window};

mod figures;
mod tables;

pub use figures::figures;
pub use tables::tables;

use crate::db::StoredRun;
use crate::plot;
use crate::{Database, ReportError};

/// The fixed window the comparison is made with.
pub const FIXED_WINDOW: (f64, f64) = (3.0, 15.0);
/// Targets of the automatic length replayed.
pub const TARGETS: [f64; 2] = [0.02, 0.01];
/// Fewest effective samples of the window an automatic length stops on, replayed: the
/// rule's own ([`oddflow_runner::series::AUTO_MIN_EFFECTIVE_SAMPLES`]) and two others, to
/// show what the choice costs and buys.
pub const MIN_EFFECTIVE_REPLAYED: [f64; 3] = [10.0, 25.0, 50.0];
/// Width of the strain bins of the figures.
pub const BIN: f64 = 2.0;

/// One run's steady-state numbers.
#[derive(Clone, Debug)]
pub struct RunAnalysis {
    /// Model, φ, seed and N.
    pub model: Model,
    /// Areal fraction.
    pub phi: f64,
    /// Seed.
    pub seed: i64,
    /// Particles.
    pub particles: usize,
    /// Last strain of the series.
    pub end: f64,
    /// The detected window over the whole series.
    pub detected: oddflow_runner::series::WindowSummary,
    /// The fixed window (`None` when the series is shorter).
    pub fixed: Option<oddflow_runner::series::WindowSummary>,
    /// Per target of [`TARGETS`]: the strain the automatic rule stops at and η there ± its
    /// error (`None`: not met by the end of the series).
    pub auto: Vec<Option<(f64, f64, f64)>>,
    /// The same per (fewest effective samples of [`MIN_EFFECTIVE_REPLAYED`], target).
    pub sensitivity: Vec<(f64, f64, Option<(f64, f64, f64)>)>,
    /// Bin centres and the bin means of Z, η, λ/η and F:D̂.
    pub bins: Vec<[f64; 5]>,
}

fn prefix_to(series: &TimeSeries, strain: f64) -> TimeSeries {
    let n = series
        .column("strain")
        .map_or(0, |s| s.iter().take_while(|x| **x <= strain + 1e-9).count());
    series.prefix(n)
}

/// The analysis of one stored run.
pub fn analyse(run: &StoredRun) -> RunAnalysis {
    let s = &run.series;
    let scene = &run.scene;
    let strain = s.column("strain").unwrap_or(&[]).to_vec();
    let end = strain.last().copied().unwrap_or(0.0);
    let detected = s.scene_summary(scene, Window::Detected);
    let fixed = (end >= FIXED_WINDOW.1 - 1e-6)
        .then(|| prefix_to(s, FIXED_WINDOW.1).scene_summary(scene, Window::From(FIXED_WINDOW.0)));
    let mut auto = vec![None; TARGETS.len()];
    let mut sensitivity: Vec<(f64, f64, Option<(f64, f64, f64)>)> = MIN_EFFECTIVE_REPLAYED
        .iter()
        .flat_map(|m| TARGETS.iter().map(move |t| (*m, *t, None)))
        .collect();
    let mut check = AUTO_FIRST_CHECK;
    while check <= end + 1e-9
        && (auto.iter().any(Option::is_none) || sensitivity.iter().any(|x| x.2.is_none()))
    {
        let w = prefix_to(s, check).scene_summary(scene, Window::Detected);
        let at = Some((check, w.estimates[0].mean, w.estimates[0].se));
        for (k, t) in TARGETS.iter().enumerate() {
            if auto[k].is_none() && w.stops(*t) {
                auto[k] = at;
            }
        }
        // the effective-sample check is the last of the rule's: a window failing only it
        // passes every other
        let others = w.steady.steady || w.steady.reason.contains("effective samples");
        for (m, t, stop) in &mut sensitivity {
            if stop.is_none()
                && others
                && w.steady.effective_samples >= *m
                && w.steady.eta_relative_se <= *t
            {
                *stop = at;
            }
        }
        check += AUTO_CHECK_EVERY;
    }
    RunAnalysis {
        model: run.model,
        phi: scene.phi,
        seed: run.seed,
        particles: scene.particles,
        end,
        detected,
        fixed,
        auto,
        sensitivity,
        bins: bins(s, scene),
    }
}

fn bins(s: &TimeSeries, scene: &oddflow_runner::Scene) -> Vec<[f64; 5]> {
    let basis = oddflow_runner::series::basis_of(scene.flow);
    let (eta, lambda) = s.eta_lambda(&basis, scene.rate_sign());
    let strain = s.column("strain").unwrap_or(&[]);
    let z = s.column("z").unwrap_or(&[]);
    let mut acc: BTreeMap<i64, ([f64; 4], usize)> = BTreeMap::new();
    for i in 0..strain.len() {
        let k = (strain[i] / BIN).floor() as i64;
        let (fd, _) = oddflow_runner::series::fabric_part(s.fabric(i), &basis, scene.rate_sign());
        let e = acc.entry(k).or_insert(([0.0; 4], 0));
        for (slot, v) in e.0.iter_mut().zip([z[i], eta[i], lambda[i] / eta[i], fd]) {
            *slot += v;
        }
        e.1 += 1;
    }
    acc.into_iter()
        .filter(|(_, (_, n))| *n > 0)
        .map(|(k, (sum, n))| {
            let m = |j: usize| sum[j] / n as f64;
            [(k as f64 + 0.5) * BIN, m(0), m(1), m(2), m(3)]
        })
        .collect()
}

pub(crate) fn mean_se(v: &[f64]) -> (f64, Option<f64>) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (m, None);
    }
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, Some((var / n).sqrt()))
}

pub(crate) type Key = (usize, Model, i64);

pub(crate) fn key(a: &RunAnalysis) -> Key {
    (a.particles, a.model, (a.phi * 1000.0).round() as i64)
}

pub(crate) fn group(runs: &[RunAnalysis]) -> BTreeMap<Key, Vec<&RunAnalysis>> {
    let mut g: BTreeMap<Key, Vec<&RunAnalysis>> = BTreeMap::new();
    for r in runs {
        g.entry(key(r)).or_default().push(r);
    }
    g
}

/// Reads every campaign of the database with stored series and writes
/// `OUT/steady_state/tables.md` and the figures beside it; returns the files written.
pub fn generate(db: &Path, out: &Path) -> Result<Vec<PathBuf>, ReportError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(ReportError::io(db))?;
    let (runs, sample_every) = runtime
        .block_on(async {
            let d = Database::open(db).await?;
            let mut runs = Vec::new();
            for c in d.campaigns().await? {
                runs.extend(d.stored_runs(&c.name).await?);
            }
            d.close().await;
            Ok::<_, ReportError>(runs)
        })
        .map(|runs| {
            let every = runs.first().map_or(0.01, |r| r.scene.numerics.sample_every);
            (runs, every)
        })?;
    drop(runtime);
    let analyses: Vec<RunAnalysis> = {
        use rayon::prelude::*;
        runs.par_iter().map(analyse).collect()
    };
    let dir = out.join("steady_state");
    std::fs::create_dir_all(&dir).map_err(ReportError::io(&dir))?;
    let mut sizes: Vec<usize> = analyses.iter().map(|a| a.particles).collect();
    sizes.sort_unstable();
    sizes.dedup();
    let mut files = Vec::new();
    let mut page = format!(
        "# Steady state: the tables (generated)\n\n\
         Made by `oddflow report --steady --db {}` from the time series stored with each job \
         ({} runs); nothing was re-run. Figures: {}.\n\n",
        crate::db::shown_db(db),
        analyses.len(),
        sizes
            .iter()
            .map(|n| format!("N = {n}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for n in &sizes {
        for f in figures(&analyses, *n) {
            if f.has_data() {
                let w = plot::save(&f, &dir, &f.name)?;
                let _ = writeln!(page, "![{}]({}.png)\n\n{}\n", f.title, f.name, f.caption);
                files.push(w.png);
            }
        }
    }
    page.push_str(&tables(&analyses, sample_every));
    let path = dir.join("tables.md");
    std::fs::write(&path, page).map_err(ReportError::io(&path))?;
    files.insert(0, path);
    Ok(files)
}
