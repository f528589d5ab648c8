//! Rolling contacts, thesis chapter 5: hemispherical fingertips that roll without slipping
//! on the object during transfer paths, so that the contact point moves on both surfaces.
//!
//! - Contact kinematics (5.1.1, after Cole, Hauser and Sastry): a contact keeps the two
//!   surfaces touching with opposite normals (eq. 5.3-5.4) and the two bodies' velocities
//!   equal at the contact (eq. 5.7: no slip). The contact then moves on the object and on the
//!   fingertip at equal speeds, `R_o c_o' = R_d c_d'` (eq. 5.11-5.12), at a rate set by the
//!   bodies' relative rotation and the surfaces' curvatures (eq. 5.13-5.14).
//!   [`sphere_on_sphere_rate`] is eq. 5.14 in closed form for a ball on a sphere (the 3-D
//!   form of eq. 5.22), the reference the tests hold the numerical method to.
//! - The configuration (5.2.1): a contact is its point on the object; on a fingertip of a
//!   three-joint finger the point (u_d, v_d) and the spin psi follow from the object pose and
//!   that point by the fingertip IK, as the thesis notes, so [`Configuration`](crate::config::Configuration) is unchanged
//!   and the fingertip point is read from the forward kinematics ([`fingertip_point`]).
//! - The transfer local method (5.2.2.3, Algorithm 7), one step from object pose `p(t)` to
//!   `p(t + dt)` per holding finger ([`roll_finger`]): line 2, the object's contact point
//!   carried by the object, `c' = p(t + dt) c_o(t)`; line 3, the finger placed by IK so that
//!   its *fingertip* contact point `c_d(t)` (not the tip centre) lands on `c'`, so that both
//!   bodies' material points at the contact move together (no slip, eq. 5.7); line 4
//!   (`calcul_nouveaux_contacts`, fig. 5.5) the correction back to a single point contact by
//!   a distance / penetration query between the fingertip ball and the object
//!   ([`closest_contact`]), then the finger placed on that contact. For a ball fingertip
//!   both cases of fig. 5.5 come to the same query: whether the step left a gap (a) or an
//!   overlap (b), the pair of closest (deepest) points lies on the line from the tip centre
//!   to its nearest point on the object surface, and the corrected contact is that point,
//!   the normal along that line (which at a mesh edge or vertex is not a face normal: the
//!   ball rolls over the edge). On a sphere object the query is exact rather than on its
//!   tessellation.
//! - Fingertips are hemispheres (5.2.1): a contact must stay on the half of the tip ball
//!   beyond the distal link ([`on_hemisphere`]); a transfer that rolls it past the rim is
//!   blocked there by that finger (`Invalid::OffFingertip`), which the finger gaits then
//!   regrasp.
//!
//! These functions take a finger, its joints and the object's surface, nothing of the
//! planners: the walk along a transfer (`path::motion`) rolls every holding finger at every
//! sample when the scene asks for rolling (`World::roll`), tests every sample's stability
//! (the grasp changes along a rolling transfer, 5.2.2.2) and halves steps whose contact
//! moves more than [`ROLLING_CONTACT_STEP`] on either surface; where a regrasped finger lands
//! against the rolling is the planners' choice (`manipulation::local::landing`).

use crate::geometry::{Surface, SurfacePoint};
use crate::kinematics::{Finger, MAX_DOF};
use crate::math::{Isometry3, Point3, Real, Vector3};

/// Most a rolling contact point may move on either surface (object frame, fingertip frame)
/// between two planned samples (m); a step that moves it farther is halved. Half the
/// trajectory checker's bound (`dex verify`, 1 mm per waypoint), as the other resolutions.
pub const ROLLING_CONTACT_STEP: Real = 5e-4;

/// The hemisphere of a fingertip: contacts whose direction from the tip centre makes at
/// least this cosine with the tip's axis (0: the whole half ball beyond the distal link).
pub const HEMISPHERE_MIN_COS: Real = 0.0;

/// The axis of `finger`'s fingertip hemisphere in its last link's frame: from the distal
/// capsule's base toward the tip centre; `None` for a ball-shaped last link (every point of
/// the ball may touch).
#[must_use]
pub fn fingertip_axis(finger: &Finger) -> Option<Vector3> {
    let link = finger.links.last()?;
    let base = if (link.a - finger.tip).norm() >= (link.b - finger.tip).norm() { link.a } else { link.b };
    (finger.tip - base).try_normalize(1e-12)
}

/// Whether `point`, a point of `finger`'s fingertip ball in its last link's frame, lies on
/// the fingertip's hemisphere.
#[must_use]
pub fn on_hemisphere(finger: &Finger, point: &Point3) -> bool {
    let Some(axis) = fingertip_axis(finger) else { return true };
    let Some(d) = (point - finger.tip).try_normalize(1e-15) else { return false };
    d.dot(&axis) >= HEMISPHERE_MIN_COS
}

/// The object a fingertip rolls on: its surface (object frame) and, when it is a sphere about
/// the object frame's origin, the exact radius, on which contacts are found rather than on the
/// tessellation.
#[derive(Clone, Copy)]
pub struct RollingSurface<'a> {
    /// The object's surface.
    pub surface: &'a Surface,
    /// The exact sphere radius, for a sphere object.
    pub exact_ball: Option<Real>,
}

