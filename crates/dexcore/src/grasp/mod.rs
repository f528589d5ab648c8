//! Grasp stability: friction cones, force closure and grasp quality (thesis 2.1.4,
//! eq. 2.5-2.7).
//!
//! - [`ContactModel`], [`Contact`], [`primitive_wrenches`]: the contact models of
//!   2.1.4.1 (point contact with Coulomb friction, soft finger with elliptic
//!   approximation) and their linearized cones (eq. 2.5); each contact becomes a few
//!   primitive wrenches `w_ij = (s_ij, r_i × s_ij / L)` (eq. 2.6), torques about the
//!   object centre `G` divided by a characteristic length `L` (the bounding-sphere
//!   radius). The linearizations are inscribed, hence conservative (see `cone.rs`).
//! - [`GraspAnalyzer::is_force_closure`]: the origin is strictly inside `H(W)`, the hull
//!   of all primitive wrenches (eq. 2.7), decided by a rank test and a small LP, without
//!   building the hull. [`GraspAnalyzer::all_sub_grasps_force_closure`]: every grasp with
//!   one finger lifted is force closure (the acceptance test of 3.2.2).
//! - [`GraspAnalyzer::epsilon_quality`]: the Ferrari-Canny quality, radius of the largest
//!   origin-centred ball inside `H(W)` (end of 2.1.4.2), computed on demand.
//!
//! Conventions: contacts are in the object frame with OUTWARD normals; fingers push
//! inward. Create one [`GraspAnalyzer`] per thread and reuse it: it keeps its buffers.
//!
//! ```
//! use dexcore::grasp::{Contact, ContactModel, GraspAnalyzer};
//! use dexcore::math::{Point3, Vector3};
//!
//! // Three fingers 120 degrees apart on the equator of a unit ball, mu = 0.5.
//! let contacts: Vec<Contact> = (0..3)
//!     .map(|k| {
//!         let a = std::f64::consts::TAU * k as f64 / 3.0;
//!         let n = Vector3::new(a.cos(), a.sin(), 0.0);
//!         Contact::new(Point3::from(n), n)
//!     })
//!     .collect();
//! let model = ContactModel::point_friction(0.5, 8, 1.0);
//! let mut analyzer = GraspAnalyzer::new();
//! assert!(analyzer.is_force_closure(&model, &Point3::origin(), &contacts));
//! assert!(analyzer.epsilon_quality(&model, &Point3::origin(), &contacts) > 0.0);
//! // Two of them cannot hold it.
//! assert!(!analyzer.is_force_closure(&model, &Point3::origin(), &contacts[..2]));
//! ```

mod cone;
mod force_closure;
mod hull;
mod quality;

pub use cone::{primitive_wrenches, Contact, ContactKind, ContactModel};
pub use force_closure::{
    max_pivots, wrenches_force_closure, GraspAnalyzer, DANTZIG_PIVOTS, FEASIBLE_TOL, PIVOT_TOL, RANK_REL_TOL,
    REDUCED_COST_TOL, ZERO_WRENCH_REL_TOL,
};
pub use hull::{AFFINE_REL_TOL, JOGGLE_REL, MAX_POINTS, PLANE_PIVOT_REL_TOL, TOLERANCE_LADDER};
pub use quality::wrenches_epsilon_quality;

/// Random grasps shared by the tests of the submodules.
#[cfg(test)]
pub(crate) mod test_support {
    use super::{Contact, ContactModel};
    use crate::math::{Point3, Real, Vector3};
    use rand::Rng;

    /// Ferrari-Canny epsilon of a grasp by the convex hull of its primitive wrenches alone
    /// (no LP): positive exactly when the grasp is force closure, an independent check of
    /// the LP test.
    pub fn hull_epsilon(model: &ContactModel, centre: &Point3, contacts: &[Contact]) -> Real {
        let mut wrenches = Vec::new();
        super::primitive_wrenches(model, centre, contacts, &mut wrenches).expect("valid contacts");
        super::hull::Hull::default().epsilon(&wrenches)
    }

    /// A contact on the unit sphere at direction `dir` (normal = position).
    pub fn sphere_contact(dir: Vector3) -> Contact {
        let n = dir.normalize();
        Contact::new(Point3::from(n), n)
    }

    /// Contacts on the unit sphere's equator at the given angles (degrees).
    pub fn equator(angles: &[Real]) -> Vec<Contact> {
        angles
            .iter()
            .map(|a| {
                let t = a.to_radians();
                sphere_contact(Vector3::new(t.cos(), t.sin(), 0.0))
            })
            .collect()
    }

    /// Four contacts at the vertices of a regular tetrahedron on the unit sphere.
    pub fn tetrahedron() -> Vec<Contact> {
        [[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]]
            .iter()
            .map(|v| sphere_contact(Vector3::new(v[0], v[1], v[2])))
            .collect()
    }

    /// A uniformly random unit vector.
    pub fn random_direction(rng: &mut impl Rng) -> Vector3 {
        loop {
            let v = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            let n = v.norm();
            if n > 0.1 && n <= 1.0 {
                return v / n;
            }
        }
    }

    /// `n` random contacts on a random ellipsoid (semi-axes in [0.5, 1.5]), with a random
    /// friction model (`soft`: soft fingers), torque reference slightly off-centre and
    /// torque scale the bounding radius about it.
    pub fn random_grasp(
        rng: &mut impl Rng,
        n: usize,
        soft: bool,
        cone_edges: usize,
    ) -> (ContactModel, Point3, Vec<Contact>) {
        let axes = Vector3::new(rng.random_range(0.5..1.5), rng.random_range(0.5..1.5), rng.random_range(0.5..1.5));
        let centre = Point3::from(random_direction(rng) * rng.random_range(0.0..0.1));
        let contacts = (0..n)
            .map(|_| {
                let u = random_direction(rng);
                let t = 1.0 / u.component_div(&axes).norm();
                let p = u * t;
                let normal = p.component_div(&axes.component_mul(&axes)).normalize();
                Contact::new(Point3::from(p), normal)
            })
            .collect();
        let radius = axes.max() + centre.coords.norm();
        let mu: Real = rng.random_range(0.1..1.0);
        let model = if soft {
            ContactModel::soft_finger(mu, rng.random_range(0.01..0.3), cone_edges, radius)
        } else {
            ContactModel::point_friction(mu, cone_edges, radius)
        };
        (model, centre, contacts)
    }
}
