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

use crate::db::StoredRun;
use crate::plot::{self, Figure, Marker, Panel, Point, Series, SeriesStyle};
use crate::{Database, ReportError, model_style};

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
    let fixed = (end >= FIXED_WINDOW.1 - 1e-6).then(|| {
        prefix_to(s, FIXED_WINDOW.1).scene_summary(scene, Window::From(FIXED_WINDOW.0))
    });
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
    let f = |name| s.column(name).unwrap_or(&[]);
    let (fxx, fxy, fyy) = (f("fabric_xx"), f("fabric_xy"), f("fabric_yy"));
    let mut acc: BTreeMap<i64, ([f64; 4], usize)> = BTreeMap::new();
    for i in 0..strain.len() {
        let k = (strain[i] / BIN).floor() as i64;
        let fab = oddflow_geometry::Sym2::new(fxx[i], fxy[i], fyy[i]);
        let fd = 2.0 * oddflow_rheology::Rheology::of(fab, &basis, scene.rate_sign().signum()).eta;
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

fn mean_se(v: &[f64]) -> (f64, Option<f64>) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (m, None);
    }
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, Some((var / n).sqrt()))
}

type Key = (usize, Model, i64);

fn key(a: &RunAnalysis) -> Key {
    (a.particles, a.model, (a.phi * 1000.0).round() as i64)
}

fn group(runs: &[RunAnalysis]) -> BTreeMap<Key, Vec<&RunAnalysis>> {
    let mut g: BTreeMap<Key, Vec<&RunAnalysis>> = BTreeMap::new();
    for r in runs {
        g.entry(key(r)).or_default().push(r);
    }
    g
}

const OBS: [(&str, &str, usize); 4] = [
    ("z", "Z", 1),
    ("eta", "η/η0", 2),
    ("lambda_over_eta", "λ/η", 3),
    ("fabric_d", "F:D̂ (contact fabric)", 4),
];

/// The figures of one N: one per observable, a panel per φ, a line per model (bin means
/// averaged over seeds) and a star at each model's median detected start.
pub fn figures(runs: &[RunAnalysis], particles: usize) -> Vec<Figure> {
    let groups = group(runs);
    let mut phis: Vec<i64> = groups
        .keys()
        .filter(|k| k.0 == particles)
        .map(|k| k.2)
        .collect();
    phis.sort_unstable();
    phis.dedup();
    OBS.iter()
        .map(|&(name, label, col)| {
            let panels = phis
                .iter()
                .map(|&p| {
                    let mut series = Vec::new();
                    for model in Model::ALL {
                        let Some(rs) = groups.get(&(particles, model, p)) else {
                            continue;
                        };
                        let len = rs.iter().map(|r| r.bins.len()).min().unwrap_or(0);
                        let points: Vec<Point> = (0..len)
                            .map(|b| {
                                let v: Vec<f64> = rs.iter().map(|r| r.bins[b][col]).collect();
                                let (y, se) = mean_se(&v);
                                Point {
                                    x: rs[0].bins[b][0],
                                    y,
                                    se,
                                }
                            })
                            .collect();
                        let mut starts: Vec<f64> =
                            rs.iter().map(|r| r.detected.steady.from_strain).collect();
                        starts.sort_by(f64::total_cmp);
                        let start = starts[starts.len() / 2];
                        let (lo, hi) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| {
                            (a.min(q.y), b.max(q.y))
                        });
                        let style = model_style(model);
                        series.push(Series {
                            label: model.to_string(),
                            style,
                            points,
                        });
                        if lo.is_finite() {
                            // a vertical line at the median detected start
                            series.push(Series {
                                label: format!("{model}: detected start (median)"),
                                style: SeriesStyle {
                                    color: style.color,
                                    marker: Marker::Star,
                                },
                                points: vec![
                                    Point { x: start, y: lo, se: None },
                                    Point { x: start, y: hi, se: None },
                                ],
                            });
                        }
                    }
                    Panel {
                        title: format!("φ = {:.2}", p as f64 / 1000.0),
                        x_label: "strain".into(),
                        y_label: label.into(),
                        log_x: false,
                        log_y: false,
                        series,
                    }
                })
                .collect();
            Figure {
                name: format!("steady_{name}_n{particles}"),
                title: format!("{label} against strain, shear, N = {particles}"),
                caption: format!(
                    "{label} in bins of {BIN} strain, mean over seeds (bars: seed scatter), with each model's median detected start (vertical line between stars)"
                ),
                panels,
            }
        })
        .collect()
}

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "–".into(), |x| format!("{x:.digits$}"))
}

