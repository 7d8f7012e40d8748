//! `oddflow bench`: run time against error, scaling with N, the saving of each skipped
//! piece of work, and the comparison with the reference code's figures. Prints tables and
//! writes CSV, Markdown and SVG under the output directory (default target/bench).
//! Timings live here, never in pass/fail tests; speeds are compared as ratios measured in
//! the same run.

use crate::svg::{Series, log_log_plot};
use anyhow::Context;
use clap::Args;
use oddflow_runner::{
    BenchFlags, Events, Flow, Integrator, Model, Profile, RunOptions, RunResult, Scene,
    run_profiled,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Flags of `oddflow bench`.
#[derive(Args, Debug)]
pub(crate) struct BenchArgs {
    /// Smaller systems, fewer settings and shorter runs (minutes instead of an hour).
    #[arg(long)]
    quick: bool,
    /// Output directory.
    #[arg(long, default_value = "target/bench")]
    out: PathBuf,
    /// Sections to run (comma separated): front, scaling, skips, reference, stability,
    /// long (the long runs of the stability section alone), seeds (five seeds at the
    /// campaign default against five at the front's reference setting), threads (one run
    /// on 1 and 2 threads: speed-up, efficiency, serial fraction and Amdahl's bound),
    /// claims (job claims per second of the store given by --db).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "reference,skips,scaling,stability,front"
    )]
    sections: Vec<String>,
    /// Particle numbers of the scaling section (comma separated; default by mode).
    #[arg(long, value_delimiter = ',')]
    sizes: Vec<usize>,
    /// Times each scaling run is repeated; the fastest repeat is reported, with the
    /// spread (default: 3 full, 1 quick).
    #[arg(long)]
    repeat: Option<usize>,
    /// Restrict the cost–error front to these scenes (comma separated, as
    /// model-flow-φ, e.g. smooth-shear-0.7); default: every scene of the mode.
    #[arg(long, value_delimiter = ',')]
    scenes: Vec<String>,
    /// Strain of each cost–error run (default: 10 full, 6 quick).
    #[arg(long)]
    front_strain: Option<f64>,
    /// Step sizes d_max of the cost–error front (comma separated; default by mode).
    #[arg(long, value_delimiter = ',')]
    d_values: Vec<f64>,
    /// Database of the `claims` section: a postgres:// URL or a SQLite path (default: a
    /// fresh SQLite file in the output directory). Its campaigns are named bench-claims-*.
    #[arg(long)]
    db: Option<String>,
    /// Build the front's tables from these logged runs (front_runs.csv files of earlier
    /// benches, comma separated) instead of running it.
    #[arg(long, value_delimiter = ',')]
    front_runs: Vec<PathBuf>,
}

/// Reference code on this machine (its best single-core build, explicit Euler,
/// d_max = 2e-3, φ = 0.70, shear): (scene, N, steps per strain, CPU s per strain).
const REFERENCE: [(&str, Model, usize, f64, f64); 3] = [
    ("smooth, N = 500", Model::Smooth, 500, 1928.0, 9.9),
    ("gear, N = 500", Model::Gear, 500, 4800.0, 24.0),
    ("smooth, N = 3000", Model::Smooth, 3000, 2399.0, 113.6),
];

struct Timed {
    result: RunResult,
    profile: Profile,
    series: Vec<(f64, f64)>,
}

impl Timed {
    /// CPU seconds of the time loop (packing excluded) per unit strain; wall seconds where
    /// the platform reports no CPU time.
    fn seconds_per_strain(&self) -> f64 {
        self.profile.window_time() / self.result.strain
    }
    fn steps_per_strain(&self) -> f64 {
        self.result.steps as f64 / self.result.strain
    }
}

fn timed(scene: &Scene, flags: BenchFlags, dir: &Path) -> anyhow::Result<Timed> {
    let _ = std::fs::remove_dir_all(dir);
    let opts = RunOptions {
        out_dir: Some(dir.to_path_buf()),
        ..Default::default()
    };
    let (result, profile) =
        run_profiled(scene, &opts, flags).with_context(|| format!("bench scene {scene:?}"))?;
    let csv = std::fs::read_to_string(dir.join("timeseries.csv"))?;
    let series = csv
        .lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Some((f.first()?.parse().ok()?, f.get(5)?.parse().ok()?))
        })
        .collect();
    Ok(Timed {
        result,
        profile,
        series,
    })
}

fn scene(model: Model, flow: Flow, phi: f64, n: usize, strain: f64) -> Scene {
    let mut s = Scene::new(model, flow, phi, 1, 1, n, strain);
    s.average_from = strain.min(2.0);
    s
}

/// Runs `oddflow bench`.
pub(crate) fn main(args: BenchArgs) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.out)?;
    let mut md = format!(
        "# oddflow benchmarks ({})\n\n",
        if args.quick { "quick" } else { "full" }
    );
    for section in &args.sections {
        let text = match section.as_str() {
            "reference" => reference(&args)?,
            "skips" => skips(&args)?,
            "scaling" => scaling(&args)?,
            "seeds" => seeds(&args)?,
            "threads" => threads(&args)?,
            "claims" => crate::claims_bench::section(args.db.as_deref(), &args.out, args.quick)?,
            "front" => front(&args)?,
            "stability" => crate::stability::section(args.quick, &args.out)?,
            "long" => format!(
                "## Long runs (ratchet I, φ = 0.6, N = 100)\n\n| case | outcome |\n|---|---|\n{}",
                crate::stability::long_section(args.quick, &args.out)?
            ),
            other => anyhow::bail!(
                "sections: unknown value {other:?}; allowed: front, scaling, skips, reference, stability, long, seeds, threads, claims"
            ),
        };
        println!("{text}");
        md.push_str(&text);
        md.push('\n');
        std::fs::write(args.out.join("bench.md"), &md)?;
    }
    println!("wrote {}", args.out.join("bench.md").display());
    Ok(())
}

