//! The reads of the job life cycle that need no dialect: the builds of a campaign, its
//! definition, its jobs' results, its busy counts and its failed jobs.

use crate::store::sql::{Backend, Record, Sql, query};
use crate::store::{BuildUse, CampaignDefinition, JobResult, StoreResult, job_label};

/// The builds that made the attempts and results of a campaign's current revision, in
/// the order they were first used.
pub(crate) async fn builds<S: Backend>(store: &S, campaign: &str) -> StoreResult<Vec<BuildUse>> {
    let e = || store.err("reading the builds of a campaign");
    let rows = query::<S::Db>(include_str!("../queries/builds.sql"))
        .bind(campaign)
        .fetch_all(store.pool())
        .await
        .map_err(e())?;
    rows.iter()
        .map(|r| {
            Ok(BuildUse {
                build: r.get("build")?,
                attempts: r.get("attempts")?,
                results: r.get("results")?,
            })
        })
        .collect::<Result<Vec<_>, sqlx::Error>>()
        .map_err(e())
}

/// The current revision and stored definition of a campaign.
pub(crate) async fn definition<S: Backend>(
    store: &S,
    campaign: &str,
) -> StoreResult<Option<CampaignDefinition>> {
    let e = || store.err("reading the campaign definition");
    let row = query::<S::Db>(include_str!("../queries/definition.sql"))
        .bind(campaign)
        .fetch_optional(store.pool())
        .await
        .map_err(e())?;
    row.map(|r| {
        Ok(CampaignDefinition {
            revision: r.get("revision")?,
            symmetry: r.get("symmetry")?,
            definition: r.get("definition")?,
        })
    })
    .transpose()
    .map_err(e())
}

/// Every job of the current revision with its own result (done) or its mirror image's
/// (derived), in job-id order.
pub(crate) async fn job_results<S: Backend>(
    store: &S,
    campaign: &str,
) -> StoreResult<Vec<JobResult>> {
    let e = || store.err("reading job results");
    let rows = query::<S::Db>(include_str!("../queries/job_results.sql"))
        .bind(campaign)
        .fetch_all(store.pool())
        .await
        .map_err(e())?;
    rows.iter()
        .map(job_result)
        .collect::<Result<Vec<_>, sqlx::Error>>()
        .map_err(e())
}

fn job_result<DB: Sql>(r: &Record<DB>) -> Result<JobResult, sqlx::Error> {
    Ok(JobResult {
        id: r.get("id")?,
        model: r.get("model")?,
        variant: r.get("variant")?,
        flow: r.get("flow")?,
        phi: r.get("phi")?,
        sign: r.get("sign")?,
        seed: r.get("seed")?,
        state: r.get("state")?,
        odd_parity: r.get("odd_parity")?,
        scene: r.get("scene")?,
        result_json: r.get("result_json")?,
        build: r.get("build")?,
    })
}

/// (pending, running) jobs of the current revision.
pub(crate) async fn busy<S: Backend>(store: &S, campaign: &str) -> StoreResult<(i64, i64)> {
    let e = || store.err("counting running jobs");
    let row = query::<S::Db>(include_str!("../queries/busy.sql"))
        .bind(campaign)
        .fetch_one(store.pool())
        .await
        .map_err(e())?;
    Ok((
        row.get("pending").map_err(e())?,
        row.get("running").map_err(e())?,
    ))
}

/// The label of a job row (id, model, flow, phi, sign, seed), as the summary shows it.
pub(crate) fn label<DB: Sql>(r: &Record<DB>) -> Result<String, sqlx::Error> {
    Ok(job_label(
        &r.get::<String>("id")?,
        &r.get::<String>("model")?,
        &r.get::<String>("flow")?,
        r.get::<f64>("phi")?,
        r.get::<i64>("sign")?,
        r.get::<i64>("seed")?,
    ))
}

/// The failed jobs of the current revision: (label, error), in display order.
pub(crate) async fn failures<S: Backend>(
    store: &S,
    campaign: &str,
) -> StoreResult<Vec<(String, String)>> {
    let e = || store.err("reading failed jobs");
    let rows = query::<S::Db>(include_str!("../queries/failures.sql"))
        .bind(campaign)
        .fetch_all(store.pool())
        .await
        .map_err(e())?;
    rows.iter()
        .map(|r| {
            let error: Option<String> = r.get("error")?;
            Ok((label(r)?, error.unwrap_or_default()))
        })
        .collect::<Result<Vec<_>, sqlx::Error>>()
        .map_err(e())
}
