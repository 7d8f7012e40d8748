//! The `status` report as one JSON object (`oddflow status --json`): what the table and
//! the lines under it say, with numbers as numbers.

use serde_json::{Value, json};

use super::status::{eta, workers};
use crate::owner::{Owner, now};
use crate::store::{CampaignStatus, Filter, Store, StoreResult, Table, View};

/// `{"campaigns": [...], "workers": [...]}`: per campaign its row of the table (counts,
/// `eta` as the table shows it and `eta_seconds` when known), its builds, failed and
/// unsteady jobs and running jobs (strain, heartbeat age, whether the lease expired or
/// the owner is gone); per worker process its running jobs and freshest heartbeat.
pub fn status_json(statuses: &[CampaignStatus], lease: std::time::Duration) -> Value {
    let me = Owner::current();
    let t = now();
    let campaigns: Vec<Value> = statuses
        .iter()
        .map(|s| campaign(s, &me, t, lease))
        .collect();
    let workers: Vec<Value> = workers(statuses, t)
        .into_iter()
        .map(|(host, pid, jobs, age)| {
            json!({"host": host, "pid": pid, "running_jobs": jobs, "heartbeat_age_seconds": age})
        })
        .collect();
    json!({"campaigns": campaigns, "workers": workers})
}

fn campaign(s: &CampaignStatus, me: &Owner, t: f64, lease: std::time::Duration) -> Value {
    let (eta_seconds, eta_text) = eta(s, me, t, lease);
    let pairs = |list: &[(String, String)], what: &str| -> Vec<Value> {
        list.iter()
            .map(|(label, text)| json!({"label": label, what: text}))
            .collect()
    };
    let builds: Vec<Value> = s
        .builds
        .iter()
        .map(|b| json!({"build": b.build, "attempts": b.attempts, "results": b.results}))
        .collect();
    let running: Vec<Value> = s
        .running_jobs
        .iter()
        .map(|j| {
            json!({
                "label": j.label,
                "worker": j.worker,
                "strain": j.strain,
                "total": j.total,
                "heartbeat_age_seconds": (t - j.lease.heartbeat_at).max(0.0),
                "stale": me.is_stale(&j.lease, t, lease),
            })
        })
        .collect();
    json!({
        "campaign": s.campaign,
        "revision": s.revision,
        "numerics": s.numerics,
        "symmetry": s.symmetry,
        "jobs": s.jobs,
        "done": s.done,
        "derived": s.derived,
        "running": s.running,
        "pending": s.pending,
        "failed": s.failed,
        "eta": eta_text,
        "eta_seconds": eta_seconds,
        "builds": builds,
        "failures": pairs(&s.failures, "error"),
        "unsteady": pairs(&s.unsteady, "reason"),
        "steady_unknown": s.steady_unknown,
        "running_jobs": running,
    })
}

/// The end-of-run summary of a campaign as one JSON object (`oddflow campaign --json`):
/// `status`, its row of `oddflow status --json`; `aggregates` and `mirror`, the rows of
/// those views as `oddflow results --format json` gives them.
pub async fn campaign_summary_json<S: Store>(
    store: &S,
    campaign: &str,
    lease: std::time::Duration,
) -> StoreResult<serde_json::Value> {
    let filter = Filter {
        campaign: Some(campaign.to_owned()),
        ..Filter::default()
    };
    let status = store.status(Some(campaign)).await?;
    let rows = |t: &Table| -> serde_json::Value {
        serde_json::from_str(&super::table::render(t, super::table::Format::Json))
            .expect("the JSON rendering of a table parses")
    };
    let aggregates = rows(&store.table(View::Aggregates, &filter).await?);
    let mirror = rows(&store.table(View::Mirror, &filter).await?);
    let status = status_json(&status, lease)["campaigns"][0].take();
    Ok(serde_json::json!({
        "campaign": campaign,
        "status": status,
        "aggregates": aggregates,
        "mirror": mirror,
    }))
}
