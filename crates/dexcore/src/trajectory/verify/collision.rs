//! Rule 3, collision: no two bodies among palm, links, object and obstacles touch or
//! interpenetrate, except bodies joined by a joint and a holding finger's tip link, which
//! must touch the object within [`TOUCH_TOLERANCE`]. Checked at every waypoint and halfway
//! to the next (a finer resolution than the planner's), on every core, the report in
//! waypoint order whatever the thread count.
//!
//! Speed: most waypoints are regrasps, where all but one finger and the object stand still.
//! Each body pair remembers its last inputs (the exact bits of both poses, and for a tip
//! its contact point) and its findings; the same inputs give the same findings, so only
//! pairs that moved are measured again. Bodies whose convex hulls are apart (a GJK distance
//! on the hulls, which contain the bodies) cannot touch, so the mesh-to-mesh test runs only
//! for hulls that meet. A holding tip's penetration into the object is first measured on the
//! hulls (one EPA): separating the hulls separates every pair of triangles, so the hulls'
//! depth bounds the meshes' from above, and only a hull depth beyond the tolerance needs the
//! mesh-to-mesh query. These shortcuts keep the check exact.

use std::sync::Arc;

use parry3d_f64::query;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{ConvexPolyhedron, TriMesh, TriMeshFlags};

use super::validate::Checked;
use super::{exceeds, panic_message, Report, Rule, Violation};
use crate::math::{Isometry3, Point3, Real};
use crate::trajectory::format::{MeshJson, TrajectoryFile};

/// Touching band of a holding tip (rules 3 and 4), on the planner's geometry.
pub const TOUCH_TOLERANCE: Real = 1e-4;
/// How far exported meshes may deviate from the planner's geometry (the format's rule 3):
/// distances measured between meshes get this much more slack.
pub const MESH_DEVIATION: Real = 2e-4;
/// Most threads: beyond, the chunks get too small to pay for themselves.
const MAX_THREADS: usize = 16;
/// Hulls at least this far apart prove that their bodies do not touch (m): well above the
/// rounding of a GJK distance, well below any gap that matters.
const HULL_GAP: Real = 1e-6;

/// A body of the file: its parry mesh and a bounding ball in its own frame.
pub(super) struct MeshBody {
    pub shape: TriMesh,
    /// The convex hull of the vertices, when it can be built.
    hull: Option<ConvexPolyhedron>,
    centre: Point3,
    radius: Real,
}

/// Why a mesh could not be loaded: the field and the reason.
pub(super) struct MeshError {
    pub field: String,
    pub reason: String,
}

impl MeshBody {
    /// A validated mesh (finite vertices, indices in range) as a parry mesh.
    fn load(m: &MeshJson, field: String) -> Result<MeshBody, MeshError> {
        let vertices: Vec<Point3> = m.vertices.iter().map(|v| Point3::from(*v)).collect();
        let (lo, hi) = vertices.iter().fold((vertices[0], vertices[0]), |(lo, hi), v| (lo.inf(v), hi.sup(v)));
        let centre = nalgebra::center(&lo, &hi);
        let radius = vertices.iter().map(|v| (v - centre).norm()).fold(0.0, Real::max);
        // Without a hull the exact mesh test runs for every nearby pair: slower, still exact.
        let hull = std::panic::catch_unwind(|| ConvexPolyhedron::from_convex_hull(&vertices)).ok().flatten();
        let built = std::panic::catch_unwind(|| {
            TriMesh::with_flags(
                vertices,
                m.triangles.clone(),
                TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES,
            )
        });
        match built {
            Ok(Ok(shape)) => Ok(MeshBody { shape, hull, centre, radius }),
            Ok(Err(e)) => Err(MeshError { field, reason: format!("mesh rejected: {e:?}") }),
            Err(p) => Err(MeshError { field, reason: format!("mesh rejected: {}", panic_message(&*p)) }),
        }
    }
}

/// Every body of the file, in its own frame; bodies with the same mesh (the fingers of a
/// hand are usually alike) share one.
pub(super) struct Bodies {
    pub palm: Arc<MeshBody>,
    pub object: Arc<MeshBody>,
    pub obstacles: Vec<Arc<MeshBody>>,
    /// Per finger, per link.
    pub links: Vec<Vec<Arc<MeshBody>>>,
}

/// Loads each distinct mesh once.
struct Loader<'f> {
    loaded: Vec<(&'f MeshJson, Arc<MeshBody>)>,
}

impl<'f> Loader<'f> {
    fn load(&mut self, m: &'f MeshJson, field: String) -> Result<Arc<MeshBody>, MeshError> {
        if let Some((_, body)) = self.loaded.iter().find(|(seen, _)| *seen == m) {
            return Ok(body.clone());
        }
        let body = Arc::new(MeshBody::load(m, field)?);
        self.loaded.push((m, body.clone()));
        Ok(body)
    }
}

