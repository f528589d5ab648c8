//! Turning a GS_n path into transfer and regrasp paths (thesis 3.2.4, Algorithm 5): try a
//! transfer then regrasps; if that fails, split the GS_n path at its midpoint and recurse,
//! until the poses are closer than epsilon (then fail), or until a finger has twice in a
//! row no clearance to regrasp near the same start (beyond the thesis: halving again keeps
//! that start). Deterministic for a given path.
//!
//! Beyond the thesis, a finger gait is tried first (`gait`): transfer as far as the grasp
//! allows, regrasp only the finger that blocked, onto a contact of the GS_n path ahead, and
//! go on. Algorithm 5 regrasps every finger at every piece (its pieces end on the GS_n path,
//! whose contacts all slide), which the thesis names as regrasping more than needed (5.3);
//! the gait regrasps a finger when it runs out of room. Algorithm 5 remains the fallback.

use rand_chacha::ChaCha8Rng;

use crate::config::Configuration;
use crate::geometry::SurfacePoint;
use crate::manipulation::local::landing::regrasp_onto_targets;
use crate::manipulation::local::local_planner::{cut_last_transfer, ends_on, halfway_back};
use crate::manipulation::local::local_planner::{Blocked, LocalPlanner};
use crate::manipulation::solution::Segment;
use crate::math::Real;
use crate::path::{interpolate::configuration_at, Check, PathKind, Scratch, Stability};
use crate::planner::past;

/// GS_n distance (`gsn_distance`) below which Algorithm 5 stops splitting.
pub const DECOMPOSITION_EPSILON: Real = 2e-3;
/// Deepest recursion (2^depth pieces at most).
const MAX_DEPTH: usize = 14;

/// Regrasp plannings one GS_n edge's decomposition may use before the edge is given up
/// (and dropped from the graph by the solver).
pub const REGRASPS_PER_EDGE: usize = 400;

/// Decomposes the GS_n path from `a` to `b` into segments, or `None`. The segments end on
/// `b`'s joints ([`ends_on`]), so that the motion decomposed from `b` on starts where they
/// end.
pub fn decompose(
    local: &LocalPlanner,
    scratch: &mut Scratch,
    a: &Configuration,
    b: &Configuration,
    rng: &mut ChaCha8Rng,
) -> Option<Vec<Segment>> {
    let saved = local.regrasp_budget.replace(REGRASPS_PER_EDGE);
    let result = match gait(local, scratch, a, b, rng) {
        Ok(segments) => Some(segments),
        // Algorithm 5 from where the gait stopped (a valid configuration whose every
        // sub-grasp is stable), else from the start.
        Err((mut segments, reached)) => {
            if let Some(rest) = split(local, scratch, &reached, b, rng, 0, None) {
                segments.extend(rest);
                Some(segments)
            } else if segments.is_empty() {
                None
            } else {
                split(local, scratch, a, b, rng, 0, None)
            }
        }
    };
    local.regrasp_budget.set(saved);
    result.filter(|s| ends_on(s, b))
}

/// Regrasps a gait may make per finger on one GS_n edge before Algorithm 5 takes over.
const GAIT_REGRASPS_PER_FINGER: usize = 6;
/// Where a regrasped finger lands: on the GS_n path's contact at these fractions of the way
/// from the current pose to the edge's end, tried in order (farthest first, so that the
/// transfers that follow carry it as far as possible).
const GAIT_LOOKAHEAD: [Real; 4] = [1.0, 0.5, 0.25, 0.0];