fn reference(args: &BenchArgs) -> anyhow::Result<String> {
    let mut out = String::from(
        "## Against the reference code (shear, φ = 0.70, explicit Euler, d_max = 2e-3)\n\n",
    );
    out.push_str("| scene | steps per strain | CPU s per strain | ms per step | reference CPU s per strain | speed-up |\n|---|---|---|---|---|---|\n");
    let mut csv = String::from(
        "scene,particles,steps_per_strain,seconds_per_strain,ms_per_step,reference_seconds_per_strain,speedup\n",
    );
    for (name, model, n, _ref_steps, ref_cpu) in REFERENCE {
        let strain = if args.quick {
            0.3
        } else if n > 1000 {
            1.0
        } else {
            3.0
        };
        let t = timed(
            &scene(model, Flow::Shear, 0.7, n, strain),
            BenchFlags::default(),
            &args.out.join("runs/reference"),
        )?;
        let (sps, sec) = (t.steps_per_strain(), t.seconds_per_strain());
        writeln!(
            out,
            "| {name} | {sps:.0} | {sec:.2} | {:.2} | {ref_cpu} | {:.1}× |",
            1e3 * sec / sps,
            ref_cpu / sec
        )?;
        writeln!(
            csv,
            "{name},{n},{sps:.1},{sec:.4},{:.4},{ref_cpu},{:.2}",
            1e3 * sec / sps,
            ref_cpu / sec
        )?;
    }
    std::fs::write(args.out.join("reference.csv"), csv)?;
    out.push_str(
        "\nCPU seconds are the CPU time of the single simulation thread over the time loop (packing excluded), read from the Linux scheduler statistics.\n",
    );
    Ok(out)
}

fn skips(args: &BenchArgs) -> anyhow::Result<String> {
    let n = if args.quick { 500 } else { 1000 };
    let strain = if args.quick { 0.3 } else { 1.0 };
    let mut out = format!("## Work a scene skips (shear, φ = 0.70, N = {n}, strain {strain})\n\n");
    out.push_str("| saving | scene | time per strain with (s) | without (s) | ratio |\n|---|---|---|---|---|\n");
    let mut csv = String::from("saving,model,seconds_with,seconds_without,ratio\n");
    let base_smooth = scene(Model::Smooth, Flow::Shear, 0.7, n, strain);
    let every_step = {
        let mut s = base_smooth.clone();
        s.numerics.sample_every = 1e-9;
        s
    };
    let cases: Vec<(&str, Scene, BenchFlags, Scene, BenchFlags)> = vec![
        (
            "no tangential state for smooth particles",
            base_smooth.clone(),
            BenchFlags::default(),
            base_smooth.clone(),
            BenchFlags {
                tangential_for_smooth: true,
                ..Default::default()
            },
        ),
        (
            "stress only at samples (every 0.01 strain)",
            base_smooth.clone(),
            BenchFlags::default(),
            every_step,
            BenchFlags::default(),
        ),
        (
            "symbolic analysis only when the pattern changes",
            base_smooth.clone(),
            BenchFlags::default(),
            base_smooth.clone(),
            BenchFlags {
                analyse_every_step: true,
                ..Default::default()
            },
        ),
    ];
    let dir = args.out.join("runs/skips");
    for (name, a, fa, b, fb) in cases {
        let ta = timed(&a, fa, &dir)?;
        let tb = timed(&b, fb, &dir)?;
        let (sa, sb) = (ta.seconds_per_strain(), tb.seconds_per_strain());
        writeln!(
            out,
            "| {name} | {} | {sa:.3} | {sb:.3} | {:.2}× |",
            a.model,
            sb / sa
        )?;
        writeln!(csv, "{name},{},{sa:.5},{sb:.5},{:.3}", a.model, sb / sa)?;
    }
    out.push_str("\nRotational unknowns do not decouple for any model here: the lubrication Y^B terms couple spin and translation even for smooth particles, so all three unknowns per particle are kept (the reference code keeps six).\n");
    std::fs::write(args.out.join("skips.csv"), csv)?;
    Ok(out)
}

