//! `Planner` and `Solution`: a whole solve with the GIL released and Ctrl-C honoured.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use dexcore::manipulation::general::check_beta_applies;
use dexcore::manipulation::optimize::check_optimize_applies;
use dexcore::manipulation::solve::solve_in;
use dexcore::manipulation::PlanningWorld;
use dexcore::manipulation::{Method, Solution, SolveOptions, SolveStatus};
use dexcore::math::Real;
use dexcore::scene::limits;
use dexcore::trajectory::format::TrajectoryFile;
use dexcore::trajectory::{export, ExportOptions};
use dexcore::Scene;
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayDyn};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyList;

use crate::convert::json_to_py;
use crate::errors::py_err;
use crate::grasp::endpoint_error;
use crate::scene::PyScene;
use crate::trajectory::{verify_file, write_file, Arrays, PyTrajectory, PyViolation};

/// How often a waiting call looks for Ctrl-C (and other signals).
const SIGNAL_POLL: Duration = Duration::from_millis(50);
/// Stack of the worker thread (the main thread's usual size).
const WORKER_STACK: usize = 8 << 20;

/// Runs `work` on a worker thread while this thread, with the GIL released, waits for it
/// and polls Python's signal handlers. When a handler raises (Ctrl-C: `KeyboardInterrupt`),
/// `interrupt` is set so the core stops at its next check, the worker is waited for, and the
/// exception is returned.
pub(crate) fn run_interruptible<T: Send>(
    py: Python<'_>,
    interrupt: &AtomicBool,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    std::thread::scope(|scope| {
        let (tx, rx) = mpsc::channel();
        let handle = std::thread::Builder::new()
            .name("dexcore-solve".into())
            .stack_size(WORKER_STACK)
            .spawn_scoped(scope, move || {
                let _ = tx.send(work());
            })
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start the solver thread: {e}")))?;
        let mut rx = Some(rx);
        let mut pending: Option<PyErr> = None;
        let outcome = loop {
            let r = rx.take().expect("receiver");
            let (got, r) = py.detach(move || {
                let got = r.recv_timeout(SIGNAL_POLL);
                (got, r)
            });
            rx = Some(r);
            match got {
                Ok(value) => break Some(value),
                Err(RecvTimeoutError::Disconnected) => break None,
                Err(RecvTimeoutError::Timeout) => {
                    if pending.is_none() {
                        if let Err(e) = py.check_signals() {
                            interrupt.store(true, Ordering::Relaxed);
                            pending = Some(e);
                        }
                    }
                }
            }
        };
        let joined = py.detach(move || handle.join());
        if let Some(e) = pending {
            return Err(e);
        }
        match (outcome, joined) {
            (Some(value), Ok(())) => Ok(value),
            _ => Err(PyRuntimeError::new_err("the solver thread panicked (a bug in dexcore; please report it)")),
        }
    })
}

/// Checks a time limit with the core's check, the one `dex solve` uses.
pub(crate) fn check_time_limit(t: Option<Real>) -> PyResult<()> {
    match t.map(limits::check_time_limit) {
        Some(Err(reason)) => Err(PyValueError::new_err(format!("time_limit {reason}"))),
        _ => Ok(()),
    }
}

/// The optimisation `optimize` (s) and `optimize_rounds` ask for, checked with the core's
/// check, the one `dex solve --optimize` uses.
pub(crate) fn optimize_settings(
    seconds: Option<Real>,
    rounds: Option<usize>,
) -> PyResult<Option<dexcore::manipulation::optimize::Optimize>> {
    match seconds {
        None if rounds.is_some() => Err(PyValueError::new_err("optimize_rounds needs optimize (seconds)")),
        None => Ok(None),
        Some(s) => dexcore::manipulation::optimize::Optimize::checked(s, rounds)
            .map(Some)
            .map_err(|(option, reason)| PyValueError::new_err(format!("{option} {reason}"))),
    }
}

/// Checks a constant alpha with the core's check, the one `dex solve` uses.
pub(crate) fn check_alpha(a: Option<Real>) -> PyResult<()> {
    match a.map(limits::check_alpha) {
        Some(Err(reason)) => Err(PyValueError::new_err(format!("alpha {reason}"))),
        _ => Ok(()),
    }
}

/// Checks a beta with the core's check, the one `dex solve` uses.
pub(crate) fn check_beta(b: Option<Real>) -> PyResult<()> {
    match b.map(limits::check_beta) {
        Some(Err(reason)) => Err(PyValueError::new_err(format!("beta {reason}"))),
        _ => Ok(()),
    }
}

