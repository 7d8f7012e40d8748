//! Reading the views: campaign status and the result tables. Rows come sorted (campaign,
//! flow, model, φ, sign descending, quantity) through the order columns of the lookup
//! tables, so the output does not depend on the order results were committed in.
//! Standard errors are sqrt(se2), taken here because the bundled SQLite has no sqrt().

use sqlx::Row;
use sqlx::sqlite::SqliteRow;

use super::SqliteStore;
use crate::owner::{Lease, Owner};
use crate::store::{CampaignStatus, Cell, Filter, RunningJob, StoreResult, Table, View};

pub(super) async fn status(
    store: &SqliteStore,
    campaign: Option<&str>,
) -> StoreResult<Vec<CampaignStatus>> {
    let e = || store.err("reading campaign status");
    let rows = sqlx::query(
        "SELECT s.campaign, c.revision, c.symmetry, s.jobs, s.pending, s.running, s.done, s.failed, s.derived,
                json_extract(r.definition, '$.checkpoint_every') AS checkpoint_every
         FROM campaign_status s JOIN campaigns c ON c.name = s.campaign
         LEFT JOIN campaign_revisions r ON r.campaign = c.name AND r.revision = c.revision
         WHERE ?1 IS NULL OR s.campaign = ?1 ORDER BY s.campaign",
    )
    .bind(campaign)
    .fetch_all(&store.pool)
    .await
    .map_err(e())?;
    let mut out = Vec::with_capacity(rows.len());
    for r in &rows {
        let mut s = status_counts(r).map_err(e())?;
        add_timing(store, &mut s).await?;
        s.failures = super::jobs::failures(store, &s.campaign).await?;
        (s.unsteady, s.steady_unknown) = super::jobs::unsteady(store, &s.campaign).await?;
        s.running_jobs = running_jobs(store, &s.campaign).await?;
        s.builds = super::jobs::builds(store, &s.campaign).await?;
        out.push(s);
    }
    Ok(out)
}

fn status_counts(r: &SqliteRow) -> Result<CampaignStatus, sqlx::Error> {
    Ok(CampaignStatus {
        campaign: r.try_get("campaign")?,
        revision: r.try_get("revision")?,
        symmetry: r.try_get("symmetry")?,
        jobs: r.try_get("jobs")?,
        pending: r.try_get("pending")?,
        running: r.try_get("running")?,
        done: r.try_get("done")?,
        failed: r.try_get("failed")?,
        derived: r.try_get("derived")?,
        checkpoint_every: r.try_get("checkpoint_every")?,
        ..CampaignStatus::default()
    })
}

