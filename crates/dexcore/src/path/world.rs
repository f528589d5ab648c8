//! The static problem and the validity of one configuration.

use std::sync::{Arc, OnceLock};

use crate::collision::{Body, Collision, CollisionChecker};
use crate::config::{Configuration, PoseMetric};
use crate::contact::rolling::{self, RollFailure, RollingSurface};
use crate::geometry::{Surface, SurfacePoint};
use crate::grasp::{Contact, ContactModel, GraspAnalyzer};
use crate::kinematics::{
    Hand, ReachTable, LIMIT_TOLERANCE, MAX_DOF, MAX_FINGERS, REACH_TABLE_SAMPLES, REACH_TABLE_VOXEL,
};
use crate::math::{Isometry3, Point3, Real};
use crate::scene::{LiftRule, Scene};

/// The planner checks stability with the friction coefficients scaled by this factor, so
/// that every grasp it accepts is force closure with margin under the scene's model (the
/// trajectory checker, with other code and rounding, then agrees).
pub const PLANNING_FRICTION_MARGIN: Real = 0.9;

/// Why a configuration is not valid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Invalid {
    /// A holding finger cannot reach its contact (no IK solution within the limits).
    Unreachable {
        /// The finger.
        finger: usize,
    },
    /// A joint is outside its limits.
    JointLimit {
        /// The finger.
        finger: usize,
    },
    /// Two bodies collide.
    Collision(Collision),
    /// The grasp (or one of its required sub-grasps) is not force closure.
    Unstable,
    /// Between two samples the IK solution or a projected contact jumped.
    Discontinuous,
    /// With rolling contacts, a finger's contact has rolled off its hemispherical fingertip
    /// (thesis 5.3: the contact reaches the edge of the hemisphere).
    OffFingertip {
        /// The finger.
        finger: usize,
    },
}

impl Invalid {
    /// The finger to move out of the way when a transfer meets this, if any: the finger out
    /// of reach or at its limits, or the first finger whose link collides; `None` for the
    /// object's own collision, a lost grasp or a jump.
    #[must_use]
    pub fn finger(&self) -> Option<usize> {
        match self {
            Invalid::Unreachable { finger } | Invalid::JointLimit { finger } | Invalid::OffFingertip { finger } => {
                Some(*finger)
            }
            Invalid::Collision(c) => [c.a, c.b].into_iter().find_map(|body| match body {
                Body::Link { finger, .. } => Some(finger),
                _ => None,
            }),
            Invalid::Unstable | Invalid::Discontinuous => None,
        }
    }
}

impl std::fmt::Display for Invalid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Invalid::Unreachable { finger } => write!(f, "finger {finger} cannot reach its contact"),
            Invalid::JointLimit { finger } => write!(f, "finger {finger} is outside its joint limits"),
            Invalid::Collision(c) => write!(f, "{} collides with {}", c.a, c.b),
            Invalid::Unstable => write!(f, "grasp is not force closure"),
            Invalid::Discontinuous => write!(f, "the motion jumps between two samples"),
            Invalid::OffFingertip { finger } => {
                write!(f, "finger {finger}'s contact lies off its hemispherical fingertip")
            }
        }
    }
}

/// Per-thread buffers of the validity checks.
#[derive(Default)]
pub struct Scratch {
    /// Force-closure solver buffers.
    pub force_closure: GraspAnalyzer,
    /// Contacts of the current grasp.
    pub contacts: Vec<Contact>,
    /// Link poses, finger after finger.
    pub link_poses: Vec<Isometry3>,
}

