//! Capsule against triangle mesh, exactly and without GJK: the mesh's BVH gives the
//! triangles whose boxes meet the capsule's box, and each is tested by the closed-form
//! segment-triangle distance (Ericson, *Real-Time Collision Detection*, 5.1.5, 5.1.9, 5.3.6),
//! after two cheap exact rejections (the triangle's bounding ball, its plane).
//! Profiling the planner showed parry's generic GJK capsule-triangle test dominating; this
//! is several times faster and exact. The box given to the BVH is that of the part of the
//! segment within the capsule's radius of the mesh's bounding ball, where alone it can touch
//! a triangle: a holding fingertip's link reaches into the ball only at its tip, and its
//! whole box met dozens of triangles the exact tests then rejected (the tip test was 31% of
//! the sphere task's instructions).

use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::shape::TriMesh;

use super::segment::segment_segment_distance_squared;
use crate::math::{Point3, Real, Vector3};

/// A triangle mesh prepared for capsule tests: the mesh with a bounding sphere per triangle.
///
/// The BVH gives the triangles whose boxes meet the capsule's box, which for a slanted link
/// is much larger than the capsule; a segment-to-centre distance against each triangle's
/// bounding sphere discards most of them for a few flops before the exact test.
#[derive(Clone)]
pub struct CapsuleMeshTester {
    mesh: TriMesh,
    /// Per triangle: the centroid and the largest vertex distance from it.
    spheres: Vec<(Point3, Real)>,
    /// A ball holding every vertex (centre, radius), so the whole mesh.
    bound: (Point3, Real),
}

/// Slack (m) added to the bounding ball before a segment is clipped to it, far above the
/// rounding of the clip and far below any clearance: the clipped box can only be larger
/// than the exact one, so no triangle within reach is left out.
const CLIP_SLACK: Real = 1e-9;

impl CapsuleMeshTester {
    /// Prepares `mesh`.
    #[must_use]
    pub fn new(mesh: TriMesh) -> Self {
        let vertices = mesh.vertices();
        let spheres = mesh
            .indices()
            .iter()
            .map(|&[i, j, k]| {
                let tri = [vertices[i as usize], vertices[j as usize], vertices[k as usize]];
                let centre = Point3::from((tri[0].coords + tri[1].coords + tri[2].coords) / 3.0);
                let radius = tri.iter().map(|v| (v - centre).norm()).fold(0.0, Real::max);
                (centre, radius)
            })
            .collect();
        let bound = bounding_ball(vertices);
        CapsuleMeshTester { mesh, spheres, bound }
    }

    /// Whether the capsule (segment `a`-`b`, `radius`, in the mesh frame) comes within its
    /// radius of any triangle (surface contact; a capsule wholly inside is not detected).
    #[must_use]
    pub fn touches(&self, a: &Point3, b: &Point3, radius: Real) -> bool {
        // Only the part of the segment within `radius` of the bounding ball can touch; the
        // exact tests below still use the whole segment, so the answer is unchanged.
        let (centre, bound) = self.bound;
        let Some((s0, s1)) = clip_to_ball(a, b, &centre, bound + radius + CLIP_SLACK) else { return false };
        let (p, q) = (a + (b - a) * s0, a + (b - a) * s1);
        let r = Vector3::repeat(radius + CLIP_SLACK);
        let aabb = Aabb::new(p.inf(&q) - r, p.sup(&q) + r);
        let r2 = radius * radius;
        let vertices = self.mesh.vertices();
        let indices = self.mesh.indices();
        let touches = self.mesh.bvh().intersect_aabb(&aabb).any(|t| {
            let (centre, bound) = self.spheres[t as usize];
            let reach = bound + radius;
            if point_segment_distance_squared(&centre, a, b) > reach * reach {
                return false;
            }
            let [i, j, k] = indices[t as usize];
            let tri = [vertices[i as usize], vertices[j as usize], vertices[k as usize]];
            !segment_beyond_plane(a, b, &tri, radius) && segment_triangle_distance_squared(a, b, &tri) <= r2
        });
        touches
    }
}

