//! `bench`, `summarize`, `grasp_generation`: the statistics of `dex bench`, from the same
//! core functions ([`dexcore::bench`]), so Python and the command line report the same
//! figures.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use dexcore::bench::{
    grasp_generation as core_grasp_generation, run_scene, seed_range, BenchError, BenchSettings, RunRecord, Summary,
};
use dexcore::manipulation::Method;
use dexcore::manipulation::PlanningWorld;
use dexcore::math::Real;
use dexcore::Scene;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::json_to_py;
use crate::errors::py_err;
use crate::scene::PyScene;
use crate::solve::{check_alpha, check_beta, check_beta_method, check_time_limit, parse_method, run_interruptible};

/// One value or a list of them.
#[derive(FromPyObject)]
pub enum OneOrMany<T> {
    /// A single value.
    One(T),
    /// Several.
    Many(Vec<T>),
}

impl<T> OneOrMany<T> {
    fn into_vec(self) -> Vec<T> {
        match self {
            OneOrMany::One(v) => vec![v],
            OneOrMany::Many(v) => v,
        }
    }
}

/// Each constant given as `Some`, or the scene's value alone (`None`) when none is.
fn constants_or_scenes(values: Option<OneOrMany<Real>>) -> Vec<Option<Real>> {
    match values {
        None => vec![None],
        Some(v) => v.into_vec().into_iter().map(Some).collect(),
    }
}

fn to_dict<'py>(py: Python<'py>, value: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let v = serde_json::to_value(value).map_err(|e| PyValueError::new_err(e.to_string()))?;
    json_to_py(py, &v)
}

fn load_scenes(py: Python<'_>, scenes: &[Bound<'_, PyAny>]) -> PyResult<Vec<(Arc<Scene>, Arc<PlanningWorld>)>> {
    scenes
        .iter()
        .map(|s| {
            if let Ok(s) = s.cast::<PyScene>() {
                return Ok((s.get().scene.clone(), s.get().world(py)));
            }
            let path: PathBuf =
                s.extract().map_err(|_| PyValueError::new_err("scenes must hold Scene objects or scene file paths"))?;
            let scene = Arc::new(py.detach(|| Scene::load(&path)).map_err(py_err)?);
            let world = {
                let scene = scene.clone();
                Arc::new(py.detach(move || PlanningWorld::new(&scene)))
            };
            Ok((scene, world))
        })
        .collect()
}

