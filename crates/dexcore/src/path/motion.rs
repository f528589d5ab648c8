//! Validity of a path at a stated resolution (OMPL's motion validator): every sample is a
//! valid configuration, and the last valid one is returned when the path is blocked.

use super::interpolate::{configuration_at, PathKind};
use super::world::{Check, Invalid, ObjectPose, Scratch, Stability, World};
use crate::config::{interpolate_pose, pose::rotation_angle, Configuration};
use crate::contact::rolling;
use crate::math::{Isometry3, Real};
use crate::planner::bisection_order;

/// Largest steps between checked samples. The defaults are half the continuity limits of the
/// trajectory format (2 mm, 0.02 rad), so checked samples can be written as waypoints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resolution {
    /// Object translation and contact displacement per step (m).
    pub position: Real,
    /// Object rotation per step (rad).
    pub rotation: Real,
    /// Joint change per step (rad).
    pub joint: Real,
}

impl Default for Resolution {
    fn default() -> Self {
        Resolution { position: 1e-3, rotation: 0.01, joint: 0.01 }
    }
}

/// Above this many resolution steps of joint motion between two samples the motion is not
/// continuous enough (an IK branch switch, a singularity, or faster than the trajectory
/// format's 0.02 rad per waypoint).
const JOINT_JUMP_FACTOR: Real = 2.0;
/// Above this many position steps of contact motion between samples, the projection onto a
/// non-convex surface has jumped.
const CONTACT_JUMP_FACTOR: Real = 4.0;

/// Outcome of checking a path.
#[derive(Clone, Debug)]
pub enum Motion {
    /// Every sample is valid.
    Valid,
    /// The sample after `last_valid` is not.
    Blocked {
        /// The last valid configuration (the start when the first step fails).
        last_valid: Configuration,
        /// Its path parameter in [0, 1).
        fraction: Real,
        /// Why the next sample is invalid.
        reason: Option<Invalid>,
    },
}

/// Steps (not rounded) that keep the object's motion from pose `a` to pose `b` under `res`.
#[must_use]
pub fn pose_steps(world: &World, a: &Isometry3, b: &Isometry3, res: &Resolution) -> Real {
    let dx = (a.translation.vector - b.translation.vector).norm();
    let dr = rotation_angle(&a.rotation, &b.rotation);
    // The surface points of a rotating object also travel in the world: one object radius
    // per radian of rotation at most.
    (dx / res.position).max(dr / res.rotation).max(dr * world.surface.characteristic_length() / res.position)
}

/// Number of steps that keeps every step of the `kind` path from `a` to `b` under `res`.
#[must_use]
pub fn steps(world: &World, a: &Configuration, b: &Configuration, kind: PathKind, res: &Resolution) -> usize {
    let mut n = pose_steps(world, &a.object_pose, &b.object_pose, res);
    if kind == PathKind::Gsn {
        for (ca, cb) in a.contacts.iter().zip(&b.contacts) {
            if let (Some(ca), Some(cb)) = (ca, cb) {
                n = n.max((ca.point - cb.point).norm() / res.position);
            }
        }
    }
    let dq = a.joints.iter().zip(&b.joints).map(|(x, y)| (x - y).abs()).fold(0.0, Real::max);
    n = n.max(dq / res.joint);
    (n.ceil() as usize).max(1)
}

/// Checks the `kind` path from `a` (assumed valid) to `b`, sample by sample from `a`, and
/// returns the last valid configuration when it is blocked (RRT rebound, Algorithm 4).
#[must_use]
pub fn check_motion(
    world: &World,
    scratch: &mut Scratch,
    a: &Configuration,
    b: &Configuration,
    kind: PathKind,
    res: &Resolution,
) -> Motion {
    walk(world, scratch, a, b, kind, res, |_| ())
}

/// Samples of a GS_n path, in bisection order, whose holding fingers [`gsn_path_is_valid`]
/// places by IK before walking it. Most GS_n visibility checks are blocked by a finger out of
/// reach, usually after walking part of the path with every check (stability, collision) at
/// each sample; a few IK solves find most of those first (more samples cost more than they
/// save, by instruction counts).
pub const REACH_PRESCREEN_SAMPLES: usize = 4;

/// Whether the GS_n path from `a` to `b` is valid at resolution `res`: as
/// [`check_motion`] returning [`Motion::Valid`], with the same answer, only sooner when some
/// holding finger cannot reach its contact. The walk places every sample's fingers by IK;
/// where each finger's IK is closed form its answer depends on the sample alone (not on the
/// previous sample's joints), so a sample out of reach found first, at a few samples in
/// bisection order, already blocks the walk.
#[must_use]
pub fn gsn_path_is_valid(
    world: &World,
    scratch: &mut Scratch,
    a: &Configuration,
    b: &Configuration,
    res: &Resolution,
) -> bool {
    reach_prescreen(world, a, b, res) && matches!(check_motion(world, scratch, a, b, PathKind::Gsn, res), Motion::Valid)
}

