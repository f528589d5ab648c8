//! The object planned alone, to guide GS_n sampling: beyond the thesis. In 4.2.5 (the light
//! bulb into its socket) the thesis remarks that computing the object's trajectory alone
//! would already need a motion planner; its GS_n sampling (3.2.2) draws object poses
//! uniformly, and in a narrow passage almost none fall inside it (about 1e-5 of them for the
//! bulb's bore), so the goal's component stays alone.
//!
//! Here the object is first planned as a free-flying body in SE(3) against the palm and the
//! obstacles (no fingers), with the generic bidirectional RRT ([`rrt_connect`], thesis
//! Algorithm 2) over [`FreeObject`]; the path is then shortened (`smooth`). The roadmap
//! draws part of its object poses along it and carries its nodes along it by transfers
//! ([`transfer_along`], used by [`crate::manipulation::graph::guided`]). The path is only a hint: every node and
//! edge is still a GS_n configuration or a path checked as elsewhere.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::config::random_rotation;
use crate::config::{interpolate_pose, Configuration, PoseMetric};
use crate::manipulation::sampling::pose_zone::PoseZone;
use crate::manipulation::PlanningWorld;
use crate::math::{Isometry3, Point3, Real};
use crate::path::motion::{pose_steps, sample_until_blocked};
use crate::path::{PathKind, Resolution, Scratch};
use crate::planner::rrt_connect::rrt_connect;
use crate::planner::shortcut::{path_length, shortcut};
use crate::planner::{bisection_order, Budget, MotionProblem, PlannerStatus};

/// RRT iterations of one object path (the bulb's take 30 to 330).
pub const OBJECT_PATH_ITERATIONS: usize = 2000;
/// RRT iterations of the first try, with every finger reaching deep ([`FreeObject`]); the
/// pencil's take 1 to 300. Past them the path is planned for collisions only.
pub const DEEP_REACH_ITERATIONS: usize = 500;
/// Share of the solve's time limit the first object path may take (it only ever aborts).
pub const OBJECT_PATH_TIME_SHARE: Real = 0.25;
/// Clearance (m) the object keeps from the palm and the obstacles along its path, more than
/// the planner's 1e-4 m: transfers along the path are checked at other samples than the path
/// was, and halfway between them, so a path grazing an edge at its own samples would block
/// them where it touches in between.
pub const OBJECT_PATH_CLEARANCE: Real = 2.5e-4;
/// Radius (pose metric) about the poses a new path must keep away from.
pub const AVOID_RADIUS: Real = 0.1;
/// Shortcut attempts per smoothing round. An RRT path wanders (one of the bulb's went
/// through a half turn and back): a short path keeps the object near where the hand holds it,
/// and its straight pieces let GS_n paths between guided poses follow it.
const SHORTCUTS_PER_ROUND: usize = 200;
/// Each smoothing round first cuts the path into this many pieces, so that shortcuts may
/// start and end anywhere along it, not only at the RRT's nodes.
const PIECES_PER_ROUND: Real = 64.0;
/// Most smoothing rounds.
const SMOOTHING_ROUNDS: usize = 8;
/// Relative shortening below which smoothing stops.
const SMOOTHING_GAIN: Real = 0.02;

/// The object alone, free-flying among the palm and the obstacles: positions in the pose
/// zone of grasp generation (where fingers can touch the object at all; a valid state stays
/// in it), every finger reaching the object deep inside its workspace as at the endpoints
/// ([`ReachMap`](crate::manipulation::sampling::reach::ReachMap)), rotations uniform, the
/// roadmap's pose metric (eq. 3.11), and transfer-like local paths (position linear,
/// SLERP) checked at `resolution`, returning the last valid state.
pub struct FreeObject<'a> {
    world: &'a PlanningWorld,
    zone: &'a PoseZone,
    resolution: Resolution,
    /// Poses within [`AVOID_RADIUS`] of these are invalid (where an earlier path stalled).
    avoid: &'a [Isometry3],
    /// Per finger, the surface samples it must reach
    /// ([`ReachMap::thresholds`](crate::manipulation::sampling::reach::ReachMap::thresholds)).
    reach: Vec<usize>,
    /// Per finger, the surface-sample leaf where its last reach test found its samples.
    first_leaf: Vec<usize>,
    /// The finger whose reach test failed last.
    suspect: Option<usize>,
}

