//! The PostgreSQL backend, for campaigns shared by workers on many hosts: the schema from
//! `migrations/postgres/` (the SQLite schema in PostgreSQL's dialect, with the same
//! views giving the same bits), claims with `FOR UPDATE SKIP LOCKED`, and leases in the
//! server's clock so that hosts with skewed clocks still agree on which lease ran out.
//!
//! Credentials come from the URL, `PGPASSWORD` or a `.pgpass` file (as libpq reads them).
//! The store only ever shows the redacted location `postgres://user@host:port/db`: errors,
//! logs and `status` never carry a password.
//!
//! Every operation has a deadline ([`PgOptions::op_timeout`]): a query on a connection
//! whose network path died fails after it instead of hanging until TCP gives up, and the
//! scheduler treats that failure as transient. The sessions also ask the server to
//! probe idle clients (`tcp_keepalives_*`), so a host that vanished mid-session stops
//! holding a server connection within seconds.

mod jobs;
mod views;

use std::future::Future;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Duration;

use sqlx::postgres::{PgConnectOptions, PgPool, PgPoolOptions};

use super::{
    CampaignDefinition, CampaignStatus, ClaimedJob, Failure, Filter, JobResult, Registration,
    Store, StoreResult, Table, View,
};
use crate::campaign::Campaign;
use crate::error::OrchestratorError;
use crate::owner::{Lease, Owner};
use oddflow_runner::RunResult;

/// How to reach the server.
#[derive(Clone, Debug)]
pub struct PgOptions {
    /// Deadline of one store operation (connecting included).
    pub op_timeout: Duration,
    /// Connections of the pool.
    pub max_connections: u32,
}

impl Default for PgOptions {
    fn default() -> Self {
        PgOptions {
            op_timeout: Duration::from_secs(30),
            max_connections: 4,
        }
    }
}

/// Jobs and results in a PostgreSQL database.
#[derive(Clone, Debug)]
pub struct PgStore {
    pool: PgPool,
    /// `postgres://user@host:port/db`, without the password.
    location: String,
    op_timeout: Duration,
}

static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("../../migrations/postgres");

/// Whether a `--db` value names a PostgreSQL database rather than a SQLite file.
pub fn is_postgres_url(db: &str) -> bool {
    db.starts_with("postgres://") || db.starts_with("postgresql://")
}

/// The URL without its password (and without query parameters, which may carry one).
pub fn redact(url: &str) -> String {
    let Some((scheme, rest)) = url.split_once("://") else {
        return "postgres://(unparsable URL)".into();
    };
    let rest = rest.split(['?', '#']).next().unwrap_or("");
    let (auth, host) = match rest.rsplit_once('@') {
        Some((auth, host)) => (Some(auth), host),
        None => (None, rest),
    };
    let user = auth.map(|a| a.split(':').next().unwrap_or(""));
    match user {
        Some(u) if !u.is_empty() => format!("{scheme}://{u}@{host}"),
        _ => format!("{scheme}://{host}"),
    }
}

impl PgStore {
    /// Connects and brings the schema up to date. `url` is `postgres://user[:pw]@host[:port]/db[?sslmode=..]`.
    pub async fn open(url: &str, opts: &PgOptions) -> StoreResult<PgStore> {
        let location = redact(url);
        use sqlx::ConnectOptions as _;
        let connect = PgConnectOptions::from_str(url)
            .map_err(|_| {
                OrchestratorError::InvalidOption(format!(
                    "--db {location}: not a valid PostgreSQL URL; allowed: postgres://user@host[:port]/database[?sslmode=...]"
                ))
            })?
            .application_name("oddflow")
            // Probe idle clients: a vanished host's session goes away within ~10 s.
            .options([
                ("tcp_keepalives_idle", "5"),
                ("tcp_keepalives_interval", "2"),
                ("tcp_keepalives_count", "2"),
                ("client_min_messages", "warning"),
            ])
            .disable_statement_logging();
        let pool = PgPoolOptions::new()
            .max_connections(opts.max_connections)
            .acquire_timeout(opts.op_timeout)
            .connect_lazy_with(connect);
        let store = PgStore {
            pool,
            location,
            op_timeout: opts.op_timeout,
        };
        store.migrate().await?;
        Ok(store)
    }

    /// The redacted location, e.g. `postgres://tester@10.0.0.1:5432/jobs`.
    pub fn location(&self) -> &str {
        &self.location
    }

    /// The connection pool, for queries the trait does not cover (tests, tools).
    pub fn pool(&self) -> &PgPool {
        &self.pool
    }

    /// Closes all connections.
    pub async fn close(&self) {
        self.pool.close().await;
    }

    async fn migrate(&self) -> StoreResult<()> {
        let known = MIGRATOR.iter().map(|m| m.version).max().unwrap_or(0);
        let run = async {
            MIGRATOR
                .run(&self.pool)
                .await
                .map_err(|source| match source {
                    sqlx::migrate::MigrateError::VersionMissing(applied) => {
                        OrchestratorError::SchemaTooNew {
                            path: self.path(),
                            applied,
                            known,
                        }
                    }
                    sqlx::migrate::MigrateError::Execute(e) => self.err("migrating")(e),
                    cause => OrchestratorError::migrate(&self.path(), cause),
                })
        };
        self.timed(run).await
    }

    fn path(&self) -> PathBuf {
        PathBuf::from(&self.location)
    }

