//! Job life cycle in PostgreSQL, statement for statement the SQLite one
//! (`../sqlite/jobs.rs`) in PostgreSQL's dialect. Claims take the next pending job with
//! `FOR UPDATE SKIP LOCKED` in the same statement that marks it running, so concurrent
//! workers never wait on each other's candidate. Heartbeats are stamped with the server's
//! clock; [`leases`] returns them shifted into the caller's clock.

use std::path::Path;

use oddflow_runner::{RunResult, Scene};
use sqlx::{Postgres, Row, Transaction};

use super::PgStore;
use crate::campaign::Campaign;
use crate::job::{JobSpec, Plan};
use crate::owner::{Lease, Owner, now};
use crate::store::sqlite::revision_of;
use crate::store::{ClaimedJob, Failure, Registration, StoreResult};

/// The server's clock in Unix seconds.
const SERVER_NOW: &str = "EXTRACT(EPOCH FROM clock_timestamp())::DOUBLE PRECISION";

pub(super) async fn register(
    store: &PgStore,
    campaign: &Campaign,
    source: Option<&Path>,
) -> StoreResult<Registration> {
    let revision = revision_of(campaign.jobs());
    let definition = campaign.definition_json()?;
    let t = now();
    let e = || store.err("registering the campaign");
    let mut tx = store.pool.begin().await.map_err(e())?;
    // One registration at a time: two hosts registering the same campaign at once would
    // otherwise race on the campaign row.
    sqlx::query("LOCK TABLE campaigns IN SHARE ROW EXCLUSIVE MODE")
        .execute(&mut *tx)
        .await
        .map_err(e())?;
    sqlx::query(
        "INSERT INTO campaign_revisions (campaign, revision, definition, created_at) VALUES ($1, $2, $3, $4)
         ON CONFLICT DO NOTHING",
    )
    .bind(&campaign.name)
    .bind(&revision)
    .bind(&definition)
    .bind(t)
    .execute(&mut *tx)
    .await
    .map_err(e())?;
    let mut inserted = 0;
    for job in campaign.jobs() {
        inserted += insert_job(&mut tx, job, t).await.map_err(e())?;
        reconcile_plan(&mut tx, job).await.map_err(e())?;
        sqlx::query(
            "INSERT INTO campaign_jobs (campaign, revision, job_id) VALUES ($1, $2, $3) ON CONFLICT DO NOTHING",
        )
        .bind(&campaign.name)
        .bind(&revision)
        .bind(&job.id)
        .execute(&mut *tx)
        .await
        .map_err(e())?;
    }
    sqlx::query(
        "INSERT INTO campaigns (name, revision, symmetry, source_file, updated_at) VALUES ($1, $2, $3, $4, $5)
         ON CONFLICT (name) DO UPDATE SET revision = excluded.revision, symmetry = excluded.symmetry,
             source_file = excluded.source_file, updated_at = excluded.updated_at
         WHERE campaigns.revision <> excluded.revision OR campaigns.symmetry <> excluded.symmetry",
    )
    .bind(&campaign.name)
    .bind(&revision)
    .bind(campaign.symmetry.name())
    .bind(source.map(|p| p.display().to_string()))
    .bind(t)
    .execute(&mut *tx)
    .await
    .map_err(e())?;
    tx.commit().await.map_err(e())?;
    Ok(Registration {
        revision,
        jobs: campaign.jobs().len(),
        inserted,
    })
}

async fn insert_job(
    tx: &mut Transaction<'_, Postgres>,
    job: &JobSpec,
    t: f64,
) -> Result<u64, sqlx::Error> {
    let s = &job.scene;
    let (state, source, transform, parity) = match &job.plan {
        Plan::Run => ("pending", None, None, 1_i64),
        Plan::Derive { source, transform } => (
            "derived",
            Some(source.as_str()),
            Some(transform.name()),
            i64::from(transform.odd_parity()),
        ),
    };
    let r = sqlx::query(
        "INSERT INTO jobs (id, campaign, model, variant, flow, phi, sign, seed, params_hash, scene,
                           state, derived_from, transform, odd_parity, created_at)
         VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15)
         ON CONFLICT DO NOTHING",
    )
    .bind(&job.id)
    .bind(&job.campaign)
    .bind(s.model.name())
    .bind(s.variant())
    .bind(s.flow.name())
    .bind(s.phi)
    .bind(i64::from(s.rate))
    .bind(s.seed as i64)
    .bind(&job.params_hash)
    .bind(&job.scene_json)
    .bind(state)
    .bind(source)
    .bind(transform)
    .bind(parity)
    .bind(t)
    .execute(&mut **tx)
    .await?;
    Ok(r.rows_affected())
}

