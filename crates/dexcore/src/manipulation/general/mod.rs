//! The general method of thesis 3.4 (Algorithm 6), for hands with more fingers than a grasp
//! needs: for grasps of k of the hand's n fingers, one manipulation graph per set of k
//! fingers (GS_k^i, 3.4.3), each grown by the GS_n machinery in the world of its set
//! ([`sets`]); the components of one graph merged through GS_{k-1} (the graph's own
//! Algorithm 4) or through GS_{k+1} (a resting finger lands, [`connect`]), and the graphs
//! of different sets joined through either; beta chooses between growing one set's graph
//! (then alpha between exploring and merging it) and joining two sets' graphs.
//!
//! A solution runs through the graphs of one or more sets, joined by connections. Each
//! stretch inside a set's graph is decomposed there (Algorithm 5, the finger gaits) and
//! mapped to the whole hand; the connections are planned for the whole hand already.

pub mod connect;
pub mod sets;

use std::collections::{BTreeMap, VecDeque};
use std::sync::atomic::Ordering;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::Configuration;
use crate::manipulation::graph::roadmap::{reverse_segments, GrowLimits, Roadmap};
use crate::manipulation::local::local_planner::{LocalPlanner, Route};
use crate::manipulation::sampling::grasp_generation::GraspGenerator;
use crate::manipulation::solution::{Segment, Solution, SolveStats, SolveStatus};
use crate::manipulation::solve::{
    count_segments, deadline_after, decompose_steps, endpoint_fingers_can_lift, guide_generator, merge_transfers,
    node_steps_from, smooth_gsn, SolveOptions,
};
use crate::manipulation::PlanningWorld;
use crate::math::Real;
use crate::path::{Resolution, Scratch};
use crate::scene::{AlphaSchedule, EndpointContacts, Guide, LiftRule, Method, Scene};

use self::connect::route_for;
use self::sets::{finger_sets, resting_postures, FingerSet};

/// Grasp attempts per set and endpoint in one round of the endpoint search.
pub const ENDPOINT_ROUND: usize = 2000;
/// Rounds of the endpoint search after the first set found its grasp.
pub const EXTRA_ENDPOINT_ROUNDS: usize = 1;
/// Share of the time limit the object paths of all sets may take.
const OBJECT_PATH_SHARE: Real = 0.2;
/// First stream of the per-set endpoint searches (two per set: start, goal).
const SET_ENDPOINT_STREAM: u64 = 16;

/// Statistics of the general method.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct GeneralStats {
    /// Fingers per grasp (k).
    pub grasp_fingers: usize,
    /// The beta of the solve: the scene's, or the solve's override.
    pub beta: Real,
    /// Finger sets with a graph (of the C(n, k)).
    pub sets: usize,
    /// Connections planned between graphs, or between components of one graph through one
    /// finger more.
    pub connections: usize,
    /// Connection attempts through one finger more first, and through one fewer first.
    pub attempts_more_fingers: usize,
    /// See `attempts_more_fingers`.
    pub attempts_fewer_fingers: usize,
    /// Distinct finger sets the solution holds the object with.
    pub sets_used: usize,
}

/// A connection: whole-hand segments from node `from.1` of set `from.0`'s graph to node
/// `to.1` of set `to.0`'s.
struct Connection {
    from: (usize, usize),
    to: (usize, usize),
    segments: Vec<Segment>,
}

/// One set's graph and sampler.
struct SetGraph<'w> {
    set: usize,
    roadmap: Roadmap<'w>,
    generator: GraspGenerator<'w>,
}

