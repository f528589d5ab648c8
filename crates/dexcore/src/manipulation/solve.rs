//! One whole solve: endpoints, the object planned alone to guide sampling (beyond the
//! thesis, [`crate::manipulation::sampling::object_path`]), the manipulation graph (Algorithm 3), the graph search,
//! GS_n smoothing, decomposition (Algorithm 5), and the statistics.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::Configuration;
use crate::manipulation::graph::roadmap::{reverse_segments, Edge, GrowLimits, Method, Roadmap};
use crate::manipulation::local::decompose::decompose;
use crate::manipulation::local::fewer_regrasps::{fewer_regrasps, Reduction};
use crate::manipulation::local::local_planner::LocalPlanner;
use crate::manipulation::local::regrasp::can_lift;
use crate::manipulation::optimize::{optimize, Optimize, Plans};
use crate::manipulation::sampling::grasp_generation::GraspGenerator;
use crate::manipulation::sampling::object_path::{
    plan_object_path, ObjectPath, OBJECT_PATH_ITERATIONS, OBJECT_PATH_TIME_SHARE,
};
use crate::manipulation::solution::{
    regrasp_count, ObjectPathStats, Segment, SegmentKind, Solution, SolveStats, SolveStatus,
};
use crate::manipulation::PlanningWorld;
use crate::math::{Isometry3, Real};
use crate::path::{gsn_path_is_valid, Resolution, Scratch, World};
use crate::planner::shortcut::{shortcut_with, Shortcuts};
use crate::planner::Budget;
use crate::scene::{AlphaSchedule, Endpoint, EndpointContacts, Guide, LiftRule, Sampler, Scene};

/// Grasp-generation attempts per `auto` endpoint grasp a Python caller asks for by default
/// (`sample_grasps`); the planner's endpoint search itself is bounded by time, not attempts.
pub const ENDPOINT_ATTEMPTS: usize = 5000;
/// How long [`endpoint_configuration`] searches an `auto` endpoint grasp (s); a solve searches
/// until its own deadline ([`search_endpoint`]).
pub const ENDPOINT_SEARCH_TIME: Real = 60.0;
/// Shortcut attempts on the GS_n node path.
const GSN_SHORTCUTS: usize = 40;

/// Options of a solve; `None` fields take the scene's values.
#[derive(Clone, Debug, Default)]
pub struct SolveOptions {
    /// Seed.
    pub seed: Option<u64>,
    /// Time limit (s).
    pub time_limit: Option<Real>,
    /// Alpha (a constant overrides the scene's schedule).
    pub alpha: Option<Real>,
    /// Beta of the general method (Algorithm 6), overriding the scene's `[planner] beta`.
    /// The other methods have no beta and do not read it; the front ends refuse one for them
    /// ([`crate::manipulation::general::check_beta_applies`]).
    pub beta: Option<Real>,
    /// Node limit.
    pub node_limit: Option<usize>,
    /// Set to true from elsewhere to stop the solve.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// The planner; `None`: the scene's ([`crate::scene::PlannerParams::method`]).
    pub method: Option<Method>,
    /// Threads of this one solve (0 or 1: serial). The result is deterministic for a given
    /// seed and thread count.
    pub threads: usize,
    /// Keeps the decomposition's regrasps: the fingers of a found solution are not planned
    /// again along its object path for fewer regrasps ([`fewer_regrasps`]).
    pub keep_regrasps: bool,
    /// Keeps improving the plan after the first solution ([`crate::manipulation::optimize`]).
    pub optimize: Option<Optimize>,
}

/// The random streams of a solve, each derived from the seed: what one part draws never
/// shifts another's draws (adding nodes to the graph never changes the endpoints). The
/// graph, smoothing and decomposition draw from stream 0.
pub const START_STREAM: u64 = 1;
/// The goal grasp's stream ([`START_STREAM`]).
pub const GOAL_STREAM: u64 = 2;
/// The object path's stream ([`START_STREAM`]).
pub const OBJECT_PATH_STREAM: u64 = 3;

/// Solves a scene.
#[must_use]
pub fn solve(scene: &Scene, options: &SolveOptions) -> Solution {
    let world = PlanningWorld::new(scene);
    solve_in(&world, scene, options)
}

