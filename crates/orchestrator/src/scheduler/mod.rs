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
//! Workers ([`run_worker`](run::run_worker)) serve campaigns that are already registered,
//! on any number of hosts sharing one database. They ride out a database that restarts or a network that
//! drops (transient errors are retried for [`RunnerOptions::db_retry`]), re-queue jobs
//! whose lease ran out, and by default stay until their campaign has neither pending nor
//! running jobs, so that a job orphaned by a dead host is picked up by a live one.
//!
//! The vocabulary (options, outcomes, the report, the [`Reporter`] of events) and the
//! context shared by a run's tasks are here; `run` drives a campaign or a worker,
//! `claim` claims jobs into worker slots and keeps the leases alive, `attempt` runs
//! one claimed job and records how it ended.

mod attempt;
mod claim;
pub(crate) mod run;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use oddflow_runner::Progress;
use tokio::sync::OwnedSemaphorePermit;

use crate::engine::Engine;
use crate::owner::Owner;
use crate::store::{ClaimedJob, Registration, StoreResult};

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

/// Receives the events of a campaign run. Called from async tasks and from the engine's
/// blocking threads.
pub trait Reporter: Send + Sync {
    /// The run starts: `to_run` jobs are to be simulated in total, `done` of them have
    /// already finished (done or failed).
    fn begin(&self, campaign: &str, to_run: u64, done: u64);
    /// A worker slot starts a job.
    fn job_started(&self, slot: usize, job: &ClaimedJob, resumed: bool);
    /// The engine reports progress.
    fn job_progress(&self, slot: usize, progress: &Progress);
    /// A job attempt ended.
    fn job_finished(&self, slot: usize, job: &ClaimedJob, outcome: &Outcome);
    /// The run ends.
    fn end(&self);
}

/// What the tasks of one run share.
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

/// Sets (or, with `None`, clears) the strain a running job has reached.
fn set_progress(map: &Mutex<HashMap<String, f64>>, id: &str, strain: Option<f64>) {
    if let Ok(mut m) = map.lock() {
        match strain {
            Some(s) => m.insert(id.to_owned(), s),
            None => m.remove(id),
        };
    }
}
