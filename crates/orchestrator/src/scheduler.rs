//! Runs a campaign: registers its jobs, re-queues jobs left behind by dead processes,
//! then claims pending jobs one at a time and runs each on the blocking pool
//! (`spawn_blocking`), at most `workers` at once (a semaphore), while a heartbeat task
//! refreshes the leases. Async code only schedules and writes to the store; the engine is
//! CPU-bound and never runs on the async threads.
//!
//! Stopping: setting the stop flag (Ctrl-C, SIGTERM) makes every running engine write a
//! checkpoint and return `Interrupted`; those jobs go back to `pending` and no new job is
//! claimed.
//!
//! Workers ([`run_worker`]) serve campaigns that are already registered, on any number of
//! hosts sharing one database. They ride out a database that restarts or a network that
//! drops (transient errors are retried for [`RunnerOptions::db_retry`]), re-queue jobs
//! whose lease ran out, and by default stay until their campaign has neither pending nor
//! running jobs, so that a job orphaned by a dead host is picked up by a live one.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use oddflow_runner::{Checkpointing, Progress, RunError, RunOptions, RunResult};
use tokio::sync::{OwnedSemaphorePermit, Semaphore};
use tokio::task::{JoinError, JoinSet};

use crate::campaign::Campaign;
use crate::engine::Engine;
use crate::error::OrchestratorError;
use crate::owner::{Owner, now};
use crate::store::{ClaimedJob, Failure, Registration, Store, StoreResult};
use crate::ui::Reporter;

/// How a campaign is run.
#[derive(Clone, Debug)]
pub struct RunnerOptions {
    /// Jobs run at the same time.
    pub workers: usize,
    /// Threads of each job's factorisation and solves (1: one core per job). Results do
    /// not depend on it.
    pub threads_per_job: usize,
    /// Put failed jobs back to `pending` first.
    pub retry_failed: bool,
    /// Directory of the checkpoint files (`<job id>.ckpt`).
    pub checkpoint_dir: PathBuf,
    /// Engine that runs the scenes.
    pub engine: Engine,
    /// A running job of another host without heartbeat for this long is re-queued.
    pub lease_timeout: Duration,
    /// Interval of the heartbeat.
    pub heartbeat_every: Duration,
    /// Retries of a job after retryable (I/O) errors before it is marked failed.
    pub max_retries: u32,
    /// How long a transient database failure (server restarting, network cut) is retried
    /// before the run gives up; zero reports it at once.
    pub db_retry: Duration,
    /// When nothing is pending, wait while other processes still run jobs of the campaign
    /// (they may die and leave them to us) instead of exiting.
    pub linger: bool,
    /// The build recorded with each attempt and result: this program's, [`crate::BUILD`].
    pub build: String,
}

impl RunnerOptions {
    /// Defaults for a database at `db`: checkpoints in [`checkpoint_dir`], 2 workers.
    pub fn for_database(db: &Path) -> RunnerOptions {
        RunnerOptions {
            workers: 2,
            threads_per_job: 1,
            retry_failed: false,
            checkpoint_dir: checkpoint_dir(db),
            engine: Engine::Real,
            lease_timeout: Duration::from_secs(300),
            heartbeat_every: Duration::from_secs(5),
            max_retries: 2,
            db_retry: Duration::ZERO,
            linger: false,
            build: crate::BUILD.to_owned(),
        }
    }
}

/// Checkpoint directory of a database: `checkpoints/<file stem>/` beside it, e.g.
/// `results/checkpoints/oddflow/` for `results/oddflow.sqlite`. Per database, because
/// two databases may hold the same campaign and so the same job ids.
pub fn checkpoint_dir(db: &Path) -> PathBuf {
    let stem = db
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "db".into());
    db.parent()
        .unwrap_or(Path::new("."))
        .join("checkpoints")
        .join(stem)
}

/// How one attempt of a job ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Result committed.
    Done {
        /// Wall seconds reported by the engine.
        wall_seconds: f64,
    },
    /// Marked failed, with the reason.
    Failed(String),
    /// Back to pending after a retryable error.
    Retry(String),
    /// Stopped on request at this strain, back to pending.
    Interrupted(f64),
    /// Another process re-queued the job meanwhile; nothing was recorded.
    Lost,
}

/// What a campaign run did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunReport {
    /// Registration of the campaign's jobs.
    pub registration: Registration,
    /// Jobs of dead processes put back to pending at start.
    pub requeued: u64,
    /// Failed jobs put back to pending (`--retry-failed`).
    pub reset_failed: u64,
    /// Jobs finished by this run.
    pub completed: u64,
    /// Jobs that failed in this run.
    pub failed: u64,
    /// Whether the run was stopped before all jobs were done.
    pub interrupted: bool,
}

