//! Section `seeds`: the question a single-seed front cannot settle: is the steady-state
//! error of the campaign default of numerics revision 2 (the model's default integrator at
//! d_max = 2e-3, ratchet decisions consistent within the step, the linear relaxation;
//! docs/bench/seeds.csv; revision 3's table is docs/bench/ratchet.md §3) below the statistical
//! error of a five-seed campaign point? Each scene runs five seeds at the default, at the
//! revision 1 default (explicit Euler, lagged decisions) and at the reference (explicit
//! Euler, consistent, d_max = 5e-4); the seed means are compared with their standard
//! errors from the spread over seeds. Runs go two at a time, one per core; CPU time is
//! that of each run's own thread.

use crate::scenes::{SceneId, both_flows, scene_key, select_scenes};
use crate::stats::mean_se;
use crate::table_csv::push_row;
use crate::{BenchArgs, Section};
use oddflow_runner::{
    BenchFlags, Events, Flow, Integrator, Model, RunOptions, Scene, run_profiled,
};
use std::fmt::Write as _;

/// One run of the section: η, λ/η and CPU seconds per strain, or why it failed.
type SeedRun = Result<(f64, f64, f64), String>;

/// One job: scene index, setting index, seed.
type Job = (usize, usize, u64);

/// (integrator, `None` = the model's default; d_max; ratchet decisions; label). The
/// last one is the reference.
const SETTINGS: [(Option<Integrator>, f64, Events, &str); 3] = [
    (
        None,
        2e-3,
        Events::Consistent,
        "numerics revision 2 default",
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

fn integrator_of(setting: usize, model: Model) -> Integrator {
    SETTINGS[setting]
        .0
        .unwrap_or(Integrator::default_for(model))
}

/// The scenes: `--scenes` out of every model in both flows at φ = 0.7 and the frictional
/// ones at 0.75, or the mode's default.
fn scenes(args: &BenchArgs) -> anyhow::Result<Vec<SceneId>> {
    if args.scenes.is_empty() {
        let mut s = vec![(Model::RatchetCcw, Flow::Shear, 0.7)];
        if !args.quick {
            s.push((Model::RatchetCw, Flow::Shear, 0.7));
        }
        return Ok(s);
    }
    let mut known = both_flows(&Model::ALL, 0.7);
    known.extend(both_flows(
        &[Model::Gear, Model::RatchetCw, Model::RatchetCcw],
        0.75,
    ));
    select_scenes(known, &args.scenes)
}

/// The scene of one job.
fn job_scene(scenes: &[SceneId], (a, b, seed): Job, n: usize, strain: f64) -> Scene {
    let (model, flow, phi) = scenes[a];
    let (_, d_max, events, _) = SETTINGS[b];
    let mut sc = Scene::new(model, flow, phi, 1, seed, n, strain);
    sc.average_from = Some(2.0);
    sc.numerics.integrator = integrator_of(b, model);
    sc.numerics.d_max = d_max;
    sc.numerics.events = events;
    // every setting of this table is of revision 2 or older
    sc.numerics.relaxation = oddflow_runner::Relaxation::Linear;
    sc.numerics.step_control = oddflow_runner::StepControl::Fastest;
    sc
}

/// Runs every job, two at a time; the outcomes in the jobs' order.
fn run_jobs(scenes: &[SceneId], jobs: &[Job], n: usize, strain: f64) -> Vec<SeedRun> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let done: std::sync::Mutex<Vec<Option<SeedRun>>> =
        std::sync::Mutex::new(vec![None; jobs.len()]);
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    let Some(&job) = jobs.get(k) else {
                        break;
                    };
                    let sc = job_scene(scenes, job, n, strain);
                    eprintln!(
                        "seeds: {} {} d_max = {} seed {}",
                        scene_key(scenes[job.0]),
                        sc.numerics.integrator.name(),
                        sc.numerics.d_max,
                        job.2
                    );
                    let out = run_profiled(&sc, &RunOptions::default(), BenchFlags::default())
                        .map(|(r, p)| (r.eta, r.lambda_over_eta, p.window_time() / r.strain))
                        .map_err(|e| e.to_string());
                    done.lock().expect("results lock")[k] = Some(out);
                }
            });
        }
    });
    done.into_inner()
        .expect("results lock")
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err("not run".into())))
        .collect()
}

