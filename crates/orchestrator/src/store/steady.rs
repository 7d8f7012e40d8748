//! The steady-state queries shared by both backends, with the same SQL for SQLite and
//! PostgreSQL: the finished runs that are not steady, and a job's stored time series.

use super::StoreResult;
use super::life_cycle::label;
use super::sql::{Backend, query};

/// The finished jobs of the current revision whose runs are not steady: (label, reason),
/// in display order; and the number whose steadiness is unknown (stored before it was
/// measured).
pub(crate) async fn unsteady<S: Backend>(
    store: &S,
    campaign: &str,
) -> StoreResult<(Vec<(String, String)>, i64)> {
    let e = || store.err("reading unsteady jobs");
    let rows = query::<S::Db>(include_str!("queries/unsteady.sql"))
        .bind(campaign)
        .fetch_all(store.pool())
        .await
        .map_err(e())?;
    let list = rows
        .iter()
        .map(|r| {
            let json: String = r.get("result_json")?;
            let reason = serde_json::from_str::<oddflow_runner::RunResult>(&json)
                .ok()
                .and_then(|r| r.steady_state)
                .map(|s| s.reason)
                .unwrap_or_default();
            Ok((label(r)?, reason))
        })
        .collect::<Result<Vec<_>, sqlx::Error>>()
        .map_err(e())?;
    let unknown: i64 = query::<S::Db>(include_str!("queries/steady_unknown.sql"))
        .bind(campaign)
        .fetch_one(store.pool())
        .await
        .map_err(e())?
        .get("n")
        .map_err(e())?;
    Ok((list, unknown))
}

/// A job's scene (JSON) and stored time series blob, if it has one.
pub(crate) async fn series<S: Backend>(
    store: &S,
    job_id: &str,
) -> StoreResult<Option<(String, i64, Vec<u8>)>> {
    let e = || store.err("reading a time series");
    let row = query::<S::Db>(include_str!("queries/series.sql"))
        .bind(job_id)
        .fetch_optional(store.pool())
        .await
        .map_err(e())?;
    row.map(|r| Ok::<_, sqlx::Error>((r.get("scene")?, r.get("format")?, r.get("data")?)))
        .transpose()
        .map_err(e())
}
