//! Storage behind one trait, so that the scheduler and the reports do not know which
//! database holds the jobs: SQLite ([`SqliteStore`], one file, the default) or PostgreSQL
//! ([`PgStore`], a server that workers on many hosts share). [`DbStore`] is either, chosen
//! by the `--db` value: a path or a `postgres://` URL.
//!
//! Every state change is one transaction, and a result is committed in the same
//! transaction that marks its job `done`. Changes to a running job are conditional on its
//! owner, so a job re-queued behind a slow owner's back cannot be completed twice.

mod any;
mod dump;
mod life_cycle;
mod postgres;
mod sql;
mod sqlite;
mod steady;
mod tables;

pub use any::DbStore;
pub use dump::Dump;
pub use postgres::{PgOptions, PgStore, is_postgres_url, redact};
pub use sqlite::{SqliteStore, StoreOptions};
pub use tables::{Cell, Filter, QUANTITIES, SOURCE_QUANTITIES, Table, View};

use std::future::Future;
use std::path::Path;

use oddflow_runner::{RunResult, Scene};

use crate::campaign::Campaign;
use crate::error::OrchestratorError;
use crate::owner::{Lease, Owner};

/// Result type of the store.
pub type StoreResult<T> = Result<T, OrchestratorError>;

/// What registering a campaign did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Registration {
    /// Current revision of the campaign (hash of its sorted job ids).
    pub revision: String,
    /// Jobs in the revision.
    pub jobs: usize,
    /// Jobs that were not in the database before.
    pub inserted: u64,
}

/// A job claimed by a worker.
#[derive(Clone, Debug)]
pub struct ClaimedJob {
    /// Job id.
    pub id: String,
    /// Its scene.
    pub scene: Scene,
    /// Attempt number of this claim (1 for the first).
    pub attempt: i64,
    /// Worker name that holds it.
    pub worker: String,
}

/// How a failed attempt is classified.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    /// Would fail again (invalid scene, divergence, engine panic, retries used up):
    /// the job becomes `failed`.
    Permanent,
    /// May pass on retry (I/O): the job goes back to `pending`.
    Retry,
}

/// Job counts of one campaign's current revision, and what `status` shows with them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CampaignStatus {
    /// Campaign name.
    pub campaign: String,
    /// Current revision.
    pub revision: String,
    /// Symmetry mode of the current revision.
    pub symmetry: String,
    /// Numerics revisions of the current jobs' scenes (see `oddflow_runner::Events`),
    /// e.g. "2", or "1 (old)" for a campaign queued before revision 2, "1+2" when mixed.
    pub numerics: String,
    /// All jobs.
    pub jobs: i64,
    /// Waiting to run.
    pub pending: i64,
    /// Claimed by a worker.
    pub running: i64,
    /// Finished with a result.
    pub done: i64,
    /// Failed permanently (or out of attempts).
    pub failed: i64,
    /// Skipped by symmetry, filled from a mirror image.
    pub derived: i64,
    /// Checkpoint interval (strain) of the current revision's definition.
    pub checkpoint_every: Option<f64>,
    /// Mean wall seconds of the last attempt of the finished jobs, if any.
    pub mean_job_seconds: Option<f64>,
    /// Strain fraction already covered by the running jobs (sum over them).
    pub running_fraction: f64,
    /// Failed jobs: (label, error).
    pub failures: Vec<(String, String)>,
    /// Finished jobs whose runs did not reach a steady state: (label, reason). They are
    /// kept, and left out of every average.
    pub unsteady: Vec<(String, String)>,
    /// Finished jobs stored before steadiness was measured (steady: unknown).
    pub steady_unknown: i64,
    /// Running jobs, with their owners' leases.
    pub running_jobs: Vec<RunningJob>,
    /// The builds that made the current jobs' attempts and results, first used first.
    pub builds: Vec<BuildUse>,
}

/// One build (program version and source revision, see [`crate::BUILD`]) a campaign used.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BuildUse {
    /// The build, or [`crate::UNKNOWN_BUILD`] for rows stored before builds were recorded.
    pub build: String,
    /// Attempts it ran.
    pub attempts: i64,
    /// Results it made (committed results of the current jobs).
    pub results: i64,
}

