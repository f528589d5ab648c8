//! Random configurations of GS_n, the grasp subspace where every finger holds (thesis
//! 3.2.2), and what they are drawn from.
//!
//! - [`pose_zone`]: the zone of object positions where every finger can touch the object.
//! - [`reach`]: the fingers' voxel workspaces against surface samples: whether every finger
//!   reaches the object deep inside its workspace at a pose (beyond 3.2.2).
//! - [`grasp_generation`]: [`GraspGenerator`](grasp_generation::GraspGenerator), the
//!   thesis's pose-first sampler (a pose, contacts within reach, moves toward stability),
//!   with rejection counts by cause.
//! - [`grasp_first`]: contacts before the pose: a library of stable contact sets placed by a
//!   search about two anchor fingertips (beyond 3.2.2).
//! - [`object_path`]: the object planned alone from start to goal, to guide sampling
//!   (beyond 4.2.5).
pub mod grasp_first;
pub mod grasp_generation;
pub mod object_path;
pub mod pose_zone;
pub mod reach;
