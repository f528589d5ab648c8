//! Fewer regrasps along a solution's own object path (beyond the thesis, which names the
//! problem in 5.3: the fingers are re-placed far more often than needed).
//!
//! The decomposition (Algorithm 5, and the gaits that come before it) ends every GS_n step
//! on the grasp of the step's end node, and a merge (Algorithm 4) regrasps onto the grasp of
//! the node it joins: each node of the graph path costs up to one regrasp per finger, and no
//! finger is ever asked to hold one point for long. Here the fingers are planned again along
//! the object path of the solution, as one finger gait from the start grasp to the goal
//! pose: the object is carried along that path while its grasp holds, and where a finger
//! blocks, that finger alone regrasps, onto the object point it can hold farthest along the
//! rest of the path (holding each point as long as possible, the greedy rule that gives the
//! fewest switches of one finger, [`crate::manipulation::quality`]), among those that keep
//! every sub-grasp force closure. At the goal pose the hand takes the goal grasp only where
//! the scene gives its contacts; an `auto` goal asks for a pose, and any valid grasp there
//! ends the plan.
//!
//! The new plan replaces the solution only when it has fewer regrasps; a gait that meets a
//! block that is not a finger's, or a finger that cannot regrasp, leaves the piece of the
//! solution it was in as it was ([`fewer_regrasps`]). Contacts that roll move on the object, so a point is not held for a span of poses:
//! with rolling contacts nothing is done here.

use std::cell::RefCell;
use std::collections::HashMap;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::config::Configuration;
use crate::geometry::SurfacePoint;
use crate::manipulation::local::decompose::arrive;
use crate::manipulation::local::landing::regrasp_onto_targets;
use crate::manipulation::local::local_planner::{cut_last_transfer, halfway_back, LocalPlanner};
use crate::manipulation::sampling::object_path::ObjectPath;
use crate::manipulation::sampling::reach::surface_samples;
use crate::manipulation::solution::{regrasp_count, Segment, SegmentKind};
use crate::math::{Isometry3, Real};
use crate::path::motion::sample_until_blocked_by;
use crate::path::{Check, Invalid, PathKind, Scratch, Stability};
use crate::planner::past;

/// Spacing of the poses (arc length of the eq. 3.11 metric) at which a candidate point is
/// tested for how far along the path a finger can hold it.
pub const HOLD_TEST_SPACING: Real = 0.02;
/// Surface points that are candidate landings: the first this many of the reach map's
/// samples (drawn independently), or as many drawn afresh for another reduction.
pub const SURFACE_CANDIDATES: usize = 384;
/// Candidate points tested per regrasp for a valid landing, those held farthest first.
pub const STATIONS_TESTED: usize = 96;
/// Valid landings measured with the finger's links clear, at most, per regrasp.
pub const LANDINGS_MEASURED: usize = 12;
/// Valid landings onto which a regrasp is planned, at most, per regrasp.
pub const LANDINGS_TRIED: usize = 8;
/// Boundaries a stopped gait tries to join the solution at, the latest first.
const JOINS_TRIED: usize = 2;
/// Regrasp plannings one reduction may use, per regrasp of the solution it tries to beat.
const REGRASP_PLANNINGS_PER_REGRASP: usize = 4;

/// What one reduction did.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Reduction {
    /// Regrasps of the solution before.
    pub regrasps_before: usize,
    /// Regrasps after (the same when the plan was kept).
    pub regrasps_after: usize,
    /// Whether the new plan replaced the solution.
    pub replaced: bool,
    /// Why the new plan was not taken, when it was not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kept_because: Option<String>,
}

