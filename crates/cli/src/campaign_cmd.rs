//! The campaign subcommands of `oddflow`: `campaign` runs a campaign file on a database,
//! `results` prints its aggregate views, `status` its job counts and an ETA. Everything
//! else lives in `oddflow-orchestrator`; this file only parses flags, builds the tokio
//! runtime and handles Ctrl-C.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use indicatif::MultiProgress;
use oddflow_orchestrator::text::{self, Format};
use oddflow_orchestrator::{
    BarsReporter, Campaign, DbStore, Engine, Filter, LogReporter, Reporter, RunnerOptions, Store,
    View, is_postgres_url, run_campaign,
};
use oddflow_runner::Flow;

use crate::interrupt::{Messages, spawn_interrupt_handler};
use crate::setup::{open, positive_seconds, runtime, seconds};

/// Default database path (its directory also holds `checkpoints/<file stem>/`).
const DEFAULT_DB: &str = "results/oddflow.sqlite";

/// How progress is shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum ProgressMode {
    /// Bars when stderr is a terminal, log lines otherwise.
    Auto,
    /// Always bars.
    Bars,
    /// Always log lines.
    Plain,
}

/// Flags of `oddflow campaign`.
#[derive(Args, Debug)]
pub(crate) struct CampaignArgs {
    /// Campaign file (TOML), e.g. campaigns/smoke.toml.
    file: PathBuf,
    /// Database: a SQLite file (created with its directory if missing; checkpoints go to
    /// `checkpoints/<file stem>/` beside it) or a `postgres://user@host/db` URL.
    #[arg(long, default_value = DEFAULT_DB)]
    db: String,
    /// Checkpoint directory [default: beside a SQLite file; results/checkpoints/pg-<db>
    /// for PostgreSQL].
    #[arg(long)]
    checkpoints: Option<PathBuf>,
    /// Jobs run at the same time (one core each).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u16).range(1..))]
    workers: u16,
    /// Threads of each job (its sparse factorisation and solves run in parallel).
    /// workers × threads-per-job may not exceed the cores unless --oversubscribe.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..))]
    threads_per_job: u16,
    /// Allow workers × threads-per-job beyond the cores.
    #[arg(long)]
    oversubscribe: bool,
    /// Run the campaign's failed jobs again.
    #[arg(long)]
    retry_failed: bool,
    /// Only register (or update) the campaign's jobs; `oddflow worker` runs them.
    #[arg(long)]
    register_only: bool,
    /// Seconds to wait for a database locked by another process.
    #[arg(long, default_value_t = 30.0)]
    busy_timeout: f64,
    /// Seconds without heartbeat after which a job running on another host is re-queued.
    #[arg(long, default_value_t = 300.0)]
    lease_timeout: f64,
    /// Seconds between heartbeats.
    #[arg(long, default_value_t = 5.0)]
    heartbeat: f64,
    /// Progress display.
    #[arg(long, value_enum, default_value_t = ProgressMode::Auto)]
    progress: ProgressMode,
    /// Run nothing: predict the campaign's CPU-hours (per job and in total) and its wall
    /// time on --workers workers, from the finished runs in --db (the bench's figures
    /// when it has none), and say what the prediction rests on.
    #[arg(long)]
    estimate: bool,
    /// Also print the end-of-run summary (with --estimate: the estimate) as one JSON
    /// object, the last line of stdout.
    #[arg(long)]
    json: bool,
}

/// Flags of `oddflow results`.
#[derive(Args, Debug)]
pub(crate) struct ResultsArgs {
    /// Database: a SQLite file or a `postgres://` URL.
    #[arg(long, default_value = DEFAULT_DB)]
    db: String,
    /// Only this campaign.
    #[arg(long)]
    campaign: Option<String>,
    /// Only this flow: shear or extension.
    #[arg(long)]
    flow: Option<String>,
    /// Only this quantity: eta, lambda, lambda_over_eta, theta, n1, psi1_half, lambda_half,
    /// p, z, stuck_fraction.
    #[arg(long)]
    quantity: Option<String>,
    /// Which view: aggregates, rate-parity, chirality-parity, mirror, runs.
    #[arg(long, default_value = "aggregates")]
    view: String,
    /// Output format: table, csv or json (csv and json are byte-for-byte reproducible).
    #[arg(long, default_value = "table")]
    format: String,
    /// Seconds to wait for a database locked by another process.
    #[arg(long, default_value_t = 30.0)]
    busy_timeout: f64,
    /// With --timeseries: the job (its id, as `--view runs` and `--view steady-state` list).
    #[arg(long)]
    job: Option<String>,
    /// Print the job's stored time series as CSV (one row per sample: strain, stresses,
    /// p, eta, lambda, theta, n1, Z, stuck fraction, overlap, stretch, dt).
    #[arg(long, requires = "job")]
    timeseries: bool,
}