/// False when some of [`REACH_PRESCREEN_SAMPLES`] samples of the GS_n path, at the walk's
/// own parameters, has a holding finger without an IK solution (always true for a hand with
/// a numerical IK, whose solutions depend on where they start).
fn reach_prescreen(world: &World, a: &Configuration, b: &Configuration, res: &Resolution) -> bool {
    if !world.hand.fingers.iter().all(|f| f.ik.is_closed_form()) {
        return true;
    }
    let n = steps(world, a, b, PathKind::Gsn, res);
    bisection_order(n).into_iter().filter(|&i| i < n).take(REACH_PRESCREEN_SAMPLES).all(|i| {
        let mut q = configuration_at(&world.surface, a, b, PathKind::Gsn, i as Real / n as Real);
        world.place_holding_fingers(&mut q).is_ok()
    })
}

/// The samples of a valid path at resolution `res`, `a` first and `b` last, with their
/// joints solved (the waypoints of a trajectory); `None` when the path is blocked.
#[must_use]
pub fn sample_motion(
    world: &World,
    scratch: &mut Scratch,
    a: &Configuration,
    b: &Configuration,
    kind: PathKind,
    res: &Resolution,
) -> Option<Vec<Configuration>> {
    let mut out = vec![a.clone()];
    match walk(world, scratch, a, b, kind, res, |c| out.push(c.clone())) {
        Motion::Valid => Some(out),
        Motion::Blocked { .. } => None,
    }
}

/// The samples of the `kind` path from `a` toward `b` at resolution `res`, `a` first, up to
/// the last valid one, with its path parameter (1 when `b` is reached): a transfer as far as
/// it goes.
#[must_use]
pub fn sample_until_blocked(
    world: &World,
    scratch: &mut Scratch,
    a: &Configuration,
    b: &Configuration,
    kind: PathKind,
    res: &Resolution,
) -> (Vec<Configuration>, Real) {
    let (out, fraction, _) = sample_until_blocked_by(world, scratch, a, b, kind, res);
    (out, fraction)
}

/// [`sample_until_blocked`], and why the sample after the last valid one is invalid (`None`
/// when `b` is reached).
#[must_use]
pub fn sample_until_blocked_by(
    world: &World,
    scratch: &mut Scratch,
    a: &Configuration,
    b: &Configuration,
    kind: PathKind,
    res: &Resolution,
) -> (Vec<Configuration>, Real, Option<Invalid>) {
    let mut out = vec![a.clone()];
    match walk(world, scratch, a, b, kind, res, |c| out.push(c.clone())) {
        Motion::Valid => (out, 1.0, None),
        Motion::Blocked { fraction, reason, .. } => (out, fraction, reason),
    }
}

/// Joints closer than this (rad) are the same posture: 2e4 times under the trajectory
/// format's joint step, and above what a closed-form IK gives for two object poses equal to
/// rounding (near the straight finger, where its arc cosine turns a 1e-16 change of the
/// target into 1e-8 rad).
pub const SAME_JOINTS: Real = 1e-6;

/// Whether two joint vectors are the same posture ([`SAME_JOINTS`]).
#[must_use]
pub fn same_joints(a: &[Real], b: &[Real]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= SAME_JOINTS)
}

/// Moves the fingers of `from` to `joints` with the object and every contact fixed: the
/// self-motion of fingers with more joints than their contact needs (thesis 2.1.3's
/// redundant chains), from one solution of their IK to another. `joints` must place every
/// holding finger on its contact of `from`. Samples along the straight line between the two
/// joint vectors, each holding finger projected back onto its contact by IK warm-started
/// there (the nearest solution), every sample checked as a configuration (limits, the
/// hand's collisions) and against the trajectory format's joint step; the last sample is
/// `joints` exactly. Returns the samples after `from` (none when the joints already agree),
/// or `None` when the motion is blocked.
#[must_use]
pub fn repose(
    world: &World,
    scratch: &mut Scratch,
    from: &Configuration,
    joints: &[Real],
    res: &Resolution,
) -> Option<Vec<Configuration>> {
    if same_joints(&from.joints, joints) {
        return Some(Vec::new());
    }
    let dq = from.joints.iter().zip(joints).map(|(x, y)| (x - y).abs()).fold(0.0, Real::max);
    let n = ((dq / res.joint).ceil() as usize).max(1);
    // Contacts and pose are `from`'s: the grasp's stability is known, the pose free.
    let check = Check::at_free_pose(Stability::Known(true));
    let mut out: Vec<Configuration> = Vec::with_capacity(n);
    for i in 1..=n {
        let mut next = from.clone();
        if i == n {
            next.joints.copy_from_slice(joints);
        } else {
            let s = i as Real / n as Real;
            for (q, (x, y)) in next.joints.iter_mut().zip(from.joints.iter().zip(joints)) {
                *q = x + (y - x) * s;
            }
            world.place_holding_fingers(&mut next).ok()?;
        }
        world.check_as(&next, scratch, check).ok()?;
        continuity(out.last().unwrap_or(from), &next, res).ok()?;
        out.push(next);
    }
    Some(out)
}

