//! Object poses: the metric of thesis 3.2.3 (eq. 3.9-3.11) and the interpolation of transfer
//! paths (eq. 2.12-2.13).

use crate::math::{Isometry3, Quaternion, Real, UnitQuaternion};

/// Weight of the position term (thesis: a = 1).
pub const POSITION_WEIGHT: Real = 1.0;
/// Weight of the orientation term (thesis: b = 0.8).
pub const ROTATION_WEIGHT: Real = 0.8;

/// A uniformly distributed rotation (Shoemake's method).
pub fn random_rotation(rng: &mut impl rand::Rng) -> UnitQuaternion {
    let (u1, u2, u3): (Real, Real, Real) = (rng.random(), rng.random(), rng.random());
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    UnitQuaternion::new_unchecked(Quaternion::new(
        b * (tau * u3).cos(),
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
    ))
}

/// The pose distance d(p1, p2) = a L2(x1, x2) / L + b d_SO3(h1, h2), where
/// d_SO3(h1, h2) = min(acos(h1.h2), acos(-h1.h2)) handles the quaternion double cover.
///
/// The thesis does not give its length unit; positions are divided by the object's
/// characteristic length `L` so that the thesis's a = 1, b = 0.8 weigh a translation by one
/// object radius about like a rotation of 1.25 rad, whatever the object's size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseMetric {
    /// a.
    pub position_weight: Real,
    /// b.
    pub rotation_weight: Real,
    /// L (m).
    pub length_scale: Real,
}

impl PoseMetric {
    /// The thesis's weights with length scale `length_scale`.
    #[must_use]
    pub fn new(length_scale: Real) -> Self {
        PoseMetric { position_weight: POSITION_WEIGHT, rotation_weight: ROTATION_WEIGHT, length_scale }
    }

    /// d(p1, p2).
    #[must_use]
    pub fn distance(&self, p1: &Isometry3, p2: &Isometry3) -> Real {
        let dx = (p1.translation.vector - p2.translation.vector).norm();
        self.position_weight * dx / self.length_scale + self.rotation_weight * so3_distance(&p1.rotation, &p2.rotation)
    }
}

/// d_SO3 of eq. 3.9-3.10: half the rotation angle between two orientations, in [0, pi/2].
#[must_use]
pub fn so3_distance(h1: &UnitQuaternion, h2: &UnitQuaternion) -> Real {
    let dot = h1.coords.dot(&h2.coords).abs().min(1.0);
    dot.acos()
}

/// Rotation angle between two orientations, in [0, pi].
#[must_use]
pub fn rotation_angle(h1: &UnitQuaternion, h2: &UnitQuaternion) -> Real {
    2.0 * so3_distance(h1, h2)
}

/// SLERP (eq. 2.13, Shoemake) along the shorter arc: h(s) = sin((1-s)t)/sin t h1 + sin(st)/sin t h2'
/// with h2' = +-h2 on h1's hemisphere; normalized linear interpolation when t -> 0.
#[must_use]
pub fn slerp(h1: &UnitQuaternion, h2: &UnitQuaternion, s: Real) -> UnitQuaternion {
    let mut q2 = h2.coords;
    let mut dot = h1.coords.dot(&q2);
    if dot < 0.0 {
        q2 = -q2;
        dot = -dot;
    }
    let q1 = h1.coords;
    let coords = if dot > 1.0 - 1e-12 {
        q1 * (1.0 - s) + q2 * s
    } else {
        let theta = dot.min(1.0).acos();
        let sin = theta.sin();
        q1 * (((1.0 - s) * theta).sin() / sin) + q2 * ((s * theta).sin() / sin)
    };
    UnitQuaternion::new_normalize(Quaternion::from(coords))
}

/// The transfer-path pose at parameter `s` in [0, 1]: position (1-s) x1 + s x2 (eq. 2.12 with
/// its weights the right way round, so that s = 0 gives p1) and orientation by [`slerp`].
#[must_use]
pub fn interpolate_pose(p1: &Isometry3, p2: &Isometry3, s: Real) -> Isometry3 {
    let x = p1.translation.vector * (1.0 - s) + p2.translation.vector * s;
    Isometry3::from_parts(x.into(), slerp(&p1.rotation, &p2.rotation, s))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vector3;

    fn pose(x: Real, axis: Vector3, angle: Real) -> Isometry3 {
        Isometry3::from_parts(
            Vector3::new(x, 0.0, 0.0).into(),
            UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle),
        )
    }

    #[test]
    fn interpolation_starts_at_p1_and_ends_at_p2() {
        let a = pose(0.0, Vector3::x(), 0.3);
        let b = pose(0.1, Vector3::y(), 2.5);
        let m = PoseMetric::new(0.05);
        assert!(m.distance(&interpolate_pose(&a, &b, 0.0), &a) < 1e-12);
        assert!(m.distance(&interpolate_pose(&a, &b, 1.0), &b) < 1e-9);
    }

    #[test]
    fn slerp_has_constant_angular_speed_and_takes_the_short_arc() {
        let a = UnitQuaternion::identity();
        let b = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 3.0);
        // -b is the same rotation; the path must not go the long way round.
        let neg_b = UnitQuaternion::new_unchecked(-b.into_inner());
        for s in [0.25, 0.5, 0.75] {
            let h = slerp(&a, &neg_b, s);
            assert!((rotation_angle(&a, &h) - 3.0 * s).abs() < 1e-9);
        }
    }

    #[test]
    fn metric_handles_the_double_cover_and_weights() {
        let a = pose(0.0, Vector3::z(), 0.0);
        let flipped = Isometry3::from_parts(a.translation, UnitQuaternion::new_unchecked(-a.rotation.into_inner()));
        let m = PoseMetric::new(0.05);
        assert!(m.distance(&a, &flipped) < 1e-9);
        let turned = pose(0.05, Vector3::z(), 1.0);
        // 0.05 m / 0.05 m * 1 + 0.8 * 0.5 rad
        assert!((m.distance(&a, &turned) - (1.0 + 0.4)).abs() < 1e-9);
    }

    #[test]
    fn slerp_of_identical_rotations_is_that_rotation() {
        let a = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.7);
        assert!(rotation_angle(&slerp(&a, &a, 0.3), &a) < 1e-9);
    }
}
