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

use crate::config::Configuration;
use crate::geometry::SurfacePoint;
use crate::math::{Isometry3, Point3, Real, UnitQuaternion};
use crate::path::{Invalid, Scratch, World};

/// Contacts tried per finger before the pose is given up.
const CONTACT_TRIES: usize = 8;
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
    }
}

/// The zone where object poses are drawn: a box around the points from which every finger
/// can reach the object (its centre within each finger's reach plus the object radius).
#[derive(Clone, Debug)]
pub struct PoseZone {
    lower: Point3,
    upper: Point3,
    spheres: Vec<(Point3, Real)>,
}

impl PoseZone {
    /// The zone of a world.
    #[must_use]
    pub fn new(world: &World) -> Self {
        let r_obj = world.surface.characteristic_length();
        let spheres: Vec<_> = world
            .hand
            .fingers
            .iter()
            .map(|f| {
                let (c, r) = f.reach_sphere();
                (c, r + f.tip_radius + r_obj)
            })
            .collect();
        let mut lower = Point3::new(Real::MIN, Real::MIN, Real::MIN);
        let mut upper = Point3::new(Real::MAX, Real::MAX, Real::MAX);
        for (c, r) in &spheres {
            for k in 0..3 {
                lower[k] = lower[k].max(c[k] - r);
                upper[k] = upper[k].min(c[k] + r);
            }
        }
        PoseZone { lower, upper, spheres }
    }

    /// A position inside every sphere, by rejection in the box (None when the zone is empty).
    pub fn sample_position(&self, rng: &mut impl Rng) -> Option<Point3> {
        if (0..3).any(|k| self.lower[k] >= self.upper[k]) {
            return None;
        }
        for _ in 0..64 {
            let p = Point3::new(
                rng.random_range(self.lower.x..self.upper.x),
                rng.random_range(self.lower.y..self.upper.y),
                rng.random_range(self.lower.z..self.upper.z),
            );
            if self.spheres.iter().all(|(c, r)| (p - c).norm_squared() <= r * r) {
                return Some(p);
            }
        }
        None
    }
}

/// A uniformly distributed rotation (Shoemake's method).
pub fn random_rotation(rng: &mut impl Rng) -> UnitQuaternion {
    let (u1, u2, u3): (Real, Real, Real) = (rng.random(), rng.random(), rng.random());
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    UnitQuaternion::new_unchecked(crate::math::Quaternion::new(
        b * (tau * u3).cos(),
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
    ))
}

/// Generates random GS_n configurations.
pub struct GraspGenerator<'w> {
    world: &'w World,
    zone: PoseZone,
    candidates: Vec<u32>,
    /// Counts of attempts and rejections.
    pub stats: GenerationStats,
}

impl<'w> GraspGenerator<'w> {
    /// A generator over `world`.
    #[must_use]
    pub fn new(world: &'w World) -> Self {
        GraspGenerator { world, zone: PoseZone::new(world), candidates: Vec::new(), stats: GenerationStats::default() }
    }

    /// One attempt at a random pose; `None` when rejected (the cause is counted).
    pub fn attempt(&mut self, rng: &mut impl Rng, scratch: &mut Scratch) -> Option<Configuration> {
        let Some(position) = self.zone.sample_position(rng) else {
            self.stats.attempts += 1;
            self.stats.out_of_reach += 1;
            return None;
        };
        let pose = Isometry3::from_parts(position.coords.into(), random_rotation(rng));
        self.attempt_at(&pose, rng, scratch)
    }

    /// Up to `attempts` attempts at random poses.
    pub fn generate(&mut self, rng: &mut impl Rng, scratch: &mut Scratch, attempts: usize) -> Option<Configuration> {
        (0..attempts).find_map(|_| self.attempt(rng, scratch))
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
        match world.check(&config, scratch) {
            Ok(()) => {
                self.stats.successes += 1;
                Some(config)
            }
            Err(Invalid::Unstable) => {
                self.stats.unstable += 1;
                None
            }
            Err(_) => {
                self.stats.collision += 1;
                None
            }
        }
    }

    /// Places finger `first` (and, with the antipodal heuristic, `partner` at the exit point
    /// of `first`'s inward normal), trying a few contacts.
    fn place_contacts(&mut self, config: &mut Configuration, first: usize, partner: Option<usize>, rng: &mut impl Rng) -> Result<(), Rejection> {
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

    /// A surface point inside finger `f`'s reachability sphere, facing the finger.
    fn sample_reachable_contact(&mut self, pose: &Isometry3, f: usize, rng: &mut impl Rng) -> Option<SurfacePoint> {
        let finger = &self.world.hand.fingers[f];
        let (centre, radius) = finger.reach_sphere();
        let local_centre = pose.inverse_transform_point(&centre);
        self.world.surface.sample_in_ball(&local_centre, radius + finger.tip_radius, Some(&local_centre), rng, &mut self.candidates)
    }
}

/// Why contacts could not be placed.
enum Rejection {
    OutOfReach,
    NoIk,
}
