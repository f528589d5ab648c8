//! The one place where core errors become Python exceptions.
//!
//! | core error | Python exception | attributes |
//! |---|---|---|
//! | `Error::Io` | `FileNotFoundError` / `OSError` | `file` (not `filename`, which would change the message) |
//! | `Error::File` | `OSError` | `file`, `reason` (not a regular file, over its size cap, not text) |
//! | `Error::Parse` | `SceneError` (a `ValueError`) | `file`, `line`, `column`, `reason` |
//! | `Error::Invalid` | `SceneError` | `file`, `field`, `reason` |
//! | `Error::Mesh` | `SceneError` | `file`, `reason` |
//! | `Error::Trajectory` | `TrajectoryError` (a `ValueError`) | `file`, `reason` |
//! | `Error::Argument` | `ValueError` | |
//!
//! Messages are the core's `Display`, the same text `dex` prints after `error:`. Attributes
//! a variant does not carry are `None`.

use std::path::Path;

use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    dexcore,
    SceneError,
    PyValueError,
    "A scene (or hand, or mesh) file is unreadable as a task: malformed TOML, an unknown key, \
     a value out of range, a broken mesh, or an infeasible start or goal.\n\n\
     Attributes: `file` (str), `line` and `column` (1-based, for syntax and schema errors), \
     `field` (dotted path, for invalid values), `reason` (str); `None` when not known."
);
pyo3::create_exception!(
    dexcore,
    TrajectoryError,
    PyValueError,
    "A trajectory file is not a readable `dexcore-trajectory/1` file.\n\n\
     Attributes: `file`, `line`, `column`, `reason` (`None` when not known)."
);

/// Details attached to a raised exception.
#[derive(Default)]
pub struct Details<'a> {
    /// File named by the error.
    pub file: Option<&'a Path>,
    /// 1-based line.
    pub line: Option<usize>,
    /// 1-based column.
    pub column: Option<usize>,
    /// Dotted field path.
    pub field: Option<&'a str>,
    /// The reason alone (without file and position).
    pub reason: Option<&'a str>,
}

/// Sets the standard attributes on an exception instance.
fn with_details(err: PyErr, d: &Details<'_>) -> PyErr {
    Python::attach(|py| {
        let value = err.value(py);
        let file = d.file.map(|f| f.display().to_string());
        // Setting attributes on a fresh exception instance cannot fail for these classes.
        let _ = value.setattr("file", file);
        let _ = value.setattr("line", d.line);
        let _ = value.setattr("column", d.column);
        let _ = value.setattr("field", d.field);
        let _ = value.setattr("reason", d.reason);
    });
    err
}

/// A `SceneError` with `message` and the given attributes.
pub fn scene_error(message: impl Into<String>, d: &Details<'_>) -> PyErr {
    with_details(SceneError::new_err(message.into()), d)
}

/// A `TrajectoryError` with `message` and the given attributes.
pub fn trajectory_error(message: impl Into<String>, d: &Details<'_>) -> PyErr {
    with_details(TrajectoryError::new_err(message.into()), d)
}

/// Maps a core error to its Python exception (see the module table).
pub fn py_err(e: dexcore::Error) -> PyErr {
    let message = e.to_string();
    match &e {
        dexcore::Error::Io { path, source } => {
            let filename = path.display().to_string();
            let err = if source.kind() == std::io::ErrorKind::NotFound {
                PyFileNotFoundError::new_err(message)
            } else {
                PyOSError::new_err(message)
            };
            Python::attach(|py| {
                let _ = err.value(py).setattr("file", filename);
            });
            err
        }
        dexcore::Error::File { path, reason } => {
            let err = PyOSError::new_err(message);
            Python::attach(|py| {
                let value = err.value(py);
                let _ = value.setattr("file", path.display().to_string());
                let _ = value.setattr("reason", reason.as_str());
            });
            err
        }
        dexcore::Error::Parse { file, line, column, message: reason } => scene_error(
            message.clone(),
            &Details {
                file: Some(file),
                line: Some(*line),
                column: Some(*column),
                reason: Some(reason),
                ..Details::default()
            },
        ),
        dexcore::Error::Invalid { file, field, reason } => scene_error(
            message.clone(),
            &Details { file: Some(file), field: Some(field), reason: Some(reason), ..Details::default() },
        ),
        dexcore::Error::Mesh { file, reason } => {
            scene_error(message.clone(), &Details { file: Some(file), reason: Some(reason), ..Details::default() })
        }
        dexcore::Error::Trajectory { file, reason } => {
            trajectory_error(message.clone(), &Details { file: Some(file), reason: Some(reason), ..Details::default() })
        }
        _ => PyValueError::new_err(message),
    }
}
