//! How good a plan is, beyond being valid: its regrasps (the slowest and riskiest act of a
//! real hand, thesis 5.3), its motion, its execution time under the hand's joint limits
//! ([`super::timing`]), and a lower bound on the regrasps any plan along the same object
//! path needs, to measure the planner's regrasps against.
//!
//! **The regrasp bound.** A finger that holds the object keeps one object point under its
//! fingertip (fixed contacts, 2.1.1); it can hold point `c` at object pose `P` only if its
//! fingertip centre `P (c + r n_c)` is reachable by its inverse kinematics within its joint
//! limits. Along the object path, each object point is therefore holdable over runs of
//! poses, and a finger that must hold the object throughout the path (as every finger does
//! in GS_n, while the object moves) must switch points, by a regrasp at a pose where it can
//! hold both, whenever its point leaves its workspace. Holding each point as long as it can,
//! then switching to the point that can be held farthest (greedy interval covering), gives
//! the fewest switches for that finger; the bound is the sum over fingers. It ignores every
//! other constraint (stability of the other fingers, collisions, the hemisphere facing the
//! object, the fixed start and goal grasps), each of which can only add regrasps, so it is a
//! floor. A finger allowed to be free while the object moves would need at most one regrasp
//! (let go, land at the end), which bounds nothing: plans where a finger is free during a
//! transfer (a hand with more fingers than a grasp needs) are not bounded by it, nor are
//! plans with rolling contacts, whose contact points move on the object.
//!
//! The candidate points are the [`surface_samples`] the reach map uses and every point the
//! finger holds in the solution (so the solution's own holds are among the candidates); the
//! poses are the path's, one wherever the object has moved 2 mm or turned 0.02 rad since the
//! last, and the last. Fewer poses than the path's only drop constraints: the bound stays a
//! floor, and the path's own holds stay feasible, so no plan's regrasps fall below it.

use serde::Serialize;

use super::sampling::reach::surface_samples;
use super::solution::{Segment, SegmentKind};
use super::timing::time_stamps;
use crate::config::pose::rotation_angle;
use crate::geometry::SurfacePoint;
use crate::math::{Isometry3, Point3, Real};
use crate::path::World;

/// Object translation (m) beyond which a pose of the path is a pose of the bound.
pub const BOUND_POSE_TRANSLATION: Real = 2e-3;
/// Object rotation (rad) beyond which a pose of the path is a pose of the bound.
pub const BOUND_POSE_ROTATION: Real = 0.02;

/// The measures of one solution.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Quality {
    /// Regrasp segments.
    pub regrasps: usize,
    /// Transfer segments.
    pub transfers: usize,
    /// Waypoints of the trajectory.
    pub waypoints: usize,
    /// Object path length (eq. 3.9-3.11 metric, summed over waypoints).
    pub object_path_length: Real,
    /// The object's translation, summed over waypoints (m).
    pub object_translation_m: Real,
    /// The object's rotation angle, summed over waypoints (rad).
    pub object_rotation_rad: Real,
    /// The fingertip centres' path lengths in the world, summed over fingers (m).
    pub fingertip_travel_m: Real,
    /// Time of the last waypoint under the hand's joint limits (s).
    pub execution_time_s: Real,
    /// Regrasps per finger.
    pub regrasps_per_finger: Vec<usize>,
    /// The fewest regrasps any plan along the same object path needs (the module's bound).
    pub regrasp_bound: usize,
    /// That bound per finger.
    pub regrasp_bound_per_finger: Vec<usize>,
    /// `regrasps / regrasp_bound`; absent when the bound is 0.
    pub regrasp_ratio: Option<Real>,
}

/// The measures of a path (`segments` of a solution) in `world`.
#[must_use]
pub fn measure(world: &World, segments: &[Segment]) -> Quality {
    let configurations: Vec<_> = segments.iter().flat_map(|s| &s.configurations).collect();
    let mut q = Quality {
        transfers: segments.iter().filter(|s| s.kind == SegmentKind::Transfer).count(),
        waypoints: configurations.len(),
        ..Quality::default()
    };
    q.regrasps = segments.len() - q.transfers;
    q.regrasps_per_finger = vec![0; world.finger_count()];
    for s in segments {
        if let SegmentKind::Regrasp { finger } = s.kind {
            q.regrasps_per_finger[finger] += 1;
        }
    }
    for w in configurations.windows(2) {
        let (a, b) = (&w[0].object_pose, &w[1].object_pose);
        q.object_path_length += world.metric.distance(a, b);
        q.object_translation_m += (b.translation.vector - a.translation.vector).norm();
        q.object_rotation_rad += rotation_angle(&a.rotation, &b.rotation);
        for (f, finger) in world.hand.fingers.iter().enumerate() {
            let ta = finger.tip_centre(world.finger_joints(&w[0].joints, f));
            let tb = finger.tip_centre(world.finger_joints(&w[1].joints, f));
            q.fingertip_travel_m += (tb - ta).norm();
        }
    }
    q.execution_time_s = time_stamps(world, segments).last().copied().unwrap_or(0.0);
    q.regrasp_bound_per_finger = regrasp_bound(world, segments);
    q.regrasp_bound = q.regrasp_bound_per_finger.iter().sum();
    q.regrasp_ratio = (q.regrasp_bound > 0).then(|| q.regrasps as Real / q.regrasp_bound as Real);
    q
}

