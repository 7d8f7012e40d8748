//! The job life cycle that both backends run with the same SQL (numbered `$n`
//! placeholders, `ON CONFLICT DO NOTHING`, `IS DISTINCT FROM`: SQLite 3.39 and
//! PostgreSQL both read them): registration, inserting and reconciling jobs,
//! re-queueing, resetting, every owned change that ends an attempt, and the reads that
//! need no dialect (definition, job results, busy counts, failures). Each backend's `jobs.rs` expands it with
//! its store and database types; what differs (claims, heartbeats, leases, registration's
//! locking) stays there.

use crate::hash::{fnv1a64, hex};
use crate::job::JobSpec;

/// Revision of a job set: hash of its sorted ids.
pub(crate) fn revision_of(jobs: &[JobSpec]) -> String {
    let mut ids: Vec<&str> = jobs.iter().map(|j| j.id.as_str()).collect();
    ids.sort_unstable();
    hex(fnv1a64(ids.join("\n").as_bytes()))
}

/// Defines the shared job functions for a backend:
/// `life_cycle!(StoreType, DatabaseType, lock)`, where `lock` is the statement (if any)
/// that serialises registrations.
macro_rules! life_cycle {
    ($store:ty, $db:ty, $lock:expr) => {
        pub(super) async fn register(
            store: &$store,
            campaign: &Campaign,
            source: Option<&Path>,
        ) -> StoreResult<Registration> {
            let revision = crate::store::life_cycle::revision_of(campaign.jobs());
            let definition = campaign.definition_json()?;
            let t = now();
            let e = || store.err("registering the campaign");
            let mut tx = store.pool.begin().await.map_err(e())?;
            // One registration at a time where the backend needs to say so (PostgreSQL: two
            // hosts registering the same campaign at once would race on the campaign row).
            if let Some(lock) = $lock {
                sqlx::query(lock).execute(&mut *tx).await.map_err(e())?;
            }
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
            tx: &mut sqlx::Transaction<'_, $db>,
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
            tx: &mut sqlx::Transaction<'_, $db>,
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

        pub(super) async fn requeue(store: &$store, lease: &Lease) -> StoreResult<bool> {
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

        pub(super) async fn reset_failed(store: &$store, campaign: &str) -> StoreResult<u64> {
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

        pub(super) async fn note_resumed(store: &$store, job: &ClaimedJob) -> StoreResult<()> {
            sqlx::query("UPDATE attempts SET resumed = 1 WHERE job_id = $1 AND attempt = $2")
                .bind(&job.id)
                .bind(job.attempt)
                .execute(&store.pool)
                .await
                .map_err(store.err("recording a resumed attempt"))?;
            Ok(())
        }

        pub(super) async fn note_build(
            store: &$store,
            job: &ClaimedJob,
            build: &str,
        ) -> StoreResult<()> {
            sqlx::query("UPDATE attempts SET build = $1 WHERE job_id = $2 AND attempt = $3")
                .bind(build)
                .bind(&job.id)
                .bind(job.attempt)
                .execute(&store.pool)
                .await
                .map_err(store.err("recording the build of an attempt"))?;
            Ok(())
        }

        /// The builds that made the attempts and results of a campaign's current
        /// revision, in the order they were first used.
        pub(super) async fn builds(
            store: &$store,
            campaign: &str,
        ) -> StoreResult<Vec<crate::store::BuildUse>> {
            let e = || store.err("reading the builds of a campaign");
            let rows = sqlx::query(
                "SELECT u.build, SUM(u.attempts) AS attempts, SUM(u.results) AS results, MIN(u.first) AS first
                 FROM (SELECT COALESCE(a.build, 'unknown build') AS build, 1 AS attempts, 0 AS results,
                              a.started_at AS first
                       FROM attempts a JOIN current_jobs j ON j.id = a.job_id WHERE j.campaign = $1
                       UNION ALL
                       SELECT COALESCE(r.build, 'unknown build') AS build, 0 AS attempts, 1 AS results,
                              r.committed_at AS first
                       FROM results r JOIN current_jobs j ON j.id = r.job_id WHERE j.campaign = $1) u
                 GROUP BY u.build ORDER BY first, u.build",
            )
            .bind(campaign)
            .fetch_all(&store.pool)
            .await
            .map_err(e())?;
            rows.iter()
                .map(|r| {
                    Ok(crate::store::BuildUse {
                        build: r.try_get("build")?,
                        attempts: r.try_get("attempts")?,
                        results: r.try_get("results")?,
                    })
                })
                .collect::<Result<Vec<_>, sqlx::Error>>()
                .map_err(e())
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
            tx: &mut sqlx::Transaction<'_, $db>,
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
            store: &$store,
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
            // the result was made by the build that ran this attempt
            sqlx::query(
                "UPDATE results SET build = (SELECT a.build FROM attempts a WHERE a.job_id = $1 AND a.attempt = $2)
                 WHERE job_id = $1",
            )
            .bind(&job.id)
            .bind(job.attempt)
            .execute(&mut *tx)
            .await
            .map_err(e())?;
            end_attempt(&mut tx, job, "done", None).await.map_err(e())?;
            tx.commit().await.map_err(e())?;
            Ok(true)
        }

        async fn insert_result(
            tx: &mut sqlx::Transaction<'_, $db>,
            id: &str,
            r: &RunResult,
            json: &str,
            t: f64,
        ) -> Result<(), sqlx::Error> {
            crate::store::bind_result!(sqlx::query(crate::store::INSERT_RESULT_SQL), id, r, json, t)
                .execute(&mut **tx)
                .await?;
            if let Some(series) = &r.series {
                sqlx::query("INSERT INTO series (job_id, format, data) VALUES ($1, $2, $3)")
                    .bind(id)
                    .bind(i64::from(oddflow_runner::series::SERIES_FORMAT))
                    .bind(series.encode())
                    .execute(&mut **tx)
                    .await?;
            }
            Ok(())
        }

        pub(super) async fn release(
            store: &$store,
            job: &ClaimedJob,
            owner: &Owner,
            strain: f64,
        ) -> StoreResult<()> {
            let detail = format!("stopped at strain {strain:.4}");
            let set = "state = 'pending', heartbeat_at = NULL, progress = $1, error = COALESCE($2, error)";
            transition(store, job, owner, set, strain, None, "interrupted", &detail).await
        }

        pub(super) async fn fail(
            store: &$store,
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
            store: &$store,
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

        /// The current revision and stored definition of a campaign.
        pub(super) async fn definition(
            store: &$store,
            campaign: &str,
        ) -> StoreResult<Option<crate::store::CampaignDefinition>> {
            let e = || store.err("reading the campaign definition");
            let row = sqlx::query(
                "SELECT c.revision, c.symmetry, r.definition FROM campaigns c
                 JOIN campaign_revisions r ON r.campaign = c.name AND r.revision = c.revision
                 WHERE c.name = $1",
            )
            .bind(campaign)
            .fetch_optional(&store.pool)
            .await
            .map_err(e())?;
            row.map(|r| {
                Ok(crate::store::CampaignDefinition {
                    revision: r.try_get("revision")?,
                    symmetry: r.try_get("symmetry")?,
                    definition: r.try_get("definition")?,
                })
            })
            .transpose()
            .map_err(e())
        }

        /// Every job of the current revision with its own result (done) or its mirror
        /// image's (derived), in job-id order.
        pub(super) async fn job_results(
            store: &$store,
            campaign: &str,
        ) -> StoreResult<Vec<crate::store::JobResult>> {
            let e = || store.err("reading job results");
            let rows = sqlx::query(
                "SELECT j.id, j.model, j.variant, j.flow, j.phi, j.sign, j.seed, j.state, j.odd_parity,
                        j.scene, r.result_json, COALESCE(r.build, 'unknown build') AS build
                 FROM current_jobs j
                 LEFT JOIN results r
                   ON r.job_id = (CASE WHEN j.state = 'derived' THEN j.derived_from ELSE j.id END)
                  AND j.state IN ('done', 'derived')
                 WHERE j.campaign = $1
                 ORDER BY j.id",
            )
            .bind(campaign)
            .fetch_all(&store.pool)
            .await
            .map_err(e())?;
            rows.iter()
                .map(|r| {
                    Ok(crate::store::JobResult {
                        id: r.try_get("id")?,
                        model: r.try_get("model")?,
                        variant: r.try_get("variant")?,
                        flow: r.try_get("flow")?,
                        phi: r.try_get("phi")?,
                        sign: r.try_get("sign")?,
                        seed: r.try_get("seed")?,
                        state: r.try_get("state")?,
                        odd_parity: r.try_get("odd_parity")?,
                        scene: r.try_get("scene")?,
                        result_json: r.try_get("result_json")?,
                        build: r.try_get("build")?,
                    })
                })
                .collect::<Result<Vec<_>, sqlx::Error>>()
                .map_err(e())
        }

        /// (pending, running) jobs of the current revision.
        pub(super) async fn busy(store: &$store, campaign: &str) -> StoreResult<(i64, i64)> {
            let e = || store.err("counting running jobs");
            let row = sqlx::query(
                "SELECT COALESCE(SUM(CASE WHEN state = 'pending' THEN 1 ELSE 0 END), 0) AS pending,
                        COALESCE(SUM(CASE WHEN state = 'running' THEN 1 ELSE 0 END), 0) AS running
                 FROM current_jobs WHERE campaign = $1",
            )
            .bind(campaign)
            .fetch_one(&store.pool)
            .await
            .map_err(e())?;
            Ok((
                row.try_get("pending").map_err(e())?,
                row.try_get("running").map_err(e())?,
            ))
        }

        /// The failed jobs of the current revision: (label, error), in display order.
        pub(super) async fn failures(
            store: &$store,
            campaign: &str,
        ) -> StoreResult<Vec<(String, String)>> {
            let e = || store.err("reading failed jobs");
            let rows = sqlx::query(
                "SELECT j.id, j.model, j.flow, j.phi, j.sign, j.seed, j.error
                 FROM current_jobs j JOIN models m ON m.name = j.model JOIN flows f ON f.name = j.flow
                 WHERE j.campaign = $1 AND j.state = 'failed'
                 ORDER BY f.ord, m.ord, j.phi, j.sign DESC, j.seed",
            )
            .bind(campaign)
            .fetch_all(&store.pool)
            .await
            .map_err(e())?;
            rows.iter()
                .map(|r| {
                    let label = crate::store::job_label(
                        &r.try_get::<String, _>("id")?,
                        &r.try_get::<String, _>("model")?,
                        &r.try_get::<String, _>("flow")?,
                        r.try_get::<f64, _>("phi")?,
                        r.try_get::<i64, _>("sign")?,
                        r.try_get::<i64, _>("seed")?,
                    );
                    Ok((
                        label,
                        r.try_get::<Option<String>, _>("error")?.unwrap_or_default(),
                    ))
                })
                .collect::<Result<Vec<_>, sqlx::Error>>()
                .map_err(e())
        }
    };
}
pub(crate) use life_cycle;