impl<'a> FreeObject<'a> {
    /// The free object of `world`, positions in `zone`, away from the poses of `avoid`, as
    /// reachable as `start` and `goal`.
    #[must_use]
    pub fn new(
        world: &'a PlanningWorld,
        zone: &'a PoseZone,
        avoid: &'a [Isometry3],
        resolution: Resolution,
        start: &Isometry3,
        goal: &Isometry3,
    ) -> Self {
        let reach = world.reach_map().thresholds(world, start, goal);
        let first_leaf = vec![0; reach.len()];
        FreeObject { world, zone, resolution, avoid, reach, first_leaf, suspect: None }
    }

    /// Whether finger `f` reaches the object at `pose` as deep as asked (`reach[f]` samples).
    fn finger_reaches(&mut self, pose: &Isometry3, f: usize) -> bool {
        let m = self.reach[f];
        m == 0 || self.world.reach_map().reachable_samples_from(self.world, pose, f, m, &mut self.first_leaf[f]) >= m
    }

    /// [`MotionProblem::is_valid`], leaving out the reach test of finger `known` (already
    /// passed), and remembering the finger whose reach fails.
    fn valid_but(&mut self, s: &Isometry3, known: Option<usize>) -> bool {
        // Cheapest first: the reach test scans the surface samples.
        self.zone.contains(&s.translation.vector.into())
            && self.avoid.iter().all(|a| self.world.metric.distance(a, s) >= AVOID_RADIUS)
            && self.world.checker.check_object_with(s, OBJECT_PATH_CLEARANCE).is_none()
            && (0..self.reach.len()).all(|f| {
                let reaches = Some(f) == known || self.finger_reaches(s, f);
                if !reaches {
                    self.suspect = Some(f);
                }
                reaches
            })
    }
}

impl MotionProblem for FreeObject<'_> {
    type State = Isometry3;

    fn distance(&self, a: &Isometry3, b: &Isometry3) -> Real {
        self.world.metric.distance(a, b)
    }

    fn sample(&mut self, rng: &mut ChaCha8Rng) -> Isometry3 {
        // An empty zone makes the start invalid first, so this is never reached with it.
        let p = self.zone.sample_position(rng).unwrap_or_else(Point3::origin);
        Isometry3::from_parts(p.coords.into(), random_rotation(rng))
    }

    fn is_valid(&mut self, s: &Isometry3) -> bool {
        self.valid_but(s, None)
    }

    fn last_valid(&mut self, from: &Isometry3, to: &Isometry3) -> (Isometry3, bool) {
        let n = (pose_steps(self.world, from, to, &self.resolution).ceil() as usize).max(1);
        let mut last = *from;
        for i in 1..=n {
            let p = interpolate_pose(from, to, i as Real / n as Real);
            if !self.is_valid(&p) {
                return (last, false);
            }
            last = p;
        }
        (*to, true)
    }

    /// The same samples as [`Self::last_valid`], in bisection order but `to` last: the same
    /// answer (validity is a pure function of the pose), and a shortcut across an obstacle
    /// or out of reach fails at one of its first samples instead of after walking up to it.
    /// `to` is a waypoint of the path being shortened, valid but for rounding, and most
    /// shortcuts fail (about 93% of sphere_obstacle's): tested first, it was a wasted test
    /// in each.
    ///
    /// The answer is every test at every sample, in any order: the reach of the finger that
    /// failed last is first tested alone at every sample, as shortcuts mostly fail out of
    /// one finger's reach (on sphere_obstacle, 98% of the failed samples), and the rest of
    /// the tests only where it holds throughout.
    fn check_motion(&mut self, from: &Isometry3, to: &Isometry3) -> bool {
        let n = (pose_steps(self.world, from, to, &self.resolution).ceil() as usize).max(1);
        let order = bisection_order(n);
        let samples =
            || order[1..].iter().chain(&order[..1]).map(|&i| interpolate_pose(from, to, i as Real / n as Real));
        let known = self.suspect;
        if let Some(f) = known {
            if !samples().all(|p| self.finger_reaches(&p, f)) {
                return false;
            }
        }
        samples().all(|p| self.valid_but(&p, known))
    }
}

/// A collision-free path of the object alone, with its arc length under the pose metric.
#[derive(Clone, Debug)]
pub struct ObjectPath {
    poses: Vec<Isometry3>,
    /// Arc length from the first pose to each pose.
    cumulative: Vec<Real>,
}

impl ObjectPath {
    /// The path through `poses` (at least one), measured with `metric`.
    #[must_use]
    pub fn new(poses: Vec<Isometry3>, metric: &PoseMetric) -> Self {
        assert!(!poses.is_empty(), "an object path has at least one pose");
        let mut cumulative = vec![0.0];
        for w in poses.windows(2) {
            cumulative.push(cumulative.last().copied().unwrap_or(0.0) + metric.distance(&w[0], &w[1]));
        }
        ObjectPath { poses, cumulative }
    }