/// The static problem: hand, object, obstacles, collision checker, contact models.
pub struct World {
    /// The hand.
    pub hand: Hand,
    /// The object surface (object frame).
    pub surface: Surface,
    /// The collision checker.
    pub checker: CollisionChecker,
    /// The scene's contact model.
    pub contact_model: ContactModel,
    /// The model the planner checks with ([`PLANNING_FRICTION_MARGIN`] applied).
    pub planning_model: ContactModel,
    /// Object-pose metric (eq. 3.11).
    pub metric: PoseMetric,
    /// First flat joint index of each finger.
    pub joint_offsets: Vec<usize>,
    /// First flat link index of each finger.
    pub link_offsets: Vec<usize>,
    /// Rolling contacts (thesis chapter 5): transfers follow Algorithm 7
    /// ([`crate::contact::rolling`]) and every contact must lie on its fingertip's
    /// hemisphere.
    pub rolling: bool,
    /// The object's exact sphere radius when it is a sphere (about the object frame's
    /// origin): rolling contacts are found on it rather than on its tessellation.
    pub exact_ball: Option<Real>,
    /// Which fingers of a node (every finger holding) may lift ([`World::is_stable`]).
    pub lift_rule: LiftRule,
    /// Per finger, the reach table of a numerically solved finger, built on first use
    /// ([`World::reach_table`]).
    reach_tables: Vec<OnceLock<Option<Arc<ReachTable>>>>,
}

impl World {
    /// Builds the world of a scene.
    #[must_use]
    pub fn new(scene: &Scene) -> Self {
        let surface = scene.object.surface.clone();
        let checker = CollisionChecker::for_object(
            &scene.hand,
            scene.object.body.shape.clone(),
            &surface,
            scene.object.exact_ball,
            &scene.obstacles,
        );
        let mut planning_model = scene.contact_model;
        planning_model.mu *= PLANNING_FRICTION_MARGIN;
        planning_model.mu_t *= PLANNING_FRICTION_MARGIN;
        let mut joint_offsets = Vec::new();
        let mut link_offsets = Vec::new();
        let (mut j, mut l) = (0, 0);
        for f in &scene.hand.fingers {
            joint_offsets.push(j);
            link_offsets.push(l);
            j += f.dof();
            l += f.links.len();
        }
        World {
            hand: scene.hand.clone(),
            metric: PoseMetric::new(surface.characteristic_length()),
            surface,
            checker,
            contact_model: scene.contact_model,
            planning_model,
            joint_offsets,
            link_offsets,
            rolling: scene.rolling,
            exact_ball: scene.object.exact_ball,
            lift_rule: scene.planner.lift_rule,
            reach_tables: scene.hand.fingers.iter().map(|_| OnceLock::new()).collect(),
        }
    }

    /// Finger `f`'s reach table, which its IK consults for every contact the planner
    /// places; `None` for a closed-form finger, whose IK is cheaper than a look-up. Built
    /// on first use from fixed samples (10-20 ms a finger on a loaded 2-core machine), so
    /// the same in every solve and thread.
    pub fn reach_table(&self, f: usize) -> Option<&ReachTable> {
        self.shared_reach_table(f).map(|t| &**t)
    }

    fn shared_reach_table(&self, f: usize) -> Option<&Arc<ReachTable>> {
        let finger = &self.hand.fingers[f];
        if finger.ik.is_closed_form() {
            return None;
        }
        self.reach_tables[f]
            .get_or_init(|| ReachTable::sample(finger, REACH_TABLE_SAMPLES, REACH_TABLE_VOXEL).map(Arc::new))
            .as_ref()
    }

    /// Gives finger `f` the reach table of finger `g` of `other`, the same finger in
    /// another world (a finger set's world and the whole hand's), so that it is sampled once.
    pub fn share_reach_table(&self, f: usize, other: &World, g: usize) {
        let table = other.shared_reach_table(g).cloned();
        let _ = self.reach_tables[f].set(table);
    }

    /// Number of fingers.
    #[must_use]
    pub fn finger_count(&self) -> usize {
        self.hand.fingers.len()
    }