/// Plans the fingers again along the object path of `segments` (see the module), from the
/// same start configuration; `goal` is the goal configuration when the scene gives its
/// contacts. The new segments when they have fewer regrasps, else `Err` with the reason.
///
/// The solution is taken piece by piece, between the starts of its transfers (its
/// *boundaries*, configurations it holds): from a boundary, the gait runs to the end of
/// the path; where it is blocked before, its walk is cut at the last boundary it passed and
/// regrasps there onto that boundary's grasp, and the piece replaces the solution's when it
/// has fewer regrasps. Where no piece from a boundary saves anything,
/// the solution's own segments are kept up to the next boundary. So the new plan never has
/// more regrasps than the solution, and a block anywhere costs only the piece it is in.
///
/// When `stop` says so (an interrupt), the pieces not yet planned stay the solution's.
/// The candidate landings are the reach map's fixed surface samples, or with `landings`,
/// as many drawn afresh from that seed (another reduction of the same plan).
///
/// # Errors
/// Why the solution is kept whole: what blocked the gait, or no fewer regrasps.
pub fn fewer_regrasps(
    local: &LocalPlanner,
    scratch: &mut Scratch,
    segments: &[Segment],
    goal: Option<&Configuration>,
    seed: u64,
    landings: Option<u64>,
    stop: &dyn Fn() -> bool,
) -> Result<Vec<Segment>, String> {
    let world = local.world;
    if world.rolling {
        return Err("rolling contacts".into());
    }
    let before = regrasp_count(segments);
    if segments.is_empty() {
        return Err("empty plan".into());
    }
    if before == 0 {
        return Err("no regrasp to save".into());
    }
    let (poses, first_pose) = object_poses(segments);
    let path = ObjectPath::new(poses, &world.metric);
    let samples: Vec<SurfacePoint> = match landings {
        None => surface_samples(world).into_iter().take(SURFACE_CANDIDATES).collect(),
        Some(seed) => {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            (0..SURFACE_CANDIDATES).map(|_| world.surface.sample(&mut rng)).collect()
        }
    };
    let candidates = Candidates::new(world, segments, goal, &samples);
    let saved = local.regrasp_budget.replace(before * REGRASP_PLANNINGS_PER_REGRASP);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let holds = Holds::new(world, &path, &candidates);
    // Boundaries: segment indices where a transfer starts, the first segment, and the end.
    let mut boundaries: Vec<usize> =
        (0..segments.len()).filter(|&i| i == 0 || segments[i].kind == SegmentKind::Transfer).collect();
    boundaries.push(segments.len());
    let arc = |b: usize| if b == segments.len() { path.length() } else { path.arc_of_waypoint(first_pose[b]) };
    let mut stops: Vec<Real> = boundaries.iter().map(|&b| arc(b)).collect();
    stops.sort_by(Real::total_cmp);
    stops.dedup();
    let gait = Gait { local, path: &path, candidates: &candidates, holds, stops };
    let cost = |from: usize, to: usize| regrasp_count(&segments[from..to]);
    let mut out: Vec<Segment> = Vec::new();
    let mut why = String::new();
    let mut i = 0;
    while i + 1 < boundaries.len() {
        let from = boundaries[i];
        if stop() {
            out.extend(segments[from..].iter().cloned());
            why = "interrupted".into();
            break;
        }
        let start = &segments[from].configurations[0];
        let last = boundaries.len() - 1;
        let arrival = goal;
        let piece = if cost(from, segments.len()) == 0 {
            None
        } else {
            match gait.walk(scratch, start, arc(from), path.length(), arrival, cost(from, segments.len()) - 1, &mut rng)
            {
                Ok(planned) => Some((last, planned)),
                Err(stopped) => {
                    why.clone_from(&stopped.why);
                    join_before(&gait, scratch, &stopped, segments, &boundaries, i, &arc, &mut rng)
                }
            }
        };
        match piece {
            Some((j, planned)) => {
                out.extend(planned);
                i = j;
            }
            None => {
                out.extend(segments[from..boundaries[i + 1]].iter().cloned());
                i += 1;
            }
        }
    }
    local.regrasp_budget.set(saved);
    let after = regrasp_count(&out);
    if after < before {
        Ok(out)
    } else if why.is_empty() {
        Err(format!("{after} regrasps, not fewer"))
    } else {
        Err(why)
    }
}

