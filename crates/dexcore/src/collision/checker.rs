//! The collision checker: which pairs of bodies are tested and how.
//!
//! Pairs tested, for a hand state (object pose, every link pose, which fingers hold the object):
//! - object against palm and obstacles;
//! - every link against object, palm (except each finger's first link, joined to it),
//!   obstacles, the links of other fingers, and the non-adjacent links of its own finger;
//!   less the pairs the hand excludes ([`Hand::exclusions`]: a per-link flag for the palm, a
//!   per-link bit mask for other links).
//!
//! Links are capsules inflated by [`CLEARANCE_MARGIN`], so a valid state keeps that much free
//! space (and the exported, inscribed meshes keep at least as much). The one allowed contact is a
//! holding finger's tip link against the object: its exact capsule may penetrate the object by
//! at most [`TIP_PENETRATION`], the band that lets the fingertip touch it.
//! Obstacles against the palm are static and not tested.

use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::query;
use parry3d_f64::shape::{Capsule, Shape, SharedShape};

use std::sync::Arc;

use super::mesh_mesh::{MeshObstacle, MeshTree};
use super::segment::segment_segment_distance_squared;
use crate::geometry::{BodyShape, ShapeKind};
use crate::kinematics::{Hand, HandBody, MAX_LINKS};
use crate::math::{Isometry3, Point3, Real, Vector3};

/// Free space every non-contact pair keeps (metres).
pub const CLEARANCE_MARGIN: Real = 1e-4;
/// Largest penetration of a holding fingertip's link into the object (metres). Half the
/// trajectory format's 1e-4, leaving room for exported-mesh deviation.
pub const TIP_PENETRATION: Real = 5e-5;
/// Slack (m) on the bounding balls of two links before they settle the pair, far above the
/// rounding of their centres.
const LINK_BALL_SLACK: Real = 1e-9;
/// Slack (m) on the closed-form cylinder bounds, far above the rounding of the segment
/// distance and far below any clearance the planner asks for.
const CYLINDER_BOUND_SLACK: Real = 1e-9;
/// Hands of at most this many links place their world capsules in a stack buffer (the
/// thesis hand has 12).
const STACK_LINKS: usize = 16;

/// A body of the scene, as named in collision reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Body {
    /// The palm.
    Palm,
    /// Link `link` of finger `finger`.
    Link {
        /// Finger index.
        finger: usize,
        /// Link index in the finger.
        link: usize,
    },
    /// The manipulated object.
    Object,
    /// Obstacle number `0`.
    Obstacle(usize),
}

impl std::fmt::Display for Body {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Body::Palm => write!(f, "palm"),
            Body::Link { finger, link } => write!(f, "finger {finger} link {link}"),
            Body::Object => write!(f, "object"),
            Body::Obstacle(i) => write!(f, "obstacle {i}"),
        }
    }
}

/// Two bodies found in contact or penetrating.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Collision {
    /// First body.
    pub a: Body,
    /// Second body.
    pub b: Body,
}

/// A static body placed in the world.
#[derive(Clone)]
struct Placed {
    shape: SharedShape,
    pose: Isometry3,
    centre: Point3,
    radius: Real,
    /// The shape's box in its own frame (`pose`).
    aabb: Aabb,
    /// For a cylinder, the capsules bounding it (see [`CylinderBounds`]).
    cylinder: Option<CylinderBounds>,
    /// For a triangle mesh, its tree and distance bounds (the object's mesh is tested
    /// against them).
    mesh: Option<Arc<MeshObstacle>>,
    /// The longest side of `aabb` (tight for every body shape): two points of the shape
    /// are this far apart, so it fits in no ball of a smaller diameter.
    span: Real,
}

/// A cylinder of radius `radius` between the world points `a` and `b` lies inside the
/// capsule of that radius about its axis `a`-`b`, and holds the capsule of that radius about
/// the axis shortened by the radius at both ends (`inner`, when the cylinder is longer than
/// wide): a link capsule farther from the outer axis than the two radii misses it, one nearer
/// the inner axis meets it, in closed form. GJK against the sphere_obstacle task's pillar
/// was 36% of its seed 0's instructions; the band between the two, near the end caps, is
/// left to GJK.
#[derive(Clone, Copy)]
struct CylinderBounds {
    a: Point3,
    b: Point3,
    radius: Real,
    inner: Option<(Point3, Point3)>,
}

impl CylinderBounds {
    fn new(body: &BodyShape, pose: &Isometry3) -> Option<Self> {
        let ShapeKind::Cylinder { radius, half_height } = body.kind else { return None };
        let end = |z: Real| pose * Point3::new(0.0, 0.0, z);
        let inner = (half_height > radius).then(|| (end(radius - half_height), end(half_height - radius)));
        Some(CylinderBounds { a: end(-half_height), b: end(half_height), radius, inner })
    }

    /// Whether the capsule (segment `p`-`q`, radius `r`) misses the cylinder (`Some(false)`),
    /// meets it (`Some(true)`), or lies in the band the bounds leave undecided (`None`).
    /// [`CYLINDER_BOUND_SLACK`] keeps rounding on the side of asking GJK.
    fn meets(&self, p: &Point3, q: &Point3, r: Real) -> Option<bool> {
        let reach = self.radius + r;
        if segment_segment_distance_squared(p, q, &self.a, &self.b) > (reach + CYLINDER_BOUND_SLACK).powi(2) {
            return Some(false);
        }
        let (ia, ib) = self.inner?;
        (segment_segment_distance_squared(p, q, &ia, &ib) < (reach - CYLINDER_BOUND_SLACK).powi(2)).then_some(true)
    }
}