/// `seconds` after `start`: no time for a negative or NaN limit, a far future (a century)
/// for one too large to represent or beyond a century. The front ends bound time limits (`scene::limits`); a
/// library caller may pass anything.
pub(crate) fn deadline_after(start: Instant, seconds: Real) -> Instant {
    const FAR: Duration = Duration::from_secs(100 * 365 * 24 * 3600);
    let limit =
        if seconds > 0.0 { Duration::try_from_secs_f64(seconds).unwrap_or(FAR).min(FAR) } else { Duration::ZERO };
    // A clock that cannot hold the limit holds a day at least.
    start.checked_add(limit).or_else(|| start.checked_add(Duration::from_secs(86_400))).unwrap_or(start)
}

/// Solves a scene in an already built world.
#[must_use]
pub fn solve_in(world: &PlanningWorld, scene: &Scene, options: &SolveOptions) -> Solution {
    let method = options.method.unwrap_or_else(|| scene.planner.method(world.finger_count()));
    if method == Method::General {
        return crate::manipulation::general::solve_general(world, scene, options);
    }
    let started = Instant::now();
    let seed = options.seed.unwrap_or(scene.planner.seed);
    let time_limit = options.time_limit.unwrap_or(scene.planner.time_limit);
    let deadline = deadline_after(started, time_limit);
    let alpha = options.alpha.map_or(scene.planner.alpha, AlphaSchedule::Fixed);
    let node_limit = options.node_limit.unwrap_or(scene.planner.node_limit);
    let mut scratch = Scratch::default();
    let gsn = method == Method::Gsn;
    let grasp_first = gsn && scene.planner.sampler() == Sampler::GraspFirst;
    world.prepare(options.threads, gsn && scene.planner.guide == Guide::ObjectPath, grasp_first);
    let mut generator = generator_for(world, scene, method);
    let mut stats = SolveStats::default();
    let finish = |status, segments: Vec<Segment>, mut stats: SolveStats| {
        stats.time_s.total = started.elapsed().as_secs_f64();
        Solution { status, segments, stats }
    };

    // Endpoints, each from its own stream so that adding nodes elsewhere never changes them.
    let t = Instant::now();
    // An `auto` grasp not found in the time is a planning failure (the statistics say how
    // the attempts were rejected); explicit contacts that are not valid are bad input.
    let stop = || options.interrupt.as_deref().is_some_and(|f| f.load(Ordering::Relaxed));
    let mut search = |endpoint: &Endpoint, stream: u64, label: &str, invalid: fn(String) -> SolveStatus| {
        search_endpoint(world, endpoint, &mut generator, &mut scratch, seed, stream, deadline, &stop).map_err(|e| {
            match e {
                EndpointError::Invalid(why) => (invalid(why), None),
                EndpointError::NotFound(why) if stop() => (SolveStatus::Interrupted, Some(format!("{label}: {why}"))),
                EndpointError::NotFound(why) => (SolveStatus::NoSolutionWithinLimits, Some(format!("{label}: {why}"))),
            }
        })
    };
    let endpoints = search(&scene.start, START_STREAM, "start", SolveStatus::InvalidStart)
        .and_then(|start| Ok((start, search(&scene.goal, GOAL_STREAM, "goal", SolveStatus::InvalidGoal)?)));
    let (start, goal) = match endpoints {
        Ok(both) => both,
        Err((status, why)) => {
            stats.generation = generator.stats.clone();
            stats.time_s.explore = t.elapsed().as_secs_f64();
            stats.endpoint_search = why;
            return finish(status, Vec::new(), stats);
        }
    };
    let endpoint_time = t.elapsed().as_secs_f64();

    let round = Round {
        world,
        scene,
        options,
        method,
        alpha: &alpha,
        node_limit,
        threads: options.threads,
        start: &start,
        goal: &goal,
    };
    let budget = RoundBudget { started, time_limit, deadline };
    let decomposed = match round.plan(seed, &mut generator, budget, endpoint_time, &mut stats) {
        Ok(segments) => segments,
        Err(status) => return finish(status, Vec::new(), stats),
    };
    let reduce = !options.keep_regrasps && !world.rolling;
    let mut segments =
        if reduce { round.reduce(decomposed.clone(), seed, deadline, false, &mut stats) } else { decomposed.clone() };
    if let Some(settings) = &options.optimize {
        let t = Instant::now();
        let first = Plans { decomposed, reduced: segments };
        let (best, record) = optimize(&round, settings, seed, first, started);
        segments = best;
        stats.time_s.optimize = t.elapsed().as_secs_f64();
        stats.optimize = Some(record);
    }
    count_segments(&mut stats, world, &segments);
    finish(SolveStatus::Solved, segments, stats)
}