/// Where a gait from boundary `i` stopped, the piece that joins the solution at the last
/// boundary it passed (its walk cut there, then regrasps onto that boundary's grasp), if
/// that has fewer regrasps than the solution's between the two; the latest two tried.
#[allow(clippy::too_many_arguments)] // the loop's state, one call site
fn join_before(
    gait: &Gait,
    scratch: &mut Scratch,
    stopped: &Stopped,
    segments: &[Segment],
    boundaries: &[usize],
    i: usize,
    arc: &dyn Fn(usize) -> Real,
    rng: &mut ChaCha8Rng,
) -> Option<(usize, Vec<Segment>)> {
    let from = boundaries[i];
    for c in stopped.checkpoints.iter().rev().take(JOINS_TRIED) {
        // The latest boundary at that arc length, after `i` and before the end.
        let Some(m) = (i + 1..boundaries.len() - 1).rev().find(|&m| arc(boundaries[m]) == c.arc) else { continue };
        let saved = regrasp_count(&segments[from..boundaries[m]]);
        if saved == 0 {
            continue;
        }
        let mut piece: Vec<Segment> = stopped.segments[..=c.segment].to_vec();
        piece[c.segment].configurations.truncate(c.sample + 1);
        let arrival = &segments[boundaries[m]].configurations[0];
        if gait.arrive_onto(scratch, &mut piece, arrival, saved - 1, rng).is_ok() {
            return Some((m, piece));
        }
    }
    None
}

/// The object poses of `segments` in order, each once (a regrasp holds the pose), and the
/// index among them of each segment's first pose.
fn object_poses(segments: &[Segment]) -> (Vec<Isometry3>, Vec<usize>) {
    let mut poses: Vec<Isometry3> = Vec::new();
    let mut first = Vec::with_capacity(segments.len());
    for s in segments {
        for (k, c) in s.configurations.iter().enumerate() {
            if poses.last() != Some(&c.object_pose) {
                poses.push(c.object_pose);
            }
            if k == 0 {
                first.push(poses.len() - 1);
            }
        }
    }
    (poses, first)
}

/// The points a regrasped finger may land on: surface samples, every point the finger holds
/// in the solution (where it is known to hold), and the goal's.
struct Candidates {
    per_finger: Vec<Vec<SurfacePoint>>,
}

impl Candidates {
    fn new(
        world: &crate::path::World,
        segments: &[Segment],
        goal: Option<&Configuration>,
        samples: &[SurfacePoint],
    ) -> Self {
        let per_finger = (0..world.finger_count())
            .map(|f| {
                let mut points = Vec::new();
                if let Some(c) = goal.and_then(|g| g.contacts[f]) {
                    points.push(c);
                }
                for c in segments.iter().flat_map(|s| &s.configurations) {
                    if let Some(p) = c.contacts[f] {
                        if points.last().is_none_or(|l: &SurfacePoint| l.point != p.point) {
                            points.push(p);
                        }
                    }
                }
                points.extend(samples.iter().copied());
                points
            })
            .collect();
        Candidates { per_finger }
    }
}

/// What is asked of a finger holding a point at a pose.
#[derive(Clone, Copy)]
enum Test {
    /// Its fingertip reaches it (inverse kinematics within the joint limits).
    Reach,
    /// It reaches it with its links clear of the object, the palm and the obstacles.
    Clear,
}

/// Whether each finger can hold each candidate point at poses of the path spaced by
/// [`HOLD_TEST_SPACING`] (its *grid*), each answer computed once: the gait asks again and
/// again about the same stretches of the path.
struct Holds<'w> {
    world: &'w crate::path::World,
    grid: Vec<Isometry3>,
    /// Per test, finger, candidate and grid pose: 0 not known yet, 1 holdable, 2 not.
    known: [RefCell<Vec<Vec<Vec<u8>>>>; 2],
    links: RefCell<Vec<Isometry3>>,
    /// Whether a grasp (its contact points' bits) lets any finger lift.
    stable: RefCell<HashMap<Vec<u64>, bool>>,
}

impl<'w> Holds<'w> {
    fn new(world: &'w crate::path::World, path: &ObjectPath, candidates: &Candidates) -> Self {
        let n = (path.length() / HOLD_TEST_SPACING).ceil() as usize;
        let grid = (0..=n).map(|g| path.at((g as Real * HOLD_TEST_SPACING).min(path.length()))).collect::<Vec<_>>();
        let table = || {
            RefCell::new(candidates.per_finger.iter().map(|points| vec![Vec::new(); points.len()]).collect::<Vec<_>>())
        };
        let mut links = Vec::new();
        world.link_poses(&vec![0.0; world.dof()], &mut links);
        Holds {
            world,
            grid,
            known: [table(), table()],
            links: RefCell::new(links),
            stable: RefCell::new(HashMap::new()),
        }
    }

