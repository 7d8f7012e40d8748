//! The changes that end or revive an attempt: re-queueing a stale job, resetting failed
//! jobs, noting a resumed attempt and its build, and the owned changes (complete, release,
//! fail). Each is one transaction; every change to a running job is conditional on the
//! owner (host, pid, start time) and attempt that claimed it, and checks the rows changed.

use oddflow_runner::RunResult;
use sqlx::Transaction;

use crate::owner::{Lease, Owner, now};
use crate::store::sql::{Backend, Sql, Stmt, query};
use crate::store::{ClaimedJob, Failure, StoreResult};

/// Puts a running job back to `pending` if it still has the owner of `lease`, ending its
/// attempt as abandoned; whether it did.
pub(crate) async fn requeue<S: Backend>(store: &S, lease: &Lease) -> StoreResult<bool> {
    let e = || store.err("re-queueing a stale job");
    let t = now();
    let mut tx = store.pool().begin().await.map_err(e())?;
    let n = query::<S::Db>(include_str!("../queries/requeue.sql"))
        .bind(&lease.job_id)
        .bind(&lease.owner.host)
        .bind(i64::from(lease.owner.pid))
        .bind(lease.owner.start as i64)
        .execute(&mut *tx)
        .await
        .map_err(e())?;
    if n == 1 {
        query::<S::Db>(include_str!("../queries/abandon_attempt.sql"))
            .bind(t)
            .bind(&lease.job_id)
            .execute(&mut *tx)
            .await
            .map_err(e())?;
    }
    tx.commit().await.map_err(e())?;
    Ok(n == 1)
}

/// Puts the failed jobs of a campaign's current revision back to `pending`; how many.
pub(crate) async fn reset_failed<S: Backend>(store: &S, campaign: &str) -> StoreResult<u64> {
    query::<S::Db>(include_str!("../queries/reset_failed.sql"))
        .bind(campaign)
        .execute_on(store.pool())
        .await
        .map_err(store.err("resetting failed jobs"))
}

/// Records that an attempt resumed from a checkpoint.
pub(crate) async fn note_resumed<S: Backend>(store: &S, job: &ClaimedJob) -> StoreResult<()> {
    query::<S::Db>(include_str!("../queries/note_resumed.sql"))
        .bind(&job.id)
        .bind(job.attempt)
        .execute_on(store.pool())
        .await
        .map_err(store.err("recording a resumed attempt"))?;
    Ok(())
}

/// Records the build that runs an attempt.
pub(crate) async fn note_build<S: Backend>(
    store: &S,
    job: &ClaimedJob,
    build: &str,
) -> StoreResult<()> {
    query::<S::Db>(include_str!("../queries/note_build.sql"))
        .bind(build)
        .bind(&job.id)
        .bind(job.attempt)
        .execute_on(store.pool())
        .await
        .map_err(store.err("recording the build of an attempt"))?;
    Ok(())
}

/// Binds the owned job (`$3..$7` of the owned changes): id, host, pid, start, attempt.
fn owned<DB: Sql>(q: Stmt<DB>, job: &ClaimedJob, owner: &Owner) -> Stmt<DB> {
    q.bind(&job.id)
        .bind(&owner.host)
        .bind(i64::from(owner.pid))
        .bind(owner.start as i64)
        .bind(job.attempt)
}

async fn end_attempt<DB: Sql>(
    tx: &mut Transaction<'_, DB>,
    job: &ClaimedJob,
    outcome: &str,
    detail: Option<&str>,
) -> Result<(), sqlx::Error> {
    query::<DB>(include_str!("../queries/end_attempt.sql"))
        .bind(now())
        .bind(outcome)
        .bind(detail)
        .bind(&job.id)
        .bind(job.attempt)
        .execute(&mut **tx)
        .await?;
    Ok(())
}

/// Stores a job's result if `owner` still holds the attempt; whether it did.
pub(crate) async fn complete<S: Backend>(
    store: &S,
    job: &ClaimedJob,
    owner: &Owner,
    result: &RunResult,
) -> StoreResult<bool> {
    let e = || store.err("storing a result");
    let json = serde_json::to_string(result)?;
    let t = now();
    let mut tx = store.pool().begin().await.map_err(e())?;
    let q = query::<S::Db>(include_str!("../queries/complete.sql"))
        .bind(t)
        .bind(result.strain);
    let n = owned(q, job, owner).execute(&mut *tx).await.map_err(e())?;
    if n != 1 {
        tx.rollback().await.map_err(e())?;
        return Ok(false);
    }
    insert_result(&mut tx, &job.id, result, &json, t)
        .await
        .map_err(e())?;
    query::<S::Db>(include_str!("../queries/result_build.sql"))
        .bind(&job.id)
        .bind(job.attempt)
        .execute(&mut *tx)
        .await
        .map_err(e())?;
    end_attempt(&mut tx, job, "done", None).await.map_err(e())?;
    tx.commit().await.map_err(e())?;
    Ok(true)
}