async fn reconcile_plan(
    tx: &mut Transaction<'_, Postgres>,
    job: &JobSpec,
) -> Result<(), sqlx::Error> {
    match &job.plan {
        Plan::Run => {
            sqlx::query(
                "UPDATE jobs SET state = 'pending', derived_from = NULL, transform = NULL, odd_parity = 1
                 WHERE id = $1 AND state = 'derived'",
            )
            .bind(&job.id)
            .execute(&mut **tx)
            .await?;
        }
        Plan::Derive { source, transform } => {
            sqlx::query(
                "UPDATE jobs SET state = 'derived', derived_from = $1, transform = $2, odd_parity = $3, error = NULL
                 WHERE id = $4 AND (state IN ('pending', 'failed')
                       OR (state = 'derived' AND (derived_from IS DISTINCT FROM $1 OR transform IS DISTINCT FROM $2)))",
            )
            .bind(source)
            .bind(transform.name())
            .bind(i64::from(transform.odd_parity()))
            .bind(&job.id)
            .execute(&mut **tx)
            .await?;
        }
    }
    Ok(())
}

pub(super) async fn leases(store: &PgStore) -> StoreResult<Vec<Lease>> {
    let e = || store.err("reading running jobs");
    let sql = format!(
        "SELECT id, owner_host, owner_pid, owner_start, {SERVER_NOW} - heartbeat_at AS age
         FROM jobs WHERE state = 'running' ORDER BY ord"
    );
    let rows = sqlx::query(sqlx::AssertSqlSafe(sql))
        .fetch_all(&store.pool)
        .await
        .map_err(e())?;
    let t = now();
    rows.iter()
        .map(|r| lease_of(r, "id", t))
        .collect::<Result<Vec<_>, sqlx::Error>>()
        .map_err(e())
}

/// A lease from a row with owner columns and `age` (seconds since the heartbeat, in the
/// server's clock), with the heartbeat shifted into this process's clock `t`.
pub(super) fn lease_of(r: &sqlx::postgres::PgRow, id: &str, t: f64) -> Result<Lease, sqlx::Error> {
    Ok(Lease {
        job_id: r.try_get(id)?,
        owner: Owner {
            host: r
                .try_get::<Option<String>, _>("owner_host")?
                .unwrap_or_default(),
            pid: r.try_get::<Option<i64>, _>("owner_pid")?.unwrap_or(0) as u32,
            start: r.try_get::<Option<i64>, _>("owner_start")?.unwrap_or(0) as u64,
        },
        heartbeat_at: r
            .try_get::<Option<f64>, _>("age")?
            .map_or(0.0, |age| t - age),
    })
}

pub(super) async fn requeue(store: &PgStore, lease: &Lease) -> StoreResult<bool> {
    let e = || store.err("re-queueing a stale job");
    let t = now();
    let mut tx = store.pool.begin().await.map_err(e())?;
    let r = sqlx::query(
        "UPDATE jobs SET state = 'pending', heartbeat_at = NULL
         WHERE id = $1 AND state = 'running' AND owner_host = $2 AND owner_pid = $3 AND owner_start = $4",
    )
    .bind(&lease.job_id)
    .bind(&lease.owner.host)
    .bind(i64::from(lease.owner.pid))
    .bind(lease.owner.start as i64)
    .execute(&mut *tx)
    .await
    .map_err(e())?;
    if r.rows_affected() == 1 {
        sqlx::query(
            "UPDATE attempts SET ended_at = $1, outcome = 'abandoned', detail = 'owner process gone or lease expired'
             WHERE job_id = $2 AND outcome IS NULL",
        )
        .bind(t)
        .bind(&lease.job_id)
        .execute(&mut *tx)
        .await
        .map_err(e())?;
    }
    tx.commit().await.map_err(e())?;
    Ok(r.rows_affected() == 1)
}

pub(super) async fn reset_failed(store: &PgStore, campaign: &str) -> StoreResult<u64> {
    let r = sqlx::query(
        "UPDATE jobs SET state = 'pending', error = NULL
         WHERE campaign = $1 AND state = 'failed'
           AND id IN (SELECT job_id FROM campaign_jobs cj JOIN campaigns c
                      ON c.name = cj.campaign AND c.revision = cj.revision WHERE c.name = $1)",
    )
    .bind(campaign)
    .execute(&store.pool)
    .await
    .map_err(store.err("resetting failed jobs"))?;
    Ok(r.rows_affected())
}

