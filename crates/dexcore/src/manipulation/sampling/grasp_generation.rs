//! Random GS_n configurations (thesis 3.2.2), adapted from RLG (Cortés 2003): the object is
//! the active chain, the fingers passive chains closed by their IK.
//!
//! 1. An object pose in a coarse estimate of the zone the fingers reach (or a given pose,
//!    for endpoints and the midpoint heuristic of 3.2.3).
//! 2. Each contact on the part of the surface inside that finger's reachability sphere and
//!    facing it, found through the BVH; with the antipodal heuristic, fingers are paired at
//!    random and the second contact of a pair is where the first one's inward normal leaves
//!    the surface.
//! 3. The fingers' IK; 4. collision; 5. stability of every (n-1)-finger sub-grasp.
//!
//! Every attempt is counted, and every rejection by its cause.

use rand::seq::SliceRandom;
use rand::Rng;

use crate::config::{random_rotation, Configuration};
use crate::geometry::{BallRegion, SurfacePoint};
use crate::manipulation::sampling::grasp_first::place_all;
use crate::manipulation::sampling::object_path::ObjectPath;
use crate::manipulation::sampling::pose_zone::PoseZone;
use crate::manipulation::PlanningWorld;
use crate::math::{Isometry3, Real};
use crate::path::{Check, Invalid, Scratch, Stability};
use crate::scene::Sampler;

/// Contacts tried per finger before the pose is given up.
const CONTACT_TRIES: usize = 40;
/// Single-contact moves tried to make a sampled grasp stable (see `stabilize`). Chosen by
/// solve times over seeds (`dex bench sphere box`): without moves few grasps are stable;
/// many moves find grasps at the edge of stability, whose GS_n neighbourhoods are small, so
/// that more nodes are needed.
const STABILITY_REPAIRS: usize = 12;
/// Probability that an attempt uses the antipodal pairing heuristic.
const ANTIPODAL_PROBABILITY: Real = 0.5;

/// Why generation attempts were rejected, by cause (thesis table 4.6 and its discussion).
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct GenerationStats {
    /// Attempts (one object pose each).
    pub attempts: u64,
    /// Valid configurations produced.
    pub successes: u64,
    /// The object collides with the palm or an obstacle.
    pub object_collision: u64,
    /// Some finger's reachability sphere holds no facing part of the surface.
    pub out_of_reach: u64,
    /// No contact of some finger had an IK solution within its tries.
    pub no_ik: u64,
    /// The hand collides.
    pub collision: u64,
    /// Some sub-grasp is not force closure.
    pub unstable: u64,
    /// Attempts whose pose was drawn on the object path (included in `attempts`).
    pub guided_attempts: u64,
    /// Valid configurations among them (included in `successes`).
    pub guided_successes: u64,
}

impl GenerationStats {
    /// Adds another run's counts.
    pub fn add(&mut self, o: &GenerationStats) {
        self.attempts += o.attempts;
        self.successes += o.successes;
        self.object_collision += o.object_collision;
        self.out_of_reach += o.out_of_reach;
        self.no_ik += o.no_ik;
        self.collision += o.collision;
        self.unstable += o.unstable;
        self.guided_attempts += o.guided_attempts;
        self.guided_successes += o.guided_successes;
    }
}

/// Share of the random object poses drawn on the object path when there is one
/// ([`GraspGenerator::set_guide`]), exactly on it (no noise: a pose off the path may collide
/// in a passage of a millimetre or two, and transfers start from the path). The rest are
/// drawn in the pose zone as in the thesis, so the graph still covers what the path misses.
/// Without guided poses the bulb is not solved; any share from a quarter up solves it, about
/// equally fast (`dex bench bulb`).
pub const GUIDED_FRACTION: Real = 0.5;
/// Share of the guided poses drawn in the gap, where the start's and goal's components do
/// not reach yet along the path ([`GraspGenerator::set_focus`]): the effort goes where the
/// graph is missing, often a stretch where grasps are rare; half balances that against the
/// rest of the path (`dex bench bulb`: none, or all, in the gap is slower).
pub const FOCUS_FRACTION: Real = 0.5;
/// How far (pose metric) the gap is widened each way, so that it overlaps the components it
/// should join.
pub const FOCUS_MARGIN: Real = 0.05;

