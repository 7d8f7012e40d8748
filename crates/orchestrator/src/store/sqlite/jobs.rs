//! Job life cycle in SQLite: registration of a campaign, claims, heartbeats, results,
//! releases, failures and re-queues. Each function is one transaction; every change to a
//! running job is conditional on the owner (host, pid, start time) and attempt that
//! claimed it, and checks `rows_affected`.

use std::path::Path;

use oddflow_runner::{RunResult, Scene};
use sqlx::{Row, Sqlite, Transaction};

use super::SqliteStore;
use crate::campaign::Campaign;
use crate::hash::{fnv1a64, hex};
use crate::job::{JobSpec, Plan};
use crate::owner::{Lease, Owner, now};
use crate::store::{ClaimedJob, Failure, Registration, StoreResult};

/// Revision of a job set: hash of its sorted ids.
pub(crate) fn revision_of(jobs: &[JobSpec]) -> String {
    let mut ids: Vec<&str> = jobs.iter().map(|j| j.id.as_str()).collect();
    ids.sort_unstable();
    hex(fnv1a64(ids.join("\n").as_bytes()))
}

pub(super) async fn register(
    store: &SqliteStore,
    campaign: &Campaign,
    source: Option<&Path>,
) -> StoreResult<Registration> {
    let revision = revision_of(campaign.jobs());
    let definition = campaign.definition_json()?;
    let t = now();
    let e = || store.err("registering the campaign");
    let mut tx = store.pool.begin().await.map_err(e())?;
    sqlx::query("INSERT OR IGNORE INTO campaign_revisions (campaign, revision, definition, created_at) VALUES (?, ?, ?, ?)")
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
            "INSERT OR IGNORE INTO campaign_jobs (campaign, revision, job_id) VALUES (?, ?, ?)",
        )
        .bind(&campaign.name)
        .bind(&revision)
        .bind(&job.id)
        .execute(&mut *tx)
        .await
        .map_err(e())?;
    }
    sqlx::query(
        "INSERT INTO campaigns (name, revision, symmetry, source_file, updated_at) VALUES (?, ?, ?, ?, ?)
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
    tx: &mut Transaction<'_, Sqlite>,
    job: &JobSpec,
    t: f64,
) -> Result<u64, sqlx::Error> {
    let s = &job.scene;
    let (state, source, transform, parity) = match &job.plan {
        Plan::Run => ("pending", None, None, 1),
        Plan::Derive { source, transform } => (
            "derived",
            Some(source.as_str()),
            Some(transform.name()),
            transform.odd_parity(),
        ),
    };
    let r = sqlx::query(
        "INSERT OR IGNORE INTO jobs (id, campaign, model, variant, flow, phi, sign, seed, params_hash, scene,
                                     state, derived_from, transform, odd_parity, created_at)
         VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
    )
    .bind(&job.id)
    .bind(&job.campaign)
    .bind(s.model.name())
    .bind(s.variant())
    .bind(s.flow.name())
    .bind(s.phi)
    .bind(s.rate)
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

/// Brings an existing job in line with its plan: a derived job that must now run becomes
/// pending; a pending or failed job that can now be derived becomes derived. Running and
/// finished jobs are left alone (a real result beats a derived one).
async fn reconcile_plan(
    tx: &mut Transaction<'_, Sqlite>,
    job: &JobSpec,
) -> Result<(), sqlx::Error> {
    match &job.plan {
        Plan::Run => {
            sqlx::query(
                "UPDATE jobs SET state = 'pending', derived_from = NULL, transform = NULL, odd_parity = 1
                 WHERE id = ? AND state = 'derived'",
            )
            .bind(&job.id)
            .execute(&mut **tx)
            .await?;
        }
        Plan::Derive { source, transform } => {
            sqlx::query(
                "UPDATE jobs SET state = 'derived', derived_from = ?1, transform = ?2, odd_parity = ?3, error = NULL
                 WHERE id = ?4 AND (state IN ('pending', 'failed')
                       OR (state = 'derived' AND (derived_from IS NOT ?1 OR transform IS NOT ?2)))",
            )
            .bind(source)
            .bind(transform.name())
            .bind(transform.odd_parity())
            .bind(&job.id)
            .execute(&mut **tx)
            .await?;
        }
    }
    Ok(())
}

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

