//! The finger sets of the general method (thesis 3.4.2-3.4.3): for a hand of n fingers and
//! grasps of k, one world per set of k fingers, in which the other fingers rest.
//!
//! A resting finger does not touch the object, and the palm is fixed (the object moves, not
//! the hand), so in the world of a set it is a fixed body: its links, at its resting
//! posture, become capsule obstacles, and the hand of that world has the set's fingers
//! only. Every sampler, graph and local method of the GS_n method then works in it
//! unchanged (3.4.2: "l'exploration de chacun des GS_k peut se faire de la même façon que
//! la méthode de la partie 3.2 explore GS_n"), and its configurations map back to the whole
//! hand by giving the resting fingers their postures.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use parry3d_f64::query::{self, PointQuery};
use parry3d_f64::shape::Capsule;

use crate::config::Configuration;
use crate::geometry::{BodyShape, ShapeKind};
use crate::kinematics::{Finger, Hand, HandBody};
use crate::manipulation::solution::{Segment, SegmentKind};
use crate::manipulation::PlanningWorld;
use crate::math::{Isometry3, Point3, Real, UnitQuaternion, Vector3};
use crate::scene::{Method, Scene};

/// Joint samples tried for a finger's resting posture (fixed stream: the same posture on
/// every run).
const REST_SAMPLES: usize = 512;
/// Seed of the resting-posture samples.
const REST_SEED: u64 = 0x7e57;
/// Clearance a resting finger keeps from the palm, the obstacles and the other resting
/// fingers (m).
const REST_CLEARANCE: Real = 2e-3;

/// The sets of `k` of `n` fingers, in lexicographic order.
#[must_use]
pub fn finger_sets(n: usize, k: usize) -> Vec<Vec<usize>> {
    fn extend(n: usize, k: usize, from: usize, set: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        if set.len() == k {
            out.push(set.clone());
            return;
        }
        for f in from..n {
            set.push(f);
            extend(n, k, f + 1, set, out);
            set.pop();
        }
    }
    let mut out = Vec::new();
    extend(n, k, 0, &mut Vec::new(), &mut out);
    out
}

/// Each finger's resting posture: within its limits, clear of the palm, the obstacles and
/// the fingers rested before it, and as far as the samples go from the object at the start
/// and goal poses (the largest smallest distance of its links to the object's bounding
/// ball). Chosen once per scene, from a fixed stream.
#[must_use]
pub fn resting_postures(world: &PlanningWorld, scene: &Scene) -> Vec<Vec<Real>> {
    // The object as its bounding ball (about the object frame's origin) at the start and
    // goal poses.
    let object_radius = scene.object.body.bounding_radius;
    let centres = [scene.start.object_pose * Point3::origin(), scene.goal.object_pose * Point3::origin()];
    let mut rested: Vec<(Capsule, Isometry3)> = Vec::new();
    let mut out = Vec::new();
    for (f, finger) in world.hand.fingers.iter().enumerate() {
        let mut rng = ChaCha8Rng::seed_from_u64(REST_SEED);
        rng.set_stream(f as u64);
        let mut best: Option<(Real, Vec<Real>)> = None;
        let mut q = vec![0.0; finger.dof()];
        let mut links = vec![Isometry3::identity(); finger.links.len()];
        for sample in 0..REST_SAMPLES {
            if sample == 0 {
                // The middle of every joint range first: a fair posture when all else ties.
                for (v, j) in q.iter_mut().zip(&finger.joints) {
                    *v = 0.5 * (j.limits[0] + j.limits[1]);
                }
            } else {
                finger.sample_joints(&mut rng, &mut q);
            }
            finger.forward(&q, &mut links);
            let capsules = link_capsules(finger, &links);
            let clear_of_statics = capsules.iter().enumerate().all(|(l, (c, pose))| {
                let palm_tested = l > 0 && !world.hand.excluded(HandBody::Palm, HandBody::Link { finger: f, link: l });
                let palm = &world.hand.palm;
                (!palm_tested || apart(c, pose, &palm.shape, &palm.pose))
                    && scene.obstacles.iter().all(|(o, o_pose)| apart(c, pose, o, o_pose))
                    && rested
                        .iter()
                        .all(|(r, r_pose)| query::distance(pose, c, r_pose, r).is_ok_and(|d| d > REST_CLEARANCE))
            });
            if !clear_of_statics {
                continue;
            }
            let score = centres
                .iter()
                .flat_map(|c| capsules.iter().map(move |(capsule, pose)| (c, capsule, pose)))
                .map(|(c, capsule, pose)| {
                    let local = pose.inverse_transform_point(c);
                    capsule.segment.distance_to_local_point(&local, true) - capsule.radius - object_radius
                })
                .fold(Real::INFINITY, Real::min);
            if best.as_ref().is_none_or(|(b, _)| score > *b) {
                best = Some((score, q.clone()));
            }
        }
        let q = best.map_or_else(|| vec![0.0; finger.dof()], |(_, q)| q);
        finger.forward(&q, &mut links);
        rested.extend(link_capsules(finger, &links));
        out.push(q);
    }
    out
}