/// The centre of the vertices' box and the largest vertex distance from it.
fn bounding_ball(vertices: &[Point3]) -> (Point3, Real) {
    let Some(first) = vertices.first() else { return (Point3::origin(), 0.0) };
    let (lo, hi) = vertices.iter().fold((*first, *first), |(lo, hi), v| (lo.inf(v), hi.sup(v)));
    let centre = nalgebra::center(&lo, &hi);
    (centre, vertices.iter().map(|v| (v - centre).norm()).fold(0.0, Real::max))
}

/// The parameter range `[s0, s1]` within [0, 1] of the points of segment `a`-`b` inside the
/// ball (`centre`, `radius`), or `None` when the segment misses it.
fn clip_to_ball(a: &Point3, b: &Point3, centre: &Point3, radius: Real) -> Option<(Real, Real)> {
    let (d, m) = (b - a, a - centre);
    let (qa, qb, qc) = (d.norm_squared(), m.dot(&d), m.norm_squared() - radius * radius);
    if qa <= 0.0 {
        return (qc <= 0.0).then_some((0.0, 0.0));
    }
    let disc = qb * qb - qa * qc;
    if disc < 0.0 {
        return None;
    }
    let root = disc.sqrt();
    let (s0, s1) = (((-qb - root) / qa).max(0.0), ((-qb + root) / qa).min(1.0));
    (s0 <= s1).then_some((s0, s1))
}