/// A job in state `running`, as `status` shows it.
#[derive(Clone, Debug, PartialEq)]
pub struct RunningJob {
    /// Job id and key fields.
    pub label: String,
    /// Worker that claimed it.
    pub worker: String,
    /// Strain reached at the last heartbeat.
    pub strain: f64,
    /// Total strain of the job.
    pub total: f64,
    /// Owner and heartbeat.
    pub lease: Lease,
}

/// A campaign's current revision and its stored definition.
#[derive(Clone, Debug, PartialEq)]
pub struct CampaignDefinition {
    /// Current revision.
    pub revision: String,
    /// `simulate` or `derive`.
    pub symmetry: String,
    /// Canonical JSON of the checked campaign.
    pub definition: String,
}

/// A job of a campaign's current revision with the result it contributes: its own for a
/// finished job, its mirror image's for a derived one (odd quantities then take
/// `odd_parity`), none otherwise.
#[derive(Clone, Debug, PartialEq)]
pub struct JobResult {
    /// Job id.
    pub id: String,
    /// Friction model name.
    pub model: String,
    /// Friction variant label (empty: the defaults).
    pub variant: String,
    /// Flow name.
    pub flow: String,
    /// Areal fraction.
    pub phi: f64,
    /// Rate sign.
    pub sign: i64,
    /// Seed.
    pub seed: i64,
    /// Job state.
    pub state: String,
    /// Factor on odd quantities (−1 for a job derived by a reflection).
    pub odd_parity: i64,
    /// The job's scene (canonical JSON).
    pub scene: String,
    /// The contributing `RunResult` as JSON.
    pub result_json: Option<String>,
    /// The build that made the contributing result ([`crate::UNKNOWN_BUILD`] when not
    /// recorded, or without a result).
    pub build: String,
}

/// The storage interface of the orchestrator.
pub trait Store: Send + Sync + 'static {
    /// Inserts the campaign's jobs (existing ones are left alone), makes its job set the
    /// current revision and sets each job to be run or derived per its plan.
    fn register(
        &self,
        campaign: &Campaign,
        source_file: Option<&Path>,
    ) -> impl Future<Output = StoreResult<Registration>> + Send;

    /// Owners and heartbeats of all running jobs.
    fn leases(&self) -> impl Future<Output = StoreResult<Vec<Lease>>> + Send;

    /// Puts a running job back to `pending` if it still has the owner of `lease`;
    /// returns whether it did.
    fn requeue(&self, lease: &Lease) -> impl Future<Output = StoreResult<bool>> + Send;

    /// Puts the failed jobs of a campaign back to `pending`; returns how many.
    fn reset_failed(&self, campaign: &str) -> impl Future<Output = StoreResult<u64>> + Send;

    /// Claims the next pending job of the campaign for `worker`, or `None` when none is left.
    fn claim(
        &self,
        campaign: &str,
        owner: &Owner,
        worker: &str,
    ) -> impl Future<Output = StoreResult<Option<ClaimedJob>>> + Send;

    /// Records that this attempt resumed from a checkpoint.
    fn note_resumed(&self, job: &ClaimedJob) -> impl Future<Output = StoreResult<()>> + Send;

    /// Records the build (see [`crate::BUILD`]) that runs this attempt; [`Store::complete`]
    /// copies it to the result.
    fn note_build(
        &self,
        job: &ClaimedJob,
        build: &str,
    ) -> impl Future<Output = StoreResult<()>> + Send;

    /// Refreshes the lease of every job `owner` runs and records their strain.
    fn heartbeat(
        &self,
        owner: &Owner,
        progress: &[(String, f64)],
    ) -> impl Future<Output = StoreResult<()>> + Send;

    /// Stores the result and marks the job `done`, in one transaction. Returns `false`
    /// (and changes nothing) when the job is no longer held by `owner`.
    fn complete(
        &self,
        job: &ClaimedJob,
        owner: &Owner,
        result: &RunResult,
    ) -> impl Future<Output = StoreResult<bool>> + Send;

    /// Puts an interrupted job back to `pending` (its checkpoint is kept).
    fn release(
        &self,
        job: &ClaimedJob,
        owner: &Owner,
        strain: f64,
    ) -> impl Future<Output = StoreResult<()>> + Send;

    /// Records a failed attempt: the job becomes `failed` or, for [`Failure::Retry`],
    /// `pending` again.
    fn fail(
        &self,
        job: &ClaimedJob,
        owner: &Owner,
        error: &str,
        failure: Failure,
    ) -> impl Future<Output = StoreResult<()>> + Send;

    /// Counts and failures per campaign (all campaigns when `campaign` is `None`).
    fn status(
        &self,
        campaign: Option<&str>,
    ) -> impl Future<Output = StoreResult<Vec<CampaignStatus>>> + Send;

    /// Rows of one of the aggregate views, sorted, filtered.
    fn table(&self, view: View, filter: &Filter)
    -> impl Future<Output = StoreResult<Table>> + Send;

    /// The current revision and stored definition of a campaign, if it exists.
    fn definition(
        &self,
        campaign: &str,
    ) -> impl Future<Output = StoreResult<Option<CampaignDefinition>>> + Send;

    /// Every job of the campaign's current revision with the result it contributes.
    fn job_results(
        &self,
        campaign: &str,
    ) -> impl Future<Output = StoreResult<Vec<JobResult>>> + Send;

    /// A job's scene (JSON), series format and stored time series blob, if it has one.
    fn series(
        &self,
        job_id: &str,
    ) -> impl Future<Output = StoreResult<Option<(String, i64, Vec<u8>)>>> + Send;

    /// (pending, running) jobs of the campaign's current revision: the cheap question a
    /// lingering worker asks at every heartbeat ([`Store::status`] reads much more).
    fn busy(&self, campaign: &str) -> impl Future<Output = StoreResult<(i64, i64)>> + Send;
}

