//! Job life cycle in SQLite: claims, heartbeats and leases; registration, results,
//! releases, failures and re-queues are the shared functions of `store::life_cycle`,
//! re-exported here. Each function is one transaction; every change to a running job is
//! conditional on the owner (host, pid, start time) and attempt that claimed it, and
//! checks `rows_affected`.

use oddflow_runner::Scene;
use sqlx::Row;

use super::SqliteStore;
use crate::owner::{Lease, Owner, now};
use crate::store::{ClaimedJob, StoreResult};

pub(super) async fn leases(store: &SqliteStore) -> StoreResult<Vec<Lease>> {
    let e = || store.err("reading running jobs");
    let rows = sqlx::query(
        "SELECT id, owner_host, owner_pid, owner_start, heartbeat_at FROM jobs WHERE state = 'running' ORDER BY rowid",
    )
    .fetch_all(&store.pool)
    .await
    .map_err(e())?;
    rows.iter()
        .map(|r| {
            Ok(Lease {
                job_id: r.try_get("id")?,
                owner: Owner {
                    host: r
                        .try_get::<Option<String>, _>("owner_host")?
                        .unwrap_or_default(),
                    pid: r.try_get::<Option<i64>, _>("owner_pid")?.unwrap_or(0) as u32,
                    start: r.try_get::<Option<i64>, _>("owner_start")?.unwrap_or(0) as u64,
                },
                heartbeat_at: r.try_get::<Option<f64>, _>("heartbeat_at")?.unwrap_or(0.0),
            })
        })
        .collect::<Result<Vec<_>, sqlx::Error>>()
        .map_err(e())
}

pub(super) async fn claim(
    store: &SqliteStore,
    campaign: &str,
    owner: &Owner,
    worker: &str,
) -> StoreResult<Option<ClaimedJob>> {
    // A lost race (another process claimed the candidate first) just tries the next one.
    loop {
        let Some((id, scene_json)) = next_pending(store, campaign).await? else {
            return Ok(None);
        };
        let scene = Scene::from_stored_json(&scene_json)
            .map_err(|e| store.corrupt(format!("job {id}: scene does not parse: {e}")))?;
        if let Some(attempt) = try_claim(store, &id, owner, worker).await? {
            return Ok(Some(ClaimedJob {
                id,
                scene,
                attempt,
                worker: worker.to_owned(),
            }));
        }
    }
}

/// The next pending job of a campaign: lowest seed first, then grid order, so that a
/// campaign stopped part-way has every state point at its first seeds rather than some
/// state points at all of them.
async fn next_pending(
    store: &SqliteStore,
    campaign: &str,
) -> StoreResult<Option<(String, String)>> {
    let row = sqlx::query(
        "SELECT j.id, j.scene FROM jobs j
         WHERE j.campaign = ?1 AND j.state = 'pending'
           AND j.id IN (SELECT cj.job_id FROM campaign_jobs cj JOIN campaigns c
                        ON c.name = cj.campaign AND c.revision = cj.revision WHERE c.name = ?1)
         ORDER BY j.seed, j.rowid LIMIT 1",
    )
    .bind(campaign)
    .fetch_optional(&store.pool)
    .await
    .map_err(store.err("looking for a pending job"))?;
    row.map(|r| Ok((r.try_get("id")?, r.try_get("scene")?)))
        .transpose()
        .map_err(store.err("looking for a pending job"))
}

/// The conditional UPDATE of a claim; `None` when another worker was first.
async fn try_claim(
    store: &SqliteStore,
    id: &str,
    owner: &Owner,
    worker: &str,
) -> StoreResult<Option<i64>> {
    let e = || store.err("claiming a job");
    let t = now();
    let mut tx = store.pool.begin().await.map_err(e())?;
    let r = sqlx::query(
        "UPDATE jobs SET state = 'running', attempts = attempts + 1, worker = ?, owner_host = ?, owner_pid = ?,
                         owner_start = ?, started_at = ?, heartbeat_at = ?, finished_at = NULL
         WHERE id = ? AND state = 'pending'",
    )
    .bind(worker)
    .bind(&owner.host)
    .bind(i64::from(owner.pid))
    .bind(owner.start as i64)
    .bind(t)
    .bind(t)
    .bind(id)
    .execute(&mut *tx)
    .await
    .map_err(e())?;
    if r.rows_affected() != 1 {
        tx.rollback().await.map_err(e())?;
        return Ok(None);
    }
    let attempt: i64 = sqlx::query_scalar("SELECT attempts FROM jobs WHERE id = ?")
        .bind(id)
        .fetch_one(&mut *tx)
        .await
        .map_err(e())?;
    sqlx::query(
        "INSERT INTO attempts (job_id, attempt, worker, owner_host, owner_pid, owner_start, started_at)
         VALUES (?, ?, ?, ?, ?, ?, ?)",
    )
    .bind(id)
    .bind(attempt)
    .bind(worker)
    .bind(&owner.host)
    .bind(i64::from(owner.pid))
    .bind(owner.start as i64)
    .bind(t)
    .execute(&mut *tx)
    .await
    .map_err(e())?;
    tx.commit().await.map_err(e())?;
    Ok(Some(attempt))
}

pub(super) async fn heartbeat(
    store: &SqliteStore,
    owner: &Owner,
    progress: &[(String, f64)],
) -> StoreResult<()> {
    let e = || store.err("refreshing leases");
    let t = now();
    let mut tx = store.pool.begin().await.map_err(e())?;
    for (id, strain) in progress {
        sqlx::query(
            "UPDATE jobs SET heartbeat_at = ?, progress = ?
             WHERE id = ? AND state = 'running' AND owner_host = ? AND owner_pid = ? AND owner_start = ?",
        )
        .bind(t)
        .bind(strain)
        .bind(id)
        .bind(&owner.host)
        .bind(i64::from(owner.pid))
        .bind(owner.start as i64)
        .execute(&mut *tx)
        .await
        .map_err(e())?;
    }
    tx.commit().await.map_err(e())?;
    Ok(())
}

pub(super) use crate::store::life_cycle::{
    builds, busy, complete, definition, fail, failures, job_results, note_build, note_resumed,
    register, release, requeue, reset_failed,
};
pub(super) use crate::store::steady::{series, unsteady};