impl Bodies {
    /// The bodies of a file whose meshes passed the structural pass.
    pub(super) fn load(file: &TrajectoryFile) -> Result<Bodies, MeshError> {
        let mut loader = Loader { loaded: Vec::new() };
        let palm = loader.load(&file.palm.mesh, "palm.mesh".into())?;
        let object = loader.load(&file.object.mesh, "object.mesh".into())?;
        let obstacles = file
            .obstacles
            .iter()
            .enumerate()
            .map(|(o, b)| loader.load(&b.mesh, format!("obstacles[{o}].mesh")))
            .collect::<Result<_, _>>()?;
        let links = file
            .fingers
            .iter()
            .enumerate()
            .map(|(f, finger)| {
                finger
                    .links
                    .iter()
                    .enumerate()
                    .map(|(k, l)| loader.load(&l.mesh, format!("fingers[{f}].links[{k}].mesh")))
                    .collect::<Result<Vec<_>, _>>()
            })
            .collect::<Result<_, _>>()?;
        Ok(Bodies { palm, object, obstacles, links })
    }
}

/// A body, by role.
#[derive(Clone, Copy)]
enum Body {
    Palm,
    Object,
    Obstacle(usize),
    Link(usize, usize),
}

/// Two bodies to test against each other; `tip` when the first is finger `f`'s tip link and
/// the second the object.
struct Pair {
    a: Body,
    b: Body,
    tip_of: Option<usize>,
}

/// Every pair the rule tests, in report order.
fn pairs(file: &Checked<'_>) -> Vec<Pair> {
    let bodies = &file.bodies;
    let mut out = vec![Pair { a: Body::Object, b: Body::Palm, tip_of: None }];
    out.extend((0..bodies.obstacles.len()).map(|o| Pair { a: Body::Object, b: Body::Obstacle(o), tip_of: None }));
    for (f, links) in bodies.links.iter().enumerate() {
        for k in 0..links.len() {
            let link = Body::Link(f, k);
            let tip_of = (k == file.file.fingers[f].tip_link).then_some(f);
            out.push(Pair { a: link, b: Body::Object, tip_of });
            if k > 0 && !excluded(file, [f, k], None) {
                out.push(Pair { a: link, b: Body::Palm, tip_of: None });
            }
            out.extend((0..bodies.obstacles.len()).map(|o| Pair { a: link, b: Body::Obstacle(o), tip_of: None }));
            for (g, others) in bodies.links.iter().enumerate().skip(f) {
                for m in 0..others.len() {
                    let joined_or_seen = g == f && (m <= k || m - k < 2);
                    if !joined_or_seen && !excluded(file, [f, k], Some([g, m])) {
                        out.push(Pair { a: link, b: Body::Link(g, m), tip_of: None });
                    }
                }
            }
        }
    }
    out
}

/// Whether the file's `collision_exclusions` list link `a` against `b` (the palm if `None`).
fn excluded(file: &Checked<'_>, a: [usize; 2], b: Option<[usize; 2]>) -> bool {
    file.file.collision_exclusions.iter().any(|e| (e.a == a && e.b == b) || (b == Some(e.a) && e.b == Some(a)))
}

fn name(b: Body) -> String {
    match b {
        Body::Palm => "the palm".into(),
        Body::Object => "the object".into(),
        Body::Obstacle(o) => format!("obstacle {o}"),
        Body::Link(f, k) => format!("finger {f} link {k}"),
    }
}

/// A state to check: poses of everything and who holds where.
struct State {
    object: Isometry3,
    links: Vec<Vec<Isometry3>>,
    /// Which fingers hold.
    holding: Vec<bool>,
    /// World contact point of each holding finger, where it must touch.
    contacts: Vec<Option<Point3>>,
    /// Holding tips must touch (at waypoints; not between them).
    must_touch: bool,
}

fn state_at(file: &Checked<'_>, i: usize) -> State {
    let w = &file.waypoints[i];
    let mut contacts = vec![None; file.file.fingers.len()];
    for c in &file.file.waypoints[i].contacts {
        contacts[c.finger] = Some(w.object * Point3::from(c.point));
    }
    let holding = contacts.iter().map(Option::is_some).collect();
    State { object: w.object, links: w.links.clone(), holding, contacts, must_touch: true }
}

/// Halfway between two poses; exactly the pose when both are the same, so that a body at
/// rest keeps the very same pose (and its pairs' remembered findings).
fn halfway(p: &Isometry3, q: &Isometry3) -> Isometry3 {
    if p == q {
        *p
    } else {
        p.lerp_slerp(q, 0.5)
    }
}