    /// The waypoints.
    #[must_use]
    pub fn poses(&self) -> &[Isometry3] {
        &self.poses
    }

    /// Total arc length.
    #[must_use]
    pub fn length(&self) -> Real {
        self.cumulative.last().copied().unwrap_or(0.0)
    }

    /// The pose at arc length `t` (clamped to the path), on the local path between waypoints.
    #[must_use]
    pub fn at(&self, t: Real) -> Isometry3 {
        if self.poses.len() == 1 {
            return self.poses[0];
        }
        let t = t.clamp(0.0, self.length());
        // The piece from waypoint i - 1 to i holds t.
        let i = self.cumulative.partition_point(|&c| c <= t).clamp(1, self.poses.len() - 1);
        let span = self.cumulative[i] - self.cumulative[i - 1];
        let s = if span > 0.0 { (t - self.cumulative[i - 1]) / span } else { 0.0 };
        interpolate_pose(&self.poses[i - 1], &self.poses[i], s)
    }

    /// The arc length of waypoint `k`.
    #[must_use]
    pub fn arc_of_waypoint(&self, k: usize) -> Real {
        self.cumulative[k]
    }

    /// The waypoint at arc length `t` exactly, if one is there.
    #[must_use]
    pub fn waypoint_at(&self, t: Real) -> Option<Isometry3> {
        let k = self.cumulative.partition_point(|&c| c < t);
        (self.cumulative.get(k) == Some(&t)).then(|| self.poses[k])
    }

    /// A pose drawn uniformly by arc length between `lo` and `hi` (clamped to the path),
    /// and its arc length.
    pub fn sample(&self, rng: &mut impl Rng, lo: Real, hi: Real) -> (Isometry3, Real) {
        let (lo, hi) = (lo.max(0.0), hi.min(self.length()));
        let t = lo + rng.random::<Real>() * (hi - lo).max(0.0);
        (self.at(t), t)
    }

    /// Poses every `spacing` along the path between arc lengths `from` and `to`, both
    /// included, leaving out those within `keep_clear` of the path's ends.
    #[must_use]
    pub fn stretch(
        &self,
        from: Real,
        to: Real,
        spacing: Real,
        keep_clear: Real,
        metric: &PoseMetric,
    ) -> Vec<Isometry3> {
        let (first, last) = (self.at(0.0), self.at(self.length()));
        let n = ((to - from).abs() / spacing).ceil().max(1.0) as usize;
        (0..=n)
            .map(|k| self.at(from + (to - from) * k as Real / n as Real))
            .filter(|p| metric.distance(p, &first) >= keep_clear && metric.distance(p, &last) >= keep_clear)
            .collect()
    }

    /// Arc lengths where a walk from `from` to `to` along the path changes piece (the
    /// waypoints strictly between them), then `to`.
    pub(crate) fn breakpoints(&self, from: Real, to: Real) -> Vec<Real> {
        let mut out: Vec<Real> = if from <= to {
            self.cumulative.iter().copied().filter(|&c| c > from && c < to).collect()
        } else {
            self.cumulative.iter().rev().copied().filter(|&c| c < from && c > to).collect()
        };
        out.push(to);
        out
    }
}

/// Transfers `q`, whose object is at arc length `from` on `path`, along the path toward arc
/// length `to`, as far as its grasp stays valid (a transfer path, 2.2.2, checked at `res`):
/// the configurations, `q` first, and the arc length reached.
#[must_use]
pub fn transfer_along(
    world: &PlanningWorld,
    scratch: &mut Scratch,
    path: &ObjectPath,
    q: &Configuration,
    from: Real,
    to: Real,
    res: &Resolution,
) -> (Vec<Configuration>, Real) {
    let mut out = vec![q.clone()];
    let mut at = from;
    for target_at in path.breakpoints(from, to) {
        let last = out.last().expect("out starts with q");
        let mut target = last.clone();
        target.object_pose = path.at(target_at);
        let (samples, fraction) = sample_until_blocked(world, scratch, last, &target, PathKind::Transfer, res);
        out.extend(samples.into_iter().skip(1));
        at += (target_at - at) * fraction;
        if fraction < 1.0 {
            break;
        }
    }
    (out, at)
}

/// Outcome of planning the object alone.
#[derive(Clone, Debug)]
pub struct ObjectPathResult {
    /// Why the planner stopped.
    pub status: PlannerStatus,
    /// The shortcut path when solved.
    pub path: Option<ObjectPath>,
    /// RRT iterations run.
    pub iterations: usize,
    /// Nodes in both RRT trees.
    pub nodes: usize,
}