/// A generated configuration and, when its object pose was drawn on the object path, the arc
/// length there.
#[derive(Clone, Debug)]
pub struct Sample {
    /// The configuration.
    pub config: Configuration,
    /// Where on the object path its pose lies.
    pub path_at: Option<Real>,
}

/// Generates random GS_n configurations.
pub struct GraspGenerator<'w> {
    world: &'w PlanningWorld,
    zone: &'w PoseZone,
    /// Per finger, the surface within reach at the current attempt's pose.
    regions: Vec<BallRegion>,
    /// The attempt (its number in `stats.attempts`) each region was gathered for.
    regions_for: Vec<Option<u64>>,
    guide: Option<ObjectPath>,
    focus: Option<(Real, Real)>,
    /// How poses away from the object path are drawn.
    sampler: Sampler,
    /// The contacts of the current grasp-first attempt.
    drawn: Vec<SurfacePoint>,
    /// Counts of attempts and rejections.
    pub stats: GenerationStats,
}

impl<'w> GraspGenerator<'w> {
    /// A generator over `world`.
    #[must_use]
    pub fn new(world: &'w PlanningWorld) -> Self {
        let n = world.finger_count();
        GraspGenerator {
            world,
            zone: world.pose_zone(),
            regions: vec![BallRegion::default(); n],
            regions_for: vec![None; n],
            guide: None,
            focus: None,
            sampler: Sampler::PoseFirst,
            drawn: Vec::new(),
            stats: GenerationStats::default(),
        }
    }

    /// Draws the poses away from the object path with `sampler` from now on (the thesis's
    /// [`Sampler::PoseFirst`] until then).
    pub fn set_sampler(&mut self, sampler: Sampler) {
        self.sampler = sampler;
    }

    /// How poses away from the object path are drawn.
    #[must_use]
    pub fn sampler(&self) -> Sampler {
        self.sampler
    }

    /// The zone object positions are drawn in.
    #[must_use]
    pub fn zone(&self) -> &PoseZone {
        self.zone
    }

    /// Draws [`GUIDED_FRACTION`] of the poses of [`GraspGenerator::attempt`] on `path` from
    /// now on (`None`: none).
    pub fn set_guide(&mut self, path: Option<ObjectPath>) {
        self.guide = path;
    }

    /// Draws [`FOCUS_FRACTION`] of the guided poses between these arc lengths on the path
    /// (widened by [`FOCUS_MARGIN`]) from now on (`None`: along the whole path).
    pub fn set_focus(&mut self, focus: Option<(Real, Real)>) {
        self.focus = focus;
    }

    /// The object path guiding sampling, if any.
    #[must_use]
    pub fn guide(&self) -> Option<&ObjectPath> {
        self.guide.as_ref()
    }

    /// One attempt at a random pose; `None` when rejected (the cause is counted).
    pub fn attempt(&mut self, rng: &mut impl Rng, scratch: &mut Scratch) -> Option<Configuration> {
        self.draw(rng, scratch).map(|s| s.config)
    }

    /// Up to `attempts` attempts at random poses.
    pub fn generate(&mut self, rng: &mut impl Rng, scratch: &mut Scratch, attempts: usize) -> Option<Sample> {
        (0..attempts).find_map(|_| self.draw(rng, scratch))
    }