fn midway(a: &State, b: &State) -> State {
    State {
        object: halfway(&a.object, &b.object),
        links: a
            .links
            .iter()
            .zip(&b.links)
            .map(|(la, lb)| la.iter().zip(lb).map(|(p, q)| halfway(p, q)).collect())
            .collect(),
        // Holding through the step when both ends hold; touching is not demanded in between.
        holding: a.holding.iter().zip(&b.holding).map(|(x, y)| *x && *y).collect(),
        contacts: vec![None; a.contacts.len()],
        must_touch: false,
    }
}

/// Everything a pair's findings depend on, as exact bits.
type Key = [u64; 19];

fn key(pa: &Isometry3, pb: &Isometry3, contact: Option<&Point3>, holding: bool, must_touch: bool) -> Key {
    let mut k = [0; 19];
    let values = pa.translation.vector.iter().chain(pa.rotation.coords.iter()).chain(pb.translation.vector.iter());
    for (slot, x) in k.iter_mut().zip(values.chain(pb.rotation.coords.iter())) {
        *slot = x.to_bits();
    }
    if let Some(c) = contact {
        for (slot, x) in k[14..17].iter_mut().zip(c.iter()) {
            *slot = x.to_bits();
        }
    }
    k[17] = u64::from(holding);
    k[18] = u64::from(must_touch);
    k
}

/// One finding of a pair: what and by how much.
type Hit = (String, Option<Real>);

/// The last inputs and findings of each pair, one slot for waypoints and one for the
/// states halfway between them (they alternate).
struct Memo {
    last: Vec<Option<(Key, Vec<Hit>)>>,
}

fn far_apart(a: &MeshBody, pa: &Isometry3, b: &MeshBody, pb: &Isometry3) -> bool {
    let r = a.radius + b.radius + TOUCH_TOLERANCE;
    (pa * a.centre - pb * b.centre).norm_squared() > r * r
}

/// Whether the bodies' hulls are proven apart by more than `gap`; false when unknown.
fn hulls_apart(a: &MeshBody, pa: &Isometry3, b: &MeshBody, pb: &Isometry3, gap: Real) -> bool {
    match (&a.hull, &b.hull) {
        (Some(ha), Some(hb)) => query::distance(pa, ha, pb, hb).is_ok_and(|d| d > gap),
        _ => false,
    }
}

/// Whether two bodies touch or interpenetrate (including one inside the other); a failed
/// query counts as touching.
fn in_contact(a: &MeshBody, pa: &Isometry3, b: &MeshBody, pb: &Isometry3) -> bool {
    if far_apart(a, pa, b, pb) || hulls_apart(a, pa, b, pb, HULL_GAP) {
        return false;
    }
    if query::intersection_test(pa, &a.shape, pb, &b.shape).unwrap_or(true) {
        return true;
    }
    // No surfaces cross: one may still lie inside the other.
    let inside = |x: &MeshBody, px: &Isometry3, y: &MeshBody, py: &Isometry3| {
        let v = px * x.shape.vertices()[0];
        y.shape.contains_point(py, &v)
    };
    inside(a, pa, b, pb) || inside(b, pb, a, pa)
}

/// Whether the hulls of two bodies are proven to interpenetrate by at most `depth` (apart,
/// or overlapping that little); false when unknown.
fn hull_depth_within(a: &MeshBody, pa: &Isometry3, b: &MeshBody, pb: &Isometry3, depth: Real) -> bool {
    match (&a.hull, &b.hull) {
        (Some(ha), Some(hb)) => match query::contact(pa, ha, pb, hb, 0.0) {
            Ok(None) => true,
            Ok(Some(c)) => !exceeds(-c.dist, depth),
            Err(_) => false,
        },
        _ => false,
    }
}

/// A holding tip against the object: touching (at waypoints) and not penetrating.
fn tip_against_object(
    link: &MeshBody,
    lp: &Isometry3,
    object: &MeshBody,
    op: &Isometry3,
    contact: Option<&Point3>,
    must_touch: bool,
    hits: &mut Vec<Hit>,
) {
    let allowed = TOUCH_TOLERANCE + MESH_DEVIATION;
    if must_touch {
        // A contact point on the object's surface bounds the bodies' distance by its
        // distance to the tip: a cheap proof of touching; the mesh-to-mesh distance only
        // when it fails.
        let bound = contact.map_or(Real::INFINITY, |p| {
            object.shape.distance_to_point(op, p, false) + link.shape.distance_to_point(lp, p, false)
        });
        if exceeds(bound, allowed) {
            let distance = query::distance(lp, &link.shape, op, &object.shape).unwrap_or(Real::NAN);
            if exceeds(distance, allowed) {
                hits.push((format!("holds the object but is {distance:.2e} m away from it"), Some(distance)));
                return;
            }
        }
    }
    if far_apart(link, lp, object, op) {
        return;
    }
    if hull_depth_within(link, lp, object, op, TOUCH_TOLERANCE) {
        return;
    }
    match query::contact(lp, &link.shape, op, &object.shape, 0.0) {
        Ok(Some(c)) if exceeds(-c.dist, TOUCH_TOLERANCE) => {
            hits.push((format!("penetrates the object by {:.2e} m", -c.dist), Some(-c.dist)));
        }
        Ok(_) => {}
        Err(e) => hits.push((format!("cannot be measured against the object: {e:?}"), None)),
    }
}

