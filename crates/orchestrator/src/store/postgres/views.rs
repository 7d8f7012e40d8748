//! Reading the views in PostgreSQL: the same queries as `../sqlite/views.rs` (the view
//! list and its columns are shared), with PostgreSQL's JSON operators and typed NULL
//! filters.

use sqlx::Row;

use super::PgStore;
use super::jobs::lease_of;
use crate::owner::now;
use crate::store::{CampaignStatus, Cell, Filter, RunningJob, StoreResult, Table, View};

pub(super) async fn status(
    store: &PgStore,
    campaign: Option<&str>,
) -> StoreResult<Vec<CampaignStatus>> {
    let e = || store.err("reading campaign status");
    let rows = sqlx::query(
        "SELECT s.campaign, c.revision, c.symmetry, s.jobs, s.pending, s.running, s.done, s.failed, s.derived,
                (r.definition::JSONB ->> 'checkpoint_every')::DOUBLE PRECISION AS checkpoint_every
         FROM campaign_status s JOIN campaigns c ON c.name = s.campaign
         LEFT JOIN campaign_revisions r ON r.campaign = c.name AND r.revision = c.revision
         WHERE $1::TEXT IS NULL OR s.campaign = $1 ORDER BY s.campaign",
    )
    .bind(campaign)
    .fetch_all(&store.pool)
    .await
    .map_err(e())?;
    let mut out = Vec::with_capacity(rows.len());
    for r in &rows {
        let mut s = CampaignStatus {
            campaign: r.try_get("campaign").map_err(e())?,
            revision: r.try_get("revision").map_err(e())?,
            symmetry: r.try_get("symmetry").map_err(e())?,
            jobs: r.try_get("jobs").map_err(e())?,
            pending: r.try_get("pending").map_err(e())?,
            running: r.try_get("running").map_err(e())?,
            done: r.try_get("done").map_err(e())?,
            failed: r.try_get("failed").map_err(e())?,
            derived: r.try_get("derived").map_err(e())?,
            checkpoint_every: r.try_get("checkpoint_every").map_err(e())?,
            ..CampaignStatus::default()
        };
        add_timing(store, &mut s).await?;
        s.failures = super::jobs::failures(store, &s.campaign).await?;
        (s.unsteady, s.steady_unknown) = super::jobs::unsteady(store, &s.campaign).await?;
        s.running_jobs = running_jobs(store, &s.campaign).await?;
        s.builds = super::jobs::builds(store, &s.campaign).await?;
        out.push(s);
    }
    Ok(out)
}

async fn add_timing(store: &PgStore, s: &mut CampaignStatus) -> StoreResult<()> {
    let e = || store.err("reading job timings");
    let row = sqlx::query(
        "SELECT (SELECT AVG(j.finished_at - j.started_at) FROM current_jobs j
                 WHERE j.campaign = $1 AND j.state = 'done') AS mean_seconds,
                (SELECT COALESCE(SUM(COALESCE(j.progress, 0) / (j.scene::JSONB ->> 'strain')::DOUBLE PRECISION), 0)
                 FROM current_jobs j WHERE j.campaign = $1 AND j.state = 'running') AS running_fraction,
                (SELECT STRING_AGG(d.n, CHR(30) ORDER BY d.n) FROM (SELECT DISTINCT
                    (j.scene::JSONB -> 'numerics')::TEXT AS n
                    FROM current_jobs j WHERE j.campaign = $1) d) AS numerics",
    )
    .bind(&s.campaign)
    .fetch_one(&store.pool)
    .await
    .map_err(e())?;
    s.mean_job_seconds = row.try_get("mean_seconds").map_err(e())?;
    s.running_fraction = row.try_get("running_fraction").map_err(e())?;
    let numerics: Option<String> = row.try_get("numerics").map_err(e())?;
    s.numerics = crate::store::numerics_label(numerics.as_deref().unwrap_or(""));
    Ok(())
}

async fn running_jobs(store: &PgStore, campaign: &str) -> StoreResult<Vec<RunningJob>> {
    let e = || store.err("reading running jobs");
    let rows = sqlx::query(
        "SELECT j.id, j.model, j.flow, j.phi, j.sign, j.seed, j.worker, j.owner_host, j.owner_pid,
                j.owner_start, EXTRACT(EPOCH FROM clock_timestamp())::DOUBLE PRECISION - j.heartbeat_at AS age,
                COALESCE(j.progress, 0.0) AS progress,
                (j.scene::JSONB ->> 'strain')::DOUBLE PRECISION AS total
         FROM current_jobs j JOIN models m ON m.name = j.model JOIN flows f ON f.name = j.flow
         WHERE j.campaign = $1 AND j.state = 'running'
         ORDER BY f.ord, m.ord, j.phi, j.sign DESC, j.seed",
    )
    .bind(campaign)
    .fetch_all(&store.pool)
    .await
    .map_err(e())?;
    let t = now();
    rows.iter()
        .map(|r| {
            let lease = lease_of(r, "id", t)?;
            Ok(RunningJob {
                label: crate::store::job_label(
                    &lease.job_id,
                    &r.try_get::<String, _>("model")?,
                    &r.try_get::<String, _>("flow")?,
                    r.try_get::<f64, _>("phi")?,
                    r.try_get::<i64, _>("sign")?,
                    r.try_get::<i64, _>("seed")?,
                ),
                worker: r
                    .try_get::<Option<String>, _>("worker")?
                    .unwrap_or_default(),
                strain: r.try_get("progress")?,
                total: r.try_get::<Option<f64>, _>("total")?.unwrap_or(0.0),
                lease,
            })
        })
        .collect::<Result<Vec<_>, sqlx::Error>>()
        .map_err(e())
}

const FILTER: &str = "($1::TEXT IS NULL OR v.campaign = $1) AND ($2::TEXT IS NULL OR v.flow = $2) \
                      AND ($3::TEXT IS NULL OR v.quantity = $3)";

pub(super) async fn table(store: &PgStore, view: View, filter: &Filter) -> StoreResult<Table> {
    crate::store::sqlite::view_table!(store, view, filter, FILTER)
}
