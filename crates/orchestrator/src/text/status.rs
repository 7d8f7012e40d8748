//! The `status` report: one line per campaign, its builds, failed, unsteady and running
//! jobs, and the workers running them.

use std::fmt::Write as _;

use super::summary::unsteady_lines;
use super::table::aligned;
use crate::owner::{Owner, now};
use crate::store::{BuildUse, CampaignStatus, RunningJob};

/// Estimated seconds until the campaign's remaining jobs finish, from the mean time of its
/// finished jobs and the number of `workers` running its jobs now (`None` when either is
/// unknown or zero).
pub fn eta_seconds(s: &CampaignStatus, workers: i64) -> Option<f64> {
    let mean = s.mean_job_seconds?;
    if workers <= 0 {
        return None;
    }
    let remaining = (s.pending + s.running) as f64 - s.running_fraction;
    Some(remaining.max(0.0) * mean / workers as f64)
}

fn duration(seconds: f64) -> String {
    let s = seconds.round() as u64;
    match s {
        0..=99 => format!("{s} s"),
        100..=5999 => format!("{} min", s.div_ceil(60)),
        _ => format!("{:.1} h", seconds / 3600.0),
    }
}

/// The `status` report: one line per campaign, then its failed jobs, its running jobs
/// and the workers running them. A job of another host counts as abandoned once its
/// heartbeat is older than the default lease (300 s); see [`status_with_lease`].
pub fn status(statuses: &[CampaignStatus]) -> String {
    status_with_lease(statuses, STATUS_LEASE)
}

/// [`status`] with the workers' lease timeout.
pub fn status_with_lease(statuses: &[CampaignStatus], lease: std::time::Duration) -> String {
    if statuses.is_empty() {
        return "no campaigns in this database\n".into();
    }
    let header: Vec<String> = [
        "campaign", "revision", "numerics", "symmetry", "jobs", "done", "derived", "running",
        "pending", "failed", "eta",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let me = Owner::current();
    let t = now();
    let rows: Vec<Vec<String>> = statuses
        .iter()
        .map(|s| status_row(s, &me, t, lease))
        .collect();
    let mut out = aligned(&header, &rows);
    for s in statuses {
        if !s.builds.is_empty() {
            let _ = writeln!(out, "builds of {}: {}", s.campaign, builds_list(&s.builds));
        }
        for (label, error) in &s.failures {
            let _ = writeln!(out, "failed in {}: {label}: {error}", s.campaign);
        }
        out.push_str(&unsteady_lines(s));
        for job in &s.running_jobs {
            let _ = writeln!(
                out,
                "running in {}: {}",
                s.campaign,
                running_line(job, &me, t, lease)
            );
        }
    }
    out.push_str(&workers_lines(statuses, t));
    out
}

/// The builds a campaign used, first used first: `0.1.0 (72f623076d6f): 40 results of
/// 42 attempts; unknown build: 10 results of 10 attempts`.
pub fn builds_list(builds: &[BuildUse]) -> String {
    builds
        .iter()
        .map(|b| {
            format!(
                "{}: {} results of {} attempts",
                b.build, b.results, b.attempts
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// The warning of a run that adds a build the campaign has not used before (`None` for
/// a campaign without attempts, or one this build has run already).
pub fn new_build_warning(status: &CampaignStatus, build: &str) -> Option<String> {
    (!status.builds.is_empty() && !status.builds.iter().any(|b| b.build == build)).then(|| {
        format!(
            "campaign {}: this run adds build {build}, which the campaign has not used before (so far: {}); \
             results of different builds agree only to rounding",
            status.campaign,
            builds_list(&status.builds)
        )
    })
}

/// One line per worker process (host, pid) with running jobs: how many, and the age of
/// its freshest heartbeat.
fn workers_lines(statuses: &[CampaignStatus], t: f64) -> String {
    let mut out = String::new();
    for (host, pid, jobs, age) in workers(statuses, t) {
        let _ = writeln!(
            out,
            "worker {host} pid {pid}: {jobs} running job{}, heartbeat {} ago",
            if jobs == 1 { "" } else { "s" },
            duration(age)
        );
    }
    out
}

/// The worker processes (host, pid) with running jobs: how many, and the age in seconds
/// of the freshest heartbeat, sorted by host and pid.
pub(super) fn workers(statuses: &[CampaignStatus], t: f64) -> Vec<(String, u32, usize, f64)> {
    let mut workers: Vec<(String, u32, usize, f64)> = Vec::new();
    for job in statuses.iter().flat_map(|s| &s.running_jobs) {
        let o = &job.lease.owner;
        let age = (t - job.lease.heartbeat_at).max(0.0);
        match workers.iter_mut().find(|w| w.0 == o.host && w.1 == o.pid) {
            Some(w) => {
                w.2 += 1;
                w.3 = w.3.min(age);
            }
            None => workers.push((o.host.clone(), o.pid, 1, age)),
        }
    }
    workers.sort_by(|a, b| (&a.0, a.1).cmp(&(&b.0, b.1)));
    workers
}

/// `<label> on <worker>: strain a/b, heartbeat N s ago`, flagged when its owner is gone
/// (same host, process not alive) or its lease has expired.
fn running_line(job: &RunningJob, me: &Owner, t: f64, lease: std::time::Duration) -> String {
    let age = (t - job.lease.heartbeat_at).max(0.0);
    let gone = me.is_stale(&job.lease, t, lease);
    format!(
        "{} on {}: strain {:.2}/{:.2}, heartbeat {} ago{}",
        job.label,
        job.worker,
        job.strain,
        job.total,
        duration(age),
        if gone {
            " (lease expired or owner gone: the next worker or `oddflow campaign` re-queues it)"
        } else {
            ""
        }
    )
}

/// Lease timeout `status` assumes for jobs of other hosts (the `campaign` default).
const STATUS_LEASE: std::time::Duration = std::time::Duration::from_secs(300);

/// The ETA of a campaign in seconds (when known) and as the table shows it.
pub(super) fn eta(
    s: &CampaignStatus,
    me: &Owner,
    t: f64,
    lease: std::time::Duration,
) -> (Option<f64>, String) {
    let live = s
        .running_jobs
        .iter()
        .filter(|j| !me.is_stale(&j.lease, t, lease))
        .count() as i64;
    let seconds = eta_seconds(s, live);
    let text = match (seconds, s.pending + s.running) {
        (_, 0) => "finished".to_string(),
        (Some(t), _) => format!("~{}", duration(t)),
        (None, _) if live == 0 => "idle (no live runner)".to_string(),
        (None, _) => "unknown".to_string(),
    };
    (seconds.filter(|_| s.pending + s.running > 0), text)
}

fn status_row(s: &CampaignStatus, me: &Owner, t: f64, lease: std::time::Duration) -> Vec<String> {
    let (_, eta) = eta(s, me, t, lease);
    vec![
        s.campaign.clone(),
        s.revision.clone(),
        s.numerics.clone(),
        s.symmetry.clone(),
        s.jobs.to_string(),
        s.done.to_string(),
        s.derived.to_string(),
        s.running.to_string(),
        s.pending.to_string(),
        s.failed.to_string(),
        eta,
    ]
}