    /// [`crate::path::World::is_stable`] of `config`'s grasp, tested once per grasp.
    fn stable(&self, config: &Configuration, scratch: &mut Scratch) -> bool {
        let world = self.world;
        let key: Vec<u64> = config
            .contacts
            .iter()
            .flat_map(|c| c.map_or([u64::MAX; 3], |c| [c.point.x.to_bits(), c.point.y.to_bits(), c.point.z.to_bits()]))
            .collect();
        *self.stable.borrow_mut().entry(key).or_insert_with(|| world.is_stable(config, scratch))
    }

    /// The first grid pose beyond arc length `at`.
    fn first_after(&self, at: Real) -> usize {
        ((at / HOLD_TEST_SPACING).floor() as usize + 1).min(self.grid.len())
    }

    /// How many grid poses from `first` on finger `f` can hold candidate `i` (point `c`)
    /// in a row under `test`; `joints` is the warm start.
    fn run(&self, f: usize, i: usize, c: &SurfacePoint, first: usize, test: Test, joints: &mut [Real]) -> usize {
        let world = self.world;
        let mut known = self.known[test as usize].borrow_mut();
        let answers = &mut known[f][i];
        if answers.is_empty() {
            answers.resize(self.grid.len(), 0);
        }
        let mut links = self.links.borrow_mut();
        let mut holding = [false; crate::kinematics::MAX_FINGERS];
        holding[f] = true;
        let mut count = 0;
        for (answer, pose) in answers[first..].iter_mut().zip(&self.grid[first..]) {
            if *answer == 0 {
                let ok = world.place_finger(pose, f, c, joints)
                    && match test {
                        Test::Reach => true,
                        Test::Clear => {
                            world.finger_link_poses(joints, f, &mut links);
                            world.checker.check_finger_against_statics(f, pose, &links, &holding).is_none()
                        }
                    };
                *answer = if ok { 1 } else { 2 };
            }
            if *answer != 1 {
                break;
            }
            count += 1;
        }
        count
    }
}

/// The finger gait along the solution's object path.
struct Gait<'a, 'w> {
    local: &'a LocalPlanner<'w>,
    path: &'a ObjectPath,
    candidates: &'a Candidates,
    holds: Holds<'w>,
    /// Arc lengths of the solution's boundaries, sorted: where a gait may stop and join it.
    stops: Vec<Real>,
}

/// What [`Gait::transfer_along`] carried: the transfer (`None` when the object did not
/// move), the arc length reached, what blocked it (`None` at the end), and the
/// [`Gait::stops`] passed, each with the transfer's sample there.
struct Carried {
    transfer: Option<Segment>,
    reached: Real,
    blocked: Option<Invalid>,
    passed: Vec<(Real, usize)>,
}

/// A gait's sample at a boundary of the solution (an arc length in [`Gait::stops`]).
struct Checkpoint {
    arc: Real,
    segment: usize,
    sample: usize,
}

/// A gait that did not reach its end: what it walked, where it passed the solution's
/// boundaries, and why it stopped.
struct Stopped {
    segments: Vec<Segment>,
    checkpoints: Vec<Checkpoint>,
    why: String,
}