struct Ctx<S> {
    store: Arc<S>,
    owner: Owner,
    opts: RunnerOptions,
    checkpoint_every: f64,
    stop: Arc<AtomicBool>,
    reporter: Arc<dyn Reporter>,
    /// Strain reached by each running job of this process (for the heartbeat).
    progress: Arc<Mutex<HashMap<String, f64>>>,
    /// Retryable failures per job in this process.
    retries: Mutex<HashMap<String, u32>>,
}

/// A worker slot: its number (for the progress lines) and the semaphore permit; dropping
/// it returns both.
struct Slot {
    number: usize,
    free: Arc<Mutex<Vec<usize>>>,
    _permit: OwnedSemaphorePermit,
}

impl Drop for Slot {
    fn drop(&mut self) {
        if let Ok(mut free) = self.free.lock() {
            free.push(self.number);
        }
    }
}

/// Runs every pending job of the campaign; returns when all are done or failed, or after a
/// stop request once the running jobs have checkpointed.
pub async fn run_campaign<S: Store>(
    store: Arc<S>,
    campaign: &Campaign,
    source_file: Option<&Path>,
    opts: RunnerOptions,
    stop: Arc<AtomicBool>,
    reporter: Arc<dyn Reporter>,
) -> StoreResult<RunReport> {
    check_workers(&opts)?;
    let registration = store.register(campaign, source_file).await?;
    let every = campaign.checkpoint_every;
    let mut report = work(store, &campaign.name, every, opts, stop, reporter).await?;
    report.registration = registration;
    Ok(report)
}

/// Serves the jobs of registered campaigns (`campaign`, or every campaign with work left
/// when `None`) until none is left or a stop is requested. The registration in the report
/// is that of the last campaign served (empty jobs count: nothing was registered).
pub async fn run_worker<S: Store>(
    store: Arc<S>,
    campaign: Option<&str>,
    opts: RunnerOptions,
    stop: Arc<AtomicBool>,
    reporter: Arc<dyn Reporter>,
) -> StoreResult<RunReport> {
    check_workers(&opts)?;
    let mut total = RunReport::default();
    loop {
        let statuses = retrying(&opts, &stop, "reading campaign status", || {
            store.status(campaign)
        })
        .await?;
        if let Some(c) = campaign
            && statuses.is_empty()
        {
            return Err(OrchestratorError::InvalidOption(format!(
                "campaign = {c:?}: not registered in this database; run `oddflow campaign FILE --db ...` or `oddflow slurm FILE --db ...` first"
            )));
        }
        let Some(next) = statuses
            .iter()
            .find(|s| s.pending > 0 || (opts.linger && s.running > 0))
        else {
            return Ok(total);
        };
        let every = next.checkpoint_every.unwrap_or(DEFAULT_CHECKPOINT_EVERY);
        let (name, o) = (next.campaign.clone(), opts.clone());
        let r = work(
            store.clone(),
            &name,
            every,
            o,
            stop.clone(),
            reporter.clone(),
        )
        .await?;
        total.requeued += r.requeued;
        total.reset_failed += r.reset_failed;
        total.completed += r.completed;
        total.failed += r.failed;
        total.registration.revision = next.revision.clone();
        if r.interrupted {
            total.interrupted = true;
            return Ok(total);
        }
    }
}

/// Checkpoint interval (strain) of a campaign whose stored definition lacks one.
const DEFAULT_CHECKPOINT_EVERY: f64 = 0.5;

fn check_workers(opts: &RunnerOptions) -> StoreResult<()> {
    if opts.workers == 0 {
        return Err(OrchestratorError::InvalidOption(
            "workers = 0: allowed: 1 or more".into(),
        ));
    }
    Ok(())
}

/// Retries a store operation on transient errors (database restarting or unreachable)
/// for up to `opts.db_retry`, with a back-off from 0.5 s to 5 s; stops retrying on a stop
/// request.
async fn retrying<T, F, Fut>(
    opts: &RunnerOptions,
    stop: &AtomicBool,
    what: &str,
    mut op: F,
) -> StoreResult<T>
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = StoreResult<T>>,
{
    let deadline = std::time::Instant::now() + opts.db_retry;
    let mut wait = Duration::from_millis(500);
    loop {
        match op().await {
            Err(e)
                if e.is_transient()
                    && std::time::Instant::now() < deadline
                    && !stop.load(Ordering::Relaxed) =>
            {
                tracing::warn!("{what}: {e}; retrying in {:.1} s", wait.as_secs_f64());
                tokio::time::sleep(wait).await;
                wait = (wait * 2).min(Duration::from_secs(5));
            }
            r => return r,
        }
    }
}

