//! Reading a database of an older schema without migrating it: an upgraded snapshot in a
//! temporary directory, removed when the store closes.

use std::path::Path;
use std::time::Duration;

use sqlx::sqlite::{SqliteConnectOptions, SqlitePoolOptions};

use super::{SqliteStore, map_sqlx};
use crate::error::OrchestratorError;
use crate::store::{StoreOptions, StoreResult};

impl SqliteStore {
    /// Opens a database to read it and never write it: read-only when its schema is
    /// current; when older, a snapshot of it (`VACUUM INTO` from a read-only connection, so
    /// it includes what the WAL holds) in a new temporary directory, migrated there and
    /// removed by [`SqliteStore::close`].
    pub async fn open_for_reading(path: &Path, busy_timeout: Duration) -> StoreResult<SqliteStore> {
        let read_only = StoreOptions {
            create: false,
            read_only: true,
            busy_timeout,
        };
        let store = match Self::open(path, &read_only).await {
            Err(OrchestratorError::SchemaTooOld { .. }) => {
                Self::open_read_only_raw(path, busy_timeout).await?
            }
            other => return other,
        };
        let dir = std::env::temp_dir().join(format!(
            "oddflow-upgrade-{}-{}",
            std::process::id(),
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos())
        ));
        std::fs::create_dir_all(&dir).map_err(OrchestratorError::io(&dir))?;
        let file = dir.join("upgraded.sqlite");
        tracing::info!(
            "{} has an older schema: reading an upgraded snapshot of it",
            path.display()
        );
        let snapshot = sqlx::query("VACUUM INTO ?1")
            .bind(file.to_string_lossy().into_owned())
            .execute(&store.pool)
            .await
            .map_err(store.err("taking a snapshot"));
        store.close().await;
        snapshot?;
        let writable = StoreOptions {
            create: false,
            read_only: false,
            busy_timeout,
        };
        match Self::open(&file, &writable).await {
            Ok(s) => Ok(SqliteStore {
                snapshot: Some(dir),
                ..s
            }),
            Err(e) => {
                let _ = std::fs::remove_dir_all(&dir);
                Err(e)
            }
        }
    }

    /// A read-only connection with no schema check (for the snapshot above).
    async fn open_read_only_raw(path: &Path, busy_timeout: Duration) -> StoreResult<SqliteStore> {
        let connect = SqliteConnectOptions::new()
            .filename(path)
            .read_only(true)
            .create_if_missing(false)
            .busy_timeout(busy_timeout);
        let pool = SqlitePoolOptions::new()
            .max_connections(1)
            .connect_with(connect)
            .await
            .map_err(|e| map_sqlx(path, busy_timeout, "opening read-only", e))?;
        Ok(SqliteStore {
            pool,
            path: path.to_owned(),
            busy_timeout,
            snapshot: None,
        })
    }
}
