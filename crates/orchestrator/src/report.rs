//! Text output: result tables as an aligned table, CSV or JSON, the end-of-run summary and
//! the status report. CSV and JSON are deterministic (rows sorted by the store, numbers as
//! `{:.9e}`, no timings), so two databases holding the same results print the same bytes.

use std::fmt::Write as _;

use crate::campaign::Campaign;
use crate::owner::{Owner, now};
use crate::store::{
    BuildUse, CampaignStatus, Cell, Filter, RunningJob, Store, StoreResult, Table, View,
};

/// Output format of `oddflow results`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Aligned columns for reading.
    Table,
    /// Comma-separated values with a header line.
    Csv,
    /// A JSON array with one object per row.
    Json,
}

impl std::str::FromStr for Format {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "table" => Ok(Format::Table),
            "csv" => Ok(Format::Csv),
            "json" => Ok(Format::Json),
            _ => Err(format!("format = {s:?}: allowed: table, csv, json")),
        }
    }
}

/// Renders a table in the given format (ends with a newline).
pub fn render(table: &Table, format: Format) -> String {
    match format {
        Format::Table => render_table(table),
        Format::Csv => render_csv(table),
        Format::Json => render_json(table),
    }
}

/// A measured number for machines: 10 significant digits, or nothing when undefined.
fn machine(v: Option<f64>) -> Option<String> {
    v.filter(|x| x.is_finite()).map(|x| format!("{x:.9e}"))
}

