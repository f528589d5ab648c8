//! The dexterous manipulation method of thesis chapter 3, in three parts and a driver.
//!
//! - [`sampling`]: random GS_n configurations (3.2.2): the pose zone, the fingers'
//!   reach, pose-first and grasp-first generation, and the object planned alone as a guide.
//! - [`graph`]: the manipulation graph (Algorithm 3, visibility-PRM insertion), merging of
//!   its components (Algorithm 4), the classical baseline of 4.2.1, and its growth along the
//!   object path.
//! - [`local`]: the local methods (3.2.3-3.2.4): regrasp paths, the transfer-regrasp and
//!   regrasp-transfer sequences, finger gaits, and the decomposition of GS_n paths into
//!   transfers and regrasps (Algorithm 5).
//! - [`general`]: the general method of 3.4 (Algorithm 6) for hands with more fingers than
//!   a grasp needs: one graph per finger set, joined through grasps of one finger fewer or
//!   one more.
//! - [`PlanningWorld`]: the world as the planners see it: the validity layer's
//!   [`World`](crate::path::World), the sampling structures built on first use, and the
//!   planner's policies.
//! - [`solve`](mod@solve): one whole solve and its statistics; [`solution`]: what it returns.
//! - [`optimize`]: anytime improvement after the first solution (rounds planned again,
//!   the best plan kept).
//! - [`quality`]: how good a solution is (regrasps against a lower bound, motion, execution
//!   time); [`timing`]: its time stamps under the hand's joint limits.
pub mod general;
pub mod graph;
pub mod local;
pub mod optimize;
mod planning_world;
pub mod quality;
pub mod sampling;
pub mod solution;
pub mod solve;
pub mod timing;

pub use graph::roadmap::Method;
pub use planning_world::PlanningWorld;
pub use quality::Quality;
pub use sampling::grasp_generation::{GenerationStats, GraspGenerator};
pub use solution::{Segment, SegmentKind, Solution, SolveStats, SolveStatus};
pub use solve::{solve, solve_in, SolveOptions};