impl Placed {
    fn new(body: &BodyShape, pose: Isometry3) -> Self {
        Placed {
            shape: body.shape.clone(),
            pose: pose * body.local_pose,
            centre: pose * body.bounding_centre(),
            radius: body.bounding_radius,
            aabb: body.shape.compute_local_aabb(),
            cylinder: CylinderBounds::new(body, &pose),
            mesh: body.shape.as_trimesh().map(|m| Arc::new(MeshObstacle::new(m))),
            span: body.shape.compute_local_aabb().extents().max(),
        }
    }

    /// Whether the capsule (world segment `a`-`b`, `radius`) lies wholly beyond one face
    /// of the shape's box, farther than its radius: then it cannot touch the shape. The
    /// bounding balls cannot settle a link above the flat palm or beside a thin pillar
    /// (each ball holds most of the hand), and GJK did, at a fifth of the sphere_obstacle
    /// task's instructions.
    fn box_clear_of(&self, a: &Point3, b: &Point3, radius: Real) -> bool {
        let (la, lb) = (self.pose.inverse_transform_point(a), self.pose.inverse_transform_point(b));
        let (lo, hi) = (&self.aabb.mins, &self.aabb.maxs);
        (0..3).any(|k| {
            (la[k] > hi[k] + radius && lb[k] > hi[k] + radius) || (la[k] < lo[k] - radius && lb[k] < lo[k] - radius)
        })
    }
}

/// One link's capsule, in its link frame.
#[derive(Clone)]
struct LinkCapsule {
    exact: Capsule,
    inflated: Capsule,
    /// Shrunk by [`TIP_PENETRATION`]: penetrating by at most that much is this capsule not
    /// intersecting, a boolean GJK query instead of a penetration depth (EPA).
    tip_band: Capsule,
}

/// A link capsule placed in the world (segment ends, inflated radius) and its bounding ball.
#[derive(Clone, Copy, Default)]
struct WorldCapsule {
    a: Point3,
    b: Point3,
    radius: Real,
    centre: Point3,
    bound: Real,
}

impl WorldCapsule {
    fn new(a: Point3, b: Point3, radius: Real) -> Self {
        WorldCapsule { a, b, radius, centre: nalgebra::center(&a, &b), bound: 0.5 * (b - a).norm() + radius }
    }

    fn bounding(&self) -> (Point3, Real) {
        (self.centre, self.bound)
    }
}

/// Collision checker over one hand, one object and the obstacles.
#[derive(Clone)]
pub struct CollisionChecker {
    palm: Placed,
    links: Vec<LinkCapsule>,
    /// `finger_of[k]` and `index_in_finger[k]` for flat link index `k`.
    finger_of: Vec<usize>,
    index_in_finger: Vec<usize>,
    /// Whether link `k` is tested against the palm: not a finger's first link (joined to
    /// it), nor a link the hand excludes from the palm.
    palm_tested: Vec<bool>,
    /// Bit `j` of `link_excluded[k]`: the hand excludes links `k` and `j` from each other.
    link_excluded: Vec<u64>,
    object: SharedShape,
    /// The object's triangle mesh, when it is one (the fast capsule test needs it).
    object_mesh: Option<super::capsule_mesh::CapsuleMeshTester>,
    /// The object's ball tree, when it is a triangle mesh (for mesh obstacles).
    object_tree: Option<Arc<MeshTree>>,
    object_centre: Point3,
    object_radius: Real,
    /// Radius of a ball about `object_centre` inside the object (0 if the centre is outside).
    object_inner_radius: Real,
    /// Balls inside the object (object frame), largest first, when some static body is a
    /// triangle mesh: see [`CollisionChecker::object_surely_meets_mesh`].
    object_inner_balls: Vec<(Point3, Real)>,
    /// The exact ball about the object frame's origin whose tessellation the object mesh is,
    /// when the object is a sphere: see [`CollisionChecker::use_exact_ball`].
    object_ball: Option<Real>,
    obstacles: Vec<Placed>,
}

/// The distance from `centre` to the surface of `shape` when `centre` is inside it, else 0.
fn inner_radius(shape: &dyn Shape, centre: &Point3) -> Real {
    // `is_inside` of a non-solid projection is not set for meshes: ask separately.
    if shape.contains_local_point(centre) {
        (shape.project_local_point(centre, false).point - centre).norm()
    } else {
        0.0
    }
}

/// Most balls inside the object that [`CollisionChecker::object_surely_meets_mesh`] tries.
const INNER_BALLS: usize = 4;
/// Candidate centres per side of the object's box for those balls.
const INNER_BALL_GRID: usize = 10;

/// Up to [`INNER_BALLS`] balls inside `shape` (its frame), largest first: about `centroid`
/// (given with its radius) and the points of a grid over the shape's box, the largest ball
/// inside about each, then greedily the largest whose centre lies outside those kept, down
/// to a quarter of the first's radius (a light bulb: its globe's, then its cap's).
fn inner_balls(shape: &dyn Shape, centroid: (Point3, Real)) -> Vec<(Point3, Real)> {
    let aabb = shape.compute_local_aabb();
    let step = aabb.extents() / INNER_BALL_GRID as Real;
    let mut candidates = vec![centroid];
    for i in 0..INNER_BALL_GRID {
        for j in 0..INNER_BALL_GRID {
            for k in 0..INNER_BALL_GRID {
                let p =
                    aabb.mins + Vector3::new(i as Real + 0.5, j as Real + 0.5, k as Real + 0.5).component_mul(&step);
                candidates.push((p, inner_radius(shape, &p)));
            }
        }
    }
    // A stable sort: equal radii keep the grid's order, so the choice is deterministic.
    candidates.sort_by(|a, b| b.1.total_cmp(&a.1));
    let mut kept: Vec<(Point3, Real)> = Vec::new();
    for (centre, radius) in candidates {
        if kept.len() == INNER_BALLS || radius <= 0.0 || kept.first().is_some_and(|first| radius < 0.25 * first.1) {
            break;
        }
        if kept.iter().all(|(c, r)| (centre - c).norm() > *r) {
            kept.push(grown(shape, (centre, radius), step.min()));
        }
    }
    kept
}

