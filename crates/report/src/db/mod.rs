//! Reading a results database through the orchestrator's store (so that one crate
//! knows the schema): which campaigns it holds, a campaign's definition, the aggregate,
//! parity and mirror views, the spring constants the runs used, and stored scenes (to
//! re-run a state point for a snapshot). A SQLite file is opened read-only: the report
//! never writes to it. One written by an older oddflow is copied to a temporary file,
//! and the copy is brought up to date. A `postgres://` URL is read in place.

mod results;
pub use results::StoredRun;
pub use views::ChiralityPartRow;
mod views;

use std::path::{Path, PathBuf};

use oddflow_orchestrator::{
    Campaign, DbStore, OrchestratorError, PgOptions, SqliteStore, Store, StoreOptions,
    canonical_json, is_postgres_url,
};
use oddflow_runner::{Flow, Model};

use crate::error::ReportError;

/// Job counts of one campaign's current revision (the `campaign_status` view).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CampaignCounts {
    /// Campaign name.
    pub name: String,
    /// Jobs of the current revision.
    pub jobs: i64,
    /// Finished with a result.
    pub done: i64,
    /// Failed permanently.
    pub failed: i64,
    /// Filled from a mirror image.
    pub derived: i64,
    /// Still pending or running.
    pub unfinished: i64,
    /// Finished runs that did not reach a steady state (label, reason): left out of the
    /// aggregates.
    pub unsteady: Vec<(String, String)>,
    /// Finished runs stored before steadiness was measured.
    pub steady_unknown: i64,
    /// The builds that made the results, first used first: (build, results); results
    /// stored before builds were recorded count as "unknown build".
    pub builds: Vec<(String, i64)>,
}

/// A campaign's parameters, from its stored definition.
#[derive(Clone, Debug)]
pub struct CampaignInfo {
    /// Job counts.
    pub counts: CampaignCounts,
    /// Current revision.
    pub revision: String,
    /// `simulate` or `derive`.
    pub symmetry: String,
    /// The stored definition: the grid (φ ascending) and the run parameters; no jobs.
    pub campaign: Campaign,
}

impl CampaignInfo {
    /// The report's view of a stored campaign definition.
    fn new(
        mut campaign: Campaign,
        counts: CampaignCounts,
        revision: String,
        symmetry: String,
    ) -> Self {
        campaign.phi.sort_by(f64::total_cmp);
        CampaignInfo {
            counts,
            revision,
            symmetry,
            campaign,
        }
    }

    /// The `[[stiffness]]` entries as the definition stores them (canonical JSON).
    pub fn stiffness_entries(&self) -> Vec<String> {
        self.campaign
            .stiffness
            .iter()
            .map(|e| canonical_json(e).unwrap_or_default())
            .collect()
    }
}

/// Spring constants and contact bounds of the finished runs at one (model, flow, φ).
#[derive(Clone, Debug, PartialEq)]
pub struct StiffnessRow {
    /// Friction model.
    pub model: Model,
    /// Flow.
    pub flow: Flow,
    /// Areal fraction φ.
    pub phi: f64,
    /// Smallest and largest k_n used.
    pub kn: (f64, f64),
    /// Smallest and largest k_t used.
    pub kt: (f64, f64),
    /// Largest overlap over the runs, in a.
    pub max_overlap: f64,
    /// Largest tangential stretch over the runs, in a.
    pub max_stretch: f64,
    /// Finished runs.
    pub runs: i64,
}

/// A read-only connection to a results database.
#[derive(Debug)]
pub struct Database {
    store: DbStore,
    path: PathBuf,
    /// The friction variant whose rows are read (empty: the defaults).
    variant: String,
}

impl Database {
    /// Opens an existing database read-only: a SQLite file or a `postgres://` URL.
    pub async fn open(path: &Path) -> Result<Database, ReportError> {
        let name = path.to_string_lossy().into_owned();
        let shown = PathBuf::from(shown_db(path));
        let store = if is_postgres_url(&name) {
            DbStore::open(&name, &StoreOptions::default(), &PgOptions::default())
                .await
                .map_err(ReportError::Store)?
        } else {
            match SqliteStore::open_for_reading(path, StoreOptions::default().busy_timeout).await {
                Ok(s) => DbStore::Sqlite(s),
                Err(OrchestratorError::NoDatabase { .. }) => {
                    return Err(ReportError::NoDatabase {
                        path: path.to_owned(),
                    });
                }
                Err(error @ OrchestratorError::Migrate { .. }) => {
                    return Err(ReportError::Upgrade {
                        path: path.to_owned(),
                        error,
                    });
                }
                Err(e) => return Err(ReportError::Store(e)),
            }
        };
        Ok(Database {
            store,
            path: shown,
            variant: String::new(),
        })
    }