/// Checks, when a beta is given, that `scene` is planned by the general method (the only one
/// with a beta), with the core's reason naming the scene and its method.
pub(crate) fn check_beta_method(beta: Option<Real>, scene: &Scene, method: Method) -> PyResult<()> {
    match beta.map(|_| check_beta_applies(scene, method)) {
        Some(Err(reason)) => Err(PyValueError::new_err(format!("beta {reason}"))),
        _ => Ok(()),
    }
}

/// Parses a planning method name (`gsn`, `classical` or `general`), with the CLI's message.
pub(crate) fn parse_method(method: &str) -> PyResult<Method> {
    method.parse::<Method>().map_err(PyValueError::new_err)
}

/// Plans a scene with the GS_n manipulation graph (thesis chapter 3).
///
/// `seed` (default the scene's), `alpha` (a constant overriding the scene's schedule),
/// `beta` (the general method's, overriding the scene's `[planner] beta`; a `ValueError`
/// for a scene planned by another method), `time_limit` and `node_limit` (default the
/// scene's) are the options of `dex solve`;
/// `method` is `"gsn"` (the thesis's method), `"classical"` (the baseline of 4.2.1:
/// visibility-PRM with transfer-regrasp local paths only) or `"general"` (3.4, Algorithm 6:
/// one graph per set of `grasp_fingers` fingers); by default the scene's. Deterministic: the same seed
/// gives the same solution. `threads` > 1 runs one solve on several threads (the parallel
/// single-query mode of `dex solve --threads`; deterministic for a seed and thread count).
#[pyclass(name = "Planner", module = "dexcore", frozen)]
pub struct PyPlanner {
    scene: Arc<Scene>,
    world: Arc<PlanningWorld>,
    seed: u64,
    alpha: Option<Real>,
    beta: Option<Real>,
    time_limit: Option<Real>,
    node_limit: Option<usize>,
    method: Method,
    threads: usize,
}

#[pymethods]
impl PyPlanner {
    #[new]
    #[pyo3(signature = (scene, seed = None, alpha = None, beta = None, method = None, time_limit = None, node_limit = None, threads = 1))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scene: &PyScene,
        seed: Option<u64>,
        alpha: Option<Real>,
        beta: Option<Real>,
        method: Option<&str>,
        time_limit: Option<Real>,
        node_limit: Option<usize>,
        threads: usize,
    ) -> PyResult<Self> {
        check_alpha(alpha)?;
        check_beta(beta)?;
        check_time_limit(time_limit)?;
        let method = match method {
            Some(m) => parse_method(m)?,
            None => scene.scene.planner.method(scene.scene.hand.finger_count()),
        };
        check_beta_method(beta, &scene.scene, method)?;
        Ok(PyPlanner {
            scene: scene.scene.clone(),
            world: scene.world(py),
            seed: seed.unwrap_or(scene.scene.planner.seed),
            alpha,
            beta,
            time_limit,
            node_limit,
            method,
            threads,
        })
    }

    /// The seed of every solve of this planner.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    /// Threads of each solve.
    #[getter]
    fn threads(&self) -> usize {
        self.threads
    }

    /// The planning method.
    #[getter]
    fn method(&self) -> &'static str {
        self.method.name()
    }

    /// Plans, with the GIL released; returns a `Solution` (check `solved`: a run that reaches
    /// its limits is not an error). `time_limit` and `node_limit` override the planner's.
    ///
    /// Raises `SceneError` when the start or goal is infeasible (the message `dex solve`
    /// gives), `KeyboardInterrupt` on Ctrl-C (the planner stops within a fraction of a second).
    /// `keep_regrasps=True` keeps the decomposition's regrasps as found (no regrasp reduction).
    /// `optimize=SECONDS` keeps improving the plan for that long after the first solution
    /// (at most `optimize_rounds` rounds); `stats["optimize"]` has the cost over time.
    #[pyo3(signature = (time_limit = None, node_limit = None, keep_regrasps = false, optimize = None, optimize_rounds = None))]
    fn solve(
        &self,
        py: Python<'_>,
        time_limit: Option<Real>,
        node_limit: Option<usize>,
        keep_regrasps: bool,
        optimize: Option<Real>,
        optimize_rounds: Option<usize>,
    ) -> PyResult<PySolution> {
        check_time_limit(time_limit)?;
        let optimize = optimize_settings(optimize, optimize_rounds)?;
        if optimize.is_some() {
            check_optimize_applies(&self.scene, self.method)
                .map_err(|reason| PyValueError::new_err(format!("optimize {reason}")))?;
        }
        let interrupt = Arc::new(AtomicBool::new(false));
        let options = SolveOptions {
            seed: Some(self.seed),
            time_limit: time_limit.or(self.time_limit),
            alpha: self.alpha,
            beta: self.beta,
            node_limit: node_limit.or(self.node_limit),
            interrupt: Some(interrupt.clone()),
            method: Some(self.method),
            threads: self.threads,
            keep_regrasps,
            optimize,
        };
        let (world, scene) = (&*self.world, &*self.scene);
        let solution = run_interruptible(py, &interrupt, || {
            let mut s = solve_in(world, scene, &options);
            s.measure_quality(world);
            s
        })?;
        match &solution.status {
            SolveStatus::InvalidStart(why) => return Err(endpoint_error(&self.scene.file, "start", why)),
            SolveStatus::InvalidGoal(why) => return Err(endpoint_error(&self.scene.file, "goal", why)),
            _ => {}
        }
        Ok(PySolution {
            scene: self.scene.clone(),
            world: self.world.clone(),
            seed: self.seed,
            solution,
            file: OnceLock::new(),
        })
    }

    fn __repr__(&self) -> String {
        format!("Planner(scene={:?}, seed={}, method={:?})", self.scene.name, self.seed, self.method.name())
    }
}