/// Whether a capsule at `pose` keeps [`REST_CLEARANCE`] from a body.
fn apart(c: &Capsule, pose: &Isometry3, body: &BodyShape, body_pose: &Isometry3) -> bool {
    query::distance(pose, c, &(body_pose * body.local_pose), &*body.shape).is_ok_and(|d| d > REST_CLEARANCE)
}

/// A finger's links as parry capsules in their link frames, with the link poses.
fn link_capsules(finger: &Finger, link_poses: &[Isometry3]) -> Vec<(Capsule, Isometry3)> {
    finger.links.iter().zip(link_poses).map(|(l, pose)| (Capsule::new(l.a, l.b, l.radius), *pose)).collect()
}

/// A capsule obstacle for a link between `a` and `b` (world frame): our capsules run along
/// z about their centre.
fn capsule_obstacle(a: &Point3, b: &Point3, radius: Real) -> Option<(BodyShape, Isometry3)> {
    let axis = b - a;
    let half_height = 0.5 * axis.norm();
    let rotation = UnitQuaternion::rotation_between(&Vector3::z(), &axis)
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
    let rotation = if half_height > 0.0 { rotation } else { UnitQuaternion::identity() };
    let centre = nalgebra::center(a, b);
    let shape = BodyShape::new(ShapeKind::Capsule { radius, half_height }, 1e-4).ok()?;
    Some((shape, Isometry3::from_parts(centre.coords.into(), rotation)))
}

/// One finger set: its fingers (indices of the whole hand), its world, and the resting
/// postures of the others.
pub struct FingerSet {
    /// The set's fingers, in hand order.
    pub fingers: Vec<usize>,
    /// The scene of the set: the set's fingers, the others as obstacles.
    pub scene: Scene,
    /// Its world.
    pub world: PlanningWorld,
    /// Every finger's resting posture (the whole hand's, by finger).
    rest: Vec<Vec<Real>>,
    /// The whole hand's joint offsets and count.
    offsets: Vec<usize>,
    dof: usize,
}

