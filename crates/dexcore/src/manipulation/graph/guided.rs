//! Growing the manipulation graph along an object path (beyond the thesis; the path is
//! planned in [`crate::manipulation::sampling::object_path`], after the remark of 4.2.5 that the bulb's path alone
//! needs a motion planner).
//!
//! - Part of the exploration's object poses are drawn on the path ([`GraspGenerator`]'s
//!   guide), half of those in the *gap*: the stretch of the path between the farthest point
//!   the start's component reaches along it and the nearest the goal's does (or where they
//!   overlap, while not joined). A configuration drawn in the gap is kept even when it sees
//!   a single component.
//! - Each new node on the path, and the start and the goal, is carried along the path both
//!   ways by a transfer (2.2.2) as far as its grasp holds, and a node is added where it
//!   stops. A narrow passage is crossed by such transfers, where a straight GS_n path between
//!   two random grasps almost never stays inside it.
//! - Where such a transfer stops because a finger runs out of room, that finger regrasps
//!   upstream and the transfer goes on: a finger gait along the path, each regrasp an edge.
//! - When the gap has not shrunk over [`REPLAN_ATTEMPTS`] guided attempts (the path passes
//!   where the hand can hardly hold the object), a new path is planned away from the gap's
//!   stretch; the graph stays.
//!
//! The path is only a hint: every node and edge is a configuration or path checked as
//! elsewhere, so guidance can make a solution more likely, never invalid.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::Configuration;
use crate::geometry::SurfacePoint;
use crate::manipulation::graph::roadmap::{Edge, Roadmap, GENERATION_ATTEMPTS};
use crate::manipulation::local::landing::regrasp_onto_targets;
use crate::manipulation::local::local_planner::halfway_back;
use crate::manipulation::sampling::grasp_generation::GraspGenerator;
use crate::manipulation::sampling::object_path::{
    plan_object_path, transfer_along, ObjectPath, AVOID_RADIUS, OBJECT_PATH_ITERATIONS,
};
use crate::manipulation::solution::{Segment, SegmentKind};
use crate::manipulation::PlanningWorld;
use crate::math::Real;
use crate::path::{check_motion, Motion, PathKind, Scratch};
use crate::planner::Budget;

/// Shortest transfer along the path (pose metric) worth a node of its own.
pub const MIN_PATH_TRANSFER: Real = 0.02;
/// Guided grasp attempts without the gap shrinking after which a new object path is planned
/// (about two seconds of sampling on the bulb task).
pub const REPLAN_ATTEMPTS: u64 = 15_000;
/// Most object paths planned again in one solve.
pub const MAX_REPLANS: usize = 6;
/// Edge weight added per transfer along the path, as for the merges' manipulation edges.
const TRANSFER_EDGE_COST: Real = 0.1;
/// Regrasps of one finger gait along the path ([`Roadmap::transfer_along`]).
pub const PATH_GAIT_REGRASPS: usize = 8;
/// How far along the path (arc length, pose metric) a regrasped finger's new contact is
/// aimed ahead, tried in order.
const PATH_GAIT_LOOKAHEAD: [Real; 3] = [0.4, 0.2, 0.1];
/// The step past a stopped transfer tested to find the finger that blocks it.
const NEXT_STEP: Real = 0.01;

/// The roadmap's state of guidance.
#[derive(Clone, Debug, Default)]
pub struct Guidance {
    /// Where each node's pose lies on the current path (arc length), when it was drawn there
    /// or carried there.
    pub path_at: Vec<Option<Real>>,
    /// Transfers along a path added to the graph.
    pub transfers: usize,
    /// Paths planned again.
    pub replans: usize,
    /// The gap at the last exploration step, and the guided attempts made when it last
    /// changed.
    last_gap: Option<(Real, Real)>,
    gap_since: u64,
}

