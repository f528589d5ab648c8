//! The hand file's `[dynamics]` table, checked: each limit a finite number > 0.

use super::checks::Checks;
use super::spec::DynamicsSpec;
use crate::error::Result;
use crate::kinematics::JointDynamics;
use crate::math::Real;

/// Largest joint speed a hand file may give (rad/s): far above any real finger, low enough
/// that a waypoint step of 1e-12 rad still gives a duration well above rounding.
const MAX_VELOCITY_LIMIT: Real = 1e3;
/// Largest joint acceleration a hand file may give (rad/s^2).
const MAX_ACCELERATION_LIMIT: Real = 1e5;

/// The limits of `spec`, the defaults where it gives none.
pub(super) fn from_spec(spec: Option<&DynamicsSpec>, checks: &Checks) -> Result<JointDynamics> {
    let mut d = JointDynamics::default();
    let Some(spec) = spec else { return Ok(d) };
    if let Some(v) = spec.velocity_limit {
        d.velocity_limit =
            checks.positive("dynamics.velocity_limit", v, MAX_VELOCITY_LIMIT, "a joint speed limit (rad/s)")?;
    }
    if let Some(a) = spec.acceleration_limit {
        d.acceleration_limit = checks.positive(
            "dynamics.acceleration_limit",
            a,
            MAX_ACCELERATION_LIMIT,
            "a joint acceleration limit (rad/s^2)",
        )?;
    }
    Ok(d)
}