/// The ball `start` moved, by a pattern search from steps of half `step` down to a
/// thirty-second of it, to where the largest ball inside `shape` about its centre is larger (a grid point
/// misses the bulb's globe centre by a few millimetres).
fn grown(shape: &dyn Shape, start: (Point3, Real), step: Real) -> (Point3, Real) {
    let (mut best, mut h) = (start, 0.5 * step);
    for _ in 0..5 {
        for axis in 0..3 {
            for sign in [-1.0, 1.0] {
                let mut centre = best.0;
                centre[axis] += sign * h;
                let radius = inner_radius(shape, &centre);
                if radius > best.1 {
                    best = (centre, radius);
                }
            }
        }
        h *= 0.5;
    }
    best
}

fn spheres_apart(c1: &Point3, r1: Real, c2: &Point3, r2: Real) -> bool {
    (c1 - c2).norm_squared() > (r1 + r2) * (r1 + r2)
}

impl CollisionChecker {
    /// Builds the checker. `object` is in the object frame; `object_centre`/`object_radius`
    /// bound it; obstacles are placed in the world.
    #[must_use]
    pub fn new(
        hand: &Hand,
        object: SharedShape,
        object_centre: Point3,
        object_radius: Real,
        obstacles: &[(BodyShape, Isometry3)],
    ) -> Self {
        let mut links = Vec::new();
        let mut finger_of = Vec::new();
        let mut index_in_finger = Vec::new();
        for (f, finger) in hand.fingers.iter().enumerate() {
            for (l, g) in finger.links.iter().enumerate() {
                links.push(LinkCapsule {
                    exact: Capsule::new(g.a, g.b, g.radius),
                    inflated: Capsule::new(g.a, g.b, g.radius + CLEARANCE_MARGIN),
                    tip_band: Capsule::new(g.a, g.b, (g.radius - TIP_PENETRATION).max(0.0)),
                });
                finger_of.push(f);
                index_in_finger.push(l);
            }
        }
        debug_assert!(links.len() <= MAX_LINKS, "hand loading enforces at most {MAX_LINKS} links");
        let flat: Vec<usize> = hand
            .fingers
            .iter()
            .scan(0, |offset, f| {
                let first = *offset;
                *offset += f.links.len();
                Some(first)
            })
            .collect();
        let palm_tested = (0..links.len())
            .map(|k| {
                let (finger, link) = (finger_of[k], index_in_finger[k]);
                link > 0 && !hand.excluded(HandBody::Palm, HandBody::Link { finger, link })
            })
            .collect();
        let mut link_excluded = vec![0u64; links.len()];
        for pair in &hand.exclusions {
            if let [HandBody::Link { finger: f, link: l }, HandBody::Link { finger: g, link: m }] = *pair {
                let (a, b) = (flat[f] + l, flat[g] + m);
                if a < links.len().min(64) && b < links.len().min(64) {
                    link_excluded[a] |= 1 << b;
                    link_excluded[b] |= 1 << a;
                }
            }
        }
        let object_inner_radius = inner_radius(&*object, &object_centre);
        CollisionChecker {
            palm: Placed::new(&hand.palm.shape, hand.palm.pose),
            links,
            finger_of,
            index_in_finger,
            palm_tested,
            link_excluded,
            object_mesh: object.as_trimesh().cloned().map(super::capsule_mesh::CapsuleMeshTester::new),
            object_tree: None,
            object,
            object_centre,
            object_radius,
            object_inner_radius,
            object_inner_balls: Vec::new(),
            object_ball: None,
            obstacles: obstacles.iter().map(|(b, p)| Placed::new(b, *p)).collect(),
        }
        .with_object_tree()
    }

    /// Builds the object's ball tree when the object and some static body are meshes (it
    /// costs a few tens of millions of instructions, for nothing otherwise).
    fn with_object_tree(mut self) -> Self {
        let meshes = std::iter::once(&self.palm).chain(&self.obstacles).any(|p| p.mesh.is_some());
        if meshes {
            self.object_tree = self.object.as_trimesh().map(|m| Arc::new(MeshTree::new(m)));
            self.object_inner_balls = inner_balls(&*self.object, (self.object_centre, self.object_inner_radius));
        }
        self
    }

    /// Tests the links that do not hold the object against the exact ball of `radius` about
    /// the object frame's origin, in closed form, instead of against its tessellation: the
    /// mesh test of every link was 45% of a sphere solve. Conservative: the tessellation is
    /// inscribed (its vertices on the ball), so a link clear of the ball is clear of the mesh
    /// the verifier checks; holding fingertips, which touch the mesh's faces (up to the
    /// tessellation tolerance inside the ball), are still tested against the mesh.
    pub fn use_exact_ball(&mut self, radius: Real) {
        self.object_ball = Some(radius);
    }

    /// The checker of `hand` holding an object of surface `surface` (object frame) and
    /// collision shape `shape`, among `obstacles`; `exact_ball` is the object's radius when
    /// it is a sphere ([`Self::use_exact_ball`]).
    #[must_use]
    pub fn for_object(
        hand: &Hand,
        shape: SharedShape,
        surface: &crate::geometry::Surface,
        exact_ball: Option<Real>,
        obstacles: &[(BodyShape, Isometry3)],
    ) -> Self {
        let mut checker = Self::new(hand, shape, surface.centroid(), surface.characteristic_length(), obstacles);
        if let Some(radius) = exact_ball {
            checker.use_exact_ball(radius);
        }
        checker
    }

    /// Number of links over all fingers (the length of the flat `link_poses` slices).
    #[must_use]
    pub fn link_count(&self) -> usize {
        self.links.len()
    }

