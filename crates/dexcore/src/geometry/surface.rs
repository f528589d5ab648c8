//! The object surface the planner samples and queries (thesis 3.3 and 3.2.2).
//!
//! Thesis 3.3 samples a polyhedral surface by "picking triangles at random with a bias on their
//! area, then a point on their surface": [`Surface::sample`]. Thesis 3.2.2 samples each contact
//! on the part of the surface inside the finger's reachability sphere and facing the finger,
//! found through a bounding-volume hierarchy: [`Surface::sample_in_ball`]; and pairs fingers
//! with the antipodal heuristic, the second contact being where the inward normal ray leaves
//! the object: [`Surface::ray_exit`]. Projection ([`Surface::project`]) maps any point of the
//! object frame back onto the surface, which is how contacts are interpolated on any closed
//! mesh; star-shaped objects also have the thesis's ray parametrization (see
//! [`star`](super::star)).
//!
//! Everything is in the object frame and deterministic given the random generator. Triangle
//! ids are the indices of the [`TriangleMesh`] the surface was built from.

use std::path::Path;

use parry3d_f64::query::{PointQuery, PointQueryWithLocation, Ray, RayCast};
use parry3d_f64::shape::{FeatureId, TriMesh, TriMeshFlags};
use rand::Rng;
use serde::{Deserialize, Serialize};

use super::mesh::{load_mesh, scaled_normal, TriangleMesh};
use crate::math::{Point3, Real, Vector3};
use crate::{Error, Result};

/// Rays cast from the surface start this far inside (times the characteristic length), and
/// hits closer than that are skipped, so the ray does not hit the triangle it starts on.
pub const RAY_OFFSET: Real = 1e-9;
/// Most draws [`Surface::sample_in_ball`] makes among the candidate triangles before giving up.
pub const BALL_TRIES: usize = 32;

/// The triangles of a ball of the surface, with their running area sums: what
/// [`Surface::ball_region`] gathers and [`Surface::sample_region`] draws from.
#[derive(Clone, Debug, Default)]
pub struct BallRegion {
    centre: Point3,
    radius: Real,
    triangles: Vec<u32>,
    cumulative: Vec<Real>,
}
/// Balls at least this fraction of the characteristic length first try plain surface samples
/// (cheaper than the BVH query when the ball holds much of the surface; same distribution).
pub const LARGE_BALL_FRACTION: Real = 0.5;
/// How many plain samples a large ball tries before the BVH query.
pub const LARGE_BALL_TRIES: usize = 16;
/// Most near-zero hits a ray cast skips (edges met right at the start of the ray).
const MAX_RAY_SKIPS: usize = 8;
/// File name given in errors for surfaces built from generated meshes.
const GENERATED: &str = "<generated mesh>";

/// A point of the surface, with the outward unit normal of the triangle it lies on.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurfacePoint {
    /// Position in the object frame.
    pub point: Point3,
    /// Outward unit normal of `triangle`.
    pub normal: Vector3,
    /// Index of the triangle the point lies on.
    pub triangle: u32,
}

impl SurfacePoint {
    /// The point `distance` out from the surface along the normal: where the centre of a
    /// ball of that radius touching the surface here lies (a fingertip's centre).
    #[must_use]
    pub fn above(&self, distance: Real) -> Point3 {
        self.point + self.normal * distance
    }
}

/// A closed, outward-oriented triangle surface with the data the planner queries: a parry
/// [`TriMesh`] (its BVH answers ball, projection and ray queries), per-triangle areas, unit
/// normals and centres, the area CDF, the volume centroid and the bounding-sphere radius.
#[derive(Clone)]
pub struct Surface {
    shape: TriMesh,
    normals: Vec<Vector3>,
    centres: Vec<Point3>,
    areas: Vec<Real>,
    /// `cdf[t]` is the area of triangles `0..=t`.
    cdf: Vec<Real>,
    volume: Real,
    centroid: Point3,
    radius: Real,
}

impl Surface {
    /// Builds the surface of a mesh after [`TriangleMesh::validate`] (errors name
    /// `<generated mesh>`; see [`Surface::with_source`]). Duplicate vertices are welded.
    ///
    /// # Errors
    /// [`Error::Mesh`] if the mesh is not a valid closed outward surface.
    pub fn new(mesh: TriangleMesh) -> Result<Self> {
        Self::with_source(mesh, Path::new(GENERATED))
    }

