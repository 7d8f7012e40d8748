//! The orchestrator's one error type. Messages name the file, field or database involved
//! and, where it helps, what to do about it.
//!
//! Each message says its cause once: a variant that shows an underlying error in its text
//! keeps it in a `cause` field, which is not also returned by `source()` (printing the
//! chain would repeat it otherwise).

use std::path::{Path, PathBuf};

/// A campaign file that cannot be read, parsed or checked.
#[derive(Debug, thiserror::Error)]
#[error("campaign file {}: {message}", file.display())]
pub struct CampaignError {
    /// The file (or a stand-in name for text that did not come from a file).
    pub file: PathBuf,
    /// What is wrong: the field, its value and what is allowed.
    pub message: String,
}

/// Why an orchestrator operation failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OrchestratorError {
    /// The campaign file is malformed.
    #[error(transparent)]
    Campaign(#[from] CampaignError),
    /// A file or directory could not be read or written.
    #[error("{}: {cause}", path.display())]
    Io {
        /// The path involved.
        path: PathBuf,
        /// The underlying error.
        cause: std::io::Error,
    },
    /// The database file does not exist (read-only commands never create one).
    #[error("no database at {}: run `oddflow campaign FILE --db {}` first", path.display(), path.display())]
    NoDatabase {
        /// The path given.
        path: PathBuf,
    },
    /// Another process holds a lock on the database for longer than the busy timeout.
    #[error(
        "database {} is locked by another process (gave up after {waited_seconds} s); \
         wait for it to finish or raise --busy-timeout",
        path.display()
    )]
    Locked {
        /// The database file.
        path: PathBuf,
        /// How long we waited.
        waited_seconds: f64,
    },
    /// The database was written by a newer oddflow: it has migrations this binary lacks.
    #[error(
        "database {} has schema version {applied}, newer than this oddflow knows (up to {known}); \
         use a newer oddflow or another --db",
        path.display()
    )]
    SchemaTooNew {
        /// The database file.
        path: PathBuf,
        /// Newest migration version applied to the database.
        applied: i64,
        /// Newest migration version this binary ships.
        known: i64,
    },
    /// A database opened read-only lacks migrations this binary needs.
    #[error(
        "database {} has schema version {applied}, older than this oddflow's {known}; \
         open it once with a writing command (e.g. `oddflow status --db {}`) to upgrade it",
        path.display(),
        path.display()
    )]
    SchemaTooOld {
        /// The database file.
        path: PathBuf,
        /// Newest migration version applied to the database.
        applied: i64,
        /// Newest migration version this binary ships.
        known: i64,
    },
    /// Applying the schema migrations failed.
    #[error("migrating database {}: {cause}", path.display())]
    Migrate {
        /// The database file.
        path: PathBuf,
        /// The underlying error.
        cause: sqlx::migrate::MigrateError,
    },
    /// A query failed.
    #[error("database {} ({context}): {cause}", path.display())]
    Database {
        /// The database file.
        path: PathBuf,
        /// What was being done.
        context: &'static str,
        /// The underlying error.
        cause: sqlx::Error,
    },
    /// The database file is damaged: SQLite finds a malformed page or no database header.
    #[error(
        "database {} is damaged ({detail}): restore it from a copy, or export what is \
         readable with `sqlite3 {} .recover | sqlite3 recovered.sqlite`",
        path.display(),
        path.display()
    )]
    Damaged {
        /// The database file.
        path: PathBuf,
        /// The database's own words, e.g. `SQLite: database disk image is malformed`.
        detail: String,
    },
    /// A write failed for want of space. The transaction was rolled back: everything
    /// committed before is intact.
    #[error(
        "database {} ({context}): no space left ({detail}): free space and rerun the same \
         command; nothing stored was lost",
        path.display()
    )]
    DiskFull {
        /// The database file or server.
        path: PathBuf,
        /// What was being done.
        context: &'static str,
        /// The database's own words, e.g. `SQLite: database or disk is full`.
        detail: String,
    },
    /// A value stored in the database does not parse (hand-edited or corrupt).
    #[error("database {}: {message}", path.display())]
    Corrupt {
        /// The database file.
        path: PathBuf,
        /// What does not parse.
        message: String,
    },
    /// A database server did not answer within the operation's deadline.
    #[error("database {location} did not answer within {seconds} s (server down or network cut?)")]
    Unreachable {
        /// The redacted location of the server.
        location: String,
        /// The deadline.
        seconds: f64,
    },
    /// A command-line option has a value that is not allowed.
    #[error("{0}")]
    InvalidOption(String),
    /// Encoding a value as JSON failed.
    #[error("encoding JSON: {0}")]
    Json(serde_json::Error),
}

impl From<serde_json::Error> for OrchestratorError {
    fn from(e: serde_json::Error) -> Self {
        OrchestratorError::Json(e)
    }
}

impl OrchestratorError {
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> OrchestratorError {
        let path = path.into();
        move |cause| OrchestratorError::Io { path, cause }
    }

    /// A failed migration of the database at `path` (a damaged file or a full disk said
    /// as such).
    pub(crate) fn migrate(path: &Path, cause: sqlx::migrate::MigrateError) -> Self {
        match cause {
            sqlx::migrate::MigrateError::Execute(e) if trouble(&e).is_some() => {
                OrchestratorError::database(path, "migrating", e)
            }
            cause => OrchestratorError::Migrate {
                path: path.to_owned(),
                cause,
            },
        }
    }

