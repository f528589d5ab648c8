//! Scalar and geometric aliases used across the crate.
//!
//! Like parry, the crate names its float type once: everything is [`Real`] (`f64`).
//! Poses map body coordinates to world coordinates (`world = R * body + t`), as in
//! `../shared/TRAJECTORY.md`.

/// The scalar type of every computation.
pub type Real = f64;
/// A point in 3-D space.
pub type Point3 = nalgebra::Point3<Real>;
/// A vector in 3-D space.
pub type Vector3 = nalgebra::Vector3<Real>;
/// A unit vector in 3-D space.
pub type UnitVector3 = nalgebra::Unit<Vector3>;
/// A rotation as a unit quaternion.
pub type UnitQuaternion = nalgebra::UnitQuaternion<Real>;
/// A quaternion, not necessarily unit.
pub type Quaternion = nalgebra::Quaternion<Real>;
/// A rigid transform (rotation then translation).
pub type Isometry3 = nalgebra::Isometry3<Real>;
/// A translation.
pub type Translation3 = nalgebra::Translation3<Real>;
/// A 3x3 matrix.
pub type Matrix3 = nalgebra::Matrix3<Real>;
/// A 6-D wrench (force, scaled torque).
pub type Wrench = nalgebra::Vector6<Real>;

/// Whether every component of a slice is finite (neither NaN nor infinite).
#[must_use]
pub fn all_finite(values: &[Real]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// Builds a rotation from roll, pitch, yaw (radians, applied about x, then y, then z).
#[must_use]
pub fn rotation_from_rpy(rpy: [Real; 3]) -> UnitQuaternion {
    UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2])
}

/// Two unit vectors orthogonal to `n` and to each other, chosen continuously enough for
/// friction-cone linearization (any orthonormal basis is valid there).
#[must_use]
pub fn orthonormal_basis(n: &Vector3) -> (Vector3, Vector3) {
    // Frisvad / Duff et al. 2017 branchless basis.
    let sign = 1.0_f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let t1 = Vector3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let t2 = Vector3::new(b, sign + n.y * n.y * a, -n.y);
    (t1, t2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_is_orthonormal_for_many_normals() {
        for k in 0..200 {
            let t = k as Real * 0.137;
            let n = Vector3::new(t.sin() * (2.0 * t).cos(), t.cos(), (3.0 * t).sin()).normalize();
            let (a, b) = orthonormal_basis(&n);
            assert!((a.norm() - 1.0).abs() < 1e-12 && (b.norm() - 1.0).abs() < 1e-12);
            assert!(a.dot(&b).abs() < 1e-12 && a.dot(&n).abs() < 1e-12 && b.dot(&n).abs() < 1e-12);
        }
        let (a, b) = orthonormal_basis(&Vector3::new(0.0, 0.0, -1.0));
        assert!(a.dot(&b).abs() < 1e-12 && a.z.abs() < 1e-12);
    }
}
