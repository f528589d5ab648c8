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

use super::object_path::ObjectPath;
use crate::config::Configuration;
use crate::geometry::{BallRegion, SurfacePoint};
use crate::math::{Isometry3, Point3, Real, UnitQuaternion, Vector3};
use crate::path::{Invalid, Scratch, World};

/// Contacts tried per finger before the pose is given up.
const CONTACT_TRIES: usize = 40;
/// Single-contact moves tried to make a sampled grasp stable (see `stabilize`). Measured
/// over seeds 0-9 (`dex bench sphere box --runs 10`): 0 moves, sphere 1.18 s and box 6.0 s
/// mean; 12 moves, 1.06 s and 4.0 s; 100 moves, 2.1 s and 12.1 s: many moves find grasps at
/// the edge of stability, whose GS_n neighbourhoods are small, so more nodes are needed.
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

/// Fingertip positions sampled per finger to estimate its workspace.
const WORKSPACE_SAMPLES: usize = 4000;
/// Voxels per object radius in the pose zone's grid.
const VOXELS_PER_RADIUS: Real = 4.0;

/// The zone where object positions are drawn (thesis 3.2.2, "a coarse estimate of the zone
/// the fingers reach"): the voxels for which every finger's fingertip workspace (sampled
/// within the joint limits) has a point at a distance from the object's centre between the
/// object's inradius and its bounding radius, each plus the tip radius: where a fingertip
/// can touch the object's surface. Much tighter than the reachability spheres, which ignore
/// joint limits and the object's shape.
#[derive(Clone, Debug)]
pub struct PoseZone {
    origin: Point3,
    voxel: Real,
    /// Feasible voxels as (i, j, k) grid coordinates, in increasing order.
    cells: Vec<[u32; 3]>,
}

impl PoseZone {
    /// The zone of a world (deterministic: its own fixed-seed sampling).
    #[must_use]
    pub fn new(world: &World) -> Self {
        use rand::SeedableRng;
        let reach = world.surface.characteristic_length();
        let centroid = world.surface.centroid();
        let inradius = if world.surface.contains(&centroid) { world.surface.distance_to_surface(&centroid) } else { 0.0 };
        let voxel = reach / VOXELS_PER_RADIUS;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x5eed_2007);
        let tips: Vec<Vec<Point3>> = world.hand.fingers.iter().map(|f| {
            (0..WORKSPACE_SAMPLES).map(|_| {
                let q: Vec<Real> = f.joints.iter().map(|j| rng.random_range(j.limits[0]..=j.limits[1])).collect();
                f.tip_centre(&q)
            }).collect()
        }).collect();
        let radius = |f: usize| reach + world.hand.fingers[f].tip_radius;
        let mut lower = Point3::new(Real::MAX, Real::MAX, Real::MAX);
        let mut upper = Point3::new(Real::MIN, Real::MIN, Real::MIN);
        for (f, t) in tips.iter().enumerate() {
            for p in t {
                lower = lower.inf(&(p - Vector3::repeat(radius(f))));
                upper = upper.sup(&(p + Vector3::repeat(radius(f))));
            }
        }
        let dims: [usize; 3] = std::array::from_fn(|k| (((upper[k] - lower[k]) / voxel).ceil() as usize).max(1));
        let grid = Grid { lower, voxel, dims };
        let index = |i: usize, j: usize, k: usize| grid.index(i, j, k);
        let mut count = vec![0u8; dims[0] * dims[1] * dims[2]];
        let mut marked = vec![false; count.len()];
        let half_diagonal = 0.5 * voxel * (3.0 as Real).sqrt();
        for (f, t) in tips.iter().enumerate() {
            marked.iter_mut().for_each(|m| *m = false);
            let r = radius(f);
            let r_min = (inradius + world.hand.fingers[f].tip_radius - half_diagonal).max(0.0);
            mark_shell(t, r_min, r + half_diagonal, &grid, &mut marked);
            for (c, m) in count.iter_mut().zip(&marked) {
                *c += u8::from(*m);
            }
        }
        let n = world.finger_count() as u8;
        let mut cells = Vec::new();
        for i in 0..dims[0] {
            for j in 0..dims[1] {
                for k in 0..dims[2] {
                    if count[index(i, j, k)] == n {
                        cells.push([i as u32, j as u32, k as u32]);
                    }
                }
            }
        }
        PoseZone { origin: lower, voxel, cells }
    }

    /// Number of feasible voxels (0: no position lets every finger reach the object).
    #[must_use]
    pub fn volume_cells(&self) -> usize {
        self.cells.len()
    }

    /// Whether `p` lies in a feasible voxel.
    #[must_use]
    pub fn contains(&self, p: &Point3) -> bool {
        let v = (p - self.origin) / self.voxel;
        if v.iter().any(|c| !(*c >= 0.0 && *c < Real::from(u32::MAX))) {
            return false;
        }
        let cell = [v.x as u32, v.y as u32, v.z as u32];
        self.cells.binary_search(&cell).is_ok()
    }

    /// A uniformly distributed position of the zone (None when it is empty).
    pub fn sample_position(&self, rng: &mut impl Rng) -> Option<Point3> {
        if self.cells.is_empty() {
            return None;
        }
        let c = self.cells[rng.random_range(0..self.cells.len())];
        let offset = Vector3::new(rng.random::<Real>() + c[0] as Real, rng.random::<Real>() + c[1] as Real, rng.random::<Real>() + c[2] as Real);
        Some(self.origin + offset * self.voxel)
    }
}

/// The voxel grid of a pose zone.
struct Grid {
    lower: Point3,
    voxel: Real,
    dims: [usize; 3],
}

