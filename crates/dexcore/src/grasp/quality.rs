//! The Ferrari-Canny quality `ε`: radius of the largest ball centred at the origin inside
//! `H(W)` (thesis, end of 2.1.4.2; Ferrari and Canny 1992), 0 when not force closure.
//!
//! It is the distance from the origin to the nearest facet plane of `H(W)`, computed
//! exactly (to `1e-13` times the largest wrench norm, see
//! [`TOLERANCE_LADDER`](super::TOLERANCE_LADDER)) by the partial hull expansion of the `hull`
//! module. With torques divided
//! by the object radius and unit edge forces, `ε` is the magnitude of the smallest
//! disturbance wrench, in every direction, that unit-bounded contact forces can resist.
//! It is meant for ranking and reporting, on demand: the boolean tests are much cheaper.

use super::cone::{Contact, ContactModel};
use super::force_closure::GraspAnalyzer;
use crate::math::{Point3, Real, Wrench};

impl GraspAnalyzer {
    /// Epsilon quality of the grasp (0 when it is not force closure or the input is
    /// invalid); torques about `centre`.
    pub fn epsilon_quality(&mut self, model: &ContactModel, centre: &Point3, contacts: &[Contact]) -> Real {
        if contacts.len() < model.min_contacts() || !self.build(model, centre, contacts) {
            return 0.0;
        }
        if !self.span.test(&[&self.wrenches]) {
            return 0.0;
        }
        self.hull.epsilon(&self.wrenches)
    }

    /// [`wrenches_epsilon_quality`] with this analyzer's buffers.
    pub fn wrenches_epsilon_quality(&mut self, wrenches: &[Wrench]) -> Real {
        if !self.span.test(&[wrenches]) {
            return 0.0;
        }
        self.hull.epsilon(wrenches)
    }
}

/// Epsilon quality of raw wrenches: radius of the largest origin-centred ball inside
/// their convex hull, 0 when the origin is not strictly inside (as decided by
/// [`wrenches_force_closure`](super::wrenches_force_closure)). Allocates its scratch.
#[must_use]
pub fn wrenches_epsilon_quality(wrenches: &[Wrench]) -> Real {
    GraspAnalyzer::new().wrenches_epsilon_quality(wrenches)
}

