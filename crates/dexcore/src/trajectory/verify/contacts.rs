//! Rule 4, contacts: each listed contact's world point lies on its tip link's surface (and,
//! when the file gives the tip centre, at `tip_radius` from it along the normal), and its
//! normal makes less than [`MAX_NORMAL_ANGLE`] with the object's outward surface normal at
//! the point: the nearest face's, or any face's where several are nearest (an edge, a vertex).

use std::collections::HashMap;

use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::query::PointQuery;

use super::collision::{MeshBody, MESH_DEVIATION, TOUCH_TOLERANCE};
use super::validate::Checked;
use super::{exceeds, Report, Rule};
use crate::math::{Point3, Real, Vector3};
use crate::trajectory::format::ContactJson;

/// Largest angle between a contact's normal and the object's outward surface normal (rad):
/// the format's 45 degrees.
pub const MAX_NORMAL_ANGLE: Real = std::f64::consts::FRAC_PI_4;
/// Faces this much farther from the point than the nearest one still count as nearest (m):
/// rounding, so that every face meeting at a nearest edge or vertex is a candidate.
const NEAREST_FACE_TOLERANCE: Real = 1e-9;

pub(super) fn check_contacts(file: &Checked<'_>, report: &mut Report) {
    let mut normals: HashMap<[u64; 6], Option<Real>> = HashMap::new();
    for (i, w) in file.file.waypoints.iter().enumerate() {
        report.guarded(Rule::Contact, Some(i), |r| {
            for c in &w.contacts {
                check_on_tip(file, i, c, r);
                let key = bits(c);
                let angle = *normals.entry(key).or_insert_with(|| normal_angle(&file.bodies.object, c));
                check_normal(i, c, angle, r);
            }
        });
    }
}

fn bits(c: &ContactJson) -> [u64; 6] {
    let mut k = [0; 6];
    for (slot, x) in k.iter_mut().zip(c.point.iter().chain(&c.normal)) {
        *slot = x.to_bits();
    }
    k
}

fn check_on_tip(file: &Checked<'_>, i: usize, c: &ContactJson, report: &mut Report) {
    let finger = &file.file.fingers[c.finger];
    let object = &file.waypoints[i].object;
    let tip_pose = &file.waypoints[i].links[c.finger][finger.tip_link];
    let world_point = object * Point3::from(c.point);
    let tip = &file.bodies.links[c.finger][finger.tip_link];
    let off = tip.shape.distance_to_point(tip_pose, &world_point, false);
    if exceeds(off, TOUCH_TOLERANCE + MESH_DEVIATION) {
        report.add(
            Some(i),
            Rule::Contact,
            format!("finger {} contact point is {off:.2e} m from its tip surface", c.finger),
            Some(off),
        );
    }
    if let Some(centre) = finger.tip_centre {
        let n = object.rotation * Vector3::from(c.normal);
        let expected = world_point + n * finger.tip_radius;
        let miss = (expected - tip_pose * Point3::from(centre)).norm();
        if exceeds(miss, TOUCH_TOLERANCE) {
            report.add(
                Some(i),
                Rule::Contact,
                format!("finger {} tip centre is {miss:.2e} m from point + radius * normal", c.finger),
                Some(miss),
            );
        }
    }
}

fn check_normal(i: usize, c: &ContactJson, angle: Option<Real>, report: &mut Report) {
    match angle {
        // Strictly less, as the format says; NaN is not less.
        Some(a) if a < MAX_NORMAL_ANGLE => {}
        Some(a) => report.add(
            Some(i),
            Rule::Contact,
            format!(
                "finger {} normal is {:.1} degrees from the object's outward surface normal (under 45 required)",
                c.finger,
                a.to_degrees()
            ),
            Some(a),
        ),
        None => report.add(
            Some(i),
            Rule::Contact,
            format!("finger {}: no surface normal of the object found at the contact point", c.finger),
            None,
        ),
    }
}

/// The smallest angle between the contact's normal and the outward normals of the object's
/// faces nearest to its point (object frame); `None` when no face has a normal.
fn normal_angle(object: &MeshBody, c: &ContactJson) -> Option<Real> {
    let p = Point3::from(c.point);
    let n = Vector3::from(c.normal);
    let nearest = object.shape.distance_to_local_point(&p, false);
    if !nearest.is_finite() {
        return None;
    }
    let reach = nearest + NEAREST_FACE_TOLERANCE;
    let half = Vector3::repeat(reach);
    let aabb = Aabb::new(p - half, p + half);
    let mut best: Option<Real> = None;
    for t in object.shape.bvh().intersect_aabb(&aabb) {
        let tri = object.shape.triangle(t);
        if exceeds(tri.distance_to_local_point(&p, false), reach) {
            continue;
        }
        let outward = (tri.b - tri.a).cross(&(tri.c - tri.a));
        let norm = outward.norm();
        if !(norm > 0.0) {
            continue;
        }
        let angle = (outward.dot(&n) / (norm * n.norm())).clamp(-1.0, 1.0).acos();
        if angle.is_finite() {
            best = Some(best.map_or(angle, |b| b.min(angle)));
        }
    }
    best
}