/// The claim-and-run part of a campaign run, shared by campaigns and workers.
async fn work<S: Store>(
    store: Arc<S>,
    campaign: &str,
    checkpoint_every: f64,
    opts: RunnerOptions,
    stop: Arc<AtomicBool>,
    reporter: Arc<dyn Reporter>,
) -> StoreResult<RunReport> {
    let owner = Owner::current();
    let requeued = retrying(&opts, &stop, "re-queueing stale jobs", || {
        requeue_stale(store.as_ref(), &owner, opts.lease_timeout)
    })
    .await?;
    let reset_failed = if opts.retry_failed {
        store.reset_failed(campaign).await?
    } else {
        0
    };
    std::fs::create_dir_all(&opts.checkpoint_dir)
        .map_err(OrchestratorError::io(&opts.checkpoint_dir))?;
    retrying(&opts, &stop, "reading campaign status", || {
        announce(store.as_ref(), campaign, &opts.build, reporter.as_ref())
    })
    .await?;
    let ctx = Arc::new(Ctx {
        store,
        owner,
        checkpoint_every,
        opts,
        stop,
        reporter,
        progress: Arc::default(),
        retries: Mutex::default(),
    });
    let heartbeat = tokio::spawn(heartbeat_loop(ctx.clone()));
    let counts = claim_loop(&ctx, campaign).await;
    heartbeat.abort();
    ctx.reporter.end();
    let (completed, failed) = counts?;
    let interrupted = ctx.stop.load(Ordering::Relaxed);
    Ok(RunReport {
        registration: Registration::default(),
        requeued,
        reset_failed,
        completed,
        failed,
        interrupted,
    })
}

async fn announce<S: Store>(
    store: &S,
    campaign: &str,
    build: &str,
    reporter: &dyn Reporter,
) -> StoreResult<()> {
    let status = store.status(Some(campaign)).await?;
    if let Some(s) = status.first() {
        if let Some(w) = crate::report::new_build_warning(s, build) {
            tracing::warn!("{w}");
        }
        let finished = s.done + s.failed;
        reporter.begin(
            campaign,
            (s.jobs - s.derived).max(0) as u64,
            finished as u64,
        );
    }
    Ok(())
}

/// Re-queues running jobs whose owner is gone; returns how many.
async fn requeue_stale<S: Store>(store: &S, owner: &Owner, timeout: Duration) -> StoreResult<u64> {
    let t = now();
    let mut n = 0;
    for lease in store.leases().await? {
        if owner.is_stale(&lease, t, timeout) && store.requeue(&lease).await? {
            tracing::warn!(
                job = %lease.job_id,
                "re-queued a job left running by {}:{} (process gone or lease expired)",
                lease.owner.host,
                lease.owner.pid
            );
            n += 1;
        }
    }
    Ok(n)
}

async fn heartbeat_loop<S: Store>(ctx: Arc<Ctx<S>>) {
    let mut interval = tokio::time::interval(ctx.opts.heartbeat_every);
    interval.tick().await;
    loop {
        interval.tick().await;
        let snapshot: Vec<(String, f64)> = match ctx.progress.lock() {
            Ok(map) => map.iter().map(|(k, v)| (k.clone(), *v)).collect(),
            Err(_) => Vec::new(),
        };
        if !snapshot.is_empty()
            && let Err(e) = ctx.store.heartbeat(&ctx.owner, &snapshot).await
        {
            tracing::warn!("heartbeat failed: {e}; retrying at the next heartbeat");
        }
        if let Err(e) = requeue_stale(ctx.store.as_ref(), &ctx.owner, ctx.opts.lease_timeout).await
        {
            tracing::warn!("checking for stale jobs failed: {e}; retrying at the next heartbeat");
        }
    }
}