/// Planner statistics over seeds, as `dex bench`: for each scene, method, alpha and beta, `runs`
/// solves with seeds `seed_base ..`, each limited to `time_limit` seconds (a run that
/// reaches it is a failure, "censored"), `threads` runs at a time (the records are a serial
/// run's, apart from wall-clock times), each run on `solve_threads` threads (the parallel
/// single-query mode, deterministic for a seed and thread count).
///
/// `scenes`: `Scene` objects or scene file paths. `method`: `None` (each scene's), `"gsn"`
/// (the thesis's method), `"classical"` (its baseline, 4.2.1), `"general"` (3.4) or a list. `alpha`: `None` (each scene's
/// schedule), a constant, or a list of constants (an alpha sweep, figures 4.14-4.16). `beta`:
/// `None` (each scene's `[planner] beta`), a constant, or a list of them (a beta sweep of the
/// general method, Algorithm 6; every alpha is run with every beta); a `ValueError`, before
/// any run, when a scene is planned by another method.
///
/// Returns one dict per run with the columns of `dex bench --csv`: `scene`, `method`,
/// `alpha`, `beta`, `seed`, `solved`, `censored`, `time_s`, `explore_s`, `merge_s`, `decompose_s`,
/// `smooth_s`, `nodes`, `components`, `transfers`, `regrasps`, and the solution's quality:
/// `regrasp_bound` (the fewest regrasps along its object path), `regrasp_ratio` (`None`
/// when the bound is 0), `waypoints`, `object_path_length`, `object_translation_m`,
/// `object_rotation_rad`, `fingertip_travel_m`, `execution_time_s`; `pandas.DataFrame(rows)`
/// takes it as is, and :func:`summarize` gives the tables. Ctrl-C stops the runs
/// (`KeyboardInterrupt`).
#[pyfunction]
#[pyo3(
    signature = (scenes, runs = 20, seed_base = 0, time_limit = 60.0, alpha = None, beta = None, method = None, threads = 1, solve_threads = 1, keep_regrasps = false, optimize = None, optimize_rounds = None),
    text_signature = "(scenes, runs=20, seed_base=0, time_limit=60.0, alpha=None, beta=None, method=None, threads=1, solve_threads=1, keep_regrasps=False, optimize=None, optimize_rounds=None)"
)]
#[allow(clippy::too_many_arguments)]
pub fn bench<'py>(
    py: Python<'py>,
    scenes: Vec<Bound<'py, PyAny>>,
    runs: u64,
    seed_base: u64,
    time_limit: Real,
    alpha: Option<OneOrMany<Real>>,
    beta: Option<OneOrMany<Real>>,
    method: Option<OneOrMany<String>>,
    threads: usize,
    solve_threads: usize,
    keep_regrasps: bool,
    optimize: Option<Real>,
    optimize_rounds: Option<usize>,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    check_time_limit(Some(time_limit))?;
    let optimize = crate::solve::optimize_settings(optimize, optimize_rounds)?;
    if runs == 0 {
        return Err(PyValueError::new_err("runs must be at least 1"));
    }
    seed_range(seed_base, runs).map_err(|e| PyValueError::new_err(format!("seed_base and runs: {e}")))?;
    for (name, n) in [("threads", threads), ("solve_threads", solve_threads)] {
        dexcore::scene::limits::check_threads(n).map_err(|reason| PyValueError::new_err(format!("{name} {reason}")))?;
    }
    let (alphas, betas) = (constants_or_scenes(alpha), constants_or_scenes(beta));
    for a in &alphas {
        check_alpha(*a)?;
    }
    for b in &betas {
        check_beta(*b)?;
    }
    let methods = match method {
        Some(m) => m.into_vec().iter().map(|m| parse_method(m)).collect::<PyResult<Vec<Method>>>()?,
        None => Vec::new(),
    };
    let loaded = load_scenes(py, &scenes)?;
    let methods_of = |scene: &Scene| {
        if methods.is_empty() {
            vec![scene.planner.method(scene.hand.finger_count())]
        } else {
            methods.clone()
        }
    };
    // Every scene and method checked before any run (the betas are all given, or none is).
    for (scene, _) in &loaded {
        for method in methods_of(scene) {
            check_beta_method(betas[0], scene, method)?;
            if optimize.is_some() {
                dexcore::manipulation::optimize::check_optimize_applies(scene, method)
                    .map_err(|reason| PyValueError::new_err(format!("optimize {reason}")))?;
            }
        }
    }
    let interrupt = Arc::new(AtomicBool::new(false));
    let mut records: Vec<RunRecord> = Vec::new();
    for (scene, world) in &loaded {
        for method in methods_of(scene) {
            for (alpha, beta) in alphas.iter().flat_map(|&a| betas.iter().map(move |&b| (a, b))) {
                let settings = BenchSettings {
                    runs,
                    seed_base,
                    time_limit,
                    alpha,
                    beta,
                    method,
                    threads,
                    solve_threads,
                    keep_regrasps,
                    optimize,
                };
                let (scene, world, interrupt_ref) = (&**scene, &**world, &interrupt);
                let runs = run_interruptible(py, &interrupt, move || {
                    run_scene(scene, world, &settings, &|| {}, Some(interrupt_ref))
                })?;
                records.extend(runs.map_err(|e| match e {
                    BenchError::SeedOverflow { .. } | BenchError::BetaNotApplicable { .. } => {
                        PyValueError::new_err(e.to_string())
                    }
                    BenchError::RunPanicked { .. } => PyRuntimeError::new_err(e.to_string()),
                })?);
            }
        }
    }
    records.iter().map(|r| to_dict(py, r)).collect()
}