    /// As [`Surface::new`], naming `file` in errors.
    ///
    /// # Errors
    /// [`Error::Mesh`] if the mesh is not a valid closed outward surface.
    pub fn with_source(mesh: TriangleMesh, file: &Path) -> Result<Self> {
        mesh.validate(file)?;
        let mesh = mesh.welded();
        let (volume, centroid) = volume_centroid(&mesh);
        let radius = mesh.vertices.iter().map(|v| (v - centroid).norm()).fold(0.0, Real::max);
        let n = mesh.triangles.len();
        let (mut normals, mut centres, mut areas, mut cdf) =
            (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
        let mut total = 0.0;
        for t in 0..n {
            let corners = mesh.triangle_points(t);
            let scaled = scaled_normal(&corners);
            let area = scaled.norm() / 2.0;
            normals.push(scaled / (2.0 * area));
            centres.push(Point3::from((corners[0].coords + corners[1].coords + corners[2].coords) / 3.0));
            areas.push(area);
            total += area;
            cdf.push(total);
        }
        let flags = TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES;
        let shape = TriMesh::with_flags(mesh.vertices, mesh.triangles, flags)
            .map_err(|e| Error::mesh(file, format!("cannot build the triangle mesh: {e}")))?;
        debug_assert_eq!(shape.num_triangles(), n, "parry must keep the triangle ids");
        Ok(Self { shape, normals, centres, areas, cdf, volume, centroid, radius })
    }

    /// Loads a mesh file ([`load_mesh`]) and builds its surface.
    ///
    /// # Errors
    /// As [`load_mesh`] and [`Surface::with_source`].
    pub fn load(path: &Path, scale: Real) -> Result<Self> {
        Self::with_source(load_mesh(path, scale)?, path)
    }

    /// The parry triangle mesh (for collision queries), in the object frame.
    #[must_use]
    pub fn shape(&self) -> &TriMesh {
        &self.shape
    }

    /// Number of triangles.
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.normals.len()
    }

    /// Total surface area.
    #[must_use]
    pub fn total_area(&self) -> Real {
        self.cdf.last().copied().unwrap_or(0.0)
    }

    /// Enclosed volume.
    #[must_use]
    pub fn volume(&self) -> Real {
        self.volume
    }

    /// Centroid of the enclosed volume (the object centre G of the wrenches, thesis 2.1.4.2).
    #[must_use]
    pub fn centroid(&self) -> Point3 {
        self.centroid
    }

    /// Radius of the smallest sphere about the centroid holding the surface: the length that
    /// makes torques and forces commensurable, and the scale of the tolerances.
    #[must_use]
    pub fn characteristic_length(&self) -> Real {
        self.radius
    }

    /// Outward unit normal of a triangle.
    ///
    /// # Panics
    /// If `triangle` is out of range.
    #[must_use]
    pub fn normal_at(&self, triangle: u32) -> Vector3 {
        self.normals[triangle as usize]
    }

    /// Area of a triangle.
    ///
    /// # Panics
    /// If `triangle` is out of range.
    #[must_use]
    pub fn triangle_area(&self, triangle: u32) -> Real {
        self.areas[triangle as usize]
    }

    /// The corners of a triangle.
    ///
    /// # Panics
    /// If `triangle` is out of range.
    #[must_use]
    pub fn triangle_points(&self, triangle: u32) -> [Point3; 3] {
        *self.shape.triangle(triangle).vertices()
    }

    /// A point uniformly distributed over the surface area (thesis 3.3): a triangle with
    /// probability proportional to its area (binary search in the area CDF), then a uniform
    /// point in it. O(log n).
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> SurfacePoint {
        let u = rng.random::<Real>() * self.total_area();
        let t = self.cdf.partition_point(|&c| c <= u).min(self.cdf.len() - 1);
        self.point_in_triangle(t as u32, rng)
    }