/// The result of a solve: status, statistics and, when solved, the motion as numpy arrays
/// (one row per waypoint, as in the trajectory file).
#[pyclass(name = "Solution", module = "dexcore", frozen)]
pub struct PySolution {
    scene: Arc<Scene>,
    world: Arc<PlanningWorld>,
    seed: u64,
    solution: Solution,
    /// The exported file (wall-clock times kept), built on first use.
    file: OnceLock<Arc<TrajectoryFile>>,
}

impl PySolution {
    fn export(&self, py: Python<'_>, reproducible: bool) -> PyResult<TrajectoryFile> {
        py.detach(|| export(&self.scene, &self.world, &self.solution, self.seed, ExportOptions { reproducible }))
            .map_err(py_err)
    }

    fn file(&self, py: Python<'_>) -> PyResult<Arc<TrajectoryFile>> {
        if let Some(f) = self.file.get() {
            return Ok(f.clone());
        }
        let f = Arc::new(self.export(py, false)?);
        Ok(self.file.get_or_init(|| f).clone())
    }

    fn with_arrays<R>(&self, py: Python<'_>, f: impl FnOnce(&Arrays<'_>) -> R) -> PyResult<R> {
        let file = self.file(py)?;
        Ok(f(&Arrays { file: &file }))
    }
}

#[pymethods]
impl PySolution {
    /// Whether a path was found.
    #[getter]
    fn solved(&self) -> bool {
        self.solution.solved()
    }