fn scaling(args: &BenchArgs) -> anyhow::Result<String> {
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
    // Every size is timed over the same strain window, after the start-up transient.
    let (from, strain) = if args.quick { (0.1, 0.3) } else { (0.5, 1.5) };
    let exe = std::env::current_exe()?;
    let mut out = format!(
        "## Scaling with N (shear, φ = 0.70, Euler, d_max = 2e-3, timed over strain {from} … {strain})\n\n"
    );
    out.push_str("| model | N | steps per strain | s per strain | ms per step | slowest / fastest repeat | peak memory (MiB) | Mflop per factorisation | GFLOP/s in factorisation |\n|---|---|---|---|---|---|---|---|---|\n");
    let mut csv = String::from(
        "model,particles,steps_per_strain,seconds_per_strain,ms_per_step,repeat_spread,peak_rss_mib,factor_mflop,factor_gflops\n",
    );
    let mut series = Vec::new();
    let mut breakdown = String::new();
    let repeat = args.repeat.unwrap_or(if args.quick { 1 } else { 3 });
    anyhow::ensure!(
        (1..=20).contains(&repeat),
        "repeat: {repeat} is out of range; allowed: 1 ..= 20"
    );
    for model in [Model::Smooth, Model::Gear] {
        let mut points = Vec::new();
        let (mut per_step, mut flops) = (Vec::new(), Vec::new());
        for &n in &sizes {
            // the same run `repeat` times: identical trajectories (checked by their step
            // counts), so only the machine's noise differs; the fastest one is kept
            let mut runs = Vec::new();
            for _ in 0..repeat {
                runs.push(scaling_run(&exe, model, n, from, strain)?);
            }
            anyhow::ensure!(
                runs.iter()
                    .all(|r| r.0.window_steps == runs[0].0.window_steps),
                "scaling N = {n}: repeats of one run took different numbers of steps ({:?})",
                runs.iter().map(|r| r.0.window_steps).collect::<Vec<_>>()
            );
            runs.sort_by(|a, b| a.0.window_time().total_cmp(&b.0.window_time()));
            let (profile, mib) = runs[0];
            let spread = runs[runs.len() - 1].0.window_time() / profile.window_time();
            let wall = profile.window_time();
            let steps = profile.window_steps as f64;
            let window = strain - profile.window_from;
            let (sps, sec) = (steps / window, wall / window);
            // flops of the last pattern's factorisation, against the mean time of one
            let mflop = 1e-6 * profile.factor_flops;
            let gflops = 1e-3 * mflop * profile.factorisations as f64 / profile.factorisation;
            writeln!(
                out,
                "| {model} | {n} | {sps:.0} | {sec:.3} | {:.3} | {spread:.2} | {mib:.0} | {mflop:.1} | {gflops:.2} |",
                1e3 * wall / steps
            )?;
            writeln!(
                csv,
                "{model},{n},{sps:.1},{sec:.5},{:.5},{spread:.4},{mib:.1},{mflop:.3},{gflops:.3}",
                1e3 * wall / steps
            )?;
            points.push((n as f64, sec));
            per_step.push((n as f64, wall / steps));
            flops.push((n as f64, profile.factor_flops));
            if model == Model::Smooth
                && (n == 3000 || (breakdown.is_empty() && n == *sizes.last().unwrap_or(&0)))
            {
                breakdown = phase_table(n, &profile, profile.window_seconds);
            }
        }
        let (slope, se) = log_log_fit(&points);
        let upto: Vec<(f64, f64)> = points.iter().filter(|p| p.0 <= 10_000.0).cloned().collect();
        writeln!(
            out,
            "| {model} | log–log slope ± standard error | {slope:.2} ± {se:.2} | | | | | | |"
        )?;
        if upto.len() >= 3 && upto.len() < points.len() {
            let (s, e) = log_log_fit(&upto);
            writeln!(
                out,
                "| {model} | slope for N ≤ 10000 | {s:.2} ± {e:.2} | | | | | | |"
            )?;
        }
        let ((ps, pe), (fs, fe)) = (log_log_fit(&per_step), log_log_fit(&flops));
        writeln!(
            out,
            "| {model} | slopes of ms per step and of flop per factorisation | | | {ps:.2} ± {pe:.2} | | | {fs:.2} ± {fe:.2} | |"
        )?;
        series.push(Series {
            label: format!("{model} (slope {slope:.2})"),
            points,
        });
    }
    std::fs::write(args.out.join("scaling.csv"), csv)?;
    std::fs::write(
        args.out.join("scaling.svg"),
        log_log_plot("time per strain against N", "N", "s per strain", &series),
    )?;
    out.push('\n');
    out.push_str(&breakdown);
    Ok(out)
}

/// One scaling run in its own process (so that its peak memory is its own): the profile of
/// its timed window and its peak resident memory in MiB.
fn scaling_run(
    exe: &std::path::Path,
    model: Model,
    n: usize,
    from: f64,
    strain: f64,
) -> anyhow::Result<(Profile, f64)> {
    threaded_run(exe, model, n, from, strain, 1)
}

fn threaded_run(
    exe: &std::path::Path,
    model: Model,
    n: usize,
    from: f64,
    strain: f64,
    threads: usize,
) -> anyhow::Result<(Profile, f64)> {
    let output = std::process::Command::new(exe)
        .args([
            "run",
            "--model",
            model.name(),
            "--flow",
            "shear",
            "--phi",
            "0.7",
            "--rate",
            "+1",
            "--seed",
            "1",
        ])
        .args([
            "--particles",
            &n.to_string(),
            "--strain",
            &strain.to_string(),
            "--time-from",
            &from.to_string(),
            "--threads",
            &threads.to_string(),
            "--json",
            "--profile",
        ])
        .env("ODDFLOW_LOG", "warn")
        .output()?;
    anyhow::ensure!(
        output.status.success(),
        "scaling run N = {n} failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8(output.stdout)?;
    let v: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap_or("{}"))?;
    let profile: Profile = serde_json::from_value(v["profile"].clone())?;
    Ok((profile, v["peak_rss_kib"].as_f64().unwrap_or(0.0) / 1024.0))
}