/// Flags of `oddflow status`.
#[derive(Args, Debug)]
pub(crate) struct StatusArgs {
    /// Database: a SQLite file or a `postgres://` URL.
    #[arg(long, default_value = DEFAULT_DB)]
    db: String,
    /// Only this campaign.
    #[arg(long)]
    campaign: Option<String>,
    /// Seconds to wait for a database locked by another process.
    #[arg(long, default_value_t = 30.0)]
    busy_timeout: f64,
    /// Lease timeout of the workers (seconds): a job whose heartbeat is older is shown
    /// as abandoned.
    #[arg(long, default_value_t = 300.0)]
    lease_timeout: f64,
    /// Print the status as one JSON object: per campaign the table's row (`eta_seconds`
    /// beside `eta`), builds, failures, unsteady and running jobs; then the workers.
    #[arg(long)]
    json: bool,
}

/// Registers (or updates) a campaign's jobs and says so.
pub(crate) async fn register(
    store: &DbStore,
    campaign: &Campaign,
    file: &Path,
) -> anyhow::Result<()> {
    let reg = store.register(campaign, Some(file)).await?;
    println!(
        "campaign {} revision {}: {} jobs ({} new) registered in {}",
        campaign.name,
        reg.revision,
        reg.jobs,
        reg.inserted,
        store.location()
    );
    Ok(())
}

/// Progress reporter: bars on a terminal (or when asked), log lines otherwise.
pub(crate) fn reporter(mode: ProgressMode, workers: usize) -> Arc<dyn Reporter> {
    let bars = match mode {
        ProgressMode::Auto => std::io::stderr().is_terminal(),
        ProgressMode::Bars => true,
        ProgressMode::Plain => false,
    };
    if bars {
        Arc::new(BarsReporter::new(MultiProgress::new(), workers))
    } else {
        Arc::new(LogReporter)
    }
}

/// The engine the runs use (the tests' stand-in when `ODDFLOW_FAKE_ENGINE=1`).
pub(crate) fn engine() -> Engine {
    let engine = Engine::from_env();
    if engine != Engine::Real {
        tracing::warn!(
            "ODDFLOW_FAKE_ENGINE=1: the stand-in engine of the tests runs; results are fake"
        );
    }
    engine
}

/// `oddflow campaign FILE`: runs every pending job, then prints the summary.
pub(crate) fn main_campaign(args: CampaignArgs) -> anyhow::Result<()> {
    let campaign = Campaign::load(&args.file)?;
    if args.estimate {
        let workers = usize::from(args.workers);
        return crate::estimate_cmd::main_estimate(
            &campaign,
            &args.db,
            args.busy_timeout,
            workers,
            args.json,
        );
    }
    runtime()?.block_on(run(args, campaign))
}

async fn run(args: CampaignArgs, campaign: Campaign) -> anyhow::Result<()> {
    let (workers, threads) = (usize::from(args.workers), usize::from(args.threads_per_job));
    check_cores("workers", workers, threads, args.oversubscribe)?;
    let store = Arc::new(open(&args.db, args.busy_timeout, true).await?);
    if args.register_only {
        register(store.as_ref(), &campaign, &args.file).await?;
        store.close().await;
        return Ok(());
    }
    let stop = Arc::new(AtomicBool::new(false));
    spawn_interrupt_handler(stop.clone(), JOBS_INTERRUPTED);
    let reporter = reporter(args.progress, workers);
    let mut opts = RunnerOptions::for_database(Path::new(&args.db));
    opts.checkpoint_dir = args
        .checkpoints
        .clone()
        .unwrap_or_else(|| store.default_checkpoints());
    opts.workers = workers;
    opts.threads_per_job = threads;
    opts.retry_failed = args.retry_failed;
    opts.engine = engine();
    opts.lease_timeout = seconds("lease-timeout", args.lease_timeout)?;
    let opts_lease = opts.lease_timeout;
    opts.heartbeat_every = positive_seconds("heartbeat", args.heartbeat)?;
    if is_postgres_url(&args.db) {
        // Other hosts share the server: ride out its restarts and re-queue their
        // abandoned jobs, as workers do.
        opts.db_retry = Duration::from_secs(600);
    }
    let report = run_campaign(
        store.clone(),
        &campaign,
        Some(&args.file),
        opts,
        stop,
        reporter,
    )
    .await?;
    let reg = &report.registration;
    tracing::info!(
        "campaign {} revision {}: {} jobs ({} new), {} re-queued from dead runs, {} failed jobs reset; this run finished {} and failed {}",
        campaign.name,
        reg.revision,
        reg.jobs,
        reg.inserted,
        report.requeued,
        report.reset_failed,
        report.completed,
        report.failed
    );
    print!(
        "{}",
        text::campaign_summary(store.as_ref(), &campaign.name).await?
    );
    if args.json {
        print_json(store.as_ref(), &campaign.name, opts_lease, &report).await?;
    }
    let failed = store
        .status(Some(&campaign.name))
        .await?
        .first()
        .map_or(0, |s| s.failed);
    store.close().await;
    if report.interrupted {
        bail!(
            "interrupted: running jobs were checkpointed and are pending again; run the same command to resume"
        );
    }
    if failed > 0 {
        bail!(
            "{failed} jobs of campaign {} failed (listed above); --retry-failed runs them again",
            campaign.name
        );
    }
    Ok(())
}