fn pose_of<'s>(file: &'s Checked<'_>, s: &'s State, b: Body) -> (&'s MeshBody, &'s Isometry3) {
    let bodies = &file.bodies;
    match b {
        Body::Palm => (&bodies.palm, &file.palm),
        Body::Object => (&bodies.object, &s.object),
        Body::Obstacle(o) => (&bodies.obstacles[o], &file.obstacles[o]),
        Body::Link(f, k) => (&bodies.links[f][k], &s.links[f][k]),
    }
}

fn check_pair(file: &Checked<'_>, s: &State, pair: &Pair, hits: &mut Vec<Hit>) {
    let (a, pa) = pose_of(file, s, pair.a);
    let (b, pb) = pose_of(file, s, pair.b);
    match pair.tip_of {
        Some(f) if s.holding[f] => {
            tip_against_object(a, pa, b, pb, s.contacts[f].as_ref(), s.must_touch, hits);
        }
        _ => {
            if in_contact(a, pa, b, pb) {
                hits.push((format!("touches {}", name(pair.b)), None));
            }
        }
    }
}

fn check_state(
    file: &Checked<'_>,
    pairs: &[Pair],
    memo: &mut Memo,
    s: &State,
    at: usize,
    label: &str,
    report: &mut Report,
) {
    for (p, pair) in pairs.iter().enumerate() {
        let (_, pa) = pose_of(file, s, pair.a);
        let (_, pb) = pose_of(file, s, pair.b);
        let contact = pair.tip_of.and_then(|f| s.contacts[f]);
        let holding = pair.tip_of.is_some_and(|f| s.holding[f]);
        let k = key(pa, pb, contact.as_ref(), holding, s.must_touch);
        let slot = 2 * p + usize::from(s.must_touch);
        let hits = match &memo.last[slot] {
            Some((old, hits)) if *old == k => hits.clone(),
            _ => {
                let mut hits = Vec::new();
                check_pair(file, s, pair, &mut hits);
                memo.last[slot] = Some((k, hits.clone()));
                hits
            }
        };
        for (what, amount) in hits {
            let subject = match pair.a {
                Body::Object => "the object".to_string(),
                other => name(other),
            };
            report.add(Some(at), Rule::Collision, format!("{label}{subject} {what}"), amount);
        }
    }
}

/// Waypoint `i` and the step from `i - 1`, each guarded: a panic is a violation there.
fn check_waypoint(file: &Checked<'_>, pairs: &[Pair], memo: &mut Memo, i: usize, report: &mut Report) {
    let s = state_at(file, i);
    report.guarded(Rule::Collision, Some(i), |r| check_state(file, pairs, memo, &s, i, "", r));
    if i > 0 {
        let before = state_at(file, i - 1);
        let label = "halfway from the previous waypoint: ";
        report.guarded(Rule::Collision, Some(i), |r| check_state(file, pairs, memo, &midway(&before, &s), i, label, r));
    }
}

/// Rule 3 over the whole file, in contiguous chunks of waypoints, one per thread.
pub(super) fn check_collisions(file: &Checked<'_>, report: &mut Report) {
    let n = file.waypoints.len();
    let pairs = pairs(file);
    let threads = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get).clamp(1, MAX_THREADS);
    let chunk = n.div_ceil(threads);
    let parts: Vec<Vec<Violation>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let pairs = &pairs;
                let range = (t * chunk)..((t + 1) * chunk).min(n);
                let first = range.start;
                let handle = scope.spawn(move || {
                    let mut part = Report::default();
                    let mut memo = Memo { last: vec![None; 2 * pairs.len()] };
                    for i in range {
                        check_waypoint(file, pairs, &mut memo, i, &mut part);
                    }
                    part.violations
                });
                (first, handle)
            })
            .collect();
        handles
            .into_iter()
            .map(|(first, h)| {
                h.join().unwrap_or_else(|p| {
                    let message = format!("the check failed: {}", panic_message(&*p));
                    vec![Violation { waypoint: Some(first), rule: Rule::Collision, message, amount: None }]
                })
            })
            .collect()
    });
    report.violations.extend(parts.into_iter().flatten());
}