/// What every planning round of one solve shares: the scene, the settings and the
/// endpoint configurations (found once; an optimising solve plans again between the same
/// two grasps).
#[derive(Clone, Copy)]
pub(crate) struct Round<'a> {
    pub(crate) world: &'a PlanningWorld,
    scene: &'a Scene,
    pub(crate) options: &'a SolveOptions,
    method: Method,
    alpha: &'a AlphaSchedule,
    node_limit: usize,
    /// Threads of one round.
    pub(crate) threads: usize,
    start: &'a Configuration,
    goal: &'a Configuration,
}

/// The time of one planning round: it starts at `started` with `time_limit` seconds
/// (`deadline`), of which the object path takes its share.
#[derive(Clone, Copy)]
pub(crate) struct RoundBudget {
    pub(crate) started: Instant,
    pub(crate) time_limit: Real,
    pub(crate) deadline: Instant,
}

impl Round<'_> {
    /// The same rounds on `threads` threads each.
    pub(crate) fn on_threads(&self, threads: usize) -> Self {
        Round { threads, ..*self }
    }

    /// A fresh grasp generator for this solve's method.
    pub(crate) fn generator(&self) -> GraspGenerator<'_> {
        generator_for(self.world, self.scene, self.method)
    }

    /// Plans from the start to the goal configuration with the streams of `seed`: the
    /// object path, the manipulation graph, its search, smoothing, decomposition and the
    /// regrasp reduction. The segments, or why there are none.
    pub(crate) fn plan(
        &self,
        seed: u64,
        generator: &mut GraspGenerator,
        budget: RoundBudget,
        endpoint_time: Real,
        stats: &mut SolveStats,
    ) -> Result<Vec<Segment>, SolveStatus> {
        let (world, scene, options) = (self.world, self.scene, self.options);
        let deadline = budget.deadline;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut scratch = Scratch::default();
        // The classical baseline is the thesis's (4.2.1): no guide.
        if scene.planner.guide == Guide::ObjectPath && self.method == Method::Gsn {
            let t = Instant::now();
            let share = deadline_after(budget.started, budget.time_limit * OBJECT_PATH_TIME_SHARE);
            stats.object_path = guide_generator(
                world,
                generator,
                &self.start.object_pose,
                &self.goal.object_pose,
                seed,
                share.min(deadline),
            );
            stats.time_s.object_path = t.elapsed().as_secs_f64();
        }
        let local = LocalPlanner::new(world, Resolution::default(), Some(deadline));
        let mut roadmap = Roadmap::new(world, local, self.method, self.threads, self.start.clone(), self.goal.clone());
        if let Some(path) = generator.guide() {
            roadmap.start_guidance(path, &mut rng, &mut scratch);
        }
        let limits = GrowLimits { node_limit: self.node_limit, deadline, interrupt: options.interrupt.as_deref() };
        let mut smoothing = true;
        let segments = loop {
            let solved = roadmap.grow(generator, self.alpha, &limits, &mut rng, &mut scratch);
            record_graph_stats(stats, &roadmap, generator, self.alpha, endpoint_time);
            if !solved {
                return Err(if limits.interrupted() {
                    SolveStatus::Interrupted
                } else {
                    SolveStatus::NoSolutionWithinLimits
                });
            }
            let Some(edges) = roadmap.graph.shortest_path(0, 1) else {
                return Err(SolveStatus::NoSolutionWithinLimits);
            };
            let mut steps = node_steps(&roadmap, &edges);
            if smoothing {
                let t = Instant::now();
                steps = smooth_gsn(&roadmap, steps, &mut rng, &mut scratch);
                stats.time_s.smooth += t.elapsed().as_secs_f64();
            }
            let t = Instant::now();
            let outcome = decompose_steps(&roadmap, steps, &mut rng, deadline);
            stats.time_s.decompose += t.elapsed().as_secs_f64();
            match outcome {
                Ok(segments) => break segments,
                // A graph edge that cannot be decomposed is dropped and the graph grown on; a
                // failed shortcut only turns smoothing off.
                Err(Some(edge)) => roadmap.drop_edge(edge),
                Err(None) => smoothing = false,
            }
            stats.decomposition_failures += 1;
        };
        Ok(merge_transfers(segments))
    }

    /// Plans the fingers of `segments` (a decomposed plan) again along its object path for
    /// fewer regrasps ([`fewer_regrasps`]), by `deadline`, with the streams of `seed`; with
    /// `fresh_landings`, onto other candidate points than the first reduction's. What it did
    /// goes to `stats`.
    pub(crate) fn reduce(
        &self,
        segments: Vec<Segment>,
        seed: u64,
        deadline: Instant,
        fresh_landings: bool,
        stats: &mut SolveStats,
    ) -> Vec<Segment> {
        let t = Instant::now();
        let local = LocalPlanner::new(self.world, Resolution::default(), Some(deadline));
        let goal = matches!(self.scene.goal.contacts, EndpointContacts::Explicit(_)).then_some(self.goal);
        let mut scratch = Scratch::default();
        let mut reduction = Reduction { regrasps_before: regrasp_count(&segments), ..Reduction::default() };
        let interrupt = self.options.interrupt.as_deref();
        let stop = || interrupt.is_some_and(|f| f.load(Ordering::Relaxed));
        let landings = fresh_landings.then_some(reduction_seed(seed));
        let fewer = fewer_regrasps(&local, &mut scratch, &segments, goal, reduction_seed(seed), landings, &stop)
            .map(merge_transfers)
            .and_then(|fewer| {
                // A goal at the start pose that the start grasp already meets leaves nothing
                // to do, but a trajectory holds one segment at least.
                if fewer.is_empty() {
                    Err("no motion left: a plan of no segment is not a trajectory".into())
                } else {
                    Ok(fewer)
                }
            });
        let segments = match fewer {
            Ok(fewer) => {
                reduction.replaced = true;
                fewer
            }
            Err(why) => {
                reduction.kept_because = Some(why);
                segments
            }
        };
        reduction.regrasps_after = regrasp_count(&segments);
        stats.time_s.reduce += t.elapsed().as_secs_f64();
        stats.reduction = Some(reduction);
        segments
    }
}