/// One large run on 1 and 2 threads (smooth, shear, φ = 0.7): wall time per step inside
/// the same strain window, fastest of the repeats, runs alternating so that drift of the
/// machine hits both counts alike. The parallel part is the numeric factorisation (over
/// the elimination tree); everything else runs on one thread, and
/// its share of the one-thread step is the serial fraction s of Amdahl's law,
/// S(p) ≤ 1/(s + (1 − s)/p).
fn threads(args: &BenchArgs) -> anyhow::Result<String> {
    let exe = std::env::current_exe()?;
    let sizes = if !args.sizes.is_empty() {
        args.sizes.clone()
    } else if args.quick {
        vec![1000, 3000]
    } else {
        vec![3000, 10000, 30000]
    };
    let repeat = args.repeat.unwrap_or(if args.quick { 1 } else { 2 });
    let mut md = String::from(
        "## One run on several threads

Smooth particles, shear, φ = 0.7, seed 1; wall seconds per step in the window after the first 0.02 strain (fastest of the repeats, 1- and 2-thread runs alternating). Parallel: the numeric factorisation (independent subtrees of the elimination tree, and the column panels of its widest supernodes). Serial: neighbour search, symbolic analysis, assembly, the triangular solves, contact update, stress. s is the serial share of the one-thread step; Amdahl's bound 1/(s + (1 − s)/p) assumes the parallel part scales perfectly.

| N | steps | 1 thread ms/step | 2 threads ms/step | speed-up | efficiency | factorisation speed-up | s | bound p = 8 | bound p = 32 |
|---|---|---|---|---|---|---|---|---|---|
",
    );
    for n in sizes {
        // the window: enough steps for a stable mean at each size
        let strain = if n >= 20000 {
            0.04
        } else if n >= 5000 {
            0.06
        } else {
            0.12
        };
        let from = 0.02;
        let mut best: [Option<Profile>; 2] = [None, None];
        for _ in 0..repeat {
            for (slot, t) in [(0usize, 1usize), (1, 2)] {
                let (p, _) = threaded_run(&exe, Model::Smooth, n, from, strain, t)?;
                let per = |p: &Profile| p.window_seconds / p.window_steps.max(1) as f64;
                if best[slot].as_ref().is_none_or(|b| per(&p) < per(b)) {
                    best[slot] = Some(p);
                }
            }
        }
        let (Some(one), Some(two)) = (&best[0], &best[1]) else {
            continue;
        };
        let ms = |p: &Profile| 1e3 * p.window_seconds / p.window_steps.max(1) as f64;
        // phase times of the profile cover the timed window
        let parallel = |p: &Profile| p.factorisation;
        let s_frac = (1.0 - parallel(one) / one.window_seconds).clamp(0.0, 1.0);
        let par_speedup = parallel(one) / parallel(two).max(1e-12);
        let amdahl = |p: f64| 1.0 / (s_frac + (1.0 - s_frac) / p);
        let speedup = ms(one) / ms(two);
        md.push_str(&format!(
            "| {n} | {} | {:.2} | {:.2} | {speedup:.2} | {:.0} % | {par_speedup:.2} | {s_frac:.2} | {:.2} | {:.2} |\n",
            one.window_steps,
            ms(one),
            ms(two),
            50.0 * speedup,
            amdahl(8.0),
            amdahl(32.0)
        ));
    }
    md.push_str("\nSerial today, with the plan for each: the triangular solves (the same tree: a forward solve that gathers from descendants and a backward one that reads ancestors, both in fixed order), the assembly (per-pair terms in parallel written straight into the pattern, each pair's off-diagonal block being its own, with the diagonal blocks and the right side summed per particle in pair order: a buffer of terms added in order measured 0.75× at N = 3000 and 0.96× at 10000 on two threads), neighbour search (bin in parallel, merge the per-cell lists in cell order), contact update and motion (per-pair and per-particle, independent), stress at samples (per-pair stresslets summed in pair order). The symbolic analysis (AMD) stays serial; it runs only at rebuilds.\n");
    Ok(md)
}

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

/// Least-squares slope of ln y against ln x and its standard error (from the residuals,
/// n − 2 degrees of freedom; NaN with fewer than three points).
fn log_log_fit(points: &[(f64, f64)]) -> (f64, f64) {
    let slope = log_log_slope(points);
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p.0.ln()).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1.ln()).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0.ln() - mx).powi(2)).sum();
    let rss: f64 = points
        .iter()
        .map(|p| (p.1.ln() - my - slope * (p.0.ln() - mx)).powi(2))
        .sum();
    let se = if points.len() > 2 {
        (rss / (n - 2.0) / sxx).sqrt()
    } else {
        f64::NAN
    };
    (slope, se)
}

fn log_log_slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0.ln(), b + p.1.ln()));
    let (mx, my) = (sx / n, sy / n);
    let num: f64 = points
        .iter()
        .map(|p| (p.0.ln() - mx) * (p.1.ln() - my))
        .sum();
    let den: f64 = points.iter().map(|p| (p.0.ln() - mx).powi(2)).sum();
    num / den
}

fn scene_key(model: Model, flow: Flow, phi: f64) -> String {
    format!("{model}-{flow}-{phi}")
}

/// The scenes of `known` named in `--scenes`, in `known`'s order; an unknown name is an
/// error that lists the allowed ones.
fn select_scenes(
    known: Vec<(Model, Flow, f64)>,
    requested: &[String],
) -> anyhow::Result<Vec<(Model, Flow, f64)>> {
    let keys: Vec<String> = known.iter().map(|&(m, f, p)| scene_key(m, f, p)).collect();
    if let Some(bad) = requested.iter().find(|s| !keys.contains(s)) {
        anyhow::bail!(
            "scenes: unknown value {bad:?}; allowed: {}",
            keys.join(", ")
        );
    }
    Ok(known
        .into_iter()
        .filter(|&(m, f, p)| requested.contains(&scene_key(m, f, p)))
        .collect())
}

/// Appends one run of the front to `front_runs.csv` as soon as it ends, so that an
/// interrupted front keeps what it measured.
fn log_front_run(
    path: &Path,
    key: &str,
    role: &str,
    integrator: Integrator,
    d_max: f64,
    outcome: &Result<Timed, String>,
    reference: Option<&Timed>,
) -> anyhow::Result<()> {
    use std::io::Write as _;
    let new = !path.exists();
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)?;
    if new {
        writeln!(f, "{FRONT_RUNS_HEADER}")?;
    }
    match outcome {
        Ok(t) => {
            let ea = reference.map_or(0.0, |r| transient_error(&t.series, &r.series));
            writeln!(
                f,
                "{key},{role},{},{d_max},{:.5},{:.1},{ea:.4e},{:.5},{:.5},{:.6},{:.6},",
                integrator.name(),
                t.seconds_per_strain(),
                t.steps_per_strain(),
                t.result.eta,
                t.result.eta_se,
                t.result.lambda_over_eta,
                t.result.lambda_over_eta_se
            )?;
        }
        Err(e) => writeln!(
            f,
            "{key},{role},{},{d_max},,,,,,,,{}",
            integrator.name(),
            e.replace(['\n', ','], " ")
        )?,
    }
    Ok(())
}