    /// Total number of joints.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.hand.dof()
    }

    /// The joint values of finger `f` in a flat joint vector.
    #[must_use]
    pub fn finger_joints<'a>(&self, joints: &'a [Real], f: usize) -> &'a [Real] {
        let o = self.joint_offsets[f];
        &joints[o..o + self.hand.fingers[f].dof()]
    }

    /// World point and outward normal of an object-frame contact.
    #[must_use]
    pub fn contact_in_world(&self, pose: &Isometry3, contact: &SurfacePoint) -> (Point3, crate::math::Vector3) {
        (pose * contact.point, pose.rotation * contact.normal)
    }

    /// Solves the IK of finger `f` for `contact` at object pose `pose`, writing its joints
    /// into `joints` (flat). The current values are the warm start.
    #[must_use]
    pub fn place_finger(&self, pose: &Isometry3, f: usize, contact: &SurfacePoint, joints: &mut [Real]) -> bool {
        let finger = &self.hand.fingers[f];
        let (p, n) = self.contact_in_world(pose, contact);
        let o = self.joint_offsets[f];
        let mut q = [0.0; MAX_DOF];
        q[..finger.dof()].copy_from_slice(&joints[o..o + finger.dof()]);
        let target = p + n * finger.tip_radius;
        if finger.inverse_with_table(self.reach_table(f), &target, &mut q[..finger.dof()]) {
            joints[o..o + finger.dof()].copy_from_slice(&q[..finger.dof()]);
            true
        } else {
            false
        }
    }

    /// Solves the IK of every holding finger of `config` in place.
    ///
    /// # Errors
    /// [`Invalid::Unreachable`] naming the first finger without a solution.
    pub fn place_holding_fingers(&self, config: &mut Configuration) -> Result<(), Invalid> {
        for f in 0..self.finger_count() {
            if let Some(c) = &config.contacts[f] {
                if !self.place_finger(&config.object_pose, f, c, &mut config.joints) {
                    return Err(Invalid::Unreachable { finger: f });
                }
            }
        }
        Ok(())
    }

    /// World poses of every link for flat joint vector `joints`.
    pub fn link_poses(&self, joints: &[Real], out: &mut Vec<Isometry3>) {
        out.resize(self.checker.link_count(), Isometry3::identity());
        for (f, finger) in self.hand.fingers.iter().enumerate() {
            let o = self.link_offsets[f];
            finger.forward(self.finger_joints(joints, f), &mut out[o..o + finger.links.len()]);
        }
    }

    /// World poses of finger `finger`'s links only, written into their slots of `out` (which
    /// already holds every link's pose, as [`Self::link_poses`] writes them): when one finger
    /// moves and the others stand still, as in a regrasp's free motion and back-offs, where
    /// the others' forward kinematics were three quarters of the work.
    pub fn finger_link_poses(&self, joints: &[Real], finger: usize, out: &mut [Isometry3]) {
        let o = self.link_offsets[finger];
        let f = &self.hand.fingers[finger];
        f.forward(self.finger_joints(joints, finger), &mut out[o..o + f.links.len()]);
    }

    /// Whether the grasp of `config` is stable enough: with every finger holding, as the
    /// lift rule asks, each (n-1)-finger sub-grasp is force closure (thesis 3.2.2, so any
    /// finger may lift) or some is (so some finger may); otherwise the held grasp itself is
    /// force closure. Uses the planning model.
    #[must_use]
    pub fn is_stable(&self, config: &Configuration, scratch: &mut Scratch) -> bool {
        load_contacts(config, &mut scratch.contacts);
        let centre = self.surface.centroid();
        if config.holding_count() == self.finger_count() {
            self.node_grasp_is_stable(&mut scratch.force_closure, &scratch.contacts)
        } else {
            scratch.force_closure.is_force_closure(&self.planning_model, &centre, &scratch.contacts)
        }
    }

    /// Whether `contacts`, one per finger, make a node's grasp under the lift rule (planning
    /// model): every sub-grasp without one finger force closure, or some.
    pub fn node_grasp_is_stable(&self, analyzer: &mut GraspAnalyzer, contacts: &[Contact]) -> bool {
        let (model, centre) = (&self.planning_model, self.surface.centroid());
        match self.lift_rule {
            LiftRule::EveryFinger => analyzer.all_sub_grasps_force_closure(model, &centre, contacts),
            LiftRule::SomeFinger => analyzer.some_sub_grasp_force_closure(model, &centre, contacts),
        }
    }

    /// Whether the held grasp itself is force closure (planning model).
    #[must_use]
    pub fn is_force_closure(&self, config: &Configuration, scratch: &mut Scratch) -> bool {
        load_contacts(config, &mut scratch.contacts);
        scratch.force_closure.is_force_closure(&self.planning_model, &self.surface.centroid(), &scratch.contacts)
    }

    /// Full validity of a configuration whose joints are already set: limits, stability
    /// ([`World::is_stable`]), collision. (Call [`World::place_holding_fingers`] first for a
    /// new pose or grasp.)
    ///
    /// # Errors
    /// The first reason found, cheapest checks first.
    pub fn check(&self, config: &Configuration, scratch: &mut Scratch) -> Result<(), Invalid> {
        self.check_as(config, scratch, Check::FULL)
    }

    /// As [`World::check`], leaving out what `what` says is known or not asked.
    ///
    /// # Errors
    /// The first reason found, cheapest checks first.
    pub fn check_as(&self, config: &Configuration, scratch: &mut Scratch, what: Check) -> Result<(), Invalid> {
        self.check_parts(config, scratch, what.stability, what.object == ObjectPose::Test)
    }

    fn check_parts(
        &self,
        config: &Configuration,
        scratch: &mut Scratch,
        stability: Stability,
        object: bool,
    ) -> Result<(), Invalid> {
        for (f, finger) in self.hand.fingers.iter().enumerate() {
            if !finger.within_limits(self.finger_joints(&config.joints, f), LIMIT_TOLERANCE) {
                return Err(Invalid::JointLimit { finger: f });
            }
        }
        let stable = match stability {
            Stability::AnyFingerMayLift => self.is_stable(config, scratch),
            Stability::HeldGrasp => self.is_force_closure(config, scratch),
            Stability::Known(stable) => stable,
        };
        if !stable {
            return Err(Invalid::Unstable);
        }
        self.link_poses(&config.joints, &mut scratch.link_poses);
        if self.rolling {
            for (f, c) in config.contacts.iter().enumerate() {
                let Some(c) = c else { continue };
                let tip_pose = &scratch.link_poses[self.link_offsets[f] + self.hand.fingers[f].tip_link()];
                let on_tip = tip_pose.inverse_transform_point(&(config.object_pose * c.point));
                if !rolling::on_hemisphere(&self.hand.fingers[f], &on_tip) {
                    return Err(Invalid::OffFingertip { finger: f });
                }
            }
        }
        let holding = holding_mask(config);
        let holding = &holding[..config.contacts.len()];
        let collision = if object {
            self.checker.check(&config.object_pose, &scratch.link_poses, holding)
        } else {
            self.checker.check_hand(&config.object_pose, &scratch.link_poses, holding)
        };
        collision.map_or(Ok(()), |c| Err(Invalid::Collision(c)))
    }

    /// Places the holding fingers, then [`World::check`].
    ///
    /// # Errors
    /// As [`World::place_holding_fingers`] and [`World::check`].
    pub fn place_and_check(&self, config: &mut Configuration, scratch: &mut Scratch) -> Result<(), Invalid> {
        self.place_and_check_as(config, scratch, Check::FULL)
    }

    /// Places the holding fingers, then [`World::check_as`].
    ///
    /// # Errors
    /// As [`World::place_holding_fingers`] and [`World::check_as`].
    pub fn place_and_check_as(
        &self,
        config: &mut Configuration,
        scratch: &mut Scratch,
        what: Check,
    ) -> Result<(), Invalid> {
        self.place_holding_fingers(config)?;
        self.check_as(config, scratch, what)
    }
}