/// A grasp generator for `method`: the GS_n method samples as the scene asks, the classical
/// baseline as the thesis does (4.2.1).
fn generator_for<'w>(world: &'w PlanningWorld, scene: &Scene, method: Method) -> GraspGenerator<'w> {
    let mut generator = GraspGenerator::new(world);
    if method == Method::Gsn {
        generator.set_sampler(scene.planner.sampler());
    }
    generator
}

/// The seed of the regrasp reduction's stream: its own, so that it never shifts the graph's.
fn reduction_seed(seed: u64) -> u64 {
    seed ^ 0x5eed_f3e4_3e9a_0001
}

/// A solution's transfers, regrasps and object path length (eq. 3.11) into `stats`.
pub(crate) fn count_segments(stats: &mut SolveStats, world: &World, segments: &[Segment]) {
    stats.transfers = segments.iter().filter(|s| s.kind == SegmentKind::Transfer).count();
    stats.regrasps = segments.len() - stats.transfers;
    stats.object_path_length = segments
        .iter()
        .flat_map(|s| s.configurations.windows(2))
        .map(|w| world.metric.distance(&w[0].object_pose, &w[1].object_pose))
        .sum();
}

/// Why an endpoint has no configuration.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum EndpointError {
    /// The scene's endpoint cannot be used (explicit contacts that are not valid, an object
    /// in collision at the pose): bad input.
    Invalid(String),
    /// No `auto` grasp was found before the deadline (or the interrupt): a search that ran
    /// out of time, a planning failure; the attempts and their rejections by cause are in the
    /// generator's statistics.
    NotFound(String),
}

impl std::fmt::Display for EndpointError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EndpointError::Invalid(why) | EndpointError::NotFound(why) => f.write_str(why),
        }
    }
}