/// The tables, as Markdown.
pub fn tables(runs: &[RunAnalysis], sample_every: f64) -> String {
    let mut s = String::new();
    let groups = group(runs);
    let _ = writeln!(
        s,
        "## Each run: detected start, checks, and the fixed window {}–{}\n",
        FIXED_WINDOW.0, FIXED_WINDOW.1
    );
    let _ = writeln!(
        s,
        "g is the largest statistical inefficiency of η, λ and Z on the window, in strain; \
         η and Z are the window means ± their errors √(s²g/n); Δ is (fixed − steady) in units of \
         the two errors combined.\n"
    );
    s.push_str("| N | model | φ | seed | end | start | steady | g (strain) | n_eff | η steady | η 3–15 | Δη/σ | Z steady | Z 3–15 | ΔZ/σ | reason |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for rs in groups.values() {
        for r in rs {
            let st = &r.detected.steady;
            let e = r.detected.estimates[0];
            let z = r.detected.estimates[7];
            let (fe, fz) = r
                .fixed
                .as_ref()
                .map_or((None, None), |f| (Some(f.estimates[0]), Some(f.estimates[7])));
            let delta = |a: oddflow_rheology::Estimate, b: Option<oddflow_rheology::Estimate>| {
                b.map(|b| (b.mean - a.mean) / (a.se * a.se + b.se * b.se).sqrt())
            };
            let _ = writeln!(
                s,
                "| {} | {} | {:.2} | {} | {:.0} | {:.1} | {} | {:.2} | {:.0} | {:.3} ± {:.3} | {} | {} | {:.3} ± {:.3} | {} | {} | {} |",
                r.particles,
                r.model,
                r.phi,
                r.seed,
                r.end,
                st.from_strain,
                if st.steady { "yes" } else { "**no**" },
                st.statistical_inefficiency * sample_every,
                st.effective_samples,
                e.mean,
                e.se,
                fe.map_or_else(|| "–".into(), |f| format!("{:.3} ± {:.3}", f.mean, f.se)),
                fmt_opt(delta(e, fe), 1),
                z.mean,
                z.se,
                fz.map_or_else(|| "–".into(), |f| format!("{:.3} ± {:.3}", f.mean, f.se)),
                fmt_opt(delta(z, fz), 1),
                st.reason
            );
        }
    }
    let _ = writeln!(
        s,
        "\n## Per state point: means over seeds\n\n\
         Steady: the mean over seeds of each run's steady-window mean, ± the seed scatter; \
         fixed: the same of the {}–{} window. Runs that are not steady are left out of the steady column \
         (their number is shown).\n",
        FIXED_WINDOW.0, FIXED_WINDOW.1
    );
    s.push_str("| N | model | φ | seeds (steady) | start: min–max | η steady | η 3–15 | (fixed − steady)/steady | Z steady | Z 3–15 | (fixed − steady)/steady |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (k, rs) in &groups {
        let steady: Vec<&&RunAnalysis> = rs.iter().filter(|r| r.detected.steady.steady).collect();
        let pick = |v: &[&&RunAnalysis], f: &dyn Fn(&RunAnalysis) -> Option<f64>| {
            let x: Vec<f64> = v.iter().filter_map(|r| f(r)).collect();
            (!x.is_empty()).then(|| mean_se(&x))
        };
        let all: Vec<&&RunAnalysis> = rs.iter().collect();
        let es = pick(&steady, &|r| Some(r.detected.estimates[0].mean));
        let ef = pick(&all, &|r| r.fixed.as_ref().map(|f| f.estimates[0].mean));
        let zs = pick(&steady, &|r| Some(r.detected.estimates[7].mean));
        let zf = pick(&all, &|r| r.fixed.as_ref().map(|f| f.estimates[7].mean));
        let starts: Vec<f64> = rs.iter().map(|r| r.detected.steady.from_strain).collect();
        let lo = starts.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = starts.iter().copied().fold(0.0, f64::max);
        let show = |v: Option<(f64, Option<f64>)>| {
            v.map_or_else(
                || "–".into(),
                |(m, se)| format!("{m:.3} ± {}", fmt_opt(se, 3)),
            )
        };
        let rel = |f: Option<(f64, Option<f64>)>, st: Option<(f64, Option<f64>)>| match (f, st) {
            (Some((f, _)), Some((st, _))) => format!("{:+.1} %", 100.0 * (f - st) / st),
            _ => "–".into(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {:.2} | {} ({}) | {lo:.1}–{hi:.1} | {} | {} | {} | {} | {} | {} |",
            k.0,
            k.1,
            k.2 as f64 / 1000.0,
            rs.len(),
            steady.len(),
            show(es),
            show(ef),
            rel(ef, es),
            show(zs),
            show(zf),
            rel(zf, zs)
        );
    }
    let _ = writeln!(
        s,
        "\n## Automatic length, replayed\n\n\
         The rule of `strain = \"auto\"` (docs/physics.md §5.2) applied to each stored series' prefix at strain \
         {AUTO_FIRST_CHECK} and every {AUTO_CHECK_EVERY} after: the strain it stops at, against the fixed strain {}, \
         and its η against the steady η of the whole run, in units of the error the stop claims (σ_auto) \
         (–: the target was not met by the end of the series).\n",
        FIXED_WINDOW.1
    );
    s.push_str("| N | model | φ | seed |");
    for t in TARGETS {
        let _ = write!(s, " stop ({t}) | cost / strain 15 ({t}) | (η_auto − η_steady)/σ_auto ({t}) |");
    }
    s.push('\n');
    s.push_str("|---|---|---|---|");
    for _ in TARGETS {
        s.push_str("---|---|---|");
    }
    s.push('\n');
    for rs in groups.values() {
        for r in rs {
            let _ = write!(s, "| {} | {} | {:.2} | {} |", r.particles, r.model, r.phi, r.seed);
            let e = r.detected.estimates[0];
            for a in &r.auto {
                match a {
                    Some((stop, eta, se)) => {
                        let _ = write!(
                            s,
                            " {stop:.0} | {:.2} | {:+.1} |",
                            stop / FIXED_WINDOW.1,
                            (eta - e.mean) / se
                        );
                    }
                    None => s.push_str(" – | – | – |"),
                }
            }
            s.push('\n');
        }
    }
    let _ = writeln!(s, "\n{}", auto_totals(runs));
    s.push_str(&sensitivity_table(runs));
    s
}

/// The replayed rule under other fewest-effective-sample bounds: how often it stops, what
/// it spends, and how often its η lies within 2σ of the whole run's steady η.
fn sensitivity_table(runs: &[RunAnalysis]) -> String {
    let mut s = String::from(
        "\n### The bound on effective samples\n\n\
         The same replay with the window's fewest effective samples set to other values (the rule's own is \
         marked). A stop whose η is more than 2σ_auto (its own claimed error) from the whole run's steady η claims a precision it does not have: it stopped inside the transient.\n\n\
         | fewest effective samples | target | runs stopped | strain spent / strain 15 | stops within 2σ | worst (η_auto − η_steady)/σ_auto |\n\
         |---|---|---|---|---|---|\n",
    );
    let Some(first) = runs.first() else {
        return s;
    };
    for (k, (m, t, _)) in first.sensitivity.iter().enumerate() {
        let mut met = 0;
        let mut within = 0;
        let mut spent = 0.0;
        let mut worst: f64 = 0.0;
        for r in runs {
            let e = r.detected.estimates[0];
            match r.sensitivity[k].2 {
                Some((stop, eta, se)) => {
                    met += 1;
                    spent += stop;
                    let d = (eta - e.mean) / se;
                    if d.abs() <= 2.0 {
                        within += 1;
                    }
                    if d.abs() > worst.abs() {
                        worst = d;
                    }
                }
                None => spent += r.end,
            }
        }
        let own = if (*m - oddflow_runner::series::AUTO_MIN_EFFECTIVE_SAMPLES).abs() < 1e-9 {
            " (the rule's)"
        } else {
            ""
        };
        let _ = writeln!(
            s,
            "| {m}{own} | {t} | {met} of {} | {:.2} | {within} of {met} | {worst:+.1} |",
            runs.len(),
            spent / (FIXED_WINDOW.1 * runs.len() as f64)
        );
    }
    s
}

/// Totals of the replayed automatic length: strain spent against strain 15 per run, and
/// how often the stop's η lies within 2σ of the whole run's.
fn auto_totals(runs: &[RunAnalysis]) -> String {
    let mut s = String::new();
    for (k, t) in TARGETS.iter().enumerate() {
        let met: Vec<&RunAnalysis> = runs.iter().filter(|r| r.auto[k].is_some()).collect();
        let spent: f64 = runs
            .iter()
            .map(|r| r.auto[k].map_or(r.end, |a| a.0))
            .sum();
        let within = met
            .iter()
            .filter(|r| {
                let (_, eta, se) = r.auto[k].unwrap_or_default();
                let e = r.detected.estimates[0];
                ((eta - e.mean) / se).abs() <= 2.0
            })
            .count();
        let _ = writeln!(
            s,
            "- target {t}: met by {} of {} runs; strain spent {:.0} in all (those not met counted to their end), {:.2} × the {} of fixed strain {}; the stop's η within 2σ_auto of the whole run's in {within} of {}.",
            met.len(),
            runs.len(),
            spent,
            spent / (FIXED_WINDOW.1 * runs.len() as f64),
            runs.len() as f64 * FIXED_WINDOW.1,
            FIXED_WINDOW.1,
            met.len()
        );
    }
    s
}

/// Reads every campaign of the database with stored series and writes
/// `OUT/steady_state/tables.md` and the figures beside it; returns the files written.
pub fn generate(db: &Path, out: &Path) -> Result<Vec<PathBuf>, ReportError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(ReportError::io(db))?;
    let (runs, sample_every) = runtime.block_on(async {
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