async fn add_timing(store: &SqliteStore, s: &mut CampaignStatus) -> StoreResult<()> {
    let e = || store.err("reading job timings");
    let row = sqlx::query(
        "SELECT (SELECT AVG(j.finished_at - j.started_at) FROM current_jobs j
                 WHERE j.campaign = ?1 AND j.state = 'done') AS mean_seconds,
                (SELECT TOTAL(COALESCE(j.progress, 0) / json_extract(j.scene, '$.strain')) FROM current_jobs j
                 WHERE j.campaign = ?1 AND j.state = 'running') AS running_fraction,
                (SELECT GROUP_CONCAT(n, char(30)) FROM (SELECT DISTINCT
                    json_extract(j.scene, '$.numerics') AS n
                    FROM current_jobs j WHERE j.campaign = ?1 ORDER BY n)) AS numerics",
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

async fn running_jobs(store: &SqliteStore, campaign: &str) -> StoreResult<Vec<RunningJob>> {
    let e = || store.err("reading running jobs");
    let rows = sqlx::query(
        "SELECT j.id, j.model, j.flow, j.phi, j.sign, j.seed, j.worker, j.owner_host, j.owner_pid,
                j.owner_start, j.heartbeat_at, COALESCE(j.progress, 0.0) AS progress,
                json_extract(j.scene, '$.strain') AS total
         FROM current_jobs j JOIN models m ON m.name = j.model JOIN flows f ON f.name = j.flow
         WHERE j.campaign = ? AND j.state = 'running'
         ORDER BY f.ord, m.ord, j.phi, j.sign DESC, j.seed",
    )
    .bind(campaign)
    .fetch_all(&store.pool)
    .await
    .map_err(e())?;
    rows.iter()
        .map(running_job)
        .collect::<Result<Vec<_>, sqlx::Error>>()
        .map_err(e())
}

fn running_job(r: &SqliteRow) -> Result<RunningJob, sqlx::Error> {
    let id: String = r.try_get("id")?;
    let label = crate::store::job_label(
        &id,
        &r.try_get::<String, _>("model")?,
        &r.try_get::<String, _>("flow")?,
        r.try_get::<f64, _>("phi")?,
        r.try_get::<i64, _>("sign")?,
        r.try_get::<i64, _>("seed")?,
    );
    Ok(RunningJob {
        label,
        worker: r
            .try_get::<Option<String>, _>("worker")?
            .unwrap_or_default(),
        strain: r.try_get("progress")?,
        total: r.try_get::<Option<f64>, _>("total")?.unwrap_or(0.0),
        lease: Lease {
            job_id: id,
            owner: Owner {
                host: r
                    .try_get::<Option<String>, _>("owner_host")?
                    .unwrap_or_default(),
                pid: r.try_get::<Option<i64>, _>("owner_pid")?.unwrap_or(0) as u32,
                start: r.try_get::<Option<i64>, _>("owner_start")?.unwrap_or(0) as u64,
            },
            heartbeat_at: r.try_get::<Option<f64>, _>("heartbeat_at")?.unwrap_or(0.0),
        },
    })
}

/// The body of `Store::table` for a backend whose store has `pool` and `err`: the view's
/// query with `$where` (the backend's filter over the three binds) in its `{filter}`
/// slot, and its columns read as cells.
macro_rules! view_table {
    ($store:expr, $view:expr, $filter:expr, $where:expr) => {{
        use crate::store::sqlite::Kind;
        use sqlx::Row as _;
        let e = || $store.err("reading a result view");
        let spec = crate::store::sqlite::view_sql($view);
        let sql = spec.sql.replace("{filter}", $where);
        let rows = sqlx::query(sqlx::AssertSqlSafe(sql))
            .bind($filter.campaign.as_deref())
            .bind($filter.flow.map(|f| f.name()))
            .bind($filter.quantity.as_deref())
            .fetch_all(&$store.pool)
            .await
            .map_err(e())?;
        let rows = rows
            .iter()
            .map(|r| {
                spec.columns
                    .iter()
                    .map(|&(name, kind)| {
                        Ok(match kind {
                            Kind::Text => Cell::Text(r.try_get(name)?),
                            Kind::Int => Cell::Int(r.try_get::<Option<i64>, _>(name)?.unwrap_or(0)),
                            Kind::Sign => Cell::Sign(r.try_get(name)?),
                            Kind::Coord => Cell::Coord(r.try_get(name)?),
                            Kind::Value => Cell::Value(r.try_get(name)?),
                            Kind::Sqrt(col) => {
                                Cell::Value(r.try_get::<Option<f64>, _>(col)?.map(f64::sqrt))
                            }
                            Kind::Z => Kind::z(r.try_get("discrepancy")?, r.try_get("se2")?),
                        })
                    })
                    .collect()
            })
            .collect::<Result<Vec<Vec<Cell>>, sqlx::Error>>()
            .map_err(e())?;
        Ok(Table {
            columns: spec.columns.iter().map(|c| c.0).collect(),
            rows,
        })
    }};
}
pub(crate) use view_table;

/// How a column of a view becomes a cell.
#[derive(Clone, Copy)]
pub(crate) enum Kind {
    Text,
    Int,
    Sign,
    Coord,
    Value,
    /// sqrt of the named squared standard error.
    Sqrt(&'static str),
    /// discrepancy / sqrt(se2).
    Z,
}

impl Kind {
    /// The mirror z-score cell: discrepancy / sqrt(se2), undefined for se2 <= 0.
    pub(crate) fn z(discrepancy: Option<f64>, se2: Option<f64>) -> Cell {
        Cell::Value(
            discrepancy
                .zip(se2)
                .filter(|(_, v)| *v > 0.0)
                .map(|(d, v)| d / v.sqrt()),
        )
    }
}

/// A view's query (with a `{filter}` slot) and its columns.
pub(crate) struct ViewSql {
    pub(crate) sql: &'static str,
    pub(crate) columns: &'static [(&'static str, Kind)],
}

const FILTER: &str = "(?1 IS NULL OR v.campaign = ?1) AND (?2 IS NULL OR v.flow = ?2) AND (?3 IS NULL OR v.quantity = ?3)";

