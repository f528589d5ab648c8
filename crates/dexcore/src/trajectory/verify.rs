//! `dex verify`: re-checks a trajectory file against every rule of TRAJECTORY.md, on its own.
//!
//! It shares only geometry loading with the planner: bodies are the file's meshes (parry
//! BVH queries, not the planner's capsules), wrenches come from this file's own cone code and
//! stability from the convex hull of the wrenches (not the planner's LP), and kinematic
//! consistency is derived from the link poses alone (the file carries no joint axes).
//! Collisions are also checked halfway between consecutive waypoints, a finer resolution than
//! the planner's.
//!
//! Rule 6 with rolling contacts (`"rolling": true` in `contact_model`, thesis chapter 5): the
//! contact points of a transfer may move, continuously ([`MAX_ROLLING_STEP`] per waypoint on
//! the object and on the fingertip, the fingertip point read from the tip link's pose) and
//! without slipping ([`MAX_ROLLING_SLIP`]); the holding fingers stay the same. Without the
//! field, a transfer's contacts must stay fixed, as before.

use parry3d_f64::query;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{TriMesh, TriMeshFlags};

use super::format::{ContactJson, MeshJson, PoseJson, TrajectoryFile, FORMAT};
use crate::grasp::wrenches_epsilon_quality;
use crate::math::{orthonormal_basis, Isometry3, Point3, Quaternion, Real, UnitQuaternion, Vector3, Wrench};

/// Tolerance of start and goal poses (rule 1).
const ENDPOINT_TOLERANCE: Real = 1e-6;
/// Touching band of a holding tip (rules 3 and 4), on the planner's geometry.
const TOUCH_TOLERANCE: Real = 1e-4;
/// How far exported meshes may deviate from the planner's geometry (TRAJECTORY.md, rule 3):
/// distances measured between meshes get this much more slack.
const MESH_DEVIATION: Real = 2e-4;
/// Continuity limits (rule 8).
const MAX_JOINT_STEP: Real = 0.02;
const MAX_POSITION_STEP: Real = 2e-3;
const MAX_ROTATION_STEP: Real = 0.02;
/// With rolling contacts (`"rolling": true` in `contact_model`), the most a contact point may
/// move between consecutive waypoints of a transfer, on the object (object frame) and on
/// the fingertip (tip link frame): rolling moves contacts continuously (TRAJECTORY.md
/// rule 6), and at the planner's resolution a contact rolls well under this per waypoint.
pub const MAX_ROLLING_STEP: Real = 1e-3;
/// With rolling contacts, the most the two bodies may slip at a contact between consecutive
/// waypoints (m): the distance, at the later waypoint and along the contact's tangent plane
/// there, between the object's and the fingertip's material points that were the contact at
/// the earlier one. Rolling without slipping (thesis eq. 5.7) makes it vanish to first order
/// in the step; contacts held fixed on the object while the fingertip turns under them (the
/// model without rolling) slip by about the tip radius times the turn, 7e-5 m for a 7 mm tip
/// turning 0.01 rad. Planned rolling files slip under 6e-6 m per waypoint (on a sphere, the
/// first step after a regrasp, where a contact passes from the tessellation onto the exact
/// sphere), most steps under 1e-6 m.
pub const MAX_ROLLING_SLIP: Real = 2e-5;
/// Slack for rounding in comparisons of "constant" quantities.
const CONSTANT_TOLERANCE: Real = 1e-9;
/// Kinematic consistency tolerance (rule 9): metres and radians.
const KINEMATIC_TOLERANCE: Real = 1e-6;

/// The rules of TRAJECTORY.md, numbered as there.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rule {
    /// 0: the file's structure (format, segments covering waypoints, sizes).
    Structure,
    /// 1: start and goal.
    StartGoal,
    /// 2: joint limits.
    JointLimits,
    /// 3: collision.
    Collision,
    /// 4: contacts on the tip.
    Contact,
    /// 5: force closure.
    Stability,
    /// 6: transfer segments.
    Transfer,
    /// 7: regrasp segments.
    Regrasp,
    /// 8: continuity.
    Continuity,
    /// 9: kinematic consistency.
    Kinematics,
}

impl Rule {
    /// The rule's number in TRAJECTORY.md (0 for structure).
    #[must_use]
    pub fn number(self) -> u8 {
        self as u8
    }