/// How a job is named in `status`: id and key fields.
pub(crate) fn job_label(
    id: &str,
    model: &str,
    flow: &str,
    phi: f64,
    sign: i64,
    seed: i64,
) -> String {
    format!("{id} {model} {flow} phi={phi} rate={sign:+} seed={seed}")
}

/// Separates the distinct stored numerics objects that the status query hands to
/// [`numerics_label`] (the record separator, which JSON text never holds unescaped).
pub const NUMERICS_SEPARATOR: char = '\u{1e}';

/// The numerics revision of one stored `numerics` object (fields added since revision 1
/// read as what they were before they existed; `Some(None)` for custom settings), `None`
/// when it does not parse.
fn stored_revision(json: &str) -> Option<Option<u32>> {
    crate::campaign::stored_numerics(&mut serde_json::Deserializer::from_str(json))
        .ok()
        .map(|n| n.revision())
}

/// The numerics label of a campaign from the distinct stored `numerics` objects of its
/// jobs (JSON, separated by [`NUMERICS_SEPARATOR`]): the published revisions they are
/// (`custom` for settings that are none, last), "(old)" when every one is a published
/// revision older than the current.
pub fn numerics_label(numerics: &str) -> String {
    // custom (None) sorts after every revision
    let mut revs: Vec<Option<u32>> = numerics
        .split(NUMERICS_SEPARATOR)
        .filter(|n| !n.trim().is_empty())
        .filter_map(stored_revision)
        .collect();
    revs.sort_unstable_by_key(|r| r.unwrap_or(u32::MAX));
    revs.dedup();
    if revs.is_empty() {
        return "-".into();
    }
    let list: Vec<String> = revs
        .iter()
        .map(|r| r.map_or_else(|| oddflow_runner::CUSTOM.to_owned(), |r| r.to_string()))
        .collect();
    // "(old)" when every job runs at a published revision older than the current one
    let current = revs.contains(&Some(oddflow_runner::NUMERICS_REVISION)) || revs.contains(&None);
    format!("{}{}", list.join("+"), if current { "" } else { " (old)" })
}