const FRONT_RUNS_HEADER: &str = "scene,role,integrator,d_max,cpu_seconds_per_strain,steps_per_strain,error_a,eta,eta_se,loe,loe_se,failure";

/// One logged run of the front (a line of `front_runs.csv`).
#[derive(Clone, Debug)]
struct Record {
    scene: String,
    reference: bool,
    integrator: String,
    d_max: f64,
    /// (cost, steps per strain, error (a), η, se, λ/η, se), or the failure.
    values: Result<[f64; 7], String>,
}

fn read_records(path: &Path) -> anyhow::Result<Vec<Record>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("front-runs: cannot read {}", path.display()))?;
    let mut out = Vec::new();
    for (line_no, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        anyhow::ensure!(
            f.len() == 12,
            "front-runs: {} line {}: {} fields, expected 12 ({FRONT_RUNS_HEADER})",
            path.display(),
            line_no + 1,
            f.len()
        );
        let num = |s: &str| -> anyhow::Result<f64> {
            s.parse().with_context(|| {
                format!("front-runs: {} line {}: {s:?}", path.display(), line_no + 1)
            })
        };
        let values = if f[11].is_empty() {
            let mut v = [0.0; 7];
            for (k, x) in v.iter_mut().enumerate() {
                *x = num(f[4 + k])?;
            }
            Ok(v)
        } else {
            Err(f[11].to_string())
        };
        out.push(Record {
            scene: f[0].to_string(),
            reference: f[1] == "reference",
            integrator: f[2].to_string(),
            d_max: num(f[3])?,
            values,
        });
    }
    Ok(out)
}

fn front(args: &BenchArgs) -> anyhow::Result<String> {
    let (n, mut strain) = if args.quick { (250, 6.0) } else { (500, 10.0) };
    if let Some(s) = args.front_strain {
        anyhow::ensure!(
            s.is_finite() && s > 2.0,
            "front-strain: {s} is out of range; allowed: > 2 (the average starts at strain 2)"
        );
        strain = s;
    }
    if !args.front_runs.is_empty() {
        let mut records = Vec::new();
        for p in &args.front_runs {
            records.extend(read_records(p)?);
        }
        return front_tables(args, &records, None, None);
    }
    let mut scenes: Vec<(Model, Flow, f64)> = if args.quick {
        vec![
            (Model::Smooth, Flow::Shear, 0.7),
            (Model::Gear, Flow::Shear, 0.7),
            (Model::RatchetCw, Flow::Shear, 0.7),
            (Model::Smooth, Flow::Extension, 0.7),
        ]
    } else {
        Model::ALL
            .iter()
            .flat_map(|&m| [(m, Flow::Shear, 0.7), (m, Flow::Extension, 0.7)])
            .collect()
    };
    if !args.quick {
        scenes.push((Model::Gear, Flow::Shear, 0.75));
    }
    if !args.scenes.is_empty() {
        scenes = select_scenes(scenes, &args.scenes)?;
    }
    if let Some(bad) = args.d_values.iter().find(|&&d| !(d > 5e-4 && d <= 0.05)) {
        anyhow::bail!("d-values: {bad} is out of range; allowed: 5e-4 < d_max <= 0.05");
    }
    let d_values: &[f64] = if !args.d_values.is_empty() {
        &args.d_values
    } else if args.quick {
        &[4e-3, 2e-3, 1e-3]
    } else {
        &[1.6e-2, 8e-3, 4e-3, 2e-3, 1e-3]
    };
    let (ref_integrator, ref_d) = (Integrator::Midpoint, 5e-4);
    let dir = args.out.join("runs/front");
    let runs_log = args.out.join("front_runs.csv");
    let _ = std::fs::remove_file(&runs_log);
    for &(model, flow, phi) in &scenes {
        let mk = |integrator: Integrator, d_max: f64| {
            let mut sc = scene(model, flow, phi, n, strain);
            sc.numerics.integrator = integrator;
            sc.numerics.d_max = d_max;
            sc
        };
        let key = scene_key(model, flow, phi);
        eprintln!("front: {key}: reference");
        let reference = timed(&mk(ref_integrator, ref_d), BenchFlags::default(), &dir)
            .map_err(|e| format!("{e:#}"));
        log_front_run(
            &runs_log,
            &key,
            "reference",
            ref_integrator,
            ref_d,
            &reference,
            None,
        )?;
        let Ok(reference) = reference else { continue };
        for integrator in Integrator::ALL {
            for &d_max in d_values {
                eprintln!("front: {key}: {} d_max = {d_max}", integrator.name());
                let outcome = timed(&mk(integrator, d_max), BenchFlags::default(), &dir)
                    .map_err(|e| format!("{e:#}"));
                log_front_run(
                    &runs_log,
                    &key,
                    "setting",
                    integrator,
                    d_max,
                    &outcome,
                    Some(&reference),
                )?;
            }
        }
    }
    front_tables(args, &read_records(&runs_log)?, Some(n), Some(strain))
}

/// One run of the seeds section: η, λ/η and CPU seconds per strain, or why it failed.
type SeedRun = Result<(f64, f64, f64), String>;