/// Solves a scene by the general method in the whole hand's world.
#[must_use]
#[allow(clippy::too_many_lines)]
pub fn solve_general(world: &PlanningWorld, scene: &Scene, options: &SolveOptions) -> Solution {
    let started = Instant::now();
    let n = world.finger_count();
    let k = scene.planner.grasp_size(n);
    let seed = options.seed.unwrap_or(scene.planner.seed);
    let deadline = deadline_after(started, options.time_limit.unwrap_or(scene.planner.time_limit));
    let alpha = options.alpha.map_or(scene.planner.alpha, AlphaSchedule::Fixed);
    let beta = options.beta.unwrap_or(scene.planner.beta);
    let node_limit = options.node_limit.unwrap_or(scene.planner.node_limit);
    let limits = GrowLimits { node_limit, deadline, interrupt: options.interrupt.as_deref() };
    let mut stats = SolveStats::default();
    let finish = |status, segments: Vec<Segment>, mut stats: SolveStats| {
        stats.time_s.total = started.elapsed().as_secs_f64();
        Solution { status, segments, stats }
    };
    if !(3..n).contains(&k) {
        let why = format!("the general method needs grasps of 3 to {} of the hand's {n} fingers, not {k}", n - 1);
        return finish(SolveStatus::InvalidStart(why), Vec::new(), stats);
    }
    if [&scene.start, &scene.goal].iter().any(|e| matches!(e.contacts, EndpointContacts::Explicit(_))) {
        let why = "the general method samples its endpoint grasps: give `contacts = \"auto\"`".to_string();
        return finish(SolveStatus::InvalidStart(why), Vec::new(), stats);
    }
    let (hand, sets) = finger_sets_of(scene);
    let mut scratch = Scratch::default();

    // Endpoints: each set searches its own grasp at each end, from its own streams; the
    // solve starts (ends) with the first set, in order, that finds one.
    let t = Instant::now();
    let mut generators: Vec<GraspGenerator> = sets.iter().map(|s| GraspGenerator::new(&s.world)).collect();
    let stop = || options.interrupt.as_deref().is_some_and(|f| f.load(Ordering::Relaxed));
    let mut search_end = |end: usize| {
        let pose = if end == 0 { scene.start.object_pose } else { scene.goal.object_pose };
        endpoint_grasps(&sets, &mut generators, &pose, seed, end, deadline, &stop, &mut scratch)
    };
    let ends = search_end(0).and_then(|s| Some((s, search_end(1)?)));
    stats.time_s.explore = t.elapsed().as_secs_f64();
    let Some((starts, goals)) = ends else {
        stats.generation = sum_generation(&generators);
        stats.endpoint_search = Some("no set of fingers found an endpoint grasp within the time limit".to_string());
        let status = if stop() { SolveStatus::Interrupted } else { SolveStatus::NoSolutionWithinLimits };
        return finish(status, Vec::new(), stats);
    };
    let first = |v: &[Option<Configuration>]| v.iter().position(Option::is_some);
    let (Some(start_set), Some(goal_set)) = (first(&starts), first(&goals)) else {
        unreachable!("the search ends only once a set found its grasp")
    };

    // Each set's object path, and its graph between its own endpoint grasps (or, where it
    // has none at an end, a grasp of its own along its path).
    if scene.planner.guide == Guide::ObjectPath {
        let t = Instant::now();
        let share = deadline_after(started, options.time_limit.unwrap_or(scene.planner.time_limit) * OBJECT_PATH_SHARE);
        for (s, g) in generators.iter_mut().enumerate() {
            let path_stats = guide_generator(
                &sets[s].world,
                g,
                &scene.start.object_pose,
                &scene.goal.object_pose,
                seed,
                share.min(deadline),
            );
            stats.object_path.iterations += path_stats.iterations;
            stats.object_path.status.clone_from(&path_stats.status);
        }
        stats.time_s.object_path = t.elapsed().as_secs_f64();
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut graphs: Vec<SetGraph> = Vec::new();
    for (s, mut generator) in generators.into_iter().enumerate() {
        let anchor = |end: usize, generator: &mut GraspGenerator, rng: &mut ChaCha8Rng, scratch: &mut Scratch| {
            let known = if end == 0 { &starts[s] } else { &goals[s] };
            known.clone().or_else(|| anchor_grasp(generator, end, rng, scratch))
        };
        let (Some(a), Some(b)) =
            (anchor(0, &mut generator, &mut rng, &mut scratch), anchor(1, &mut generator, &mut rng, &mut scratch))
        else {
            continue;
        };
        let local = LocalPlanner::new(&sets[s].world, Resolution::default(), Some(deadline));
        let mut roadmap = Roadmap::new(&sets[s].world, local, Method::Gsn, 1, a, b);
        if let Some(path) = generator.guide() {
            roadmap.start_guidance(path, &mut rng, &mut scratch);
        }
        graphs.push(SetGraph { set: s, roadmap, generator });
    }
    let graph_of = |set: usize, graphs: &[SetGraph]| graphs.iter().position(|g| g.set == set);
    let (Some(start_graph), Some(goal_graph)) = (graph_of(start_set, &graphs), graph_of(goal_set, &graphs)) else {
        return finish(SolveStatus::NoSolutionWithinLimits, Vec::new(), stats);
    };
    let local = LocalPlanner::new(&hand, Resolution::default(), Some(deadline));
    let mut general = GeneralStats { grasp_fingers: k, beta, sets: graphs.len(), ..GeneralStats::default() };
    let mut connections: Vec<Connection> = Vec::new();

    // The other sets' own endpoint grasps joined to the solve's, at the endpoint pose.
    for (end, key_graph) in [(0, start_graph), (1, goal_graph)] {
        for g in 0..graphs.len() {
            let own = if end == 0 { &starts[graphs[g].set] } else { &goals[graphs[g].set] };
            if g != key_graph && own.is_some() {
                let (a, b) = ((key_graph, end), (g, end));
                try_connect(&sets, &graphs, &local, &mut scratch, a, b, &mut general, &mut connections, &mut rng);
            }
        }
    }

    let mut smoothing = true;
    // The joins the last search found no chain for; the search runs again only once they change.
    let mut searched: Option<Joins> = None;
    let segments = loop {
        if let Some(chain) = new_chain(&graphs, &connections, (start_graph, 0), (goal_graph, 1), &mut searched) {
            let t = Instant::now();
            let outcome = decompose_chain(
                &sets,
                &mut graphs,
                &connections,
                &chain,
                (start_graph, 0),
                (goal_graph, 1),
                smoothing,
                &mut rng,
                &mut scratch,
                deadline,
            );
            stats.time_s.decompose += t.elapsed().as_secs_f64();
            match outcome {
                Ok(segments) => break segments,
                Err(Some((g, edge))) => graphs[g].roadmap.drop_edge(edge),
                Err(None) => smoothing = false,
            }
            stats.decomposition_failures += 1;
            // A dropped edge can split a component, and a search without smoothing takes the
            // same chain again: either way the chain is searched anew.
            searched = None;
            continue;
        }
        let generated: usize = graphs.iter().map(|g| g.roadmap.nodes_generated).sum();
        if limits.reached(generated) {
            record_stats(&mut stats, &graphs, general);
            let status =
                if limits.interrupted() { SolveStatus::Interrupted } else { SolveStatus::NoSolutionWithinLimits };
            return finish(status, Vec::new(), stats);
        }
        let t = Instant::now();
        if rng.random::<Real>() < beta {
            // Grow one set's graph (Algorithm 6, lines 11-17).
            let g = rng.random_range(0..graphs.len());
            let merges = graphs[g].roadmap.merge_attempts;
            if rng.random::<Real>() < alpha.value(merges) {
                let SetGraph { roadmap, generator, .. } = &mut graphs[g];
                roadmap.explore(generator, &mut rng, &mut scratch);
                roadmap.explore_time += t.elapsed().as_secs_f64();
            } else {
                connect_components(
                    &sets,
                    &mut graphs,
                    g,
                    &local,
                    &mut scratch,
                    &mut general,
                    &mut connections,
                    &mut rng,
                );
                graphs[g].roadmap.merge_time += t.elapsed().as_secs_f64();
            }
        } else {
            // Join the graphs of two sets (line 19).
            connect_graphs(&sets, &graphs, &local, &mut scratch, &mut general, &mut connections, &mut rng);
            stats.time_s.merge += t.elapsed().as_secs_f64();
        }
    };
    record_stats(&mut stats, &graphs, general);
    let segments = merge_transfers(segments);
    let mut used: Vec<Vec<bool>> =
        segments.iter().flat_map(|s| s.configurations.iter().map(Configuration::holding)).collect();
    used.dedup();
    let mut distinct_sets: Vec<Vec<bool>> =
        used.into_iter().filter(|h| h.iter().filter(|x| **x).count() == k).collect();
    distinct_sets.sort();
    distinct_sets.dedup();
    if let Some(g) = stats.general.as_mut() {
        g.sets_used = distinct_sets.len();
    }
    count_segments(&mut stats, world, &segments);
    finish(SolveStatus::Solved, segments, stats)
}

/// Checks that a beta may be given for `scene` planned by `method`: beta weighs Algorithm
/// 6's two moves (grow one set's graph, join two sets' graphs), which only the general method
/// makes, so a beta for another method would change nothing and is refused rather than
/// ignored. The reason is the one every front end prints after the option's name (`--beta`,
/// `beta`).
///
/// # Errors
/// The reason, naming the scene and its method, e.g. `applies only to the general method
/// (thesis 3.4, Algorithm 6); scene sphere is planned by the gsn method`.
pub fn check_beta_applies(scene: &Scene, method: Method) -> Result<(), String> {
    if method == Method::General {
        return Ok(());
    }
    Err(format!(
        "applies only to the general method (thesis 3.4, Algorithm 6); scene {} is planned by the {} method",
        scene.name,
        method.name()
    ))
}

/// Each set's `auto` grasp at `pose` (end 0: start, 1: goal), each from its own stream, in
/// rounds of [`ENDPOINT_ROUND`] attempts per set until some set has found one, then
/// [`EXTRA_ENDPOINT_ROUNDS`] more; `None` when the deadline or `stop` ends the search first.
/// The rounds are counted in attempts, so the grasps found are the same on every machine.
#[allow(clippy::too_many_arguments)]
pub fn endpoint_grasps(
    sets: &[FingerSet],
    generators: &mut [GraspGenerator],
    pose: &crate::math::Isometry3,
    seed: u64,
    end: usize,
    deadline: Instant,
    stop: &dyn Fn() -> bool,
    scratch: &mut Scratch,
) -> Option<Vec<Option<Configuration>>> {
    let mut rngs: Vec<ChaCha8Rng> = (0..sets.len())
        .map(|s| {
            let mut r = ChaCha8Rng::seed_from_u64(seed);
            r.set_stream(SET_ENDPOINT_STREAM + 2 * s as u64 + end as u64);
            r
        })
        .collect();
    let mut found: Vec<Option<Configuration>> = vec![None; sets.len()];
    let mut rounds_left: Option<usize> = None;
    while rounds_left != Some(0) {
        if Instant::now() >= deadline || stop() {
            return None;
        }
        for (s, set) in sets.iter().enumerate() {
            if found[s].is_some() || set.world.checker.check_object(pose).is_some() {
                continue;
            }
            for _ in 0..ENDPOINT_ROUND {
                if let Some(c) = generators[s].attempt_at(pose, &mut rngs[s], scratch) {
                    if endpoint_fingers_can_lift(&set.world, scratch, &c) {
                        found[s] = Some(c);
                        break;
                    }
                }
            }
        }
        rounds_left = match rounds_left {
            Some(r) => Some(r - 1),
            None if found.iter().any(Option::is_some) => Some(EXTRA_ENDPOINT_ROUNDS),
            None => None,
        };
    }
    Some(found)
}

/// The finger sets of a scene solved by the general method, with the whole hand's world
/// for connections (the `some_finger` lift rule: a grasp by one finger more on the way is
/// left by the finger that joined it).
#[must_use]
pub fn finger_sets_of(scene: &Scene) -> (PlanningWorld, Vec<FingerSet>) {
    let mut hand_scene = scene.clone();
    hand_scene.planner.lift_rule = LiftRule::SomeFinger;
    hand_scene.planner.method = Some(Method::General);
    let hand = PlanningWorld::new(&hand_scene);
    let n = hand.finger_count();
    let rest = resting_postures(&hand, scene);
    let k = scene.planner.grasp_size(n);
    let sets = finger_sets(n, k).into_iter().map(|f| FingerSet::new(scene, &hand, f, &rest)).collect();
    (hand, sets)
}

/// A grasp of a set that has none at an endpoint: the first found along its object path
/// from that end (or anywhere, without a path).
fn anchor_grasp(
    generator: &mut GraspGenerator,
    end: usize,
    rng: &mut ChaCha8Rng,
    scratch: &mut Scratch,
) -> Option<Configuration> {
    const STEPS: usize = 8;
    let Some(path) = generator.guide().cloned() else {
        return generator.generate(rng, scratch, ENDPOINT_ROUND).map(|s| s.config);
    };
    (1..STEPS).find_map(|i| {
        let along = i as Real / STEPS as Real;
        let t = if end == 0 { along } else { 1.0 - along } * path.length();
        let pose = path.at(t);
        (0..ENDPOINT_ROUND / STEPS).find_map(|_| generator.attempt_at(&pose, rng, scratch))
    })
}

/// A component of one set's graph: (graph, component).
type Key = (usize, usize);

/// The component key of node `node` of graph `g`.
fn key(graphs: &[SetGraph], (g, node): (usize, usize)) -> Key {
    (g, graphs[g].roadmap.graph.component(node))
}

/// What [`meta_path`]'s answer depends on: the connections planned, and for each set's
/// graph how many joins its components took (nodes less components). A node added on its
/// own leaves the count alone; one added into a component, or an edge that merges two,
/// raises it. Only a dropped edge lowers it, so the loop searches anew after one.
#[derive(PartialEq)]
struct Joins {
    connections: usize,
    per_graph: Vec<usize>,
}

/// The [`Joins`] of the graphs and connections as they stand.
fn joins(graphs: &[SetGraph], connections: &[Connection]) -> Joins {
    let per_graph = graphs.iter().map(|g| g.roadmap.graph.node_count() - g.roadmap.graph.component_count()).collect();
    Joins { connections: connections.len(), per_graph }
}

/// [`meta_path`]'s chain, searched only when the joins differ from `searched`, those the
/// last search found no chain for: unchanged joins give the same answer, none.
fn new_chain(
    graphs: &[SetGraph],
    connections: &[Connection],
    start: (usize, usize),
    goal: (usize, usize),
    searched: &mut Option<Joins>,
) -> Option<Vec<(usize, bool)>> {
    let now = joins(graphs, connections);
    if searched.as_ref() == Some(&now) {
        return None;
    }
    *searched = Some(now);
    meta_path(graphs, connections, start, goal)
}

/// The connections that join the start's component to the goal's, in order, each with
/// whether it is taken backwards; `None` while they are not joined.
fn meta_path(
    graphs: &[SetGraph],
    connections: &[Connection],
    start: (usize, usize),
    goal: (usize, usize),
) -> Option<Vec<(usize, bool)>> {
    let (from, to) = (key(graphs, start), key(graphs, goal));
    // For each component key reached: the connection taken to it, backwards or not, and from where.
    let mut came: BTreeMap<Key, Option<(usize, bool, Key)>> = BTreeMap::new();
    came.insert(from, None);
    let mut queue = VecDeque::from([from]);
    while let Some(at) = queue.pop_front() {
        if at == to {
            let mut chain = Vec::new();
            let mut here = at;
            while let Some(Some((c, backwards, prev))) = came.get(&here) {
                chain.push((*c, *backwards));
                here = *prev;
            }
            chain.reverse();
            return Some(chain);
        }
        for (c, conn) in connections.iter().enumerate() {
            let (a, b) = (key(graphs, conn.from), key(graphs, conn.to));
            for (x, y, backwards) in [(a, b, false), (b, a, true)] {
                if x == at && !came.contains_key(&y) {
                    came.insert(y, Some((c, backwards, at)));
                    queue.push_back(y);
                }
            }
        }
    }
    None
}

/// The whole-hand segments of a chain of connections: inside each graph the shortest path
/// between where the chain enters and leaves it, decomposed there; on failure the graph and
/// edge that failed (`None` for a smoothing shortcut).
#[allow(clippy::too_many_arguments)]
fn decompose_chain(
    sets: &[FingerSet],
    graphs: &mut [SetGraph],
    connections: &[Connection],
    chain: &[(usize, bool)],
    start: (usize, usize),
    goal: (usize, usize),
    smoothing: bool,
    rng: &mut ChaCha8Rng,
    scratch: &mut Scratch,
    deadline: Instant,
) -> Result<Vec<Segment>, Option<(usize, usize)>> {
    let mut segments = Vec::new();
    let mut at = start;
    let mut stretch = |from: (usize, usize), to: (usize, usize), segments: &mut Vec<Segment>, rng: &mut ChaCha8Rng| {
        let g = from.0;
        let roadmap = &graphs[g].roadmap;
        let Some(edges) = roadmap.graph.shortest_path(from.1, to.1) else { return Err(None) };
        let mut steps = node_steps_from(roadmap, from.1, &edges);
        if smoothing {
            steps = smooth_gsn(roadmap, steps, rng, scratch);
        }
        let decomposed = decompose_steps(roadmap, steps, rng, deadline).map_err(|e| e.map(|edge| (g, edge)))?;
        segments.extend(sets[graphs[g].set].segments_to_hand(decomposed));
        Ok(())
    };
    for &(c, backwards) in chain {
        let conn = &connections[c];
        let (enter, leave) = if backwards { (conn.to, conn.from) } else { (conn.from, conn.to) };
        stretch(at, enter, &mut segments, rng)?;
        segments.extend(if backwards { reverse_segments(conn.segments.clone()) } else { conn.segments.clone() });
        at = leave;
    }
    stretch(at, goal, &mut segments, rng)?;
    Ok(segments)
}

/// Tries one connection between node `a` and node `b` (graph, node) for the whole hand,
/// by the route their grasps' stability favours; records it when planned.
#[allow(clippy::too_many_arguments)]
fn try_connect(
    sets: &[FingerSet],
    graphs: &[SetGraph],
    local: &LocalPlanner,
    scratch: &mut Scratch,
    a: (usize, usize),
    b: (usize, usize),
    general: &mut GeneralStats,
    connections: &mut Vec<Connection>,
    rng: &mut ChaCha8Rng,
) -> bool {
    let (set_a, set_b) = (&sets[graphs[a.0].set], &sets[graphs[b.0].set]);
    let qa = set_a.to_hand(&graphs[a.0].roadmap.nodes[a.1]);
    let qb = set_b.to_hand(&graphs[b.0].roadmap.nodes[b.1]);
    let route = route_for(local.world, scratch, &qa, &qb);
    match route {
        Route::MoreFingers => general.attempts_more_fingers += 1,
        Route::FewerFingers => general.attempts_fewer_fingers += 1,
    }
    // Within one set, the finger that joins is one that rests.
    let extra = (0..qa.contacts.len()).find(|&f| qa.contacts[f].is_none() && qb.contacts[f].is_none());
    let Some(segments) = connect::connect(local, scratch, &qa, &qb, route, extra, rng) else { return false };
    general.connections += 1;
    connections.push(Connection { from: a, to: b, segments });
    true
}

/// Algorithm 6's `connecter_composantes_GS_k^j`: two components of graph `g`, joined
/// through one finger fewer (the graph's own merge, Algorithm 4) or, when either grasp is
/// near instability, one finger more.
#[allow(clippy::too_many_arguments)]
fn connect_components(
    sets: &[FingerSet],
    graphs: &mut [SetGraph],
    g: usize,
    local: &LocalPlanner,
    scratch: &mut Scratch,
    general: &mut GeneralStats,
    connections: &mut Vec<Connection>,
    rng: &mut ChaCha8Rng,
) {
    graphs[g].roadmap.merge_attempts += 1;
    let Some((q1, q2)) = graphs[g].roadmap.merge_candidates(rng) else { return };
    let set = &sets[graphs[g].set];
    let (a, b) = (set.to_hand(&graphs[g].roadmap.nodes[q1]), set.to_hand(&graphs[g].roadmap.nodes[q2]));
    if route_for(local.world, scratch, &a, &b) == Route::MoreFingers {
        graphs[g].roadmap.mark_tried(q1, q2);
        try_connect(sets, graphs, local, scratch, (g, q1), (g, q2), general, connections, rng);
    } else {
        let SetGraph { roadmap, generator, .. } = &mut graphs[g];
        roadmap.merge_nodes(q1, q2, generator, rng, scratch);
    }
}

/// Algorithm 6's `fusionner_graphes_GS_k^i`: a random node of one set's graph and the
/// closest node (object pose) of another set's, among those not already joined to it.
#[allow(clippy::too_many_arguments)]
fn connect_graphs(
    sets: &[FingerSet],
    graphs: &[SetGraph],
    local: &LocalPlanner,
    scratch: &mut Scratch,
    general: &mut GeneralStats,
    connections: &mut Vec<Connection>,
    rng: &mut ChaCha8Rng,
) {
    if graphs.len() < 2 {
        return;
    }
    let ga = rng.random_range(0..graphs.len());
    let gb = (ga + 1 + rng.random_range(0..graphs.len() - 1)) % graphs.len();
    let ra = &graphs[ga].roadmap;
    let u = rng.random_range(0..ra.nodes.len());
    let joined = component_keys(graphs, connections, (ga, u));
    let rb = &graphs[gb].roadmap;
    let metric = &local.world.metric;
    let best = (0..rb.nodes.len())
        .filter(|&v| !joined.contains(&key(graphs, (gb, v))))
        .map(|v| (metric.distance(&ra.nodes[u].object_pose, &rb.nodes[v].object_pose), v))
        .min_by(|x, y| x.0.total_cmp(&y.0));
    if let Some((_, v)) = best {
        try_connect(sets, graphs, local, scratch, (ga, u), (gb, v), general, connections, rng);
    }
}

/// Every component key joined to that of `node` through connections.
fn component_keys(graphs: &[SetGraph], connections: &[Connection], node: (usize, usize)) -> Vec<(usize, usize)> {
    let mut seen = vec![key(graphs, node)];
    let mut i = 0;
    while i < seen.len() {
        let at = seen[i];
        for c in connections {
            let (a, b) = (key(graphs, c.from), key(graphs, c.to));
            for (x, y) in [(a, b), (b, a)] {
                if x == at && !seen.contains(&y) {
                    seen.push(y);
                }
            }
        }
        i += 1;
    }
    seen
}

/// The grasp-generation statistics of several generators, added up.
fn sum_generation<'a, 'w: 'a>(
    generators: impl IntoIterator<Item = &'a GraspGenerator<'w>>,
) -> crate::manipulation::GenerationStats {
    let mut total = crate::manipulation::GenerationStats::default();
    for g in generators {
        total.add(&g.stats);
    }
    total
}

fn record_stats(stats: &mut SolveStats, graphs: &[SetGraph], general: GeneralStats) {
    stats.nodes_generated = graphs.iter().map(|g| g.roadmap.nodes_generated).sum();
    stats.graph_nodes = graphs.iter().map(|g| g.roadmap.nodes.len()).sum();
    stats.components = graphs.iter().map(|g| g.roadmap.graph.component_count()).sum();
    stats.merge_attempts = graphs.iter().map(|g| g.roadmap.merge_attempts).sum();
    stats.time_s.explore += graphs.iter().map(|g| g.roadmap.explore_time).sum::<Real>();
    stats.time_s.merge += graphs.iter().map(|g| g.roadmap.merge_time).sum::<Real>();
    stats.generation = sum_generation(graphs.iter().map(|g| &g.generator));
    stats.object_path.transfers = graphs.iter().map(|g| g.roadmap.guidance.transfers).sum();
    stats.object_path.replans = graphs.iter().map(|g| g.roadmap.guidance.replans).sum();
    stats.general = Some(general);
}
