//! The campaign subcommands of `oddflow`: `campaign` runs a campaign file on a database,
//! `results` prints its aggregate views, `status` its job counts and an ETA. Everything
//! else lives in `oddflow-orchestrator`; this file only parses flags, builds the tokio
//! runtime and handles Ctrl-C.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use indicatif::MultiProgress;
use oddflow_orchestrator::report::{self, Format};
use oddflow_orchestrator::{
    BarsReporter, Campaign, Engine, Filter, LogReporter, Reporter, RunnerOptions, SqliteStore,
    Store, StoreOptions, View, run_campaign,
};
use oddflow_runner::Flow;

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
    /// SQLite database; created with its directory if missing. Checkpoints go to
    /// `checkpoints/<file stem>/` beside it.
    #[arg(long, default_value = DEFAULT_DB)]
    db: PathBuf,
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
    /// Seconds to wait for a database locked by another process.
    #[arg(long, default_value_t = 30.0)]
    busy_timeout: f64,
    /// Seconds without heartbeat after which a job running on another host is re-queued.
    #[arg(long, default_value_t = 300.0)]
    lease_timeout: f64,
    /// Progress display.
    #[arg(long, value_enum, default_value_t = ProgressMode::Auto)]
    progress: ProgressMode,
}

/// Flags of `oddflow results`.
#[derive(Args, Debug)]
pub(crate) struct ResultsArgs {
    /// SQLite database.
    #[arg(long, default_value = DEFAULT_DB)]
    db: PathBuf,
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
}

/// Flags of `oddflow status`.
#[derive(Args, Debug)]
pub(crate) struct StatusArgs {
    /// SQLite database.
    #[arg(long, default_value = DEFAULT_DB)]
    db: PathBuf,
    /// Only this campaign.
    #[arg(long)]
    campaign: Option<String>,
    /// Seconds to wait for a database locked by another process.
    #[arg(long, default_value_t = 30.0)]
    busy_timeout: f64,
}

fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the async runtime")
}

fn seconds(flag: &str, value: f64) -> anyhow::Result<Duration> {
    Duration::try_from_secs_f64(value)
        .map_err(|_| anyhow::anyhow!("--{flag} = {value}: allowed: seconds >= 0"))
}

async fn open(db: &Path, busy_timeout: f64, create: bool) -> anyhow::Result<SqliteStore> {
    let opts = StoreOptions {
        busy_timeout: seconds("busy-timeout", busy_timeout)?,
        create,
    };
    Ok(SqliteStore::open(db, &opts).await?)
}

/// `oddflow campaign FILE`: runs every pending job, then prints the summary.
pub(crate) fn main_campaign(args: CampaignArgs) -> anyhow::Result<()> {
    let campaign = Campaign::load(&args.file)?;
    runtime()?.block_on(run(args, campaign))
}

async fn run(args: CampaignArgs, campaign: Campaign) -> anyhow::Result<()> {
    let (workers, threads) = (usize::from(args.workers), usize::from(args.threads_per_job));
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    anyhow::ensure!(
        args.oversubscribe || threads == 1 || workers * threads <= cores,
        "workers = {workers}, threads-per-job = {threads}: {} threads on {cores} cores; allowed: workers × threads-per-job ≤ {cores} (or pass --oversubscribe)",
        workers * threads
    );
    let store = Arc::new(open(&args.db, args.busy_timeout, true).await?);
    let stop = Arc::new(AtomicBool::new(false));
    spawn_interrupt_handler(stop.clone());
    let bars = match args.progress {
        ProgressMode::Auto => std::io::stderr().is_terminal(),
        ProgressMode::Bars => true,
        ProgressMode::Plain => false,
    };
    let reporter: Arc<dyn Reporter> = if bars {
        Arc::new(BarsReporter::new(MultiProgress::new(), workers))
    } else {
        Arc::new(LogReporter)
    };
    let mut opts = RunnerOptions::for_database(&args.db);
    opts.workers = workers;
    opts.threads_per_job = threads;
    opts.retry_failed = args.retry_failed;
    opts.engine = Engine::from_env();
    if opts.engine != Engine::Real {
        tracing::warn!(
            "ODDFLOW_FAKE_ENGINE=1: the stand-in engine of the tests runs; results are fake"
        );
    }
    opts.lease_timeout = seconds("lease-timeout", args.lease_timeout)?;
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
        report::campaign_summary(store.as_ref(), &campaign.name).await?
    );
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

/// First Ctrl-C: stop cleanly (checkpoint, back to pending). Second: quit at once; the
/// jobs left `running` are re-queued by the next start.
fn spawn_interrupt_handler(stop: Arc<AtomicBool>) {
    tokio::spawn(async move {
        if tokio::signal::ctrl_c().await.is_err() {
            return;
        }
        eprintln!(
            "interrupt: stopping; running jobs write a checkpoint (Ctrl-C again quits at once)"
        );
        stop.store(true, Ordering::Relaxed);
        if tokio::signal::ctrl_c().await.is_ok() {
            eprintln!("second interrupt: quitting now; the next run re-queues the unfinished jobs");
            std::process::exit(130);
        }
    });
}

/// `oddflow results`: one of the aggregate views as a table, CSV or JSON.
pub(crate) fn main_results(args: ResultsArgs) -> anyhow::Result<()> {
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
        let table = store.table(view, &filter).await?;
        store.close().await;
        print!("{}", report::render(&table, format));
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
            bail!("campaign {c:?} is not in {}", args.db.display());
        }
        print!("{}", report::status(&statuses));
        Ok(())
    })
}