impl Grid {
    fn index(&self, i: usize, j: usize, k: usize) -> usize {
        (i * self.dims[1] + j) * self.dims[2] + k
    }

    /// Coordinate `axis` of the centre of voxel `i` along it.
    fn centre(&self, i: isize, axis: usize) -> Real {
        self.lower[axis] + (i as Real + 0.5) * self.voxel
    }
}

/// Marks the voxels whose centre lies at a distance in `[r_min, r_max]` of some tip sample:
/// per voxel column (i, j), the range of k follows in closed form, so the cost is per column,
/// not per voxel (the construction is part of every solve).
fn mark_shell(tips: &[Point3], r_min: Real, r_max: Real, grid: &Grid, marked: &mut [bool]) {
    let span = (r_max / grid.voxel).ceil() as isize + 1;
    let dims = grid.dims.map(|d| d as isize);
    for p in tips {
        let c: [isize; 3] = std::array::from_fn(|k| ((p[k] - grid.lower[k]) / grid.voxel).floor() as isize);
        for i in (c[0] - span).max(0)..=(c[0] + span).min(dims[0] - 1) {
            for j in (c[1] - span).max(0)..=(c[1] + span).min(dims[1] - 1) {
                // |dz| within [sqrt(r_min^2 - h^2), sqrt(r_max^2 - h^2)] for this column.
                let h2 = (grid.centre(i, 0) - p[0]).powi(2) + (grid.centre(j, 1) - p[1]).powi(2);
                if h2 > r_max * r_max {
                    continue;
                }
                let dz_max = (r_max * r_max - h2).sqrt();
                let dz_min = (r_min * r_min - h2).max(0.0).sqrt();
                let k_of = |z: Real| (z - grid.lower[2]) / grid.voxel - 0.5;
                for (from, to) in [(p[2] - dz_max, p[2] - dz_min), (p[2] + dz_min, p[2] + dz_max)] {
                    let k0 = k_of(from).ceil().max(0.0);
                    let k1 = k_of(to).floor().min(dims[2] as Real - 1.0);
                    if k1 < k0 {
                        continue;
                    }
                    for k in k0 as usize..=k1 as usize {
                        marked[grid.index(i as usize, j as usize, k)] = true;
                    }
                }
            }
        }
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

/// Share of the random object poses drawn on the object path when there is one
/// ([`GraspGenerator::set_guide`]), exactly on it (no noise: a pose off the path may collide
/// in a passage of a millimetre or two, and transfers start from the path). The rest are
/// drawn in the pose zone as in the thesis, so the graph still covers what the path misses.
/// Measured on the bulb, seeds 0-19: 0 solves none in 60 s; 0.25, 0.5, 0.75 and 1 all solve
/// the 20, in 4.4, 3.0, 4.5 and 3.4 s on average (differences within the spread over seeds).
pub const GUIDED_FRACTION: Real = 0.5;
/// Share of the guided poses drawn in the gap, where the start's and goal's components do
/// not reach yet along the path ([`GraspGenerator::set_focus`]): the effort goes where the
/// graph is missing, often a stretch where grasps are rare. Bulb, seeds 0-19: 0 gives 5.9 s
/// on average, 0.5 gives 3.0 s, 1 gives 3.5 s.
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
    world: &'w World,
    zone: &'w PoseZone,
    /// Per finger, the surface within reach at the current attempt's pose.
    regions: Vec<BallRegion>,
    /// The attempt (its number in `stats.attempts`) each region was gathered for.
    regions_for: Vec<Option<u64>>,
    guide: Option<ObjectPath>,
    focus: Option<(Real, Real)>,
    /// Counts of attempts and rejections.
    pub stats: GenerationStats,
}

impl<'w> GraspGenerator<'w> {
    /// A generator over `world`.
    #[must_use]
    pub fn new(world: &'w World) -> Self {
        let n = world.finger_count();
        GraspGenerator { world, zone: world.pose_zone(), regions: vec![BallRegion::default(); n], regions_for: vec![None; n], guide: None, focus: None, stats: GenerationStats::default() }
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
        match world.check_hand(&config, scratch, true) {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The voxel-by-voxel definition `mark_shell` computes per column.
    fn mark_shell_brute(tips: &[Point3], r_min: Real, r_max: Real, grid: &Grid, marked: &mut [bool]) {
        for p in tips {
            for i in 0..grid.dims[0] {
                for j in 0..grid.dims[1] {
                    for k in 0..grid.dims[2] {
                        let c = Point3::new(grid.centre(i as isize, 0), grid.centre(j as isize, 1), grid.centre(k as isize, 2));
                        let d = (c - p).norm();
                        if d >= r_min && d <= r_max {
                            marked[grid.index(i, j, k)] = true;
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn shell_marking_by_columns_matches_the_voxel_by_voxel_definition() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let grid = Grid { lower: Point3::new(-0.1, -0.08, -0.05), voxel: 0.01, dims: [20, 16, 12] };
        let tips: Vec<Point3> = (0..40).map(|_| Point3::new(rng.random_range(-0.1..0.1), rng.random_range(-0.08..0.08), rng.random_range(-0.05..0.07))).collect();
        for (r_min, r_max) in [(0.0, 0.03), (0.02, 0.045), (0.041, 0.042)] {
            let (mut fast, mut brute) = (vec![false; 20 * 16 * 12], vec![false; 20 * 16 * 12]);
            mark_shell(&tips, r_min, r_max, &grid, &mut fast);
            mark_shell_brute(&tips, r_min, r_max, &grid, &mut brute);
            let differ = fast.iter().zip(&brute).filter(|(a, b)| a != b).count();
            assert_eq!(differ, 0, "shell [{r_min}, {r_max}]: {differ} voxels differ");
            assert!(fast.iter().any(|m| *m));
        }
    }
}