/// The finger gait along the GS_n path from `a` to `b`: transfers toward `b`'s pose, each
/// as far as the grasp allows, and between them a regrasp of the finger that blocked;
/// at `b`'s pose, regrasps onto `b`'s grasp. On failure (a block that is not a finger's,
/// such as the object's own collision or a jump, or a finger that cannot be moved out of
/// the way), the segments made and the configuration they reach.
#[allow(clippy::result_large_err)] // returned once per GS_n edge
fn gait(
    local: &LocalPlanner,
    scratch: &mut Scratch,
    a: &Configuration,
    b: &Configuration,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<Segment>, (Vec<Segment>, Configuration)> {
    let regrasp_limit = GAIT_REGRASPS_PER_FINGER * local.world.finger_count();
    let mut segments: Vec<Segment> = Vec::new();
    let mut current = a.clone();
    // The path parameter of `current`'s pose: a transfer toward `b`'s pose retraces the
    // GS_n path's poses (the same interpolation), so fractions compose.
    let mut at: Real = 0.0;
    let mut regrasps = 0;
    let mut stalled_on = None;
    loop {
        if past(local.deadline) || regrasps == regrasp_limit {
            return Err((segments, current));
        }
        let (transfer, fraction, blocked) = local.transfer_as_far(scratch, &current, b);
        let moved = transfer.is_some();
        if let Some(t) = transfer {
            current = t.configurations.last().expect("a transfer has samples").clone();
            segments.push(t);
        }
        let from = at;
        at += (1.0 - at) * fraction;
        let Some(reason) = blocked else {
            return match arrive(local, scratch, &mut segments, &current, b, moved, rng) {
                Some(last) => {
                    segments.extend(last);
                    Ok(segments)
                }
                None => Err((segments, current)),
            };
        };
        let Some(finger) = reason.finger() else { return Err((segments, current)) };
        // The finger just regrasped blocks again before the object moved: its new contact
        // did not help, and the next would be chosen the same way.
        if !moved && stalled_on == Some(finger) {
            return Err((segments, current));
        }
        stalled_on = Some(finger);
        regrasps += 1;
        // At the block the finger is at the edge of its room, where backing off may be out
        // of reach too: failing there, it regrasps halfway back along the transfer.
        let retreats: &[Real] = if moved { &[1.0, 0.5] } else { &[1.0] };
        let mut regrasped = None;
        for &back in retreats {
            let (station, s) = if back == 1.0 {
                (current.clone(), at)
            } else {
                let t = segments.last().expect("moved");
                (t.configurations[halfway_back(t)].clone(), from + (at - from) * back)
            };
            let rolled = if moved { segments.last().map(|t| &t.configurations[..]) } else { None };
            let targets = targets_ahead(local, a, b, &station, finger, s);
            if let Some(r) = regrasp_onto_targets(local, scratch, &station, finger, &targets, rolled, rng) {
                if back < 1.0 {
                    let keep = halfway_back(segments.last().expect("moved"));
                    cut_last_transfer(&mut segments, keep);
                    at = s;
                }
                regrasped = Some(r);
                break;
            }
        }
        let Some(regrasp) = regrasped else { return Err((segments, current)) };
        current = regrasp.configurations.last().expect("a regrasp has samples").clone();
        segments.push(regrasp);
    }
}

/// The end of a gait, at `b`'s pose in `current`: regrasps onto `b`'s grasp there, else
/// (when the last transfer `moved` the object) halfway back along that transfer, cut there,
/// followed by a transfer with `b`'s grasp, as in the thesis's regrasp-transfer sequence.
pub(crate) fn arrive(
    local: &LocalPlanner,
    scratch: &mut Scratch,
    segments: &mut Vec<Segment>,
    current: &Configuration,
    b: &Configuration,
    moved: bool,
    rng: &mut ChaCha8Rng,
) -> Option<Vec<Segment>> {
    // The fingers that already hold `b`'s contacts take `b`'s joints at the end of the
    // transfer that brought them there (a no-op for closed-form fingers).
    let mut settled = current.clone();
    if moved {
        let transfer = segments.last_mut().expect("moved");
        if local.settle(scratch, transfer, b).is_some() {
            settled = transfer.configurations.last().expect("a transfer has samples").clone();
        }
    }
    if let Ok(last) = local.regrasps(scratch, &settled, b, rng) {
        if ends_on(&last, b) && (!last.is_empty() || ends_on(segments, b)) {
            return Some(last);
        }
    }
    if !moved {
        return None;
    }
    let half = halfway_back(segments.last().expect("moved"));
    let station = segments.last().expect("moved").configurations[half].clone();
    let mut regrasped = b.clone();
    regrasped.object_pose = station.object_pose;
    let world = local.world;
    world.place_holding_fingers(&mut regrasped).ok()?;
    world.check_as(&regrasped, scratch, Check::at_free_pose(Stability::AnyFingerMayLift)).ok()?;
    let mut last = local.regrasps(scratch, &station, &regrasped, rng).ok()?;
    let start = last.last().and_then(|s| s.configurations.last()).unwrap_or(&station).clone();
    last.extend(local.transfer_onto(scratch, &start, b, rng)?);
    cut_last_transfer(segments, half);
    Some(last)
}

/// Where the gait regrasps `finger` of `current` (its pose at parameter `at` of the GS_n path
/// from `a` to `b`): onto the path's contacts ahead ([`GAIT_LOOKAHEAD`]), farthest first,
/// leaving out the contact it holds ([`super::landing`] then picks among them).
fn targets_ahead(
    local: &LocalPlanner,
    a: &Configuration,
    b: &Configuration,
    current: &Configuration,
    finger: usize,
    at: Real,
) -> Vec<SurfacePoint> {
    let world = local.world;
    GAIT_LOOKAHEAD
        .iter()
        .filter_map(|ahead| {
            configuration_at(&world.surface, a, b, PathKind::Gsn, at + (1.0 - at) * ahead).contacts[finger]
        })
        .filter(|target| !current.contacts[finger].is_some_and(|c| (c.point - target.point).norm() < 1e-9))
        .collect()
}

/// Algorithm 5 on the piece from `a` to `b`. `stuck` is the finger that had no clearance in
/// the piece this one halves, when this is its first half (same start `a`): a finger stuck
/// twice in a row near `a` stays stuck down to epsilon (halving keeps the same start), so
/// the piece fails at once.
fn split(
    local: &LocalPlanner,
    scratch: &mut Scratch,
    a: &Configuration,
    b: &Configuration,
    rng: &mut ChaCha8Rng,
    depth: usize,
    stuck: Option<usize>,
) -> Option<Vec<Segment>> {
    if past(local.deadline) {
        return None;
    }
    let blocked = match local.transfer_then_regrasp(scratch, a, b, rng) {
        Ok(segments) => return Some(segments),
        Err(blocked) => blocked,
    };
    let world = local.world;
    if depth >= MAX_DEPTH || gsn_distance(local, a, b) < DECOMPOSITION_EPSILON {
        return None;
    }
    let blocker = match blocked {
        Blocked::NoClearance(finger) if stuck == Some(finger) => return None,
        Blocked::NoClearance(finger) => Some(finger),
        Blocked::Other => None,
    };
    let mut mid = configuration_at(&world.surface, a, b, PathKind::Gsn, 0.5);
    world.place_and_check(&mut mid, scratch).ok()?;
    let mut first = split(local, scratch, a, &mid, rng, depth + 1, blocker)?;
    // The second half starts where the first ends: on `mid`'s joints.
    if !ends_on(&first, &mid) {
        return None;
    }
    first.extend(split(local, scratch, &mid, b, rng, depth + 1, None)?);
    Some(first)
}

/// The thesis splits while the poses differ by epsilon; a GS_n path may also slide the
/// contacts at a fixed pose, so the distance here adds the largest contact displacement
/// divided by the object's radius to the pose distance of eq. 3.11.
fn gsn_distance(local: &LocalPlanner, a: &Configuration, b: &Configuration) -> Real {
    let world = local.world;
    let slide = a
        .contacts
        .iter()
        .zip(&b.contacts)
        .filter_map(|(x, y)| Some((x.as_ref()?.point - y.as_ref()?.point).norm()))
        .fold(0.0, Real::max);
    world.metric.distance(&a.object_pose, &b.object_pose) + slide / world.surface.characteristic_length()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::manipulation::solution::{regrasp_count, SegmentKind};
    use crate::manipulation::GraspGenerator;
    use crate::manipulation::PlanningWorld;
    use crate::math::{rotation_from_rpy, Isometry3};
    use crate::path::{Invalid, Resolution};
    use crate::scene::Scene;
    use rand::SeedableRng;

    fn sphere() -> (Scene, PlanningWorld) {
        let scene =
            Scene::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/sphere.toml")).unwrap();
        let world = PlanningWorld::new(&scene);
        (scene, world)
    }

    /// Each segment starts where the one before ended, from `a` to `b`; transfers keep the
    /// grasp and regrasps the pose.
    fn assert_chain(segments: &[Segment], a: &Configuration, b: &Configuration) {
        let mut at = a.clone();
        for s in segments {
            let (first, last) = (&s.configurations[0], s.configurations.last().unwrap());
            assert_eq!(first.contacts, at.contacts);
            assert!((first.object_pose.translation.vector - at.object_pose.translation.vector).norm() < 1e-12);
            match s.kind {
                SegmentKind::Transfer => assert_eq!(last.contacts, first.contacts),
                SegmentKind::Regrasp { .. } => assert_eq!(last.object_pose, first.object_pose),
            }
            at = last.clone();
        }
        assert_eq!(at.contacts, b.contacts);
        assert!(at.object_pose.rotation.angle_to(&b.object_pose.rotation) < 1e-9);
    }

    #[test]
    fn the_gait_regrasps_less_than_algorithm_5_on_the_same_gsn_paths() {
        let (scene, world) = sphere();
        let mut scratch = Scratch::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut generator = GraspGenerator::new(&world);
        let start = scene.start.object_pose;
        let turned = Isometry3::from_parts(start.translation, rotation_from_rpy([0.8, 0.0, 0.0]) * start.rotation);
        let local = LocalPlanner::new(&world, Resolution::default(), None);
        let (mut by_gait, mut by_halving, mut pairs) = (0, 0, 0);
        while pairs < 6 {
            let Some(a) = generator.attempt_at(&start, &mut rng, &mut scratch) else { continue };
            let Some(b) = generator.attempt_at(&turned, &mut rng, &mut scratch) else { continue };
            local.regrasp_budget.set(REGRASPS_PER_EDGE);
            let Ok(gaited) = gait(&local, &mut scratch, &a, &b, &mut rng) else { continue };
            local.regrasp_budget.set(REGRASPS_PER_EDGE);
            let Some(halved) = split(&local, &mut scratch, &a, &b, &mut rng, 0, None) else { continue };
            assert_chain(&gaited, &a, &b);
            assert_chain(&halved, &a, &b);
            by_gait += regrasp_count(&gaited);
            by_halving += regrasp_count(&halved);
            pairs += 1;
        }
        // Measured: 28 regrasps against 212 over these six paths.
        assert!(3 * by_gait < by_halving, "gait {by_gait} regrasps, Algorithm 5 {by_halving}");
    }

    #[test]
    fn a_transfer_blocked_by_a_link_names_its_finger_and_the_object_s_own_block_none() {
        use crate::collision::{Body, Collision};
        let link = Body::Link { finger: 2, link: 1 };
        assert_eq!(Invalid::Collision(Collision { a: Body::Obstacle(0), b: link }).finger(), Some(2));
        assert_eq!(Invalid::Unreachable { finger: 3 }.finger(), Some(3));
        assert_eq!(Invalid::Collision(Collision { a: Body::Object, b: Body::Obstacle(0) }).finger(), None);
        assert_eq!(Invalid::Discontinuous.finger(), None);
    }
}
