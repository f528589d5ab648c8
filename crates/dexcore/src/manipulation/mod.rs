//! The dexterous manipulation method of thesis chapter 3.
//!
//! - [`grasp_generation`]: random GS_n configurations (3.2.2), with rejection counts;
//!   [`grasp_first`]: contacts before the pose (beyond 3.2.2).
//! - [`object_path`]: the object planned alone, to guide GS_n sampling (beyond 4.2.5).
//! - [`guided`]: growing the manipulation graph along that path.
//! - [`regrasp`]: regrasp paths, one finger by bidirectional RRT (2.2.2, 3.2.3).
//! - [`transfer_regrasp`]: the elementary transfer-regrasp / regrasp-transfer local methods.
//! - [`roadmap`]: the manipulation graph, Algorithm 3, with merging (Algorithm 4); also the
//!   classical baseline of 4.2.1.
//! - [`rolling`]: rolling contacts (chapter 5): contact kinematics and the transfer local
//!   method of Algorithm 7.
//! - [`decompose`]: GS_n paths into transfers and regrasps (Algorithm 5).
//! - [`solve`](mod@solve): one whole solve and its statistics; [`solution`]: what it returns.
pub mod decompose;
pub mod grasp_first;
pub mod grasp_generation;
pub mod guided;
pub mod object_path;
pub mod pose_zone;
pub mod reach;
pub mod regrasp;
pub mod roadmap;
pub mod rolling;
pub mod solution;
pub mod solve;
pub mod transfer_regrasp;

pub use grasp_generation::{GenerationStats, GraspGenerator};
pub use roadmap::Method;
pub use solution::{Segment, SegmentKind, Solution, SolveStats, SolveStatus};
pub use solve::{solve, SolveOptions};