/// Mean and standard error of the mean of independent values.
fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// The question a single-seed front cannot settle: is the steady-state error of the
/// campaign default (numerics revision 2: the model's default integrator at d_max = 2e-3,
/// ratchet decisions consistent within the step) below the statistical error of a
/// five-seed campaign point? Each scene runs five seeds at the default, at the revision 1
/// default (explicit Euler, lagged decisions) and at the reference (explicit Euler,
/// consistent, d_max = 5e-4); the
/// seed means are compared with their standard errors from the spread over seeds. Runs go
/// two at a time, one per core; CPU time is that of each run's own thread.
fn seeds(args: &BenchArgs) -> anyhow::Result<String> {
    let (n, seeds) = if args.quick { (120, 2) } else { (500, 5) };
    let strain = args
        .front_strain
        .unwrap_or(if args.quick { 4.0 } else { 8.0 });
    anyhow::ensure!(
        strain.is_finite() && strain > 2.0,
        "front-strain: {strain} is out of range; allowed: > 2 (the average starts at strain 2)"
    );
    let known: Vec<(Model, Flow, f64)> = Model::ALL
        .iter()
        .flat_map(|&m| [(m, Flow::Shear, 0.7), (m, Flow::Extension, 0.7)])
        .chain(
            [Model::Gear, Model::RatchetCw, Model::RatchetCcw]
                .into_iter()
                .flat_map(|m| [(m, Flow::Shear, 0.75), (m, Flow::Extension, 0.75)]),
        )
        .collect();
    let scenes: Vec<(Model, Flow, f64)> = if args.scenes.is_empty() {
        if args.quick {
            vec![(Model::RatchetCcw, Flow::Shear, 0.7)]
        } else {
            vec![
                (Model::RatchetCcw, Flow::Shear, 0.7),
                (Model::RatchetCw, Flow::Shear, 0.7),
            ]
        }
    } else {
        select_scenes(known, &args.scenes)?
    };
    // (integrator, None = the model's default; d_max; ratchet decisions; label)
    let settings = [
        (
            None,
            2e-3,
            Events::Consistent,
            "campaign default, numerics revision 2",
        ),
        (
            Some(Integrator::Euler),
            2e-3,
            Events::Lagged,
            "revision 1 default",
        ),
        (
            Some(Integrator::Euler),
            5e-4,
            Events::Consistent,
            "reference",
        ),
    ];
    let integrator_of =
        |b: usize, model: Model| settings[b].0.unwrap_or(Integrator::default_for(model));
    let jobs: Vec<(usize, usize, u64)> = (0..scenes.len())
        .flat_map(|a| (0..settings.len()).flat_map(move |b| (1..=seeds).map(move |s| (a, b, s))))
        .collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let done: std::sync::Mutex<Vec<Option<SeedRun>>> =
        std::sync::Mutex::new(vec![None; jobs.len()]);
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    let Some(&(a, b, seed)) = jobs.get(k) else {
                        break;
                    };
                    let (model, flow, phi) = scenes[a];
                    let (_, d_max, events, _) = settings[b];
                    let integrator = integrator_of(b, model);
                    let mut sc = Scene::new(model, flow, phi, 1, seed, n, strain);
                    sc.average_from = 2.0;
                    sc.numerics.integrator = integrator;
                    sc.numerics.d_max = d_max;
                    sc.numerics.events = events;
                    eprintln!(
                        "seeds: {} {} d_max = {d_max} seed {seed}",
                        scene_key(model, flow, phi),
                        integrator.name()
                    );
                    let out = run_profiled(&sc, &RunOptions::default(), BenchFlags::default())
                        .map(|(r, p)| (r.eta, r.lambda_over_eta, p.window_time() / r.strain))
                        .map_err(|e| e.to_string());
                    done.lock().expect("results lock")[k] = Some(out);
                }
            });
        }
    });
    let done: Vec<SeedRun> = done
        .into_inner()
        .expect("results lock")
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err("not run".into())))
        .collect();
    let mut csv = String::from(
        "scene,integrator,events,d_max,seed,eta,lambda_over_eta,cpu_seconds_per_strain,failure\n",
    );
    for (&(a, b, seed), r) in jobs.iter().zip(&done) {
        let (m, f, p) = scenes[a];
        let (_, d_max, events, _) = settings[b];
        let integrator = integrator_of(b, m);
        let key = scene_key(m, f, p);
        match r {
            Ok((eta, loe, cpu)) => writeln!(
                csv,
                "{key},{},{events},{d_max},{seed},{eta:.5},{loe:.6},{cpu:.4},",
                integrator.name()
            )?,
            Err(e) => writeln!(
                csv,
                "{key},{},{events},{d_max},{seed},,,,{}",
                integrator.name(),
                e.replace([',', '\n'], " ")
            )?,
        }
    }
    std::fs::write(args.out.join("seeds.csv"), csv)?;
    let mut out = format!(
        "## Five seeds against the reference (N = {n}, {seeds} seeds, strain {strain}, averaged from 2)\n\n"
    );
    out.push_str("| scene | setting | η (mean ± se over seeds) | λ/η (mean ± se) | Δη / σ | Δ(λ/η) / σ | CPU s per strain | failed |\n|---|---|---|---|---|---|---|---|\n");
    for (a, &(m, f, p)) in scenes.iter().enumerate() {
        let stats: Vec<_> = (0..settings.len())
            .map(|b| {
                let ok: Vec<(f64, f64, f64)> = jobs
                    .iter()
                    .zip(&done)
                    .filter(|((ja, jb, _), _)| *ja == a && *jb == b)
                    .filter_map(|(_, r)| r.as_ref().ok().copied())
                    .collect();
                let failed = seeds as usize - ok.len();
                let col =
                    |i: usize| -> Vec<f64> { ok.iter().map(|r| [r.0, r.1, r.2][i]).collect() };
                (
                    mean_se(&col(0)),
                    mean_se(&col(1)),
                    mean_se(&col(2)).0,
                    failed,
                )
            })
            .collect();
        let reference = stats[settings.len() - 1];
        for (b, &(_, d_max, events, label)) in settings.iter().enumerate() {
            let integrator = integrator_of(b, m);
            let ((e, es), (l, ls), cpu, failed) = stats[b];
            let z = |x: f64, sx: f64, r: f64, sr: f64| (x - r) / (sx * sx + sr * sr).sqrt();
            let (ze, zl) = if b + 1 == settings.len() {
                (String::new(), String::new())
            } else {
                (
                    format!("{:+.1}", z(e, es, reference.0.0, reference.0.1)),
                    format!("{:+.1}", z(l, ls, reference.1.0, reference.1.1)),
                )
            };
            let label = if label.is_empty() {
                String::new()
            } else {
                format!(" ({label})")
            };
            writeln!(
                out,
                "| {} | {} {events} d_max = {d_max}{label} | {e:.2} ± {es:.2} | {l:.4} ± {ls:.4} | {ze} | {zl} | {cpu:.2} | {failed} |",
                scene_key(m, f, p),
                integrator.name()
            )?;
        }
    }
    out.push_str("\nσ combines the two standard errors of the means; each standard error is from the spread of the seed values, so it is the statistical error of a campaign point with this many seeds.\n");
    Ok(out)
}

