//! Points along the three kinds of path (thesis 2.2.2, 3.1.1).

use crate::config::{interpolate_pose, Configuration};
use crate::geometry::{Surface, SurfacePoint};
use crate::math::Real;

/// The kind of a path between two configurations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathKind {
    /// Grasp fixed, object pose interpolated (position linear, orientation SLERP); the
    /// holding fingers follow by IK.
    Transfer,
    /// Object fixed; finger `finger` is free and moves linearly in its joint space, the
    /// others hold. Both ends have `finger` free.
    Regrasp {
        /// The moving finger.
        finger: usize,
    },
    /// Pose and every contact vary together (3.1.1): contacts linearly in the object frame,
    /// projected back onto the surface, so the path stays on any closed mesh.
    Gsn,
}

/// The configuration at parameter `s` in [0, 1] of the `kind` path from `a` to `b`.
///
/// Joints of holding fingers are copied from `a` (a warm start): the caller solves the IK.
/// Free fingers' joints are interpolated linearly.
#[must_use]
pub fn configuration_at(
    surface: &Surface,
    a: &Configuration,
    b: &Configuration,
    kind: PathKind,
    s: Real,
) -> Configuration {
    let joints = a.joints.iter().zip(&b.joints).map(|(x, y)| x + (y - x) * s).collect();
    match kind {
        PathKind::Transfer => Configuration {
            object_pose: interpolate_pose(&a.object_pose, &b.object_pose, s),
            contacts: a.contacts.clone(),
            joints,
        },
        PathKind::Regrasp { .. } => Configuration { object_pose: a.object_pose, contacts: a.contacts.clone(), joints },
        PathKind::Gsn => Configuration {
            object_pose: interpolate_pose(&a.object_pose, &b.object_pose, s),
            contacts: a
                .contacts
                .iter()
                .zip(&b.contacts)
                .map(|(ca, cb)| match (ca, cb) {
                    (Some(ca), Some(cb)) => Some(interpolate_contact(surface, ca, cb, s)),
                    _ => None,
                })
                .collect(),
            joints,
        },
    }
}

/// A contact between two surface points: linear in the object frame, projected onto the
/// surface (on one triangle, the segment itself).
#[must_use]
pub fn interpolate_contact(surface: &Surface, a: &SurfacePoint, b: &SurfacePoint, s: Real) -> SurfacePoint {
    if s <= 0.0 {
        return *a;
    }
    if s >= 1.0 {
        return *b;
    }
    let p = a.point + (b.point - a.point) * s;
    if a.triangle == b.triangle {
        return SurfacePoint { point: p, normal: a.normal, triangle: a.triangle };
    }
    surface.project(&p)
}
