//! Python bindings of dexcore. The core crate knows nothing of Python; this thin
//! cdylib wraps it (issue 5 fills in the API).
use pyo3::prelude::*;

/// The native part of the `dexcore` Python package.
#[pymodule]
fn _dexcore(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
