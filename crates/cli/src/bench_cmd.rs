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
    /// Sections to run (comma separated): front, scaling, skips, reference, stability.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "reference,skips,scaling,stability,front"
    )]
    sections: Vec<String>,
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
    /// Wall seconds of the time loop (packing excluded) per unit strain.
    fn seconds_per_strain(&self) -> f64 {
        (self.result.wall_seconds - self.profile.packing) / self.result.strain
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
            other => anyhow::bail!(
                "sections: unknown value {other:?}; allowed: front, scaling, skips, reference, stability"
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
        "\nCPU seconds are wall seconds of one single-threaded process (packing excluded).\n",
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
    let sizes: Vec<usize> = if args.quick {
        vec![250, 500, 1000, 2000]
    } else {
        vec![250, 500, 1000, 2000, 4000, 10000, 30000]
    };
    let exe = std::env::current_exe()?;
    let mut out = String::from("## Scaling with N (shear, φ = 0.70, Euler, d_max = 2e-3)\n\n");
    out.push_str("| model | N | steps per strain | s per strain | ms per step | peak memory (MiB) |\n|---|---|---|---|---|---|\n");
    let mut csv = String::from(
        "model,particles,steps_per_strain,seconds_per_strain,ms_per_step,peak_rss_mib\n",
    );
    let mut series = Vec::new();
    let mut breakdown = String::new();
    for model in [Model::Smooth, Model::Gear] {
        let mut points = Vec::new();
        for &n in &sizes {
            let strain = (if args.quick { 100.0 } else { 300.0 } / n as f64).clamp(0.02, 0.5);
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
            let wall = v["wall_seconds"].as_f64().unwrap_or(f64::NAN) - profile.packing;
            let steps = v["steps"].as_f64().unwrap_or(f64::NAN);
            let (sps, sec) = (steps / strain, wall / strain);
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
                && (n == 2000 || n == 3000 || (args.quick && n == *sizes.last().unwrap_or(&0)))
            {
                breakdown = phase_table(n, &profile, wall);
            }
        }
        let slope = log_log_slope(&points);
        writeln!(out, "| {model} | log–log slope | {slope:.2} | | | |")?;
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

fn front(args: &BenchArgs) -> anyhow::Result<String> {
    let (n, strain) = if args.quick { (250, 6.0) } else { (500, 20.0) };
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
    let d_values: &[f64] = if args.quick {
        &[4e-3, 2e-3, 1e-3]
    } else {
        &[8e-3, 4e-3, 2e-3, 1e-3, 5e-4]
    };
    let mut settings = Vec::new();
    for integrator in [
        Integrator::Euler,
        Integrator::Midpoint,
        Integrator::ImplicitSprings,
    ] {
        for &d_max in d_values {
            settings.push(Setting { integrator, d_max });
        }
    }
    let reference_setting = Setting {
        integrator: Integrator::Midpoint,
        d_max: if args.quick { 5e-4 } else { 2.5e-4 },
    };
    let mut out = format!(
        "## Cost against error (N = {n}, {strain} strain units, one fixed initial state per scene)\n\n"
    );
    out.push_str(&format!(
        "Reference: {} with d_max = {}. Error (a): RMS deviation of η(γ) from the reference over the first strain unit, relative to its mean. Error (b): |η − η_ref| and |λ/η − (λ/η)_ref| over strain 2 … {strain}, against the combined standard error σ.\n\n",
        integrator_name(reference_setting.integrator), reference_setting.d_max
    ));
    out.push_str("| scene | integrator | d_max | s per strain | steps per strain | error (a) | η ± se | Δη/σ | λ/η ± se | Δ(λ/η)/σ |\n|---|---|---|---|---|---|---|---|---|---|\n");
    let mut csv = String::from(
        "model,flow,phi,integrator,d_max,seconds_per_strain,steps_per_strain,error_a,eta,eta_se,d_eta_sigma,loe,loe_se,d_loe_sigma\n",
    );
    let mut plot = Vec::new();
    let mut summary = String::from(
        "\n### Order of convergence and cheapest accurate setting\n\n| scene | order (euler) | order (midpoint) | order (implicit-springs) | cheapest setting with |Δη| < σ and |Δ(λ/η)| < σ |\n|---|---|---|---|---|\n",
    );
    let dir = args.out.join("runs/front");
    for (model, flow, phi) in scenes {
        let mk = |s: &Setting| {
            let mut sc = scene(model, flow, phi, n, strain);
            sc.numerics.integrator = s.integrator;
            sc.numerics.d_max = s.d_max;
            sc
        };
        let reference = timed(&mk(&reference_setting), BenchFlags::default(), &dir)?;
        let mut orders = Vec::new();
        let mut cheapest: Option<(f64, String)> = None;
        for integrator in [
            Integrator::Euler,
            Integrator::Midpoint,
            Integrator::ImplicitSprings,
        ] {
            let mut errs = Vec::new();
            let mut points = Vec::new();
            for s in settings.iter().filter(|s| s.integrator == integrator) {
                let t = timed(&mk(s), BenchFlags::default(), &dir)?;
                let ea = transient_error(&t.series, &reference.series);
                let r = &t.result;
                let rr = &reference.result;
                let sig_eta = (r.eta_se.powi(2) + rr.eta_se.powi(2)).sqrt();
                let sig_loe = (r.lambda_over_eta_se.powi(2) + rr.lambda_over_eta_se.powi(2)).sqrt();
                let (de, dl) = (
                    (r.eta - rr.eta).abs() / sig_eta,
                    (r.lambda_over_eta - rr.lambda_over_eta).abs() / sig_loe,
                );
                let cost = t.seconds_per_strain();
                writeln!(
                    out,
                    "| {model} {flow} φ={phi} | {} | {} | {cost:.3} | {:.0} | {ea:.2e} | {:.2} ± {:.2} | {de:.1} | {:.4} ± {:.4} | {dl:.1} |",
                    integrator_name(integrator),
                    s.d_max,
                    t.steps_per_strain(),
                    r.eta,
                    r.eta_se,
                    r.lambda_over_eta,
                    r.lambda_over_eta_se
                )?;
                writeln!(
                    csv,
                    "{model},{flow},{phi},{},{},{cost:.5},{:.1},{ea:.4e},{:.5},{:.5},{de:.3},{:.6},{:.6},{dl:.3}",
                    integrator_name(integrator),
                    s.d_max,
                    t.steps_per_strain(),
                    r.eta,
                    r.eta_se,
                    r.lambda_over_eta,
                    r.lambda_over_eta_se
                )?;
                errs.push((s.d_max, ea));
                points.push((cost, ea.max(1e-12)));
                if de < 1.0 && dl < 1.0 && cheapest.as_ref().is_none_or(|c| cost < c.0) {
                    cheapest = Some((
                        cost,
                        format!(
                            "{} d_max = {} ({cost:.3} s per strain)",
                            integrator_name(integrator),
                            s.d_max
                        ),
                    ));
                }
            }
            orders.push(log_log_slope(
                &errs
                    .iter()
                    .filter(|e| e.1 > 0.0)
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
            "| {model} {flow} φ={phi} | {:.2} | {:.2} | {:.2} | {} |",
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