/// Epsilon on raw wrenches without the LP gate (tests compare both paths).
#[cfg(test)]
fn hull_only_epsilon(wrenches: &[Wrench]) -> Real {
    super::hull::Hull::default().epsilon(wrenches)
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{random_grasp, sphere_contact, tetrahedron};
    use super::super::{primitive_wrenches, wrenches_force_closure, JOGGLE_REL, TOLERANCE_LADDER};
    use super::*;
    use crate::math::{orthonormal_basis, Vector3};
    use nalgebra::{SMatrix, Vector6};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::time::Instant;

    /// Independent computation: enumerate every 6-subset, keep the hyperplanes through it
    /// that support the whole set, and return the smallest signed offset of the origin
    /// (`> 0`: strictly inside, the value is ε; `<= 0`: not inside). `None` when no
    /// supporting hyperplane exists (flat set).
    fn brute_force_epsilon(w: &[Wrench]) -> Option<Real> {
        let scale = w.iter().map(|v| v.norm()).fold(0.0, Real::max);
        let tol = 1e-12 * scale;
        let m = w.len();
        let mut best: Option<Real> = None;
        let mut idx = [0, 1, 2, 3, 4, 5];
        loop {
            if let Some(c) = supporting_offset(w, &idx, tol) {
                best = Some(best.map_or(c, |b: Real| b.min(c)));
            }
            // Next combination in lexicographic order.
            let Some(i) = (0..6).rev().find(|&i| idx[i] < m - 6 + i) else {
                break;
            };
            idx[i] += 1;
            for j in i + 1..6 {
                idx[j] = idx[j - 1] + 1;
            }
        }
        best
    }

    /// Offset (origin side positive) of the hyperplane through `w[idx]` if it supports
    /// all of `w`; the normal comes from 5x5 cofactors.
    fn supporting_offset(w: &[Wrench], idx: &[usize; 6], tol: Real) -> Option<Real> {
        let rows: Vec<Wrench> = idx[1..].iter().map(|&i| w[i] - w[idx[0]]).collect();
        let a = SMatrix::<Real, 5, 6>::from_fn(|r, c| rows[r][c]);
        let mut normal = Vector6::<Real>::zeros();
        for j in 0..6 {
            let minor = SMatrix::<Real, 5, 5>::from_fn(|r, c| a[(r, if c < j { c } else { c + 1 })]);
            normal[j] = if j % 2 == 0 { 1.0 } else { -1.0 } * minor.determinant();
        }
        let volume: Real = rows.iter().map(|r| r.norm()).product();
        if normal.norm() <= 1e-10 * volume {
            return None;
        }
        let normal = normal.normalize();
        let c = normal.dot(&w[idx[0]]);
        let heights = w.iter().map(|v| normal.dot(v) - c);
        let (lo, hi) = heights.fold((Real::INFINITY, Real::NEG_INFINITY), |(l, h), x| (l.min(x), h.max(x)));
        if hi <= tol {
            Some(c)
        } else if lo >= -tol {
            Some(-c)
        } else {
            None
        }
    }

    #[test]
    fn brute_force_agrees_on_random_grasps() {
        let mut rng = ChaCha8Rng::seed_from_u64(2007);
        let mut an = GraspAnalyzer::new();
        let mut wrenches = Vec::new();
        let (mut fc, mut not_fc, mut ambiguous, mut ambiguous_lp_true, mut joggled) = (0, 0, 0, 0, 0);
        let mut worst: Real = 0.0;
        for i in 0..1200 {
            // Point contacts: 3 or 4 fingers; soft fingers: 2 or 3; 4 cone edges.
            let soft = i % 4 == 3;
            let n = if soft { 2 + i % 2 } else { 3 + i % 2 };
            let (model, centre, contacts) = random_grasp(&mut rng, n, soft, 4);
            primitive_wrenches(&model, &centre, &contacts, &mut wrenches).unwrap();
            let bf = brute_force_epsilon(&wrenches).unwrap_or(0.0);
            let lp = an.is_force_closure(&model, &centre, &contacts);
            assert_eq!(lp, wrenches_force_closure(&wrenches));
            if bf.abs() < 1e-9 {
                // Typically exactly 0: the third contact's cone lies on one side of the
                // plane through it and the other two contacts (origin on the boundary).
                ambiguous += 1;
                ambiguous_lp_true += usize::from(lp);
                continue;
            }
            assert_eq!(lp, bf > 0.0, "grasp {i}: LP {lp}, brute force ε {bf}");
            let eps = an.epsilon_quality(&model, &centre, &contacts);
            joggled += usize::from(an.hull.stats.attempts > 1);
            if bf > 0.0 {
                fc += 1;
                let rel = (eps - bf).abs() / bf;
                worst = worst.max(rel);
                assert!(rel <= 1e-9, "grasp {i}: hull ε {eps}, brute force {bf}");
                assert!((hull_only_epsilon(&wrenches) - eps).abs() <= 1e-12 * bf);
            } else {
                not_fc += 1;
                assert_eq!(eps, 0.0);
                assert_eq!(hull_only_epsilon(&wrenches), 0.0, "grasp {i}");
            }
        }
        println!(
            "FC {fc}, not FC {not_fc}, ambiguous {ambiguous} (LP true on {ambiguous_lp_true}), \
             joggled {joggled}, worst relative ε error {worst:e}"
        );
        assert!(fc > 100 && not_fc > 100, "FC {fc}, not FC {not_fc}");
        assert!(ambiguous < 30, "{ambiguous} ambiguous grasps");
    }

    #[test]
    fn brute_force_agrees_with_eight_edge_cones() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let mut an = GraspAnalyzer::new();
        let mut wrenches = Vec::new();
        let mut fc = 0;
        for i in 0..12 {
            let (mut model, centre, contacts) = random_grasp(&mut rng, 3, false, 8);
            model.mu += 0.4;
            primitive_wrenches(&model, &centre, &contacts, &mut wrenches).unwrap();
            let bf = brute_force_epsilon(&wrenches).unwrap_or(0.0);
            if bf.abs() < 1e-9 {
                continue;
            }
            assert_eq!(an.is_force_closure(&model, &centre, &contacts), bf > 0.0, "grasp {i}");
            let eps = an.epsilon_quality(&model, &centre, &contacts);
            assert!((eps - bf.max(0.0)).abs() <= 1e-9 * bf.abs(), "grasp {i}: {eps} vs {bf}");
            fc += usize::from(bf > 0.0);
        }
        assert!(fc >= 3, "{fc} force-closure grasps");
    }

    #[test]
    fn symmetric_grasps_match_brute_force() {
        let mut an = GraspAnalyzer::new();
        let c = Point3::origin();
        let equator: Vec<Contact> = (0..3)
            .map(|k| {
                let t = (120.0 * k as Real).to_radians();
                sphere_contact(Vector3::new(t.cos(), t.sin(), 0.0))
            })
            .collect();
        let tetra: Vec<Contact> = tetrahedron();
        let antipodal =
            &equator[..1].iter().chain(&[sphere_contact(Vector3::new(-1.0, 0.0, 0.0))]).copied().collect::<Vec<_>>();
        let cases: Vec<(ContactModel, &[Contact])> = vec![
            (ContactModel::point_friction(0.8, 4, 1.0), &equator),
            (ContactModel::point_friction(0.05, 4, 1.0), &equator),
            (ContactModel::point_friction(0.8, 4, 1.0), &tetra),
            (ContactModel::point_friction(0.3, 4, 1.0), &tetra[..3]),
            (ContactModel::point_friction(0.8, 4, 1.0), &tetra[..3]),
            (ContactModel::soft_finger(0.5, 0.05, 4, 1.0), antipodal),
            (ContactModel::soft_finger(0.5, 0.05, 4, 1.0), &equator),
            // 8-edge cones: 24 wrenches, more coplanar points.
            (ContactModel::point_friction(0.8, 8, 1.0), &equator),
            (ContactModel::point_friction(0.8, 8, 1.0), &tetra[..3]),
        ];
        let mut w = Vec::new();
        for (k, (model, contacts)) in cases.iter().enumerate() {
            primitive_wrenches(model, &c, contacts, &mut w).unwrap();
            let bf = brute_force_epsilon(&w).unwrap_or(0.0).max(0.0);
            let eps = an.epsilon_quality(model, &c, contacts);
            println!("case {k}: ε {eps:.6e}, brute force {bf:.6e}, attempts {}", an.hull.stats.attempts);
            assert!((eps - bf).abs() <= 1e-9 * bf.max(1e-3), "case {k}: {eps} vs {bf}");
            assert_eq!(eps > 0.0, an.is_force_closure(model, &c, contacts), "case {k}");
        }
    }

    #[test]
    fn quality_grows_with_friction() {
        let mut an = GraspAnalyzer::new();
        let tetra: Vec<Contact> = tetrahedron();
        let mut last = 0.0;
        for mu in [0.1, 0.3, 0.6, 1.0] {
            let eps = an.epsilon_quality(&ContactModel::point_friction(mu, 8, 1.0), &Point3::origin(), &tetra);
            assert!(eps > last, "mu {mu}: {eps} <= {last}");
            last = eps;
        }
        assert_eq!(an.epsilon_quality(&ContactModel::point_friction(0.8, 8, 1.0), &Point3::origin(), &tetra[..2]), 0.0);
        assert_eq!(wrenches_epsilon_quality(&[]), 0.0);
    }

    type Grasp = (ContactModel, Point3, Vec<Contact>);

    /// Release timings on 4 point contacts x 8 edges (mu = 0.8, random ellipsoids):
    /// `cargo test -p dexcore --release grasp::quality::tests::timing -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn timing() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut an = GraspAnalyzer::new();
        let mut grasps = Vec::new();
        while grasps.len() < 200 {
            let (mut model, centre, contacts) = random_grasp(&mut rng, 4, false, 8);
            model.mu = 0.8;
            if an.all_sub_grasps_force_closure(&model, &centre, &contacts) {
                grasps.push((model, centre, contacts));
            }
        }
        // Best of 5 rounds: the machine is shared, the minimum is the least disturbed.
        let time = |label: &str, reps: usize, f: &mut dyn FnMut(&Grasp) -> bool| {
            let mut best = Real::INFINITY;
            let mut yes = 0;
            for _ in 0..5 {
                let start = Instant::now();
                for _ in 0..reps {
                    for g in &grasps {
                        yes += usize::from(f(g));
                    }
                }
                best = best.min(start.elapsed().as_secs_f64() * 1e6 / (reps * grasps.len()) as Real);
            }
            println!("{label}: {best:.2} µs per grasp ({yes} true)");
        };
        time("warm-up", 50, &mut |(m, c, g)| an.is_force_closure(m, c, g));
        let mut wb = Vec::new();
        time("primitive wrenches only", 50, &mut |(m, c, g)| primitive_wrenches(m, c, g, &mut wb).is_ok());
        time("(a) is_force_closure, 4 contacts x 8 edges", 50, &mut |(m, c, g)| an.is_force_closure(m, c, g));
        time("(b) all_sub_grasps_force_closure (4 LPs x 24 columns)", 50, &mut |(m, c, g)| {
            an.all_sub_grasps_force_closure(m, c, g)
        });
        let mixed: Vec<_> = (0..200).map(|_| random_grasp(&mut rng, 4, false, 8)).collect();
        let (mut best, mut fc) = (Real::INFINITY, 0);
        for _ in 0..5 {
            let start = Instant::now();
            fc = mixed.iter().filter(|(m, c, g)| an.is_force_closure(m, c, g)).count();
            best = best.min(start.elapsed().as_secs_f64() * 1e6 / mixed.len() as Real);
        }
        println!("is_force_closure on random 4-contact grasps, mu in [0.1, 1): {best:.2} µs ({fc}/200 FC)");
        let mut facets = 0;
        time("(c) epsilon_quality, 32 wrenches", 3, &mut |(m, c, g)| {
            let e = an.epsilon_quality(m, c, g) > 0.0;
            facets += an.hull.stats.facets;
            e
        });
        println!("mean facets built per ε: {}", facets / (15 * grasps.len()) as u32);
        let five: Vec<_> = (0..50)
            .map(|_| {
                let (mut model, centre, contacts) = random_grasp(&mut rng, 5, false, 8);
                model.mu = 0.8;
                (model, centre, contacts)
            })
            .collect();
        let start = Instant::now();
        let fc: usize = five.iter().map(|(m, c, g)| usize::from(an.epsilon_quality(m, c, g) > 0.0)).sum();
        let us = start.elapsed().as_secs_f64() * 1e6 / five.len() as Real;
        println!("epsilon_quality, 40 wrenches: {us:.1} µs per grasp ({fc} FC)");
    }

    /// The error bound [`Hull::epsilon`](super::super::hull::Hull::epsilon) documents for
    /// its last run: the termination tolerance of the ladder rung that answered, plus the
    /// joggle bound on the last run.
    fn hull_error_bound(an: &GraspAnalyzer, w: &[Wrench]) -> Real {
        let scale = w.iter().map(|v| v.norm()).fold(0.0, Real::max);
        let rungs = TOLERANCE_LADDER.len();
        let attempt = (an.hull.stats.attempts as usize).clamp(1, rungs + 1);
        let termination = TOLERANCE_LADDER[(attempt - 1).min(rungs - 1)].1;
        let joggle = if attempt > rungs { 2.0 * JOGGLE_REL * 6.0 } else { 0.0 };
        (termination + joggle) * scale
    }

    /// Contacts from points and outward normals.
    fn contacts(points: &[[Real; 3]], normals: &[[Real; 3]]) -> Vec<Contact> {
        let v = |a: &[Real; 3]| Vector3::new(a[0], a[1], a[2]);
        let c = points.iter().zip(normals);
        c.map(|(p, n)| Contact::new(Point3::from(v(p)), v(n))).collect()
    }

    /// A box grasp from a trajectory (box scene, waypoints 2147-2150) that the verifier
    /// rejected: two exactly antipodal pairs on the x faces, whose in-face offset is within
    /// 1.5e-5 rad of a chord of the 8-edge cones (22.5°). Four wrenches then form an almost
    /// flat skew quadrilateral, the hull builds a ridge 1.5e-6 thick and a facet on it
    /// 3e-11 thick, which the plane's sliver test rejected on every run: ε was 0 although
    /// the LP (and every 3-contact subset, ε ≈ 0.057) says force closure.
    #[test]
    fn box_grasp_with_a_thin_facet_has_its_true_quality() {
        let x = 0.025;
        let (y0, z0) = (0.012_304_622_221_726_93, -0.018_375_521_588_295_82);
        let (y1, z1) = (-0.005_220_723_436_526_365, -0.011_116_600_999_333_97);
        let grasp = contacts(
            &[[x, y0, z0], [-x, y0, z0], [-x, y1, z1], [x, y1, z1]],
            &[[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
        );
        let model = ContactModel::point_friction(0.8, 8, 0.043_301_270_189_221_94);
        let centre = Point3::origin();
        let mut an = GraspAnalyzer::new();
        assert!(an.is_force_closure(&model, &centre, &grasp));
        let mut w = Vec::new();
        primitive_wrenches(&model, &centre, &grasp, &mut w).unwrap();
        let bf = brute_force_epsilon(&w).unwrap();
        let eps = an.epsilon_quality(&model, &centre, &grasp);
        println!("ε {eps:e}, brute force {bf:e}, {:?}", an.hull.stats);
        assert!(bf > 0.1, "{bf}");
        assert!((eps - bf).abs() <= 1e-9 * bf, "ε {eps}, brute force {bf}");
        assert_eq!(wrenches_epsilon_quality(&w), eps);
        // A superset of contacts cannot lower the quality.
        for skip in 0..4 {
            let three: Vec<Contact> = (0..4).filter(|&i| i != skip).map(|i| grasp[i]).collect();
            let sub = an.epsilon_quality(&model, &centre, &three);
            assert!(sub > 0.0 && sub <= eps, "without contact {skip}: {sub} vs {eps}");
        }
    }

    /// Antipodal pairs on a box's faces, the second pair often on the same faces with its
    /// offset along (exactly, or within 1e-9..1e-3 rad of) a chord direction of the
    /// friction cones: exact and near symmetries, coplanarities and thin facets. Whenever
    /// the LP says force closure, ε must be positive and equal to the brute force.
    #[test]
    fn antipodal_box_grasps_match_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(225);
        let mut an = GraspAnalyzer::new();
        let mut w = Vec::new();
        let (mut fc, mut not_fc, mut ambiguous, mut restarted) = (0, 0, 0, 0);
        let mut eight = 0;
        let cases = if cfg!(debug_assertions) { 60 } else { 300 };
        for i in 0..cases {
            let half: [Real; 3] = std::array::from_fn(|_| rng.random_range(0.015..0.05));
            let torque_scale = Vector3::from(half).norm();
            // Few 8-edge cases: the brute force enumerates C(32, 6) subsets.
            let edges = match i % 10 {
                0 if eight < cases / 30 => 8,
                1..=4 => 6,
                _ => 4,
            };
            eight += usize::from(edges == 8);
            let mu = [0.2, 0.4, 0.5, 0.8, 1.0][rng.random_range(0..5)];
            let model = ContactModel::point_friction(mu, edges, torque_scale);
            // A point on the face `axis` of sign `sign`, at in-face coordinates `face`.
            let on_face = |axis: usize, sign: Real, face: [Real; 2]| {
                let mut p = [0.0; 3];
                p[axis] = sign * half[axis];
                p[(axis + 1) % 3] = face[0];
                p[(axis + 2) % 3] = face[1];
                let mut n = [0.0; 3];
                n[axis] = sign;
                (p, n)
            };
            let random_face = |rng: &mut ChaCha8Rng, axis: usize, spread: Real| {
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                [rng.random_range(-spread..spread) * half[u], rng.random_range(-spread..spread) * half[v]]
            };
            let mut points = Vec::new();
            let mut normals = Vec::new();
            let mut pair = |axis: usize, face: [Real; 2]| {
                for sign in [1.0, -1.0] {
                    let (p, n) = on_face(axis, sign, face);
                    points.push(p);
                    normals.push(n);
                }
            };
            let axis = rng.random_range(0..3);
            let face = random_face(&mut rng, axis, 0.5);
            pair(axis, face);
            let other_axis = (axis + rng.random_range(1..3)) % 3;
            match rng.random_range(0..4) {
                // A second pair on the same faces, offset along a near-chord direction
                // (the cone's tangent basis, in-face coordinates).
                0 | 1 => {
                    let (t1, t2) = orthonormal_basis(&Vector3::from(on_face(axis, 1.0, face).1));
                    let k = rng.random_range(0..2 * edges) as Real;
                    let delta = [0.0, 1e-9, -1e-7, 1e-5, -1e-3, 0.1][rng.random_range(0..6)];
                    let phi = k * std::f64::consts::PI / edges as Real + delta;
                    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                    let rho = rng.random_range(0.1..0.45) * half[u].min(half[v]);
                    let d = (t1 * phi.cos() + t2 * phi.sin()) * rho;
                    pair(axis, [face[0] + d[u], face[1] + d[v]]);
                }
                // A second pair on other faces.
                2 => pair(other_axis, random_face(&mut rng, other_axis, 0.9)),
                // A third contact alone, on another face.
                _ => {
                    let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                    let (p, n) = on_face(other_axis, sign, random_face(&mut rng, other_axis, 0.9));
                    points.push(p);
                    normals.push(n);
                }
            }
            let grasp = contacts(&points, &normals);
            let centre = Point3::origin();
            primitive_wrenches(&model, &centre, &grasp, &mut w).unwrap();
            let bf = brute_force_epsilon(&w).unwrap_or(0.0);
            let lp = an.is_force_closure(&model, &centre, &grasp);
            let eps = an.epsilon_quality(&model, &centre, &grasp);
            restarted += usize::from(an.hull.stats.attempts > 1);
            if bf.abs() < 1e-9 {
                ambiguous += 1;
                assert!(eps <= 1e-9, "grasp {i}: ε {eps}, brute force {bf}");
                continue;
            }
            assert_eq!(lp, bf > 0.0, "grasp {i}: LP {lp}, brute force {bf}");
            if lp {
                fc += 1;
                assert!(eps > 0.0, "grasp {i} ({mu}, {edges} edges): force closure, ε 0");
                assert!(
                    (eps - bf).abs() <= hull_error_bound(&an, &w).max(1e-12 * bf),
                    "grasp {i} ({mu}, {edges} edges): ε {eps}, brute force {bf}, {:?}",
                    an.hull.stats
                );
            } else {
                not_fc += 1;
                assert_eq!(eps, 0.0, "grasp {i}");
            }
        }
        println!("FC {fc}, not FC {not_fc}, ambiguous {ambiguous}, restarted {restarted}, 8 edges {eight}");
        assert!(fc > cases / 2, "FC {fc}, not FC {not_fc}");
    }

    /// The same grasp with its wrenches built as the trajectory verifier builds them
    /// (`trajectory::verify`: cone angles by `cos`/`sin`, edges normalized, the file's
    /// centre, 1e-18 off the origin): different rounding, now exactly coplanar facets
    /// (pivots 1e-17) on the first rung and non-manifold horizons on the coarse ones, so
    /// only the joggled run answers. It used the coarse tolerances and failed too: ε 0.
    #[test]
    fn box_grasp_as_the_verifier_builds_it_has_positive_quality() {
        let x = 0.025;
        let (y0, z0) = (0.012_304_622_221_726_93, -0.018_375_521_588_295_82);
        let (y1, z1) = (-0.005_220_723_436_526_365, -0.011_116_600_999_333_97);
        let points = [[x, y0, z0], [-x, y0, z0], [-x, y1, z1], [x, y1, z1]];
        let normals = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
        let centre = Point3::new(9.198_248_411_589_749e-19, 1.210_992_416_777_643_3e-18, 1.105_113_298_370_854_8e-18);
        let (mu, edges, torque_scale) = (0.8, 8, 0.043_301_270_189_221_94);
        let mut w = Vec::new();
        for c in contacts(&points, &normals) {
            let n = c.normal.normalize();
            let r = c.point - centre;
            let (t1, t2) = orthonormal_basis(&n);
            for j in 0..edges {
                let a = std::f64::consts::TAU * Real::from(j) / Real::from(edges);
                let s = (-n + (t1 * a.cos() + t2 * a.sin()) * mu).normalize();
                let torque = r.cross(&s) / torque_scale;
                w.push(Wrench::new(s.x, s.y, s.z, torque.x, torque.y, torque.z));
            }
        }
        assert!(wrenches_force_closure(&w));
        let mut an = GraspAnalyzer::new();
        let eps = an.wrenches_epsilon_quality(&w);
        let bf = brute_force_epsilon(&w).unwrap();
        println!("ε {eps:e}, brute force {bf:e}, {:?}", an.hull.stats);
        assert!(eps > 0.0 && eps <= bf, "ε {eps}, brute force {bf}");
        assert!(bf - eps <= hull_error_bound(&an, &w), "ε {eps}, brute force {bf}");
    }
}