/// Plans the object alone from `start` to `goal`, away from the poses of `avoid`: RRT-connect
/// within `budget`, then `smooth`.
#[must_use]
pub fn plan_object_path(
    world: &PlanningWorld,
    zone: &PoseZone,
    avoid: &[Isometry3],
    start: &Isometry3,
    goal: &Isometry3,
    budget: &Budget,
    rng: &mut ChaCha8Rng,
) -> ObjectPathResult {
    let mut problem = FreeObject::new(world, zone, avoid, Resolution::default(), start, goal);
    let deep = Budget { iterations: budget.iterations.min(DEEP_REACH_ITERATIONS), deadline: budget.deadline };
    let mut r = rrt_connect(&mut problem, start, goal, &deep, rng);
    if r.status != PlannerStatus::ExactSolution && problem.reach.iter().any(|&m| m > 0) {
        // No path keeps every finger reaching deep (the box rotated a quarter turn leaves a
        // finger only its workspace's edge): plan again asking only for collision freedom.
        problem.reach.iter_mut().for_each(|m| *m = 0);
        r = rrt_connect(&mut problem, start, goal, budget, rng);
    }
    let path = (r.status == PlannerStatus::ExactSolution)
        .then(|| ObjectPath::new(smooth(&mut problem, r.path, rng), &world.metric));
    ObjectPathResult { status: r.status, path, iterations: r.iterations, nodes: r.nodes }
}

/// Rounds of cutting the path into [`PIECES_PER_ROUND`] pieces and random shortcuts (1.4.3),
/// until one shortens it by less than [`SMOOTHING_GAIN`]: each round lets shortcuts start
/// and end inside the straight pieces the last one left.
fn smooth(problem: &mut FreeObject, mut poses: Vec<Isometry3>, rng: &mut ChaCha8Rng) -> Vec<Isometry3> {
    let metric = problem.world.metric;
    for _ in 0..SMOOTHING_ROUNDS {
        let before = path_length(problem, &poses);
        poses = densify(&poses, before / PIECES_PER_ROUND, &metric);
        shortcut(problem, &mut poses, SHORTCUTS_PER_ROUND, rng);
        if path_length(problem, &poses) > (1.0 - SMOOTHING_GAIN) * before {
            break;
        }
    }
    poses
}

