//! The report generator's one error type. Messages name the file, database, campaign or
//! figure involved, and say their cause once: an underlying error shown in the text is
//! kept in a `cause` field, not also returned by `source()`.

use std::path::PathBuf;

use oddflow_orchestrator::OrchestratorError;

/// Why a report could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// The database file does not exist (the report never creates one).
    #[error("no database at {}: run `oddflow campaign FILE --db {}` first", path.display(), path.display())]
    NoDatabase {
        /// The path given.
        path: PathBuf,
    },
    /// The store could not be opened or read (its message names the database).
    #[error("{0}")]
    Store(OrchestratorError),
    /// A database of an older schema whose upgraded copy could not be made.
    #[error("database {} has an older schema; upgrading a copy failed: {error}", path.display())]
    Upgrade {
        /// The database file.
        path: PathBuf,
        /// The store's error on the copy.
        error: OrchestratorError,
    },
    /// The database holds no campaign with that name, or none with finished jobs.
    #[error("database {}: {message}", path.display())]
    Campaign {
        /// The database file.
        path: PathBuf,
        /// What is missing, and which campaigns there are.
        message: String,
    },
    /// A stored value (a campaign definition, a scene, a model name) cannot be read.
    #[error("database {}: {message}", path.display())]
    Corrupt {
        /// The database file.
        path: PathBuf,
        /// Which row and field, and why.
        message: String,
    },
    /// A file or directory could not be read or written.
    #[error("{}: {cause}", path.display())]
    Io {
        /// The path involved.
        path: PathBuf,
        /// The underlying error.
        cause: std::io::Error,
    },
    /// A snapshot file is malformed.
    #[error("snapshot {}: line {line}: {message}", path.display())]
    Snapshot {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// The runner failed to produce a force-chain snapshot.
    #[error("snapshot run of {model} (shear, phi = {phi}): {cause}")]
    SnapshotRun {
        /// The friction model of the run.
        model: String,
        /// Its areal fraction.
        phi: f64,
        /// The runner's error.
        cause: oddflow_runner::RunError,
    },
    /// A figure could not be drawn or encoded.
    #[error("figure {}: {message}", path.display())]
    Plot {
        /// The file being written.
        path: PathBuf,
        /// The drawing backend's message.
        message: String,
    },
    /// The embedded font could not be registered with the plotting library.
    #[error("the embedded font assets/DejaVuSans.ttf could not be loaded")]
    Font,
}

impl ReportError {
    /// A closure mapping an I/O error on `path`.
    pub(crate) fn io(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> ReportError + '_ {
        move |cause| ReportError::Io {
            path: path.to_owned(),
            cause,
        }
    }
}