impl FingerSet {
    /// The set `fingers` of `scene`'s hand, the others resting at `rest`.
    #[must_use]
    pub fn new(scene: &Scene, full: &PlanningWorld, fingers: Vec<usize>, rest: &[Vec<Real>]) -> Self {
        let hand = &scene.hand;
        let index_in_set = |f: usize| fingers.iter().position(|&g| g == f);
        let mut obstacles = scene.obstacles.clone();
        let mut links = Vec::new();
        for (f, finger) in hand.fingers.iter().enumerate() {
            if index_in_set(f).is_some() {
                continue;
            }
            links.resize(finger.links.len(), Isometry3::identity());
            finger.forward(&rest[f], &mut links);
            for (l, pose) in finger.links.iter().zip(&links) {
                obstacles.extend(capsule_obstacle(&(pose * l.a), &(pose * l.b), l.radius));
            }
        }
        let remap = |b: HandBody| match b {
            HandBody::Palm => Some(HandBody::Palm),
            HandBody::Link { finger, link } => index_in_set(finger).map(|finger| HandBody::Link { finger, link }),
        };
        // A pair with a resting finger's link is dropped: that link is an obstacle now,
        // tested against every moving link (a false collision at worst, never a missed one).
        let exclusions = hand.exclusions.iter().filter_map(|[a, b]| Some([remap(*a)?, remap(*b)?])).collect();
        let sub_hand = Hand {
            name: format!(
                "{} ({})",
                hand.name,
                fingers.iter().map(|&f| hand.fingers[f].name.as_str()).collect::<Vec<_>>().join(", ")
            ),
            palm: hand.palm.clone(),
            fingers: fingers.iter().map(|&f| hand.fingers[f].clone()).collect(),
            dynamics: hand.dynamics,
            exclusions,
        };
        let mut sub = scene.clone();
        sub.hand = sub_hand;
        sub.obstacles = obstacles;
        sub.planner.method = Some(Method::Gsn);
        sub.planner.grasp_fingers = None;
        let world = PlanningWorld::new(&sub);
        for (i, &f) in fingers.iter().enumerate() {
            world.share_reach_table(i, full, f);
        }
        FingerSet {
            fingers,
            scene: sub,
            world,
            rest: rest.to_vec(),
            offsets: full.joint_offsets.clone(),
            dof: full.dof(),
        }
    }

    /// Whether finger `f` (of the whole hand) is in the set.
    #[must_use]
    pub fn holds_with(&self, f: usize) -> bool {
        self.fingers.contains(&f)
    }

    /// A configuration of the set's world as one of the whole hand: the resting fingers
    /// free at their postures.
    #[must_use]
    pub fn to_hand(&self, c: &Configuration) -> Configuration {
        let n = self.rest.len();
        let mut contacts = vec![None; n];
        let mut joints = vec![0.0; self.dof];
        for (f, rest) in self.rest.iter().enumerate() {
            joints[self.offsets[f]..self.offsets[f] + rest.len()].copy_from_slice(rest);
        }
        for (i, &f) in self.fingers.iter().enumerate() {
            contacts[f] = c.contacts[i];
            let o = self.world.joint_offsets[i];
            let dof = self.world.hand.fingers[i].dof();
            joints[self.offsets[f]..self.offsets[f] + dof].copy_from_slice(&c.joints[o..o + dof]);
        }
        Configuration { object_pose: c.object_pose, contacts, joints }
    }

    /// The set's segments as segments of the whole hand.
    #[must_use]
    pub fn segments_to_hand(&self, segments: Vec<Segment>) -> Vec<Segment> {
        segments
            .into_iter()
            .map(|s| Segment {
                kind: match s.kind {
                    SegmentKind::Transfer => SegmentKind::Transfer,
                    SegmentKind::Regrasp { finger } => SegmentKind::Regrasp { finger: self.fingers[finger] },
                },
                configurations: s.configurations.iter().map(|c| self.to_hand(c)).collect(),
            })
            .collect()
    }

    /// The resting posture of finger `f` of the whole hand.
    #[must_use]
    pub fn rest(&self, f: usize) -> &[Real] {
        &self.rest[f]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sets_of_four_of_five_fingers_are_the_five_with_one_left_out() {
        let sets = finger_sets(5, 4);
        assert_eq!(sets.len(), 5);
        for (i, s) in sets.iter().enumerate() {
            assert_eq!(s.len(), 4);
            assert!(s.windows(2).all(|w| w[0] < w[1]));
            assert!(!s.contains(&(4 - i)), "{s:?}");
        }
        assert_eq!(finger_sets(5, 3).len(), 10);
    }
}
