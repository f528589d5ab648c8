//! Turning a GS_n path into transfer and regrasp paths (thesis 3.2.4, Algorithm 5): try a
//! transfer then regrasps; if that fails, split the GS_n path at its midpoint and recurse,
//! until the poses are closer than epsilon (then fail), or until a finger has twice in a
//! row no clearance to regrasp near the same start (beyond the thesis: halving again keeps
//! that start). Deterministic for a given path.

use rand_chacha::ChaCha8Rng;

use super::solution::Segment;
use super::transfer_regrasp::{Blocked, LocalPlanner};
use crate::config::Configuration;
use crate::math::Real;
use crate::path::{interpolate::configuration_at, PathKind, Scratch};

/// GS_n distance (`gsn_distance`) below which Algorithm 5 stops splitting.
pub const DECOMPOSITION_EPSILON: Real = 2e-3;
/// Deepest recursion (2^depth pieces at most).
const MAX_DEPTH: usize = 14;

/// Regrasp plannings one GS_n edge's decomposition may use before the edge is given up
/// (and dropped from the graph by the solver).
pub const REGRASPS_PER_EDGE: usize = 400;

/// Decomposes the GS_n path from `a` to `b` into segments, or `None`.
pub fn decompose(local: &LocalPlanner, scratch: &mut Scratch, a: &Configuration, b: &Configuration, rng: &mut ChaCha8Rng) -> Option<Vec<Segment>> {
    let saved = local.regrasp_budget.replace(REGRASPS_PER_EDGE);
    let result = split(local, scratch, a, b, rng, 0, None);
    local.regrasp_budget.set(saved);
    result
}

/// Algorithm 5 on the piece from `a` to `b`. `stuck` is the finger that had no clearance in
/// the piece this one halves, when this is its first half (same start `a`): a finger stuck
/// twice in a row near `a` stays stuck down to epsilon (over seeds 0-19 of the bundled
/// scenes, 34 such pieces, none decomposed), so the piece fails at once.
fn split(local: &LocalPlanner, scratch: &mut Scratch, a: &Configuration, b: &Configuration, rng: &mut ChaCha8Rng, depth: usize, stuck: Option<usize>) -> Option<Vec<Segment>> {
    if local.deadline.is_some_and(|d| std::time::Instant::now() >= d) {
        return None;
    }
    let blocked = match local.transfer_then_regrasp_or_blocker(scratch, a, b, rng) {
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