    fn body_of(&self, k: usize) -> Body {
        Body::Link { finger: self.finger_of[k], link: self.index_in_finger[k] }
    }

    /// First collision of the whole state, or `None` when it is collision-free.
    ///
    /// `link_poses` holds every link's world pose, finger after finger; `holding[f]` tells
    /// whether finger `f` touches the object with its tip link.
    #[must_use]
    pub fn check(&self, object_pose: &Isometry3, link_poses: &[Isometry3], holding: &[bool]) -> Option<Collision> {
        self.check_object(object_pose).or_else(|| self.check_links(object_pose, link_poses, holding, None))
    }

    /// First collision involving a link (the object against the palm and obstacles is not
    /// tested: for an object pose already known free, as during a regrasp).
    #[must_use]
    pub fn check_hand(&self, object_pose: &Isometry3, link_poses: &[Isometry3], holding: &[bool]) -> Option<Collision> {
        self.check_links(object_pose, link_poses, holding, None)
    }

    /// First collision involving finger `finger`'s links only (the moving finger of a regrasp).
    #[must_use]
    pub fn check_finger(
        &self,
        finger: usize,
        object_pose: &Isometry3,
        link_poses: &[Isometry3],
        holding: &[bool],
    ) -> Option<Collision> {
        self.check_links(object_pose, link_poses, holding, Some(finger))
    }

    /// First collision of finger `finger`'s links with the object, the palm or an obstacle,
    /// the other fingers left out (where they will be is not known: a finger's room along a
    /// coming motion of the object).
    #[must_use]
    pub fn check_finger_against_statics(
        &self,
        finger: usize,
        object_pose: &Isometry3,
        link_poses: &[Isometry3],
        holding: &[bool],
    ) -> Option<Collision> {
        (0..self.links.len()).filter(|&k| self.finger_of[k] == finger).find_map(|k| {
            self.check_link_against_statics(k, &self.world_capsule(k, link_poses), link_poses, object_pose, holding)
        })
    }

    /// First collision of the object with the palm or an obstacle.
    #[must_use]
    pub fn check_object(&self, object_pose: &Isometry3) -> Option<Collision> {
        self.check_object_with(object_pose, CLEARANCE_MARGIN)
    }

    /// First body among the palm and the obstacles that the object at `object_pose` comes
    /// within `margin` of (at least [`CLEARANCE_MARGIN`]).
    #[must_use]
    pub fn check_object_with(&self, object_pose: &Isometry3, margin: Real) -> Option<Collision> {
        let margin = margin.max(CLEARANCE_MARGIN);
        let centre = object_pose * self.object_centre;
        let statics = std::iter::once((Body::Palm, &self.palm))
            .chain(self.obstacles.iter().enumerate().map(|(i, o)| (Body::Obstacle(i), o)));
        for (body, placed) in statics {
            if spheres_apart(&centre, self.object_radius + margin, &placed.centre, placed.radius)
                || placed.box_clear_of(&centre, &centre, self.object_radius + margin)
            {
                continue;
            }
            // The object's bounding ball against the exact static shape: one GJK query that
            // clears most poses near a flat palm, where the spheres above cannot.
            let ball = Isometry3::translation(centre.x, centre.y, centre.z);
            let bound = parry3d_f64::shape::Ball::new(self.object_radius);
            if query::distance(&ball, &bound, &placed.pose, &*placed.shape).is_ok_and(|d| d > margin) {
                continue;
            }
            if self.surely_meets(placed, &|p: &Point3| object_pose * p) {
                return Some(Collision { a: Body::Object, b: body });
            }
            // A ball inside the object that meets the shape is a collision for sure; one that
            // only comes within the margin of a shape too long to fit inside the object is
            // too: the shortest segment between them leaves the object, so its surface is
            // nearer still. The mesh test was 11% of the object path planned alone, past the
            // pillar of sphere_obstacle; it is left the band between the two balls.
            let inner = parry3d_f64::shape::Ball::new(self.object_inner_radius);
            if self.object_inner_radius > 0.0 {
                let meets = if placed.span > 2.0 * self.object_radius {
                    query::distance(&ball, &inner, &placed.pose, &*placed.shape).is_ok_and(|d| d <= margin)
                } else {
                    query::intersection_test(&ball, &inner, &placed.pose, &*placed.shape).unwrap_or(false)
                };
                if meets {
                    return Some(Collision { a: Body::Object, b: body });
                }
            }
            if self.object_within(object_pose, placed, margin) {
                return Some(Collision { a: Body::Object, b: body });
            }
        }
        None
    }

    /// Whether the object, placed by `place` (object-frame points to world ones), surely
    /// meets a triangle-mesh static body: the body's surface passes through one of the
    /// object's inner balls, by the body's distance bounds, so either the two surfaces
    /// cross or the body's surface lies inside the object.
    /// [`CollisionChecker::check_object`] then reports a collision (it makes this test
    /// too); `false` says nothing. A few operations per ball: the grasp-first placement
    /// search asks it of every placement it finds, and goes on past those that collide.
    #[must_use]
    pub fn object_surely_meets_mesh(&self, place: impl Fn(&Point3) -> Point3) -> bool {
        std::iter::once(&self.palm).chain(&self.obstacles).any(|body| self.surely_meets(body, &place))
    }

    /// Whether `body`, a triangle mesh, surely passes through one of the object's inner
    /// balls, `place` mapping object-frame points to the world.
    fn surely_meets(&self, body: &Placed, place: &impl Fn(&Point3) -> Point3) -> bool {
        body.mesh.as_ref().is_some_and(|mesh| {
            self.object_inner_balls.iter().any(|(centre, radius)| {
                mesh.bounds.surely_within(&body.pose.inverse_transform_point(&place(centre)), *radius)
            })
        })
    }

