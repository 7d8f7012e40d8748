//! The SQLite backend: one database file in WAL mode with a busy timeout, its schema only
//! from the migrations in `migrations/` (a database with a migration this binary does not
//! know is refused), and queries written against the views those migrations create.

mod jobs;
mod snapshot;
mod views;

pub(crate) use views::{Kind, view_sql, view_table};

use std::path::{Path, PathBuf};
use std::time::Duration;

use sqlx::Row;
use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous,
};

use super::{
    CampaignDefinition, CampaignStatus, ClaimedJob, Failure, Filter, JobResult, Registration,
    Store, StoreResult, Table, View,
};
use crate::campaign::Campaign;
use crate::error::OrchestratorError;
use crate::owner::{Lease, Owner};
use oddflow_runner::RunResult;

/// How to open the database.
#[derive(Clone, Debug)]
pub struct StoreOptions {
    /// How long a statement waits for a lock held by another connection or process.
    pub busy_timeout: Duration,
    /// Create the file (and its directory) if it does not exist.
    pub create: bool,
    /// Open read-only: nothing is written and the schema is not migrated (a database
    /// without this binary's newest migrations is refused with
    /// [`OrchestratorError::SchemaTooOld`]).
    pub read_only: bool,
}

impl Default for StoreOptions {
    fn default() -> Self {
        StoreOptions {
            busy_timeout: Duration::from_secs(30),
            create: true,
            read_only: false,
        }
    }
}

/// Jobs and results in one SQLite file.
#[derive(Clone, Debug)]
pub struct SqliteStore {
    pool: SqlitePool,
    path: PathBuf,
    busy_timeout: Duration,
    /// Temporary directory of an upgraded snapshot this store reads, removed on close.
    snapshot: Option<PathBuf>,
}

static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("../../migrations");

/// Migrations whose text changed after databases applied it in comments only: the version
/// and the SHA-384 checksum (hex) of the text those databases applied. Opening such a
/// database records the current text's checksum instead, so that a comment does not stop
/// it from opening; a checksum that matches neither is still refused.
const COMMENT_ONLY_REVISIONS: &[(i64, &str)] = &[(
    // the views' comments named the physics document by an earlier name
    20251213000001,
    "0DC37E773B2F481A553A9FA21CFC4C521B893A166A382B7A379FF074EA9FB48E0F989749B17CF32491C2E91DD27EDB27",
)];

/// Bytes of an upper- or lower-case hex string (the constants above).
fn hex_bytes(hex: &str) -> Vec<u8> {
    (0..hex.len() / 2)
        .map(|k| u8::from_str_radix(&hex[2 * k..2 * k + 2], 16).unwrap_or(0))
        .collect()
}

