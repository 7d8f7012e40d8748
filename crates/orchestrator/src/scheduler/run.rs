//! Running a campaign, or serving registered campaigns as a worker: set-up, the claim
//! loop and the heartbeat, and the counts of what was done.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use super::claim::{claim_loop, heartbeat_loop, requeue_stale};
use super::{Ctx, Reporter, RunReport, RunnerOptions, retrying};
use crate::campaign::Campaign;
use crate::error::OrchestratorError;
use crate::owner::Owner;
use crate::store::{Registration, Store, StoreResult};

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
        if let Some(w) = crate::text::new_build_warning(s, build) {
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