    /// Whether the object at `pose` comes within `margin` of `placed`: two meshes through
    /// the object's tree and the obstacle's distance bounds, else parry's query.
    fn object_within(&self, pose: &Isometry3, placed: &Placed, margin: Real) -> bool {
        match (&self.object_tree, &placed.mesh) {
            (Some(object), Some(mesh)) => super::mesh_mesh::meshes_within(pose, object, &placed.pose, mesh, margin),
            _ => intersects_with_margin(pose, &*self.object, &placed.pose, &*placed.shape, margin),
        }
    }

    fn world_capsules(&self, link_poses: &[Isometry3], out: &mut [WorldCapsule]) {
        for (k, capsule) in out.iter_mut().enumerate().take(self.links.len()) {
            *capsule = self.world_capsule(k, link_poses);
        }
    }

    /// Link `k`'s inflated capsule placed by `link_poses`.
    fn world_capsule(&self, k: usize, link_poses: &[Isometry3]) -> WorldCapsule {
        let inflated = &self.links[k].inflated;
        WorldCapsule::new(link_poses[k] * inflated.segment.a, link_poses[k] * inflated.segment.b, inflated.radius)
    }

    fn check_links(
        &self,
        object_pose: &Isometry3,
        link_poses: &[Isometry3],
        holding: &[bool],
        only_finger: Option<usize>,
    ) -> Option<Collision> {
        debug_assert_eq!(link_poses.len(), self.links.len());
        // Filling a buffer of MAX_LINKS capsules was 6% of sphere_obstacle seed 0 (a
        // regrasp's every step): a small hand's fit on the stack, a large one's on the heap.
        let n = self.links.len();
        if n <= STACK_LINKS {
            let mut world = [WorldCapsule::default(); STACK_LINKS];
            self.check_links_in(&mut world[..n], object_pose, link_poses, holding, only_finger)
        } else {
            self.check_links_in(&mut vec![WorldCapsule::default(); n], object_pose, link_poses, holding, only_finger)
        }
    }

    /// [`Self::check_links`] with `world` (one entry per link) to place the capsules in.
    fn check_links_in(
        &self,
        world: &mut [WorldCapsule],
        object_pose: &Isometry3,
        link_poses: &[Isometry3],
        holding: &[bool],
        only_finger: Option<usize>,
    ) -> Option<Collision> {
        self.world_capsules(link_poses, world);
        for k in 0..self.links.len() {
            let finger = self.finger_of[k];
            if only_finger.is_some_and(|f| f != finger) {
                continue;
            }
            if let Some(c) = self.check_link_against_statics(k, &world[k], link_poses, object_pose, holding) {
                return Some(c);
            }
            if let Some(c) = self.check_link_against_links(k, world, only_finger) {
                return Some(c);
            }
        }
        None
    }

    fn check_link_against_statics(
        &self,
        k: usize,
        capsule: &WorldCapsule,
        link_poses: &[Isometry3],
        object_pose: &Isometry3,
        holding: &[bool],
    ) -> Option<Collision> {
        let body = self.body_of(k);
        let (centre, radius) = capsule.bounding();
        let pose = &link_poses[k];
        let link = &self.links[k];
        // Object.
        let object_centre = object_pose * self.object_centre;
        if !spheres_apart(&centre, radius, &object_centre, self.object_radius) {
            let is_holding_tip = holding[self.finger_of[k]] && self.is_tip(k);
            let probe = if is_holding_tip { &link.tip_band } else { &link.inflated };
            let hit = self.capsule_touches_object(pose, probe, object_pose, is_holding_tip)
                || self.segment_inside_object(capsule, object_pose);
            if hit {
                return Some(Collision { a: body, b: Body::Object });
            }
        }
        // Palm, except for the finger's first link which is joined to it, and exclusions.
        if self.palm_tested[k]
            && !spheres_apart(&centre, radius, &self.palm.centre, self.palm.radius)
            && !self.palm.box_clear_of(&capsule.a, &capsule.b, capsule.radius)
            && query::intersection_test(pose, &link.inflated, &self.palm.pose, &*self.palm.shape).unwrap_or(true)
        {
            return Some(Collision { a: body, b: Body::Palm });
        }
        for (i, obstacle) in self.obstacles.iter().enumerate() {
            if !spheres_apart(&centre, radius, &obstacle.centre, obstacle.radius)
                && !obstacle.box_clear_of(&capsule.a, &capsule.b, capsule.radius)
                && obstacle.cylinder.and_then(|c| c.meets(&capsule.a, &capsule.b, capsule.radius)).unwrap_or_else(
                    || query::intersection_test(pose, &link.inflated, &obstacle.pose, &*obstacle.shape).unwrap_or(true),
                )
            {
                return Some(Collision { a: body, b: Body::Obstacle(i) });
            }
        }
        None
    }

    /// Whether a link capsule (in its link frame at `pose`) touches the object's surface.
    fn capsule_touches_object(
        &self,
        pose: &Isometry3,
        capsule: &Capsule,
        object_pose: &Isometry3,
        holding_tip: bool,
    ) -> bool {
        if let (Some(r), false) = (self.object_ball, holding_tip) {
            let to_object = object_pose.inverse() * pose;
            let (a, b) = (to_object * capsule.segment.a, to_object * capsule.segment.b);
            let reach = r + capsule.radius;
            return super::capsule_mesh::point_segment_distance_squared(&Point3::origin(), &a, &b) <= reach * reach;
        }
        match &self.object_mesh {
            Some(mesh) => {
                let to_object = object_pose.inverse() * pose;
                let (a, b) = (to_object * capsule.segment.a, to_object * capsule.segment.b);
                mesh.touches(&a, &b, capsule.radius)
            }
            None => query::intersection_test(pose, capsule, object_pose, &*self.object).unwrap_or(true),
        }
    }

