//! `oddflow bench`: run time against error, scaling with N, the saving of each skipped
//! piece of work, and the comparison with the reference code's figures. Prints tables and
//! writes CSV, Markdown and SVG under the output directory (default target/bench).
//! Timings live here, never in pass/fail tests; speeds are compared as ratios measured in
//! the same run.

use crate::svg::{Series, log_log_plot};
use anyhow::Context;
use clap::Args;
use oddflow_runner::{
    BenchFlags, Flow, Integrator, Model, Profile, RunOptions, RunResult, Scene, run_profiled,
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
    /// long (the long runs of the stability section alone).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "reference,skips,scaling,stability,front"
    )]
    sections: Vec<String>,
    /// Particle numbers of the scaling section (comma separated; default by mode).
    #[arg(long, value_delimiter = ',')]
    sizes: Vec<usize>,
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
        let cpu = self.profile.window_cpu_seconds;
        if cpu.is_finite() {
            cpu / self.result.strain
        } else {
            (self.result.wall_seconds - self.profile.packing) / self.result.strain
        }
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
            "front" => front(&args)?,
            "stability" => crate::stability::section(args.quick, &args.out)?,
            "long" => format!(
                "## Long runs (ratchet I, φ = 0.6, N = 100)\n\n| case | outcome |\n|---|---|\n{}",
                crate::stability::long_section(args.quick, &args.out)?
            ),
            other => anyhow::bail!(
                "sections: unknown value {other:?}; allowed: front, scaling, skips, reference, stability, long"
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
    let (from, strain) = if args.quick { (0.1, 0.3) } else { (0.5, 1.0) };
    let exe = std::env::current_exe()?;
    let mut out = format!(
        "## Scaling with N (shear, φ = 0.70, Euler, d_max = 2e-3, timed over strain {from} … {strain})\n\n"
    );
    out.push_str("| model | N | steps per strain | s per strain | ms per step | peak memory (MiB) |\n|---|---|---|---|---|---|\n");
    let mut csv = String::from(
        "model,particles,steps_per_strain,seconds_per_strain,ms_per_step,peak_rss_mib\n",
    );
    let mut series = Vec::new();
    let mut breakdown = String::new();
    for model in [Model::Smooth, Model::Gear] {
        let mut points = Vec::new();
        for &n in &sizes {
            let output = std::process::Command::new(&exe)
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
            let wall = if profile.window_cpu_seconds.is_finite() {
                profile.window_cpu_seconds
            } else {
                profile.window_seconds
            };
            let steps = profile.window_steps as f64;
            let window = strain - profile.window_from;
            let (sps, sec) = (steps / window, wall / window);
            let mib = v["peak_rss_kib"].as_f64().unwrap_or(0.0) / 1024.0;
            writeln!(
                out,
                "| {model} | {n} | {sps:.0} | {sec:.3} | {:.3} | {mib:.0} |",
                1e3 * wall / steps
            )?;
            writeln!(
                csv,
                "{model},{n},{sps:.1},{sec:.5},{:.5},{mib:.1}",
                1e3 * wall / steps
            )?;
            points.push((n as f64, sec));
            if model == Model::Smooth
                && (n == 3000 || (breakdown.is_empty() && n == *sizes.last().unwrap_or(&0)))
            {
                breakdown = phase_table(n, &profile, profile.window_seconds);
            }
        }
        let slope = log_log_slope(&points);
        let upto: Vec<(f64, f64)> = points.iter().filter(|p| p.0 <= 10_000.0).cloned().collect();
        writeln!(out, "| {model} | log–log slope | {slope:.2} | | | |")?;
        if upto.len() >= 2 && upto.len() < points.len() {
            writeln!(
                out,
                "| {model} | slope for N ≤ 10000 | {:.2} | | | |",
                log_log_slope(&upto)
            )?;
        }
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

struct Setting {
    integrator: Integrator,
    d_max: f64,
}

fn integrator_name(i: Integrator) -> &'static str {
    match i {
        Integrator::Euler => "euler",
        Integrator::Midpoint => "midpoint",
        Integrator::ImplicitSprings => "implicit-springs",
    }
}

fn scene_key(model: Model, flow: Flow, phi: f64) -> String {
    format!("{model}-{flow}-{phi}")
}

/// One run of the front: its setting and its timing, or why it failed.
struct FrontRun {
    integrator: Integrator,
    d_max: f64,
    outcome: Result<Timed, String>,
}

/// Weighted least-squares line y = a + b·x; returns (b, standard error of b).
fn weighted_slope(points: &[(f64, f64, f64)]) -> Option<(f64, f64)> {
    let w: Vec<f64> = points.iter().map(|p| 1.0 / (p.2 * p.2)).collect();
    if points.len() < 3 || w.iter().any(|w| !w.is_finite()) {
        return None;
    }
    let sw: f64 = w.iter().sum();
    let mx = points.iter().zip(&w).map(|(p, w)| w * p.0).sum::<f64>() / sw;
    let my = points.iter().zip(&w).map(|(p, w)| w * p.1).sum::<f64>() / sw;
    let sxx: f64 = points
        .iter()
        .zip(&w)
        .map(|(p, w)| w * (p.0 - mx).powi(2))
        .sum();
    let sxy: f64 = points
        .iter()
        .zip(&w)
        .map(|(p, w)| w * (p.0 - mx) * (p.1 - my))
        .sum();
    (sxx > 0.0).then(|| (sxy / sxx, (1.0 / sxx).sqrt()))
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
        writeln!(
            f,
            "scene,role,integrator,d_max,cpu_seconds_per_strain,steps_per_strain,error_a,eta,eta_se,loe,loe_se,failure"
        )?;
    }
    match outcome {
        Ok(t) => {
            let ea = reference.map_or(0.0, |r| transient_error(&t.series, &r.series));
            writeln!(
                f,
                "{key},{role},{},{d_max},{:.5},{:.1},{ea:.4e},{:.5},{:.5},{:.6},{:.6},",
                integrator_name(integrator),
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
            integrator_name(integrator),
            e.replace(['\n', ','], " ")
        )?,
    }
    Ok(())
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
        let known: Vec<String> = scenes
            .iter()
            .map(|&(m, f, p)| scene_key(m, f, p))
            .collect();
        if let Some(bad) = args.scenes.iter().find(|s| !known.contains(s)) {
            anyhow::bail!("scenes: unknown value {bad:?}; allowed: {}", known.join(", "));
        }
        scenes.retain(|&(m, f, p)| args.scenes.contains(&scene_key(m, f, p)));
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
    let integrators = [
        Integrator::Euler,
        Integrator::Midpoint,
        Integrator::ImplicitSprings,
    ];
    let reference_setting = Setting {
        integrator: Integrator::Midpoint,
        d_max: 5e-4,
    };
    let seeds_per_point = 5.0f64;
    let mut out = format!(
        "## Cost against error (N = {n}, {strain} strain units, one fixed initial state per scene)\n\n"
    );
    out.push_str(&format!(
        "Reference: {} with d_max = {}. Error (a): RMS deviation of η(γ) from the reference over the first strain unit, relative to its mean. Error (b): |η − η_ref| and |λ/η − (λ/η)_ref| over strain 2 … {strain}, against the combined standard error σ of the two runs. Bias: the integration error of the steady state estimated from a weighted straight-line fit of η (and λ/η) against d_max over all step sizes of that integrator, b·d_max ± se(b)·d_max, compared with σ₅ = se_ref/√5, the standard error of a five-seed campaign point of this size and window.\n\n",
        integrator_name(reference_setting.integrator), reference_setting.d_max
    ));
    out.push_str("| scene | integrator | d_max | s per strain | steps per strain | error (a) | η ± se | Δη/σ | bias η / σ₅ | λ/η ± se | Δ(λ/η)/σ | bias λ/η / σ₅ |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    let mut csv = String::from(
        "model,flow,phi,integrator,d_max,seconds_per_strain,steps_per_strain,error_a,eta,eta_se,d_eta_sigma,bias_eta,bias_eta_se,loe,loe_se,d_loe_sigma,bias_loe,bias_loe_se,failure\n",
    );
    let mut plot = Vec::new();
    let mut summary = String::from(
        "\n### Order of convergence and cheapest accurate setting\n\n| scene | reference η | reference λ/η | order (euler) | order (midpoint) | order (implicit-springs) | cheapest setting with |bias| < σ₅ and |Δ| < 2σ in η and λ/η |\n|---|---|---|---|---|---|---|\n",
    );
    let dir = args.out.join("runs/front");
    for (model, flow, phi) in scenes {
        let mk = |integrator: Integrator, d_max: f64| {
            let mut sc = scene(model, flow, phi, n, strain);
            sc.numerics.integrator = integrator;
            sc.numerics.d_max = d_max;
            sc
        };
        let label = format!("{model} {flow} φ={phi}");
        eprintln!("front: {label}: reference");
        let key = scene_key(model, flow, phi);
        let runs_log = args.out.join("front_runs.csv");
        let reference = timed(
            &mk(reference_setting.integrator, reference_setting.d_max),
            BenchFlags::default(),
            &dir,
        )
        .map_err(|e| format!("{e:#}"));
        log_front_run(
            &runs_log,
            &key,
            "reference",
            reference_setting.integrator,
            reference_setting.d_max,
            &reference,
            None,
        )?;
        let reference = match reference {
            Ok(t) => t,
            Err(e) => {
                writeln!(summary, "| {label} | reference failed: {e:#} | | | | | |")?;
                continue;
            }
        };
        let rr = &reference.result;
        let sigma5 = (
            rr.eta_se / seeds_per_point.sqrt(),
            rr.lambda_over_eta_se / seeds_per_point.sqrt(),
        );
        let mut orders = Vec::new();
        let mut cheapest: Option<(f64, String)> = None;
        for integrator in integrators {
            let mut runs = Vec::new();
            for &d_max in d_values {
                eprintln!("front: {label}: {} d_max = {d_max}", integrator_name(integrator));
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
                runs.push(FrontRun {
                    integrator,
                    d_max,
                    outcome,
                });
            }
            let fit = |f: &dyn Fn(&RunResult) -> (f64, f64)| {
                let pts: Vec<(f64, f64, f64)> = runs
                    .iter()
                    .filter_map(|r| r.outcome.as_ref().ok().map(|t| (r.d_max, f(&t.result))))
                    .map(|(d, (v, se))| (d, v, se))
                    .collect();
                weighted_slope(&pts)
            };
            let fit_eta = fit(&|r| (r.eta, r.eta_se));
            let fit_loe = fit(&|r| (r.lambda_over_eta, r.lambda_over_eta_se));
            let mut errs = Vec::new();
            let mut points = Vec::new();
            for run in &runs {
                let name = integrator_name(run.integrator);
                let t = match &run.outcome {
                    Ok(t) => t,
                    Err(e) => {
                        let e = e.replace(['\n', ','], " ");
                        writeln!(
                            out,
                            "| {label} | {name} | {} | failed: {e} | | | | | | | | |",
                            run.d_max
                        )?;
                        writeln!(
                            csv,
                            "{model},{flow},{phi},{name},{},,,,,,,,,,,,,,{e}",
                            run.d_max
                        )?;
                        continue;
                    }
                };
                let ea = transient_error(&t.series, &reference.series);
                let r = &t.result;
                let sig_eta = (r.eta_se.powi(2) + rr.eta_se.powi(2)).sqrt();
                let sig_loe =
                    (r.lambda_over_eta_se.powi(2) + rr.lambda_over_eta_se.powi(2)).sqrt();
                let (de, dl) = (
                    (r.eta - rr.eta).abs() / sig_eta,
                    (r.lambda_over_eta - rr.lambda_over_eta).abs() / sig_loe,
                );
                let (be, bse) = fit_eta.map_or((f64::NAN, f64::NAN), |(b, se)| {
                    (b * run.d_max, se * run.d_max)
                });
                let (bl, blse) = fit_loe.map_or((f64::NAN, f64::NAN), |(b, se)| {
                    (b * run.d_max, se * run.d_max)
                });
                let cost = t.seconds_per_strain();
                writeln!(
                    out,
                    "| {label} | {name} | {} | {cost:.3} | {:.0} | {ea:.2e} | {:.2} ± {:.2} | {de:.1} | {:.1} ± {:.1} | {:.4} ± {:.4} | {dl:.1} | {:.1} ± {:.1} |",
                    run.d_max,
                    t.steps_per_strain(),
                    r.eta,
                    r.eta_se,
                    be / sigma5.0,
                    bse / sigma5.0,
                    r.lambda_over_eta,
                    r.lambda_over_eta_se,
                    bl / sigma5.1,
                    blse / sigma5.1,
                )?;
                writeln!(
                    csv,
                    "{model},{flow},{phi},{name},{},{cost:.5},{:.1},{ea:.4e},{:.5},{:.5},{de:.3},{be:.5},{bse:.5},{:.6},{:.6},{dl:.3},{bl:.6},{blse:.6},",
                    run.d_max,
                    t.steps_per_strain(),
                    r.eta,
                    r.eta_se,
                    r.lambda_over_eta,
                    r.lambda_over_eta_se
                )?;
                errs.push((run.d_max, ea));
                points.push((cost, ea.max(1e-12)));
                let accurate = be.abs() < sigma5.0
                    && bl.abs() < sigma5.1
                    && de < 2.0
                    && dl < 2.0;
                if accurate && cheapest.as_ref().is_none_or(|c| cost < c.0) {
                    cheapest = Some((
                        cost,
                        format!("{name} d_max = {} ({cost:.3} s per strain)", run.d_max),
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
                label: format!("{model} {flow} {}", integrator_name(integrator)),
                points,
            });
        }
        writeln!(
            summary,
            "| {label} | {:.2} ± {:.2} | {:.4} ± {:.4} | {:.2} | {:.2} | {:.2} | {} |",
            rr.eta,
            rr.eta_se,
            rr.lambda_over_eta,
            rr.lambda_over_eta_se,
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
    fn the_weighted_line_recovers_an_exact_slope_and_its_textbook_error() {
        // y = 2 + 3x with unit errors at x = 0, 1, 2: b = 3, se(b) = 1/√Σ(x − x̄)² = 1/√2
        let (b, se) = weighted_slope(&[(0.0, 2.0, 1.0), (1.0, 5.0, 1.0), (2.0, 8.0, 1.0)])
            .expect("fit");
        assert!((b - 3.0).abs() < 1e-12, "{b}");
        assert!((se - 0.5f64.sqrt()).abs() < 1e-12, "{se}");
        // a point with a huge error bar does not pull the line
        let (b, _) = weighted_slope(&[
            (0.0, 2.0, 1e-3),
            (1.0, 5.0, 1e-3),
            (2.0, 8.0, 1e-3),
            (3.0, 100.0, 1e6),
        ])
        .expect("fit");
        assert!((b - 3.0).abs() < 1e-6, "{b}");
        // fewer than three points or a zero error give no fit
        assert!(weighted_slope(&[(0.0, 1.0, 1.0), (1.0, 2.0, 1.0)]).is_none());
        assert!(weighted_slope(&[(0.0, 1.0, 0.0), (1.0, 2.0, 1.0), (2.0, 3.0, 1.0)]).is_none());
    }

    #[test]
    fn the_log_log_slope_of_a_power_law_is_its_exponent() {
        let points: Vec<(f64, f64)> = [250.0, 1000.0, 4000.0, 10000.0]
            .iter()
            .map(|&n: &f64| (n, 0.3 * n.powf(1.3)))
            .collect();
        assert!((log_log_slope(&points) - 1.3).abs() < 1e-12);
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