/// Claims the next pending job (lowest seed first, then insertion order, as in SQLite)
/// in one statement; rows other workers are claiming are skipped, not waited for. The
/// membership test is a primary-key probe per candidate (the current revision looked up
/// once), so the plan walks the pending index and stays at about a millisecond however
/// stale the table statistics are; a semi-join against every member of the campaign
/// cost 7-10 ms per claim at 3 200 jobs.
pub(super) async fn claim(
    store: &PgStore,
    campaign: &str,
    owner: &Owner,
    worker: &str,
) -> StoreResult<Option<ClaimedJob>> {
    let e = || store.err("claiming a job");
    let t = now();
    let mut tx = store.pool.begin().await.map_err(e())?;
    let sql = format!(
        "WITH next AS (
             SELECT j.id FROM jobs j
             WHERE j.campaign = $1 AND j.state = 'pending'
               AND EXISTS (SELECT 1 FROM campaign_jobs cj
                           WHERE cj.campaign = $1 AND cj.job_id = j.id
                             AND cj.revision = (SELECT c.revision FROM campaigns c WHERE c.name = $1))
             ORDER BY j.seed, j.ord LIMIT 1
             FOR UPDATE OF j SKIP LOCKED)
         UPDATE jobs SET state = 'running', attempts = jobs.attempts + 1, worker = $2, owner_host = $3,
                         owner_pid = $4, owner_start = $5, started_at = $6, heartbeat_at = {SERVER_NOW},
                         finished_at = NULL
         FROM next WHERE jobs.id = next.id
         RETURNING jobs.id, jobs.scene, jobs.attempts"
    );
    let row = sqlx::query(sqlx::AssertSqlSafe(sql))
        .bind(campaign)
        .bind(worker)
        .bind(&owner.host)
        .bind(i64::from(owner.pid))
        .bind(owner.start as i64)
        .bind(t)
        .fetch_optional(&mut *tx)
        .await
        .map_err(e())?;
    let Some(row) = row else {
        tx.rollback().await.map_err(e())?;
        return Ok(None);
    };
    let id: String = row.try_get("id").map_err(e())?;
    let scene_json: String = row.try_get("scene").map_err(e())?;
    let attempt: i64 = row.try_get("attempts").map_err(e())?;
    sqlx::query(
        "INSERT INTO attempts (job_id, attempt, worker, owner_host, owner_pid, owner_start, started_at)
         VALUES ($1, $2, $3, $4, $5, $6, $7)",
    )
    .bind(&id)
    .bind(attempt)
    .bind(worker)
    .bind(&owner.host)
    .bind(i64::from(owner.pid))
    .bind(owner.start as i64)
    .bind(t)
    .execute(&mut *tx)
    .await
    .map_err(e())?;
    let scene = match Scene::from_stored_json(&scene_json) {
        Ok(s) => s,
        Err(err) => {
            tx.rollback().await.map_err(e())?;
            return Err(store.corrupt(format!("job {id}: scene does not parse: {err}")));
        }
    };
    tx.commit().await.map_err(e())?;
    Ok(Some(ClaimedJob {
        id,
        scene,
        attempt,
        worker: worker.to_owned(),
    }))
}

pub(super) async fn note_resumed(store: &PgStore, job: &ClaimedJob) -> StoreResult<()> {
    sqlx::query("UPDATE attempts SET resumed = 1 WHERE job_id = $1 AND attempt = $2")
        .bind(&job.id)
        .bind(job.attempt)
        .execute(&store.pool)
        .await
        .map_err(store.err("recording a resumed attempt"))?;
    Ok(())
}

pub(super) async fn heartbeat(
    store: &PgStore,
    owner: &Owner,
    progress: &[(String, f64)],
) -> StoreResult<()> {
    let e = || store.err("refreshing leases");
    let ids: Vec<&str> = progress.iter().map(|(id, _)| id.as_str()).collect();
    let strains: Vec<f64> = progress.iter().map(|(_, s)| *s).collect();
    let sql = format!(
        "UPDATE jobs SET heartbeat_at = {SERVER_NOW}, progress = v.strain
         FROM (SELECT UNNEST($1::TEXT[]) AS id, UNNEST($2::DOUBLE PRECISION[]) AS strain) v
         WHERE jobs.id = v.id AND jobs.state = 'running' AND jobs.owner_host = $3
           AND jobs.owner_pid = $4 AND jobs.owner_start = $5"
    );
    sqlx::query(sqlx::AssertSqlSafe(sql))
        .bind(&ids)
        .bind(&strains)
        .bind(&owner.host)
        .bind(i64::from(owner.pid))
        .bind(owner.start as i64)
        .execute(&store.pool)
        .await
        .map_err(e())?;
    Ok(())
}

/// WHERE clause of every change that ends an attempt, with placeholders from `$k` on:
/// id, host, pid, start, attempt.
fn owned(k: usize) -> String {
    format!(
        "id = ${k} AND state = 'running' AND owner_host = ${} AND owner_pid = ${} AND owner_start = ${} AND attempts = ${}",
        k + 1,
        k + 2,
        k + 3,
        k + 4
    )
}