    /// A point uniformly distributed over the part of the surface inside the ball
    /// (`centre`, `radius`) and, when `facing` is `Some(f)`, on triangles facing `f`
    /// (`n . (f - triangle centre) > 0`): thesis 3.2.2's contact on the surface within the
    /// finger's reachability sphere, facing the finger.
    ///
    /// The triangles meeting the ball come from the BVH (kept in `scratch` to reuse its
    /// allocation); one is drawn by area and a uniform point in it is kept if it lies in the
    /// ball, up to [`BALL_TRIES`] draws. Large balls first try [`LARGE_BALL_TRIES`] plain
    /// samples, which yields the same distribution more cheaply.
    ///
    /// Returns `None` if no such point was found (none exists, or the region is a tiny part
    /// of the triangles meeting the ball), or if `radius` is not positive.
    pub fn sample_in_ball<R: Rng + ?Sized>(
        &self,
        centre: &Point3,
        radius: Real,
        facing: Option<&Point3>,
        rng: &mut R,
        scratch: &mut Vec<u32>,
    ) -> Option<SurfacePoint> {
        if radius.is_nan() || radius <= 0.0 || !crate::math::all_finite(centre.coords.as_slice()) {
            return None;
        }
        let inside = |p: &Point3| (p - centre).norm_squared() <= radius * radius;
        let faces = |t: u32| match facing {
            Some(f) => self.faces(t, f),
            None => true,
        };
        if let Some(s) = self.sample_in_large_ball(centre, radius, facing, rng) {
            return Some(s);
        }
        self.triangles_in_ball(centre, radius, faces, scratch);
        let total: Real = scratch.iter().map(|&t| self.areas[t as usize]).sum();
        if scratch.is_empty() || total <= 0.0 {
            return None;
        }
        (0..BALL_TRIES).find_map(|_| {
            let t = self.pick_among(scratch, rng.random::<Real>() * total);
            Some(self.point_in_triangle(t, rng)).filter(|s| inside(&s.point))
        })
    }

    /// The cheap first stage of [`Surface::sample_in_ball`]: for a ball of at least
    /// [`LARGE_BALL_FRACTION`] of the object's radius, up to [`LARGE_BALL_TRIES`] plain
    /// surface samples, kept if inside the ball and facing; `None` otherwise.
    pub fn sample_in_large_ball<R: Rng + ?Sized>(
        &self,
        centre: &Point3,
        radius: Real,
        facing: Option<&Point3>,
        rng: &mut R,
    ) -> Option<SurfacePoint> {
        if !self.is_large_ball(radius) {
            return None;
        }
        (0..LARGE_BALL_TRIES).map(|_| self.sample(rng)).find(|s| {
            facing.is_none_or(|f| self.faces(s.triangle, f)) && (s.point - centre).norm_squared() <= radius * radius
        })
    }

    /// Whether a ball of `radius` counts as large: at least [`LARGE_BALL_FRACTION`] of the
    /// object's radius, where plain samples find points in it cheaply.
    #[must_use]
    pub fn is_large_ball(&self, radius: Real) -> bool {
        radius >= LARGE_BALL_FRACTION * self.radius
    }

    /// Gathers into `region` the triangles [`Surface::sample_in_ball`] draws from, so that
    /// many points can be drawn from one ball with [`Surface::sample_region`] at the cost of
    /// one BVH traversal. An invalid ball (non-finite centre, radius not positive) gives an
    /// empty region.
    pub fn ball_region(&self, centre: &Point3, radius: Real, facing: Option<&Point3>, region: &mut BallRegion) {
        region.centre = *centre;
        region.radius = radius;
        region.triangles.clear();
        region.cumulative.clear();
        if radius.is_nan() || radius <= 0.0 || !crate::math::all_finite(centre.coords.as_slice()) {
            return;
        }
        let keep = |t: u32| facing.is_none_or(|f| self.faces(t, f));
        self.triangles_in_ball(centre, radius, keep, &mut region.triangles);
        let mut total = 0.0;
        for &t in &region.triangles {
            total += self.areas[t as usize];
            region.cumulative.push(total);
        }
    }

    /// A point uniformly distributed over the surface in `region`'s ball (the distribution of
    /// [`Surface::sample_in_ball`]); `None` after [`BALL_TRIES`] draws outside the ball or for
    /// an empty region.
    pub fn sample_region<R: Rng + ?Sized>(&self, region: &BallRegion, rng: &mut R) -> Option<SurfacePoint> {
        let total = *region.cumulative.last()?;
        if total <= 0.0 {
            return None;
        }
        let r2 = region.radius * region.radius;
        (0..BALL_TRIES).find_map(|_| {
            let u = rng.random::<Real>() * total;
            let k = region.cumulative.partition_point(|&c| c <= u).min(region.triangles.len() - 1);
            Some(self.point_in_triangle(region.triangles[k], rng))
                .filter(|s| (s.point - region.centre).norm_squared() <= r2)
        })
    }

