//! The campaign orchestrator of oddflow: expands a campaign file into jobs, keeps them in
//! a database (the truth about every job's state), runs them on a fixed number of workers
//! with checkpoints, leases and retries, and serves the aggregate views (means over seeds,
//! rate and chirality parity, mirror consistency).
//!
//! It knows the physics only through `oddflow_runner::run(&Scene, &RunOptions)`.
//!
//! ```no_run
//! # async fn demo() -> Result<(), oddflow_orchestrator::OrchestratorError> {
//! use std::sync::{Arc, atomic::AtomicBool};
//! use oddflow_orchestrator::{Campaign, LogReporter, RunnerOptions, SqliteStore, StoreOptions, run_campaign};
//!
//! let campaign = Campaign::load("campaigns/smoke.toml".as_ref())?;
//! let db = std::path::Path::new("results/oddflow.sqlite");
//! let store = Arc::new(SqliteStore::open(db, &StoreOptions::default()).await?);
//! let stop = Arc::new(AtomicBool::new(false));
//! let opts = RunnerOptions::for_database(db);
//! run_campaign(store.clone(), &campaign, None, opts, stop, Arc::new(LogReporter)).await?;
//! print!("{}", oddflow_orchestrator::text::campaign_summary(store.as_ref(), &campaign.name).await?);
//! # Ok(()) }
//! ```

#![warn(missing_docs)]

mod campaign;
mod engine;
mod error;
pub mod estimate;
mod hash;
mod job;
pub mod number;
mod owner;
mod scheduler;
mod store;
mod symmetry;
pub mod text;
mod ui;

pub use campaign::{Campaign, CampaignFile, GridFile, Stiffness, StiffnessFile, Symmetry};
pub use engine::{Engine, FAKE_FAILING_SEED, FAKE_UNSTEADY_SEED, fake_result};
pub use error::{CampaignError, OrchestratorError};
pub use hash::{canonical_json, fnv1a64};
pub use job::{JobSpec, Plan, Transform};
pub use owner::{Lease, Owner};
pub use scheduler::run::{run_campaign, run_worker};
pub use scheduler::{Outcome, Reporter, RunReport, RunnerOptions, checkpoint_dir};
pub use store::{
    BuildUse, CampaignDefinition, CampaignStatus, Cell, ClaimedJob, DbStore, Dump, Failure, Filter,
    JobResult, PgOptions, PgStore, QUANTITIES, Registration, RunningJob, SOURCE_QUANTITIES,
    SqliteStore, Store, StoreOptions, StoreResult, Table, View, is_postgres_url, redact,
};
pub use ui::{BarsReporter, LogReporter};

/// The build of this program, recorded with every attempt and result: the version and
/// the source revision it was built from (`git describe --always --dirty` at build time,
/// or `$ODDFLOW_SOURCE_REVISION` when set then, else "unknown"), e.g. `0.1.0 (72f623076d6f)`.
pub const BUILD: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (",
    env!("ODDFLOW_SOURCE_REVISION"),
    ")"
);

/// How an attempt or result stored before builds were recorded reads back.
pub const UNKNOWN_BUILD: &str = "unknown build";