fn record_from(row: &Bound<'_, PyAny>) -> PyResult<RunRecord> {
    let get = |key: &str| {
        row.get_item(key)
            .map_err(|_| PyValueError::new_err(format!("a run lacks `{key}` (rows of dexcore.bench are expected)")))
    };
    let method: String = get("method")?.extract()?;
    Ok(RunRecord {
        scene: get("scene")?.extract()?,
        method: parse_method(&method)?,
        alpha: get("alpha")?.extract()?,
        beta: get("beta")?.extract()?,
        seed: get("seed")?.extract()?,
        solved: get("solved")?.extract()?,
        censored: get("censored")?.extract()?,
        time_s: get("time_s")?.extract()?,
        explore_s: get("explore_s")?.extract()?,
        merge_s: get("merge_s")?.extract()?,
        decompose_s: get("decompose_s")?.extract()?,
        smooth_s: get("smooth_s")?.extract()?,
        nodes: get("nodes")?.extract()?,
        components: get("components")?.extract()?,
        transfers: get("transfers")?.extract()?,
        regrasps: get("regrasps")?.extract()?,
        // Absent from rows written before the regrasp reduction.
        regrasps_decomposed: row.get_item("regrasps_decomposed").ok().map(|v| v.extract()).transpose()?.flatten(),
        reduce_s: row.get_item("reduce_s").ok().map(|v| v.extract()).transpose()?.unwrap_or(0.0),
        regrasp_bound: get("regrasp_bound")?.extract()?,
        regrasp_ratio: get("regrasp_ratio")?.extract()?,
        waypoints: get("waypoints")?.extract()?,
        object_path_length: get("object_path_length")?.extract()?,
        object_translation_m: get("object_translation_m")?.extract()?,
        object_rotation_rad: get("object_rotation_rad")?.extract()?,
        fingertip_travel_m: get("fingertip_travel_m")?.extract()?,
        execution_time_s: get("execution_time_s")?.extract()?,
        // Absent from rows written before the optimisation.
        regrasps_first: row.get_item("regrasps_first").ok().map(|v| v.extract()).transpose()?.flatten(),
        optimize_s: row.get_item("optimize_s").ok().map(|v| v.extract()).transpose()?.unwrap_or(0.0),
        optimize_rounds: row.get_item("optimize_rounds").ok().map(|v| v.extract()).transpose()?.unwrap_or(0),
    })
}

/// The tables of `dex bench` from :func:`bench` rows: one dict per scene, method, alpha and beta
/// (in the order first met), with `runs`, `solved`, `censored`, `time_solved` and `time_all`
/// (`{"min", "mean", "median", "max"}`, s; censored runs counted at the time they stopped in
/// `time_all`), `nodes` (over solved runs), `split` (mean explore, merge, decompose and
/// smooth times of the solved runs, s), and over solved runs `regrasps`, `regrasp_bound`,
/// `regrasp_ratio` (over runs whose bound is not 0; `zero_bounds` counts the others),
/// `execution_time` (s), `fingertip_travel` (m) and `waypoints`.
#[pyfunction]
pub fn summarize<'py>(py: Python<'py>, rows: Vec<Bound<'py, PyAny>>) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let records = rows.iter().map(record_from).collect::<PyResult<Vec<RunRecord>>>()?;
    let mut groups: Vec<Vec<RunRecord>> = Vec::new();
    for r in records {
        let same = |g: &&mut Vec<RunRecord>| {
            g[0].scene == r.scene && g[0].method == r.method && g[0].alpha == r.alpha && g[0].beta == r.beta
        };
        match groups.iter_mut().find(|g| same(g)) {
            Some(g) => g.push(r),
            None => groups.push(vec![r]),
        }
    }
    groups.iter().map(|g| to_dict(py, &Summary::of(g))).collect()
}

/// Thesis table 4.6: the cost of one random valid GS_n configuration of a scene (the
/// planner's exploration sampler), over `runs` configurations from `seed`, as
/// `dex bench --grasp-gen`, with `sampler` (`"grasp_first"` or `"pose_first"`; default the
/// scene's `[planner] sampler`). Returns `{"scene", "runs",
/// "valid", "sampler", "setup_s", "time_s", "time_per_valid_s", "stats"}` (`setup_s`: the
/// one-time build of what the sampler reads, not in `time_s`; `stats`: attempts and
/// rejections by cause).
#[pyfunction]
#[pyo3(signature = (scene, runs = 100, seed = 0, sampler = None))]
pub fn grasp_generation<'py>(
    py: Python<'py>,
    scene: &PyScene,
    runs: usize,
    seed: u64,
    sampler: Option<&str>,
) -> PyResult<Bound<'py, PyAny>> {
    let world = scene.world(py);
    let mut s = Scene::clone(&scene.scene);
    if let Some(name) = sampler {
        s.planner.sampler = Some(name.parse().map_err(PyValueError::new_err)?);
    }
    // Not interruptible (the core's generation loop has no flag); Ctrl-C is seen on return.
    let report = py.detach(move || core_grasp_generation(&s, &world, runs, seed));
    let d = to_dict(py, &report)?;
    if let Ok(d) = d.cast::<PyDict>() {
        d.set_item("time_per_valid_s", report.time_per_valid_s)?;
    }
    Ok(d)
}
