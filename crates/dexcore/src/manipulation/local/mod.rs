//! Local methods between grasps (thesis 2.2.2, 3.2.3-3.2.4, Algorithm 5).
//!
//! - [`regrasp`]: regrasp paths of one finger: lift-off, bidirectional RRT in its joint
//!   space (Algorithm 2), landing.
//! - [`local_planner`]: [`LocalPlanner`](local_planner::LocalPlanner), the elementary
//!   transfer-regrasp and regrasp-transfer sequences, transfers as far as a grasp holds.
//! - [`landing`]: where a regrasped finger lands in a finger gait (on the path ahead, or with
//!   rolling contacts against the rolling, thesis 5.3).
//! - [`decompose`]: GS_n paths into transfers and regrasps: a finger gait first, then
//!   Algorithm 5.
//! - [`fewer_regrasps`]: a solution's fingers planned again along its own object path, each
//!   finger holding a point as long as it can (fewer regrasps, beyond the thesis).
pub mod decompose;
pub mod fewer_regrasps;
pub mod landing;
pub mod local_planner;
pub mod regrasp;
