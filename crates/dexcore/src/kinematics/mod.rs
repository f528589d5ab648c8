//! Hand kinematics (thesis 2.1.2-2.1.3): serial fingers of revolute joints on a fixed
//! palm, forward kinematics of every link, inverse kinematics of the fingertip.
//!
//! - [`Finger`]: one serial chain, its link geometry, [`Finger::forward`] and
//!   [`Finger::inverse`]; joints may be coupled linearly to another joint of the finger
//!   ([`Coupling`]).
//! - [`IkSolver`]: the closed-form solver of abduction-flexion-flexion fingers (the thesis's
//!   hand, one consistent solution as 2.1.3 asks) and damped least squares for any other chain.
//! - [`ReachTable`]: a numerical finger's fingertip workspace in voxels, which targets its
//!   IK may refuse at once and where its descent starts.
//! - [`Hand`]: the palm and its fingers.
//! - [`JointDynamics`]: the joints' speed and acceleration limits.

mod dynamics;
mod finger;
mod hand;
mod ik;
mod reach_table;

/// How far past a joint limit a checked configuration may lie (rad): above the rounding of
/// the IK and of path interpolation, far below any resolution of the planner or the verifier.
pub const LIMIT_TOLERANCE: crate::math::Real = 1e-9;

pub use dynamics::{JointDynamics, DEFAULT_ACCELERATION_LIMIT, DEFAULT_VELOCITY_LIMIT};
pub use finger::{Coupling, Finger, Joint, LinkGeometry, Workspace, COUPLING_TOLERANCE, MAX_DOF, MAX_FINGERS};
pub use hand::{Hand, HandBody, Palm, MAX_LINKS};
pub use ik::IkSolver;
pub use reach_table::{ReachTable, REACH_TABLE_MAX_SIDE, REACH_TABLE_SAMPLES, REACH_TABLE_VOXEL};