    /// A link entirely inside the object touches none of its triangles: test one point.
    fn segment_inside_object(&self, capsule: &WorldCapsule, object_pose: &Isometry3) -> bool {
        let local = object_pose.inverse_transform_point(&capsule.a);
        if (local - self.object_centre).norm() > self.object_radius {
            return false;
        }
        self.object.contains_local_point(&local)
    }

    fn is_tip(&self, k: usize) -> bool {
        k + 1 == self.links.len() || self.finger_of[k + 1] != self.finger_of[k]
    }

    fn check_link_against_links(
        &self,
        k: usize,
        world: &[WorldCapsule],
        only_finger: Option<usize>,
    ) -> Option<Collision> {
        let finger = self.finger_of[k];
        // Each unordered pair once, unless only one finger moves (then against all others).
        let start = if only_finger.is_some() { 0 } else { k + 1 };
        for j in start..self.links.len() {
            if j == k {
                continue;
            }
            let same_finger = self.finger_of[j] == finger;
            if same_finger && self.index_in_finger[j].abs_diff(self.index_in_finger[k]) < 2 {
                continue; // joined by a joint
            }
            if self.link_excluded[k].checked_shr(j as u32).unwrap_or(0) & 1 == 1 {
                continue;
            }
            let (a, b) = (&world[k], &world[j]);
            // Bounding balls first: most pairs of links, of fingers apart, are settled by
            // them (the segment distance was a tenth of the sphere task's instructions).
            let ((ca, ra), (cb, rb)) = (a.bounding(), b.bounding());
            if spheres_apart(&ca, ra + LINK_BALL_SLACK, &cb, rb) {
                continue;
            }
            let reach = a.radius + b.radius;
            if segment_segment_distance_squared(&a.a, &a.b, &b.a, &b.b) <= reach * reach {
                return Some(Collision { a: self.body_of(k), b: self.body_of(j) });
            }
        }
        None
    }

    /// Smallest distance between tested pairs (negative inside), with holding tips excluded;
    /// `Real::INFINITY` when there is nothing to measure. Slower than [`Self::check`].
    #[must_use]
    pub fn clearance(&self, object_pose: &Isometry3, link_poses: &[Isometry3], holding: &[bool]) -> Real {
        let mut best = Real::INFINITY;
        let mut update = |d: Result<Real, _>| {
            if let Ok(d) = d {
                best = Real::min(best, d);
            }
        };
        update(query::distance(object_pose, &*self.object, &self.palm.pose, &*self.palm.shape));
        for o in &self.obstacles {
            update(query::distance(object_pose, &*self.object, &o.pose, &*o.shape));
        }
        for (k, link) in self.links.iter().enumerate() {
            let pose = &link_poses[k];
            if !(holding[self.finger_of[k]] && self.is_tip(k)) {
                update(query::distance(pose, &link.exact, object_pose, &*self.object));
            }
            if self.palm_tested[k] {
                update(query::distance(pose, &link.exact, &self.palm.pose, &*self.palm.shape));
            }
            for o in &self.obstacles {
                update(query::distance(pose, &link.exact, &o.pose, &*o.shape));
            }
        }
        let mut world = vec![WorldCapsule::default(); self.links.len()];
        self.world_capsules(link_poses, &mut world);
        for k in 0..self.links.len() {
            for j in k + 1..self.links.len() {
                let joined = self.finger_of[j] == self.finger_of[k]
                    && self.index_in_finger[j].abs_diff(self.index_in_finger[k]) < 2;
                if joined || self.link_excluded[k].checked_shr(j as u32).unwrap_or(0) & 1 == 1 {
                    continue;
                }
                let d2 = segment_segment_distance_squared(&world[k].a, &world[k].b, &world[j].a, &world[j].b);
                best = best.min(d2.sqrt() - self.links[k].exact.radius - self.links[j].exact.radius);
            }
        }
        best
    }
}