/// Claims and runs jobs until none is left or a stop is requested; returns
/// (completed, failed) counts.
async fn claim_loop<S: Store>(ctx: &Arc<Ctx<S>>, campaign: &str) -> StoreResult<(u64, u64)> {
    let semaphore = Arc::new(Semaphore::new(ctx.opts.workers));
    let free = Arc::new(Mutex::new((0..ctx.opts.workers).rev().collect::<Vec<_>>()));
    let mut set: JoinSet<StoreResult<Outcome>> = JoinSet::new();
    let mut tally = Tally::default();
    let mut error = None;
    loop {
        let Ok(permit) = semaphore.clone().acquire_owned().await else {
            break;
        };
        // A database error of a finished job also ends the claiming: better to stop
        // cleanly than to run jobs whose results may not be stored.
        if ctx.stop.load(Ordering::Relaxed) || error.is_some() {
            break;
        }
        let number = free.lock().ok().and_then(|mut f| f.pop()).unwrap_or(0);
        let slot = Slot {
            number,
            free: free.clone(),
            _permit: permit,
        };
        let worker = ctx.owner.worker_name(number);
        let claimed = retrying(&ctx.opts, &ctx.stop, "claiming a job", || {
            ctx.store.claim(campaign, &ctx.owner, &worker)
        })
        .await;
        let claimed = match claimed {
            Ok(c) => c,
            Err(e) => {
                error = Some(e);
                break;
            }
        };
        match claimed {
            Some(job) => {
                set.spawn(run_job(ctx.clone(), job, slot));
            }
            None => {
                drop(slot);
                let pause = ctx.opts.heartbeat_every;
                if set.is_empty() {
                    // Nothing here: done, unless lingering while others still run jobs
                    // that may come back to pending when their lease runs out.
                    match others_busy(ctx, campaign).await {
                        Ok(true) if ctx.opts.linger => tokio::time::sleep(pause).await,
                        Ok(_) => break,
                        Err(e) => {
                            error = Some(e);
                            break;
                        }
                    }
                } else if ctx.opts.linger {
                    tokio::select! {
                        r = set.join_next() => if let Some(r) = r { tally.add(r, &mut error) },
                        () = tokio::time::sleep(pause) => {}
                    }
                } else {
                    // Nothing pending now; a running job may still go back to pending (retry).
                    match set.join_next().await {
                        Some(r) => tally.add(r, &mut error),
                        None => break,
                    }
                }
            }
        }
    }
    if error.is_some() {
        ctx.stop.store(true, Ordering::Relaxed);
    }
    while let Some(r) = set.join_next().await {
        tally.add(r, &mut error);
    }
    match error {
        Some(e) => Err(e),
        None => Ok((tally.completed, tally.failed)),
    }
}

/// Whether the campaign still has jobs pending or running elsewhere.
async fn others_busy<S: Store>(ctx: &Arc<Ctx<S>>, campaign: &str) -> StoreResult<bool> {
    let (pending, running) = retrying(&ctx.opts, &ctx.stop, "counting running jobs", || {
        ctx.store.busy(campaign)
    })
    .await?;
    Ok(pending + running > 0)
}

#[derive(Default)]
struct Tally {
    completed: u64,
    failed: u64,
}

impl Tally {
    fn add(
        &mut self,
        r: Result<StoreResult<Outcome>, JoinError>,
        error: &mut Option<OrchestratorError>,
    ) {
        match r {
            Ok(Ok(Outcome::Done { .. })) => self.completed += 1,
            Ok(Ok(Outcome::Failed(_))) => self.failed += 1,
            Ok(Ok(_)) => {}
            Ok(Err(e)) => {
                tracing::error!("{e}");
                error.get_or_insert(e);
            }
            Err(e) => tracing::error!("job task ended abnormally: {e}"),
        }
    }
}

async fn run_job<S: Store>(ctx: Arc<Ctx<S>>, job: ClaimedJob, slot: Slot) -> StoreResult<Outcome> {
    let checkpoint = ctx.opts.checkpoint_dir.join(format!("{}.ckpt", job.id));
    retrying(
        &ctx.opts,
        &ctx.stop,
        "recording the build of an attempt",
        || ctx.store.note_build(&job, &ctx.opts.build),
    )
    .await?;
    let resumed = checkpoint.exists();
    if resumed {
        retrying(&ctx.opts, &ctx.stop, "recording a resumed attempt", || {
            ctx.store.note_resumed(&job)
        })
        .await?;
    }
    set_progress(&ctx.progress, &job.id, Some(0.0));
    ctx.reporter.job_started(slot.number, &job, resumed);
    let result = execute(&ctx, &job, slot.number, checkpoint.clone()).await;
    set_progress(&ctx.progress, &job.id, None);
    let outcome = record(&ctx, &job, result, &checkpoint).await;
    match &outcome {
        Ok(o) => ctx.reporter.job_finished(slot.number, &job, o),
        Err(e) => ctx
            .reporter
            .job_finished(slot.number, &job, &Outcome::Retry(e.to_string())),
    }
    outcome
}