    /// One attempt at a random pose, on the object path for [`GUIDED_FRACTION`] of them.
    fn draw(&mut self, rng: &mut impl Rng, scratch: &mut Scratch) -> Option<Sample> {
        if let Some(guide) = &self.guide {
            if rng.random::<Real>() < GUIDED_FRACTION {
                let (lo, hi) = match self.focus {
                    Some((a, b)) if rng.random::<Real>() < FOCUS_FRACTION => (a - FOCUS_MARGIN, b + FOCUS_MARGIN),
                    _ => (0.0, guide.length()),
                };
                let (pose, at) = guide.sample(rng, lo, hi);
                self.stats.guided_attempts += 1;
                let q = self.attempt_at(&pose, rng, scratch);
                self.stats.guided_successes += u64::from(q.is_some());
                return q.map(|config| Sample { config, path_at: Some(at) });
            }
        }
        // Grasp-first registers three fingertips (`grasp_first`): with fewer fingers, pose first.
        if self.sampler == Sampler::GraspFirst && self.world.finger_count() >= 3 {
            return self.attempt_grasp_first(rng, scratch).map(|config| Sample { config, path_at: None });
        }
        let Some(position) = self.zone.sample_position(rng) else {
            self.stats.attempts += 1;
            self.stats.out_of_reach += 1;
            return None;
        };
        let pose = Isometry3::from_parts(position.coords.into(), random_rotation(rng));
        self.attempt_at(&pose, rng, scratch).map(|config| Sample { config, path_at: None })
    }

    /// One attempt with the object at `pose`.
    pub fn attempt_at(&mut self, pose: &Isometry3, rng: &mut impl Rng, scratch: &mut Scratch) -> Option<Configuration> {
        self.stats.attempts += 1;
        let world = self.world;
        if world.checker.check_object(pose).is_some() {
            self.stats.object_collision += 1;
            return None;
        }
        let n = world.finger_count();
        let mut config = Configuration {
            object_pose: *pose,
            contacts: vec![None; n],
            joints: world.hand.fingers.iter().flat_map(crate::kinematics::Finger::mid_range).collect(),
        };
        let mut order: Vec<usize> = (0..n).collect();
        order.shuffle(rng);
        let antipodal = rng.random::<Real>() < ANTIPODAL_PROBABILITY;
        let mut k = 0;
        while k < n {
            let first = order[k];
            let partner = (antipodal && k + 1 < n).then(|| order[k + 1]);
            match self.place_contacts(&mut config, first, partner, rng) {
                Ok(()) => k += if partner.is_some() { 2 } else { 1 },
                Err(cause) => {
                    match cause {
                        Rejection::OutOfReach => self.stats.out_of_reach += 1,
                        Rejection::NoIk => self.stats.no_ik += 1,
                    }
                    return None;
                }
            }
        }
        self.stabilize(&mut config, rng, scratch);
        // The object's own test against the palm and obstacles was the first above.
        self.finish(config, scratch)
    }

    /// One grasp-first attempt ([`crate::manipulation::sampling::grasp_first`]): a stable contact set, then a pose
    /// where the fingers may reach it.
    fn attempt_grasp_first(&mut self, rng: &mut impl Rng, scratch: &mut Scratch) -> Option<Configuration> {
        self.stats.attempts += 1;
        let world = self.world;
        let Some(pose) = world.grasp_first().draw(world, rng, &mut self.drawn) else {
            self.stats.out_of_reach += 1;
            return None;
        };
        // Cheapest first, each test weighed by how often it rejects: the fingers' IK (4% of
        // the bulb's placements now that fingertips stay in the closing of their samples),
        // the hand's collision test (70% of those left), the object's mesh test last (22%,
        // about the hand's cost).
        let Some(config) = place_all(world, &pose, &self.drawn) else {
            self.stats.no_ik += 1;
            return None;
        };
        // The library's sets are stable with any finger lifted, by `PlanningWorld::is_stable`'s test
        // (debug builds repeat it; a unit test runs the full check on generated ones).
        debug_assert!(world.is_stable(&config, scratch));
        if let Err(invalid) = world.check_as(&config, scratch, Check::at_free_pose(Stability::Known(true))) {
            self.reject(invalid);
            return None;
        }
        if world.checker.check_object(&pose).is_some() {
            self.stats.object_collision += 1;
            return None;
        }
        self.stats.successes += 1;
        Some(config)
    }

    /// The full check of a configuration whose object pose is free: hand collision and
    /// every sub-grasp's stability, counted.
    fn finish(&mut self, config: Configuration, scratch: &mut Scratch) -> Option<Configuration> {
        let checked = self.world.check_as(&config, scratch, Check::at_free_pose(Stability::AnyFingerMayLift));
        self.count(checked).then_some(config)
    }

