//! Paths (thesis 2.2.2, 3.1): transfer, regrasp and GS_n paths, and their validity checked at
//! a stated resolution.
//!
//! - [`World`]: the static problem (hand, object, obstacles, contact model) and the validity
//!   of one configuration: reachable (IK), within limits, collision-free, stable.
//! - [`interpolate`]: points along transfer (SLERP, eq. 2.13), GS_n (3.1.1) and regrasp paths.
//! - [`motion`]: checking a path at a resolution, returning the last valid configuration
//!   (what RRT rebound and Algorithm 4 need).

pub mod interpolate;
pub mod motion;
mod world;

pub use interpolate::PathKind;
pub use motion::{
    check_motion, gsn_path_is_valid, repose, same_joints, sample_motion, sample_until_blocked, Motion, Resolution,
};
pub use world::{Check, EndpointReport, Invalid, ObjectPose, Scratch, Stability, World, PLANNING_FRICTION_MARGIN};