#[cfg(test)]
mod numerics_tests {
    use super::{NUMERICS_SEPARATOR, numerics_label};

    /// Stored numerics as a scene of today writes them, with `fields` over the defaults
    /// (a field set to null is left out, as a store of an earlier revision left it).
    fn stored(fields: serde_json::Value) -> String {
        let mut v = serde_json::to_value(oddflow_runner::Numerics::default()).unwrap();
        for (k, x) in fields.as_object().unwrap() {
            if x.is_null() {
                v.as_object_mut().unwrap().remove(k);
            } else {
                v[k] = x.clone();
            }
        }
        v.to_string()
    }

    fn label(list: &[serde_json::Value]) -> String {
        let joined: Vec<String> = list.iter().map(|f| stored(f.clone())).collect();
        numerics_label(&joined.join(&NUMERICS_SEPARATOR.to_string()))
    }

    #[test]
    fn a_campaign_is_labelled_with_the_revisions_of_its_stored_numerics() {
        use serde_json::json;
        let rev2 = json!({"events": "consistent", "relaxation": null, "step_control": null});
        let current = oddflow_runner::NUMERICS_REVISION;
        // written before the events field existed: revision 1
        let rev1 = json!({"events": null, "relaxation": null, "step_control": null});
        assert_eq!(label(&[rev1.clone()]), "1 (old)");
        let two = if current > 2 { "2 (old)" } else { "2" };
        assert_eq!(label(&[rev2.clone()]), two);
        assert_eq!(label(&[rev1, rev2.clone()]), format!("1+2{}", &two[1..]));
        assert_eq!(current, 5, "the cases below are written for revision 5");
        // revision 3: the refined decision over revision 2's step control; the stretch
        // relaxation acts only with implicit-stretch (these numerics say euler)
        let rev3 = json!({"events": "refined", "relaxation": null, "step_control": null});
        assert_eq!(label(&[rev3]), "3 (old)");
        let linear3 = json!({"events": "refined", "relaxation": "linear",
            "step_control": null, "integrator": "implicit-stretch"});
        assert_eq!(label(&[linear3]), "custom");
        let exp2 = json!({"events": "consistent", "relaxation": "exponential",
            "step_control": null});
        assert_eq!(label(&[exp2]), "2 (old)");
        let exp2_stretch = json!({"events": "consistent", "relaxation": "exponential",
            "step_control": null, "integrator": "implicit-stretch"});
        assert_eq!(label(&[exp2_stretch]), "custom");
        // a setting from a later revision does not make a scene that revision: it is
        // custom (lagged events under the pair-rate or the stress control)
        for custom in [
            json!({"events": "lagged", "relaxation": null, "step_control": "pair-rms"}),
            json!({"events": "consistent", "relaxation": null, "step_control": "pair-rms"}),
            json!({"events": "lagged", "relaxation": null, "step_control": "stress"}),
        ] {
            assert_eq!(label(&[custom.clone()]), "custom");
            assert_eq!(label(&[rev2.clone(), custom]), "2+custom");
        }
        // the error step control is revision 4 at its default tolerance, custom at another
        let error = json!({"step_control": "error"});
        let default_tol = json!({"step_control": "error", "tolerance": 1.5e-5});
        let tolerance = json!({"step_control": "error", "tolerance": 3e-5});
        assert_eq!(label(&[error.clone(), default_tol]), "4 (old)");
        assert_eq!(label(&[rev2.clone(), error, tolerance]), "2+4+custom");
        // the stress step control is revision 5, today's
        let stress = json!({"step_control": "stress"});
        assert_eq!(label(&[stress.clone()]), "5");
        assert_eq!(label(&[rev2.clone(), stress]), "2+5");
        let custom5 = json!({"step_control": "stress", "tolerance": 3e-3});
        assert_eq!(label(&[custom5.clone()]), "custom");
        assert_eq!(label(&[json!({}), custom5]), "5+custom");
        assert_eq!(label(&[json!({})]), current.to_string());
        assert_eq!(numerics_label(""), "-");
    }
}
