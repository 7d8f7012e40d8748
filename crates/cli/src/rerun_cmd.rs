//! `oddflow rerun --db DB --job ID --out DIR`: a stored job run again from its stored
//! scene with the full outputs of `oddflow run` (time series, summary, snapshots and,
//! with `--trajectory-every`, the trajectory), and whether it reproduced the stored
//! numbers: bit for bit, or how far each differs (relative, and in standard errors).
//!
//! The same build must reproduce its numbers bit for bit (results do not depend on the
//! thread count, the worker, a checkpoint or the output folder); a difference then is a
//! fault and the command exits 1. Another build may differ in the last bits, which a
//! long run's chaotic dynamics amplify into differences of the order of the standard
//! errors: the means are then compared in units of their errors.

use crate::run_dir::{self, Folder};
use crate::setup::{open_to_read, runtime};
use crate::snapshots;
use anyhow::{Context, bail};
use clap::Args;
use oddflow_orchestrator::{BUILD, JobResult, Store};
use oddflow_runner::{BenchFlags, RunResult, Scene};
use serde_json::Value;
use std::path::PathBuf;

/// Flags of `oddflow rerun`.
#[derive(Args, Debug)]
pub(crate) struct RerunArgs {
    /// Database: a SQLite file or a PostgreSQL URL (only read).
    #[arg(long)]
    db: String,
    /// The job's id (as `oddflow results --format csv` or the views give it), or a prefix
    /// of it that names one job.
    #[arg(long)]
    job: String,
    /// Output folder, as `oddflow run --out` (it must not hold a run).
    #[arg(long)]
    out: PathBuf,
    /// Strain between two frames of the trajectory (see `oddflow run`).
    #[arg(long, allow_hyphen_values = true, value_name = "STRAIN")]
    trajectory_every: Option<f64>,
    /// Snapshot strains (see `oddflow run`; default: start and end).
    #[arg(long, allow_hyphen_values = true)]
    snapshots: Option<String>,
    /// Threads of the run (results are the same bits for every count).
    #[arg(long, default_value_t = 1, allow_hyphen_values = true)]
    threads: i128,
    /// Print the comparison as one JSON object on the last line of stdout.
    #[arg(long)]
    json: bool,
    /// Seconds to wait for a locked SQLite database.
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    busy_timeout: f64,
}

