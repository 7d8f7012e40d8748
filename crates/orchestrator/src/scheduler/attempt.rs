//! One attempt of a claimed job: the engine on the blocking pool, then its outcome
//! written to the store (result, release on a stop, retry or failure) and the checkpoint
//! removed once it is no longer needed.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use oddflow_runner::{Checkpointing, Progress, RunError, RunOptions, RunResult};
use tokio::task::JoinError;

use super::{Ctx, Outcome, Slot, retrying, set_progress};
use crate::store::{ClaimedJob, Failure, Store, StoreResult};

pub(super) async fn run_job<S: Store>(
    ctx: Arc<Ctx<S>>,
    job: ClaimedJob,
    slot: Slot,
) -> StoreResult<Outcome> {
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