/// seeds.csv: one line per run.
fn csv(scenes: &[SceneId], jobs: &[Job], done: &[SeedRun]) -> anyhow::Result<String> {
    let mut csv = String::from(
        "scene,integrator,events,d_max,seed,eta,lambda_over_eta,cpu_seconds_per_strain,failure\n",
    );
    for (&(a, b, seed), r) in jobs.iter().zip(done) {
        let (_, d_max, events, _) = SETTINGS[b];
        let integrator = integrator_of(b, scenes[a].0).name();
        let key = scene_key(scenes[a]);
        let mut row = vec![
            key.to_string(),
            integrator.to_string(),
            events.to_string(),
            d_max.to_string(),
            seed.to_string(),
        ];
        match r {
            Ok((eta, loe, cpu)) => row.extend([
                format!("{eta:.5}"),
                format!("{loe:.6}"),
                format!("{cpu:.4}"),
                String::new(),
            ]),
            Err(e) => row.extend([String::new(), String::new(), String::new(), e.clone()]),
        }
        push_row(&mut csv, &row)?;
    }
    Ok(csv)
}

/// Per setting of one scene: (η mean, se), (λ/η mean, se), mean CPU s, failed runs.
type Stats = ((f64, f64), (f64, f64), f64, usize);

fn scene_stats(a: usize, seeds: u64, jobs: &[Job], done: &[SeedRun]) -> Vec<Stats> {
    (0..SETTINGS.len())
        .map(|b| {
            let ok: Vec<(f64, f64, f64)> = jobs
                .iter()
                .zip(done)
                .filter(|((ja, jb, _), _)| *ja == a && *jb == b)
                .filter_map(|(_, r)| r.as_ref().ok().copied())
                .collect();
            let failed = seeds as usize - ok.len();
            let col = |i: usize| -> Vec<f64> { ok.iter().map(|r| [r.0, r.1, r.2][i]).collect() };
            (
                mean_se(&col(0)),
                mean_se(&col(1)),
                mean_se(&col(2)).0,
                failed,
            )
        })
        .collect()
}

/// The rows of one scene: every setting, with its distance from the reference in σ.
fn scene_rows(id: SceneId, stats: &[Stats], out: &mut String) -> anyhow::Result<()> {
    let reference = stats[SETTINGS.len() - 1];
    for (b, &(_, d_max, events, label)) in SETTINGS.iter().enumerate() {
        let integrator = integrator_of(b, id.0);
        let ((e, es), (l, ls), cpu, failed) = stats[b];
        let z = |x: f64, sx: f64, r: f64, sr: f64| (x - r) / (sx * sx + sr * sr).sqrt();
        let (ze, zl) = if b + 1 == SETTINGS.len() {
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
            scene_key(id),
            integrator.name()
        )?;
    }
    Ok(())
}

/// Runs the section: seeds.csv and its Markdown table.
pub(crate) fn section(args: &BenchArgs) -> anyhow::Result<String> {
    let (n, seeds) = if args.quick { (120, 2) } else { (500, 5) };
    let strain = args
        .front_strain
        .unwrap_or(if args.quick { 4.0 } else { 8.0 });
    anyhow::ensure!(
        strain.is_finite() && strain > 2.0,
        "front-strain: {strain} is out of range; allowed: > 2 (the average starts at strain 2)"
    );
    let scenes = scenes(args)?;
    let jobs: Vec<Job> = (0..scenes.len())
        .flat_map(|a| (0..SETTINGS.len()).flat_map(move |b| (1..=seeds).map(move |s| (a, b, s))))
        .collect();
    let done = run_jobs(&scenes, &jobs, n, strain);
    std::fs::write(
        Section::Seeds.file(&args.out, ".csv"),
        csv(&scenes, &jobs, &done)?,
    )?;
    let mut out = format!(
        "## Five seeds against the reference (N = {n}, {seeds} seeds, strain {strain}, averaged from 2)\n\n"
    );
    out.push_str("| scene | setting | η (mean ± se over seeds) | λ/η (mean ± se) | Δη / σ | Δ(λ/η) / σ | CPU s per strain | failed |\n|---|---|---|---|---|---|---|---|\n");
    for (a, &id) in scenes.iter().enumerate() {
        scene_rows(id, &scene_stats(a, seeds, &jobs, &done), &mut out)?;
    }
    out.push_str("\nσ combines the two standard errors of the means; each standard error is from the spread of the seed values, so it is the statistical error of a campaign point with this many seeds.\n");
    Ok(out)
}