/// Squared distance from point `p` to segment `a`-`b`.
pub(crate) fn point_segment_distance_squared(p: &Point3, a: &Point3, b: &Point3) -> Real {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 { ((p - a).dot(&ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    (a + ab * t - p).norm_squared()
}

/// Whether both ends of segment `p`-`q` lie farther than `radius` from the triangle's plane,
/// on one side: an exact rejection much cheaper than the distance (a link beside a convex
/// patch of the surface lies beyond the planes of nearly all the triangles its box meets).
fn segment_beyond_plane(p: &Point3, q: &Point3, tri: &[Point3; 3], radius: Real) -> bool {
    let n = (tri[1] - tri[0]).cross(&(tri[2] - tri[0]));
    let (dp, dq) = (n.dot(&(p - tri[0])), n.dot(&(q - tri[0])));
    let limit = radius * n.norm();
    (dp > limit && dq > limit) || (dp < -limit && dq < -limit)
}

/// Squared distance between segment `p`-`q` and a triangle.
#[must_use]
pub fn segment_triangle_distance_squared(p: &Point3, q: &Point3, tri: &[Point3; 3]) -> Real {
    if segment_crosses_triangle(p, q, tri) {
        return 0.0;
    }
    let mut best = point_triangle_distance_squared(p, tri).min(point_triangle_distance_squared(q, tri));
    for e in 0..3 {
        best = best.min(segment_segment_distance_squared(p, q, &tri[e], &tri[(e + 1) % 3]));
    }
    best
}

/// Whether the segment passes through the triangle (Möller-Trumbore on the segment).
fn segment_crosses_triangle(p: &Point3, q: &Point3, tri: &[Point3; 3]) -> bool {
    let d = q - p;
    let e1 = tri[1] - tri[0];
    let e2 = tri[2] - tri[0];
    let h = d.cross(&e2);
    let det = e1.dot(&h);
    if det.abs() < 1e-300 {
        return false;
    }
    let inv = 1.0 / det;
    let s = p - tri[0];
    let u = inv * s.dot(&h);
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let qv = s.cross(&e1);
    let v = inv * d.dot(&qv);
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let t = inv * e2.dot(&qv);
    (0.0..=1.0).contains(&t)
}

/// Squared distance from a point to a triangle (Ericson 5.1.5, closest point by regions).
#[must_use]
pub fn point_triangle_distance_squared(p: &Point3, tri: &[Point3; 3]) -> Real {
    let [a, b, c] = tri;
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.norm_squared();
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return bp.norm_squared();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (p - (a + ab * v)).norm_squared();
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return cp.norm_squared();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (p - (a + ac * w)).norm_squared();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (p - (b + (c - b) * w)).norm_squared();
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (p - (a + ab * v + ac * w)).norm_squared()
}

#[cfg(test)]
mod tests {
    use super::*;
    use parry3d_f64::query::{self, PointQuery};
    use parry3d_f64::shape::{Capsule, Triangle};
    use rand::{Rng, SeedableRng};

    fn random_point(rng: &mut impl Rng) -> Point3 {
        Point3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0))
    }

    #[test]
    fn point_triangle_matches_parry() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..2000 {
            let tri = [random_point(&mut rng), random_point(&mut rng), random_point(&mut rng)];
            let p = random_point(&mut rng);
            let exact = Triangle::new(tri[0], tri[1], tri[2]).distance_to_local_point(&p, true);
            assert!((point_triangle_distance_squared(&p, &tri).sqrt() - exact).abs() < 1e-9);
        }
    }

    #[test]
    fn segment_triangle_matches_parry_capsule_distance() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(6);
        for _ in 0..2000 {
            let tri = [random_point(&mut rng), random_point(&mut rng), random_point(&mut rng)];
            let (p, q) = (random_point(&mut rng), random_point(&mut rng));
            let ours = segment_triangle_distance_squared(&p, &q, &tri).sqrt();
            let id = crate::math::Isometry3::identity();
            let theirs =
                query::distance(&id, &Capsule::new(p, q, 0.0), &id, &Triangle::new(tri[0], tri[1], tri[2])).unwrap();
            assert!((ours - theirs).abs() < 1e-7, "{ours} vs {theirs}");
        }
    }

    #[test]
    fn clipping_to_the_bounding_ball_keeps_every_triangle_within_reach() {
        // Long segments reaching into the ball from far away, tips grazing the surface:
        // the clipped query against every triangle, one by one.
        let mesh = crate::geometry::primitives::sphere(1.0, 1e-2).unwrap();
        let tri = crate::geometry::body_shape::parry_trimesh(&mesh).unwrap();
        let tester = CapsuleMeshTester::new(tri.clone());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
        let (mut hits, mut misses) = (0, 0);
        for _ in 0..3000 {
            let tip = (random_point(&mut rng) - Point3::origin()).normalize() * rng.random_range(0.95..1.3);
            let far = tip + (random_point(&mut rng) - Point3::origin()) * 3.0;
            let (a, b) = (Point3::from(far), Point3::from(tip));
            let r = rng.random_range(0.001..0.2);
            let brute = tri.triangles().any(|t| segment_triangle_distance_squared(&a, &b, &[t.a, t.b, t.c]) <= r * r);
            assert_eq!(tester.touches(&a, &b, r), brute, "a {a:?} b {b:?} r {r}");
            if brute {
                hits += 1
            } else {
                misses += 1
            }
        }
        assert!(hits > 300 && misses > 300, "{hits} hits, {misses} misses");
        assert_eq!(
            clip_to_ball(&Point3::new(-2.0, 0.0, 0.0), &Point3::new(2.0, 0.0, 0.0), &Point3::origin(), 1.0),
            Some((0.25, 0.75))
        );
        assert_eq!(
            clip_to_ball(&Point3::new(-2.0, 1.5, 0.0), &Point3::new(2.0, 1.5, 0.0), &Point3::origin(), 1.0),
            None
        );
        assert_eq!(
            clip_to_ball(&Point3::new(2.0, 0.0, 0.0), &Point3::new(3.0, 0.0, 0.0), &Point3::origin(), 1.0),
            None
        );
    }

    #[test]
    fn capsule_mesh_test_agrees_with_parry_intersection() {
        let mesh = crate::geometry::primitives::sphere(1.0, 1e-2).unwrap();
        let tri = crate::geometry::body_shape::parry_trimesh(&mesh).unwrap();
        let tester = CapsuleMeshTester::new(tri.clone());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let id = crate::math::Isometry3::identity();
        let (mut hits, mut misses) = (0, 0);
        for _ in 0..1000 {
            let a = random_point(&mut rng) * 1.6;
            let b = a + (random_point(&mut rng) - Point3::origin()) * 0.5;
            let r = rng.random_range(0.01..0.2);
            let ours = tester.touches(&a, &b, r);
            let theirs = query::intersection_test(&id, &Capsule::new(a, b, r), &id, &tri).unwrap();
            // A capsule wholly inside touches no triangle; parry's test is surface-based too.
            assert_eq!(ours, theirs, "a {a:?} b {b:?} r {r}");
            if ours {
                hits += 1
            } else {
                misses += 1
            }
        }
        assert!(hits > 100 && misses > 100, "{hits} hits, {misses} misses");
    }
}
