//! Claiming jobs into worker slots (at most `workers` at once), and the heartbeat that
//! keeps this process's leases alive and re-queues the jobs of dead ones.

use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use tokio::sync::Semaphore;
use tokio::task::{JoinError, JoinSet};

use super::attempt::run_job;
use super::{Ctx, Outcome, Slot, retrying};
use crate::error::OrchestratorError;
use crate::owner::{Owner, now};
use crate::store::{Store, StoreResult};

/// Re-queues running jobs whose owner is gone; returns how many.
pub(super) async fn requeue_stale<S: Store>(
    store: &S,
    owner: &Owner,
    timeout: Duration,
) -> StoreResult<u64> {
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

pub(super) async fn heartbeat_loop<S: Store>(ctx: Arc<Ctx<S>>) {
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
pub(super) async fn claim_loop<S: Store>(
    ctx: &Arc<Ctx<S>>,
    campaign: &str,
) -> StoreResult<(u64, u64)> {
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
