//! The structural pass (rule 0 and the format's number rules): reads every field once and
//! either rejects the file, naming each bad field, or returns a [`Checked`] file whose
//! numbers are finite and bounded, quaternions unit, indices in range, names known and
//! meshes well formed, with its poses converted. The rule checks take only a [`Checked`].

use super::collision::Bodies;
use super::{exceeds, Report, Rule};
use crate::math::{Isometry3, Quaternion, Real, UnitQuaternion, Vector3};
use crate::trajectory::format::{ContactJson, FingerJson, MeshJson, PoseJson, TrajectoryFile, WaypointJson, FORMAT};

/// Largest magnitude of a coordinate, joint value or limit: far beyond any hand (a km), and
/// small enough that doubles resolve the rules' 1e-6 tolerances (ulp 1.2e-10 at 1e6) and
/// that squared distances stay finite.
pub const MAX_COORDINATE: Real = 1e6;
/// How far from 1 the norm of a quaternion or normal may be: the format's unit tolerance.
pub const UNIT_TOLERANCE: Real = 1e-6;
/// Fewest edges of a linearized friction cone (a triangle: fewer span no cone).
pub const MIN_CONE_EDGES: usize = 3;
/// Most edges of a linearized friction cone (the format's bound; keeps the wrench set small).
pub const MAX_CONE_EDGES: usize = 64;
/// How far from 0 the first time stamp may be (s): time stamps count from the first waypoint.
const TIME_ORIGIN_TOLERANCE: Real = 1e-9;

/// The contact model's kind, one of the format's two names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum ContactKind {
    /// `point_friction`.
    PointFriction,
    /// `soft_finger`.
    SoftFinger,
}

/// The contact model, validated: `mu > 0`, `mu_t >= 0`, `torque_scale > 0`, all finite, and
/// [`MIN_CONE_EDGES`]`..=`[`MAX_CONE_EDGES`] edges.
#[derive(Clone, Copy, Debug)]
pub(super) struct Model {
    pub kind: ContactKind,
    pub mu: Real,
    pub mu_t: Real,
    pub cone_edges: usize,
    pub torque_scale: Real,
    pub rolling: bool,
}

/// A segment's kind: a regrasp names its (existing) finger.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum SegmentKind {
    Transfer,
    Regrasp { finger: usize },
}

/// A segment, its waypoints `first..=last` in range and contiguous with its neighbours.
#[derive(Clone, Copy, Debug)]
pub(super) struct Segment {
    pub kind: SegmentKind,
    pub first: usize,
    pub last: usize,
}

/// A waypoint's poses, converted.
pub(super) struct Waypoint {
    pub object: Isometry3,
    /// Per finger, per link, world frame.
    pub links: Vec<Vec<Isometry3>>,
}

/// Proof that [`validate`] built the value: only this module can make one.
pub(super) struct Validated(());

/// A file that passed the structural pass: what the rule checks run on. Its `file` has the
/// same content; the converted values are here.
pub(super) struct Checked<'a> {
    pub file: &'a TrajectoryFile,
    pub model: Model,
    pub segments: Vec<Segment>,
    pub palm: Isometry3,
    pub obstacles: Vec<Isometry3>,
    pub start: Isometry3,
    pub goal: Isometry3,
    pub waypoints: Vec<Waypoint>,
    /// The waypoints' time stamps, when the file has them.
    pub times: Option<Vec<Real>>,
    pub bodies: Bodies,
    _proof: Validated,
}

/// Collects the structural violations, each at its waypoint and naming its field.
struct Pass<'r> {
    report: &'r mut Report,
    waypoint: Option<usize>,
    failed: bool,
}

