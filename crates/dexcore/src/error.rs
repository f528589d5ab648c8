//! The crate's error type: every failure names what was wrong and where.

use std::path::PathBuf;

/// What went wrong, with enough context (file, field, reason) to fix it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// A file is not one the library reads: not a regular file, too large, not text.
    #[error("{}: {reason}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// Why it is refused.
        reason: String,
    },
    /// A TOML file is not well-formed or does not match the schema.
    #[error("{}:{line}:{column}: {message}", file.display())]
    Parse {
        /// The file.
        file: PathBuf,
        /// 1-based line of the problem.
        line: usize,
        /// 1-based column of the problem.
        column: usize,
        /// What the parser said.
        message: String,
    },
    /// A field has a value that parses but makes no sense.
    #[error("{}: field `{field}`: {reason}", file.display())]
    Invalid {
        /// The file.
        file: PathBuf,
        /// Dotted path of the field, e.g. `start.object_pose.position`.
        field: String,
        /// Why the value is rejected.
        reason: String,
    },
    /// A mesh is unusable (open, inconsistently oriented, degenerate, unreadable).
    #[error("{}: mesh: {reason}", file.display())]
    Mesh {
        /// The mesh file (or the scene file for a generated mesh).
        file: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A trajectory file is malformed.
    #[error("{}: trajectory: {reason}", file.display())]
    Trajectory {
        /// The file.
        file: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A computation was asked something impossible (bad argument to a library call).
    #[error("{0}")]
    Argument(String),
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Shorthand for [`Error::Invalid`].
    pub fn invalid(file: impl Into<PathBuf>, field: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Invalid { file: file.into(), field: field.into(), reason: reason.into() }
    }

    /// Shorthand for [`Error::Mesh`].
    pub fn mesh(file: impl Into<PathBuf>, reason: impl Into<String>) -> Self {
        Error::Mesh { file: file.into(), reason: reason.into() }
    }
}