/// A measured number for people: 4 decimals in a readable range, else scientific.
pub fn human(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if (1e-3..1e4).contains(&v.abs()) {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

fn cell_csv(c: &Cell) -> String {
    match c {
        Cell::Text(s) if s.contains([',', '"', '\n']) => format!("\"{}\"", s.replace('"', "\"\"")),
        Cell::Text(s) => s.clone(),
        Cell::Int(i) | Cell::Sign(i) => i.to_string(),
        Cell::Coord(x) => x.to_string(),
        Cell::Value(v) => machine(*v).unwrap_or_default(),
    }
}

fn cell_json(c: &Cell) -> String {
    match c {
        Cell::Text(s) => serde_json::Value::String(s.clone()).to_string(),
        Cell::Int(i) | Cell::Sign(i) => i.to_string(),
        Cell::Coord(x) => x.to_string(),
        Cell::Value(v) => machine(*v).unwrap_or_else(|| "null".into()),
    }
}

fn cell_human(c: &Cell) -> String {
    match c {
        Cell::Text(s) => s.clone(),
        Cell::Int(i) => i.to_string(),
        Cell::Sign(i) => format!("{i:+}"),
        Cell::Coord(x) => x.to_string(),
        Cell::Value(v) => v.map(human).unwrap_or_else(|| "-".into()),
    }
}

fn render_csv(t: &Table) -> String {
    let mut out = t.columns.join(",");
    out.push('\n');
    for row in &t.rows {
        out.push_str(&row.iter().map(cell_csv).collect::<Vec<_>>().join(","));
        out.push('\n');
    }
    out
}

fn render_json(t: &Table) -> String {
    let rows: Vec<String> = t
        .rows
        .iter()
        .map(|row| {
            let fields: Vec<String> = t
                .columns
                .iter()
                .zip(row)
                .map(|(name, c)| format!("\"{name}\":{}", cell_json(c)))
                .collect();
            format!("  {{{}}}", fields.join(","))
        })
        .collect();
    if rows.is_empty() {
        "[]\n".into()
    } else {
        format!("[\n{}\n]\n", rows.join(",\n"))
    }
}

fn render_table(t: &Table) -> String {
    let cells: Vec<Vec<String>> = t
        .rows
        .iter()
        .map(|r| r.iter().map(cell_human).collect())
        .collect();
    let header: Vec<String> = t.columns.iter().map(|c| c.to_string()).collect();
    aligned(&header, &cells)
}

/// Columns padded to their widest cell; text left-aligned, the rest right-aligned.
fn aligned(header: &[String], rows: &[Vec<String>]) -> String {
    let widths: Vec<usize> = (0..header.len())
        .map(|i| {
            rows.iter()
                .map(|r| r[i].chars().count())
                .chain([header[i].chars().count()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |cells: &[String]| {
        let padded: Vec<String> = cells
            .iter()
            .zip(&widths)
            .map(|(c, &w)| {
                let numeric =
                    c.starts_with(|ch: char| ch.is_ascii_digit() || ch == '-' || ch == '+');
                if numeric {
                    format!("{c:>w$}")
                } else {
                    format!("{c:<w$}")
                }
            })
            .collect();
        padded.join("  ").trim_end().to_owned() + "\n"
    };
    let mut out = line(header);
    for r in rows {
        out.push_str(&line(r));
    }
    out
}

/// Quantities of the end-of-run summary table.
const SUMMARY_QUANTITIES: [(&str, &str); 6] = [
    ("eta", "eta"),
    ("lambda_over_eta", "lambda/eta"),
    ("theta", "theta"),
    ("p", "p"),
    ("z", "Z"),
    ("stuck_fraction", "stuck"),
];

/// The end-of-run summary: counts, one line per state point (mean ± standard error of
/// the main quantities; `*` marks values filled from a mirror image) and the mirror check.
/// `window` is the averaging window of the runs (strain − average_from), if known.
pub fn summary(
    status: &CampaignStatus,
    aggregates: &Table,
    mirror: &Table,
    window: Option<f64>,
) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "campaign {}: {} jobs: {} done, {} failed, {} skipped by symmetry (derived), {} pending, {} running",
        status.campaign,
        status.jobs,
        status.done,
        status.failed,
        status.derived,
        status.pending,
        status.running
    );
    out.push_str(&summary_table(aggregates));
    out.push_str(&mirror_line(mirror, min_seeds(aggregates), window));
    for (label, error) in &status.failures {
        let _ = writeln!(out, "failed: {label}: {error}");
    }
    out.push_str(&unsteady_lines(status));
    out
}

/// The finished runs that did not reach a steady state (kept, left out of every average),
/// and how many finished runs were stored before steadiness was measured.
fn unsteady_lines(s: &CampaignStatus) -> String {
    let mut out = String::new();
    for (label, reason) in &s.unsteady {
        let _ = writeln!(
            out,
            "not steady in {} (left out of the averages): {label}: {reason}",
            s.campaign
        );
    }
    if s.steady_unknown > 0 {
        let _ = writeln!(
            out,
            "steady state unknown in {}: {} results stored before it was measured",
            s.campaign, s.steady_unknown
        );
    }
    out
}

/// Reads what [`summary`] needs from the store and renders it.
pub async fn campaign_summary<S: Store>(store: &S, campaign: &str) -> StoreResult<String> {
    let filter = Filter {
        campaign: Some(campaign.to_owned()),
        ..Filter::default()
    };
    let status = store.status(Some(campaign)).await?;
    let Some(status) = status.first() else {
        return Ok(format!("campaign {campaign}: no jobs\n"));
    };
    let aggregates = store.table(View::Aggregates, &filter).await?;
    let mirror = store.table(View::Mirror, &filter).await?;
    let window = store
        .definition(campaign)
        .await?
        .and_then(|d| serde_json::from_str::<Campaign>(&d.definition).ok())
        .and_then(|c| match (c.average_from, c.target_se) {
            (Some(from), None) => Some(c.strain - from),
            _ => None,
        });
    Ok(summary(status, &aggregates, &mirror, window))
}

fn summary_table(agg: &Table) -> String {
    let col = |name| agg.column(name).unwrap_or(usize::MAX);
    let (flow, model, phi, sign, quantity) = (
        col("flow"),
        col("model"),
        col("phi"),
        col("sign"),
        col("quantity"),
    );
    let (n, n_derived, mean, se) = (col("n"), col("n_derived"), col("mean"), col("se"));
    let mut header: Vec<String> = ["flow", "model", "phi", "sign", "n"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    header.extend(SUMMARY_QUANTITIES.iter().map(|q| q.1.to_string()));
    let mut rows: Vec<Vec<String>> = Vec::new();
    let mut last_key: Option<Vec<String>> = None;
    for r in &agg.rows {
        let key: Vec<String> = [flow, model, phi, sign]
            .iter()
            .map(|&i| r.get(i).map(cell_human).unwrap_or_default())
            .collect();
        if last_key.as_ref() != Some(&key) {
            let mut row = key.clone();
            let derived = matches!(r.get(n_derived), Some(Cell::Int(d)) if *d > 0);
            row.push(format!(
                "{}{}",
                r.get(n).map(cell_human).unwrap_or_default(),
                if derived { "*" } else { "" }
            ));
            row.extend(SUMMARY_QUANTITIES.iter().map(|_| "-".to_string()));
            rows.push(row);
            last_key = Some(key);
        }
        let q = match r.get(quantity) {
            Some(Cell::Text(q)) => q.as_str(),
            _ => "",
        };
        if let (Some(k), Some(row)) = (
            SUMMARY_QUANTITIES.iter().position(|s| s.0 == q),
            rows.last_mut(),
        ) {
            row[5 + k] = pm(r.get(mean), r.get(se));
        }
    }
    if rows.is_empty() {
        return "no results yet\n".into();
    }
    aligned(&header, &rows)
}

fn pm(mean: Option<&Cell>, se: Option<&Cell>) -> String {
    match (mean, se) {
        (Some(Cell::Value(Some(m))), Some(Cell::Value(Some(s)))) => {
            format!("{}±{}", human(*m), human(*s))
        }
        (Some(Cell::Value(Some(m))), _) => human(*m),
        _ => "-".into(),
    }
}

/// Fewest seeds behind any state point of the table.
fn min_seeds(agg: &Table) -> Option<i64> {
    let n = agg.column("n")?;
    agg.rows
        .iter()
        .filter_map(|r| match r.get(n) {
            Some(Cell::Int(k)) => Some(*k),
            _ => None,
        })
        .min()
}

/// The fewest seeds per state point for which the standard error over seeds, and so the
/// z of a comparison between independent runs, means something: with two it rests on a
/// single degree of freedom.
pub const MIN_SEEDS_TO_COMPARE: i64 = 3;

/// The shortest averaging window (strain) over which runs from different starting
/// configurations are compared: over a shorter one their means still carry the start.
pub const MIN_WINDOW_TO_COMPARE: f64 = 2.0;

/// Why comparing independent runs would mean nothing at this length (too few seeds per
/// point, or too short an averaging window), if it would.
fn too_short_to_compare(min_seeds: Option<i64>, window: Option<f64>) -> Option<String> {
    let mut why = Vec::new();
    if let Some(n) = min_seeds.filter(|&n| n < MIN_SEEDS_TO_COMPARE) {
        why.push(format!(
            "{n} seeds per point ({MIN_SEEDS_TO_COMPARE} needed)"
        ));
    }
    if let Some(w) = window.filter(|&w| w < MIN_WINDOW_TO_COMPARE) {
        why.push(format!(
            "an averaging window of {w} strain ({MIN_WINDOW_TO_COMPARE} needed)"
        ));
    }
    (!why.is_empty()).then(|| why.join(" and "))
}

fn mirror_line(mirror: &Table, min_seeds: Option<i64>, window: Option<f64>) -> String {
    let Some(zi) = mirror.column("z") else {
        return String::new();
    };
    let zs: Vec<(f64, &Vec<Cell>)> = mirror
        .rows
        .iter()
        .filter_map(|r| match r.get(zi) {
            Some(Cell::Value(Some(z))) => Some((z.abs(), r)),
            _ => None,
        })
        .collect();
    let Some((worst, row)) = zs.iter().max_by(|a, b| a.0.total_cmp(&b.0)) else {
        return "mirror consistency: no mirror pair simulated on both sides with two or more seeds\n".into();
    };
    // pairs whose partner started from the mirrored configuration agree exactly
    let exact = zs.iter().filter(|(z, _)| *z == 0.0).count();
    let statistical = zs.len() - exact;
    let beyond = zs.iter().filter(|(z, _)| *z > 3.0).count();
    let text = |name: &str| {
        mirror
            .column(name)
            .and_then(|i| row.get(i))
            .map(cell_human)
            .unwrap_or_default()
    };
    let caveat = match min_seeds {
        Some(n) if n < 5 && statistical > 0 => {
            format!(" [only {n} seeds per point: the standard errors, and so z, are rough]")
        }
        _ => String::new(),
    };
    let exact_text = if exact > 0 {
        format!("{exact} exact (partner started from the mirrored configuration: difference 0); ")
    } else {
        String::new()
    };
    if statistical == 0 {
        return format!(
            "mirror consistency: {} comparisons, all exact (every partner started from the mirrored configuration: difference 0)\n",
            zs.len()
        );
    }
    if let Some(why) = too_short_to_compare(min_seeds, window) {
        return format!(
            "mirror consistency: {} comparisons, {exact_text}the {statistical} between independent runs are not meaningful at this length and not shown: {why}\n",
            zs.len()
        );
    }
    format!(
        "mirror consistency: {} comparisons, {exact_text}{statistical} between independent runs, {beyond} of them beyond 3 standard errors; largest |z| = {worst:.2} \
         ({} {} {}{} vs {}{} phi={}, {}){caveat}\n",
        zs.len(),
        text("flow"),
        text("quantity"),
        text("model_a"),
        text("sign_a"),
        text("model_b"),
        text("sign_b"),
        text("phi"),
        text("relation"),
    )
}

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
    let mut out = String::new();
    for (host, pid, jobs, age) in workers {
        let _ = writeln!(
            out,
            "worker {host} pid {pid}: {jobs} running job{}, heartbeat {} ago",
            if jobs == 1 { "" } else { "s" },
            duration(age)
        );
    }
    out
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

fn status_row(s: &CampaignStatus, me: &Owner, t: f64, lease: std::time::Duration) -> Vec<String> {
    let live = s
        .running_jobs
        .iter()
        .filter(|j| !me.is_stale(&j.lease, t, lease))
        .count() as i64;
    let eta = match (eta_seconds(s, live), s.pending + s.running) {
        (_, 0) => "finished".to_string(),
        (Some(t), _) => format!("~{}", duration(t)),
        (None, _) if live == 0 => "idle (no live runner)".to_string(),
        (None, _) => "unknown".to_string(),
    };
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

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Table {
        Table {
            columns: vec!["campaign", "phi", "sign", "mean", "se"],
            rows: vec![vec![
                Cell::Text("a,b".into()),
                Cell::Coord(0.4),
                Cell::Sign(-1),
                Cell::Value(Some(0.1)),
                Cell::Value(None),
            ]],
        }
    }

    #[test]
    fn csv_is_fixed_format() {
        assert_eq!(
            render(&table(), Format::Csv),
            "campaign,phi,sign,mean,se\n\"a,b\",0.4,-1,1.000000000e-1,\n"
        );
    }

    #[test]
    fn json_is_valid_and_ordered() {
        let text = render(&table(), Format::Json);
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v[0]["mean"], 0.1);
        assert!(v[0]["se"].is_null());
        assert!(text.find("campaign").unwrap() < text.find("mean").unwrap());
    }

    /// A mirror view: `exact` pairs with z = 0 and independent ones with the given z.
    fn mirror(exact: usize, independent: &[f64]) -> Table {
        let row = |z: f64| {
            let mut r: Vec<Cell> = ["extension", "eta", "smooth"]
                .map(|t| Cell::Text(t.into()))
                .into();
            r.extend([Cell::Sign(1), Cell::Text("smooth".into()), Cell::Sign(-1)]);
            r.extend([
                Cell::Coord(0.7),
                Cell::Text("rotate".into()),
                Cell::Value(Some(z)),
            ]);
            r
        };
        Table {
            columns: vec![
                "flow", "quantity", "model_a", "sign_a", "model_b", "sign_b", "phi", "relation",
                "z",
            ],
            rows: (0..exact)
                .map(|_| row(0.0))
                .chain(independent.iter().map(|&z| row(z)))
                .collect(),
        }
    }

    #[test]
    fn independent_runs_too_short_or_too_few_are_not_compared() {
        let m = mirror(3, &[15.74, -4.0, 0.5]);
        // the smoke campaign: 2 seeds, averaged over 0.5 strain
        let line = mirror_line(&m, Some(2), Some(0.5));
        assert!(
            line.starts_with("mirror consistency: 6 comparisons, 3 exact"),
            "{line}"
        );
        assert!(
            line.contains("the 3 between independent runs are not meaningful at this length")
                && line.contains("2 seeds per point (3 needed)")
                && line.contains("an averaging window of 0.5 strain (2 needed)"),
            "{line}"
        );
        assert!(!line.contains("|z|") && !line.contains("beyond"), "{line}");
        // enough seeds, too short a window; and the other way round
        let short = mirror_line(&m, Some(5), Some(1.0));
        assert!(
            short.contains("not meaningful") && !short.contains("seeds per point"),
            "{short}"
        );
        let few = mirror_line(&m, Some(2), Some(12.0));
        assert!(
            few.contains("not meaningful") && !few.contains("window"),
            "{few}"
        );
    }

    #[test]
    fn independent_runs_long_enough_are_compared_by_z() {
        let m = mirror(3, &[15.74, -4.0, 0.5]);
        let line = mirror_line(&m, Some(5), Some(12.0));
        assert!(
            line.contains("3 between independent runs, 2 of them beyond 3 standard errors; largest |z| = 15.74"),
            "{line}"
        );
        assert!(
            !line.contains("rough") && !line.contains("not meaningful"),
            "{line}"
        );
        let rough = mirror_line(&m, Some(3), Some(2.0));
        assert!(
            rough.contains("largest |z|") && rough.contains("only 3 seeds"),
            "{rough}"
        );
        // all exact: nothing statistical to qualify, whatever the length
        let exact = mirror_line(&mirror(4, &[]), Some(2), Some(0.5));
        assert!(exact.contains("4 comparisons, all exact"), "{exact}");
    }

    #[test]
    fn eta_uses_running_workers() {
        let s = CampaignStatus {
            pending: 3,
            running: 2,
            running_fraction: 1.0,
            mean_job_seconds: Some(10.0),
            ..Default::default()
        };
        assert_eq!(eta_seconds(&s, 2), Some(20.0));
        assert_eq!(eta_seconds(&s, 0), None);
    }
}