/// Rolling contacts (thesis chapter 5): each holding finger's step of Algorithm 7
/// ([`crate::contact::rolling`]), for the whole hand.
impl World {
    /// The object as the rolling model sees it.
    #[must_use]
    pub fn rolling_surface(&self) -> RollingSurface<'_> {
        RollingSurface { surface: &self.surface, exact_ball: self.exact_ball }
    }

    /// The fingertip contact point `c_d` of finger `f` (its last link's frame) for
    /// object-frame contact `contact` at object pose `pose`, the joints being `joints` (flat).
    #[must_use]
    pub fn fingertip_point(&self, f: usize, pose: &Isometry3, contact: &SurfacePoint, joints: &[Real]) -> Point3 {
        rolling::fingertip_point(&self.hand.fingers[f], self.finger_joints(joints, f), pose, contact)
    }

    /// Algorithm 7 for every holding finger of `from`: the configuration with the object at
    /// `to`, each contact rolled and each holding finger placed (free fingers unchanged).
    ///
    /// # Errors
    /// [`Invalid::Unreachable`] naming the first finger that cannot follow;
    /// [`Invalid::Discontinuous`] when a fingertip centre ends up inside the object.
    pub fn roll(&self, from: &Configuration, to: &Isometry3) -> Result<Configuration, Invalid> {
        let mut next = from.clone();
        next.object_pose = *to;
        let object = self.rolling_surface();
        for f in 0..self.finger_count() {
            if let Some(c) = &from.contacts[f] {
                let o = self.joint_offsets[f];
                let finger = &self.hand.fingers[f];
                let q = &mut next.joints[o..o + finger.dof()];
                let rolled =
                    rolling::roll_finger(finger, &object, &from.object_pose, to, c, q).map_err(|e| match e {
                        RollFailure::Unreachable => Invalid::Unreachable { finger: f },
                        RollFailure::Inside => Invalid::Discontinuous,
                    })?;
                next.contacts[f] = Some(rolled);
            }
        }
        Ok(next)
    }

    /// How far the contacts move between two configurations with the same holding fingers:
    /// the largest displacement of a contact point on the object (object frame) or on its
    /// fingertip (last link's frame).
    #[must_use]
    pub fn contact_step(&self, a: &Configuration, b: &Configuration) -> Real {
        let mut most: Real = 0.0;
        for f in 0..self.finger_count() {
            if let (Some(ca), Some(cb)) = (&a.contacts[f], &b.contacts[f]) {
                let on_object = (ca.point - cb.point).norm();
                let on_tip = (self.fingertip_point(f, &a.object_pose, ca, &a.joints)
                    - self.fingertip_point(f, &b.object_pose, cb, &b.joints))
                .norm();
                most = most.max(on_object).max(on_tip);
            }
        }
        most
    }

    /// Slip of finger `f`'s contact from `a` to `b` ([`rolling::slip`]); `None` when the
    /// finger does not hold at both.
    #[must_use]
    pub fn slip(&self, f: usize, a: &Configuration, b: &Configuration) -> Option<Real> {
        let (ca, cb) = (a.contacts[f].as_ref()?, b.contacts[f].as_ref()?);
        let finger = &self.hand.fingers[f];
        Some(rolling::slip(
            finger,
            (&a.object_pose, ca, self.finger_joints(&a.joints, f)),
            (&b.object_pose, cb, self.finger_joints(&b.joints, f)),
        ))
    }
}