/// The stored job `id` names (a whole id, or a prefix of exactly one).
async fn find_job(db: &str, id: &str, busy: f64) -> anyhow::Result<JobResult> {
    anyhow::ensure!(
        !id.is_empty() && id.chars().all(|c| c.is_ascii_hexdigit()),
        "--job {id:?}: a job id is hexadecimal (as the views and `oddflow results --format csv` give it)"
    );
    let store = open_to_read(db, busy).await?;
    let mut found = Vec::new();
    for c in store.status(None).await? {
        for j in store.job_results(&c.campaign).await? {
            if j.id == id || j.id.starts_with(id) {
                found.push((c.campaign.clone(), j));
            }
        }
    }
    store.close().await;
    match found.len() {
        0 => bail!("--job {id}: no job of the database's campaigns has this id"),
        1 => Ok(found.pop().expect("one").1),
        n => bail!(
            "--job {id}: {n} jobs begin with it ({}); give more of the id",
            found
                .iter()
                .map(|(c, j)| format!("{} in {c}", j.id))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Numbers of the stored result and the rerun's, compared leaf by leaf.
#[derive(Debug, Default, serde::Serialize)]
struct Comparison {
    /// Numbers compared (every number of the stored result but `wall_seconds`).
    numbers: usize,
    /// Those whose bits differ (or that one side lacks).
    differing: usize,
    /// Largest |rerun − stored| / max(|stored|, |rerun|), and where.
    max_relative_difference: f64,
    worst: String,
    /// |rerun − stored| / stored se of the means that carry a standard error.
    max_sigma: f64,
    max_sigma_at: String,
}

impl Comparison {
    fn leaf(&mut self, path: &str, stored: &Value, rerun: Option<&Value>) {
        match (stored, rerun) {
            (Value::Object(m), r) => {
                for (k, v) in m {
                    if path.is_empty() && k == "wall_seconds" {
                        continue;
                    }
                    let sub = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    self.leaf(&sub, v, r.and_then(|r| r.get(k)));
                }
            }
            (Value::Array(a), r) => {
                for (k, v) in a.iter().enumerate() {
                    self.leaf(&format!("{path}[{k}]"), v, r.and_then(|r| r.get(k)));
                }
            }
            (Value::Number(a), r) => {
                self.numbers += 1;
                let a = a.as_f64().unwrap_or(f64::NAN);
                let b = r.and_then(Value::as_f64);
                if b.map(f64::to_bits) == Some(a.to_bits()) {
                    return;
                }
                self.differing += 1;
                let rel = b.map_or(f64::INFINITY, |b| {
                    (b - a).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
                });
                if !(rel <= self.max_relative_difference) {
                    self.max_relative_difference = rel;
                    self.worst = path.to_owned();
                }
            }
            _ => {}
        }
    }

    /// The means with a standard error beside them (`x` and `x_se`, or `{mean, se}`).
    fn sigmas(&mut self, stored: &Value, rerun: &Value, path: &str) {
        let Value::Object(m) = stored else { return };
        for (k, v) in m {
            let sub = if path.is_empty() {
                k.clone()
            } else {
                format!("{path}.{k}")
            };
            let se = m
                .get(&format!("{k}_se"))
                .and_then(Value::as_f64)
                .or_else(|| {
                    (k == "mean")
                        .then(|| m.get("se").and_then(Value::as_f64))
                        .flatten()
                });
            if let (Some(a), Some(b), Some(se)) =
                (v.as_f64(), rerun.get(k).and_then(Value::as_f64), se)
            {
                let sigma = (b - a).abs() / se;
                if se > 0.0 && sigma > self.max_sigma {
                    self.max_sigma = sigma;
                    self.max_sigma_at = sub.clone();
                }
            }
            if let Some(r) = rerun.get(k) {
                self.sigmas(v, r, &sub);
            }
        }
    }
}

/// Runs `oddflow rerun`.
pub(crate) fn main(args: RerunArgs) -> anyhow::Result<()> {
    let job = runtime()?.block_on(find_job(&args.db, &args.job, args.busy_timeout))?;
    let scene: Scene = serde_json::from_str(&job.scene)
        .with_context(|| format!("--job {}: the stored scene does not read back", job.id))?;
    scene.validate().map_err(anyhow::Error::msg)?;
    if let Some(v) = args.trajectory_every {
        oddflow_runner::trajectory::check_every(v, scene.strain)
            .map_err(|e| anyhow::anyhow!("--{e}"))?;
    }
    let strains = args
        .snapshots
        .as_deref()
        .map(snapshots::parse)
        .transpose()?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as i128;
    anyhow::ensure!(
        (1..=cores).contains(&args.threads),
        "threads = {}: allowed range is [1, {cores}]",
        args.threads
    );
    let mut folder: Folder = run_dir::fresh(&args.out, &scene, strains, None, "")?;
    folder.manifest.trajectory_every = args.trajectory_every;
    tracing::info!(job = %job.id, state = %job.state, "running the stored scene again");
    let (result, _) = crate::run_exec::execute(
        &scene,
        Some(&mut folder),
        None,
        args.threads as usize,
        BenchFlags::default(),
        false,
    )?;
    crate::run_summary::print_summary(&scene, &result);
    report(&job, &result, args.json)
}

/// Says whether the rerun reproduced the stored result; an error when the same build did
/// not reproduce it bit for bit.
fn report(job: &JobResult, result: &RunResult, json: bool) -> anyhow::Result<()> {
    let Some(stored) = job.result_json.as_deref() else {
        println!(
            "job {} ({}) has no stored result to compare with; its run is written",
            job.id, job.state
        );
        return Ok(());
    };
    if job.odd_parity != 1 {
        println!(
            "job {} is derived from its mirror image: its stored numbers are the mirror job's with the odd ones flipped, not a run of its own; compared as they are, odd quantities differ in sign",
            job.id
        );
    }
    let stored: Value = serde_json::from_str(stored).context("the stored result does not parse")?;
    let rerun = serde_json::to_value(result)?;
    let mut c = Comparison::default();
    c.leaf("", &stored, Some(&rerun));
    c.sigmas(&stored, &rerun, "");
    let same_build = job.build == BUILD;
    let builds = format!("stored by {}, rerun by {BUILD}", job.build);
    if c.differing == 0 {
        println!(
            "reproduced bit for bit: all {} stored numbers equal ({builds})",
            c.numbers
        );
    } else {
        println!(
            "not bit for bit: {} of {} numbers differ; largest relative difference {:.3e} ({}); largest difference of a mean {:.2} of its standard errors ({}) ({builds})",
            c.differing,
            c.numbers,
            c.max_relative_difference,
            c.worst,
            c.max_sigma,
            if c.max_sigma_at.is_empty() {
                "none"
            } else {
                &c.max_sigma_at
            }
        );
    }
    if json {
        let mut v = serde_json::to_value(&c)?;
        v["job"] = Value::from(job.id.clone());
        v["bit_for_bit"] = Value::from(c.differing == 0);
        v["build_stored"] = Value::from(job.build.clone());
        v["build"] = Value::from(BUILD);
        println!("{}", serde_json::to_string(&v)?);
    }
    if same_build && c.differing > 0 && job.odd_parity == 1 {
        bail!(
            "job {}: the same build ({BUILD}) did not reproduce its stored numbers bit for bit",
            job.id
        );
    }
    Ok(())
}
