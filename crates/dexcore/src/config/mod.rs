//! Configurations (thesis 2.1.1, 2.1.3, 2.2): object poses, grasps, whole-hand
//! configurations in GS_k, and the metrics of 3.2.3.
//!
//! - [`pose`]: the object-pose metric (eq. 3.9-3.11), SLERP interpolation (eq. 2.13), uniform
//!   random rotations.
//! - [`Configuration`]: object pose, per-finger contact (or none), every joint value.
//! - [`joint_distance`]: the finger metric rho of 3.2.3 used by regrasp planning.

mod configuration;
pub mod pose;

pub use configuration::{joint_distance, Configuration};
pub use pose::{interpolate_pose, random_rotation, PoseMetric};