impl Pass<'_> {
    fn fail(&mut self, field: &str, reason: impl std::fmt::Display) {
        self.failed = true;
        self.report.add(self.waypoint, Rule::Structure, format!("{field}: {reason}"), None);
    }

    fn fail_rule(&mut self, rule: Rule, field: &str, reason: impl std::fmt::Display) {
        self.failed = true;
        self.report.add(self.waypoint, rule, format!("{field}: {reason}"), None);
    }

    /// A number that must be finite with magnitude at most [`MAX_COORDINATE`].
    fn bounded(&mut self, field: &dyn Fn() -> String, x: Real) -> bool {
        if !x.is_finite() {
            self.fail(&field(), format!("{x} is not a finite number"));
            false
        } else if exceeds(x.abs(), MAX_COORDINATE) {
            self.fail(&field(), format!("{x:e} is beyond the {MAX_COORDINATE:e} bound on coordinates"));
            false
        } else {
            true
        }
    }

    fn vector(&mut self, field: &dyn Fn() -> String, v: &[Real]) -> bool {
        let mut ok = true;
        for (k, &x) in v.iter().enumerate() {
            ok &= self.bounded(&|| format!("{}[{k}]", field()), x);
        }
        ok
    }

    /// A number that must be finite and positive (or non-negative when `zero_ok`).
    fn positive(&mut self, field: &str, x: Real, zero_ok: bool) -> bool {
        let ok = x.is_finite() && if zero_ok { x >= 0.0 } else { x > 0.0 };
        if !ok {
            self.fail(field, format!("{x} must be finite and {}", if zero_ok { ">= 0" } else { "> 0" }));
        }
        ok
    }

    fn unit(&mut self, field: &dyn Fn() -> String, v: &[Real], what: &str) -> bool {
        if !self.vector(field, v) {
            return false;
        }
        let norm = v.iter().map(|x| x * x).sum::<Real>().sqrt();
        if exceeds((norm - 1.0).abs(), UNIT_TOLERANCE) {
            self.fail(&field(), format!("the {what} has norm {norm:.9}, not 1 within {UNIT_TOLERANCE:e}"));
            return false;
        }
        true
    }

    fn pose(&mut self, field: &dyn Fn() -> String, p: &PoseJson) -> Option<Isometry3> {
        let position = self.vector(&|| format!("{}.position", field()), &p.position);
        let rotation = self.unit(&|| format!("{}.quaternion", field()), &p.quaternion, "quaternion");
        (position && rotation).then(|| {
            let [w, x, y, z] = p.quaternion;
            Isometry3::from_parts(
                Vector3::from(p.position).into(),
                UnitQuaternion::new_normalize(Quaternion::new(w, x, y, z)),
            )
        })
    }

    fn mesh(&mut self, field: &str, m: &MeshJson) {
        if m.vertices.is_empty() || m.triangles.is_empty() {
            self.fail(field, "the mesh has no vertices or no triangles");
            return;
        }
        for (i, v) in m.vertices.iter().enumerate() {
            if !self.vector(&|| format!("{field}.vertices[{i}]"), v) {
                return;
            }
        }
        let n = m.vertices.len();
        for (t, tri) in m.triangles.iter().enumerate() {
            if let Some(&k) = tri.iter().find(|&&k| k as usize >= n) {
                self.fail(&format!("{field}.triangles[{t}]"), format!("vertex index {k} out of range ({n} vertices)"));
                return;
            }
        }
    }

    fn contacts(&mut self, field: &str, contacts: &[ContactJson], fingers: usize) {
        let mut seen = vec![false; fingers];
        for (k, c) in contacts.iter().enumerate() {
            let at = format!("{field}[{k}]");
            if c.finger >= fingers {
                self.fail(&format!("{at}.finger"), format!("finger {} does not exist ({fingers} fingers)", c.finger));
                continue;
            }
            if std::mem::replace(&mut seen[c.finger], true) {
                self.fail(&format!("{at}.finger"), format!("finger {} is listed twice", c.finger));
            }
            self.vector(&|| format!("{at}.point"), &c.point);
            self.unit(&|| format!("{at}.normal"), &c.normal, "normal");
        }
    }
}