/// The object poses of the bound: the path's first, then each one the object has moved
/// [`BOUND_POSE_TRANSLATION`] or turned [`BOUND_POSE_ROTATION`] from the last kept, and the
/// path's last.
#[must_use]
pub fn bound_poses(segments: &[Segment]) -> Vec<Isometry3> {
    let mut poses: Vec<Isometry3> = Vec::new();
    let mut last = None;
    for c in segments.iter().flat_map(|s| &s.configurations) {
        let p = c.object_pose;
        last = Some(p);
        let keep = poses.last().is_none_or(|k| {
            (p.translation.vector - k.translation.vector).norm() >= BOUND_POSE_TRANSLATION
                || rotation_angle(&p.rotation, &k.rotation) >= BOUND_POSE_ROTATION
        });
        if keep {
            poses.push(p);
        }
    }
    if let Some(p) = last {
        if poses.last() != Some(&p) {
            poses.push(p);
        }
    }
    poses
}

/// The fewest regrasps of each finger along the object path of `segments` (see the module).
#[must_use]
pub fn regrasp_bound(world: &World, segments: &[Segment]) -> Vec<usize> {
    let poses = bound_poses(segments);
    let samples = surface_samples(world);
    (0..world.finger_count())
        .map(|f| {
            let mut candidates = samples.clone();
            for c in segments.iter().flat_map(|s| &s.configurations) {
                if let Some(p) = c.contacts[f] {
                    if candidates.last().is_none_or(|l| l.point != p.point) {
                        candidates.push(p);
                    }
                }
            }
            finger_bound(world, f, &poses, &candidates)
        })
        .collect()
}

/// The fewest switches of finger `f` between `candidates` along `poses` (greedy interval
/// covering: hold the candidate whose run of holdable poses from here reaches farthest).
pub fn finger_bound(world: &World, f: usize, poses: &[Isometry3], candidates: &[SurfacePoint]) -> usize {
    let finger = &world.hand.fingers[f];
    let (centre, radius) = finger.reach_sphere();
    let tips: Vec<Point3> = candidates.iter().map(|c| c.above(finger.tip_radius)).collect();
    let mut q = finger.mid_range();
    let holdable = |c: usize, k: usize| {
        let target = poses[k] * tips[c];
        (target - centre).norm() <= radius && finger.inverse(&target, &mut q)
    };
    fewest_switches(candidates.len(), poses.len(), holdable)
}

/// The fewest switches between `candidates` points over `poses` poses when point `c` can
/// be held at pose `k` iff `holdable(c, k)`, a switch is made at a pose where both points
/// can be held, and a point is held at every pose where one can be: from the first pose
/// where some point can be held, hold the one whose run of holdable poses reaches farthest,
/// switch at its run's end, and so on (greedy interval covering, optimal). Where no point
/// held at a pose can be held at the next, the finger must take another there: one switch.
pub fn fewest_switches(candidates: usize, poses: usize, mut holdable: impl FnMut(usize, usize) -> bool) -> usize {
    // Per candidate, the last run of holdable poses found: (first, last).
    let mut runs: Vec<Option<(usize, usize)>> = vec![None; candidates];
    let Some(last) = poses.checked_sub(1) else { return 0 };
    let mut at = 0;
    let mut holds = 0usize;
    // The last pose of the last hold counted.
    let mut held_to: Option<usize> = None;
    loop {
        let mut best: Option<usize> = None;
        for (c, run) in runs.iter_mut().enumerate() {
            let end = match *run {
                Some((a, e)) if a <= at && at <= e => e,
                _ => {
                    if !holdable(c, at) {
                        continue;
                    }
                    let mut e = at;
                    while e < last && holdable(c, e + 1) {
                        e += 1;
                    }
                    *run = Some((at, e));
                    e
                }
            };
            best = Some(best.map_or(end, |b| b.max(end)));
            if end >= last {
                // No point can reach farther: the rest need not be walked.
                break;
            }
        }
        match best {
            // No point reaches past this pose, where the last hold ends: that hold is kept,
            // and the next one, from the next pose, is a switch.
            Some(end) if end == at && held_to == Some(at) && at < last => at += 1,
            Some(end) => {
                holds += 1;
                held_to = Some(end);
                if end >= last {
                    break;
                }
                // The switch is at `end`, the last pose the point can be held at.
                at = if end > at { end } else { at + 1 };
            }
            // No point holdable here (never after a hold, which is holdable where it ends).
            None if at >= last => break,
            None => at += 1,
        }
    }
    holds.saturating_sub(1)
}

#[cfg(test)]
mod tests {
    use super::fewest_switches;

    /// `fewest_switches` over runs given as inclusive pose ranges per candidate.
    fn switches(runs: &[&[(usize, usize)]], poses: usize) -> usize {
        fewest_switches(runs.len(), poses, |c, k| runs[c].iter().any(|&(a, b)| a <= k && k <= b))
    }

    #[test]
    fn greedy_interval_covering_by_hand() {
        // One point held all along: no switch.
        assert_eq!(switches(&[&[(0, 9)]], 10), 0);
        // 0-4, then at 4 the run reaching farthest (3-8 rather than 2-6), then 7-9: two.
        assert_eq!(switches(&[&[(0, 4)], &[(3, 8)], &[(2, 6)], &[(7, 9)]], 10), 2);
        // Holding 0-6 first (not 0-4) saves nothing here: 0-6 then 6-9 is one switch.
        assert_eq!(switches(&[&[(0, 4)], &[(0, 6)], &[(6, 9)], &[(3, 8)]], 10), 1);
        // A point holdable in two runs: each run is a hold of its own.
        assert_eq!(switches(&[&[(0, 3), (6, 9)], &[(3, 6)]], 10), 2);
        // Runs that do not overlap: the finger must take another point at the next pose.
        assert_eq!(switches(&[&[(0, 4)], &[(5, 9)]], 10), 1);
        // Nothing holdable at the start: the first hold is where one is.
        assert_eq!(switches(&[&[(3, 9)]], 10), 0);
        assert_eq!(switches(&[], 10), 0);
        assert_eq!(switches(&[&[(0, 0)]], 0), 0);
    }
}
