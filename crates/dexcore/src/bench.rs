//! Planner statistics over seeds, the figures of thesis chapter 4: solve time and nodes
//! generated per task and method (tables 4.1-4.5), solve time against alpha (figures
//! 4.14-4.16) and the cost of one random GS_n configuration (table 4.6); and, for the general
//! method, solve time against beta (Algorithm 6, which the thesis does not measure).
//!
//! Both the `dex bench` command and the Python `dexcore.bench` call these functions, so the
//! two report the same figures. Runs are independent solves, one thread each; running them
//! on several threads gives the same records as a serial run (only wall-clock times differ).

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::manipulation::general::check_beta_applies;
use crate::manipulation::sampling::grasp_generation::GraspGenerator;
use crate::manipulation::solve::solve_in;
use crate::manipulation::PlanningWorld;
use crate::manipulation::{GenerationStats, Method, SolveOptions, SolveStatus};
use crate::math::Real;
use crate::path::Scratch;
use crate::Scene;

/// What to run on one scene.
#[derive(Clone, Debug)]
pub struct BenchSettings {
    /// Seeds `seed_base .. seed_base + runs`.
    pub runs: u64,
    /// First seed.
    pub seed_base: u64,
    /// Time limit of one run (s); a run that reaches it is a failure, reported as censored.
    pub time_limit: Real,
    /// A constant alpha overriding the scene's schedule (`None`: the scene's).
    pub alpha: Option<Real>,
    /// A beta overriding the scene's `[planner] beta` (`None`: the scene's); general method
    /// only ([`check_beta_applies`]).
    pub beta: Option<Real>,
    /// The planner.
    pub method: Method,
    /// Runs in parallel.
    pub threads: usize,
    /// Threads of each run (the parallel single-query mode; 1: serial runs).
    pub solve_threads: usize,
    /// Keep the decomposition's regrasps (no regrasp reduction, [`SolveOptions::keep_regrasps`]).
    pub keep_regrasps: bool,
    /// Keep improving each solved run after its first solution ([`SolveOptions::optimize`]).
    pub optimize: Option<crate::manipulation::optimize::Optimize>,
}

/// One run's outcome: a row of the CSV and of the Python results.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunRecord {
    /// Scene name.
    pub scene: String,
    /// Planner.
    pub method: Method,
    /// The constant alpha of the run, `None` for the scene's schedule.
    pub alpha: Option<Real>,
    /// The beta of the run, `None` for the scene's (and for methods without one).
    pub beta: Option<Real>,
    /// Seed.
    pub seed: u64,
    /// Whether it solved.
    pub solved: bool,
    /// Whether it stopped at the time or node limit without a solution.
    pub censored: bool,
    /// Total time (s).
    pub time_s: Real,
    /// Exploring (s).
    pub explore_s: Real,
    /// Merging (s).
    pub merge_s: Real,
    /// Decomposing (s).
    pub decompose_s: Real,
    /// Smoothing (s).
    pub smooth_s: Real,
    /// Valid GS_n configurations generated (the thesis's "nodes generated").
    pub nodes: usize,
    /// Components of the graph at the end.
    pub components: usize,
    /// Transfers in the solution.
    pub transfers: usize,
    /// Regrasps in the solution.
    pub regrasps: usize,
    /// Regrasps of the decomposition, before the regrasp reduction; `None` when it did not
    /// run (unsolved, `keep_regrasps`, rolling contacts, or the general method).
    pub regrasps_decomposed: Option<usize>,
    /// Time of the regrasp reduction (s).
    pub reduce_s: Real,
    /// The fewest regrasps along the solution's object path
    /// ([`crate::manipulation::quality`]); 0 when unsolved.
    pub regrasp_bound: usize,
    /// `regrasps / regrasp_bound`; `None` when unsolved or the bound is 0.
    pub regrasp_ratio: Option<Real>,
    /// Waypoints of the solution (0 when unsolved).
    pub waypoints: usize,
    /// Object path length, eq. 3.11 metric (0 when unsolved).
    pub object_path_length: Real,
    /// Object translation along the path (m).
    pub object_translation_m: Real,
    /// Object rotation along the path (rad).
    pub object_rotation_rad: Real,
    /// Fingertip travel, summed over fingers (m).
    pub fingertip_travel_m: Real,
    /// Execution time under the hand's joint limits (s; 0 when unsolved).
    pub execution_time_s: Real,
    /// Regrasps of the first solution of an optimising run; `None` when it did not optimise.
    pub regrasps_first: Option<usize>,
    /// Time spent optimising after the first solution (s).
    pub optimize_s: Real,
    /// Rounds of the optimisation that ended in time with a plan.
    pub optimize_rounds: usize,
}