/// How a check settles the grasp's stability.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stability {
    /// Tested by [`World::is_stable`]: with every finger holding, each grasp with one finger
    /// lifted is force closure (any finger may lift next); otherwise the held grasp is.
    AnyFingerMayLift,
    /// Tested on the held grasp alone: a station between two regrasps, where the regrasp
    /// planner checks the grasp without the finger about to lift.
    HeldGrasp,
    /// Known from an earlier test of the same contacts: along a transfer or a regrasp the
    /// contacts are fixed in the object frame, and the test reads only them and the
    /// centroid; the grasp-first sampler's contacts come from a library of sets that pass
    /// [`World::is_stable`].
    Known(bool),
}

/// Whether a check tests the object against the palm and the obstacles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObjectPose {
    /// Tested.
    Test,
    /// Known free of them (a regrasp's pose, or a grasp tried at a checked pose): that test,
    /// against meshes the costliest, is skipped.
    KnownFree,
}

/// What a validity check tests beyond the joint limits and the hand's collisions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Check {
    /// The grasp's stability.
    pub stability: Stability,
    /// The object against the statics.
    pub object: ObjectPose,
}

impl Check {
    /// Everything.
    pub const FULL: Check = Check { stability: Stability::AnyFingerMayLift, object: ObjectPose::Test };

    /// At an object pose known to be free, with `stability`.
    #[must_use]
    pub const fn at_free_pose(stability: Stability) -> Check {
        Check { stability, object: ObjectPose::KnownFree }
    }
}

/// The held contacts of `config`, into a reused buffer.
fn load_contacts(config: &Configuration, out: &mut Vec<Contact>) {
    out.clear();
    out.extend(config.contacts.iter().flatten().map(|c| Contact { point: c.point, normal: c.normal }));
}