/// Halvings of one step allowed when the joints move faster than the resolution.
const MAX_STEP_SPLITS: usize = 5;

/// Walks the path sample by sample, handing each valid sample after `a` to `visit`.
fn walk(
    world: &World,
    scratch: &mut Scratch,
    a: &Configuration,
    b: &Configuration,
    kind: PathKind,
    res: &Resolution,
    mut visit: impl FnMut(&Configuration),
) -> Motion {
    let n = steps(world, a, b, kind, res);
    let mut walker = Walker { world, a, b, kind, res, previous: a.clone(), at: 0.0, stable: None };
    for i in 1..=n {
        if let Err(reason) = walker.reach(scratch, i as Real / n as Real, 0, &mut visit) {
            return Motion::Blocked { last_valid: walker.previous, fraction: walker.at, reason: Some(reason) };
        }
    }
    Motion::Valid
}

/// The state of a walk along a path: the last valid sample and its parameter.
struct Walker<'a> {
    world: &'a World,
    a: &'a Configuration,
    b: &'a Configuration,
    kind: PathKind,
    res: &'a Resolution,
    previous: Configuration,
    at: Real,
    /// The stability of the grasp, once tested, on a path whose contacts do not change.
    stable: Option<bool>,
}

impl Walker<'_> {
    /// Advances from the last valid sample to parameter `s`, halving the step (up to
    /// [`MAX_STEP_SPLITS`] times) where the joints would move faster than the resolution.
    fn reach(
        &mut self,
        scratch: &mut Scratch,
        s: Real,
        depth: usize,
        visit: &mut impl FnMut(&Configuration),
    ) -> Result<(), Invalid> {
        let mut next = configuration_at(&self.world.surface, self.a, self.b, self.kind, s);
        if !matches!(self.kind, PathKind::Regrasp { .. }) {
            // Holding fingers follow by IK, warm-started from the previous sample.
            next.joints.clone_from(&self.previous.joints);
        }
        let rolling = self.world.rolling && self.kind == PathKind::Transfer;
        if rolling {
            // Thesis Algorithm 7: the contacts roll from the previous sample's; the grasp
            // changes, so its stability is tested at every sample (5.2.2.2).
            next = self.world.roll(&self.previous, &next.object_pose)?;
            self.world.check(&next, scratch)?;
        } else if self.kind == PathKind::Gsn {
            self.world.place_and_check(&mut next, scratch)?;
        } else {
            // The contacts are `a`'s at every sample: their stability is tested once.
            let stable = *self.stable.get_or_insert_with(|| self.world.is_stable(&next, scratch));
            self.world.place_and_check_as(
                &mut next,
                scratch,
                Check { stability: Stability::Known(stable), object: ObjectPose::Test },
            )?;
        }
        self.object_free_halfway(&next)?;
        let continuous = continuity(&self.previous, &next, self.res).and_then(|()| {
            if rolling && self.world.contact_step(&self.previous, &next) > rolling::ROLLING_CONTACT_STEP {
                Err(Invalid::Discontinuous)
            } else {
                Ok(())
            }
        });
        match continuous {
            Ok(()) => {
                visit(&next);
                self.previous = next;
                self.at = s;
                Ok(())
            }
            Err(_) if depth < MAX_STEP_SPLITS => {
                let mid = 0.5 * (self.at + s);
                self.reach(scratch, mid, depth + 1, visit)?;
                self.reach(scratch, s, depth + 1, visit)
            }
            Err(e) => Err(e),
        }
    }

    /// The object halfway from the last valid sample to `next` is free of the palm and the
    /// obstacles too: the trajectory checker tests there, and an object moving a millimetre
    /// per step past an edge can touch it between two free samples.
    fn object_free_halfway(&self, next: &Configuration) -> Result<(), Invalid> {
        if matches!(self.kind, PathKind::Regrasp { .. }) {
            return Ok(());
        }
        let mid = interpolate_pose(&self.previous.object_pose, &next.object_pose, 0.5);
        self.world.checker.check_object(&mid).map_or(Ok(()), |c| Err(Invalid::Collision(c)))
    }
}

/// Rejects a step where IK or projection jumped.
fn continuity(previous: &Configuration, next: &Configuration, res: &Resolution) -> Result<(), Invalid> {
    let dq = previous.joints.iter().zip(&next.joints).map(|(x, y)| (x - y).abs()).fold(0.0, Real::max);
    if dq > JOINT_JUMP_FACTOR * res.joint {
        return Err(Invalid::Discontinuous);
    }
    for (ca, cb) in previous.contacts.iter().zip(&next.contacts) {
        if let (Some(ca), Some(cb)) = (ca, cb) {
            if (ca.point - cb.point).norm() > CONTACT_JUMP_FACTOR * res.position {
                return Err(Invalid::Discontinuous);
            }
        }
    }
    Ok(())
}