/// Why a benchmark could not run or finish.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum BenchError {
    /// `seed_base + runs` passes the largest seed.
    #[error("seeds {seed_base} + {runs} runs pass the largest seed, {}", u64::MAX)]
    SeedOverflow {
        /// First seed.
        seed_base: u64,
        /// Runs asked for.
        runs: u64,
    },
    /// A beta was given for a method other than the general one
    /// ([`check_beta_applies`]'s reason).
    #[error("beta {reason}")]
    BetaNotApplicable {
        /// Why, naming the scene and its method.
        reason: String,
    },
    /// A run panicked (a bug in dexcore): the scene and seed to reproduce it.
    #[error("scene {scene}, seed {seed}: the solve panicked (a bug in dexcore; please report it): {message}")]
    RunPanicked {
        /// Scene name.
        scene: String,
        /// Seed of the run.
        seed: u64,
        /// The panic's message.
        message: String,
    },
}

/// The seeds `seed_base .. seed_base + runs`, if the last one is a `u64`.
///
/// # Errors
/// [`BenchError::SeedOverflow`].
pub fn seed_range(seed_base: u64, runs: u64) -> Result<std::ops::Range<u64>, BenchError> {
    match seed_base.checked_add(runs) {
        Some(end) => Ok(seed_base..end),
        None => Err(BenchError::SeedOverflow { seed_base, runs }),
    }
}

/// Runs one scene over its seeds; `on_done` is called after each run (a progress bar). When
/// `interrupt` becomes true the running solves end as interrupted and the remaining seeds
/// are not run; only the runs that finished (solved or stopped by their limits) are kept.
///
/// # Errors
/// [`BenchError::SeedOverflow`] and [`BenchError::BetaNotApplicable`] before any run;
/// [`BenchError::RunPanicked`] for the first seed (in seed order) whose run panicked, after
/// the other runs finished.
pub fn run_scene(
    scene: &Scene,
    world: &PlanningWorld,
    settings: &BenchSettings,
    on_done: &(dyn Fn() + Sync),
    interrupt: Option<&Arc<AtomicBool>>,
) -> Result<Vec<RunRecord>, BenchError> {
    if settings.beta.is_some() {
        check_beta_applies(scene, settings.method).map_err(|reason| BenchError::BetaNotApplicable { reason })?;
    }
    let runs = run_all(scene, world, settings, on_done, interrupt)?;
    Ok(runs.into_iter().filter(|(_, interrupted)| !interrupted).map(|(r, _)| r).collect())
}

/// Every seed's record, with whether an interrupt cut it short.
fn run_all(
    scene: &Scene,
    world: &PlanningWorld,
    settings: &BenchSettings,
    on_done: &(dyn Fn() + Sync),
    interrupt: Option<&Arc<AtomicBool>>,
) -> Result<Vec<(RunRecord, bool)>, BenchError> {
    let seeds = seed_range(settings.seed_base, settings.runs)?;
    let one = |seed: u64| {
        let options = SolveOptions {
            seed: Some(seed),
            time_limit: Some(settings.time_limit),
            alpha: settings.alpha,
            beta: settings.beta,
            method: Some(settings.method),
            threads: settings.solve_threads,
            interrupt: interrupt.cloned(),
            keep_regrasps: settings.keep_regrasps,
            optimize: settings.optimize,
            ..SolveOptions::default()
        };
        let mut s = solve_in(world, scene, &options);
        // Measured after the solve's clock stopped, so not in its times.
        s.measure_quality(world);
        on_done();
        let t = &s.stats.time_s;
        let q = s.stats.quality.clone().unwrap_or_default();
        let record = RunRecord {
            scene: scene.name.clone(),
            method: settings.method,
            alpha: settings.alpha,
            beta: settings.beta,
            seed,
            solved: s.status == SolveStatus::Solved,
            censored: s.status == SolveStatus::NoSolutionWithinLimits,
            time_s: t.total,
            explore_s: t.explore,
            merge_s: t.merge,
            decompose_s: t.decompose,
            smooth_s: t.smooth,
            nodes: s.stats.nodes_generated,
            components: s.stats.components,
            transfers: s.stats.transfers,
            regrasps: s.stats.regrasps,
            regrasps_decomposed: s.stats.reduction.as_ref().map(|r| r.regrasps_before),
            reduce_s: t.reduce,
            regrasp_bound: q.regrasp_bound,
            regrasp_ratio: q.regrasp_ratio,
            waypoints: q.waypoints,
            object_path_length: q.object_path_length,
            object_translation_m: q.object_translation_m,
            object_rotation_rad: q.object_rotation_rad,
            fingertip_travel_m: q.fingertip_travel_m,
            execution_time_s: q.execution_time_s,
            regrasps_first: s.stats.optimize.as_ref().map(|o| o.first.regrasps),
            optimize_s: t.optimize,
            optimize_rounds: s.stats.optimize.as_ref().map_or(0, |o| o.rounds_solved),
        };
        (record, s.status == SolveStatus::Interrupted)
    };
    let stopped = || interrupt.is_some_and(|i| i.load(Ordering::Relaxed));
    run_seeds(seeds, settings.threads, &stopped, &one).map_err(|(seed, message)| BenchError::RunPanicked {
        scene: scene.name.clone(),
        seed,
        message,
    })
}