/// The configuration of an endpoint ([`search_endpoint`]), an `auto` grasp searched for
/// [`ENDPOINT_SEARCH_TIME`] at most ([`START_STREAM`] and [`GOAL_STREAM`] are what [`solve`]
/// uses).
///
/// # Errors
/// Why the endpoint cannot be used, or that no grasp was found in that time.
pub fn endpoint_configuration(
    world: &PlanningWorld,
    endpoint: &Endpoint,
    generator: &mut GraspGenerator,
    scratch: &mut Scratch,
    seed: u64,
    stream: u64,
) -> Result<Configuration, String> {
    let deadline = deadline_after(Instant::now(), ENDPOINT_SEARCH_TIME);
    search_endpoint(world, endpoint, generator, scratch, seed, stream, deadline, &|| false).map_err(|e| e.to_string())
}

/// The configuration of an endpoint: explicit contacts placed and checked, or an `auto` grasp
/// sampled at the endpoint's pose from the stream `stream` of `seed`, independent of every
/// other draw of the solve: the first valid grasp of that stream from which every finger can
/// back off its contact. The search goes on until one is found, `deadline` passes or `stop`
/// says so; the clock only ever aborts it, so a grasp found is the same on any machine. The
/// generator's statistics count its attempts and rejections.
///
/// # Errors
/// [`EndpointError::Invalid`] for an endpoint the scene gets wrong, [`EndpointError::NotFound`]
/// when the search ends without a grasp.
#[allow(clippy::too_many_arguments)]
pub fn search_endpoint(
    world: &PlanningWorld,
    endpoint: &Endpoint,
    generator: &mut GraspGenerator,
    scratch: &mut Scratch,
    seed: u64,
    stream: u64,
    deadline: Instant,
    stop: &dyn Fn() -> bool,
) -> Result<Configuration, EndpointError> {
    match &endpoint.contacts {
        EndpointContacts::Explicit(list) => {
            if list.len() != world.finger_count() {
                return Err(EndpointError::Invalid(format!(
                    "the planner starts and ends with every finger on the object (GS_n); {} of {} fingers given",
                    list.len(),
                    world.finger_count()
                )));
            }
            let mut config = world.endpoint_configuration(&endpoint.object_pose, list);
            world.place_and_check(&mut config, scratch).map_err(|e| EndpointError::Invalid(e.to_string()))?;
            Ok(config)
        }
        EndpointContacts::Auto => {
            if let Some(c) = world.checker.check_object(&endpoint.object_pose) {
                return Err(EndpointError::Invalid(format!("the object collides with {} at this pose", c.b)));
            }
            if let Some(f) = finger_out_of_reach(world, &endpoint.object_pose) {
                return Err(EndpointError::NotFound(format!(
                    "no grasp exists at this pose: finger {f} cannot reach the object (its reach sphere does not meet \
                     the object's bounding ball)"
                )));
            }
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(stream);
            // Every finger that may lift must be able to back off, or regrasps into and out
            // of it all fail.
            let liftable = |c: &Configuration, scratch: &mut Scratch| endpoint_fingers_can_lift(world, scratch, c);
            let before = generator.stats.clone();
            let mut stuck = 0_u64;
            loop {
                if let Some(c) = generator.attempt_at(&endpoint.object_pose, &mut rng, scratch) {
                    if liftable(&c, scratch) {
                        return Ok(c);
                    }
                    stuck += 1;
                }
                if Instant::now() >= deadline || stop() {
                    let g = &generator.stats;
                    return Err(EndpointError::NotFound(format!(
                        "no valid grasp found at this pose within the time limit ({} attempts; rejected: object \
                         collision {}, out of reach {}, no IK {}, collision {}, unstable {}, a finger that cannot \
                         back off {})",
                        g.attempts - before.attempts,
                        g.object_collision - before.object_collision,
                        g.out_of_reach - before.out_of_reach,
                        g.no_ik - before.no_ik,
                        g.collision - before.collision,
                        g.unstable - before.unstable,
                        stuck
                    )));
                }
            }
        }
    }
}