fn set_progress(map: &Mutex<HashMap<String, f64>>, id: &str, strain: Option<f64>) {
    if let Ok(mut m) = map.lock() {
        match strain {
            Some(s) => m.insert(id.to_owned(), s),
            None => m.remove(id),
        };
    }
}

/// Runs the engine on the blocking pool.
async fn execute<S: Store>(
    ctx: &Arc<Ctx<S>>,
    job: &ClaimedJob,
    slot: usize,
    checkpoint: PathBuf,
) -> Result<Result<RunResult, RunError>, JoinError> {
    let (engine, scene, id) = (ctx.opts.engine, job.scene.clone(), job.id.clone());
    let (stop, reporter, progress) = (ctx.stop.clone(), ctx.reporter.clone(), ctx.progress.clone());
    let every = ctx.checkpoint_every;
    let threads = ctx.opts.threads_per_job;
    tokio::task::spawn_blocking(move || {
        let on_progress = |p: Progress| {
            set_progress(&progress, &id, Some(p.strain));
            reporter.job_progress(slot, &p);
        };
        let opts = RunOptions {
            checkpoint: Some(Checkpointing {
                path: checkpoint,
                every,
            }),
            stop: Some(&stop),
            progress: Some(&on_progress),
            threads,
            ..RunOptions::default()
        };
        engine.run(&scene, &opts)
    })
    .await
}

/// Writes the attempt's outcome to the store; removes the checkpoint once it is no longer
/// needed (result committed, or a failure that would repeat).
async fn record<S: Store>(
    ctx: &Ctx<S>,
    job: &ClaimedJob,
    result: Result<Result<RunResult, RunError>, JoinError>,
    checkpoint: &Path,
) -> StoreResult<Outcome> {
    let store = &ctx.store;
    match result {
        Ok(Ok(r)) => {
            let stored = retrying(&ctx.opts, &ctx.stop, "storing a result", || {
                store.complete(job, &ctx.owner, &r)
            })
            .await?;
            if !stored {
                tracing::warn!(job = %job.id, "finished, but another process had re-queued it; result dropped");
                return Ok(Outcome::Lost);
            }
            remove_checkpoint(checkpoint);
            Ok(Outcome::Done {
                wall_seconds: r.wall_seconds,
            })
        }
        Ok(Err(RunError::Interrupted { strain })) => {
            retrying(&ctx.opts, &ctx.stop, "releasing a job", || {
                store.release(job, &ctx.owner, strain)
            })
            .await?;
            Ok(Outcome::Interrupted(strain))
        }
        Ok(Err(e)) if e.is_permanent() => {
            fail_permanently(ctx, job, e.to_string(), checkpoint).await
        }
        Ok(Err(e)) => retry_or_fail(ctx, job, e.to_string(), checkpoint).await,
        Err(join) => {
            fail_permanently(
                ctx,
                job,
                format!("engine panicked: {}", panic_message(join)),
                checkpoint,
            )
            .await
        }
    }
}

async fn fail_permanently<S: Store>(
    ctx: &Ctx<S>,
    job: &ClaimedJob,
    error: String,
    checkpoint: &Path,
) -> StoreResult<Outcome> {
    retrying(&ctx.opts, &ctx.stop, "recording a failure", || {
        ctx.store.fail(job, &ctx.owner, &error, Failure::Permanent)
    })
    .await?;
    remove_checkpoint(checkpoint);
    Ok(Outcome::Failed(error))
}

async fn retry_or_fail<S: Store>(
    ctx: &Ctx<S>,
    job: &ClaimedJob,
    error: String,
    checkpoint: &Path,
) -> StoreResult<Outcome> {
    let retries = match ctx.retries.lock() {
        Ok(mut m) => {
            let n = m.entry(job.id.clone()).or_insert(0);
            *n += 1;
            *n
        }
        Err(_) => u32::MAX,
    };
    if retries > ctx.opts.max_retries {
        let msg = format!("gave up after {retries} attempts in this run: {error}");
        return fail_permanently(ctx, job, msg, checkpoint).await;
    }
    retrying(&ctx.opts, &ctx.stop, "recording a failure", || {
        ctx.store.fail(job, &ctx.owner, &error, Failure::Retry)
    })
    .await?;
    Ok(Outcome::Retry(error))
}

fn remove_checkpoint(path: &Path) {
    match std::fs::remove_file(path) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => tracing::warn!("could not remove checkpoint {}: {e}", path.display()),
    }
}

fn panic_message(e: JoinError) -> String {
    match e.try_into_panic() {
        Ok(payload) => payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into()),
        Err(e) => e.to_string(),
    }
}