impl Roadmap<'_> {
    /// Puts the start and the goal at the two ends of `path` and carries each along it.
    pub fn start_guidance(&mut self, path: &ObjectPath, rng: &mut ChaCha8Rng, scratch: &mut Scratch) {
        self.guidance.path_at.iter_mut().for_each(|t| *t = None);
        self.guidance.path_at[0] = Some(0.0);
        self.guidance.path_at[1] = Some(path.length());
        self.guidance.last_gap = None;
        self.transfer_along(path, 0, 0.0, path.length(), rng, scratch);
        self.transfer_along(path, 1, path.length(), 0.0, rng, scratch);
    }

    /// One exploration step with an object path: a new path if the gap stalled, else a
    /// random GS_n configuration (on the path for part of them), inserted, and carried along
    /// the path.
    pub(super) fn explore_guided(
        &mut self,
        generator: &mut GraspGenerator,
        rng: &mut ChaCha8Rng,
        scratch: &mut Scratch,
    ) {
        let gap = self.path_gap();
        if self.stalled(gap, generator) {
            self.replan(generator, gap, rng, scratch);
            return;
        }
        generator.set_focus(gap);
        let Some(sample) = generator.generate(rng, scratch, GENERATION_ATTEMPTS) else { return };
        self.nodes_generated += 1;
        let in_gap = matches!((sample.path_at, gap), (Some(at), Some((a, b))) if at >= a && at <= b);
        let added = self.insert_or_keep(sample.config, in_gap, rng, scratch);
        if let (Some(n), Some(at), Some(path)) = (added, sample.path_at, generator.guide()) {
            self.guidance.path_at[n] = Some(at);
            self.transfer_along(path, n, at, path.length(), rng, scratch);
            self.transfer_along(path, n, at, 0.0, rng, scratch);
        }
    }

    /// The arc lengths on the path between the farthest node of the start's component and
    /// the nearest node of the goal's, in increasing order: the stretch still to cross, or,
    /// once the two components overlap along the path without being joined, the stretch
    /// where they overlap (`None` when joined). Two components can overlap along the path
    /// without joining; counting the overlap as no gap would stop the focus and the replans
    /// exactly where they are needed.
    #[must_use]
    pub fn path_gap(&self) -> Option<(Real, Real)> {
        let (cs, cg) = (self.graph.component(0), self.graph.component(1));
        let (mut a, mut b) = (Real::NEG_INFINITY, Real::INFINITY);
        for (i, at) in self.guidance.path_at.iter().enumerate() {
            let Some(at) = *at else { continue };
            let c = self.graph.component(i);
            if c == cs {
                a = a.max(at);
            } else if c == cg {
                b = b.min(at);
            }
        }
        (a.is_finite() && b.is_finite()).then_some((a.min(b), a.max(b)))
    }

    /// Whether the gap has not changed over [`REPLAN_ATTEMPTS`] guided attempts (and
    /// replans are left).
    fn stalled(&mut self, gap: Option<(Real, Real)>, generator: &GraspGenerator) -> bool {
        let g = &mut self.guidance;
        let attempts = generator.stats.guided_attempts;
        if gap != g.last_gap {
            g.last_gap = gap;
            g.gap_since = attempts;
        }
        gap.is_some() && g.replans < MAX_REPLANS && attempts - g.gap_since > REPLAN_ATTEMPTS
    }

    /// Plans a new object path away from the gap's stretch of the current one (its own
    /// stream drawn from `rng`) and guides sampling along it; when none is found the current
    /// path stays, for another [`REPLAN_ATTEMPTS`].
    fn replan(
        &mut self,
        generator: &mut GraspGenerator,
        gap: Option<(Real, Real)>,
        rng: &mut ChaCha8Rng,
        scratch: &mut Scratch,
    ) {
        self.guidance.replans += 1;
        self.guidance.gap_since = generator.stats.guided_attempts;
        let (Some(old), Some((a, b))) = (generator.guide(), gap) else { return };
        let avoid = old.stretch(a, b, 0.5 * AVOID_RADIUS, AVOID_RADIUS, &self.world.metric);
        let mut plan_rng = ChaCha8Rng::seed_from_u64(rng.random());
        let budget = Budget { iterations: OBJECT_PATH_ITERATIONS, deadline: self.local.deadline };
        let (start, goal) = (self.nodes[0].object_pose, self.nodes[1].object_pose);
        let Some(path) =
            plan_object_path(self.world, generator.zone(), &avoid, &start, &goal, &budget, &mut plan_rng).path
        else {
            return;
        };
        self.start_guidance(&path, rng, scratch);
        generator.set_guide(Some(path));
    }

    /// Transfers node `n`, at arc length `from` on `path`, along it toward `to` as far as
    /// its grasp holds, and adds where it stops as a node, joined to `n` by that transfer
    /// and by GS_n paths to the other components it sees; then, where a finger blocked,
    /// regrasps that finger upstream and transfers on (a finger gait along the path, up to
    /// [`PATH_GAIT_REGRASPS`] regrasps).
    pub fn transfer_along(
        &mut self,
        path: &ObjectPath,
        n: usize,
        from: Real,
        to: Real,
        rng: &mut ChaCha8Rng,
        scratch: &mut Scratch,
    ) {
        let (mut n, mut from) = (n, from);
        for regrasps in 0..=PATH_GAIT_REGRASPS {
            let Some(carried) = self.transfer_once(path, n, from, to, rng, scratch) else { return };
            if regrasps == PATH_GAIT_REGRASPS || carried.reached == to || !self.in_endpoint_component(carried.tip) {
                return;
            }
            let Some((r, at)) = self.regrasp_upstream(path, n, &carried, to, rng, scratch) else { return };
            (n, from) = (r, at);
        }
    }

    /// Whether node `n` is joined to the start or the goal. Only their components walk on
    /// by regrasps: chains from every node fill the graph with small components that the
    /// merges then spend their time on.
    fn in_endpoint_component(&self, n: usize) -> bool {
        self.graph.connected(n, 0) || self.graph.connected(n, 1)
    }

    /// One transfer of [`Self::transfer_along`], or `None` when it is too short to be worth
    /// a node.
    fn transfer_once(
        &mut self,
        path: &ObjectPath,
        n: usize,
        from: Real,
        to: Real,
        rng: &mut ChaCha8Rng,
        scratch: &mut Scratch,
    ) -> Option<Carried> {
        let q = self.nodes[n].clone();
        let (configurations, reached) = transfer_along(self.world, scratch, path, &q, from, to, &self.local.resolution);
        let tip = configurations.last().cloned()?;
        if self.pose_distance(&q, &tip) < MIN_PATH_TRANSFER {
            return None;
        }
        self.guidance.transfers += 1;
        let seen = self.visible_components(&tip, Some(self.graph.component(n)), rng, scratch);
        let t = self.add_node(tip);
        self.guidance.path_at[t] = Some(reached);
        let w = self.pose_distance(&q, &self.nodes[t]) + TRANSFER_EDGE_COST;
        // `t` is the newer node: the motion runs from the lower index to the higher.
        let edge = self.graph.add_edge(
            n,
            t,
            w,
            Edge::Manipulation(vec![Segment { kind: SegmentKind::Transfer, configurations }]),
        );
        self.connect_seen(t, seen);
        Some(Carried { tip: t, edge, from, reached })
    }

    /// Where a transfer along `path` toward `to` stopped, the finger that blocks the next
    /// step regrasps onto the object point that will be where it is now once the object
    /// has moved [`PATH_GAIT_LOOKAHEAD`] farther (upstream, so that the transfers that
    /// follow carry it back across its room): at the tip, else, where the finger is too
    /// near the edge of its room to back off, halfway along the transfer from `n`. The
    /// landed node and its arc length.
    fn regrasp_upstream(
        &mut self,
        path: &ObjectPath,
        n: usize,
        carried: &Carried,
        to: Real,
        rng: &mut ChaCha8Rng,
        scratch: &mut Scratch,
    ) -> Option<(usize, Real)> {
        let tip = self.nodes[carried.tip].clone();
        let towards = if to > carried.reached { 1.0 } else { -1.0 };
        let mut next = tip.clone();
        next.object_pose = path.at((carried.reached + towards * NEXT_STEP).clamp(0.0, path.length()));
        let finger = match check_motion(self.world, scratch, &tip, &next, PathKind::Transfer, &self.local.resolution) {
            Motion::Blocked { reason: Some(reason), .. } => reason.finger()?,
            _ => return None,
        };
        let rolled = match self.graph.edge(carried.edge) {
            (_, _, _, Edge::Manipulation(segments)) if self.world.rolling => Some(segments[0].configurations.clone()),
            _ => None,
        };
        let targets = upstream_targets(self.world, path, &tip, carried.reached, towards, finger).unwrap_or_default();
        if let Some(regrasp) =
            regrasp_onto_targets(&self.local, scratch, &tip, finger, &targets, rolled.as_deref(), rng)
        {
            return Some((self.add_regrasp(carried.tip, regrasp, carried.reached), carried.reached));
        }
        // The halfway sample's arc length, taken as half the transfer's (its samples are
        // nearly evenly spaced): the guide is a hint, so this needs no more precision.
        let at = 0.5 * (carried.from + carried.reached);
        let (_, _, _, Edge::Manipulation(segments)) = self.graph.edge(carried.edge) else { return None };
        let half = halfway_back(&segments[0]);
        let halfway = segments[0].configurations[half].clone();
        let rolled = rolled.as_ref().map(|c| &c[..=half]);
        let targets = upstream_targets(self.world, path, &halfway, at, towards, finger)?;
        let regrasp = regrasp_onto_targets(&self.local, scratch, &halfway, finger, &targets, rolled, rng)?;
        // The transfer's first half is copied only once the regrasp from its end is found.
        let (_, _, _, Edge::Manipulation(segments)) = self.graph.edge(carried.edge) else { return None };
        let to_halfway = segments[0].configurations[..=half].to_vec();
        let w = self.pose_distance(&self.nodes[n], &halfway) + TRANSFER_EDGE_COST;
        let h = self.add_node(halfway);
        self.guidance.path_at[h] = Some(at);
        self.graph.add_edge(
            n,
            h,
            w,
            Edge::Manipulation(vec![Segment { kind: SegmentKind::Transfer, configurations: to_halfway }]),
        );
        Some((self.add_regrasp(h, regrasp, at), at))
    }

    /// Adds the node where `regrasp` from node `t` lands, at arc length `at`, joined to `t`.
    fn add_regrasp(&mut self, t: usize, regrasp: Segment, at: Real) -> usize {
        let landed = regrasp.configurations.last().cloned().expect("a regrasp has samples");
        let r = self.add_node(landed);
        self.guidance.path_at[r] = Some(at);
        let edge = Edge::Manipulation(vec![regrasp]);
        let w = self.edge_weight(t, r, &edge);
        self.graph.add_edge(t, r, w, edge);
        r
    }
}

