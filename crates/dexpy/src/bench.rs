//! `bench`: planner statistics over seeds, the runs of `dex bench`.
//!
//! Runs each seed with [`solve_in`] in a shared world, serially or on `threads` threads (each
//! run single-threaded; the rows are in seed order and equal to a serial run's, apart from
//! wall-clock times).

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use dexcore::manipulation::solve::solve_in;
use dexcore::manipulation::{SolveOptions, SolveStatus};
use dexcore::math::Real;
use dexcore::path::World;
use dexcore::Scene;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::scene::PyScene;
use crate::solve::{check_alpha, check_method, check_time_limit, run_interruptible};

/// One run, the columns of `dex bench --csv`.
struct Run {
    seed: u64,
    solved: bool,
    status: &'static str,
    time: Real,
    explore: Real,
    merge: Real,
    decompose: Real,
    smooth: Real,
    nodes: usize,
    graph_nodes: usize,
    transfers: usize,
    regrasps: usize,
}

fn run_seeds(scene: &Scene, world: &World, seeds: &[u64], time_limit: Real, alpha: Option<Real>, threads: usize, interrupt: &Arc<AtomicBool>) -> Vec<Run> {
    let threads = threads.clamp(1, seeds.len().max(1));
    let one = |seed: u64| {
        let options = SolveOptions { seed: Some(seed), time_limit: Some(time_limit), alpha, interrupt: Some(interrupt.clone()), ..SolveOptions::default() };
        let s = solve_in(world, scene, &options);
        let t = &s.stats.time_s;
        Run {
            seed,
            solved: s.status == SolveStatus::Solved,
            status: match s.status {
                SolveStatus::Solved => "solved",
                SolveStatus::NoSolutionWithinLimits => "no_solution_within_limits",
                SolveStatus::Interrupted => "interrupted",
                SolveStatus::InvalidStart(_) => "invalid_start",
                SolveStatus::InvalidGoal(_) => "invalid_goal",
                #[allow(unreachable_patterns)]
                _ => "other",
            },
            time: t.total,
            explore: t.explore,
            merge: t.merge,
            decompose: t.decompose,
            smooth: t.smooth,
            nodes: s.stats.nodes_generated,
            graph_nodes: s.stats.graph_nodes,
            transfers: s.stats.transfers,
            regrasps: s.stats.regrasps,
        }
    };
    let mut runs: Vec<Run> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|k| {
                let mine: Vec<u64> = seeds.iter().copied().skip(k).step_by(threads).collect();
                scope.spawn(move || mine.into_iter().map(one).collect::<Vec<_>>())
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().unwrap_or_default()).collect()
    });
    runs.sort_by_key(|r| r.seed);
    runs
}

/// Planner statistics over seeds, as `dex bench`: for each scene, `runs` solves with seeds
/// `seed_base ..`, each limited to `time_limit` seconds (runs that reach it are failures,
/// "censored"), `alpha` a constant overriding the scenes' schedules, on `threads` threads
/// (results as a serial run's).
///
/// `scenes` holds `Scene` objects or scene file paths. Returns one dict per run, with the
/// columns of `dex bench --csv` (`scene`, `seed`, `solved`, `time_s`, `explore_s`, `merge_s`,
/// `decompose_s`, `smooth_s`, `nodes`) plus `method`, `status`, `graph_nodes`, `transfers`,
/// `regrasps`, `alpha` (None for the scene's schedule) and `time_limit_s`:
/// `pandas.DataFrame(rows)` takes it as is. Ctrl-C stops the runs (`KeyboardInterrupt`).
#[pyfunction]
#[pyo3(signature = (scenes, runs = 20, seed_base = 0, time_limit = 60.0, alpha = None, threads = 1, method = "gsn"))]
#[allow(clippy::too_many_arguments)]
pub fn bench<'py>(
    py: Python<'py>,
    scenes: Vec<Bound<'py, PyAny>>,
    runs: u64,
    seed_base: u64,
    time_limit: Real,
    alpha: Option<Real>,
    threads: usize,
    method: &str,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    check_time_limit(Some(time_limit))?;
    check_alpha(alpha)?;
    check_method(method)?;
    if runs == 0 {
        return Err(PyValueError::new_err("runs must be at least 1"));
    }
    let mut loaded: Vec<(Arc<Scene>, Arc<World>)> = Vec::new();
    for s in &scenes {
        let scene = if let Ok(s) = s.cast::<PyScene>() {
            s.get().scene.clone()
        } else {
            let path: std::path::PathBuf = s.extract().map_err(|_| PyValueError::new_err("scenes must hold Scene objects or scene file paths"))?;
            Arc::new(py.detach(|| Scene::load(&path)).map_err(crate::errors::py_err)?)
        };
        let world = {
            let scene = scene.clone();
            Arc::new(py.detach(move || World::new(&scene)))
        };
        loaded.push((scene, world));
    }
    let seeds: Vec<u64> = (seed_base..seed_base + runs).collect();
    let interrupt = Arc::new(AtomicBool::new(false));
    let mut rows = Vec::new();
    for (scene, world) in &loaded {
        let results = run_interruptible(py, &interrupt, || run_seeds(scene, world, &seeds, time_limit, alpha, threads, &interrupt))?;
        for r in results {
            let d = PyDict::new(py);
            d.set_item("scene", &scene.name)?;
            d.set_item("method", method)?;
            d.set_item("seed", r.seed)?;
            d.set_item("solved", r.solved)?;
            d.set_item("status", r.status)?;
            d.set_item("time_s", r.time)?;
            d.set_item("explore_s", r.explore)?;
            d.set_item("merge_s", r.merge)?;
            d.set_item("decompose_s", r.decompose)?;
            d.set_item("smooth_s", r.smooth)?;
            d.set_item("nodes", r.nodes)?;
            d.set_item("graph_nodes", r.graph_nodes)?;
            d.set_item("transfers", r.transfers)?;
            d.set_item("regrasps", r.regrasps)?;
            d.set_item("alpha", alpha)?;
            d.set_item("time_limit_s", time_limit)?;
            rows.push(d);
        }
    }
    Ok(rows)
}