    /// The closest point of the surface to `p` (inside or outside), with its triangle.
    #[must_use]
    pub fn project(&self, p: &Point3) -> SurfacePoint {
        let (proj, (t, _)) = self.shape.project_local_point_and_get_location(p, false);
        SurfacePoint { point: proj.point, normal: self.normal_at(t), triangle: t }
    }

    /// Distance from `p` to the surface (unsigned).
    #[must_use]
    pub fn distance_to_surface(&self, p: &Point3) -> Real {
        (self.project(p).point - p).norm()
    }

    /// Distance from `p` to the surface, negative inside the object.
    #[must_use]
    pub fn signed_distance(&self, p: &Point3) -> Real {
        let (proj, _) = self.shape.project_local_point_and_get_location(p, false);
        let d = (proj.point - p).norm();
        if proj.is_inside {
            -d
        } else {
            d
        }
    }

    /// Whether `p` is inside the object (or on its surface); uses parry's pseudo-normals.
    #[must_use]
    pub fn contains(&self, p: &Point3) -> bool {
        self.shape.contains_local_point(p)
    }

    /// The antipodal heuristic of thesis 3.2.2: where the ray from `from` along the inward
    /// normal leaves the object, with that triangle's normal. The ray starts
    /// [`RAY_OFFSET`] inside and treats the mesh as hollow (first hit of the ray with it).
    ///
    /// Returns `None` if the ray meets nothing (a numerical leak of the mesh).
    #[must_use]
    pub fn ray_exit(&self, from: &SurfacePoint) -> Option<SurfacePoint> {
        let dir = -from.normal.try_normalize(0.0)?;
        let start = from.point + dir * (RAY_OFFSET * self.radius);
        self.first_hit(&start, &dir)
    }

    /// The first point where the ray from `origin` along the unit `dir` meets the surface,
    /// skipping hits within [`RAY_OFFSET`] of the origin (an edge met right at the start).
    pub(super) fn first_hit(&self, origin: &Point3, dir: &Vector3) -> Option<SurfacePoint> {
        let eps = RAY_OFFSET * self.radius;
        let mut origin = *origin;
        for _ in 0..MAX_RAY_SKIPS {
            let ray = Ray::new(origin, *dir);
            let hit = self.shape.cast_local_ray_and_get_normal(&ray, Real::MAX, false)?;
            let point = ray.point_at(hit.time_of_impact);
            if hit.time_of_impact > eps {
                let triangle = match hit.feature {
                    // Back-face hits are numbered after the front faces.
                    FeatureId::Face(id) => id % self.triangle_count() as u32,
                    _ => self.project(&point).triangle,
                };
                return Some(SurfacePoint { point, normal: self.normal_at(triangle), triangle });
            }
            origin = point + dir * eps;
        }
        None
    }

    /// Whether triangle `t` faces the point `f`.
    fn faces(&self, t: u32, f: &Point3) -> bool {
        self.normals[t as usize].dot(&(f - self.centres[t as usize])) > 0.0
    }

    /// Fills `out` with the triangles whose bounding box meets the ball and that pass `keep`.
    fn triangles_in_ball(&self, centre: &Point3, radius: Real, keep: impl Fn(u32) -> bool, out: &mut Vec<u32>) {
        out.clear();
        let r2 = radius * radius;
        let boxes = self.shape.bvh().leaves(|node| aabb_ball_distance2(&node.mins(), &node.maxs(), centre) <= r2);
        // Leaf boxes only: an exact triangle-ball test costs more than the draws it saves.
        out.extend(boxes.filter(|&t| keep(t)));
    }

    /// The triangle of `among` where the running area sum passes `u` (linear: `among` is the
    /// small candidate set of a ball).
    fn pick_among(&self, among: &[u32], mut u: Real) -> u32 {
        for &t in among {
            u -= self.areas[t as usize];
            if u < 0.0 {
                return t;
            }
        }
        among[among.len() - 1]
    }

