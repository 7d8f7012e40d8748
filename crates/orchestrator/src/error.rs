//! The orchestrator's one error type. Messages name the file, field or database involved
//! and, where it helps, what to do about it.

use std::path::PathBuf;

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
    #[error("{}: {source}", path.display())]
    Io {
        /// The path involved.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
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
    #[error("migrating database {}: {source}", path.display())]
    Migrate {
        /// The database file.
        path: PathBuf,
        /// The underlying error.
        source: sqlx::migrate::MigrateError,
    },
    /// A query failed.
    #[error("database {} ({context}): {source}", path.display())]
    Database {
        /// The database file.
        path: PathBuf,
        /// What was being done.
        context: &'static str,
        /// The underlying error.
        source: sqlx::Error,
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
    Json(#[from] serde_json::Error),
}

impl OrchestratorError {
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> OrchestratorError {
        let path = path.into();
        move |source| OrchestratorError::Io { path, source }
    }

    /// Whether the failure may go away by itself: the database server restarting or
    /// unreachable, a connection dropped, a lock held too long. A worker waits and retries
    /// these; every other error is reported at once.
    pub fn is_transient(&self) -> bool {
        match self {
            OrchestratorError::Unreachable { .. } | OrchestratorError::Locked { .. } => true,
            OrchestratorError::Database { source, .. } => transient_sqlx(source),
            OrchestratorError::Migrate {
                source: sqlx::migrate::MigrateError::Execute(e),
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
