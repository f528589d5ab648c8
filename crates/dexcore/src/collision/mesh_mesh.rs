//! Triangle mesh against triangle mesh within a margin (thesis 2.2.1: the object against
//! mesh obstacles), exactly and without GJK: the first mesh's BVH gives its triangles near
//! the second mesh's box, the second's BVH the triangles near each of those, and each pair
//! is rejected when one lies beyond the other's plane, else tested by closed-form
//! segment-triangle distances (the distance of two triangles is reached on an edge of one
//! of them). parry's generic query finds the closest pair over
//! the whole meshes by GJK; profiling the bulb task (an object a millimetre or two from a
//! mesh socket) showed it taking half the planner's time, and a yes/no answer within a
//! margin can stop at the first close pair.

use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::shape::TriMesh;

use super::capsule_mesh::segment_triangle_distance_squared;
use crate::math::{Isometry3, Point3, Real};

/// Whether the surfaces of `m1` at `p1` and `m2` at `p2` come within `margin` of each other
/// (a mesh wholly inside the other, surfaces apart, is not detected; as for parry's meshes).
#[must_use]
pub fn meshes_within(p1: &Isometry3, m1: &TriMesh, p2: &Isometry3, m2: &TriMesh, margin: Real) -> bool {
    // m1's triangles are brought into m2's frame.
    let p12 = p2.inv_mul(p1);
    let (v1, t1) = (m1.vertices(), m1.indices());
    let (v2, t2) = (m2.vertices(), m2.indices());
    let margin2 = margin * margin;
    let box2_in_1 = m2.local_aabb().transform_by(&p12.inverse()).loosened(margin);
    let near = m1.bvh().intersect_aabb(&box2_in_1).any(|i| {
        let [a, b, c] = t1[i as usize];
        let tri1 = [p12 * v1[a as usize], p12 * v1[b as usize], p12 * v1[c as usize]];
        let aabb = Aabb::from_points_ref(&tri1).loosened(margin);
        let close = m2.bvh().intersect_aabb(&aabb).any(|j| {
            let [d, e, f] = t2[j as usize];
            let tri2 = [v2[d as usize], v2[e as usize], v2[f as usize]];
            triangles_within(&tri1, &tri2, margin2)
        });
        close
    });
    near
}

/// Whether two triangles come within `sqrt(margin2)` of each other: some edge of one comes
/// that close to the other (an edge of one crosses the other when they intersect).
fn triangles_within(a: &[Point3; 3], b: &[Point3; 3], margin2: Real) -> bool {
    // Most pairs the boxes let through lie apart on either side of one's plane (two nested
    // surfaces a millimetre apart): a cheap exact rejection before the edge distances.
    let margin = margin2.sqrt();
    if beyond_plane(a, b, margin) || beyond_plane(b, a, margin) {
        return false;
    }
    (0..3).any(|e| segment_triangle_distance_squared(&a[e], &a[(e + 1) % 3], b) <= margin2)
        || (0..3).any(|e| segment_triangle_distance_squared(&b[e], &b[(e + 1) % 3], a) <= margin2)
}

/// Whether every vertex of `a` lies farther than `margin` from the plane of `b`, on one side.
fn beyond_plane(a: &[Point3; 3], b: &[Point3; 3], margin: Real) -> bool {
    let n = (b[1] - b[0]).cross(&(b[2] - b[0]));
    let norm = n.norm();
    if norm < 1e-300 {
        return false;
    }
    let d = a.map(|p| n.dot(&(p - b[0])) / norm);
    d.iter().all(|&x| x > margin) || d.iter().all(|&x| x < -margin)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{UnitQuaternion, Vector3};
    use parry3d_f64::query;
    use parry3d_f64::shape::Ball;
    use rand::{Rng, SeedableRng};

    fn sphere_mesh(radius: Real) -> TriMesh {
        let (vertices, indices) = Ball::new(radius).to_trimesh(12, 8);
        TriMesh::new(vertices, indices).expect("valid mesh")
    }

    #[test]
    fn agrees_with_parry_closest_points_on_random_poses() {
        let (m1, m2) = (sphere_mesh(0.03), sphere_mesh(0.02));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let margin = 1e-3;
        let (mut near, mut apart) = (0, 0);
        for _ in 0..3000 {
            let t = Vector3::new(rng.random_range(-0.06..0.06), rng.random_range(-0.06..0.06), rng.random_range(-0.06..0.06));
            let axis = nalgebra::Unit::new_normalize(Vector3::new(rng.random(), rng.random(), rng.random::<Real>() + 0.1));
            let p1 = Isometry3::from_parts(Vector3::new(0.001, -0.002, 0.0).into(), UnitQuaternion::from_axis_angle(&axis, 0.4));
            let p2 = Isometry3::from_parts(t.into(), UnitQuaternion::from_axis_angle(&axis, rng.random_range(0.0..3.0)));
            let parry = !matches!(query::closest_points(&p1, &m1, &p2, &m2, margin), Ok(query::ClosestPoints::Disjoint));
            // Distances within 1e-9 of the margin may go either way.
            let d = query::distance(&p1, &m1, &p2, &m2).unwrap();
            if (d - margin).abs() < 1e-9 {
                continue;
            }
            assert_eq!(meshes_within(&p1, &m1, &p2, &m2, margin), parry, "distance {d}");
            if parry { near += 1 } else { apart += 1 }
        }
        assert!(near > 100 && apart > 100, "near {near}, apart {apart}");
    }
}
