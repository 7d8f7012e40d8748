//! The end-of-run summary: counts, one line per state point and the mirror check.

use std::fmt::Write as _;

use super::mirror::{min_seeds, mirror_line};
use super::table::{aligned, cell_human};
use crate::campaign::Campaign;
use crate::number::num;
use crate::store::{CampaignStatus, Cell, Filter, Store, StoreResult, Table, View};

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
pub(super) fn unsteady_lines(s: &CampaignStatus) -> String {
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
            format!("{}±{}", num(*m), num(*s))
        }
        (Some(Cell::Value(Some(m))), _) => num(*m),
        _ => "-".into(),
    }
}