impl Gait<'_, '_> {
    /// The gait from `start`, its object at arc length `from`, to arc length `to`, then onto
    /// `arrival`'s grasp when given, in at most `most` regrasps; else where it stopped.
    #[allow(clippy::too_many_arguments)] // one call site, each argument a different thing
    fn walk(
        &self,
        scratch: &mut Scratch,
        start: &Configuration,
        from: Real,
        to: Real,
        arrival: Option<&Configuration>,
        most: usize,
        rng: &mut ChaCha8Rng,
    ) -> Result<Vec<Segment>, Stopped> {
        let mut walked = Stopped { segments: Vec::new(), checkpoints: Vec::new(), why: String::new() };
        let segments = &mut walked.segments;
        let mut current = start.clone();
        let mut at: Real = from;
        let mut regrasps = 0;
        let mut stalled_on = None;
        let why = loop {
            if past(self.local.deadline) {
                break "out of time".to_string();
            }
            let Carried { transfer, reached, blocked, passed } = self.transfer_along(scratch, &current, at, to);
            let moved = transfer.is_some();
            let from = at;
            if let Some(t) = transfer {
                current = t.configurations.last().expect("a transfer has samples").clone();
                segments.push(t);
                at = reached;
                let s = segments.len() - 1;
                walked.checkpoints.extend(passed.into_iter().map(|(arc, k)| Checkpoint { arc, segment: s, sample: k }));
            }
            let Some(reason) = blocked else {
                let Some(arrival) = arrival else { return Ok(walked.segments) };
                match self.arrive_onto(scratch, segments, arrival, most, rng) {
                    Ok(()) => return Ok(walked.segments),
                    Err(why) => break why,
                }
            };
            let Some(finger) = reason.finger() else { break format!("blocked at {at:.3} of {to:.3}: {reason}") };
            if regrasps == most {
                break format!("{} regrasps, not fewer", most + 1);
            }
            // The finger just regrasped blocks again before the object moved: its new point
            // did not help.
            if !moved && stalled_on == Some(finger) {
                break format!("finger {finger} blocks again at {at:.3} after its regrasp");
            }
            stalled_on = Some(finger);
            regrasps += 1;
            let targets = self.landings(&current, at, finger);
            if let Some(r) = regrasp_onto_targets(self.local, scratch, &current, finger, &targets, None, rng) {
                current = r.configurations.last().expect("a regrasp has samples").clone();
                segments.push(r);
                continue;
            }
            // At the block the finger is at the edge of its room, where backing off may be
            // out of reach too: it regrasps halfway back along the transfer instead.
            if !moved {
                break format!("finger {finger} cannot regrasp at {at:.3}");
            }
            let transfer = segments.last().expect("moved");
            let half = halfway_back(transfer);
            let station = transfer.configurations[half].clone();
            // The samples of a transfer are nearly evenly spaced along the path.
            let halfway_at = from + (at - from) * half as Real / (transfer.configurations.len() - 1) as Real;
            let targets = self.landings(&station, halfway_at, finger);
            let Some(r) = regrasp_onto_targets(self.local, scratch, &station, finger, &targets, None, rng) else {
                break format!("finger {finger} cannot regrasp at {at:.3}");
            };
            cut_last_transfer(segments, half);
            let cut = segments.len();
            walked.checkpoints.retain(|c| c.segment + 1 < cut || (c.segment + 1 == cut && c.sample <= half));
            at = halfway_at;
            current = r.configurations.last().expect("a regrasp has samples").clone();
            segments.push(r);
        };
        walked.why = why;
        Err(walked)
    }

    /// Regrasps the hand at the end of `segments` onto `arrival`'s grasp (same pose), the
    /// whole within `most` regrasps.
    fn arrive_onto(
        &self,
        scratch: &mut Scratch,
        segments: &mut Vec<Segment>,
        arrival: &Configuration,
        most: usize,
        rng: &mut ChaCha8Rng,
    ) -> Result<(), String> {
        let Some(current) = segments.last().and_then(|s| s.configurations.last()).cloned() else {
            return Err("nothing to arrive from".into());
        };
        // Each finger not on the arrival's point regrasps at least once there.
        let off = (0..current.contacts.len())
            .filter(|&f| current.contacts[f].map(|c| c.point) != arrival.contacts[f].map(|c| c.point))
            .count();
        let so_far = regrasp_count(segments);
        if so_far + off > most {
            return Err(format!("{} regrasps with the arrival, not fewer", so_far + off));
        }
        let moved = segments.last().is_some_and(|s| s.kind == SegmentKind::Transfer);
        let last = arrive(self.local, scratch, segments, &current, arrival, moved, rng)
            .ok_or_else(|| "no regrasps onto the grasp to arrive at".to_string())?;
        segments.extend(last);
        let total = regrasp_count(segments);
        if total > most {
            return Err(format!("{total} regrasps with the arrival, not fewer"));
        }
        Ok(())
    }

