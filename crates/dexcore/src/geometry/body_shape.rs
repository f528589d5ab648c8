//! Collision shapes of bodies: exact parry primitives where parry has them, triangle meshes
//! otherwise, and the mesh each body is exported with in trajectory files.

use std::sync::Arc;

use parry3d_f64::shape::{SharedShape, TriMesh, TriMeshFlags};

use crate::geometry::{primitives, TriangleMesh};
use crate::math::{Isometry3, Point3, Real, UnitQuaternion, Vector3};

/// Deviation of exported palm and obstacle meshes (m).
pub const BODY_MESH_TOLERANCE: Real = 1e-4;

/// The geometric description a body was made from.
#[derive(Clone, Debug)]
pub enum ShapeKind {
    /// Ball of `radius` about the origin.
    Sphere {
        /// Radius.
        radius: Real,
    },
    /// Box with the given half extents, centred at the origin.
    Box {
        /// Half extents along x, y, z.
        half_extents: [Real; 3],
    },
    /// Cylinder along z, centred at the origin.
    Cylinder {
        /// Radius.
        radius: Real,
        /// Half of the length along z.
        half_height: Real,
    },
    /// Capsule along z, centred at the origin.
    Capsule {
        /// Radius.
        radius: Real,
        /// Half of the segment length along z.
        half_height: Real,
    },
    /// Torus about z, centred at the origin (meshed: parry has no torus).
    Torus {
        /// Distance from the axis to the tube centre.
        major_radius: Real,
        /// Tube radius.
        minor_radius: Real,
    },
    /// A closed triangle mesh.
    Mesh(Arc<TriangleMesh>),
}

impl ShapeKind {
    /// The closed, outward triangle mesh of the shape: vertices on the exact surface,
    /// deviation at most `tolerance` (inscribed, so the mesh never exceeds the exact body).
    ///
    /// # Errors
    /// When the tolerance would need too many triangles.
    pub fn mesh(&self, tolerance: Real) -> crate::Result<TriangleMesh> {
        match self {
            ShapeKind::Sphere { radius } => primitives::sphere(*radius, tolerance),
            ShapeKind::Box { half_extents } => primitives::cuboid(&Vector3::from(*half_extents)),
            ShapeKind::Cylinder { radius, half_height } => primitives::cylinder(*radius, *half_height, tolerance),
            ShapeKind::Capsule { radius, half_height } => primitives::capsule(*radius, *half_height, tolerance),
            ShapeKind::Torus { major_radius, minor_radius } => {
                primitives::torus(*major_radius, *minor_radius, tolerance)
            }
            ShapeKind::Mesh(mesh) => Ok((**mesh).clone()),
        }
    }
}

/// A body's collision shape and the mesh it is exported with.
#[derive(Clone)]
pub struct BodyShape {
    /// What the shape was made from.
    pub kind: ShapeKind,
    /// The parry shape used by every query.
    pub shape: SharedShape,
    /// Pose of `shape` in the body frame (parry's cylinders run along y, ours along z).
    pub local_pose: Isometry3,
    /// Radius of a ball about the body origin containing it (broad phase).
    pub bounding_radius: Real,
}

impl std::fmt::Debug for BodyShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BodyShape").field("kind", &self.kind).finish_non_exhaustive()
    }
}

/// Builds a parry triangle mesh with the flags inside tests and pseudo-normals need.
///
/// # Errors
/// A message when parry rejects the mesh (the caller has validated it already).
pub fn parry_trimesh(mesh: &TriangleMesh) -> Result<TriMesh, String> {
    TriMesh::with_flags(
        mesh.vertices.clone(),
        mesh.triangles.clone(),
        TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES,
    )
    .map_err(|e| format!("{e:?}"))
}

impl BodyShape {
    /// Builds the collision shape for `kind`; meshes must have been validated.
    ///
    /// `tolerance` is the largest distance allowed between a meshed primitive (torus) and its
    /// exact surface.
    ///
    /// # Errors
    /// A message when a mesh cannot be turned into a parry shape.
    pub fn new(kind: ShapeKind, tolerance: Real) -> Result<Self, String> {
        let (shape, bounding_radius) = match &kind {
            ShapeKind::Sphere { radius } => (SharedShape::ball(*radius), *radius),
            ShapeKind::Box { half_extents: h } => (SharedShape::cuboid(h[0], h[1], h[2]), Vector3::from(*h).norm()),
            ShapeKind::Cylinder { radius, half_height } => {
                (SharedShape::cylinder(*half_height, *radius), radius.hypot(*half_height))
            }
            ShapeKind::Capsule { radius, half_height } => {
                (SharedShape::capsule_z(*half_height, *radius), radius + half_height)
            }
            ShapeKind::Torus { major_radius, minor_radius } => {
                let mesh = kind.mesh(tolerance).map_err(|e| e.to_string())?;
                (SharedShape::new(parry_trimesh(&mesh)?), major_radius + minor_radius)
            }
            ShapeKind::Mesh(mesh) => {
                let r = mesh.vertices.iter().map(|v| v.coords.norm()).fold(0.0, Real::max);
                (SharedShape::new(parry_trimesh(mesh)?), r)
            }
        };
        let local_pose = match kind {
            ShapeKind::Cylinder { .. } => Isometry3::from_parts(
                Point3::origin().into(),
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
            ),
            _ => Isometry3::identity(),
        };
        Ok(BodyShape { kind, shape, local_pose, bounding_radius })
    }

    /// The closed, outward triangle mesh this body is exported with (see [`ShapeKind::mesh`]).
    ///
    /// # Errors
    /// When the tolerance would need too many triangles.
    pub fn export_mesh(&self, tolerance: Real) -> crate::Result<TriangleMesh> {
        self.kind.mesh(tolerance)
    }

    /// The shape's local bounding-ball centre (the origin for every kind).
    #[must_use]
    pub fn bounding_centre(&self) -> Point3 {
        Point3::origin()
    }
}
