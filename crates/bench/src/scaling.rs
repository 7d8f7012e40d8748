//! Section `scaling`: time per strain against N for smooth and gear particles, each run
//! in its own process over the same strain window after the start-up transient; log–log
//! slopes, peak memory, factorisation flops and the time per phase of one size.

use crate::figure::{log_log_panel, series, write};
use crate::stats::log_log_fit;
use crate::subprocess::ChildRun;
use crate::table_csv::push_row;
use crate::{BenchArgs, Section};
use oddflow_report::model_style;
use oddflow_runner::{Model, NUMERICS_REVISION, Profile};
use std::fmt::Write as _;

/// The particle numbers: `--sizes`, or the mode's default.
fn sizes(args: &BenchArgs) -> anyhow::Result<Vec<usize>> {
    let sizes: Vec<usize> = if !args.sizes.is_empty() {
        args.sizes.clone()
    } else if args.quick {
        vec![250, 500, 1000, 2000]
    } else {
        vec![250, 500, 1000, 2000, 3000, 4000, 10000, 30000]
    };
    if let Some(bad) = sizes.iter().find(|&&n| !(60..=100_000).contains(&n)) {
        anyhow::bail!("sizes: {bad} is out of range; allowed: 60 ..= 100000");
    }
    Ok(sizes)
}

/// The same run `repeat` times: identical trajectories (checked by their step counts), so
/// only the machine's noise differs. The fastest one's profile and memory, and the
/// slowest over the fastest time.
fn fastest(run: ChildRun, repeat: usize) -> anyhow::Result<(Profile, f64, f64)> {
    let mut runs = Vec::new();
    for _ in 0..repeat {
        runs.push(run.run()?);
    }
    anyhow::ensure!(
        runs.iter()
            .all(|r| r.0.window_steps == runs[0].0.window_steps),
        "scaling N = {}: repeats of one run took different numbers of steps ({:?})",
        run.n,
        runs.iter().map(|r| r.0.window_steps).collect::<Vec<_>>()
    );
    runs.sort_by(|a, b| a.0.window_time().total_cmp(&b.0.window_time()));
    let spread = runs[runs.len() - 1].0.window_time() / runs[0].0.window_time();
    let (profile, mib) = runs.swap_remove(0);
    Ok((profile, mib, spread))
}

/// The tables being written.
#[derive(Default)]
struct Tables {
    md: String,
    csv: String,
    breakdown: String,
}

/// One model at every size: its rows, its slope rows, and its (N, s per strain) points.
fn model_rows(
    model: Model,
    sizes: &[usize],
    (from, strain, repeat): (f64, f64, usize),
    t: &mut Tables,
) -> anyhow::Result<Vec<(f64, f64)>> {
    let (mut points, mut per_step, mut flops) = (Vec::new(), Vec::new(), Vec::new());
    for &n in sizes {
        let run = ChildRun {
            model,
            n,
            from,
            strain,
            threads: 1,
        };
        let (profile, mib, spread) = fastest(run, repeat)?;
        let wall = profile.window_time();
        let steps = profile.window_steps as f64;
        let window = strain - profile.window_from;
        let (sps, sec) = (steps / window, wall / window);
        // flops of the last pattern's factorisation, against the mean time of one
        let mflop = 1e-6 * profile.factor_flops;
        let gflops = 1e-3 * mflop * profile.factorisations as f64 / profile.factorisation;
        let ms = 1e3 * wall / steps;
        writeln!(
            t.md,
            "| {model} | {n} | {sps:.0} | {sec:.3} | {ms:.3} | {spread:.2} | {mib:.0} | {mflop:.1} | {gflops:.2} |"
        )?;
        push_row(
            &mut t.csv,
            [
                model.to_string(),
                n.to_string(),
                format!("{sps:.1}"),
                format!("{sec:.5}"),
                format!("{:.5}", 1e3 * wall / steps),
                format!("{spread:.4}"),
                format!("{mib:.1}"),
                format!("{mflop:.3}"),
                format!("{gflops:.3}"),
            ],
        )?;
        points.push((n as f64, sec));
        per_step.push((n as f64, wall / steps));
        flops.push((n as f64, profile.factor_flops));
        if model == Model::Smooth
            && (n == 3000 || (t.breakdown.is_empty() && n == *sizes.last().unwrap_or(&0)))
        {
            t.breakdown = phase_table(n, &profile, profile.window_seconds);
        }
    }
    slope_rows(model, &points, &per_step, &flops, &mut t.md)?;
    Ok(points)
}