    pub(crate) fn err(
        &self,
        context: &'static str,
    ) -> impl FnOnce(sqlx::Error) -> OrchestratorError + '_ {
        move |cause| OrchestratorError::database(&self.path(), context, cause)
    }

    fn corrupt(&self, message: String) -> OrchestratorError {
        OrchestratorError::Corrupt {
            path: self.path(),
            message,
        }
    }

    /// Runs one store operation under the deadline.
    async fn timed<T>(&self, op: impl Future<Output = StoreResult<T>>) -> StoreResult<T> {
        self.timed_for(self.op_timeout, op).await
    }

    /// Runs one store operation under a deadline of its own.
    async fn timed_for<T>(
        &self,
        deadline: Duration,
        op: impl Future<Output = StoreResult<T>>,
    ) -> StoreResult<T> {
        match tokio::time::timeout(deadline, op).await {
            Ok(r) => r,
            Err(_) => Err(OrchestratorError::Unreachable {
                location: self.location.clone(),
                seconds: deadline.as_secs_f64(),
            }),
        }
    }
}

impl Store for PgStore {
    async fn register(
        &self,
        campaign: &Campaign,
        source_file: Option<&Path>,
    ) -> StoreResult<Registration> {
        // Registration of a large campaign is many statements: a longer deadline.
        self.timed_for(
            self.op_timeout * 10,
            jobs::register(self, campaign, source_file),
        )
        .await
    }

    async fn leases(&self) -> StoreResult<Vec<Lease>> {
        self.timed(jobs::leases(self)).await
    }

    async fn requeue(&self, lease: &Lease) -> StoreResult<bool> {
        self.timed(jobs::requeue(self, lease)).await
    }

    async fn reset_failed(&self, campaign: &str) -> StoreResult<u64> {
        self.timed(jobs::reset_failed(self, campaign)).await
    }

    async fn claim(
        &self,
        campaign: &str,
        owner: &Owner,
        worker: &str,
    ) -> StoreResult<Option<ClaimedJob>> {
        self.timed(jobs::claim(self, campaign, owner, worker)).await
    }

    async fn note_resumed(&self, job: &ClaimedJob) -> StoreResult<()> {
        self.timed(jobs::note_resumed(self, job)).await
    }

    async fn note_build(&self, job: &ClaimedJob, build: &str) -> StoreResult<()> {
        self.timed(jobs::note_build(self, job, build)).await
    }

    async fn heartbeat(&self, owner: &Owner, progress: &[(String, f64)]) -> StoreResult<()> {
        self.timed(jobs::heartbeat(self, owner, progress)).await
    }

    async fn complete(
        &self,
        job: &ClaimedJob,
        owner: &Owner,
        result: &RunResult,
    ) -> StoreResult<bool> {
        self.timed(jobs::complete(self, job, owner, result)).await
    }

    async fn release(&self, job: &ClaimedJob, owner: &Owner, strain: f64) -> StoreResult<()> {
        self.timed(jobs::release(self, job, owner, strain)).await
    }

    async fn fail(
        &self,
        job: &ClaimedJob,
        owner: &Owner,
        error: &str,
        failure: Failure,
    ) -> StoreResult<()> {
        self.timed(jobs::fail(self, job, owner, error, failure))
            .await
    }

    async fn status(&self, campaign: Option<&str>) -> StoreResult<Vec<CampaignStatus>> {
        self.timed(views::status(self, campaign)).await
    }

    async fn table(&self, view: View, filter: &Filter) -> StoreResult<Table> {
        self.timed(views::table(self, view, filter)).await
    }

    async fn definition(&self, campaign: &str) -> StoreResult<Option<CampaignDefinition>> {
        self.timed(jobs::definition(self, campaign)).await
    }

    async fn job_results(&self, campaign: &str) -> StoreResult<Vec<JobResult>> {
        self.timed(jobs::job_results(self, campaign)).await
    }

    async fn busy(&self, campaign: &str) -> StoreResult<(i64, i64)> {
        self.timed(jobs::busy(self, campaign)).await
    }

    async fn series(&self, job_id: &str) -> StoreResult<Option<(String, i64, Vec<u8>)>> {
        self.timed(jobs::series(self, job_id)).await
    }
}

#[cfg(test)]
mod tests {
    use super::{is_postgres_url, redact};

    #[test]
    fn urls_are_redacted_and_recognised() {
        assert_eq!(
            redact("postgres://alice:s3cret@db.example:5432/jobs?sslmode=require&password=x"),
            "postgres://alice@db.example:5432/jobs"
        );
        assert_eq!(redact("postgresql://db/jobs"), "postgresql://db/jobs");
        assert_eq!(redact("postgres://:pw@h/j"), "postgres://h/j");
        assert!(!redact("postgres://a:p%40ss@h/j").contains("p%40ss"));
        assert!(is_postgres_url("postgres://h/j") && is_postgres_url("postgresql://h/j"));
        assert!(!is_postgres_url("results/oddflow.sqlite"));
    }
}

impl super::sql::Backend for PgStore {
    type Db = sqlx::Postgres;
    // two hosts registering the same campaign at once would race on the campaign row
    const REGISTRATION_LOCK: Option<&'static str> =
        Some("LOCK TABLE campaigns IN SHARE ROW EXCLUSIVE MODE");

    fn pool(&self) -> &PgPool {
        &self.pool
    }

    fn err(&self, context: &'static str) -> impl FnOnce(sqlx::Error) -> OrchestratorError + '_ {
        PgStore::err(self, context)
    }
}