pub(super) async fn requeue(store: &SqliteStore, lease: &Lease) -> StoreResult<bool> {
    let e = || store.err("re-queueing a stale job");
    let t = now();
    let mut tx = store.pool.begin().await.map_err(e())?;
    let r = sqlx::query(
        "UPDATE jobs SET state = 'pending', heartbeat_at = NULL
         WHERE id = ? AND state = 'running' AND owner_host = ? AND owner_pid = ? AND owner_start = ?",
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
            "UPDATE attempts SET ended_at = ?, outcome = 'abandoned', detail = 'owner process gone or lease expired'
             WHERE job_id = ? AND outcome IS NULL",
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

pub(super) async fn reset_failed(store: &SqliteStore, campaign: &str) -> StoreResult<u64> {
    let r = sqlx::query(
        "UPDATE jobs SET state = 'pending', error = NULL
         WHERE campaign = ? AND state = 'failed'
           AND id IN (SELECT job_id FROM campaign_jobs cj JOIN campaigns c
                      ON c.name = cj.campaign AND c.revision = cj.revision WHERE c.name = ?)",
    )
    .bind(campaign)
    .bind(campaign)
    .execute(&store.pool)
    .await
    .map_err(store.err("resetting failed jobs"))?;
    Ok(r.rows_affected())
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

pub(super) async fn note_resumed(store: &SqliteStore, job: &ClaimedJob) -> StoreResult<()> {
    sqlx::query("UPDATE attempts SET resumed = 1 WHERE job_id = ? AND attempt = ?")
        .bind(&job.id)
        .bind(job.attempt)
        .execute(&store.pool)
        .await
        .map_err(store.err("recording a resumed attempt"))?;
    Ok(())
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

/// WHERE clause of every change that ends an attempt: the job is still running under the
/// owner and attempt that claimed it. Binds: id, host, pid, start, attempt.
const OWNED: &str = "id = ? AND state = 'running' AND owner_host = ? AND owner_pid = ? AND owner_start = ? AND attempts = ?";

async fn end_attempt(
    tx: &mut Transaction<'_, Sqlite>,
    job: &ClaimedJob,
    outcome: &str,
    detail: Option<&str>,
) -> Result<(), sqlx::Error> {
    sqlx::query("UPDATE attempts SET ended_at = ?, outcome = ?, detail = ? WHERE job_id = ? AND attempt = ?")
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
    store: &SqliteStore,
    job: &ClaimedJob,
    owner: &Owner,
    result: &RunResult,
) -> StoreResult<bool> {
    let e = || store.err("storing a result");
    let json = serde_json::to_string(result)?;
    let t = now();
    let mut tx = store.pool.begin().await.map_err(e())?;
    let sql = format!(
        "UPDATE jobs SET state = 'done', completions = completions + 1, finished_at = ?, progress = ?, error = NULL
         WHERE {OWNED}"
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
    tx: &mut Transaction<'_, Sqlite>,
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
    store: &SqliteStore,
    job: &ClaimedJob,
    owner: &Owner,
    strain: f64,
) -> StoreResult<()> {
    let detail = format!("stopped at strain {strain:.4}");
    transition(
        store,
        job,
        owner,
        "state = 'pending', heartbeat_at = NULL, progress = ?",
        Some(strain),
        None,
        "interrupted",
        &detail,
    )
    .await
}

pub(super) async fn fail(
    store: &SqliteStore,
    job: &ClaimedJob,
    owner: &Owner,
    error: &str,
    failure: Failure,
) -> StoreResult<()> {
    let (set, outcome) = match failure {
        Failure::Permanent => (
            "state = 'failed', finished_at = ?, heartbeat_at = NULL",
            "failed",
        ),
        Failure::Retry => (
            "state = 'pending', finished_at = ?, heartbeat_at = NULL",
            "retry",
        ),
    };
    let sql_set = format!("{set}, error = ?");
    transition(
        store,
        job,
        owner,
        &sql_set,
        Some(now()),
        Some(error),
        outcome,
        error,
    )
    .await
}

/// One owned state change: `UPDATE jobs SET <set> WHERE <owned>` plus the attempt's end.
/// `set` has up to two placeholders, bound to `value` then `text`.
#[allow(clippy::too_many_arguments)]
async fn transition(
    store: &SqliteStore,
    job: &ClaimedJob,
    owner: &Owner,
    set: &str,
    value: Option<f64>,
    text: Option<&str>,
    outcome: &str,
    detail: &str,
) -> StoreResult<()> {
    let e = || store.err("updating a job");
    let mut tx = store.pool.begin().await.map_err(e())?;
    let sql = format!("UPDATE jobs SET {set} WHERE {OWNED}");
    let mut q = sqlx::query(sqlx::AssertSqlSafe(sql));
    if let Some(v) = value {
        q = q.bind(v);
    }
    if let Some(t) = text {
        q = q.bind(t.to_owned());
    }
    let r = q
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