/// Why a finger cannot follow one rolling step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RollFailure {
    /// No IK solution puts the fingertip where the step carries the contact.
    Unreachable,
    /// The fingertip centre ended up inside the object (a step far too long).
    Inside,
}

/// The fingertip contact point `c_d` (in `finger`'s last link's frame) of object-frame contact
/// `contact` at object pose `pose`, the finger's joints being `q`.
#[must_use]
pub fn fingertip_point(finger: &Finger, q: &[Real], pose: &Isometry3, contact: &SurfacePoint) -> Point3 {
    finger.tip_frame(q).inverse_transform_point(&(pose * contact.point))
}

/// The distance / penetration query of fig. 5.5 for a fingertip ball centred at `centre`
/// (object frame): the object surface point nearest the centre, with the normal from that
/// point toward the centre. On a sphere object the exact sphere; on a mesh the nearest point
/// of the mesh (inside a face the normal is the face's; on an edge or a vertex, the
/// direction to the centre). `None` when the centre is inside the object.
#[must_use]
pub fn closest_contact(object: &RollingSurface<'_>, centre: &Point3) -> Option<SurfacePoint> {
    if let Some(radius) = object.exact_ball {
        let normal = centre.coords.try_normalize(1e-12)?;
        let point = Point3::from(normal * radius);
        let triangle = object.surface.project(&point).triangle;
        return Some(SurfacePoint { point, normal, triangle });
    }
    let on = object.surface.project(centre);
    let away = centre - on.point;
    if away.dot(&on.normal) <= 0.0 {
        return None;
    }
    let normal = away.try_normalize(1e-12).unwrap_or(on.normal);
    Some(SurfacePoint { normal, ..on })
}

/// One step of Algorithm 7 for one holding finger: the object moves from `from` to `to`;
/// `contact` is the finger's contact (object frame) at `from` and `q` its joints there,
/// updated in place to its new joints. Returns the new contact.
///
/// # Errors
/// [`RollFailure::Unreachable`] when the finger cannot follow; [`RollFailure::Inside`]
/// when the fingertip centre ends up inside the object.
pub fn roll_finger(
    finger: &Finger,
    object: &RollingSurface<'_>,
    from: &Isometry3,
    to: &Isometry3,
    contact: &SurfacePoint,
    q: &mut [Real],
) -> Result<SurfacePoint, RollFailure> {
    let dof = finger.dof();
    // Line 2: the object's contact point, carried by the object.
    let carried = to * contact.point;
    // Line 3: the finger's contact point c_d(t) placed there (velocities equal: no slip).
    let tip_point = fingertip_point(finger, q, from, contact);
    let mut moved = [0.0; MAX_DOF];
    moved[..dof].copy_from_slice(q);
    if !finger.inverse_tool_point(&tip_point, &carried, &mut moved[..dof]) {
        return Err(RollFailure::Unreachable);
    }
    // Line 4 (fig. 5.5): back to a single point contact, the nearest pair of points.
    let centre = to.inverse_transform_point(&(finger.tip_frame(&moved[..dof]) * finger.tip));
    let rolled = closest_contact(object, &centre).ok_or(RollFailure::Inside)?;
    q.copy_from_slice(&moved[..dof]);
    if !finger.inverse_contact(&(to * rolled.point), &(to.rotation * rolled.normal), &mut moved[..dof]) {
        return Err(RollFailure::Unreachable);
    }
    q.copy_from_slice(&moved[..dof]);
    Ok(rolled)
}

/// Slip of one finger's contact over a step (m): the distance, at the step's end and along the
/// contact's tangent plane there, between the object's material point that was the contact at
/// the start and the fingertip's material point that was the contact at the start (along the
/// normal the bodies are held touching). `(pose, contact, q)` at the start, then at the end.
/// Rolling without slipping (eq. 5.7) makes it vanish to first order in the step; a contact
/// fixed on the object with the fingertip turning under it (the model without rolling) slips
/// by the tip radius times the turn.
#[must_use]
pub fn slip(
    finger: &Finger,
    (pose_a, contact_a, q_a): (&Isometry3, &SurfacePoint, &[Real]),
    (pose_b, contact_b, q_b): (&Isometry3, &SurfacePoint, &[Real]),
) -> Real {
    let n = pose_b.rotation * contact_b.normal;
    let on_tip = finger.tip_frame(q_b) * fingertip_point(finger, q_a, pose_a, contact_a);
    let apart = pose_b * contact_a.point - on_tip;
    (apart - n * apart.dot(&n)).norm()
}

/// Eq. 5.14 in closed form for a ball of radius `r_d` rolling on a sphere of radius `r_o`:
/// the velocity of the contact point on the object (object frame), which the contact on
/// the ball matches (eq. 5.11), for relative angular velocity `omega` of the ball with
/// respect to the object (object frame) and unit outward normal `u` of the object at the
/// contact: `r_o r_d / (r_o + r_d) * (omega x u)`. A spin about the normal moves neither
/// point. In the plane this is eq. 5.22.
#[must_use]
pub fn sphere_on_sphere_rate(r_o: Real, r_d: Real, omega: &Vector3, u: &Vector3) -> Vector3 {
    omega.cross(u) * (r_o * r_d / (r_o + r_d))
}