    /// A failed query on the database at `path` while doing `context`; a damaged SQLite
    /// file and a full disk (SQLite, or PostgreSQL's `disk_full`) get their own variants,
    /// which say what to do.
    pub(crate) fn database(path: &Path, context: &'static str, cause: sqlx::Error) -> Self {
        let path = path.to_owned();
        match trouble(&cause) {
            Some(Trouble::Damaged(detail)) => OrchestratorError::Damaged { path, detail },
            Some(Trouble::Full(detail)) => OrchestratorError::DiskFull {
                path,
                context,
                detail,
            },
            None => OrchestratorError::Database {
                path,
                context,
                cause,
            },
        }
    }

    /// Whether the failure may go away by itself: the database server restarting or
    /// unreachable, a connection dropped, a lock held too long. A worker waits and retries
    /// these; every other error is reported at once.
    pub fn is_transient(&self) -> bool {
        match self {
            OrchestratorError::Unreachable { .. } | OrchestratorError::Locked { .. } => true,
            OrchestratorError::Database { cause, .. } => transient_sqlx(cause),
            OrchestratorError::Migrate {
                cause: sqlx::migrate::MigrateError::Execute(e),
                ..
            } => transient_sqlx(e),
            _ => false,
        }
    }
}

/// Connection-level failures, and the server's "shutting down", "starting up" and
/// "connection" error classes (SQLSTATE 57P01-57P03, 08xxx).
fn transient_sqlx(e: &sqlx::Error) -> bool {
    match e {
        sqlx::Error::Io(_)
        | sqlx::Error::PoolTimedOut
        | sqlx::Error::PoolClosed
        | sqlx::Error::WorkerCrashed
        | sqlx::Error::Protocol(_)
        | sqlx::Error::Tls(_) => true,
        sqlx::Error::Database(d) => d.code().is_some_and(|c| {
            c.starts_with("57P") || c.starts_with("08") || c == "40001" || c == "40P01"
        }),
        _ => false,
    }
}

/// A failure that is about the database itself rather than the query.
enum Trouble {
    Damaged(String),
    Full(String),
}

/// SQLite's SQLITE_CORRUPT (11) and SQLITE_NOTADB (26), with any extended code, are a
/// damaged file; SQLITE_FULL (13) and PostgreSQL's SQLSTATE 53100 (disk_full) a full disk.
fn trouble(e: &sqlx::Error) -> Option<Trouble> {
    let sqlx::Error::Database(d) = e else {
        return None;
    };
    let code = d.code().unwrap_or_default();
    if d.try_downcast_ref::<sqlx::sqlite::SqliteError>().is_some() {
        let detail = format!("SQLite: {}", d.message());
        match code.parse::<i64>().map_or(0, |c| c & 0xff) {
            11 | 26 => Some(Trouble::Damaged(detail)),
            13 => Some(Trouble::Full(detail)),
            _ => None,
        }
    } else if code == "53100" {
        Some(Trouble::Full(format!("PostgreSQL: {}", d.message())))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sqlx::Connection;

    /// A real SQLITE_FULL: an in-memory database limited to a few pages, filled up.
    async fn full_disk_error() -> sqlx::Error {
        let mut c = sqlx::sqlite::SqliteConnection::connect("sqlite::memory:")
            .await
            .unwrap();
        for sql in ["CREATE TABLE t (b BLOB)", "PRAGMA max_page_count = 8"] {
            sqlx::query(sql).execute(&mut c).await.unwrap();
        }
        for _ in 0..100 {
            let insert = sqlx::query("INSERT INTO t VALUES (zeroblob(10000))");
            if let Err(e) = insert.execute(&mut c).await {
                return e;
            }
        }
        panic!("8 pages held 1 MB");
    }

    #[tokio::test]
    async fn a_full_disk_is_said_once_with_what_to_do() {
        let path = Path::new("c1.sqlite");
        let e = OrchestratorError::database(path, "storing a result", full_disk_error().await);
        assert!(matches!(e, OrchestratorError::DiskFull { .. }), "{e:?}");
        let text = e.to_string();
        assert_eq!(
            text.matches("database or disk is full").count(),
            1,
            "{text}"
        );
        assert!(
            text.starts_with("database c1.sqlite (storing a result): no space left (SQLite: "),
            "{text}"
        );
        assert!(
            text.ends_with("free space and rerun the same command; nothing stored was lost"),
            "{text}"
        );
        assert!(std::error::Error::source(&e).is_none());
        assert!(!e.is_transient());
    }

    #[tokio::test]
    async fn a_failed_query_shows_its_cause_in_the_message_only() {
        let mut c = sqlx::sqlite::SqliteConnection::connect("sqlite::memory:")
            .await
            .unwrap();
        let cause = sqlx::query("SELECT * FROM missing")
            .execute(&mut c)
            .await
            .unwrap_err();
        let e = OrchestratorError::database(Path::new("c1.sqlite"), "reading", cause);
        assert!(matches!(e, OrchestratorError::Database { .. }), "{e:?}");
        assert_eq!(e.to_string().matches("no such table: missing").count(), 1);
        assert!(std::error::Error::source(&e).is_none());
    }
}
