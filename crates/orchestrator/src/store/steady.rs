//! The steady-state queries shared by both backends: the finished runs that are not steady,
//! and a job's stored time series. `steady_queries!(StoreType)` expands to them, with the
//! same SQL for SQLite and PostgreSQL.

macro_rules! steady_queries {
    ($store:ty) => {
        /// The finished jobs of the current revision whose runs are not steady: (label,
        /// reason), in display order; and the number whose steadiness is unknown (stored
        /// before it was measured).
        pub(super) async fn unsteady(
            store: &$store,
            campaign: &str,
        ) -> StoreResult<(Vec<(String, String)>, i64)> {
            let e = || store.err("reading unsteady jobs");
            let rows = sqlx::query(
                "SELECT j.id, j.model, j.flow, j.phi, j.sign, j.seed, r.result_json
                 FROM current_jobs j JOIN results r ON r.job_id = j.id
                 JOIN models m ON m.name = j.model JOIN flows f ON f.name = j.flow
                 WHERE j.campaign = $1 AND j.state = 'done' AND r.steady = 0
                 ORDER BY f.ord, m.ord, j.phi, j.sign DESC, j.seed",
            )
            .bind(campaign)
            .fetch_all(&store.pool)
            .await
            .map_err(e())?;
            let list = rows
                .iter()
                .map(|r| {
                    let label = crate::store::job_label(
                        &r.try_get::<String, _>("id")?,
                        &r.try_get::<String, _>("model")?,
                        &r.try_get::<String, _>("flow")?,
                        r.try_get::<f64, _>("phi")?,
                        r.try_get::<i64, _>("sign")?,
                        r.try_get::<i64, _>("seed")?,
                    );
                    let json: String = r.try_get("result_json")?;
                    let reason = serde_json::from_str::<oddflow_runner::RunResult>(&json)
                        .ok()
                        .and_then(|r| r.steady_state)
                        .map(|s| s.reason)
                        .unwrap_or_default();
                    Ok((label, reason))
                })
                .collect::<Result<Vec<_>, sqlx::Error>>()
                .map_err(e())?;
            let unknown: i64 = sqlx::query_scalar(
                "SELECT COUNT(*) FROM current_jobs j JOIN results r ON r.job_id = j.id
                 WHERE j.campaign = $1 AND j.state = 'done' AND r.steady IS NULL",
            )
            .bind(campaign)
            .fetch_one(&store.pool)
            .await
            .map_err(e())?;
            Ok((list, unknown))
        }

        /// A job's scene (JSON) and stored time series blob, if it has one.
        pub(super) async fn series(
            store: &$store,
            job_id: &str,
        ) -> StoreResult<Option<(String, i64, Vec<u8>)>> {
            let e = || store.err("reading a time series");
            let row = sqlx::query(
                "SELECT j.scene, s.format, s.data FROM series s JOIN jobs j ON j.id = s.job_id
                 WHERE s.job_id = $1",
            )
            .bind(job_id)
            .fetch_optional(&store.pool)
            .await
            .map_err(e())?;
            row.map(|r| {
                Ok::<_, sqlx::Error>((
                    r.try_get("scene")?,
                    r.try_get("format")?,
                    r.try_get("data")?,
                ))
            })
            .transpose()
            .map_err(e())
        }
    };
}
pub(crate) use steady_queries;
