//! Star-shaped surfaces: the parametrization of thesis 3.3.
//!
//! A polyhedron is star-shaped about `o` when every segment from `o` to a point of its volume
//! stays inside; then each half-line from `o` meets the surface exactly once, so a direction
//! from `o` names a surface point and a surface point names a direction: a parametrization
//! of the surface by the unit sphere. The thesis relies on it to move contacts continuously
//! along GS_n paths.
//!
//! The planner's GS_n interpolation uses projection ([`Surface::project`]), which works on any
//! closed mesh (thesis conclusion: "contacts on any closed mesh"), and this star
//! parametrization ([`Surface::star_point`], [`Surface::star_direction`]) where the object is
//! star-shaped about its centre ([`Surface::is_star_shaped`]).

use super::{Surface, SurfacePoint};
use crate::math::{Point3, Real, UnitVector3, Vector3};

/// A triangle's plane must pass at least this far (times the characteristic length) beyond
/// the centre for the surface to count as star-shaped about it.
pub const STAR_TOLERANCE: Real = 1e-9;

impl Surface {
    /// Whether the surface is star-shaped about `centre`: every triangle's plane faces away
    /// from it, `(v0 - centre) . n > STAR_TOLERANCE * L` for a corner `v0` and the outward
    /// normal `n` of each triangle (`centre` strictly inside the kernel of the polyhedron).
    /// O(n).
    #[must_use]
    pub fn is_star_shaped(&self, centre: &Point3) -> bool {
        let margin = STAR_TOLERANCE * self.characteristic_length();
        (0..self.triangle_count() as u32).all(|t| {
            let [v0, _, _] = self.triangle_points(t);
            (v0 - centre).dot(&self.normal_at(t)) > margin
        })
    }

    /// The surface point in `direction` from `centre`: the first hit of the ray. On a surface
    /// star-shaped about `centre` it is the only one, so this is the parametrization of
    /// thesis 3.3. Returns `None` for a zero direction or a ray that misses.
    #[must_use]
    pub fn star_point(&self, centre: &Point3, direction: &Vector3) -> Option<SurfacePoint> {
        let dir = direction.try_normalize(0.0)?;
        self.first_hit(centre, &dir)
    }

    /// The parameter of a surface point: the unit direction from `centre` to it (the inverse
    /// of [`Surface::star_point`]). `None` when the point is the centre.
    #[must_use]
    pub fn star_direction(&self, centre: &Point3, point: &Point3) -> Option<UnitVector3> {
        UnitVector3::try_new(point - centre, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::primitives;
    use rand::{Rng, SeedableRng};

    fn surface(mesh: crate::Result<crate::geometry::TriangleMesh>) -> Surface {
        Surface::new(mesh.unwrap()).unwrap()
    }

    #[test]
    fn convex_shapes_are_star_shaped_and_the_torus_is_not() {
        for s in [
            surface(primitives::sphere(0.05, 5e-4)),
            surface(primitives::cuboid(&Vector3::new(0.01, 0.02, 0.03))),
            surface(primitives::cylinder(0.01, 0.05, 1e-4)),
            surface(primitives::capsule(0.01, 0.05, 1e-4)),
        ] {
            assert!(s.is_star_shaped(&s.centroid()));
            // A centre outside the object is never a star centre.
            assert!(!s.is_star_shaped(&(s.centroid() + Vector3::x() * 2.0 * s.characteristic_length())));
        }
        let t = surface(primitives::torus(0.05, 0.015, 5e-4));
        assert!(!t.is_star_shaped(&t.centroid()));
        assert!(!t.is_star_shaped(&Point3::new(0.05, 0.0, 0.0)));
    }

    #[test]
    fn star_points_follow_directions() {
        let (r, tol) = (0.05, 2e-4);
        let s = surface(primitives::sphere(r, tol));
        let mut g = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let o = s.centroid();
        for _ in 0..500 {
            let d = Vector3::new(g.random::<Real>() - 0.5, g.random::<Real>() - 0.5, g.random::<Real>() - 0.5);
            let p = s.star_point(&o, &d).unwrap();
            assert!((p.point.coords - d.normalize() * r).norm() <= tol * 1.01);
            let back = s.star_direction(&o, &p.point).unwrap();
            assert!((back.into_inner() - d.normalize()).norm() < 1e-12);
            assert!(s.distance_to_surface(&p.point) < 1e-12);
        }
        let b = surface(primitives::cuboid(&Vector3::new(0.01, 0.02, 0.03)));
        let p = b.star_point(&Point3::origin(), &Vector3::new(2.0, 0.0, 0.0)).unwrap();
        assert!((p.point - Point3::new(0.01, 0.0, 0.0)).norm() < 1e-15);
        assert_eq!(p.normal, Vector3::x());
        assert!(b.star_point(&Point3::origin(), &Vector3::zeros()).is_none());
        assert!(b.star_direction(&Point3::origin(), &Point3::origin()).is_none());
    }
}