    /// The rule's name, as `dex verify` prints it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Rule::Structure => "structure",
            Rule::StartGoal => "start and goal",
            Rule::JointLimits => "joint limits",
            Rule::Collision => "collision",
            Rule::Contact => "contact",
            Rule::Stability => "stability",
            Rule::Transfer => "transfer",
            Rule::Regrasp => "regrasp",
            Rule::Continuity => "continuity",
            Rule::Kinematics => "kinematics",
        }
    }
}

/// One broken rule.
#[derive(Clone, Debug, PartialEq)]
pub struct Violation {
    /// Waypoint index, when the violation is at one.
    pub waypoint: Option<usize>,
    /// The rule.
    pub rule: Rule,
    /// What is wrong (bodies involved, which quantity).
    pub message: String,
    /// By how much, in the quantity's unit.
    pub amount: Option<Real>,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(w) = self.waypoint {
            write!(f, "waypoint {w}: ")?;
        }
        write!(f, "rule {} ({}): {}", self.rule.number(), self.rule.name(), self.message)?;
        if let Some(a) = self.amount {
            write!(f, " (amount {a:.3e})")?;
        }
        Ok(())
    }
}

struct Report {
    violations: Vec<Violation>,
}

impl Report {
    fn add(&mut self, waypoint: Option<usize>, rule: Rule, message: impl Into<String>, amount: Option<Real>) {
        self.violations.push(Violation { waypoint, rule, message: message.into(), amount });
    }
}

fn pose(p: &PoseJson) -> Isometry3 {
    let q = Quaternion::new(p.quaternion[0], p.quaternion[1], p.quaternion[2], p.quaternion[3]);
    Isometry3::from_parts(Vector3::from(p.position).into(), UnitQuaternion::new_normalize(q))
}

fn rotation_between(a: &Isometry3, b: &Isometry3) -> Real {
    a.rotation.angle_to(&b.rotation)
}

/// A body of the file: its parry mesh and a bounding ball in its own frame.
struct MeshBody {
    shape: TriMesh,
    centre: Point3,
    radius: Real,
}

fn mesh_body(m: &MeshJson, what: &str, report: &mut Report) -> Option<MeshBody> {
    let vertices: Vec<Point3> = m.vertices.iter().map(|v| Point3::from(*v)).collect();
    if vertices.is_empty() || m.triangles.iter().flatten().any(|&i| i as usize >= vertices.len()) {
        report.add(None, Rule::Structure, format!("{what}: mesh has no vertices or an index out of range"), None);
        return None;
    }
    let (lo, hi) = vertices.iter().fold((vertices[0], vertices[0]), |(lo, hi), v| (lo.inf(v), hi.sup(v)));
    let centre = nalgebra::center(&lo, &hi);
    let radius = vertices.iter().map(|v| (v - centre).norm()).fold(0.0, Real::max);
    match TriMesh::with_flags(
        vertices,
        m.triangles.clone(),
        TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES,
    ) {
        Ok(shape) => Some(MeshBody { shape, centre, radius }),
        Err(e) => {
            report.add(None, Rule::Structure, format!("{what}: mesh rejected: {e:?}"), None);
            None
        }
    }
}

/// Every body of the file.
struct Bodies {
    palm: MeshBody,
    palm_pose: Isometry3,
    object: MeshBody,
    obstacles: Vec<(MeshBody, Isometry3)>,
    links: Vec<Vec<MeshBody>>,
}

fn load_bodies(file: &TrajectoryFile, report: &mut Report) -> Option<Bodies> {
    let palm = mesh_body(&file.palm.mesh, "palm", report)?;
    let object = mesh_body(&file.object.mesh, "object", report)?;
    let mut obstacles = Vec::new();
    for (i, o) in file.obstacles.iter().enumerate() {
        obstacles.push((mesh_body(&o.mesh, &format!("obstacle {i}"), report)?, pose(&o.pose)));
    }
    let mut links = Vec::new();
    for (f, finger) in file.fingers.iter().enumerate() {
        let mut l = Vec::new();
        for (k, link) in finger.links.iter().enumerate() {
            l.push(mesh_body(&link.mesh, &format!("finger {f} link {k}"), report)?);
        }
        links.push(l);
    }
    Some(Bodies { palm, palm_pose: pose(&file.palm.pose), object, obstacles, links })
}

