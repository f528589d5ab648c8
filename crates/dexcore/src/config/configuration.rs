//! Whole-hand configurations of GS_k (thesis 2.2): object pose, grasp, joints.

use crate::geometry::SurfacePoint;
use crate::math::{Isometry3, Real};

/// A configuration: the object pose, per finger the contact it holds (object frame) or
/// `None` for a free finger, and every joint value (finger after finger).
///
/// With unique-solution IK, pose and grasp determine the holding fingers' joints (2.1.3);
/// the joints of free fingers are free.
#[derive(Clone, Debug, PartialEq)]
pub struct Configuration {
    /// Object pose in the world.
    pub object_pose: Isometry3,
    /// Per finger: the held contact, or `None`.
    pub contacts: Vec<Option<SurfacePoint>>,
    /// Every joint value, finger after finger.
    pub joints: Vec<Real>,
}

impl Configuration {
    /// Which fingers hold the object.
    #[must_use]
    pub fn holding(&self) -> Vec<bool> {
        self.contacts.iter().map(Option::is_some).collect()
    }

    /// Number of holding fingers (the k of GS_k).
    #[must_use]
    pub fn holding_count(&self) -> usize {
        self.contacts.iter().filter(|c| c.is_some()).count()
    }
}

/// The finger metric rho of thesis 3.2.3: sum over joints of the angular difference,
/// min(|a_i - b_i|, 2 pi - |a_i - b_i|).
#[must_use]
pub fn joint_distance(a: &[Real], b: &[Real]) -> Real {
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            // Joint ranges are narrower than a turn: skip the remainder (a libm call, 7% of
            // sphere_obstacle seed 0 through the regrasp RRTs' nearest-neighbour searches)
            // when it would return `d` itself, as it does exactly for d < 2 pi.
            let d = (x - y).abs();
            let d = if d < std::f64::consts::TAU { d } else { d % std::f64::consts::TAU };
            d.min(std::f64::consts::TAU - d)
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_distance_wraps_around() {
        assert!((joint_distance(&[0.1, 3.1], &[0.2, -3.1]) - (0.1 + (std::f64::consts::TAU - 6.2))).abs() < 1e-12);
    }
}