impl SqliteStore {
    /// Opens (or creates) the database and brings its schema up to date.
    pub async fn open(path: &Path, opts: &StoreOptions) -> StoreResult<SqliteStore> {
        if !opts.create && !path.exists() {
            return Err(OrchestratorError::NoDatabase {
                path: path.to_owned(),
            });
        }
        if opts.read_only {
            return Self::open_read_only(path, opts).await;
        }
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(OrchestratorError::io(dir))?;
        }
        let connect = SqliteConnectOptions::new()
            .filename(path)
            .create_if_missing(opts.create)
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Normal)
            .foreign_keys(true)
            .busy_timeout(opts.busy_timeout);
        let pool = SqlitePoolOptions::new()
            .max_connections(4)
            .acquire_timeout(opts.busy_timeout + Duration::from_secs(30))
            .connect_with(connect)
            .await
            .map_err(|e| map_sqlx(path, opts.busy_timeout, "opening", e))?;
        let store = SqliteStore {
            pool,
            path: path.to_owned(),
            busy_timeout: opts.busy_timeout,
            snapshot: None,
        };
        store.migrate().await?;
        Ok(store)
    }

    async fn open_read_only(path: &Path, opts: &StoreOptions) -> StoreResult<SqliteStore> {
        if !path.exists() {
            return Err(OrchestratorError::NoDatabase {
                path: path.to_owned(),
            });
        }
        let connect = SqliteConnectOptions::new()
            .filename(path)
            .read_only(true)
            .create_if_missing(false)
            .busy_timeout(opts.busy_timeout);
        let pool = SqlitePoolOptions::new()
            .max_connections(2)
            .connect_with(connect)
            .await
            .map_err(|e| map_sqlx(path, opts.busy_timeout, "opening read-only", e))?;
        let store = SqliteStore {
            pool,
            path: path.to_owned(),
            busy_timeout: opts.busy_timeout,
            snapshot: None,
        };
        let known = Self::known_schema_version();
        if let Some(applied) = store.unknown_migration().await? {
            return Err(OrchestratorError::SchemaTooNew {
                path: path.to_owned(),
                applied,
                known,
            });
        }
        let applied = store.applied_version().await?;
        if applied < known {
            return Err(OrchestratorError::SchemaTooOld {
                path: path.to_owned(),
                applied,
                known,
            });
        }
        Ok(store)
    }

    /// Whether the database has sqlx's migration table.
    async fn has_migrations(&self) -> StoreResult<bool> {
        let table: Option<String> = sqlx::query_scalar(
            "SELECT name FROM sqlite_master WHERE type = 'table' AND name = '_sqlx_migrations'",
        )
        .fetch_optional(&self.pool)
        .await
        .map_err(self.err("reading the schema version"))?;
        Ok(table.is_some())
    }

    /// Newest applied migration (0 for a database without any).
    async fn applied_version(&self) -> StoreResult<i64> {
        if !self.has_migrations().await? {
            return Ok(0);
        }
        let v: Option<i64> = sqlx::query_scalar("SELECT MAX(version) FROM _sqlx_migrations")
            .fetch_one(&self.pool)
            .await
            .map_err(self.err("reading the schema version"))?;
        Ok(v.unwrap_or(0))
    }

    /// The database file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The connection pool, for queries the trait does not cover (tests, tools).
    pub fn pool(&self) -> &SqlitePool {
        &self.pool
    }

    /// Closes all connections (checkpointing the WAL), and removes the snapshot a store
    /// of [`SqliteStore::open_for_reading`] read.
    pub async fn close(&self) {
        self.pool.close().await;
        if let Some(dir) = &self.snapshot {
            let _ = std::fs::remove_dir_all(dir);
        }
    }

    /// Newest migration version this binary ships.
    pub fn known_schema_version() -> i64 {
        MIGRATOR.iter().map(|m| m.version).max().unwrap_or(0)
    }

    async fn migrate(&self) -> StoreResult<()> {
        let known = Self::known_schema_version();
        if let Some(unknown) = self.unknown_migration().await? {
            return Err(OrchestratorError::SchemaTooNew {
                path: self.path.clone(),
                applied: unknown,
                known,
            });
        }
        self.accept_comment_revisions().await?;
        MIGRATOR
            .run(&self.pool)
            .await
            .map_err(|source| match source {
                sqlx::migrate::MigrateError::VersionMissing(applied) => {
                    OrchestratorError::SchemaTooNew {
                        path: self.path.clone(),
                        applied,
                        known,
                    }
                }
                sqlx::migrate::MigrateError::Execute(e) if is_locked(&e) => self.locked(),
                cause => OrchestratorError::migrate(&self.path, cause),
            })
    }

    /// Brings the checksums of migrations applied before a comment-only change
    /// ([`COMMENT_ONLY_REVISIONS`]) to the current text's.
    async fn accept_comment_revisions(&self) -> StoreResult<()> {
        if !self.has_migrations().await? {
            return Ok(());
        }
        for &(version, old) in COMMENT_ONLY_REVISIONS {
            let Some(m) = MIGRATOR.iter().find(|m| m.version == version) else {
                continue;
            };
            let old = hex_bytes(old);
            // read first: only a database that applied the older text is written to
            let applied: Option<Vec<u8>> =
                sqlx::query_scalar("SELECT checksum FROM _sqlx_migrations WHERE version = ?")
                    .bind(version)
                    .fetch_optional(&self.pool)
                    .await
                    .map_err(self.err("reading the schema version"))?;
            if applied.as_deref() != Some(&old[..]) {
                continue;
            }
            sqlx::query(
                "UPDATE _sqlx_migrations SET checksum = ? WHERE version = ? AND checksum = ?",
            )
            .bind(&m.checksum[..])
            .bind(version)
            .bind(old)
            .execute(&self.pool)
            .await
            .map_err(self.err("updating a migration's checksum"))?;
        }
        Ok(())
    }

    /// The newest applied migration that this binary does not know, if any.
    async fn unknown_migration(&self) -> StoreResult<Option<i64>> {
        if !self.has_migrations().await? {
            return Ok(None);
        }
        let rows = sqlx::query("SELECT version FROM _sqlx_migrations ORDER BY version DESC")
            .fetch_all(&self.pool)
            .await
            .map_err(self.err("reading the schema version"))?;
        for row in rows {
            let version: i64 = row
                .try_get(0)
                .map_err(self.err("reading the schema version"))?;
            if !MIGRATOR.iter().any(|m| m.version == version) {
                return Ok(Some(version));
            }
        }
        Ok(None)
    }

    /// Maps a query error, recognising a lock held too long by another process.
    pub(crate) fn err(
        &self,
        context: &'static str,
    ) -> impl FnOnce(sqlx::Error) -> OrchestratorError + '_ {
        move |cause| map_sqlx(&self.path, self.busy_timeout, context, cause)
    }

    fn locked(&self) -> OrchestratorError {
        OrchestratorError::Locked {
            path: self.path.clone(),
            waited_seconds: self.busy_timeout.as_secs_f64(),
        }
    }

    fn corrupt(&self, message: String) -> OrchestratorError {
        OrchestratorError::Corrupt {
            path: self.path.clone(),
            message,
        }
    }
}

