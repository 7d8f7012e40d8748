//! The steady-state tables: each run, each state point, and the automatic length replayed.

use std::fmt::Write as _;

use oddflow_runner::series::{AUTO_CHECK_EVERY, AUTO_FIRST_CHECK};

use super::{FIXED_WINDOW, RunAnalysis, TARGETS, group, mean_se};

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
            let (fe, fz) = r.fixed.as_ref().map_or((None, None), |f| {
                (Some(f.estimates[0]), Some(f.estimates[7]))
            });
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
    s.push_str(&per_point(runs));
    s.push_str(&automatic(runs));
    s
}

/// Means over seeds per state point, steady against fixed.
fn per_point(runs: &[RunAnalysis]) -> String {
    let mut s = String::new();
    let groups = group(runs);
    let _ = writeln!(
        s,
        "\n## Per state point: means over seeds\n\n\
         Steady: the mean over seeds of each run's steady-window mean, ± the seed scatter; \
         fixed: the same of the {}–{} window. Runs that are not steady are left out of the steady column \
         (their number is shown).\n",
        FIXED_WINDOW.0, FIXED_WINDOW.1
    );
    s.push_str("| N | model | φ | seeds (steady) | start: min–max | η steady | η 3–15 | (fixed − steady)/steady | Z steady | Z 3–15 | (fixed − steady)/steady | λ/η steady | λ/η 3–15 |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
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
        let ls = pick(&steady, &|r| Some(r.detected.estimates[2].mean));
        let lf = pick(&all, &|r| r.fixed.as_ref().map(|f| f.estimates[2].mean));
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
            "| {} | {} | {:.2} | {} ({}) | {lo:.1}–{hi:.1} | {} | {} | {} | {} | {} | {} | {} | {} |",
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
            rel(zf, zs),
            show(ls),
            show(lf)
        );
    }
    s
}

/// The automatic length replayed on each run's series.
fn automatic(runs: &[RunAnalysis]) -> String {
    let mut s = String::new();
    let groups = group(runs);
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
        let _ = write!(
            s,
            " stop ({t}) | cost / strain 15 ({t}) | (η_auto − η_steady)/σ_auto ({t}) |"
        );
    }
    s.push('\n');
    s.push_str("|---|---|---|---|");
    for _ in TARGETS {
        s.push_str("---|---|---|");
    }
    s.push('\n');
    for rs in groups.values() {
        for r in rs {
            let _ = write!(
                s,
                "| {} | {} | {:.2} | {} |",
                r.particles, r.model, r.phi, r.seed
            );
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
        let spent: f64 = runs.iter().map(|r| r.auto[k].map_or(r.end, |a| a.0)).sum();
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