/// The structural pass: a [`Checked`] file, or `None` with the violations in `report`.
pub(super) fn validate<'a>(file: &'a TrajectoryFile, report: &mut Report) -> Option<Checked<'a>> {
    let mut pass = Pass { report, waypoint: None, failed: false };
    if file.format != FORMAT {
        pass.fail("format", format!("`{}`, expected `{FORMAT}`", file.format));
        return None;
    }
    if !file.solved {
        pass.fail("solved", "the file records no solution (solved = false)");
        return None;
    }
    if file.waypoints.is_empty() || file.segments.is_empty() {
        pass.fail("waypoints", "no waypoints or no segments");
        return None;
    }
    let model = contact_model(file, &mut pass);
    let (palm, obstacles) = bodies_and_fingers(file, &mut pass);
    let segments = segments(file, &mut pass);
    let start = pass.pose(&|| "start.object_pose".into(), &file.start.object_pose);
    let goal = pass.pose(&|| "goal.object_pose".into(), &file.goal.object_pose);
    for (label, end) in [("start", &file.start), ("goal", &file.goal)] {
        if let Some(c) = &end.contacts {
            pass.contacts(&format!("{label}.contacts"), c, file.fingers.len());
        }
    }
    let waypoints = waypoints(file, segments.as_deref(), &mut pass);
    let times = times(file, &mut pass);
    if pass.failed {
        return None;
    }
    let bodies = match Bodies::load(file) {
        Ok(b) => b,
        Err(e) => {
            pass.fail(&e.field, e.reason);
            return None;
        }
    };
    Some(Checked {
        file,
        model: model?,
        segments: segments?,
        palm: palm?,
        obstacles: obstacles?,
        start: start?,
        goal: goal?,
        waypoints,
        times,
        bodies,
        _proof: Validated(()),
    })
}

fn contact_model(file: &TrajectoryFile, pass: &mut Pass<'_>) -> Option<Model> {
    let m = &file.contact_model;
    let kind = match m.kind.as_str() {
        "point_friction" => Some(ContactKind::PointFriction),
        "soft_finger" => Some(ContactKind::SoftFinger),
        other => {
            pass.fail("contact_model.kind", format!("`{other}`, expected `point_friction` or `soft_finger`"));
            None
        }
    };
    let mu = pass.positive("contact_model.mu", m.mu, false);
    let mu_t = pass.positive("contact_model.mu_t", m.mu_t, true);
    let scale = pass.positive("contact_model.torque_scale", m.torque_scale, false);
    let edges = (MIN_CONE_EDGES..=MAX_CONE_EDGES).contains(&m.cone_edges);
    if !edges {
        pass.fail(
            "contact_model.cone_edges",
            format!("{} is outside {MIN_CONE_EDGES}..={MAX_CONE_EDGES}", m.cone_edges),
        );
    }
    (mu && mu_t && scale && edges).then_some(Model {
        kind: kind?,
        mu: m.mu,
        mu_t: m.mu_t,
        cone_edges: m.cone_edges,
        torque_scale: m.torque_scale,
        rolling: m.rolling,
    })
}

/// Meshes and fixed poses of the object, palm, obstacles and fingers.
fn bodies_and_fingers(file: &TrajectoryFile, pass: &mut Pass<'_>) -> (Option<Isometry3>, Option<Vec<Isometry3>>) {
    pass.mesh("object.mesh", &file.object.mesh);
    pass.vector(&|| "object.centre".into(), &file.object.centre);
    pass.mesh("palm.mesh", &file.palm.mesh);
    let palm = pass.pose(&|| "palm.pose".into(), &file.palm.pose);
    let mut obstacles = Some(Vec::new());
    for (o, obstacle) in file.obstacles.iter().enumerate() {
        pass.mesh(&format!("obstacles[{o}].mesh"), &obstacle.mesh);
        let pose = pass.pose(&|| format!("obstacles[{o}].pose"), &obstacle.pose);
        obstacles = obstacles.zip(pose).map(|(mut v, p)| {
            v.push(p);
            v
        });
    }
    for (f, finger) in file.fingers.iter().enumerate() {
        finger_fields(f, finger, pass);
    }
    for (i, e) in file.collision_exclusions.iter().enumerate() {
        for [f, k] in std::iter::once(e.a).chain(e.b) {
            if file.fingers.get(f).is_none_or(|finger| k >= finger.links.len()) {
                pass.fail(&format!("collision_exclusions[{i}]"), format!("finger {f} has no link {k}"));
            }
        }
        if e.b == Some(e.a) {
            pass.fail(&format!("collision_exclusions[{i}]"), "a link cannot be excluded from itself");
        }
    }
    (palm, obstacles)
}