/// Re-checks `file` against every rule; an empty list means it is valid.
#[must_use]
pub fn verify(file: &TrajectoryFile) -> Vec<Violation> {
    let mut report = Report { violations: Vec::new() };
    if !check_structure(file, &mut report) {
        return report.violations;
    }
    check_start_goal(file, &mut report);
    check_joint_limits(file, &mut report);
    if let Some(bodies) = load_bodies(file, &mut report) {
        check_collisions(file, &bodies, &mut report);
        check_contacts(file, &bodies, &mut report);
    }
    check_stability(file, &mut report);
    check_segments(file, &mut report);
    check_continuity(file, &mut report);
    check_kinematics(file, &mut report);
    report.violations
}

fn check_structure(file: &TrajectoryFile, report: &mut Report) -> bool {
    if file.format != FORMAT {
        report.add(None, Rule::Structure, format!("format is `{}`, expected `{FORMAT}`", file.format), None);
        return false;
    }
    if !file.solved {
        report.add(None, Rule::Structure, "the file records no solution (solved = false)", None);
        return false;
    }
    if file.waypoints.is_empty() || file.segments.is_empty() {
        report.add(None, Rule::Structure, "no waypoints or no segments", None);
        return false;
    }
    let n = file.fingers.len();
    let mut ok = true;
    let mut expected_first = 0;
    for (s, seg) in file.segments.iter().enumerate() {
        if seg.first != expected_first || seg.last < seg.first || seg.last >= file.waypoints.len() {
            report.add(
                None,
                Rule::Structure,
                format!("segment {s} spans {}..{} but should start at {expected_first}", seg.first, seg.last),
                None,
            );
            return false;
        }
        if seg.kind != "transfer" && seg.kind != "regrasp" {
            report.add(None, Rule::Structure, format!("segment {s} has kind `{}`", seg.kind), None);
            ok = false;
        }
        expected_first = seg.last + 1;
    }
    if expected_first != file.waypoints.len() {
        report.add(None, Rule::Structure, "segments do not cover every waypoint", None);
        return false;
    }
    for (i, w) in file.waypoints.iter().enumerate() {
        let seg = &file.segments[w.segment.min(file.segments.len() - 1)];
        if w.segment >= file.segments.len() || i < seg.first || i > seg.last {
            report.add(
                Some(i),
                Rule::Structure,
                format!("waypoint says segment {} but lies outside it", w.segment),
                None,
            );
            ok = false;
        }
        let sizes_ok = w.joints.len() == n
            && w.link_poses.len() == n
            && (0..n).all(|f| {
                w.joints[f].len() == file.fingers[f].joint_limits.len()
                    && w.link_poses[f].len() == file.fingers[f].links.len()
            });
        if !sizes_ok {
            report.add(Some(i), Rule::Structure, "joints or link poses do not match the fingers", None);
            return false;
        }
        if w.contacts.iter().any(|c| c.finger >= n) {
            report.add(Some(i), Rule::Structure, "a contact names a finger that does not exist", None);
            return false;
        }
    }
    ok
}

fn check_start_goal(file: &TrajectoryFile, report: &mut Report) {
    let ends = [(0, &file.start, "start"), (file.waypoints.len() - 1, &file.goal, "goal")];
    for (i, end, label) in ends {
        let (got, want) = (pose(&file.waypoints[i].object_pose), pose(&end.object_pose));
        let dx = (got.translation.vector - want.translation.vector).norm();
        let dr = rotation_between(&got, &want);
        if dx > ENDPOINT_TOLERANCE || dr > ENDPOINT_TOLERANCE {
            report.add(
                Some(i),
                Rule::StartGoal,
                format!("object pose differs from the {label} by {dx:.2e} m, {dr:.2e} rad"),
                Some(dx.max(dr)),
            );
        }
        if let Some(contacts) = &end.contacts {
            if !same_contacts(contacts, &file.waypoints[i].contacts, ENDPOINT_TOLERANCE) {
                report.add(
                    Some(i),
                    Rule::StartGoal,
                    format!("contacts differ from the {label}'s explicit contacts"),
                    None,
                );
            }
        }
    }
}