/// Which fingers hold, as a fixed array (no allocation on the hot path).
fn holding_mask(config: &Configuration) -> [bool; MAX_FINGERS] {
    let mut mask = [false; MAX_FINGERS];
    for (m, c) in mask.iter_mut().zip(&config.contacts) {
        *m = c.is_some();
    }
    mask
}

/// What is known about one endpoint (start or goal) of a task.
#[derive(Clone, Debug)]
pub struct EndpointReport {
    /// The configuration (holding fingers placed where reachable; free fingers mid-range).
    pub configuration: Configuration,
    /// Fingers whose contact has no IK solution.
    pub unreachable: Vec<usize>,
    /// The first collision, if any.
    pub collision: Option<Collision>,
    /// Force closure of the held grasp under the scene's model.
    pub force_closure: bool,
    /// Epsilon quality under the scene's model (0 when not force closure).
    pub epsilon: Real,
    /// Whether every sub-grasp without one finger is force closure (scene's model), when
    /// every finger holds.
    pub sub_grasps_force_closure: Option<bool>,
    /// Validity as the planner sees it (planning model, all checks).
    pub valid: Result<(), Invalid>,
}

impl World {
    /// The configuration of an endpoint with explicit contacts: the listed fingers hold,
    /// the others rest at mid-range.
    #[must_use]
    pub fn endpoint_configuration(&self, pose: &Isometry3, contacts: &[(usize, SurfacePoint)]) -> Configuration {
        let mut config = Configuration {
            object_pose: *pose,
            contacts: vec![None; self.finger_count()],
            joints: self.hand.fingers.iter().flat_map(crate::kinematics::Finger::mid_range).collect(),
        };
        for (f, c) in contacts {
            config.contacts[*f] = Some(*c);
        }
        config
    }

    /// Reports reachability, collision and stability of an endpoint with explicit contacts,
    /// each finger placed by IK from mid-range, as the planner places them.
    #[must_use]
    pub fn endpoint_report(
        &self,
        pose: &Isometry3,
        contacts: &[(usize, SurfacePoint)],
        scratch: &mut Scratch,
    ) -> EndpointReport {
        let mut config = self.endpoint_configuration(pose, contacts);
        let mut unreachable = Vec::new();
        for (f, c) in contacts {
            if !self.place_finger(pose, *f, c, &mut config.joints) {
                unreachable.push(*f);
            }
        }
        self.configuration_report(config, unreachable, scratch)
    }

    /// Reports collision and stability of a configuration whose fingers are placed (an
    /// endpoint's: the `unreachable` fingers have no IK solution), with the planner's own
    /// checks on its own joints: a grasp the planner sampled is judged as it was, not re-solved
    /// from another start (a finger with a family of IK solutions could land elsewhere).
    #[must_use]
    pub fn configuration_report(
        &self,
        config: Configuration,
        unreachable: Vec<usize>,
        scratch: &mut Scratch,
    ) -> EndpointReport {
        let pose = config.object_pose;
        self.link_poses(&config.joints, &mut scratch.link_poses);
        let holding = config.holding();
        let collision = self.checker.check(&pose, &scratch.link_poses, &holding);
        let grasp: Vec<Contact> =
            config.contacts.iter().flatten().map(|c| Contact { point: c.point, normal: c.normal }).collect();
        let centre = self.surface.centroid();
        let force_closure = scratch.force_closure.is_force_closure(&self.contact_model, &centre, &grasp);
        let epsilon = if force_closure {
            scratch.force_closure.epsilon_quality(&self.contact_model, &centre, &grasp)
        } else {
            0.0
        };
        let sub_grasps_force_closure = (grasp.len() == self.finger_count())
            .then(|| scratch.force_closure.all_sub_grasps_force_closure(&self.contact_model, &centre, &grasp));
        let valid = match unreachable.first() {
            Some(&finger) => Err(Invalid::Unreachable { finger }),
            None => self.check(&config, scratch),
        };
        EndpointReport {
            configuration: config,
            unreachable,
            collision,
            force_closure,
            epsilon,
            sub_grasps_force_closure,
            valid,
        }
    }
}