pub(crate) fn view_sql(view: View) -> ViewSql {
    use Kind::*;
    match view {
        View::Aggregates => ViewSql {
            sql: "SELECT v.* FROM aggregates v JOIN flows f ON f.name = v.flow JOIN models m ON m.name = v.model
                  JOIN quantities q ON q.name = v.quantity WHERE {filter}
                  ORDER BY v.campaign, f.ord, m.ord, v.variant, v.phi, v.sign DESC, q.ord",
            columns: &[
                ("campaign", Text), ("flow", Text), ("model", Text), ("variant", Text), ("phi", Coord), ("sign", Sign),
                ("quantity", Text), ("n", Int), ("n_derived", Int), ("mean", Value), ("se", Sqrt("se2")),
            ],
        },
        View::RateParity => ViewSql {
            sql: "SELECT v.* FROM rate_parity v JOIN flows f ON f.name = v.flow JOIN models m ON m.name = v.model
                  JOIN quantities q ON q.name = v.quantity WHERE {filter}
                  ORDER BY v.campaign, f.ord, m.ord, v.variant, v.phi, q.ord",
            columns: &[
                ("campaign", Text), ("flow", Text), ("model", Text), ("variant", Text), ("phi", Coord), ("quantity", Text),
                ("n_plus", Int), ("n_minus", Int), ("n_derived", Int), ("even", Value), ("odd", Value),
                ("se", Sqrt("se2")),
            ],
        },
        View::ChiralityParity => ViewSql {
            sql: "SELECT v.* FROM chirality_parity v JOIN flows f ON f.name = v.flow
                  JOIN quantities q ON q.name = v.quantity WHERE {filter}
                  ORDER BY v.campaign, f.ord, v.variant, v.phi, v.sign DESC, q.ord",
            columns: &[
                ("campaign", Text), ("flow", Text), ("variant", Text), ("phi", Coord), ("sign", Sign), ("quantity", Text),
                ("n_cw", Int), ("n_ccw", Int), ("n_derived", Int), ("even", Value), ("odd", Value),
                ("se", Sqrt("se2")),
            ],
        },
        View::Mirror => ViewSql {
            sql: "SELECT v.* FROM mirror_consistency v JOIN flows f ON f.name = v.flow
                  JOIN models m ON m.name = v.model_a JOIN quantities q ON q.name = v.quantity WHERE {filter}
                  ORDER BY v.campaign, f.ord, v.variant, v.relation, m.ord, v.sign_a DESC, v.phi, q.ord",
            columns: &[
                ("campaign", Text), ("flow", Text), ("variant", Text), ("relation", Text), ("model_a", Text), ("sign_a", Sign),
                ("model_b", Text), ("sign_b", Sign), ("phi", Coord), ("quantity", Text), ("parity", Sign),
                ("mean_a", Value), ("mean_b", Value), ("discrepancy", Value), ("se", Sqrt("se2")), ("z", Z),
            ],
        },
        View::Runs => ViewSql {
            sql: "SELECT v.* FROM job_quantities v JOIN flows f ON f.name = v.flow JOIN models m ON m.name = v.model
                  JOIN quantities q ON q.name = v.quantity WHERE {filter}
                  ORDER BY v.campaign, f.ord, m.ord, v.variant, v.phi, v.sign DESC, v.seed, q.ord",
            columns: &[
                ("campaign", Text), ("flow", Text), ("model", Text), ("variant", Text), ("phi", Coord), ("sign", Sign),
                ("seed", Int), ("quantity", Text), ("derived", Int), ("value", Value), ("job_id", Text),
            ],
        },
        View::Steady => ViewSql {
            sql: "SELECT v.* FROM (SELECT s.*, CAST(NULL AS TEXT) AS quantity FROM steady_state s) v
                  JOIN flows f ON f.name = v.flow JOIN models m ON m.name = v.model WHERE {filter}
                  ORDER BY v.campaign, f.ord, m.ord, v.variant, v.phi, v.sign DESC, v.seed",
            columns: &[
                ("campaign", Text), ("flow", Text), ("model", Text), ("variant", Text), ("phi", Coord), ("sign", Sign),
                ("seed", Int), ("steady", Text), ("steady_from", Value), ("statistical_inefficiency", Value),
                ("effective_samples", Value), ("strain", Value), ("eta", Value), ("eta_se", Value), ("job_id", Text),
            ],
        },
    }
}

pub(super) async fn table(store: &SqliteStore, view: View, filter: &Filter) -> StoreResult<Table> {
    view_table!(store, view, filter, FILTER)
}