fn same_contacts(a: &[ContactJson], b: &[ContactJson], tol: Real) -> bool {
    let key = |c: &[ContactJson]| {
        let mut v: Vec<ContactJson> = c.to_vec();
        v.sort_by_key(|c| c.finger);
        v
    };
    let (a, b) = (key(a), key(b));
    a.len() == b.len()
        && a.iter()
            .zip(&b)
            .all(|(x, y)| x.finger == y.finger && (Vector3::from(x.point) - Vector3::from(y.point)).norm() <= tol)
}

fn check_joint_limits(file: &TrajectoryFile, report: &mut Report) {
    for (i, w) in file.waypoints.iter().enumerate() {
        for (f, q) in w.joints.iter().enumerate() {
            for (j, (&v, lim)) in q.iter().zip(&file.fingers[f].joint_limits).enumerate() {
                let out = (lim[0] - v).max(v - lim[1]);
                if !(out <= CONSTANT_TOLERANCE) {
                    report.add(
                        Some(i),
                        Rule::JointLimits,
                        format!("finger {f} joint {j} = {v} outside [{}, {}]", lim[0], lim[1]),
                        Some(out),
                    );
                }
            }
        }
    }
}

/// A state to check for collisions: poses of everything and who holds.
struct State {
    object: Isometry3,
    links: Vec<Vec<Isometry3>>,
    holding: Vec<bool>,
    /// World contact point of each holding finger.
    contacts: Vec<Option<Point3>>,
    /// Holding tips must touch (at waypoints; not between them).
    must_touch: bool,
}

fn state_at(file: &TrajectoryFile, i: usize) -> State {
    let w = &file.waypoints[i];
    let object = pose(&w.object_pose);
    let mut holding = vec![false; file.fingers.len()];
    let mut contacts = vec![None; file.fingers.len()];
    for c in &w.contacts {
        holding[c.finger] = true;
        contacts[c.finger] = Some(object * Point3::from(c.point));
    }
    State {
        object,
        links: w.link_poses.iter().map(|l| l.iter().map(pose).collect()).collect(),
        holding,
        contacts,
        must_touch: true,
    }
}

fn midway(a: &State, b: &State) -> State {
    let mid = |p: &Isometry3, q: &Isometry3| p.lerp_slerp(q, 0.5);
    State {
        object: mid(&a.object, &b.object),
        links: a
            .links
            .iter()
            .zip(&b.links)
            .map(|(la, lb)| la.iter().zip(lb).map(|(p, q)| mid(p, q)).collect())
            .collect(),
        holding: a.holding.iter().zip(&b.holding).map(|(x, y)| *x && *y).collect(),
        contacts: vec![None; a.contacts.len()],
        must_touch: false,
    }
}

fn far_apart(a: &MeshBody, pa: &Isometry3, b: &MeshBody, pb: &Isometry3) -> bool {
    let r = a.radius + b.radius + TOUCH_TOLERANCE;
    (pa * a.centre - pb * b.centre).norm_squared() > r * r
}