    /// Reads the rows of friction variant `variant` (e.g. `"slip"`; empty for the
    /// defaults) from now on.
    pub fn select_variant(&mut self, variant: &str) {
        variant.clone_into(&mut self.variant);
    }

    /// The database file (or URL).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Closes the connection (and so removes an upgraded snapshot).
    pub async fn close(&self) {
        self.store.close().await;
    }

    fn store_err(&self, e: OrchestratorError) -> ReportError {
        ReportError::Store(e)
    }

    fn corrupt(&self, message: String) -> ReportError {
        ReportError::Corrupt {
            path: self.path.clone(),
            message,
        }
    }

    /// Job counts of every campaign, by name.
    pub async fn campaigns(&self) -> Result<Vec<CampaignCounts>, ReportError> {
        let statuses = self
            .store
            .status(None)
            .await
            .map_err(|e| self.store_err(e))?;
        Ok(statuses
            .into_iter()
            .map(|s| CampaignCounts {
                name: s.campaign,
                jobs: s.jobs,
                done: s.done,
                failed: s.failed,
                derived: s.derived,
                unfinished: s.pending + s.running,
                unsteady: s.unsteady.clone(),
                steady_unknown: s.steady_unknown,
                builds: s
                    .builds
                    .iter()
                    .filter(|b| b.results > 0)
                    .map(|b| (b.build.clone(), b.results))
                    .collect(),
            })
            .collect())
    }

    /// The requested campaign, or the one with the most finished jobs (ties: first by name).
    pub async fn choose_campaign(
        &self,
        requested: Option<&str>,
    ) -> Result<CampaignCounts, ReportError> {
        let all = self.campaigns().await?;
        let names = || {
            all.iter()
                .map(|c| c.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let chosen = match requested {
            Some(name) => {
                all.iter()
                    .find(|c| c.name == name)
                    .ok_or_else(|| ReportError::Campaign {
                        path: self.path.clone(),
                        message: format!(
                            "no campaign {name:?}; campaigns here: {}",
                            if all.is_empty() {
                                "none".into()
                            } else {
                                names()
                            }
                        ),
                    })?
            }
            None => all
                .iter()
                .max_by(|a, b| a.done.cmp(&b.done).then(b.name.cmp(&a.name)))
                .ok_or_else(|| ReportError::Campaign {
                    path: self.path.clone(),
                    message: "holds no campaign yet".into(),
                })?,
        };
        Ok(chosen.clone())
    }

    /// The parameters of a campaign's current revision.
    pub async fn campaign_info(&self, counts: CampaignCounts) -> Result<CampaignInfo, ReportError> {
        let def = self
            .store
            .definition(&counts.name)
            .await
            .map_err(|e| self.store_err(e))?
            .ok_or_else(|| {
                self.corrupt(format!(
                    "campaign {:?} has no stored definition",
                    counts.name
                ))
            })?;
        let campaign: Campaign = serde_json::from_str(&def.definition).map_err(|e| {
            self.corrupt(format!(
                "campaign {:?}: stored definition not readable: {e}",
                counts.name
            ))
        })?;
        Ok(CampaignInfo::new(
            campaign,
            counts,
            def.revision,
            def.symmetry,
        ))
    }
}

/// How a database is named in messages and pages: a file by its path, a server by its
/// URL without password.
pub fn shown_db(path: &Path) -> String {
    let name = path.to_string_lossy();
    if is_postgres_url(&name) {
        oddflow_orchestrator::redact(&name)
    } else {
        name.into_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn campaign_info_sorts_phi_and_keeps_stiffness_entries_as_stored() {
        let toml = r#"
name = "q"
particles = 60
strain = 2.0
average_from = 1.0
[grid]
models = ["smooth", "gear"]
flows = ["shear"]
phi = [0.7, 0.4]
rates = [1]
seeds = [1, 2]
[[stiffness]]
phi = 0.7
models = ["gear"]
kn = 3e4
kt = 1.5e4
"#;
        let c = Campaign::from_toml(toml, Path::new("q.toml")).unwrap();
        let stored = c.definition_json().unwrap();
        let v: serde_json::Value = serde_json::from_str(&stored).unwrap();
        let entry = v["stiffness"][0].to_string();
        let back: Campaign = serde_json::from_str(&stored).unwrap();
        let counts = CampaignCounts {
            name: "q".into(),
            ..CampaignCounts::default()
        };
        let info = CampaignInfo::new(back, counts, "r".into(), "simulate".into());
        assert_eq!(info.campaign.phi, [0.4, 0.7]);
        assert_eq!(info.stiffness_entries(), [entry]);
    }
}