/// The front's tables (Markdown, CSV, SVG) from its logged runs.
fn front_tables(
    args: &BenchArgs,
    records: &[Record],
    n: Option<usize>,
    strain: Option<f64>,
) -> anyhow::Result<String> {
    let seeds_per_point = 5.0f64;
    let mut out = match (n, strain) {
        (Some(n), Some(strain)) => format!(
            "## Cost against error (N = {n}, {strain} strain units, one fixed initial state per scene)\n\n"
        ),
        _ => String::from("## Cost against error (from logged runs)\n\n"),
    };
    out.push_str("Reference: midpoint with d_max = 5e-4. Cost: CPU seconds per strain unit. Error (a): RMS deviation of η(γ) from the reference over the first strain unit, relative to its mean. Error (b): |η − η_ref| and |λ/η − (λ/η)_ref| over strain 2 … end, in units of the combined standard error σ of the two runs. σ₅ = se_ref/√5 is the standard error of a five-seed campaign point of this size and window; a single-seed comparison resolves differences down to σ ≈ √2·se ≈ 3σ₅ only.\n\n");
    out.push_str("| scene | integrator | d_max | s per strain | steps per strain | error (a) | η ± se | Δη/σ | λ/η ± se | Δ(λ/η)/σ |\n|---|---|---|---|---|---|---|---|---|---|\n");
    let mut csv = String::from(
        "scene,integrator,d_max,seconds_per_strain,steps_per_strain,error_a,eta,eta_se,d_eta_sigma,loe,loe_se,d_loe_sigma,failure\n",
    );
    let mut plot = Vec::new();
    let mut summary = String::from(
        "\n### Order of convergence and cheapest accurate setting\n\n| scene | reference η | reference λ/η | σ₅ (η) | order (euler) | order (midpoint) | order (implicit-springs) | cheapest setting with |Δ| < σ in η and λ/η, and |Δ| < 2σ at every smaller d_max of its integrator |\n|---|---|---|---|---|---|---|---|\n",
    );
    let mut scenes: Vec<&str> = Vec::new();
    for r in records {
        if !scenes.contains(&r.scene.as_str()) {
            scenes.push(&r.scene);
        }
    }
    for key in scenes {
        let Some(reference) = records.iter().find(|r| r.scene == key && r.reference) else {
            continue;
        };
        let rv = match &reference.values {
            Ok(v) => *v,
            Err(e) => {
                writeln!(summary, "| {key} | reference failed: {e} | | | | | | |")?;
                continue;
            }
        };
        let sigma5 = (
            rv[4] / seeds_per_point.sqrt(),
            rv[6] / seeds_per_point.sqrt(),
        );
        let mut orders = Vec::new();
        let mut cheapest: Option<(f64, String)> = None;
        for integrator in Integrator::ALL.map(Integrator::name) {
            let runs: Vec<&Record> = records
                .iter()
                .filter(|r| r.scene == key && !r.reference && r.integrator == integrator)
                .collect();
            let sigmas = |v: &[f64; 7]| {
                let de = (v[3] - rv[3]).abs() / (v[4].powi(2) + rv[4].powi(2)).sqrt();
                let dl = (v[5] - rv[5]).abs() / (v[6].powi(2) + rv[6].powi(2)).sqrt();
                (de, dl)
            };
            let mut errs = Vec::new();
            let mut points = Vec::new();
            for run in &runs {
                let v = match &run.values {
                    Ok(v) => *v,
                    Err(e) => {
                        // the reason without the scene's debug dump
                        let e = e.rsplit("}: ").next().unwrap_or(e);
                        writeln!(
                            out,
                            "| {key} | {integrator} | {} | failed: {e} | | | | | | |",
                            run.d_max
                        )?;
                        writeln!(csv, "{key},{integrator},{},,,,,,,,,,,{e}", run.d_max)?;
                        continue;
                    }
                };
                let [cost, steps, ea, eta, eta_se, loe, loe_se] = v;
                let (de, dl) = sigmas(&v);
                writeln!(
                    out,
                    "| {key} | {integrator} | {} | {cost:.3} | {steps:.0} | {ea:.2e} | {eta:.2} ± {eta_se:.2} | {de:.1} | {loe:.4} ± {loe_se:.4} | {dl:.1} |",
                    run.d_max,
                )?;
                writeln!(
                    csv,
                    "{key},{integrator},{},{cost:.5},{steps:.1},{ea:.4e},{eta:.5},{eta_se:.5},{de:.3},{loe:.6},{loe_se:.6},{dl:.3},",
                    run.d_max
                )?;
                errs.push((run.d_max, ea));
                points.push((cost, ea.max(1e-12)));
                // robust to a lucky coarse run: every finer step of this integrator must
                // agree too (within 2σ), and none of them may have failed
                let finer_agree = runs.iter().filter(|r| r.d_max < run.d_max).all(|r| {
                    r.values.as_ref().is_ok_and(|w| {
                        let (a, b) = sigmas(w);
                        a < 2.0 && b < 2.0
                    })
                });
                let accurate = de < 1.0 && dl < 1.0 && finer_agree;
                if accurate && cheapest.as_ref().is_none_or(|c| cost < c.0) {
                    cheapest = Some((
                        cost,
                        format!(
                            "{integrator} d_max = {} ({cost:.3} s per strain)",
                            run.d_max
                        ),
                    ));
                }
            }
            orders.push(log_log_slope(
                &errs
                    .iter()
                    .filter(|e| e.1 > 0.0 && e.1.is_finite())
                    .cloned()
                    .collect::<Vec<_>>(),
            ));
            plot.push(Series {
                label: format!("{key} {integrator}"),
                points,
            });
        }
        writeln!(
            summary,
            "| {key} | {:.2} ± {:.2} | {:.4} ± {:.4} | {:.2} | {:.2} | {:.2} | {:.2} | {} |",
            rv[3],
            rv[4],
            rv[5],
            rv[6],
            sigma5.0,
            orders[0],
            orders[1],
            orders[2],
            cheapest.map(|c| c.1).unwrap_or_else(|| "none".into())
        )?;
    }
    std::fs::write(args.out.join("front.csv"), csv)?;
    std::fs::write(
        args.out.join("front.svg"),
        log_log_plot(
            "transient error (a) against cost",
            "s per strain",
            "error (a)",
            &plot,
        ),
    )?;
    out.push_str(&summary);
    out.push_str("\nThe order is the log–log slope of error (a) against d_max; trajectories of dense suspensions decorrelate, so (a) measures integration error only while the runs still follow each other.\n");
    Ok(out)
}

