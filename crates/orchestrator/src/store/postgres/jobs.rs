//! Job life cycle in PostgreSQL, statement for statement the SQLite one
//! (`../sqlite/jobs.rs`) in PostgreSQL's dialect. Claims take the next pending job with
//! `FOR UPDATE SKIP LOCKED` in the same statement that marks it running, so concurrent
//! workers never wait on each other's candidate. Heartbeats are stamped with the server's
//! clock; [`leases`] returns them shifted into the caller's clock.

use oddflow_runner::Scene;
use sqlx::Row;

use super::PgStore;
use crate::owner::{Lease, Owner, now};
use crate::store::{ClaimedJob, StoreResult};

/// The server's clock in Unix seconds.
const SERVER_NOW: &str = "EXTRACT(EPOCH FROM clock_timestamp())::DOUBLE PRECISION";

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

pub(super) use crate::store::life_cycle::{
    builds, busy, complete, definition, fail, failures, job_results, note_build, note_resumed,
    register, release, requeue, reset_failed,
};
pub(super) use crate::store::steady::{series, unsteady};
