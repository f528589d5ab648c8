//! The joints' speed and acceleration limits of a hand (the hand file's `[dynamics]` table):
//! what the time parameterisation of a plan ([`crate::manipulation::timing`]) respects. The
//! thesis plans geometric paths only; these limits are beyond it.

use crate::math::Real;

/// Default largest joint speed (rad/s). A finger of the `thesis4` hand is 0.11 m long, so its
/// fingertip moves at most 0.22 m/s: slow enough for the quasi-static plans (no inertial
/// force is balanced by any grasp), and within what servo-driven fingers sustain.
pub const DEFAULT_VELOCITY_LIMIT: Real = 2.0;
/// Default largest joint acceleration (rad/s^2): full speed reached in 0.2 s, over 0.2 rad.
pub const DEFAULT_ACCELERATION_LIMIT: Real = 10.0;

/// Per-joint limits, the same for every joint of the hand.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointDynamics {
    /// Largest joint speed (rad/s), > 0.
    pub velocity_limit: Real,
    /// Largest joint acceleration (rad/s^2), > 0.
    pub acceleration_limit: Real,
}

impl Default for JointDynamics {
    fn default() -> Self {
        JointDynamics { velocity_limit: DEFAULT_VELOCITY_LIMIT, acceleration_limit: DEFAULT_ACCELERATION_LIMIT }
    }
}