fn finger_fields(f: usize, finger: &FingerJson, pass: &mut Pass<'_>) {
    let at = format!("fingers[{f}]");
    if finger.links.is_empty() {
        pass.fail(&format!("{at}.links"), "a finger has no links");
    }
    for (k, link) in finger.links.iter().enumerate() {
        pass.mesh(&format!("{at}.links[{k}].mesh"), &link.mesh);
    }
    if finger.tip_link >= finger.links.len() {
        pass.fail(
            &format!("{at}.tip_link"),
            format!("link {} does not exist ({} links)", finger.tip_link, finger.links.len()),
        );
    }
    if pass.bounded(&|| format!("{at}.tip_radius"), finger.tip_radius) && finger.tip_radius < 0.0 {
        pass.fail(&format!("{at}.tip_radius"), format!("{} is negative", finger.tip_radius));
    }
    if let Some(c) = &finger.tip_centre {
        pass.vector(&|| format!("{at}.tip_centre"), c);
    }
    for (j, lim) in finger.joint_limits.iter().enumerate() {
        if pass.vector(&|| format!("{at}.joint_limits[{j}]"), lim) && lim[0] > lim[1] {
            pass.fail(&format!("{at}.joint_limits[{j}]"), format!("lower limit {} above upper {}", lim[0], lim[1]));
        }
    }
    if finger.links.len() != finger.joint_limits.len() {
        pass.fail_rule(
            Rule::Kinematics,
            &at,
            format!(
                "{} links for {} joints: link k must be moved by joint k",
                finger.links.len(),
                finger.joint_limits.len()
            ),
        );
    }
    if let Some(limits) = &finger.velocity_limits {
        if limits.len() != finger.joint_limits.len() {
            pass.fail(
                &format!("{at}.velocity_limits"),
                format!("{} limits for {} joints", limits.len(), finger.joint_limits.len()),
            );
        }
        for (j, &v) in limits.iter().enumerate() {
            pass.positive(&format!("{at}.velocity_limits[{j}]"), v, false);
        }
    }
}

/// Segments: known kinds, a regrasp's existing finger, and waypoint ranges that start at 0,
/// follow each other and end at the last waypoint.
fn segments(file: &TrajectoryFile, pass: &mut Pass<'_>) -> Option<Vec<Segment>> {
    let n = file.waypoints.len();
    let mut out = Vec::new();
    let mut expected_first = 0;
    let mut ok = true;
    for (s, seg) in file.segments.iter().enumerate() {
        let at = format!("segments[{s}]");
        let kind = match (seg.kind.as_str(), seg.finger) {
            ("transfer", None) => Some(SegmentKind::Transfer),
            ("transfer", Some(f)) => {
                pass.fail(&format!("{at}.finger"), format!("a transfer names no finger, this one names {f}"));
                None
            }
            ("regrasp", Some(f)) if f < file.fingers.len() => Some(SegmentKind::Regrasp { finger: f }),
            ("regrasp", Some(f)) => {
                pass.fail(
                    &format!("{at}.finger"),
                    format!("finger {f} does not exist ({} fingers)", file.fingers.len()),
                );
                None
            }
            ("regrasp", None) => {
                pass.fail(&format!("{at}.finger"), "a regrasp must name its finger");
                None
            }
            (other, _) => {
                pass.fail(&format!("{at}.kind"), format!("`{other}`, expected `transfer` or `regrasp`"));
                None
            }
        };
        if seg.first != expected_first {
            let after = if s == 0 { "the first segment".to_string() } else { format!("right after segment {}", s - 1) };
            pass.fail(&format!("{at}.first"), format!("{}, expected {expected_first} ({after})", seg.first));
            ok = false;
        }
        if seg.last < seg.first {
            pass.fail(&format!("{at}.last"), format!("{} is before first = {}", seg.last, seg.first));
            ok = false;
        } else if seg.last >= n {
            pass.fail(&format!("{at}.last"), format!("{} is past the last waypoint ({})", seg.last, n - 1));
            ok = false;
        }
        if !ok {
            return None;
        }
        expected_first = seg.last + 1;
        out.push(Segment { kind: kind?, first: seg.first, last: seg.last });
    }
    if expected_first != n {
        pass.fail("segments", format!("the segments end at waypoint {}, the file has {n}", expected_first - 1));
        return None;
    }
    Some(out)
}