    /// A uniform point in triangle `t` (square-root trick: `sqrt(r1)` spreads the barycentric
    /// weight so that area, not the parameter square, is uniform).
    fn point_in_triangle<R: Rng + ?Sized>(&self, t: u32, rng: &mut R) -> SurfacePoint {
        let [a, b, c] = self.triangle_points(t);
        let s = rng.random::<Real>().sqrt();
        let v = rng.random::<Real>();
        let point = a + (b - a) * (s * (1.0 - v)) + (c - a) * (s * v);
        SurfacePoint { point, normal: self.normals[t as usize], triangle: t }
    }
}

impl std::fmt::Debug for Surface {
    /// A summary: the triangle data would flood any message it appears in.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Surface")
            .field("triangles", &self.triangle_count())
            .field("area", &self.total_area())
            .field("volume", &self.volume)
            .field("centroid", &self.centroid.coords.as_slice())
            .field("characteristic_length", &self.radius)
            .finish()
    }
}

/// Squared distance from `p` to the box `[mins, maxs]` (0 inside).
fn aabb_ball_distance2(mins: &Point3, maxs: &Point3, p: &Point3) -> Real {
    (0..3).map(|k| (mins[k] - p[k]).max(p[k] - maxs[k]).max(0.0).powi(2)).sum()
}