/// RMS of η − η_ref over samples in the first strain unit, relative to mean |η_ref|.
fn transient_error(series: &[(f64, f64)], reference: &[(f64, f64)]) -> f64 {
    let pick = |s: &[(f64, f64)]| {
        s.iter()
            .filter(|p| p.0 <= 1.0 + 1e-9)
            .cloned()
            .collect::<Vec<_>>()
    };
    let (a, b) = (pick(series), pick(reference));
    let m = a.len().min(b.len());
    if m == 0 {
        return f64::NAN;
    }
    let scale = b[..m].iter().map(|p| p.1.abs()).sum::<f64>() / m as f64;
    let ss: f64 = a[..m]
        .iter()
        .zip(&b[..m])
        .map(|(x, y)| (x.1 - y.1).powi(2))
        .sum();
    (ss / m as f64).sqrt() / scale
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logged_runs_read_back_with_failures_kept() {
        let dir = std::env::temp_dir().join(format!("oddflow-front-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("front_runs.csv");
        std::fs::write(
            &path,
            format!(
                "{FRONT_RUNS_HEADER}\nsmooth-shear-0.7,reference,midpoint,0.0005,12.9,7639.8,0.0e0,26.7,0.5,-0.09,0.02,\nsmooth-shear-0.7,setting,euler,0.016,,,,,,,,numerical failure at strain 1.0: overlap\n"
            ),
        )
        .expect("write");
        let r = read_records(&path).expect("read");
        assert_eq!(r.len(), 2);
        assert!(r[0].reference && r[0].values.as_ref().is_ok_and(|v| v[3] == 26.7));
        assert!(r[1].values.as_ref().is_err_and(|e| e.contains("overlap")));
        std::fs::write(&path, format!("{FRONT_RUNS_HEADER}\na,b,c\n")).expect("write");
        let err = read_records(&path).unwrap_err().to_string();
        assert!(
            err.contains("line 2") && err.contains("expected 12"),
            "{err}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_log_log_slope_of_a_power_law_is_its_exponent() {
        let points: Vec<(f64, f64)> = [250.0, 1000.0, 4000.0, 10000.0]
            .iter()
            .map(|&n: &f64| (n, 0.3 * n.powf(1.3)))
            .collect();
        assert!((log_log_slope(&points) - 1.3).abs() < 1e-12);
        assert!(log_log_fit(&points).1 < 1e-7);
    }

    #[test]
    fn mean_and_standard_error_of_known_values() {
        // 1, 2, 3, 4: mean 2.5, sample variance 5/3, se = √(5/3/4)
        let (m, se) = mean_se(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m, 2.5);
        assert!((se - (5.0f64 / 12.0).sqrt()).abs() < 1e-15);
    }

    #[test]
    fn the_slope_error_follows_from_the_residuals() {
        // ln y = ln x + (r, −2r, r) at ln x = 0, 1, 2: the residuals are orthogonal to the
        // line, so the slope is 1, the residual sum 6r² and Σ(ln x − mean)² = 2, giving a
        // standard error √(6r² / (3 − 2) / 2) = √3 r
        let r = 0.01;
        let points: Vec<(f64, f64)> = [(0.0, r), (1.0, -2.0 * r), (2.0, r)]
            .iter()
            .map(|&(lx, d): &(f64, f64)| (lx.exp(), (lx + d).exp()))
            .collect();
        let (slope, se) = log_log_fit(&points);
        assert!((slope - 1.0).abs() < 1e-12, "{slope}");
        assert!((se - 3f64.sqrt() * r).abs() < 1e-12, "{se}");
        assert!(log_log_fit(&points[..2]).1.is_nan());
    }

    #[test]
    fn the_transient_error_is_zero_against_itself_and_relative_otherwise() {
        let a: Vec<(f64, f64)> = (0..=20).map(|k| (0.1 * k as f64, 10.0)).collect();
        assert_eq!(transient_error(&a, &a), 0.0);
        let b: Vec<(f64, f64)> = a.iter().map(|p| (p.0, p.1 + 1.0)).collect();
        // only samples up to strain 1 count; the offset is 10 % of the mean
        assert!((transient_error(&b, &a) - 0.1).abs() < 1e-12);
    }
}