async fn end_attempt(
    tx: &mut Transaction<'_, Postgres>,
    job: &ClaimedJob,
    outcome: &str,
    detail: Option<&str>,
) -> Result<(), sqlx::Error> {
    sqlx::query(
        "UPDATE attempts SET ended_at = $1, outcome = $2, detail = $3 WHERE job_id = $4 AND attempt = $5",
    )
    .bind(now())
    .bind(outcome)
    .bind(detail)
    .bind(&job.id)
    .bind(job.attempt)
    .execute(&mut **tx)
    .await?;
    Ok(())
}

pub(super) async fn complete(
    store: &PgStore,
    job: &ClaimedJob,
    owner: &Owner,
    result: &RunResult,
) -> StoreResult<bool> {
    let e = || store.err("storing a result");
    let json = serde_json::to_string(result)?;
    let t = now();
    let mut tx = store.pool.begin().await.map_err(e())?;
    let sql = format!(
        "UPDATE jobs SET state = 'done', completions = completions + 1, finished_at = $1, progress = $2, error = NULL
         WHERE {}",
        owned(3)
    );
    let r = sqlx::query(sqlx::AssertSqlSafe(sql))
        .bind(t)
        .bind(result.strain)
        .bind(&job.id)
        .bind(&owner.host)
        .bind(i64::from(owner.pid))
        .bind(owner.start as i64)
        .bind(job.attempt)
        .execute(&mut *tx)
        .await
        .map_err(e())?;
    if r.rows_affected() != 1 {
        tx.rollback().await.map_err(e())?;
        return Ok(false);
    }
    insert_result(&mut tx, &job.id, result, &json, t)
        .await
        .map_err(e())?;
    end_attempt(&mut tx, job, "done", None).await.map_err(e())?;
    tx.commit().await.map_err(e())?;
    Ok(true)
}

async fn insert_result(
    tx: &mut Transaction<'_, Postgres>,
    id: &str,
    r: &RunResult,
    json: &str,
    t: f64,
) -> Result<(), sqlx::Error> {
    crate::store::bind_result!(sqlx::query(crate::store::INSERT_RESULT_SQL), id, r, json, t)
        .execute(&mut **tx)
        .await?;
    Ok(())
}

pub(super) async fn release(
    store: &PgStore,
    job: &ClaimedJob,
    owner: &Owner,
    strain: f64,
) -> StoreResult<()> {
    let detail = format!("stopped at strain {strain:.4}");
    let set = "state = 'pending', heartbeat_at = NULL, progress = $1, error = COALESCE($2, error)";
    transition(store, job, owner, set, strain, None, "interrupted", &detail).await
}

pub(super) async fn fail(
    store: &PgStore,
    job: &ClaimedJob,
    owner: &Owner,
    error: &str,
    failure: Failure,
) -> StoreResult<()> {
    let (set, outcome) = match failure {
        Failure::Permanent => (
            "state = 'failed', finished_at = $1, heartbeat_at = NULL, error = $2",
            "failed",
        ),
        Failure::Retry => (
            "state = 'pending', finished_at = $1, heartbeat_at = NULL, error = $2",
            "retry",
        ),
    };
    transition(store, job, owner, set, now(), Some(error), outcome, error).await
}

/// One owned state change: `UPDATE jobs SET <set> WHERE <owned>` plus the attempt's end.
/// `set` uses `$1` (bound to `value`) and `$2` (bound to `text`).
#[allow(clippy::too_many_arguments)]
async fn transition(
    store: &PgStore,
    job: &ClaimedJob,
    owner: &Owner,
    set: &str,
    value: f64,
    text: Option<&str>,
    outcome: &str,
    detail: &str,
) -> StoreResult<()> {
    let e = || store.err("updating a job");
    let mut tx = store.pool.begin().await.map_err(e())?;
    let sql = format!("UPDATE jobs SET {set} WHERE {}", owned(3));
    let r = sqlx::query(sqlx::AssertSqlSafe(sql))
        .bind(value)
        .bind(text)
        .bind(&job.id)
        .bind(&owner.host)
        .bind(i64::from(owner.pid))
        .bind(owner.start as i64)
        .bind(job.attempt)
        .execute(&mut *tx)
        .await
        .map_err(e())?;
    if r.rows_affected() == 1 {
        end_attempt(&mut tx, job, outcome, Some(detail))
            .await
            .map_err(e())?;
    } else {
        tracing::warn!(job = %job.id, "job was re-queued by another process before its {outcome} was recorded");
    }
    tx.commit().await.map_err(e())?;
    Ok(())
}