/// Whether two bodies touch or interpenetrate (including one inside the other).
fn in_contact(a: &MeshBody, pa: &Isometry3, b: &MeshBody, pb: &Isometry3) -> bool {
    if far_apart(a, pa, b, pb) {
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

fn check_state(file: &TrajectoryFile, bodies: &Bodies, s: &State, at: usize, label: &str, report: &mut Report) {
    let mut hit =
        |what: String, amount: Option<Real>| report.add(Some(at), Rule::Collision, format!("{label}{what}"), amount);
    if in_contact(&bodies.object, &s.object, &bodies.palm, &bodies.palm_pose) {
        hit("object touches the palm".into(), None);
    }
    for (o, (ob, op)) in bodies.obstacles.iter().enumerate() {
        if in_contact(&bodies.object, &s.object, ob, op) {
            hit(format!("object touches obstacle {o}"), None);
        }
    }
    for (f, links) in bodies.links.iter().enumerate() {
        for (k, link) in links.iter().enumerate() {
            let lp = &s.links[f][k];
            let name = format!("finger {f} link {k}");
            let tip = s.holding[f] && k == file.fingers[f].tip_link;
            if tip {
                tip_against_object(
                    link,
                    lp,
                    &bodies.object,
                    &s.object,
                    s.contacts[f].as_ref(),
                    s.must_touch,
                    &name,
                    &mut hit,
                );
            } else if in_contact(link, lp, &bodies.object, &s.object) {
                hit(format!("{name} touches the object"), None);
            }
            if k > 0 && in_contact(link, lp, &bodies.palm, &bodies.palm_pose) {
                hit(format!("{name} touches the palm"), None);
            }
            for (o, (ob, op)) in bodies.obstacles.iter().enumerate() {
                if in_contact(link, lp, ob, op) {
                    hit(format!("{name} touches obstacle {o}"), None);
                }
            }
            for (g, others) in bodies.links.iter().enumerate().skip(f) {
                for (m, other) in others.iter().enumerate() {
                    let joined = g == f && m.abs_diff(k) < 2;
                    if (g == f && m <= k) || joined {
                        continue;
                    }
                    if in_contact(link, lp, other, &s.links[g][m]) {
                        hit(format!("{name} touches finger {g} link {m}"), None);
                    }
                }
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn tip_against_object(
    link: &MeshBody,
    lp: &Isometry3,
    object: &MeshBody,
    op: &Isometry3,
    contact: Option<&Point3>,
    must_touch: bool,
    name: &str,
    hit: &mut impl FnMut(String, Option<Real>),
) {
    // A contact point on the object's surface bounds the bodies' distance by its distance to
    // the tip: a cheap proof of touching; the mesh-to-mesh distance only when it fails.
    let bound = contact.map_or(Real::INFINITY, |p| {
        object.shape.distance_to_point(op, p, false) + link.shape.distance_to_point(lp, p, false)
    });
    let allowed = TOUCH_TOLERANCE + MESH_DEVIATION;
    if must_touch && bound > allowed {
        let distance = query::distance(lp, &link.shape, op, &object.shape).unwrap_or(Real::INFINITY);
        if distance > allowed {
            hit(format!("{name} holds the object but is {distance:.2e} m away from it"), Some(distance));
            return;
        }
    }
    if far_apart(link, lp, object, op) {
        return;
    }
    if let Ok(Some(c)) = query::contact(lp, &link.shape, op, &object.shape, 0.0) {
        if -c.dist > TOUCH_TOLERANCE {
            hit(format!("{name} penetrates the object by {:.2e} m", -c.dist), Some(-c.dist));
        }
    }
}

/// Collision checks at every waypoint and halfway to the next, on every core; the report
/// is in waypoint order whatever the thread count.
fn check_collisions(file: &TrajectoryFile, bodies: &Bodies, report: &mut Report) {
    let n = file.waypoints.len();
    let threads = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get).clamp(1, 16);
    let chunk = n.div_ceil(threads);
    let parts: Vec<Vec<Violation>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                scope.spawn(move || {
                    let mut part = Report { violations: Vec::new() };
                    for i in (t * chunk)..((t + 1) * chunk).min(n) {
                        let s = state_at(file, i);
                        check_state(file, bodies, &s, i, "", &mut part);
                        if i > 0 {
                            let p = state_at(file, i - 1);
                            check_state(
                                file,
                                bodies,
                                &midway(&p, &s),
                                i,
                                "halfway from the previous waypoint: ",
                                &mut part,
                            );
                        }
                    }
                    part.violations
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap_or_default()).collect()
    });
    report.violations.extend(parts.into_iter().flatten());
}

fn check_contacts(file: &TrajectoryFile, bodies: &Bodies, report: &mut Report) {
    for (i, w) in file.waypoints.iter().enumerate() {
        let object = pose(&w.object_pose);
        for c in &w.contacts {
            let finger = &file.fingers[c.finger];
            let tip_pose = pose(&w.link_poses[c.finger][finger.tip_link]);
            let world_point = object * Point3::from(c.point);
            let tip = &bodies.links[c.finger][finger.tip_link];
            let off = tip.shape.distance_to_point(&tip_pose, &world_point, false);
            if off > TOUCH_TOLERANCE + MESH_DEVIATION {
                report.add(
                    Some(i),
                    Rule::Contact,
                    format!("finger {} contact point is {off:.2e} m from its tip surface", c.finger),
                    Some(off),
                );
            }
            if let Some(centre) = finger.tip_centre {
                let n = (object.rotation * Vector3::from(c.normal)).normalize();
                let expected = world_point + n * finger.tip_radius;
                let miss = (expected - tip_pose * Point3::from(centre)).norm();
                if miss > TOUCH_TOLERANCE {
                    report.add(
                        Some(i),
                        Rule::Contact,
                        format!("finger {} tip centre is {miss:.2e} m from point + radius * normal", c.finger),
                        Some(miss),
                    );
                }
            }
        }
    }
}

/// This checker's own linearized cones (TRAJECTORY.md rule 5): unit edges at equal angles,
/// wrenches about `centre`, torques divided by `torque_scale`; soft fingers add a torsional
/// pair per edge.
fn wrenches(file: &TrajectoryFile, contacts: &[ContactJson]) -> Vec<Wrench> {
    let m = &file.contact_model;
    let centre = Point3::from(file.object.centre);
    let mut out = Vec::new();
    for c in contacts {
        let n = Vector3::from(c.normal).normalize();
        let r = Point3::from(c.point) - centre;
        let (t1, t2) = orthonormal_basis(&n);
        for j in 0..m.cone_edges {
            let a = std::f64::consts::TAU * j as Real / m.cone_edges as Real;
            let s = (-n + (t1 * a.cos() + t2 * a.sin()) * m.mu).normalize();
            let torque = r.cross(&s) / m.torque_scale;
            if m.kind == "soft_finger" {
                let normal_force = -s.dot(&n);
                for sign in [1.0, -1.0] {
                    let twist = n * (sign * m.mu_t * normal_force / m.torque_scale);
                    out.push(Wrench::new(s.x, s.y, s.z, torque.x + twist.x, torque.y + twist.y, torque.z + twist.z));
                }
            } else {
                out.push(Wrench::new(s.x, s.y, s.z, torque.x, torque.y, torque.z));
            }
        }
    }
    out
}

fn check_stability(file: &TrajectoryFile, report: &mut Report) {
    let least = if file.contact_model.kind == "point_friction" { 3 } else { 2 };
    let mut last: Option<(Vec<ContactJson>, bool)> = None;
    for (i, w) in file.waypoints.iter().enumerate() {
        if w.contacts.len() < least {
            report.add(
                Some(i),
                Rule::Stability,
                format!("{} contacts, at least {least} needed", w.contacts.len()),
                None,
            );
            continue;
        }
        // Consecutive waypoints of a transfer share their grasp: test it once.
        let stable = match &last {
            Some((c, s)) if *c == w.contacts => *s,
            _ => wrenches_epsilon_quality(&wrenches(file, &w.contacts)) > 0.0,
        };
        if !stable {
            report.add(Some(i), Rule::Stability, "the contacts are not force closure", None);
        }
        last = Some((w.contacts.clone(), stable));
    }
}

fn check_segments(file: &TrajectoryFile, report: &mut Report) {
    for (s, seg) in file.segments.iter().enumerate() {
        let first = &file.waypoints[seg.first];
        let range = seg.first..=seg.last;
        if seg.kind == "transfer" {
            if file.contact_model.rolling {
                check_rolling_transfer(file, s, report);
            } else {
                for i in range.clone() {
                    if !same_contacts(&file.waypoints[i].contacts, &first.contacts, CONSTANT_TOLERANCE) {
                        report.add(
                            Some(i),
                            Rule::Transfer,
                            format!("segment {s}: the grasp changes during a transfer"),
                            None,
                        );
                    }
                }
            }
            let (a, b) = (pose(&first.object_pose), pose(&file.waypoints[seg.last].object_pose));
            if (a.translation.vector - b.translation.vector).norm() <= CONSTANT_TOLERANCE
                && rotation_between(&a, &b) <= CONSTANT_TOLERANCE
            {
                report.add(
                    Some(seg.first),
                    Rule::Transfer,
                    format!("segment {s}: the object does not move during a transfer"),
                    None,
                );
            }
        } else {
            check_regrasp(file, s, report);
        }
    }
}

/// Rule 6 with rolling contacts: the same fingers hold throughout, and each contact point
/// moves continuously on both surfaces ([`MAX_ROLLING_STEP`]) without slipping
/// ([`MAX_ROLLING_SLIP`]). The fingertip point is the contact seen from the tip link's pose.
fn check_rolling_transfer(file: &TrajectoryFile, s: usize, report: &mut Report) {
    let seg = &file.segments[s];
    let fingers = |i: usize| {
        let mut f: Vec<usize> = file.waypoints[i].contacts.iter().map(|c| c.finger).collect();
        f.sort_unstable();
        f
    };
    let holding = fingers(seg.first);
    // The contact's object-frame point, its point in the tip link's frame, and the poses.
    let at = |i: usize, c: &ContactJson| {
        let w = &file.waypoints[i];
        let object = pose(&w.object_pose);
        let tip = pose(&w.link_poses[c.finger][file.fingers[c.finger].tip_link]);
        let point = Point3::from(c.point);
        (point, tip.inverse_transform_point(&(object * point)), object, tip)
    };
    for i in seg.first + 1..=seg.last {
        if fingers(i) != holding {
            report.add(
                Some(i),
                Rule::Transfer,
                format!("segment {s}: the fingers holding change during a transfer"),
                None,
            );
            continue;
        }
        for c in &file.waypoints[i].contacts {
            let Some(before) = file.waypoints[i - 1].contacts.iter().find(|b| b.finger == c.finger) else { continue };
            let f = c.finger;
            let (o0, d0, _, _) = at(i - 1, before);
            let (o1, d1, object, tip) = at(i, c);
            let on_object = (o1 - o0).norm();
            let on_tip = (d1 - d0).norm();
            for (moved, surface) in [(on_object, "object"), (on_tip, "fingertip")] {
                if moved > MAX_ROLLING_STEP + CONSTANT_TOLERANCE {
                    report.add(
                        Some(i),
                        Rule::Transfer,
                        format!("segment {s}: finger {f}'s rolling contact jumps {moved:.2e} m on the {surface} in one waypoint (at most {MAX_ROLLING_STEP:.0e} m)"),
                        Some(moved),
                    );
                }
            }
            // Tangential only: along the normal the bodies are held touching (rules 3-4).
            let n = (object.rotation * Vector3::from(c.normal)).normalize();
            let apart = object * o0 - tip * d0;
            let slip = (apart - n * apart.dot(&n)).norm();
            if slip > MAX_ROLLING_SLIP + CONSTANT_TOLERANCE {
                report.add(
                    Some(i),
                    Rule::Transfer,
                    format!("segment {s}: finger {f} slips {slip:.2e} m on the object in one waypoint; rolling contacts may slip at most {MAX_ROLLING_SLIP:.0e} m"),
                    Some(slip),
                );
            }
        }
    }
}

fn check_regrasp(file: &TrajectoryFile, s: usize, report: &mut Report) {
    let seg = &file.segments[s];
    let Some(finger) = seg.finger.filter(|f| *f < file.fingers.len()) else {
        report.add(Some(seg.first), Rule::Regrasp, format!("segment {s}: a regrasp must name its finger"), None);
        return;
    };
    let first = &file.waypoints[seg.first];
    let object = pose(&first.object_pose);
    let others =
        |w: &super::format::WaypointJson| w.contacts.iter().filter(|c| c.finger != finger).copied().collect::<Vec<_>>();
    let holds = |w: &super::format::WaypointJson| w.contacts.iter().any(|c| c.finger == finger);
    if !holds(first) || !holds(&file.waypoints[seg.last]) {
        report.add(
            Some(seg.first),
            Rule::Regrasp,
            format!("segment {s}: finger {finger} must hold at the segment's start and end"),
            None,
        );
    }
    if seg.last - seg.first < 2 {
        report.add(
            Some(seg.first),
            Rule::Regrasp,
            format!("segment {s}: finger {finger} never leaves the object"),
            None,
        );
    }
    for i in seg.first..=seg.last {
        let w = &file.waypoints[i];
        let p = pose(&w.object_pose);
        let moved = (p.translation.vector - object.translation.vector).norm().max(rotation_between(&p, &object));
        if moved > CONSTANT_TOLERANCE {
            report.add(Some(i), Rule::Regrasp, format!("segment {s}: the object moves during a regrasp"), Some(moved));
        }
        if i > seg.first && i < seg.last && holds(w) {
            report.add(
                Some(i),
                Rule::Regrasp,
                format!("segment {s}: finger {finger} is listed as holding while it moves"),
                None,
            );
        }
        if !same_contacts(&others(w), &others(first), CONSTANT_TOLERANCE) {
            report.add(
                Some(i),
                Rule::Regrasp,
                format!("segment {s}: a contact other than finger {finger}'s changes"),
                None,
            );
        }
        for (f, q) in w.joints.iter().enumerate() {
            let changed = q.iter().zip(&first.joints[f]).map(|(a, b)| (a - b).abs()).fold(0.0, Real::max);
            if f != finger && changed > CONSTANT_TOLERANCE {
                report.add(
                    Some(i),
                    Rule::Regrasp,
                    format!("segment {s}: finger {f} moves during finger {finger}'s regrasp"),
                    Some(changed),
                );
            }
        }
    }
}

fn check_continuity(file: &TrajectoryFile, report: &mut Report) {
    for i in 1..file.waypoints.len() {
        let (a, b) = (&file.waypoints[i - 1], &file.waypoints[i]);
        for (f, (qa, qb)) in a.joints.iter().zip(&b.joints).enumerate() {
            for (j, (x, y)) in qa.iter().zip(qb).enumerate() {
                if (x - y).abs() > MAX_JOINT_STEP + CONSTANT_TOLERANCE {
                    report.add(
                        Some(i),
                        Rule::Continuity,
                        format!("finger {f} joint {j} steps by {:.4} rad", (x - y).abs()),
                        Some((x - y).abs()),
                    );
                }
            }
        }
        let (pa, pb) = (pose(&a.object_pose), pose(&b.object_pose));
        let dx = (pa.translation.vector - pb.translation.vector).norm();
        let dr = rotation_between(&pa, &pb);
        if dx > MAX_POSITION_STEP + CONSTANT_TOLERANCE {
            report.add(Some(i), Rule::Continuity, format!("object moves {dx:.4} m in one step"), Some(dx));
        }
        if dr > MAX_ROTATION_STEP + CONSTANT_TOLERANCE {
            report.add(Some(i), Rule::Continuity, format!("object turns {dr:.4} rad in one step"), Some(dr));
        }
    }
}

/// Rule 9: link k's pose relative to its parent (the palm for k = 0) must be a fixed
/// transform times a rotation about a fixed axis by the joint value, so relative to the
/// first waypoint it is a pure rotation, by the change in the joint value, about one axis.
fn check_kinematics(file: &TrajectoryFile, report: &mut Report) {
    let palm = pose(&file.palm.pose);
    let relative = |i: usize, f: usize, k: usize| {
        let w = &file.waypoints[i];
        let parent = if k == 0 { palm } else { pose(&w.link_poses[f][k - 1]) };
        parent.inverse() * pose(&w.link_poses[f][k])
    };
    for (f, finger) in file.fingers.iter().enumerate() {
        if finger.links.len() != finger.joint_limits.len() {
            report.add(
                None,
                Rule::Kinematics,
                format!(
                    "finger {f} has {} links for {} joints: link k must be moved by joint k",
                    finger.links.len(),
                    finger.joint_limits.len()
                ),
                None,
            );
            continue;
        }
        for k in 0..finger.links.len() {
            let base = relative(0, f, k);
            let q0 = file.waypoints[0].joints[f][k];
            // The axis, from the waypoint where the joint moved most.
            let (far, _) = (0..file.waypoints.len())
                .map(|i| (i, (file.waypoints[i].joints[f][k] - q0).abs()))
                .fold((0, 0.0), |best, x| if x.1 > best.1 { x } else { best });
            let axis = (base.inverse() * relative(far, f, k)).rotation.scaled_axis();
            let dq_far = file.waypoints[far].joints[f][k] - q0;
            let axis = if dq_far.abs() > 1e-9 { Some(axis / dq_far) } else { None };
            for i in 0..file.waypoints.len() {
                let delta = base.inverse() * relative(i, f, k);
                let dq = file.waypoints[i].joints[f][k] - q0;
                let shift = delta.translation.vector.norm();
                let predicted = match axis {
                    Some(a) => UnitQuaternion::from_scaled_axis(a * dq),
                    None => UnitQuaternion::identity(),
                };
                let angle_error = delta.rotation.angle_to(&predicted);
                if shift > KINEMATIC_TOLERANCE || angle_error > KINEMATIC_TOLERANCE {
                    report.add(
                        Some(i),
                        Rule::Kinematics,
                        format!("finger {f} link {k} is not where joint {k} = {:.6} puts it (shift {shift:.2e} m, angle {angle_error:.2e} rad)", q0 + dq),
                        Some(shift.max(angle_error)),
                    );
                }
            }
        }
    }
}