/// Whether two shapes come closer than `margin`.
fn intersects_with_margin(p1: &Isometry3, s1: &dyn Shape, p2: &Isometry3, s2: &dyn Shape, margin: Real) -> bool {
    match query::closest_points(p1, s1, p2, s2, margin) {
        Ok(query::ClosestPoints::Disjoint) => false,
        Ok(_) => true,
        Err(_) => query::intersection_test(p1, s1, p2, s2).unwrap_or(true),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;
    use std::path::Path;

    #[test]
    fn the_exact_ball_test_is_conservative_against_its_tessellation() {
        // Capsules near the sphere object: whenever the closed-form ball test finds one
        // clear, the mesh test (what the verifier checks) must too; and the two disagree
        // only within the tessellation tolerance of the surface.
        use crate::math::Vector3;
        use rand::{Rng, SeedableRng};
        let scene = sphere_scene();
        let r = scene.object.exact_ball.expect("the sphere scene's object is a sphere");
        let tester = super::super::capsule_mesh::CapsuleMeshTester::new(scene.object.surface.shape().clone());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (mut clear, mut disagree) = (0, 0);
        for _ in 0..20_000 {
            let a = Point3::from(Vector3::from_fn(|_, _| rng.random_range(-0.06..0.06)));
            let b = a + Vector3::from_fn(|_, _| rng.random_range(-0.03..0.03));
            let radius = rng.random_range(0.0..0.01);
            let reach = r + radius;
            let ball =
                super::super::capsule_mesh::point_segment_distance_squared(&Point3::origin(), &a, &b) <= reach * reach;
            let inside = a.coords.norm() < r && b.coords.norm() < r;
            if inside {
                continue; // a capsule wholly inside touches no triangle; the checker tests it apart
            }
            let mesh = tester.touches(&a, &b, radius);
            if !ball {
                clear += 1;
                assert!(!mesh, "ball clear, mesh touched: {a} {b} {radius}");
            } else if !mesh {
                disagree += 1;
                let d = super::super::capsule_mesh::point_segment_distance_squared(&Point3::origin(), &a, &b).sqrt();
                // Within the scene tessellation tolerance (the default, 5e-5 m).
                assert!(d > reach - 5e-5 - 1e-9, "disagree {} from the surface", reach - d);
            }
        }
        assert!(clear > 1000, "{clear} clear capsules");
        assert!(disagree < 200, "{disagree} disagreements");
    }

    /// The checker a scene's world builds.
    fn checker_of(scene: &Scene) -> CollisionChecker {
        let object = &scene.object;
        CollisionChecker::for_object(
            &scene.hand,
            object.body.shape.clone(),
            &object.surface,
            object.exact_ball,
            &scene.obstacles,
        )
    }

    fn sphere_scene() -> Scene {
        Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/sphere.toml")).expect("bundled scene")
    }

    fn poses(scene: &Scene, joints: &[Vec<Real>]) -> Vec<Isometry3> {
        let mut out = Vec::new();
        for (f, q) in scene.hand.fingers.iter().zip(joints) {
            let mut p = vec![Isometry3::identity(); f.dof()];
            f.forward(q, &mut p);
            out.extend(p);
        }
        out
    }

    #[test]
    fn object_check_filters_agree_with_the_exact_mesh_test() {
        use rand::{Rng, SeedableRng};
        let scene = sphere_scene();
        let checker = checker_of(&scene);
        let c = &checker;
        assert!((c.object_inner_radius - 0.035).abs() < 1e-4, "inner radius {}", c.object_inner_radius);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (mut hits, mut misses) = (0, 0);
        for _ in 0..400 {
            let t = crate::math::Vector3::new(
                rng.random_range(-0.06..0.06),
                rng.random_range(-0.06..0.06),
                rng.random_range(-0.06..0.06),
            );
            let pose = Isometry3::from_parts(t.into(), crate::config::random_rotation(&mut rng));
            let exact = intersects_with_margin(&pose, &*c.object, &c.palm.pose, &*c.palm.shape, CLEARANCE_MARGIN);
            assert_eq!(c.check_object(&pose).is_some(), exact, "pose {pose:?}");
            if exact {
                hits += 1
            } else {
                misses += 1
            }
        }
        assert!(hits > 50 && misses > 50, "{hits} hits, {misses} misses");
    }

    #[test]
    fn the_bulb_is_surely_in_the_socket_only_where_the_mesh_test_says_so() {
        // Bulb poses about the socket's rim and bore: where the inner balls' bounds say the
        // socket's surface passes through the bulb, the surface test agrees, and the whole
        // object check gives the surface test's answer everywhere.
        use rand::{Rng, SeedableRng};
        let scene =
            Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/bulb.toml")).expect("bundled scene");
        let checker = checker_of(&scene);
        let c = &checker;
        // The globe's ball (30 mm), then the cap's (12 mm).
        let balls = &c.object_inner_balls;
        assert!(balls.len() >= 2 && balls[0].1 > 0.029 && balls[1].1 > 0.011, "{balls:?}");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(15);
        let (mut sure, mut hits, mut misses) = (0, 0, 0);
        for _ in 0..1500 {
            let t = crate::math::Vector3::new(
                rng.random_range(-0.04..0.04),
                rng.random_range(-0.04..0.04),
                rng.random_range(0.06..0.15),
            );
            let pose = Isometry3::from_parts(t.into(), crate::config::random_rotation(&mut rng));
            let statics = std::iter::once(&c.palm).chain(&c.obstacles);
            let exact = statics.into_iter().any(|p| c.object_within(&pose, p, CLEARANCE_MARGIN));
            if c.object_surely_meets_mesh(|p| pose * p) {
                assert!(exact, "surely in the socket, yet clear: pose {pose:?}");
                sure += 1;
            }
            assert_eq!(c.check_object(&pose).is_some(), exact, "pose {pose:?}");
            if exact {
                hits += 1
            } else {
                misses += 1
            }
        }
        // Measured: the bounds decide 805 of the 868 collisions (632 misses).
        assert!(4 * sure > 3 * hits && misses > 300, "{sure} sure of {hits} hits, {misses} misses");
    }

    #[test]
    fn the_object_check_with_a_margin_agrees_with_the_mesh_test_beside_a_pillar() {
        // The sphere of sphere_obstacle (a tessellation) with its centre 25-31 mm from the
        // pillar's axis, within and around the margin of the object path: the inner-ball
        // shortcut must give the mesh test's answer.
        use rand::{Rng, SeedableRng};
        let scene = Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/sphere_obstacle.toml"))
            .expect("bundled scene");
        let checker = checker_of(&scene);
        let c = &checker;
        let pillar = &c.obstacles[0];
        assert!(pillar.span > 2.0 * c.object_radius && c.object_inner_radius > 0.0);
        let axis = Point3::new(0.021920310216782973, 0.021920310216782973, 0.07);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(14);
        let (mut hits, mut misses) = (0, 0);
        for i in 0..3000 {
            let margin = if i % 2 == 0 { 2.5e-4 } else { CLEARANCE_MARGIN };
            let (angle, d, z) = (
                rng.random_range(0.0..std::f64::consts::TAU),
                rng.random_range(0.025..0.031),
                rng.random_range(0.03..0.11),
            );
            let centre = axis + crate::math::Vector3::new(d * angle.cos(), d * angle.sin(), z - axis.z);
            let pose = Isometry3::from_parts(centre.coords.into(), crate::config::random_rotation(&mut rng));
            let statics = std::iter::once(&c.palm).chain(&c.obstacles);
            let exact =
                statics.into_iter().any(|p| intersects_with_margin(&pose, &*c.object, &p.pose, &*p.shape, margin));
            assert_eq!(c.check_object_with(&pose, margin).is_some(), exact, "pose {pose:?} margin {margin}");
            if exact {
                hits += 1
            } else {
                misses += 1
            }
        }
        assert!(hits > 500 && misses > 500, "{hits} hits, {misses} misses");
    }

    #[test]
    fn a_capsule_beyond_a_face_of_the_box_never_touches_the_shape() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        let kinds = [
            ShapeKind::Cylinder { radius: 0.05, half_height: 0.005 },
            ShapeKind::Cylinder { radius: 0.0025, half_height: 0.07 },
            ShapeKind::Box { half_extents: [0.02, 0.01, 0.03] },
        ];
        let (mut cleared, mut touching) = (0, 0);
        for kind in kinds {
            let body = BodyShape::new(kind, 1e-4).unwrap();
            let pose = Isometry3::from_parts(
                crate::math::Vector3::new(0.01, -0.02, 0.03).into(),
                crate::config::random_rotation(&mut rng),
            );
            let placed = Placed::new(&body, pose);
            for _ in 0..3000 {
                let point = |rng: &mut rand_chacha::ChaCha8Rng| {
                    Point3::new(rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1), rng.random_range(-0.05..0.12))
                };
                let (a, b, r) = (point(&mut rng), point(&mut rng), rng.random_range(0.001..0.02));
                let hit = query::intersection_test(
                    &Isometry3::identity(),
                    &Capsule::new(a, b, r),
                    &placed.pose,
                    &*placed.shape,
                )
                .unwrap();
                if placed.box_clear_of(&a, &b, r) {
                    assert!(!hit, "a {a:?} b {b:?} r {r}");
                    cleared += 1;
                }
                touching += usize::from(hit);
            }
        }
        assert!(cleared > 1000 && touching > 300, "{cleared} cleared, {touching} touching");
    }

    #[test]
    fn the_cylinder_bounds_agree_with_gjk_wherever_they_decide() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
        let kinds = [
            ShapeKind::Cylinder { radius: 0.0025, half_height: 0.07 },
            ShapeKind::Cylinder { radius: 0.02, half_height: 0.03 },
            ShapeKind::Cylinder { radius: 0.05, half_height: 0.005 },
        ];
        let (mut missed, mut met, mut undecided) = (0, 0, 0);
        for kind in kinds {
            let body = BodyShape::new(kind, 1e-4).unwrap();
            let pose = Isometry3::from_parts(
                crate::math::Vector3::new(0.01, -0.02, 0.03).into(),
                crate::config::random_rotation(&mut rng),
            );
            let placed = Placed::new(&body, pose);
            let bounds = placed.cylinder.expect("a cylinder has bounds");
            for _ in 0..4000 {
                let point = |rng: &mut rand_chacha::ChaCha8Rng| {
                    pose * Point3::new(
                        rng.random_range(-0.06..0.06),
                        rng.random_range(-0.06..0.06),
                        rng.random_range(-0.09..0.09),
                    )
                };
                let (a, b, r) = (point(&mut rng), point(&mut rng), rng.random_range(0.001..0.02));
                let hit = query::intersection_test(
                    &Isometry3::identity(),
                    &Capsule::new(a, b, r),
                    &placed.pose,
                    &*placed.shape,
                )
                .unwrap();
                match bounds.meets(&a, &b, r) {
                    Some(m) => {
                        assert_eq!(m, hit, "a {a:?} b {b:?} r {r}");
                        if m {
                            met += 1
                        } else {
                            missed += 1
                        }
                    }
                    None => undecided += 1,
                }
            }
        }
        assert!(missed > 1000 && met > 1000 && undecided < 4000, "{missed} missed, {met} met, {undecided} undecided");
    }

    #[test]
    fn straight_fingers_clear_a_high_object_and_hit_a_low_one() {
        let scene = sphere_scene();
        let checker = CollisionChecker::new(
            &scene.hand,
            scene.object.body.shape.clone(),
            scene.object.surface.centroid(),
            scene.object.surface.characteristic_length(),
            &[],
        );
        let straight: Vec<Vec<Real>> = scene.hand.fingers.iter().map(|f| vec![0.0; f.dof()]).collect();
        let links = poses(&scene, &straight);
        let free = [false; 4];
        let high = Isometry3::translation(0.0, 0.0, 0.3);
        assert_eq!(checker.check(&high, &links, &free), None);
        // Resting on the palm: the object touches it.
        let low = Isometry3::translation(0.0, 0.0, 0.03);
        assert_eq!(checker.check(&low, &links, &free), Some(Collision { a: Body::Object, b: Body::Palm }));
        // Pushed against the finger at 45 degrees, at its height: that finger's link touches it.
        let among = Isometry3::translation(0.02, 0.02, 0.08);
        let hit = checker.check(&among, &links, &free).expect("collides");
        assert!(matches!(hit.a, Body::Link { .. }) && hit.b == Body::Object, "{hit:?}");
        assert!(checker.clearance(&high, &links, &free) > 0.0);
    }

    #[test]
    fn fingers_folded_into_each_other_collide() {
        let scene = sphere_scene();
        let checker = CollisionChecker::new(
            &scene.hand,
            scene.object.body.shape.clone(),
            scene.object.surface.centroid(),
            scene.object.surface.characteristic_length(),
            &[],
        );
        // Every finger curled fully inward: the tips meet on the axis.
        let curled: Vec<Vec<Real>> = scene.hand.fingers.iter().map(|_| vec![0.0, 0.75, 0.8]).collect();
        let links = poses(&scene, &curled);
        let far = Isometry3::translation(0.0, 0.0, 1.0);
        let hit = checker.check(&far, &links, &[false; 4]).expect("fingers collide");
        assert!(matches!((hit.a, hit.b), (Body::Link { .. }, Body::Link { .. })), "{hit:?}");
    }
}