/// The end-of-run summary as one JSON object on the last line of stdout: the campaign's
/// status, aggregates and mirror rows, and this run's counts.
async fn print_json(
    store: &DbStore,
    campaign: &str,
    lease: Duration,
    report: &oddflow_orchestrator::RunReport,
) -> anyhow::Result<()> {
    let reg = &report.registration;
    let mut v = text::campaign_summary_json(store, campaign, lease).await?;
    v["run"] = serde_json::json!({
        "revision": reg.revision,
        "jobs": reg.jobs,
        "inserted": reg.inserted,
        "requeued": report.requeued,
        "reset_failed": report.reset_failed,
        "completed": report.completed,
        "failed": report.failed,
        "interrupted": report.interrupted,
    });
    println!("{}", serde_json::to_string(&v)?);
    Ok(())
}

/// Jobs at once (`what`: the flag that counts them) × threads per job must fit in this
/// host's cores, unless oversubscribing is asked for; one thread per job always fits.
pub(crate) fn check_cores(
    what: &str,
    jobs: usize,
    threads: usize,
    oversubscribe: bool,
) -> anyhow::Result<()> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    anyhow::ensure!(
        oversubscribe || threads == 1 || jobs * threads <= cores,
        "{what} = {jobs}, threads-per-job = {threads}: {} threads on {cores} cores; allowed: {what} × threads-per-job ≤ {cores} (or pass --oversubscribe)",
        jobs * threads
    );
    Ok(())
}

/// First Ctrl-C or SIGTERM (Slurm's time limit, `scancel`): stop cleanly (checkpoint,
/// back to pending). A second one: quit at once; the jobs left `running` are re-queued
/// by the next start, or by another worker once their lease runs out.
pub(crate) const JOBS_INTERRUPTED: Messages = Messages {
    first: "interrupt: stopping; running jobs write a checkpoint and go back to pending (interrupt again to quit at once)",
    second: "second interrupt: quitting now; the unfinished jobs are re-queued later",
};

/// `oddflow results`: one of the aggregate views as a table, CSV or JSON.
pub(crate) fn main_results(args: ResultsArgs) -> anyhow::Result<()> {
    if let Some(job) = &args.job {
        anyhow::ensure!(
            args.timeseries,
            "--job goes with --timeseries (the job's stored time series as CSV)"
        );
        return runtime()?.block_on(async {
            let store = open(&args.db, args.busy_timeout, false).await?;
            let found = store.series(job).await?;
            store.close().await;
            let Some((scene, _format, blob)) = found else {
                bail!(
                    "job {job:?} has no stored time series in {} (results stored before series were kept have none)",
                    store.location()
                );
            };
            let scene: oddflow_runner::Scene = serde_json::from_str(&scene)
                .with_context(|| format!("reading the scene of job {job}"))?;
            let series = oddflow_runner::TimeSeries::decode(&blob)
                .map_err(|e| anyhow::anyhow!("job {job}: {e}"))?;
            print!("{}", series.scene_csv(&scene));
            Ok(())
        });
    }
    let view: View = args.view.parse().map_err(anyhow::Error::msg)?;
    let format: Format = args.format.parse().map_err(anyhow::Error::msg)?;
    let flow = args
        .flow
        .as_deref()
        .map(str::parse::<Flow>)
        .transpose()
        .map_err(anyhow::Error::msg)?;
    let filter = Filter {
        campaign: args.campaign,
        flow,
        quantity: args.quantity,
    };
    filter.check().map_err(anyhow::Error::msg)?;
    runtime()?.block_on(async {
        let store = open(&args.db, args.busy_timeout, false).await?;
        // a campaign the database does not hold is an error, as in `oddflow status`
        if let Some(c) = &filter.campaign
            && store.status(Some(c)).await?.is_empty()
        {
            store.close().await;
            bail!("campaign {c:?} is not in {}", store.location());
        }
        let table = store.table(view, &filter).await?;
        store.close().await;
        print!("{}", text::render(&table, format));
        Ok(())
    })
}

/// `oddflow status`: job counts per campaign, failures and an ETA.
pub(crate) fn main_status(args: StatusArgs) -> anyhow::Result<()> {
    runtime()?.block_on(async {
        let store = open(&args.db, args.busy_timeout, false).await?;
        let statuses = store.status(args.campaign.as_deref()).await?;
        store.close().await;
        if let Some(c) = &args.campaign
            && statuses.is_empty()
        {
            bail!("campaign {c:?} is not in {}", store.location());
        }
        let lease = seconds("lease-timeout", args.lease_timeout)?;
        if args.json {
            let v = text::status_json(&statuses, lease);
            println!("{}", serde_json::to_string_pretty(&v)?);
        } else {
            print!("{}", text::status_with_lease(&statuses, lease));
        }
        Ok(())
    })
}
