//! The verdict page (`oddflow report --verdict`): one verdict per statement of the paper.
//! The eight trends of [`crate::trends`] are evaluated on the main campaign under the
//! default contact rule and on every rule of the rules study, under each of the four
//! conventions the paper leaves open ([`Convention`]); each comparison's margin in
//! standard errors ([`crate::trends::margin`]) turns a trend's outcome into
//! - **PASS**: every comparison holds (each that must be shown is shown at 5 % one-sided on
//!   Student's t) and at least one is evidence rather than an identity;
//! - **FAIL**: Holm–Bonferroni over the statement's comparisons finds one contradicted at
//!   5 % family-wise;
//! - **holds by symmetry**: every comparison is fixed by an exact symmetry of the data;
//! - **not decidable**: nothing is contradicted, but some comparison is unresolved or a
//!   point it needs is missing.
//!
//! See [`crate::trends`] for the rule and docs/physics.md §7 for its derivation.
//!
//! A rule is judged by the convention that reads it best. For every statement no rule
//! meets, the page says why from the data ([`why`]).

mod collisions;
mod conventions;
mod groups;
mod page;
#[cfg(test)]
mod tests;
mod why;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use oddflow_runner::{Flow, Model};

use crate::data::Aggregates;
use crate::variants::{self, ContactStats, Convention, RulesData};
use crate::{CampaignInfo, Database, ReportError, Status, TrendInput, TrendResult, evaluate};

pub use page::page;

/// The verdict on one statement.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Verdict {
    /// Some comparison is contradicted beyond its errors.
    Fail,
    /// Nothing contradicted, something unresolved or missing.
    Undecided,
    /// Every comparison is fixed by an exact symmetry of the data: no evidence.
    BySymmetry,
    /// Every comparison holds.
    Pass,
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Verdict::Pass => "PASS",
            Verdict::Fail => "FAIL",
            Verdict::Undecided => "not decidable",
            Verdict::BySymmetry => "holds by symmetry",
        })
    }
}

/// The verdict of one evaluated trend.
pub fn classify(t: &TrendResult) -> Verdict {
    match t.status {
        Status::Pass => Verdict::Pass,
        Status::Fail => Verdict::Fail,
        Status::BySymmetry => Verdict::BySymmetry,
        Status::Inconclusive | Status::Undecided => Verdict::Undecided,
    }
}

/// The eight trends of one set of aggregates under each convention, ours first.
#[derive(Clone, Debug)]
pub struct Judged {
    /// Per convention (in [`Convention::ALL`] order), the eight trends.
    pub by_convention: Vec<(Convention, Vec<TrendResult>)>,
}

impl Judged {
    /// Evaluates `agg` under the four conventions.
    pub fn new(agg: &Aggregates) -> Judged {
        Judged {
            by_convention: Convention::ALL
                .iter()
                .map(|&c| (c, evaluate(&TrendInput::from_aggregates(&c.apply(agg)))))
                .collect(),
        }
    }

    /// Trend `number` (1–8) under convention `k`.
    pub fn trend(&self, k: usize, number: u8) -> &TrendResult {
        &self.by_convention[k].1[usize::from(number) - 1]
    }

    /// The best verdict on trend `number` over the conventions, and the first convention
    /// that gives it.
    pub fn best(&self, number: u8) -> (Verdict, usize) {
        let mut best = (Verdict::Fail, 0);
        for k in 0..self.by_convention.len() {
            let v = classify(self.trend(k, number));
            if v > best.0 || k == 0 {
                best = (v, k);
            }
        }
        best
    }
}

/// Where a set of results came from.
#[derive(Clone, Debug)]
pub struct Source {
    /// The database as named on the command line.
    pub db: String,
    /// The campaign's definition and counts.
    pub info: CampaignInfo,
}

/// What the verdict page is made of.
#[derive(Clone, Debug)]
pub struct VerdictData {
    /// The main campaign.
    pub main: Source,
    /// Its aggregates under the default rule.
    pub main_aggregates: Aggregates,
    /// Its contact statistics (default rule), keyed as [`RulesData::contacts`].
    pub main_contacts: BTreeMap<(String, Flow, Model, i64), ContactStats>,
    /// The rules study.
    pub rules_source: Source,
    /// Its variants.
    pub rules: RulesData,
    /// The split of λ/η by source (campaign `sources`), when its database is at hand.
    pub sources: Option<(String, crate::sources::Split)>,
    /// The sensitivity campaign, when its database is at hand.
    pub sensitivity: Option<(String, crate::sensitivity::Sensitivity)>,
}

/// The databases beside the main one and the rules study, read when they exist.
#[derive(Clone, Debug, Default)]
pub struct Extra<'a> {
    /// The split by source (campaign "sources").
    pub sources_db: Option<&'a Path>,
    /// The sensitivity campaign (campaign "sensitivity").
    pub sensitivity_db: Option<&'a Path>,
}

/// Reads one campaign's definition (read-only).
async fn source(db: &Path, campaign: Option<&str>) -> Result<(Database, Source), ReportError> {
    let database = Database::open(db).await?;
    let counts = database.choose_campaign(campaign).await?;
    let info = database.campaign_info(counts).await?;
    let shown = crate::db::shown_db(db);
    Ok((database, Source { db: shown, info }))
}

/// Reads the main campaign and the rules study (both read-only).
pub async fn load(
    main_db: &Path,
    campaign: Option<&str>,
    rules_db: &Path,
    rules_campaign: &str,
    extra: &Extra<'_>,
) -> Result<VerdictData, ReportError> {
    let (database, main) = source(main_db, campaign).await?;
    let name = main.info.counts.name.clone();
    let main_aggregates = database.aggregates(&name).await?;
    let main_contacts = database
        .engagement(&name)
        .await?
        .into_iter()
        .filter(|((v, ..), _)| v.is_empty())
        .collect();
    database.close().await;
    let (database, rules_source) = source(rules_db, Some(rules_campaign)).await?;
    database.close().await;
    let rules = variants::load(rules_db, rules_campaign).await?;
    let sources = match extra.sources_db.filter(|p| p.exists()) {
        Some(p) => Some((
            crate::db::shown_db(p),
            crate::sources::load(p, "sources").await?.0,
        )),
        None => None,
    };
    let sensitivity = match extra.sensitivity_db.filter(|p| p.exists()) {
        Some(p) => Some((
            crate::db::shown_db(p),
            crate::sensitivity::load(p, "sensitivity").await?,
        )),
        None => None,
    };
    Ok(VerdictData {
        main,
        main_aggregates,
        main_contacts,
        rules_source,
        rules,
        sources,
        sensitivity,
    })
}

/// Reads both databases and writes `OUT/verdict.md`; returns its path.
pub fn generate(
    main_db: &Path,
    campaign: Option<&str>,
    rules_db: &Path,
    rules_campaign: &str,
    extra: &Extra<'_>,
    out: &Path,
) -> Result<PathBuf, ReportError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(ReportError::io(main_db))?;
    let data = runtime.block_on(load(main_db, campaign, rules_db, rules_campaign, extra))?;
    drop(runtime);
    std::fs::create_dir_all(out).map_err(ReportError::io(out))?;
    let path = out.join("verdict.md");
    std::fs::write(&path, page(&data)).map_err(ReportError::io(&path))?;
    Ok(path)
}