/// Runs `one` for every seed on `threads` threads, until `stopped`; results in seed order.
/// A panicking run does not stop the others: the first panicking seed (in seed order) and
/// its message are the error.
fn run_seeds<T: Send>(
    seeds: std::ops::Range<u64>,
    threads: usize,
    stopped: &(dyn Fn() -> bool + Sync),
    one: &(dyn Fn(u64) -> T + Sync),
) -> Result<Vec<T>, (u64, String)> {
    let count = usize::try_from(seeds.end - seeds.start).unwrap_or(usize::MAX);
    let threads = threads.clamp(1, count.max(1));
    let next = AtomicUsize::new(0);
    // Threads take the next seed as they free up; results are sorted back by seed.
    let mut results: Vec<(u64, Result<T, String>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        if i >= count || stopped() {
                            break;
                        }
                        let seed = seeds.start + i as u64;
                        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| one(seed)));
                        mine.push((seed, outcome.map_err(|p| panic_message(p.as_ref()))));
                    }
                    mine
                })
            })
            .collect();
        // A worker's own panics are caught per run; a join error is one outside any run.
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_else(|p| vec![(u64::MAX, Err(panic_message(p.as_ref())))]))
            .collect()
    });
    results.sort_by_key(|(seed, _)| *seed);
    results.into_iter().map(|(seed, r)| r.map_err(|m| (seed, m))).collect()
}

/// The text of a panic's payload.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".to_string())
}

/// Min, mean, median and max of a sample (zeros for an empty one).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Spread {
    /// Smallest value.
    pub min: Real,
    /// Mean.
    pub mean: Real,
    /// Median.
    pub median: Real,
    /// Largest value.
    pub max: Real,
}

impl Spread {
    /// The spread of `values`.
    #[must_use]
    pub fn of(mut values: Vec<Real>) -> Spread {
        if values.is_empty() {
            return Spread::default();
        }
        values.sort_by(Real::total_cmp);
        let n = values.len();
        let median = if n % 2 == 1 { values[n / 2] } else { 0.5 * (values[n / 2 - 1] + values[n / 2]) };
        Spread { min: values[0], mean: values.iter().sum::<Real>() / n as Real, median, max: values[n - 1] }
    }
}

/// The table row of one scene and method, shaped like thesis tables 4.1-4.5.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// Planner.
    pub method: Method,
    /// The constant alpha, `None` for the scene's schedule.
    pub alpha: Option<Real>,
    /// The beta, `None` for the scene's.
    pub beta: Option<Real>,
    /// Runs.
    pub runs: usize,
    /// Runs solved.
    pub solved: usize,
    /// Runs stopped by the limits (failures, censored at the time limit).
    pub censored: usize,
    /// Solve time over solved runs (s).
    pub time_solved: Spread,
    /// Solve time over all runs, censored ones counted at the time they stopped: a lower
    /// bound of the true mean when some are censored (s).
    pub time_all: Spread,
    /// Nodes generated over solved runs.
    pub nodes: Spread,
    /// Mean phase times over solved runs (s): explore, merge, decompose, smooth.
    pub split: [Real; 4],
    /// Regrasps per solution over solved runs.
    pub regrasps: Spread,
    /// Regrasps of the decomposition before the regrasp reduction, over solved runs where it
    /// ran.
    pub regrasps_decomposed: Spread,
    /// Regrasps of the first solution, over solved runs that optimised.
    pub regrasps_first: Spread,
    /// The regrasp bound over solved runs.
    pub regrasp_bound: Spread,
    /// `regrasps / regrasp_bound` over solved runs with a bound above 0.
    pub regrasp_ratio: Spread,
    /// Solved runs whose bound is 0 (no ratio).
    pub zero_bounds: usize,
    /// Execution time over solved runs (s).
    pub execution_time: Spread,
    /// Fingertip travel over solved runs (m).
    pub fingertip_travel: Spread,
    /// Waypoints over solved runs.
    pub waypoints: Spread,
}

