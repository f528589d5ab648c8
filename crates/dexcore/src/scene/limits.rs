//! The bounds every number of a scene, a hand file or a command line is held to, and the
//! checks of the planner's time limit, alpha and beta shared by every front end (the scene file,
//! `dex solve`, `dex bench` and the Python bindings), so that all say the same thing.
//!
//! The bounds are physical: this library plans for hands and objects that fit on a bench.
//! Beyond them the planner's own structures (tessellations, voxel grids, deadlines) would be
//! asked for more memory or time than any machine has, so a value outside them is rejected
//! with its field named rather than let through to fail later.

use std::f64::consts::PI;
use std::ops::RangeInclusive;

use crate::error::Num;
use crate::math::Real;

/// Largest length (m): a link, a radius, an extent. No hand or object handled is larger.
pub const MAX_LENGTH: Real = 10.0;
/// Smallest non-zero length (m): below a micrometre, areas (squared lengths) fall so far
/// below the tessellation tolerances that triangles read as degenerate.
pub const MIN_LENGTH: Real = 1e-6;
/// Largest coordinate of a position (m): a scene spans a bench, ten times the longest part.
pub const MAX_COORDINATE: Real = 10.0 * MAX_LENGTH;
/// Largest angle or joint limit magnitude (rad): two full turns either way.
pub const MAX_ANGLE: Real = 4.0 * PI;
/// Largest Coulomb friction coefficient: rubber on rubber is about 1-2; 10 leaves room.
pub const MAX_MU: Real = 10.0;
/// How far a quaternion's norm may lie from 1 (it is then normalised): enough for
/// components written with four decimals (`0.7071`), not for a typo.
pub const QUATERNION_TOLERANCE: Real = 1e-3;
/// Longest time limit (s): about 11.6 days; a longer one is a mistake, and a deadline that
/// far away would overflow the clock's arithmetic.
pub const MAX_TIME_LIMIT: Real = 1e6;
/// Node limits allowed: a graph of more nodes than the upper bound does not fit in memory.
pub const NODE_LIMITS: RangeInclusive<usize> = 2..=10_000_000;
/// Edges of a linearized friction cone (fewer is not a cone, more only costs time).
pub const CONE_EDGES: RangeInclusive<usize> = 3..=64;
/// Most obstacles of a scene (each is a collision body tested at every step).
pub const MAX_OBSTACLES: usize = 64;
/// Most threads a solve or a bench may be asked for: beyond this no machine gains, and each
/// thread costs a stack.
pub const MAX_THREADS: usize = 256;
/// Largest reach of the hand, in object radii: the pose zone's voxels are a quarter of the
/// object's radius, so its grid grows as the cube of this ratio (40: about 650 voxels a side).
pub const MAX_REACH_PER_OBJECT_RADIUS: Real = 40.0;

/// Checks a planner time limit (s): a finite number in (0, [`MAX_TIME_LIMIT`]]. The reason
/// is the one every front end prints after the option's name (`--time-limit`, `time_limit`).
///
/// # Errors
/// The reason, e.g. `must be a positive number of seconds, got -1`.
pub fn check_time_limit(seconds: Real) -> Result<Real, String> {
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(format!("must be a positive number of seconds, got {}", Num(seconds)));
    }
    if seconds > MAX_TIME_LIMIT {
        return Err(format!("must be at most {} seconds (about 11.6 days), got {}", Num(MAX_TIME_LIMIT), Num(seconds)));
    }
    Ok(seconds)
}

/// Checks a probability of exploring GS_n (alpha, Algorithm 3): strictly between 0 and 1.
///
/// # Errors
/// The reason, e.g. `must lie strictly between 0 and 1, got 1.5`.
pub fn check_alpha(alpha: Real) -> Result<Real, String> {
    open_probability(alpha)
}

/// Checks a probability of growing one finger set's graph rather than joining two sets'
/// graphs (beta, Algorithm 6): strictly between 0 and 1, as alpha.
///
/// # Errors
/// The reason, e.g. `must lie strictly between 0 and 1, got 0`.
pub fn check_beta(beta: Real) -> Result<Real, String> {
    open_probability(beta)
}

/// A probability in ]0; 1[, the range the thesis gives alpha and beta (Algorithms 3 and 6):
/// at either end one of the two moves would never be made.
fn open_probability(p: Real) -> Result<Real, String> {
    if p.is_finite() && p > 0.0 && p < 1.0 {
        Ok(p)
    } else {
        Err(format!("must lie strictly between 0 and 1, got {}", Num(p)))
    }
}

/// Checks a thread count.
///
/// # Errors
/// The reason, when `threads` exceeds [`MAX_THREADS`].
pub fn check_threads(threads: usize) -> Result<usize, String> {
    if threads <= MAX_THREADS {
        Ok(threads)
    } else {
        Err(format!("must be at most {MAX_THREADS}, got {threads}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_limits_are_positive_finite_and_bounded() {
        assert_eq!(check_time_limit(60.0), Ok(60.0));
        assert_eq!(check_time_limit(-1.0).unwrap_err(), "must be a positive number of seconds, got -1");
        assert_eq!(check_time_limit(Real::NAN).unwrap_err(), "must be a positive number of seconds, got nan");
        assert_eq!(check_time_limit(1e20).unwrap_err(), "must be at most 1e6 seconds (about 11.6 days), got 1e20");
    }

    #[test]
    fn alpha_lies_strictly_between_0_and_1() {
        assert_eq!(check_alpha(0.5), Ok(0.5));
        assert_eq!(check_alpha(1.5).unwrap_err(), "must lie strictly between 0 and 1, got 1.5");
        assert!(check_alpha(Real::NAN).is_err() && check_alpha(0.0).is_err());
    }

    #[test]
    fn beta_lies_strictly_between_0_and_1() {
        assert_eq!(check_beta(0.2), Ok(0.2));
        assert_eq!(check_beta(1.0).unwrap_err(), "must lie strictly between 0 and 1, got 1");
        assert!(check_beta(Real::INFINITY).is_err() && check_beta(-0.5).is_err());
    }
}