fn map_sqlx(
    path: &Path,
    busy: Duration,
    context: &'static str,
    cause: sqlx::Error,
) -> OrchestratorError {
    if is_locked(&cause) {
        OrchestratorError::Locked {
            path: path.to_owned(),
            waited_seconds: busy.as_secs_f64(),
        }
    } else {
        OrchestratorError::database(path, context, cause)
    }
}

/// SQLITE_BUSY or SQLITE_LOCKED (any extended code), or a pool that timed out waiting.
fn is_locked(e: &sqlx::Error) -> bool {
    match e {
        sqlx::Error::Database(d) => {
            let code = d.code().and_then(|c| c.parse::<i64>().ok()).unwrap_or(0);
            matches!(code & 0xff, 5 | 6) || d.message().contains("database is locked")
        }
        sqlx::Error::PoolTimedOut => true,
        _ => false,
    }
}

impl Store for SqliteStore {
    async fn register(
        &self,
        campaign: &Campaign,
        source_file: Option<&Path>,
    ) -> StoreResult<Registration> {
        jobs::register(self, campaign, source_file).await
    }

    async fn leases(&self) -> StoreResult<Vec<Lease>> {
        jobs::leases(self).await
    }

    async fn requeue(&self, lease: &Lease) -> StoreResult<bool> {
        jobs::requeue(self, lease).await
    }

    async fn reset_failed(&self, campaign: &str) -> StoreResult<u64> {
        jobs::reset_failed(self, campaign).await
    }

    async fn claim(
        &self,
        campaign: &str,
        owner: &Owner,
        worker: &str,
    ) -> StoreResult<Option<ClaimedJob>> {
        jobs::claim(self, campaign, owner, worker).await
    }

    async fn note_resumed(&self, job: &ClaimedJob) -> StoreResult<()> {
        jobs::note_resumed(self, job).await
    }

    async fn note_build(&self, job: &ClaimedJob, build: &str) -> StoreResult<()> {
        jobs::note_build(self, job, build).await
    }

    async fn heartbeat(&self, owner: &Owner, progress: &[(String, f64)]) -> StoreResult<()> {
        jobs::heartbeat(self, owner, progress).await
    }

    async fn complete(
        &self,
        job: &ClaimedJob,
        owner: &Owner,
        result: &RunResult,
    ) -> StoreResult<bool> {
        jobs::complete(self, job, owner, result).await
    }

    async fn release(&self, job: &ClaimedJob, owner: &Owner, strain: f64) -> StoreResult<()> {
        jobs::release(self, job, owner, strain).await
    }

    async fn fail(
        &self,
        job: &ClaimedJob,
        owner: &Owner,
        error: &str,
        failure: Failure,
    ) -> StoreResult<()> {
        jobs::fail(self, job, owner, error, failure).await
    }

    async fn status(&self, campaign: Option<&str>) -> StoreResult<Vec<CampaignStatus>> {
        views::status(self, campaign).await
    }

    async fn table(&self, view: View, filter: &Filter) -> StoreResult<Table> {
        views::table(self, view, filter).await
    }

    async fn definition(&self, campaign: &str) -> StoreResult<Option<CampaignDefinition>> {
        jobs::definition(self, campaign).await
    }

    async fn job_results(&self, campaign: &str) -> StoreResult<Vec<JobResult>> {
        jobs::job_results(self, campaign).await
    }

    async fn busy(&self, campaign: &str) -> StoreResult<(i64, i64)> {
        jobs::busy(self, campaign).await
    }

    async fn series(&self, job_id: &str) -> StoreResult<Option<(String, i64, Vec<u8>)>> {
        jobs::series(self, job_id).await
    }
}

impl super::sql::Backend for SqliteStore {
    type Db = sqlx::Sqlite;
    const REGISTRATION_LOCK: Option<&'static str> = None;

    fn pool(&self) -> &SqlitePool {
        &self.pool
    }

    fn err(&self, context: &'static str) -> impl FnOnce(sqlx::Error) -> OrchestratorError + '_ {
        SqliteStore::err(self, context)
    }
}
