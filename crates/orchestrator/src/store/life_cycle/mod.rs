//! The job life cycle that both backends run with the same SQL (numbered `$n`
//! placeholders, `ON CONFLICT DO NOTHING`, `IS DISTINCT FROM`: SQLite 3.39 and
//! PostgreSQL both read them; the statements are in `store/queries/`): registration,
//! inserting and reconciling jobs (here), re-queueing, resetting and every owned change
//! that ends an attempt ([`attempts`]), and the reads that need no dialect ([`reads`]).
//! Each function is generic over the backend's store ([`Backend`]); what differs
//! (claims, heartbeats, leases, registration's locking) stays in each backend's `jobs.rs`.

mod attempts;
mod reads;

pub(crate) use attempts::{
    complete, fail, note_build, note_resumed, release, requeue, reset_failed,
};
pub(crate) use reads::{builds, busy, definition, failures, job_results, label};

use std::path::Path;

use sqlx::Transaction;

use crate::campaign::Campaign;
use crate::hash::{fnv1a64, hex};
use crate::job::{JobSpec, Plan};
use crate::owner::now;
use crate::store::sql::{Backend, Sql, query};
use crate::store::{Registration, StoreResult};

/// Revision of a job set: hash of its sorted ids.
pub(crate) fn revision_of(jobs: &[JobSpec]) -> String {
    let mut ids: Vec<&str> = jobs.iter().map(|j| j.id.as_str()).collect();
    ids.sort_unstable();
    hex(fnv1a64(ids.join("\n").as_bytes()))
}

/// Registers a campaign: its revision, its jobs (new ones inserted, existing ones set to
/// be run or derived per their plan) and the campaign row pointing at the revision.
pub(crate) async fn register<S: Backend>(
    store: &S,
    campaign: &Campaign,
    source: Option<&Path>,
) -> StoreResult<Registration> {
    let revision = revision_of(campaign.jobs());
    let definition = campaign.definition_json()?;
    let t = now();
    let e = || store.err("registering the campaign");
    let mut tx = store.pool().begin().await.map_err(e())?;
    // One registration at a time where the backend needs to say so (PostgreSQL: two
    // hosts registering the same campaign at once would race on the campaign row).
    if let Some(lock) = S::REGISTRATION_LOCK {
        query::<S::Db>(lock).execute(&mut *tx).await.map_err(e())?;
    }
    query::<S::Db>(include_str!("../queries/insert_revision.sql"))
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
        query::<S::Db>(include_str!("../queries/insert_campaign_job.sql"))
            .bind(&campaign.name)
            .bind(&revision)
            .bind(&job.id)
            .execute(&mut *tx)
            .await
            .map_err(e())?;
    }
    query::<S::Db>(include_str!("../queries/upsert_campaign.sql"))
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

/// Inserts a job unless it exists; the rows inserted (0 or 1).
async fn insert_job<DB: Sql>(
    tx: &mut Transaction<'_, DB>,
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
    query::<DB>(include_str!("../queries/insert_job.sql"))
        .bind(&job.id)
        .bind(&job.campaign)
        .bind(s.model.name())
        .bind(&job.variant)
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
        .await
}

/// Sets an existing job to be run or derived per its plan (a job that ran keeps its state).
async fn reconcile_plan<DB: Sql>(
    tx: &mut Transaction<'_, DB>,
    job: &JobSpec,
) -> Result<(), sqlx::Error> {
    match &job.plan {
        Plan::Run => {
            query::<DB>(include_str!("../queries/plan_run.sql"))
                .bind(&job.id)
                .execute(&mut **tx)
                .await?;
        }
        Plan::Derive { source, transform } => {
            query::<DB>(include_str!("../queries/plan_derive.sql"))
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