    /// Carries `q`, whose object is at arc length `at`, along the path to arc length `to` as
    /// far as its grasp stays valid.
    fn transfer_along(&self, scratch: &mut Scratch, q: &Configuration, at: Real, to: Real) -> Carried {
        let world = self.local.world;
        let mut out = vec![q.clone()];
        let mut reached = at;
        let mut blocked = None;
        let mut passed = Vec::new();
        for target_at in self.path.breakpoints(at, to) {
            let last = out.last().expect("out starts with q");
            let mut target = last.clone();
            // Exactly the solution's pose at its waypoints: a piece ends on one.
            target.object_pose = self.path.waypoint_at(target_at).unwrap_or_else(|| self.path.at(target_at));
            let (samples, fraction, reason) =
                sample_until_blocked_by(world, scratch, last, &target, PathKind::Transfer, &self.local.resolution);
            out.extend(samples.into_iter().skip(1));
            reached += (target_at - reached) * fraction;
            if reason.is_some() || fraction < 1.0 {
                blocked = reason.or(Some(Invalid::Discontinuous));
                break;
            }
            if self.stops.binary_search_by(|s| s.total_cmp(&target_at)).is_ok() {
                passed.push((target_at, out.len() - 1));
            }
        }
        let transfer = (out.len() > 1).then_some(Segment { kind: SegmentKind::Transfer, configurations: out });
        Carried { transfer, reached, blocked, passed }
    }

    /// Where `finger` of `station` (object at arc length `at`) may land, best first: valid
    /// landings (every sub-grasp stable, the hand clear of the object) that the finger can
    /// hold from here farthest along the path, tested every [`HOLD_TEST_SPACING`], and among
    /// equals the nearest to the point it holds now; at most [`LANDINGS_TRIED`].
    ///
    /// How far a point can be held is first estimated by the finger's reach alone, for every
    /// candidate; the [`STATIONS_TESTED`] that reach farthest are then tested as landings,
    /// and those that pass measured again with the finger's links clear of the object, the
    /// palm and the obstacles (the other fingers are left out: where they will be depends on
    /// their own regrasps).
    fn landings(&self, station: &Configuration, at: Real, finger: usize) -> Vec<SurfacePoint> {
        let world = self.local.world;
        let held_now = station.contacts[finger];
        let near = |c: &SurfacePoint| held_now.map_or(0.0, |h| (h.point - c.point).norm());
        let first = self.holds.first_after(at);
        let mut joints = station.joints.clone();
        let mut reach: Vec<(usize, usize)> = Vec::new();
        for (i, c) in self.candidates.per_finger[finger].iter().enumerate() {
            if held_now.is_some_and(|h| (h.point - c.point).norm() < 1e-9) {
                continue;
            }
            if world.place_finger(&station.object_pose, finger, c, &mut joints) {
                reach.push((self.holds.run(finger, i, c, first, Test::Reach, &mut joints), i));
            }
        }
        reach.sort_by(|x, y| y.0.cmp(&x.0).then(x.1.cmp(&y.1)));
        let mut scratch = Scratch::default();
        let mut scored: Vec<(usize, Real, usize)> = Vec::new();
        for &(_, i) in reach.iter().take(STATIONS_TESTED) {
            let c = &self.candidates.per_finger[finger][i];
            let mut landed = station.clone();
            landed.contacts[finger] = Some(*c);
            // Collisions first, the stability test (four force-closure tests) only then,
            // and once per grasp: the gait asks about the same grasps again.
            if world.place_holding_fingers(&mut landed).is_err()
                || world.check_as(&landed, &mut scratch, Check::at_free_pose(Stability::Known(true))).is_err()
                || !self.holds.stable(&landed, &mut scratch)
            {
                continue;
            }
            let held = self.holds.run(finger, i, c, first, Test::Clear, &mut landed.joints);
            scored.push((held, near(c), i));
            if scored.len() == LANDINGS_MEASURED {
                break;
            }
        }
        // Farthest first, then nearest, then the candidate order: deterministic.
        scored.sort_by(|x, y| y.0.cmp(&x.0).then(x.1.total_cmp(&y.1)).then(x.2.cmp(&y.2)));
        scored.into_iter().take(LANDINGS_TRIED).map(|(_, _, i)| self.candidates.per_finger[finger][i]).collect()
    }
}