async fn insert_result<DB: Sql>(
    tx: &mut Transaction<'_, DB>,
    id: &str,
    r: &RunResult,
    json: &str,
    t: f64,
) -> Result<(), sqlx::Error> {
    let q = query::<DB>(include_str!("../queries/insert_result.sql")).bind(id);
    bind_result(q, r, json, t).execute(&mut **tx).await?;
    if let Some(series) = &r.series {
        query::<DB>(include_str!("../queries/insert_series.sql"))
            .bind(id)
            .bind(i64::from(oddflow_runner::series::SERIES_FORMAT))
            .bind(series.encode())
            .execute(&mut **tx)
            .await?;
    }
    Ok(())
}

/// Binds a `RunResult`, its JSON and the commit time to `insert_result.sql` (`$2..$31`).
fn bind_result<DB: Sql>(q: Stmt<DB>, r: &RunResult, json: &str, t: f64) -> Stmt<DB> {
    let steady = r.steady_state.as_ref();
    q.bind(r.eta)
        .bind(r.eta_se)
        .bind(r.lambda)
        .bind(r.lambda_se)
        .bind(r.lambda_over_eta)
        .bind(r.lambda_over_eta_se)
        .bind(r.theta)
        .bind(r.n1)
        .bind(r.psi1)
        .bind(r.p)
        .bind(r.sxx)
        .bind(r.sxy)
        .bind(r.syy)
        .bind(r.z)
        .bind(r.stuck_fraction)
        .bind(r.max_overlap)
        .bind(r.max_stretch)
        .bind(r.kn)
        .bind(r.kt)
        .bind(r.steps as i64)
        .bind(r.strain)
        .bind(r.average_from)
        .bind(r.samples as i64)
        .bind(r.wall_seconds)
        .bind(json)
        .bind(t)
        .bind(steady.map(|s| i64::from(s.steady)))
        .bind(steady.map(|s| s.from_strain))
        .bind(
            steady
                .map(|s| s.statistical_inefficiency)
                .filter(|v| v.is_finite()),
        )
        .bind(
            steady
                .map(|s| s.effective_samples)
                .filter(|v| v.is_finite()),
        )
}

/// Puts a job its owner stopped back to `pending`, keeping its progress.
pub(crate) async fn release<S: Backend>(
    store: &S,
    job: &ClaimedJob,
    owner: &Owner,
    strain: f64,
) -> StoreResult<()> {
    let detail = format!("stopped at strain {strain:.4}");
    let q = query::<S::Db>(include_str!("../queries/release.sql"))
        .bind(strain)
        .bind(None::<&str>);
    transition(store, job, owner, q, "interrupted", &detail).await
}

/// Marks a job failed (permanently, or to be retried).
pub(crate) async fn fail<S: Backend>(
    store: &S,
    job: &ClaimedJob,
    owner: &Owner,
    error: &str,
    failure: Failure,
) -> StoreResult<()> {
    let (sql, outcome) = match failure {
        Failure::Permanent => (include_str!("../queries/fail.sql"), "failed"),
        Failure::Retry => (include_str!("../queries/retry.sql"), "retry"),
    };
    let q = query::<S::Db>(sql).bind(now()).bind(Some(error));
    transition(store, job, owner, q, outcome, error).await
}

/// One owned state change (`q`, its `$1` and `$2` bound, the owned job still to bind)
/// plus the attempt's end.
async fn transition<S: Backend>(
    store: &S,
    job: &ClaimedJob,
    owner: &Owner,
    q: Stmt<S::Db>,
    outcome: &str,
    detail: &str,
) -> StoreResult<()> {
    let e = || store.err("updating a job");
    let mut tx = store.pool().begin().await.map_err(e())?;
    let n = owned(q, job, owner).execute(&mut *tx).await.map_err(e())?;
    if n == 1 {
        end_attempt(&mut tx, job, outcome, Some(detail))
            .await
            .map_err(e())?;
    } else {
        tracing::warn!(job = %job.id, "job was re-queued by another process before its {outcome} was recorded");
    }
    tx.commit().await.map_err(e())?;
    Ok(())
}