    /// How the solve ended: `"solved"`, `"no_solution_within_limits"` or `"interrupted"`.
    #[getter]
    fn status(&self) -> &'static str {
        match self.solution.status {
            SolveStatus::Solved => "solved",
            SolveStatus::NoSolutionWithinLimits => "no_solution_within_limits",
            SolveStatus::Interrupted => "interrupted",
            SolveStatus::InvalidStart(_) => "invalid_start",
            SolveStatus::InvalidGoal(_) => "invalid_goal",
            #[allow(unreachable_patterns)]
            _ => "other",
        }
    }

    /// The seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    /// Statistics, as `dex solve` prints them and the trajectory file stores them: `time_s`
    /// (`explore`, `merge`, `decompose`, `smooth`, `total`), `nodes_generated`,
    /// `graph_nodes`, `components`, `transfers`, `regrasps`, `object_path_length`,
    /// `merge_attempts`, `decomposition_failures`, `alpha`, `generation` (attempts and
    /// rejections by cause), `object_path`, and when solved `quality` (as :attr:`quality`).
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(&self.solution.stats).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        json_to_py(py, &v)
    }

    /// The solution's quality, `None` when unsolved: `regrasps`, `transfers`, `waypoints`,
    /// `object_path_length` (eq. 3.11), `object_translation_m`, `object_rotation_rad`,
    /// `fingertip_travel_m`, `execution_time_s` (under the hand's joint limits),
    /// `regrasps_per_finger`, `regrasp_bound` (the fewest regrasps any plan along the same
    /// object path needs), `regrasp_bound_per_finger`, `regrasp_ratio` (`None` when the
    /// bound is 0).
    #[getter]
    fn quality<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(q) = &self.solution.stats.quality else { return Ok(None) };
        let v = serde_json::to_value(q).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        json_to_py(py, &v).map(Some)
    }

    /// Time stamps of the waypoints (s from the first), `(N,)` float64: the timing of the
    /// hand's joint speed and acceleration limits (`[dynamics]` of the hand file); `None`
    /// when unsolved.
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray1<Real>>>> {
        if !self.solution.solved() {
            return Ok(None);
        }
        self.with_arrays(py, |a| a.times(py))
    }

    /// Object pose per waypoint, `(N, 7)` float64 `[x, y, z, qw, qx, qy, qz]`.
    #[getter]
    fn object_poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<Real>>> {
        self.with_arrays(py, |a| a.object_poses(py))
    }

    /// Joints per waypoint, `(N, fingers, dof)` float64.
    #[getter]
    fn joints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<Real>>> {
        self.with_arrays(py, |a| a.joints(py))
    }

    /// Which fingers hold the object at each waypoint, `(N, fingers)` bool.
    #[getter]
    fn contact_mask<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<bool>>> {
        self.with_arrays(py, |a| a.contact_mask(py))
    }

    /// Object-frame contact points, `(N, fingers, 3)` float64, NaN for free fingers.
    #[getter]
    fn contact_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<Real>>> {
        self.with_arrays(py, |a| a.contact_vectors(py, false))
    }

    /// Object-frame outward contact normals, `(N, fingers, 3)` float64, NaN for free fingers.
    #[getter]
    fn contact_normals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<Real>>> {
        self.with_arrays(py, |a| a.contact_vectors(py, true))
    }

    /// World pose of every link, `(N, fingers, links, 7)` float64.
    #[getter]
    fn link_poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<Real>>> {
        self.with_arrays(py, |a| a.link_poses(py))
    }

    /// Segment of each waypoint, `(N,)` int64.
    #[getter]
    fn segment_index<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<i64>>> {
        self.with_arrays(py, |a| a.segment_index(py))
    }

    /// The finger moving at each waypoint, or -1 in a transfer, `(N,)` int64.
    #[getter]
    fn moving_finger<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<i64>>> {
        self.with_arrays(py, |a| a.moving_finger(py))
    }

    /// Kind of each segment: `"transfer"` or `"regrasp"`.
    #[getter]
    fn segment_kinds(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        self.with_arrays(py, |a| a.segment_kinds())
    }

    /// The segments: a list of `{"kind", "first", "last", "finger"}`.
    #[getter]
    fn segments<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        self.with_arrays(py, |a| a.segments(py))?
    }

    /// The solution as a `Trajectory` (the `dexcore-trajectory/1` file in memory);
    /// `reproducible=True` zeroes the wall-clock times, as `dex solve --reproducible`.
    #[pyo3(signature = (reproducible = false))]
    fn trajectory(&self, py: Python<'_>, reproducible: bool) -> PyResult<PyTrajectory> {
        let file = if reproducible { Arc::new(self.export(py, true)?) } else { self.file(py)? };
        Ok(PyTrajectory { file })
    }

    /// Writes the trajectory file, as `dex solve --out PATH [--reproducible]` (gzip-compressed
    /// when `path` ends in `.gz`).
    #[pyo3(signature = (path, reproducible = false))]
    fn to_json(&self, py: Python<'_>, path: PathBuf, reproducible: bool) -> PyResult<()> {
        let file = if reproducible { Arc::new(self.export(py, true)?) } else { self.file(py)? };
        write_file(py, &file, &path)
    }

    /// Re-checks the trajectory against every rule of the format (as `dex verify`);
    /// returns the violations, empty when valid.
    fn verify(&self, py: Python<'_>) -> PyResult<Vec<PyViolation>> {
        Ok(verify_file(py, &self.file(py)?))
    }

    fn __len__(&self) -> usize {
        self.solution.segments.iter().map(|s| s.configurations.len()).sum()
    }

    fn __repr__(&self) -> String {
        format!(
            "Solution(scene={:?}, seed={}, status={:?}, segments={}, time={:.3} s)",
            self.scene.name,
            self.seed,
            self.status(),
            self.solution.segments.len(),
            self.solution.stats.time_s.total
        )
    }
}