/// Whether an `auto` endpoint grasp can be left: under the thesis's lift rule every
/// finger can back off its contact; under `some_finger` every finger whose lifting leaves a
/// force-closure grasp can, and there is one.
pub(crate) fn endpoint_fingers_can_lift(world: &World, scratch: &mut Scratch, c: &Configuration) -> bool {
    let res = Resolution::default();
    let holding = (0..world.finger_count()).filter(|&f| c.contacts[f].is_some());
    match world.lift_rule {
        LiftRule::EveryFinger => holding.into_iter().all(|f| can_lift(world, scratch, c, f, &res)),
        LiftRule::SomeFinger => {
            let may_lift: Vec<usize> = holding
                .filter(|&f| {
                    let mut without = c.clone();
                    without.contacts[f] = None;
                    world.is_force_closure(&without, scratch)
                })
                .collect();
            !may_lift.is_empty() && may_lift.into_iter().all(|f| can_lift(world, scratch, c, f, &res))
        }
    }
}

/// A finger whose reachability sphere (thesis 3.2.2) does not meet the object's bounding ball
/// at `pose`, grown by the fingertip's radius: no grasp of every finger exists there, and the
/// search ends at once rather than at the deadline.
fn finger_out_of_reach(world: &PlanningWorld, pose: &Isometry3) -> Option<usize> {
    let centre = pose * world.surface.centroid();
    let radius = world.surface.characteristic_length();
    world.hand.fingers.iter().position(|f| {
        let (c, r) = f.reach_sphere();
        (c - centre).norm() > r + radius + f.tip_radius + 1e-9
    })
}

/// Plans the object alone from the start pose to the goal pose ([`OBJECT_PATH_STREAM`])
/// and, when a path is found, guides the generator's GS_n sampling along it.
pub(crate) fn guide_generator(
    world: &PlanningWorld,
    generator: &mut GraspGenerator,
    start: &Isometry3,
    goal: &Isometry3,
    seed: u64,
    deadline: Instant,
) -> ObjectPathStats {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(OBJECT_PATH_STREAM);
    let budget = Budget { iterations: OBJECT_PATH_ITERATIONS, deadline: Some(deadline) };
    let r = plan_object_path(world, generator.zone(), &[], start, goal, &budget, &mut rng);
    let stats = ObjectPathStats {
        status: format!("{:?}", r.status),
        iterations: r.iterations,
        tree_nodes: r.nodes,
        waypoints: r.path.as_ref().map_or(0, |p| p.poses().len()),
        length: r.path.as_ref().map_or(0.0, ObjectPath::length),
        ..ObjectPathStats::default()
    };
    generator.set_guide(r.path);
    stats
}

fn record_graph_stats(
    stats: &mut SolveStats,
    roadmap: &Roadmap,
    generator: &GraspGenerator,
    alpha: &AlphaSchedule,
    endpoint_time: Real,
) {
    stats.time_s.explore = endpoint_time + roadmap.explore_time;
    stats.time_s.merge = roadmap.merge_time;
    stats.nodes_generated = roadmap.nodes_generated;
    stats.graph_nodes = roadmap.nodes.len();
    stats.components = roadmap.graph.component_count();
    stats.merge_attempts = roadmap.merge_attempts;
    stats.alpha = alpha.value(roadmap.merge_attempts);
    stats.generation = generator.stats.clone();
    stats.object_path.transfers = roadmap.guidance.transfers;
    stats.object_path.replans = roadmap.guidance.replans;
}