/// `path` with each piece cut into equal parts no longer than `step` (on the local path, so
/// the path itself does not change).
fn densify(path: &[Isometry3], step: Real, metric: &PoseMetric) -> Vec<Isometry3> {
    let mut out = vec![path[0]];
    for w in path.windows(2) {
        let parts = if step > 0.0 { (metric.distance(&w[0], &w[1]) / step).ceil().max(1.0) as usize } else { 1 };
        out.extend((1..=parts).map(|k| interpolate_pose(&w[0], &w[1], k as Real / parts as Real)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::manipulation::GraspGenerator;
    use crate::math::{UnitQuaternion, Vector3};
    use crate::scene::Scene;
    use rand::SeedableRng;

    /// `object` from `start` to `goal` (TOML inline tables) among `obstacles` (TOML text).
    fn scene(object: &str, start: &str, goal: &str, obstacles: &str) -> Scene {
        let text = format!(
            "hand = \"thesis4\"\n[object]\nshape = {object}\n[contact]\nmu = 0.8\n\
             [start]\nobject_pose = {start}\ncontacts = \"auto\"\n[goal]\nobject_pose = {goal}\ncontacts = \"auto\"\n{obstacles}"
        );
        Scene::from_toml(&text, &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/test.toml"))
            .expect("test scene")
    }

    /// A round peg (radius 12 mm, 70 mm long) from beside the bulb task's socket, tilted, to
    /// 20 mm up its bore (radius 13.5 mm): 1.5 mm of clearance.
    fn peg_scene() -> Scene {
        scene(
            "{ type = \"cylinder\", radius = 0.012, half_height = 0.035 }",
            "{ position = [0.0, 0.0, 0.07], rpy = [0.6, 0.0, 0.0] }",
            "{ position = [0.0, 0.0, 0.111] }",
            "[[obstacle]]\nshape = { type = \"mesh\", file = \"meshes/socket.obj\" }\npose = { position = [0.0, 0.0, 0.126] }\n",
        )
    }

    fn plan(scene: &Scene, iterations: usize, seed: u64) -> ObjectPathResult {
        let world = PlanningWorld::new(scene);
        let zone = GraspGenerator::new(&world).zone().clone();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let budget = Budget { iterations, deadline: None };
        plan_object_path(&world, &zone, &[], &scene.start.object_pose, &scene.goal.object_pose, &budget, &mut rng)
    }

    #[test]
    fn a_peg_goes_up_a_narrow_bore_on_paths_free_when_checked_densely() {
        let scene = peg_scene();
        let world = PlanningWorld::new(&scene);
        let mut solved = 0;
        for seed in 0..6 {
            let r = plan(&scene, OBJECT_PATH_ITERATIONS, seed);
            let Some(path) = r.path else { continue };
            solved += 1;
            let poses = path.poses();
            assert!((poses[0].translation.vector - scene.start.object_pose.translation.vector).norm() < 1e-12);
            assert!(world.metric.distance(&poses[poses.len() - 1], &scene.goal.object_pose) < 1e-12);
            // Re-checked ten times finer than planned, at the planner's own margin.
            let fine = Resolution { position: 1e-4, rotation: 1e-3, joint: 1e-3 };
            for w in poses.windows(2) {
                let n = (pose_steps(&world, &w[0], &w[1], &fine).ceil() as usize).max(1);
                for k in 0..=n {
                    let p = interpolate_pose(&w[0], &w[1], k as Real / n as Real);
                    assert!(world.checker.check_object(&p).is_none(), "seed {seed}: collision at {p:?}");
                    // 15 mm or more up the bore, the peg cannot tilt by 0.3 rad.
                    let top = p * nalgebra::Point3::new(0.0, 0.0, 0.035);
                    if top.z > 0.141 {
                        let tilt = (p.rotation * Vector3::z()).angle(&Vector3::z());
                        assert!(tilt < 0.3, "seed {seed}: tilted by {tilt} in the bore");
                    }
                }
            }
        }
        assert!(solved >= 5, "solved {solved}/6");
    }

    #[test]
    fn an_enclosed_goal_fails_cleanly() {
        // A sphere (radius 20 mm) to a pose inside a closed cage of six plates
        // (inside: x and y +-31 mm, z 69-111 mm).
        let mut cage = String::new();
        for (c, h) in [
            ([0.0, 0.0, 0.113], [0.035, 0.035, 0.002]),
            ([0.0, 0.0, 0.067], [0.035, 0.035, 0.002]),
            ([0.033, 0.0, 0.09], [0.002, 0.035, 0.025]),
            ([-0.033, 0.0, 0.09], [0.002, 0.035, 0.025]),
            ([0.0, 0.033, 0.09], [0.035, 0.002, 0.025]),
            ([0.0, -0.033, 0.09], [0.035, 0.002, 0.025]),
        ] {
            cage += &format!(
                "[[obstacle]]\nshape = {{ type = \"box\", half_extents = {h:?} }}\npose = {{ position = {c:?} }}\n"
            );
        }
        let sphere = "{ type = \"sphere\", radius = 0.02 }";
        let caged = scene(sphere, "{ position = [0.0, 0.06, 0.09] }", "{ position = [0.0, 0.0, 0.09] }", &cage);
        let r = plan(&caged, 300, 1);
        assert_eq!(r.status, PlannerStatus::IterationLimit);
        assert!(r.path.is_none());
        assert_eq!(r.iterations, 300);
        // A goal in collision is named as such.
        let inside = scene(sphere, "{ position = [0.0, 0.06, 0.09] }", "{ position = [0.0, 0.0, 0.07] }", &cage);
        assert_eq!(plan(&inside, 10, 1).status, PlannerStatus::InvalidGoal);
    }

    #[test]
    fn a_path_is_walked_by_arc_length() {
        let metric = PoseMetric::new(0.05);
        let a = Isometry3::identity();
        let b = Isometry3::from_parts(Vector3::new(0.05, 0.0, 0.0).into(), UnitQuaternion::identity());
        let c = Isometry3::from_parts(Vector3::new(0.05, 0.1, 0.0).into(), UnitQuaternion::identity());
        let path = ObjectPath::new(vec![a, b, c], &metric);
        assert!((path.length() - 3.0).abs() < 1e-12);
        assert!((path.at(0.5).translation.vector.x - 0.025).abs() < 1e-12);
        assert!((path.at(2.0).translation.vector.y - 0.05).abs() < 1e-12);
        assert_eq!(path.breakpoints(0.5, 3.0), vec![1.0, 3.0]);
        assert_eq!(path.breakpoints(2.0, 0.0), vec![1.0, 0.0]);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..100 {
            let (p, t) = path.sample(&mut rng, 1.0, 2.0);
            assert!((1.0..=2.0).contains(&t) && metric.distance(&p, &path.at(t)) < 1e-12);
        }
    }
}