fn waypoints(file: &TrajectoryFile, segments: Option<&[Segment]>, pass: &mut Pass<'_>) -> Vec<Waypoint> {
    let mut out = Vec::with_capacity(file.waypoints.len());
    for (i, w) in file.waypoints.iter().enumerate() {
        pass.waypoint = Some(i);
        if let Some(segments) = segments {
            match segments.get(w.segment) {
                None => pass.fail("segment", format!("segment {} does not exist", w.segment)),
                Some(s) if !(s.first..=s.last).contains(&i) => {
                    pass.fail(
                        "segment",
                        format!("segment {} spans {}..={}, not this waypoint", w.segment, s.first, s.last),
                    );
                }
                Some(_) => {}
            }
        }
        if let Some(wp) = waypoint(file, w, pass) {
            out.push(wp);
        }
    }
    pass.waypoint = None;
    out
}

fn waypoint(file: &TrajectoryFile, w: &WaypointJson, pass: &mut Pass<'_>) -> Option<Waypoint> {
    let n = file.fingers.len();
    let object = pass.pose(&|| "object_pose".into(), &w.object_pose);
    pass.contacts("contacts", &w.contacts, n);
    if w.joints.len() != n || w.link_poses.len() != n {
        pass.fail(
            "joints",
            format!("{} joint lists and {} link pose lists for {n} fingers", w.joints.len(), w.link_poses.len()),
        );
        return None;
    }
    let mut links = Vec::with_capacity(n);
    let mut ok = true;
    for (f, finger) in file.fingers.iter().enumerate() {
        if w.joints[f].len() != finger.joint_limits.len() {
            pass.fail(
                &format!("joints[{f}]"),
                format!("{} values for {} joints", w.joints[f].len(), finger.joint_limits.len()),
            );
            ok = false;
        }
        ok &= pass.vector(&|| format!("joints[{f}]"), &w.joints[f]);
        if w.link_poses[f].len() != finger.links.len() {
            pass.fail(
                &format!("link_poses[{f}]"),
                format!("{} poses for {} links", w.link_poses[f].len(), finger.links.len()),
            );
            ok = false;
        }
        let poses: Vec<Option<Isometry3>> = w.link_poses[f]
            .iter()
            .enumerate()
            .map(|(k, p)| pass.pose(&|| format!("link_poses[{f}][{k}]"), p))
            .collect();
        links.push(poses.into_iter().collect::<Option<Vec<_>>>());
    }
    let links = links.into_iter().collect::<Option<Vec<_>>>();
    Some(Waypoint { object: object?, links: links.filter(|_| ok)? })
}

/// Time stamps: on every waypoint or none; from 0, finite and strictly increasing.
fn times(file: &TrajectoryFile, pass: &mut Pass<'_>) -> Option<Vec<Real>> {
    let stamped = file.waypoints.iter().filter(|w| w.t.is_some()).count();
    if stamped == 0 {
        return None;
    }
    let mut out = Vec::with_capacity(file.waypoints.len());
    for (i, w) in file.waypoints.iter().enumerate() {
        pass.waypoint = Some(i);
        let Some(t) = w.t else {
            pass.fail("t", format!("no time stamp, while {stamped} waypoints have one"));
            continue;
        };
        if !t.is_finite() {
            pass.fail("t", format!("{t} is not a finite number"));
        } else if i == 0 && exceeds(t.abs(), TIME_ORIGIN_TOLERANCE) {
            pass.fail("t", format!("{t} s: time stamps count from the first waypoint, so it must be 0"));
        } else if let Some(&before) = out.last() {
            if !(t > before) {
                pass.fail("t", format!("{t} s is not after the previous waypoint's {before} s"));
            }
        }
        out.push(t);
    }
    pass.waypoint = None;
    Some(out)
}
