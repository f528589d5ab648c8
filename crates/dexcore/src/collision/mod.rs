//! Collision checking over palm, finger links, object and obstacles, on parry's BVHs
//! (thesis 2.2.1: CS_free; 3.2.2: collision tests of grasp configurations).
//!
//! - [`BodyShape`] (from [`crate::geometry`]): a collision shape and its exported mesh.
//! - [`CollisionChecker`]: which pairs are tested, the contact band of fingertips, clearance.
//! - [`segment`]: closest points between segments, for capsule-capsule pairs.
//! - [`capsule_mesh`]: capsule against triangle mesh by closed-form segment-triangle distance.
//! - [`mesh_mesh`]: triangle mesh against triangle mesh within a margin, the same way.

pub mod capsule_mesh;
mod checker;
pub mod mesh_mesh;
pub mod segment;

pub use crate::geometry::body_shape::{BodyShape, ShapeKind};
pub use checker::{Body, Collision, CollisionChecker, CLEARANCE_MARGIN, TIP_PENETRATION};