/// Decomposes every GS_n step (Algorithm 5); on failure, the graph edge of the first failed
/// step (`None` for a smoothing shortcut).
///
/// Each step draws from its own stream, derived from one draw of `rng` and the step's
/// index, so the steps are independent: with several threads they are decomposed in
/// parallel and the result is the serial one, whatever the thread count.
pub(crate) fn decompose_steps(
    roadmap: &Roadmap,
    steps: Vec<Step>,
    rng: &mut ChaCha8Rng,
    deadline: Instant,
) -> Result<Vec<Segment>, Option<usize>> {
    let seed: u64 = rng.random();
    let first_failure = AtomicUsize::new(usize::MAX);
    let next = AtomicUsize::new(0);
    let one = |i: usize, local: &LocalPlanner, scratch: &mut Scratch| -> Option<Vec<Segment>> {
        match &steps[i] {
            Step::Gsn(a, b, _) => {
                let mut step_rng = ChaCha8Rng::seed_from_u64(seed);
                step_rng.set_stream(i as u64);
                decompose(local, scratch, a, b, &mut step_rng)
            }
            Step::Motion(s) => Some(s.clone()),
        }
    };
    // Workers take steps in order; a step after a known failure is skipped, so the first
    // failure is always found and reported.
    let (world, resolution) = (roadmap.world, roadmap.local.resolution);
    let work = || {
        let local = LocalPlanner::new(world, resolution, Some(deadline));
        let mut scratch = Scratch::default();
        let mut done = Vec::new();
        loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            if i >= steps.len() || i > first_failure.load(Ordering::Relaxed) {
                return done;
            }
            let result = one(i, &local, &mut scratch);
            if result.is_none() {
                first_failure.fetch_min(i, Ordering::Relaxed);
            }
            done.push((i, result));
        }
    };
    let threads = roadmap.threads.clamp(1, steps.len().max(1));
    let mut results: Vec<(usize, Option<Vec<Segment>>)> = if threads == 1 {
        work()
    } else {
        std::thread::scope(|s| {
            let handles: Vec<_> = (0..threads).map(|_| s.spawn(work)).collect();
            handles.into_iter().flat_map(|h| h.join().unwrap_or_default()).collect()
        })
    };
    results.sort_by_key(|(i, _)| *i);
    let mut segments = Vec::new();
    for (i, result) in results {
        match result {
            Some(s) => segments.extend(s),
            None => {
                return Err(match &steps[i] {
                    Step::Gsn(_, _, edge) => *edge,
                    Step::Motion(_) => None,
                })
            }
        }
    }
    Ok(segments)
}

/// A step of the solution before decomposition: a GS_n path (with its graph edge, `None`
/// for a smoothing shortcut) or an already decomposed motion.
pub(crate) enum Step {
    Gsn(Configuration, Configuration, Option<usize>),
    Motion(Vec<Segment>),
}

/// The graph path as steps from start to goal.
fn node_steps(roadmap: &Roadmap, edges: &[usize]) -> Vec<Step> {
    node_steps_from(roadmap, 0, edges)
}

/// The graph path `edges` from node `from` as steps.
pub(crate) fn node_steps_from(roadmap: &Roadmap, from: usize, edges: &[usize]) -> Vec<Step> {
    let mut at = from;
    let mut steps = Vec::new();
    for &e in edges {
        let (a, b, _, edge) = roadmap.graph.edge(e);
        let next = if a == at { b } else { a };
        match edge {
            Edge::Gsn => steps.push(Step::Gsn(roadmap.nodes[at].clone(), roadmap.nodes[next].clone(), Some(e))),
            Edge::Manipulation(segments) => {
                let forward = at < next;
                steps.push(Step::Motion(if forward { segments.clone() } else { reverse_segments(segments.clone()) }));
            }
        }
        at = next;
    }
    steps
}

/// Random shortcuts inside each run of consecutive GS_n steps (3.2.5, first step). Steps
/// kept from the graph keep their edge; shortcuts have none.
pub(crate) fn smooth_gsn(
    roadmap: &Roadmap,
    steps: Vec<Step>,
    rng: &mut ChaCha8Rng,
    scratch: &mut Scratch,
) -> Vec<Step> {
    let mut out = Vec::new();
    // A run: its nodes and, between nodes k and k+1, the graph edge if it is one.
    let mut run: Vec<Configuration> = Vec::new();
    let mut run_edges: Vec<Option<usize>> = Vec::new();
    let flush = |run: &mut Vec<Configuration>,
                 run_edges: &mut Vec<Option<usize>>,
                 out: &mut Vec<Step>,
                 rng: &mut ChaCha8Rng,
                 scratch: &mut Scratch| {
        if run.len() >= 2 {
            shortcut_nodes(roadmap, run, run_edges, rng, scratch);
            for (w, e) in run.windows(2).zip(run_edges.iter()) {
                out.push(Step::Gsn(w[0].clone(), w[1].clone(), *e));
            }
        }
        run.clear();
        run_edges.clear();
    };
    for step in steps {
        match step {
            Step::Gsn(a, b, e) => {
                if run.is_empty() {
                    run.push(a);
                }
                run.push(b);
                run_edges.push(e);
            }
            Step::Motion(s) => {
                flush(&mut run, &mut run_edges, &mut out, rng, scratch);
                out.push(Step::Motion(s));
            }
        }
    }
    flush(&mut run, &mut run_edges, &mut out, rng, scratch);
    out
}