/// The log–log slopes of one model: time per strain (all sizes, and N ≤ 10000 when that
/// drops sizes), ms per step and flop per factorisation.
fn slope_rows(
    model: Model,
    points: &[(f64, f64)],
    per_step: &[(f64, f64)],
    flops: &[(f64, f64)],
    md: &mut String,
) -> anyhow::Result<()> {
    let (slope, se) = log_log_fit(points);
    writeln!(
        md,
        "| {model} | log–log slope ± standard error | {slope:.2} ± {se:.2} | | | | | | |"
    )?;
    let upto: Vec<(f64, f64)> = points.iter().filter(|p| p.0 <= 10_000.0).cloned().collect();
    if upto.len() >= 3 && upto.len() < points.len() {
        let (s, e) = log_log_fit(&upto);
        writeln!(
            md,
            "| {model} | slope for N ≤ 10000 | {s:.2} ± {e:.2} | | | | | | |"
        )?;
    }
    let ((ps, pe), (fs, fe)) = (log_log_fit(per_step), log_log_fit(flops));
    writeln!(
        md,
        "| {model} | slopes of ms per step and of flop per factorisation | | | {ps:.2} ± {pe:.2} | | | {fs:.2} ± {fe:.2} | |"
    )?;
    Ok(())
}

/// Runs the section: scaling.csv, the figure scaling.svg/png and the Markdown tables.
pub(crate) fn section(args: &BenchArgs) -> anyhow::Result<String> {
    let sizes = sizes(args)?;
    let repeat = args.repeat.unwrap_or(if args.quick { 1 } else { 3 });
    anyhow::ensure!(
        (1..=20).contains(&repeat),
        "repeat: {repeat} is out of range; allowed: 1 ..= 20"
    );
    // Every size is timed over the same strain window, after the start-up transient.
    let (from, strain) = if args.quick { (0.1, 0.3) } else { (0.5, 1.5) };
    let mut t = Tables {
        md: format!(
            "## Scaling with N (shear, φ = 0.70, the default numerics (revision {NUMERICS_REVISION}), timed over strain {from} … {strain})\n\n\
             | model | N | steps per strain | s per strain | ms per step | slowest / fastest repeat | peak memory (MiB) | Mflop per factorisation | GFLOP/s in factorisation |\n\
             |---|---|---|---|---|---|---|---|---|\n"
        ),
        csv: String::from(
            "model,particles,steps_per_strain,seconds_per_strain,ms_per_step,repeat_spread,peak_rss_mib,factor_mflop,factor_gflops\n",
        ),
        breakdown: String::new(),
    };
    let mut plotted = Vec::new();
    for model in [Model::Smooth, Model::Gear] {
        let points = model_rows(model, &sizes, (from, strain, repeat), &mut t)?;
        let label = format!("{model} (slope {:.2})", log_log_fit(&points).0);
        plotted.push(series(label, model_style(model), &points));
    }
    std::fs::write(Section::Scaling.file(&args.out, ".csv"), t.csv)?;
    let panel = log_log_panel("time per strain against N", "N", "s per strain", plotted);
    write(
        &args.out,
        Section::Scaling.name(),
        "Scaling with N",
        vec![panel],
    )?;
    t.md.push('\n');
    t.md.push_str(&t.breakdown);
    Ok(t.md)
}

/// The time per phase of one run, with its share of the window's wall time.
fn phase_table(n: usize, p: &Profile, wall: f64) -> String {
    let rows = [
        ("neighbour search", p.neighbour),
        ("symbolic analysis", p.symbolic),
        ("assembly", p.assembly),
        ("numeric factorisation", p.factorisation),
        ("triangular solves", p.solve),
        ("contact update and motion", p.contact_update),
        ("stress (at samples)", p.stress),
    ];
    let mut s = format!(
        "### Time per phase, smooth, N = {n} ({} factorisations, {} symbolic analyses)\n\n| phase | s | share |\n|---|---|---|\n",
        p.factorisations, p.analyses
    );
    let accounted: f64 = rows.iter().map(|r| r.1).sum();
    for (name, t) in rows {
        s.push_str(&format!(
            "| {name} | {t:.3} | {:.1} % |\n",
            100.0 * t / wall
        ));
    }
    s.push_str(&format!(
        "| other | {:.3} | {:.1} % |\n",
        wall - accounted,
        100.0 * (wall - accounted) / wall
    ));
    s
}