/// Volume and volume centroid of a closed outward mesh, from the tetrahedra joining each
/// triangle to the bounding-box centre.
fn volume_centroid(mesh: &TriangleMesh) -> (Real, Point3) {
    let (mins, maxs) = mesh.bounding_box();
    let o = nalgebra::center(&mins, &maxs);
    let (mut volume, mut moment) = (0.0, Vector3::zeros());
    for t in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.triangle_points(t).map(|p| p - o);
        let v = a.dot(&b.cross(&c)) / 6.0;
        volume += v;
        moment += (a + b + c) * (v / 4.0);
    }
    (volume, o + moment / volume)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::primitives;
    use crate::math::{Isometry3, Translation3};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use std::f64::consts::PI;

    const H: [Real; 3] = [0.01, 0.02, 0.03];

    /// Half extents of the stretched box: the x-stretched [`H`] box, whose x-face cells are
    /// a third of the others.
    const S: [Real; 3] = [0.03, 0.02, 0.03];

    fn stretched_box() -> Surface {
        let mut m = primitives::cuboid(&Vector3::from(H)).unwrap();
        m.vertices.iter_mut().for_each(|v| v.x *= 3.0);
        Surface::new(m).unwrap()
    }

    fn boxed() -> Surface {
        Surface::new(primitives::cuboid(&Vector3::from(H)).unwrap()).unwrap()
    }

    fn ball(r: Real, tol: Real) -> Surface {
        Surface::new(primitives::sphere(r, tol).unwrap()).unwrap()
    }

    fn rng(seed: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(seed)
    }

    /// Index 0..6 of the box face a normal belongs to: +x, -x, +y, -y, +z, -z.
    fn face_of(n: &Vector3) -> usize {
        let k = n.iamax();
        2 * k + usize::from(n[k] < 0.0)
    }

    fn on_triangle(s: &Surface, p: &SurfacePoint) -> bool {
        let [a, b, c] = s.triangle_points(p.triangle);
        let tri = parry3d_f64::shape::Triangle::new(a, b, c);
        tri.distance_to_local_point(&p.point, true) < 1e-12
    }

    #[test]
    fn properties_of_a_box() {
        let pose = Isometry3::from_parts(Translation3::new(0.1, -0.2, 0.3), Default::default());
        let s = Surface::new(primitives::cuboid(&Vector3::from(H)).unwrap().transformed(&pose)).unwrap();
        assert!((s.centroid() - Point3::new(0.1, -0.2, 0.3)).norm() < 1e-15);
        assert!((s.characteristic_length() - Vector3::from(H).norm()).abs() < 1e-15);
        assert!((s.total_area() - 8.0 * (H[0] * H[1] + H[1] * H[2] + H[0] * H[2])).abs() < 1e-15);
        assert!((s.volume() - 8.0 * H[0] * H[1] * H[2]).abs() < 1e-18);
        assert_eq!(s.triangle_count(), s.shape().num_triangles());
    }

    #[test]
    fn surfaces_can_be_shared_between_threads() {
        fn shareable<T: Send + Sync>(_: &T) {}
        let s = boxed();
        shareable(&s);
        assert!(format!("{s:?}").starts_with("Surface { triangles: 2816, area:"), "{s:?}");
    }

    #[test]
    fn invalid_meshes_are_rejected() {
        let mut m = primitives::cuboid(&Vector3::from(H)).unwrap();
        m.triangles.pop();
        let e = Surface::new(m).unwrap_err().to_string();
        assert!(e.starts_with("<generated mesh>: mesh: mesh is open"), "{e}");
    }

    #[test]
    fn samples_lie_on_the_mesh_and_repeat_with_the_seed() {
        let s = ball(0.05, 5e-4);
        let mut g = rng(1);
        for _ in 0..20_000 {
            let p = s.sample(&mut g);
            assert!(on_triangle(&s, &p));
            assert!(s.distance_to_surface(&p.point) < 1e-9);
            assert_eq!(p.normal, s.normal_at(p.triangle));
        }
        let a: Vec<_> = (0..10).map(|_| s.sample(&mut rng(7))).collect();
        assert!(a.windows(2).all(|w| w[0] == w[1]));
    }

    #[test]
    fn sampling_is_area_uniform() {
        // On the stretched box, triangles of the x faces are 3 times smaller than the others:
        // face counts follow areas (2 : 3 : 2 per pair), not triangle counts.
        let s = stretched_box();
        let mut counts = [0usize; 6];
        let n = 300_000;
        let mut g = rng(2);
        for _ in 0..n {
            counts[face_of(&s.sample(&mut g).normal)] += 1;
        }
        let area = [S[1] * S[2], S[0] * S[2], S[0] * S[1]].map(|a| 4.0 * a);
        let mut chi2 = 0.0;
        for (f, &c) in counts.iter().enumerate() {
            let expected = n as Real * area[f / 2] / s.total_area();
            assert!((c as Real / expected - 1.0).abs() < 0.02, "face {f}: {c} vs {expected}");
            chi2 += (c as Real - expected).powi(2) / expected;
        }
        // 5 degrees of freedom: P(chi2 > 20.5) = 0.001.
        assert!(chi2 < 20.5, "chi2 = {chi2}");
    }

    #[test]
    fn sampling_is_uniform_inside_triangles() {
        // The corner sub-triangles (barycentric weight > 1/2) hold a quarter of the area each.
        let s = ball(0.05, 5e-4);
        let mut g = rng(12);
        let mut near = [0usize; 3];
        let n = 200_000;
        for _ in 0..n {
            let p = s.sample(&mut g);
            let [a, b, c] = s.triangle_points(p.triangle);
            let (e1, e2, d) = (b - a, c - a, p.point - a);
            let (g11, g12, g22) = (e1.dot(&e1), e1.dot(&e2), e2.dot(&e2));
            let det = g11 * g22 - g12 * g12;
            let u = (g22 * e1.dot(&d) - g12 * e2.dot(&d)) / det;
            let v = (g11 * e2.dot(&d) - g12 * e1.dot(&d)) / det;
            for (k, w) in [1.0 - u - v, u, v].into_iter().enumerate() {
                assert!(w > -1e-9, "outside the triangle: {w}");
                near[k] += usize::from(w > 0.5);
            }
        }
        assert!(near.iter().all(|&k| (k as Real / n as Real - 0.25).abs() < 0.005), "{near:?}");
    }

    #[test]
    fn samples_in_ball_are_inside_and_facing() {
        let mut scratch = Vec::new();
        let mut g = rng(3);
        for s in [ball(0.05, 5e-4), boxed(), Surface::new(primitives::torus(0.05, 0.015, 5e-4).unwrap()).unwrap()] {
            let l = s.characteristic_length();
            let mut found = 0;
            for k in 0..4000 {
                let centre =
                    s.centroid() + Vector3::new(g.random(), g.random(), g.random()).map(|x: Real| (x - 0.5) * 3.0 * l);
                let radius = l * (0.05 + 1.2 * g.random::<Real>());
                let finger = centre + Vector3::new(g.random(), g.random(), g.random()).map(|x: Real| (x - 0.5) * l);
                let facing = (k % 2 == 0).then_some(&finger);
                if let Some(p) = s.sample_in_ball(&centre, radius, facing, &mut g, &mut scratch) {
                    found += 1;
                    assert!((p.point - centre).norm() <= radius * (1.0 + 1e-12));
                    assert!(on_triangle(&s, &p));
                    if let Some(f) = facing {
                        let [a, b, c] = s.triangle_points(p.triangle);
                        let mid = Point3::from((a.coords + b.coords + c.coords) / 3.0);
                        assert!(p.normal.dot(&(f - mid)) > 0.0);
                    }
                }
            }
            assert!(found > 1000, "only {found} balls gave a point");
        }
        let s = boxed();
        assert!(s.sample_in_ball(&Point3::new(1.0, 1.0, 1.0), 0.1, None, &mut g, &mut scratch).is_none());
        assert!(s.sample_in_ball(&Point3::origin(), 0.0, None, &mut g, &mut scratch).is_none());
    }

    #[test]
    fn samples_in_ball_are_uniform() {
        // A ball on a box corner meets three faces in equal quarter discs; facing a point far
        // along the diagonal keeps all three. Triangle sizes differ between the faces of the
        // stretched box, so this checks the area weighting. Small ball: BVH path; large: plain
        // samples first.
        let s = stretched_box();
        let corner = Point3::from(Vector3::from(S));
        let far = corner * 100.0;
        let mut g = rng(4);
        let mut scratch = Vec::new();
        for (radius, large) in [(0.01, false), (0.03, true)] {
            assert_eq!(radius >= LARGE_BALL_FRACTION * s.characteristic_length(), large);
            let mut counts = [0usize; 6];
            let n = 60_000;
            for _ in 0..n {
                let p = s.sample_in_ball(&corner, radius, Some(&far), &mut g, &mut scratch).unwrap();
                counts[face_of(&p.normal)] += 1;
            }
            for f in [0, 2, 4] {
                assert!((counts[f] as Real / n as Real - 1.0 / 3.0).abs() < 0.01, "{radius}: {counts:?}");
            }
        }
        let s = boxed();
        // A ball holding the whole box, facing +z from afar: only the top face, uniformly.
        let mut quadrants = [0usize; 4];
        for _ in 0..40_000 {
            let p =
                s.sample_in_ball(&s.centroid(), 1.0, Some(&Point3::new(0.0, 0.0, 10.0)), &mut g, &mut scratch).unwrap();
            assert_eq!(face_of(&p.normal), 4);
            quadrants[usize::from(p.point.x > 0.0) + 2 * usize::from(p.point.y > 0.0)] += 1;
        }
        assert!(quadrants.iter().all(|&q| (q as Real / 40_000.0 - 0.25).abs() < 0.01), "{quadrants:?}");
    }

    #[test]
    fn ray_exit_is_antipodal_on_a_sphere() {
        let (r, tol) = (0.05, 2e-4);
        let s = ball(r, tol);
        let mut g = rng(5);
        for _ in 0..2000 {
            let p = s.sample(&mut g);
            let q = s.ray_exit(&p).unwrap();
            // Where the same ray leaves the exact sphere: p - 2 (p . n) n when |p| = r.
            let (o, d) = (p.point.coords, -p.normal);
            let b = o.dot(&d);
            let t = -b + (b * b - (o.norm_squared() - r * r)).sqrt();
            let exact = o + d * t;
            assert!((q.point.coords - exact).norm() < 4.0 * tol, "{} vs {exact}", q.point);
            assert!(q.normal.dot(&p.normal) < -0.98);
            assert!(on_triangle(&s, &q));
        }
    }

    #[test]
    fn ray_exit_crosses_a_box() {
        let s = boxed();
        let mut g = rng(6);
        for _ in 0..2000 {
            let p = s.sample(&mut g);
            let q = s.ray_exit(&p).unwrap();
            assert!((q.normal + p.normal).norm() < 1e-12, "{} -> {}", p.normal, q.normal);
            let expected = p.point - p.normal * 2.0 * p.point.coords.dot(&p.normal);
            assert!((q.point - expected).norm() < 1e-12);
        }
        // Starting on an edge (as a projection may), the ray still crosses to the far side.
        let edge = SurfacePoint { point: Point3::new(H[0], 0.0, H[2]), normal: Vector3::z(), triangle: 0 };
        let q = s.ray_exit(&edge).unwrap();
        assert!((q.point.z + H[2]).abs() < 1e-12, "{}", q.point);
    }

    #[test]
    fn project_returns_the_closest_point() {
        let s = Surface::new(primitives::torus(0.05, 0.015, 5e-4).unwrap()).unwrap();
        let mut g = rng(8);
        for _ in 0..300 {
            let p = Point3::from(Vector3::new(g.random(), g.random(), g.random()).map(|x: Real| (x - 0.5) * 0.16));
            let q = s.project(&p);
            let brute = (0..s.triangle_count() as u32)
                .map(|t| {
                    let [a, b, c] = s.triangle_points(t);
                    parry3d_f64::shape::Triangle::new(a, b, c).distance_to_local_point(&p, true)
                })
                .fold(Real::INFINITY, Real::min);
            assert!(((q.point - p).norm() - brute).abs() < 1e-12);
            assert!(on_triangle(&s, &q));
            // The sign of the distance agrees with the exact torus.
            let exact = nalgebra::Vector2::new(p.coords.xy().norm() - 0.05, p.z).norm() - 0.015;
            if exact.abs() > 1e-3 {
                assert_eq!(s.contains(&p), exact < 0.0);
                assert_eq!(s.signed_distance(&p) < 0.0, exact < 0.0);
            }
        }
        let b = boxed();
        assert!(b.contains(&Point3::new(0.005, 0.01, 0.0)));
        assert!(!b.contains(&Point3::new(0.02, 0.0, 0.0)));
        assert!((b.signed_distance(&Point3::origin()) + H[0]).abs() < 1e-15);
        assert!((b.distance_to_surface(&Point3::new(0.0, 0.0, 0.05)) - 0.02).abs() < 1e-15);
        let top = b.project(&Point3::new(0.001, 0.002, 0.1));
        assert_eq!(top.normal, Vector3::z());
        assert!((top.point - Point3::new(0.001, 0.002, H[2])).norm() < 1e-15);
    }

    #[test]
    fn sphere_volume_and_centroid() {
        let s = ball(0.05, 2e-4);
        assert!(s.centroid().coords.norm() < 1e-12);
        assert!((s.volume() / (4.0 / 3.0 * PI * 0.05f64.powi(3)) - 1.0).abs() < 0.02);
        assert!((s.characteristic_length() - 0.05).abs() < 1e-12);
    }

    /// Timing of the sampling and query calls on a ~2000-triangle mesh (run with
    /// `cargo test --release -p dexcore geometry -- --ignored --nocapture`).
    #[test]
    #[ignore = "timing, not a check"]
    fn timing() {
        use std::time::Instant;
        let s = ball(1.0, 2.5e-3);
        println!("sphere: {} triangles", s.triangle_count());
        let mut g = rng(9);
        let mut scratch = Vec::new();
        let n = 1_000_000;
        let time = |name: &str, n: usize, f: &mut dyn FnMut() -> Real| {
            let t0 = Instant::now();
            let mut acc = 0.0;
            for _ in 0..n {
                acc += f();
            }
            let us = t0.elapsed().as_secs_f64() * 1e6 / n as Real;
            println!("{name}: {us:.3} us/call (mean result {:.3})", acc / n as Real);
        };
        let points: Vec<_> = (0..1024).map(|_| s.sample(&mut g)).collect();
        time("sample", n, &mut || s.sample(&mut g).point.x);
        let mut k = 0;
        for (name, radius) in
            [("sample_in_ball r=0.3L", 0.3), ("sample_in_ball r=0.6L", 0.6), ("sample_in_ball r=1.5L", 1.5)]
        {
            let mut g2 = rng(10);
            time(name, n / 4, &mut || {
                k = (k + 1) % points.len();
                let c = points[k].point + points[k].normal * 0.2;
                let f = c + points[k].normal;
                // Mean result: the fraction of calls that found a point.
                s.sample_in_ball(&c, radius, Some(&f), &mut g2, &mut scratch).map_or(0.0, |_| 1.0)
            });
        }
        time("project", n / 4, &mut || {
            k = (k + 1) % points.len();
            s.project(&(points[k].point * 1.1)).point.x
        });
        time("ray_exit", n / 4, &mut || {
            k = (k + 1) % points.len();
            s.ray_exit(&points[k]).map_or(0.0, |p| p.point.x)
        });
        time("contains", n / 4, &mut || {
            k = (k + 1) % points.len();
            Real::from(u8::from(s.contains(&(points[k].point * 0.99))))
        });
    }
}