fn shortcut_nodes(
    roadmap: &Roadmap,
    run: &mut Vec<Configuration>,
    edges: &mut Vec<Option<usize>>,
    rng: &mut ChaCha8Rng,
    scratch: &mut Scratch,
) {
    shortcut_with(&mut GsnRun { roadmap, scratch, edges }, run, GSN_SHORTCUTS, rng);
}

/// A run of GS_n nodes as a shortcut problem: object poses measured by the pose metric,
/// joined by GS_n paths at the graph's resolution; a shortcut replaces the graph edges it
/// skips by none.
struct GsnRun<'a, 'w> {
    roadmap: &'a Roadmap<'w>,
    scratch: &'a mut Scratch,
    edges: &'a mut Vec<Option<usize>>,
}

impl Shortcuts<Configuration> for GsnRun<'_, '_> {
    fn distance(&self, a: &Configuration, b: &Configuration) -> Real {
        self.roadmap.world.metric.distance(&a.object_pose, &b.object_pose)
    }

    fn joins(&mut self, a: &Configuration, b: &Configuration) -> bool {
        gsn_path_is_valid(self.roadmap.world, self.scratch, a, b, &self.roadmap.graph_resolution)
    }

    fn taken(&mut self, i: usize, j: usize) {
        self.edges.splice(i..j, [None]);
    }
}

/// Joins consecutive transfer segments (same grasp, the object moving on).
pub(crate) fn merge_transfers(segments: Vec<Segment>) -> Vec<Segment> {
    let mut out: Vec<Segment> = Vec::new();
    for s in segments {
        if s.kind == SegmentKind::Transfer && !object_moves(&s) {
            continue;
        }
        if let Some(last) = out.last_mut() {
            // A transfer bringing the object back where the previous one took it from stays
            // apart: joined, the object would not move from the start to the end of it.
            let returns = match (last.configurations.first(), s.configurations.last()) {
                (Some(a), Some(b)) => !poses_differ(&a.object_pose, &b.object_pose),
                _ => false,
            };
            if last.kind == SegmentKind::Transfer && s.kind == SegmentKind::Transfer && !returns {
                last.configurations.extend(s.configurations.into_iter().skip(1));
                continue;
            }
        }
        out.push(s);
    }
    out
}

/// Below this (m, rad), a transfer's object motion is rounding noise: the transfer is dropped
/// (the trajectory format calls a transfer whose object does not move a violation).
const STILL_OBJECT: Real = 1e-7;

/// Whether the object moves during a segment (a transfer that does not is dropped).
fn object_moves(s: &Segment) -> bool {
    let (Some(a), Some(b)) = (s.configurations.first(), s.configurations.last()) else { return false };
    poses_differ(&a.object_pose, &b.object_pose)
}

/// Whether two object poses differ by more than [`STILL_OBJECT`].
fn poses_differ(a: &Isometry3, b: &Isometry3) -> bool {
    (a.translation.vector - b.translation.vector).norm() > STILL_OBJECT
        || a.rotation.angle_to(&b.rotation) > STILL_OBJECT
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::manipulation::local::regrasp::can_lift;

    #[test]
    fn an_auto_endpoint_grasp_lets_every_finger_lift() {
        let scene = Scene::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/sphere.toml"))
            .expect("bundled scene");
        let world = PlanningWorld::new(&scene);
        let mut scratch = Scratch::default();
        let res = Resolution::default();
        // Seed 75's goal stream first draws a valid grasp whose third finger cannot back off.
        let mut rng = ChaCha8Rng::seed_from_u64(75);
        rng.set_stream(GOAL_STREAM);
        let mut generator = GraspGenerator::new(&world);
        let first = (0..ENDPOINT_ATTEMPTS)
            .find_map(|_| generator.attempt_at(&scene.goal.object_pose, &mut rng, &mut scratch))
            .expect("a valid grasp");
        assert!(!can_lift(&world, &mut scratch, &first, 2, &res));
        let goal = endpoint_configuration(&world, &scene.goal, &mut generator, &mut scratch, 75, 2)
            .expect("an endpoint grasp");
        assert_ne!(goal, first);
        assert!(world.check(&goal, &mut scratch).is_ok());
        assert!((0..world.finger_count()).all(|f| can_lift(&world, &mut scratch, &goal, f, &res)));
    }
}