impl Summary {
    /// The summary of the records of one scene, method, alpha and beta.
    #[must_use]
    pub fn of(records: &[RunRecord]) -> Summary {
        let solved: Vec<&RunRecord> = records.iter().filter(|r| r.solved).collect();
        let mean = |f: fn(&RunRecord) -> Real| {
            if solved.is_empty() {
                0.0
            } else {
                solved.iter().map(|r| f(r)).sum::<Real>() / solved.len() as Real
            }
        };
        let first = records.first();
        Summary {
            scene: first.map(|r| r.scene.clone()).unwrap_or_default(),
            method: first.map_or(Method::Gsn, |r| r.method),
            alpha: first.and_then(|r| r.alpha),
            beta: first.and_then(|r| r.beta),
            runs: records.len(),
            solved: solved.len(),
            censored: records.iter().filter(|r| r.censored).count(),
            time_solved: Spread::of(solved.iter().map(|r| r.time_s).collect()),
            time_all: Spread::of(records.iter().map(|r| r.time_s).collect()),
            nodes: Spread::of(solved.iter().map(|r| r.nodes as Real).collect()),
            split: [mean(|r| r.explore_s), mean(|r| r.merge_s), mean(|r| r.decompose_s), mean(|r| r.smooth_s)],
            regrasps: Spread::of(solved.iter().map(|r| r.regrasps as Real).collect()),
            regrasps_decomposed: Spread::of(
                solved.iter().filter_map(|r| r.regrasps_decomposed.map(|n| n as Real)).collect(),
            ),
            regrasps_first: Spread::of(solved.iter().filter_map(|r| r.regrasps_first.map(|n| n as Real)).collect()),
            regrasp_bound: Spread::of(solved.iter().map(|r| r.regrasp_bound as Real).collect()),
            regrasp_ratio: Spread::of(solved.iter().filter_map(|r| r.regrasp_ratio).collect()),
            zero_bounds: solved.iter().filter(|r| r.regrasp_bound == 0).count(),
            execution_time: Spread::of(solved.iter().map(|r| r.execution_time_s).collect()),
            fingertip_travel: Spread::of(solved.iter().map(|r| r.fingertip_travel_m).collect()),
            waypoints: Spread::of(solved.iter().map(|r| r.waypoints as Real).collect()),
        }
    }
}

/// Thesis table 4.6: the cost of one random valid GS_n configuration.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct GenerationReport {
    /// Scene name.
    pub scene: String,
    /// Valid configurations asked for.
    pub runs: usize,
    /// Valid configurations produced (fewer when the attempt budget ran out).
    pub valid: usize,
    /// The sampler measured (the scene's `[planner] sampler`).
    pub sampler: crate::scene::Sampler,
    /// One-time construction of what the sampler reads (pose zone, reach map, stable
    /// contact library), shared by every solve in a world, not in `time_s` (s).
    pub setup_s: Real,
    /// Total time (s).
    pub time_s: Real,
    /// Mean time per valid configuration (s).
    pub time_per_valid_s: Real,
    /// Attempts and rejections by cause.
    pub stats: GenerationStats,
}

/// Attempts allowed per valid configuration before the generation benchmark gives up.
const ATTEMPTS_PER_VALID: usize = 1_000_000;

