//! What every command that reaches a database shares: the async runtime, durations from
//! flags and the store a `--db` value names.

use std::time::Duration;

use anyhow::{Context, bail};
use oddflow_orchestrator::{DbStore, PgOptions, StoreOptions};

/// The async runtime of the database commands (two worker threads).
pub(crate) fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the async runtime")
}

/// A duration flag of zero or more seconds.
pub(crate) fn seconds(flag: &str, value: f64) -> anyhow::Result<Duration> {
    Duration::try_from_secs_f64(value)
        .map_err(|_| anyhow::anyhow!("--{flag} = {value}: allowed: seconds >= 0"))
}

/// A duration flag that must be positive.
pub(crate) fn positive_seconds(flag: &str, value: f64) -> anyhow::Result<Duration> {
    match Duration::try_from_secs_f64(value) {
        Ok(d) if value > 0.0 => Ok(d),
        _ => bail!("--{flag} = {value}: allowed: seconds > 0"),
    }
}

/// Opens the store `db` names: a SQLite file (`create`: make it if missing) or a
/// PostgreSQL URL.
/// Opens a database that the command only reads: a SQLite file of an older schema through
/// an upgraded snapshot, so the file itself is never migrated.
pub(crate) async fn open_to_read(db: &str, busy_timeout: f64) -> anyhow::Result<DbStore> {
    if oddflow_orchestrator::is_postgres_url(db) {
        return open(db, busy_timeout, false).await;
    }
    let timeout = seconds("busy-timeout", busy_timeout)?;
    let store =
        oddflow_orchestrator::SqliteStore::open_for_reading(std::path::Path::new(db), timeout)
            .await?;
    Ok(DbStore::Sqlite(store))
}

pub(crate) async fn open(db: &str, busy_timeout: f64, create: bool) -> anyhow::Result<DbStore> {
    let opts = StoreOptions {
        busy_timeout: seconds("busy-timeout", busy_timeout)?,
        create,
        read_only: false,
    };
    let pg = PgOptions {
        op_timeout: seconds("busy-timeout", busy_timeout)?.max(Duration::from_secs(1)),
        ..PgOptions::default()
    };
    Ok(DbStore::open(db, &opts, &pg).await?)
}
