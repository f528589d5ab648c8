//! # Geometry: object surfaces (thesis 3.3)
//!
//! The planner sees an object through its surface, approximated as in thesis 3.3 by a closed
//! polyhedron of triangles: contacts are sampled on it (area-weighted, 3.3; in a finger's
//! reachability sphere, 3.2.2), paired by the antipodal ray heuristic (3.2.2), moved along it
//! by projection or, on star-shaped objects, by the star parametrization (3.3).
//!
//! - [`mesh`]: [`TriangleMesh`] data, [`TriangleMesh::validate`] (closed, manifold, outward,
//!   non-degenerate; says exactly what is wrong), [`load_mesh`] for OBJ and STL files.
//! - [`primitives`]: [`sphere`](primitives::sphere), [`cuboid`](primitives::cuboid),
//!   [`cylinder`](primitives::cylinder), [`capsule`](primitives::capsule),
//!   [`torus`](primitives::torus) tessellated within a stated deviation `tol`.
//! - [`surface`]: [`Surface`], built from a valid mesh: [`Surface::sample`],
//!   [`Surface::sample_in_ball`], [`Surface::project`], [`Surface::ray_exit`],
//!   [`Surface::contains`], [`Surface::signed_distance`], volume centroid and
//!   characteristic length.
//! - [`star`]: [`Surface::is_star_shaped`], [`Surface::star_point`],
//!   [`Surface::star_direction`].
//!
//! - [`body_shape`]: [`BodyShape`], a body's collision shape (an exact parry primitive or a
//!   triangle mesh) and the mesh it is exported with.
//!
//! All queries are in the object frame; poses map it to the world (see [`crate::math`]).

pub mod body_shape;
pub mod mesh;
pub mod primitives;
pub mod star;
pub mod surface;

pub use body_shape::{BodyShape, ShapeKind};
pub use mesh::{load_mesh, TriangleMesh};
pub use surface::{BallRegion, Surface, SurfacePoint};