/// Generates `runs` valid random GS_n configurations of a scene (the roadmap's exploration
/// sampler away from the object path: the scene's `[planner] sampler`, thesis 3.2.2 with
/// `pose_first`) from `seed` and reports their mean cost and the rejections. What the
/// sampler reads is built first and timed apart.
#[must_use]
pub fn grasp_generation(scene: &Scene, world: &PlanningWorld, runs: usize, seed: u64) -> GenerationReport {
    let sampler = scene.planner.sampler();
    let setup = Instant::now();
    let _ = world.pose_zone();
    if sampler == crate::scene::Sampler::GraspFirst {
        let _ = world.grasp_first();
    }
    let setup_s = setup.elapsed().as_secs_f64();
    let mut generator = GraspGenerator::new(world);
    generator.set_sampler(sampler);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut scratch = Scratch::default();
    let started = Instant::now();
    let valid = (0..runs).filter(|_| generator.generate(&mut rng, &mut scratch, ATTEMPTS_PER_VALID).is_some()).count();
    let time_s = started.elapsed().as_secs_f64();
    GenerationReport {
        scene: scene.name.clone(),
        runs,
        valid,
        sampler,
        setup_s,
        time_s,
        time_per_valid_s: if valid == 0 { Real::INFINITY } else { time_s / valid as Real },
        stats: generator.stats,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_cannot_overflow() {
        assert_eq!(seed_range(5, 3), Ok(5..8));
        assert_eq!(seed_range(u64::MAX - 1, 1), Ok(u64::MAX - 1..u64::MAX));
        let e = seed_range(u64::MAX, 2).unwrap_err();
        assert_eq!(e.to_string(), "seeds 18446744073709551615 + 2 runs pass the largest seed, 18446744073709551615");
    }

    #[test]
    fn a_panicking_run_is_an_error_naming_its_seed_and_the_others_still_run() {
        let done = AtomicUsize::new(0);
        let one = |seed: u64| {
            done.fetch_add(1, Ordering::Relaxed);
            assert!(seed != 3, "boom at {seed}");
            seed * 2
        };
        let r = run_seeds(0..6, 2, &|| false, &one);
        assert_eq!(r, Err((3, "boom at 3".to_string())));
        assert_eq!(done.load(Ordering::Relaxed), 6);
        assert_eq!(run_seeds(0..4, 3, &|| false, &|s| s + 1), Ok(vec![1, 2, 3, 4]));
    }

    #[test]
    fn spread_of_odd_and_even_samples() {
        let s = Spread::of(vec![3.0, 1.0, 2.0]);
        assert_eq!((s.min, s.mean, s.median, s.max), (1.0, 2.0, 2.0, 3.0));
        let s = Spread::of(vec![4.0, 1.0, 2.0, 3.0]);
        assert_eq!((s.median, s.mean), (2.5, 2.5));
        assert_eq!(Spread::of(Vec::new()), Spread::default());
    }

    fn record(seed: u64, solved: bool, time_s: Real, nodes: usize) -> RunRecord {
        RunRecord {
            scene: "s".into(),
            method: Method::Gsn,
            alpha: None,
            beta: None,
            seed,
            solved,
            censored: !solved,
            time_s,
            explore_s: time_s / 2.0,
            merge_s: time_s / 2.0,
            decompose_s: 0.0,
            smooth_s: 0.0,
            nodes,
            components: 1,
            transfers: 1,
            regrasps: 4 * nodes,
            regrasps_decomposed: Some(8 * nodes),
            reduce_s: 0.0,
            regrasps_first: None,
            optimize_s: 0.0,
            optimize_rounds: 0,
            regrasp_bound: if seed == 2 { 0 } else { nodes },
            regrasp_ratio: (seed != 2).then_some(4.0),
            waypoints: 100,
            object_path_length: 1.0,
            object_translation_m: 0.0,
            object_rotation_rad: 3.0,
            fingertip_travel_m: 0.5,
            execution_time_s: time_s * 10.0,
        }
    }

    #[test]
    fn summary_separates_solved_from_censored_runs() {
        let s = Summary::of(&[record(0, true, 1.0, 10), record(1, false, 60.0, 99), record(2, true, 3.0, 30)]);
        assert_eq!((s.runs, s.solved, s.censored), (3, 2, 1));
        assert_eq!(s.time_solved.mean, 2.0);
        assert_eq!(s.time_all.max, 60.0);
        assert_eq!((s.nodes.min, s.nodes.max), (10.0, 30.0));
        assert_eq!(s.split[0], 1.0);
        // Quality over solved runs only; the ratio over runs whose bound is not 0.
        assert_eq!((s.regrasps.min, s.regrasps.max), (40.0, 120.0));
        assert_eq!((s.regrasp_ratio.min, s.regrasp_ratio.max), (4.0, 4.0));
        assert_eq!(s.zero_bounds, 1);
        assert_eq!(s.execution_time.median, 20.0);
    }
}
