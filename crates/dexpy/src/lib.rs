//! Python bindings of dexcore: the native module `dexcore._dexcore`, re-exported by the
//! pure-Python package `dexcore` (which adds `dexcore.viz`).
//!
//! The core crate knows nothing of Python; this crate only converts. Heavy work runs with
//! the GIL released; solves run on a worker thread while the calling thread polls for
//! Ctrl-C ([`solve::run_interruptible`]). Core errors become Python exceptions in one place
//! ([`errors::py_err`]).
//!
//! - [`scene`]: `Scene` and its views (`Hand`, `Finger` with FK/IK, `SceneObject`, `Body`,
//!   `Endpoint`).
//! - [`grasp`]: `force_closure`, `sample_grasps`, `endpoint_grasp`, `Grasp`.
//! - [`solve`]: `Planner`, `Solution`.
//! - [`trajectory`]: `Trajectory` (load, write, verify), `Violation`.
//! - [`bench`]: `bench`, `summarize`, `grasp_generation`: the statistics of `dex bench`.
use pyo3::prelude::*;

pub mod bench;
pub mod convert;
pub mod errors;
pub mod grasp;
pub mod scene;
pub mod solve;
pub mod trajectory;

/// The native part of the `dexcore` Python package.
#[pymodule]
fn _dexcore(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("SceneError", py.get_type::<errors::SceneError>())?;
    m.add("TrajectoryError", py.get_type::<errors::TrajectoryError>())?;
    m.add_class::<scene::PyScene>()?;
    m.add_class::<scene::PyHand>()?;
    m.add_class::<scene::PyFinger>()?;
    m.add_class::<scene::PySceneObject>()?;
    m.add_class::<scene::PyBody>()?;
    m.add_class::<scene::PyEndpoint>()?;
    m.add_class::<grasp::PyGrasp>()?;
    m.add_class::<solve::PyPlanner>()?;
    m.add_class::<solve::PySolution>()?;
    m.add_class::<trajectory::PyTrajectory>()?;
    m.add_class::<trajectory::PyViolation>()?;
    m.add_function(wrap_pyfunction!(grasp::force_closure, m)?)?;
    m.add_function(wrap_pyfunction!(grasp::sample_grasps, m)?)?;
    m.add_function(wrap_pyfunction!(grasp::endpoint_grasp, m)?)?;
    m.add_function(wrap_pyfunction!(bench::bench, m)?)?;
    m.add_function(wrap_pyfunction!(bench::summarize, m)?)?;
    m.add_function(wrap_pyfunction!(bench::grasp_generation, m)?)?;
    Ok(())
}
