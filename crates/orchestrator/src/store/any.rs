//! The store a `--db` value names: a path is a SQLite file, a `postgres://` URL a
//! PostgreSQL database.

use std::path::{Path, PathBuf};

use super::dump::{self, Dump};
use super::{
    CampaignDefinition, CampaignStatus, ClaimedJob, Failure, Filter, JobResult, PgOptions, PgStore,
    Registration, SqliteStore, Store, StoreOptions, StoreResult, Table, View, is_postgres_url,
};
use crate::campaign::Campaign;
use crate::error::OrchestratorError;
use crate::owner::{Lease, Owner};
use oddflow_runner::RunResult;

/// Either backend.
#[derive(Clone, Debug)]
pub enum DbStore {
    /// A SQLite file.
    Sqlite(SqliteStore),
    /// A PostgreSQL database.
    Postgres(PgStore),
}

impl DbStore {
    /// Opens the store `db` names (a path or a `postgres://` URL).
    pub async fn open(db: &str, sqlite: &StoreOptions, pg: &PgOptions) -> StoreResult<DbStore> {
        if is_postgres_url(db) {
            Ok(DbStore::Postgres(PgStore::open(db, pg).await?))
        } else if db.contains("://") {
            Err(OrchestratorError::InvalidOption(format!(
                "--db {}: allowed: a SQLite file path or a postgres:// URL",
                super::redact(db)
            )))
        } else {
            Ok(DbStore::Sqlite(
                SqliteStore::open(Path::new(db), sqlite).await?,
            ))
        }
    }

    /// Where the store is, for messages: the file, or the URL without its password.
    pub fn location(&self) -> String {
        match self {
            DbStore::Sqlite(s) => s.path().display().to_string(),
            DbStore::Postgres(p) => p.location().to_owned(),
        }
    }

    /// The default checkpoint directory: beside a SQLite file; for a server, under
    /// `results/checkpoints/<database>` of the working directory (give a shared
    /// directory with `--checkpoints` when workers run on several hosts).
    pub fn default_checkpoints(&self) -> PathBuf {
        match self {
            DbStore::Sqlite(s) => crate::scheduler::checkpoint_dir(s.path()),
            DbStore::Postgres(p) => {
                let db = p.location().rsplit('/').next().unwrap_or("postgres");
                PathBuf::from("results/checkpoints").join(format!("pg-{db}"))
            }
        }
    }

    /// Closes the connections.
    pub async fn close(&self) {
        match self {
            DbStore::Sqlite(s) => s.close().await,
            DbStore::Postgres(p) => p.close().await,
        }
    }

    fn db_err(&self, context: &'static str) -> impl FnOnce(sqlx::Error) -> OrchestratorError {
        let path = PathBuf::from(self.location());
        move |cause| OrchestratorError::database(&path, context, cause)
    }

    /// Every row of one campaign (or of all, for `None`).
    pub async fn dump(&self, campaign: Option<&str>) -> StoreResult<Dump> {
        let e = self.db_err("reading campaigns to export");
        let d = match self {
            DbStore::Sqlite(s) => dump::read_sqlite(s.pool(), campaign).await,
            DbStore::Postgres(p) => dump::read_postgres(p.pool(), campaign).await,
        }
        .map_err(e)?;
        if let (Some(c), true) = (campaign, d.campaigns.is_empty()) {
            return Err(OrchestratorError::InvalidOption(format!(
                "campaign = {c:?}: not in {}",
                self.location()
            )));
        }
        Ok(d)
    }

    /// Writes a dump in one transaction. A campaign already present is an error unless
    /// `replace`, which deletes its rows first.
    pub async fn load(&self, d: &Dump, replace: bool) -> StoreResult<()> {
        let e = self.db_err("writing exported campaigns");
        let clash = match self {
            DbStore::Sqlite(s) => dump::write_sqlite(s.pool(), d, replace).await,
            DbStore::Postgres(p) => dump::write_postgres(p.pool(), d, replace).await,
        }
        .map_err(e)?;
        if clash.is_empty() {
            Ok(())
        } else {
            Err(OrchestratorError::InvalidOption(format!(
                "campaign {} already in {}: nothing was written; pass --replace to overwrite it",
                clash.join(", "),
                self.location()
            )))
        }
    }
}

macro_rules! both {
    ($self:ident, $s:ident => $e:expr) => {
        match $self {
            DbStore::Sqlite($s) => $e,
            DbStore::Postgres($s) => $e,
        }
    };
}

impl Store for DbStore {
    async fn register(
        &self,
        campaign: &Campaign,
        source_file: Option<&Path>,
    ) -> StoreResult<Registration> {
        both!(self, s => s.register(campaign, source_file).await)
    }

    async fn leases(&self) -> StoreResult<Vec<Lease>> {
        both!(self, s => s.leases().await)
    }

    async fn requeue(&self, lease: &Lease) -> StoreResult<bool> {
        both!(self, s => s.requeue(lease).await)
    }

    async fn reset_failed(&self, campaign: &str) -> StoreResult<u64> {
        both!(self, s => s.reset_failed(campaign).await)
    }

    async fn claim(
        &self,
        campaign: &str,
        owner: &Owner,
        worker: &str,
    ) -> StoreResult<Option<ClaimedJob>> {
        both!(self, s => s.claim(campaign, owner, worker).await)
    }

    async fn note_resumed(&self, job: &ClaimedJob) -> StoreResult<()> {
        both!(self, s => s.note_resumed(job).await)
    }

    async fn note_build(&self, job: &ClaimedJob, build: &str) -> StoreResult<()> {
        both!(self, s => s.note_build(job, build).await)
    }

    async fn heartbeat(&self, owner: &Owner, progress: &[(String, f64)]) -> StoreResult<()> {
        both!(self, s => s.heartbeat(owner, progress).await)
    }

    async fn complete(
        &self,
        job: &ClaimedJob,
        owner: &Owner,
        result: &RunResult,
    ) -> StoreResult<bool> {
        both!(self, s => s.complete(job, owner, result).await)
    }

    async fn release(&self, job: &ClaimedJob, owner: &Owner, strain: f64) -> StoreResult<()> {
        both!(self, s => s.release(job, owner, strain).await)
    }

    async fn fail(
        &self,
        job: &ClaimedJob,
        owner: &Owner,
        error: &str,
        failure: Failure,
    ) -> StoreResult<()> {
        both!(self, s => s.fail(job, owner, error, failure).await)
    }

    async fn status(&self, campaign: Option<&str>) -> StoreResult<Vec<CampaignStatus>> {
        both!(self, s => s.status(campaign).await)
    }

    async fn table(&self, view: View, filter: &Filter) -> StoreResult<Table> {
        both!(self, s => s.table(view, filter).await)
    }

    async fn definition(&self, campaign: &str) -> StoreResult<Option<CampaignDefinition>> {
        both!(self, s => s.definition(campaign).await)
    }

    async fn job_results(&self, campaign: &str) -> StoreResult<Vec<JobResult>> {
        both!(self, s => s.job_results(campaign).await)
    }

    async fn busy(&self, campaign: &str) -> StoreResult<(i64, i64)> {
        both!(self, s => s.busy(campaign).await)
    }

    async fn series(&self, job_id: &str) -> StoreResult<Option<(String, i64, Vec<u8>)>> {
        both!(self, s => s.series(job_id).await)
    }
}