    /// Counts the full check's outcome; whether it passed.
    fn count(&mut self, checked: Result<(), Invalid>) -> bool {
        match checked {
            Ok(()) => self.stats.successes += 1,
            Err(invalid) => self.reject(invalid),
        }
        checked.is_ok()
    }

    /// Counts a configuration the full check rejected, by cause.
    fn reject(&mut self, invalid: Invalid) {
        match invalid {
            Invalid::Unstable => self.stats.unstable += 1,
            _ => self.stats.collision += 1,
        }
    }

    /// Stability repair: while some sub-grasp is not force closure, moves one random finger
    /// to another reachable contact (at most [`STABILITY_REPAIRS`] times). Contacts placed
    /// independently rarely make every sub-grasp stable (about 1% on the sphere), but a few
    /// single-contact moves usually do; each costs an IK and a 4 µs stability test, far
    /// less than a new attempt. The configuration is still random, and checked in full after.
    fn stabilize(&mut self, config: &mut Configuration, rng: &mut impl Rng, scratch: &mut Scratch) {
        let n = config.contacts.len();
        for _ in 0..STABILITY_REPAIRS {
            if self.world.is_stable(config, scratch) {
                return;
            }
            let f = rng.random_range(0..n);
            let kept = (config.contacts[f], config.joints.clone());
            if self.place_contacts(config, f, None, rng).is_err() {
                (config.contacts[f], config.joints) = kept;
            }
        }
    }

    /// Places finger `first` (and, with the antipodal heuristic, `partner` at the exit point
    /// of `first`'s inward normal), trying a few contacts.
    fn place_contacts(
        &mut self,
        config: &mut Configuration,
        first: usize,
        partner: Option<usize>,
        rng: &mut impl Rng,
    ) -> Result<(), Rejection> {
        let mut saw_candidate = false;
        for _ in 0..CONTACT_TRIES {
            let Some(c1) = self.sample_reachable_contact(&config.object_pose, first, rng) else {
                if saw_candidate {
                    continue;
                }
                return Err(Rejection::OutOfReach);
            };
            saw_candidate = true;
            if !self.world.place_finger(&config.object_pose, first, &c1, &mut config.joints) {
                continue;
            }
            let Some(partner) = partner else {
                config.contacts[first] = Some(c1);
                return Ok(());
            };
            let Some(c2) = self.world.surface.ray_exit(&c1) else { continue };
            if self.world.place_finger(&config.object_pose, partner, &c2, &mut config.joints) {
                config.contacts[first] = Some(c1);
                config.contacts[partner] = Some(c2);
                return Ok(());
            }
        }
        Err(Rejection::NoIk)
    }

    /// A surface point inside finger `f`'s reachability sphere, facing the finger. The
    /// finger's surface region is gathered once per attempt (`regions_for` names the pose
    /// it was gathered for) and drawn from by every contact try.
    fn sample_reachable_contact(&mut self, pose: &Isometry3, f: usize, rng: &mut impl Rng) -> Option<SurfacePoint> {
        let finger = &self.world.hand.fingers[f];
        let (centre, reach) = finger.reach_sphere();
        let (centre, radius) = (pose.inverse_transform_point(&centre), reach + finger.tip_radius);
        let surface = &self.world.surface;
        if let Some(s) = surface.sample_in_large_ball(&centre, radius, Some(&centre), rng) {
            return Some(s);
        }
        // Plain samples missed: gather the ball's triangles once for this attempt. Skipping
        // this for large balls made the sphere 20% cheaper per node but the pencil, whose
        // reachable part is a small share of its surface, 50% dearer (`--grasp-gen`).
        if self.regions_for[f] != Some(self.stats.attempts) {
            surface.ball_region(&centre, radius, Some(&centre), &mut self.regions[f]);
            self.regions_for[f] = Some(self.stats.attempts);
        }
        surface.sample_region(&self.regions[f], rng)
    }
}

/// Why contacts could not be placed.
enum Rejection {
    OutOfReach,
    NoIk,
}
