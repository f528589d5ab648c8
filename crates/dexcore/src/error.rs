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
    /// A scene name that is neither a path nor a scene of the directories searched.
    #[error("{name}: no such scene file (looked in {})", looked.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))]
    NoSuchScene {
        /// The name as given.
        name: String,
        /// Where it was looked for, in order.
        looked: Vec<PathBuf>,
    },
}

/// A number as messages print it: plainly when of a usual size, in scientific notation
/// otherwise (`1e308`, not 309 digits), and non-finite values as TOML spells them (`nan`,
/// `inf`, `-inf`).
#[derive(Clone, Copy, Debug)]
pub struct Num(pub f64);

/// Magnitudes printed plainly: from a ten-thousandth to a million.
const PLAIN_RANGE: std::ops::Range<f64> = 1e-4..1e6;

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        if x.is_nan() {
            f.write_str("nan")
        } else if x.is_infinite() {
            f.write_str(if x > 0.0 { "inf" } else { "-inf" })
        } else if x == 0.0 || PLAIN_RANGE.contains(&x.abs()) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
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

#[cfg(test)]
mod tests {
    use super::Num;

    #[test]
    fn numbers_print_readably() {
        let shown: Vec<String> = [1e308, -1e-300, 0.035, 60.0, 0.0, f64::NAN, f64::NEG_INFINITY, 2e6]
            .iter()
            .map(|x| Num(*x).to_string())
            .collect();
        assert_eq!(shown, ["1e308", "-1e-300", "0.035", "60", "0", "nan", "-inf", "2e6"]);
    }
}