/// A transfer along the path made by [`Roadmap::transfer_along`].
struct Carried {
    /// The node where it stopped.
    tip: usize,
    /// Its graph edge.
    edge: usize,
    /// Its start and end arc lengths.
    from: Real,
    reached: Real,
}

/// Where finger `finger` of `held` (arc length `at` on `path`, moving `towards` +1 or -1)
/// regrasps upstream: the object points that will be where its contact is now once the
/// object has moved [`PATH_GAIT_LOOKAHEAD`] farther along the path, nearest the surface,
/// farthest first (`local::landing` then picks among them); `None` when it does not hold.
fn upstream_targets(
    world: &PlanningWorld,
    path: &ObjectPath,
    held: &Configuration,
    at: Real,
    towards: Real,
    finger: usize,
) -> Option<Vec<SurfacePoint>> {
    let point = held.object_pose * held.contacts[finger]?.point;
    let target = |ahead: &Real| {
        let later = path.at((at + towards * ahead).clamp(0.0, path.length()));
        world.surface.project(&later.inverse_transform_point(&point))
    };
    Some(PATH_GAIT_LOOKAHEAD.iter().map(target).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::manipulation::local::local_planner::LocalPlanner;
    use crate::manipulation::solve::endpoint_configuration;
    use crate::manipulation::Method;
    use crate::manipulation::PlanningWorld;
    use crate::path::Resolution;
    use crate::scene::Scene;

    #[test]
    fn the_gait_along_the_path_carries_the_start_farther_than_one_transfer_by_single_finger_regrasps() {
        let scene =
            Scene::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/sphere.toml")).unwrap();
        let world = PlanningWorld::new(&scene);
        let mut scratch = Scratch::default();
        let mut generator = GraspGenerator::new(&world);
        let start = endpoint_configuration(&world, &scene.start, &mut generator, &mut scratch, 0, 1).unwrap();
        let goal = endpoint_configuration(&world, &scene.goal, &mut generator, &mut scratch, 0, 2).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let budget = Budget { iterations: OBJECT_PATH_ITERATIONS, deadline: None };
        let path =
            plan_object_path(&world, generator.zone(), &[], &start.object_pose, &goal.object_pose, &budget, &mut rng)
                .path
                .unwrap();
        let res = Resolution::default();
        let (_, one_transfer) = transfer_along(&world, &mut scratch, &path, &start, 0.0, path.length(), &res);

        let mut roadmap = Roadmap::new(&world, LocalPlanner::new(&world, res, None), Method::Gsn, 1, start, goal);
        roadmap.transfer_along(&path, 0, 0.0, path.length(), &mut rng, &mut scratch);
        let carried = (0..roadmap.nodes.len())
            .filter(|&i| roadmap.graph.connected(0, i))
            .filter_map(|i| roadmap.guidance.path_at[i])
            .fold(0.0, Real::max);
        assert!(
            carried > 2.0 * one_transfer,
            "carried to {carried}, one transfer to {one_transfer} of {}",
            path.length()
        );

        let mut regrasps = 0;
        for e in 0..roadmap.graph.edge_count() {
            let (_, _, _, edge) = roadmap.graph.edge(e);
            let Edge::Manipulation(segments) = edge else { continue };
            for s in segments.iter().filter(|s| matches!(s.kind, SegmentKind::Regrasp { .. })) {
                let (first, last) = (&s.configurations[0], s.configurations.last().unwrap());
                assert_eq!(first.object_pose, last.object_pose);
                assert_eq!(first.contacts.iter().zip(&last.contacts).filter(|(a, b)| a != b).count(), 1);
                regrasps += 1;
            }
        }
        assert!(regrasps >= 2, "{regrasps} regrasps");
    }
}
