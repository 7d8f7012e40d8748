//! The parameters section of report.md: the campaign's settings, how far its runs got,
//! the builds that made them, and the spring constants they used with their largest
//! overlap and stretch.

use crate::data::model_label;
use crate::db::{CampaignInfo, StiffnessRow};
use crate::doc::{Block, Table};
use crate::format::{num, phi};

/// Largest contact overlap and stretch allowed by the paper's criterion, in a.
const CONTACT_BOUND: f64 = 0.05;

fn join<T: ToString>(items: &[T]) -> String {
    items
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The builds that made the results, e.g. `0.1.0 (72f623076d6f): 40 results`.
fn builds(builds: &[(String, i64)]) -> String {
    if builds.is_empty() {
        return "none yet (no results)".into();
    }
    let list: Vec<String> = builds
        .iter()
        .map(|(b, n)| format!("{b}: {n} results"))
        .collect();
    let mixed = if builds.len() > 1 {
        " (mixed: builds agree only to rounding)"
    } else {
        ""
    };
    format!("{}{mixed}", list.join("; "))
}

/// The spring constants of a campaign, as its parameters table says them.
fn springs(info: &CampaignInfo) -> String {
    let nu = &info.campaign.numerics;
    if nu.kn.is_some() || nu.kt.is_some() {
        format!(
            "k_n = {}, k_t = {} for every run",
            nu.kn.map(num).unwrap_or("table".into()),
            nu.kt.map(num).unwrap_or("table".into())
        )
    } else if !info.stiffness_entries().is_empty() {
        format!(
            "[[stiffness]] entries: {}",
            info.stiffness_entries().join("; ")
        )
    } else {
        "the runner's default table (docs/physics.md §3.2)".into()
    }
}

/// The numerics revision of a campaign, and whether it is old or custom.
fn numerics(nu: &oddflow_runner::Numerics) -> String {
    let revision = nu.revision_label();
    let old = match nu.revision() {
        Some(oddflow_runner::NUMERICS_REVISION) => "",
        Some(_) => " (old: queued before the current numerics revision)",
        None => " (custom: settings of no published revision)",
    };
    format!("revision {revision}, ratchet decisions {}{old}", nu.events)
}

/// The length of each run: a fixed strain, or automatic to a target error.
fn strain(info: &CampaignInfo) -> String {
    match info.campaign.target_se {
        Some(t) => format!(
            "automatic, to a relative error of η of {} (at most {})",
            num(t),
            num(info.campaign.strain)
        ),
        None => num(info.campaign.strain),
    }
}

/// The parameters section: the campaign's table and the spring constants its runs used.
pub(crate) fn parameters(info: &CampaignInfo, stiffness: &[StiffnessRow]) -> Vec<Block> {
    let n = &info.counts;
    let rows: Vec<(&str, String)> = vec![
        ("campaign", n.name.clone()),
        ("revision", info.revision.clone()),
        ("numerics", numerics(&info.campaign.numerics)),
        ("symmetry", info.symmetry.clone()),
        ("particles N", info.campaign.particles.to_string()),
        ("strain per run", strain(info)),
        (
            "averaging from strain",
            info.campaign
                .average_from
                .map_or_else(|| "detected from each run's series".to_owned(), num),
        ),
        (
            "seeds",
            format!(
                "{} ({})",
                info.campaign.seeds.len(),
                join(&info.campaign.seeds)
            ),
        ),
        (
            "φ grid",
            info.campaign
                .phi
                .iter()
                .map(|&p| phi(p))
                .collect::<Vec<_>>()
                .join(", "),
        ),
        ("models", join(&info.campaign.models)),
        ("flows", join(&info.campaign.flows)),
        ("rate signs", join(&info.campaign.rates)),
        (
            "jobs",
            format!(
                "{} ({} done, {} derived from mirror images, {} failed, {} unfinished)",
                n.jobs, n.done, n.derived, n.failed, n.unfinished
            ),
        ),
    ];
    let mut rows = rows;
    rows.extend(steady_row(n));
    rows.extend(vec![
        ("spring constants", springs(info)),
        ("builds", builds(&n.builds)),
    ]);
    let mut t = Table::new(["parameter", "value"]);
    t.rows = rows
        .into_iter()
        .map(|(k, v)| vec![k.to_string(), v])
        .collect();
    vec![
        Block::Heading(2, "Parameters".into()),
        Block::Table(t),
        Block::Para(format!(
            "Spring constants the finished runs used, and their largest overlap and tangential stretch \
             (in units of a; the paper's criterion is below {CONTACT_BOUND}, marked **over** otherwise):"
        )),
        Block::Table(stiffness_table(stiffness)),
    ]
}

/// The parameters' steady-state row: which runs are not steady (left out of every
/// average); none for a campaign stored before the steady state was measured.
fn steady_row(n: &crate::CampaignCounts) -> Option<(&'static str, String)> {
    (n.steady_unknown < n.done).then(|| {
        let text = if n.unsteady.is_empty() {
            format!(
                "every run measured is steady ({} of {} unknown)",
                n.steady_unknown, n.done
            )
        } else {
            format!(
                "{} runs not steady, left out of every average: {}",
                n.unsteady.len(),
                n.unsteady
                    .iter()
                    .map(|(label, reason)| format!("{label} ({reason})"))
                    .collect::<Vec<_>>()
                    .join("; ")
            )
        };
        ("steady state", text)
    })
}

/// One row per (flow, model, run of consecutive φ with the same springs).
fn stiffness_table(rows: &[StiffnessRow]) -> Table {
    let mut t = Table::new([
        "flow",
        "model",
        "φ",
        "k_n",
        "k_t",
        "max overlap",
        "max stretch",
        "runs",
    ]);
    let mut groups: Vec<Vec<&StiffnessRow>> = Vec::new();
    for r in rows {
        match groups.last_mut() {
            Some(g)
                if g[0].flow == r.flow
                    && g[0].model == r.model
                    && g[0].kn == r.kn
                    && g[0].kt == r.kt =>
            {
                g.push(r)
            }
            _ => groups.push(vec![r]),
        }
    }
    let range = |(lo, hi): (f64, f64)| {
        if lo == hi {
            num(lo)
        } else {
            format!("{}–{}", num(lo), num(hi))
        }
    };
    let bound = |v: f64| {
        if v > CONTACT_BOUND {
            format!("**over** {}", num(v))
        } else {
            num(v)
        }
    };
    for g in groups {
        let (first, last) = (g[0], g[g.len() - 1]);
        let phis = if g.len() == 1 {
            phi(first.phi)
        } else {
            format!("{}–{}", phi(first.phi), phi(last.phi))
        };
        let overlap = g.iter().map(|r| r.max_overlap).fold(0.0, f64::max);
        let stretch = g.iter().map(|r| r.max_stretch).fold(0.0, f64::max);
        let runs: i64 = g.iter().map(|r| r.runs).sum();
        t.rows.push(vec![
            first.flow.to_string(),
            model_label(first.model).into(),
            phis,
            range(first.kn),
            range(first.kt),
            bound(overlap),
            bound(stretch),
            runs.to_string(),
        ]);
    }
    t
}
