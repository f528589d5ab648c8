//! One capsule around a link's collision geometry: the planner's links are capsules, so a
//! robot file's spheres, boxes, cylinders, capsules and meshes are each replaced by balls
//! whose convex hull contains them, and one capsule is fitted around all the balls.
//!
//! The fit is conservative by construction (a capsule is convex, so containing the balls
//! is containing their hull): it may only add collisions, never miss one. It is not the
//! smallest capsule: the axis is the best of a few candidates (the shapes' own axes and the
//! principal axis of the ball centres), the axis line is centred on the balls' bounding box
//! across it, and along it the segment is as short as the radius allows.

use crate::math::{Isometry3, Point3, Real, Vector3};

/// A ball: centre and radius.
pub(crate) type Ball = (Point3, Real);

/// Relative and absolute slack added to a fitted radius, above the rounding of the fit.
const SLACK: Real = 1e-9;

/// A capsule: segment `a`-`b`, radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Fitted {
    pub a: Point3,
    pub b: Point3,
    pub radius: Real,
}

impl Fitted {
    /// Whether the ball lies inside the capsule (within `tol`).
    pub fn contains(&self, ball: &Ball, tol: Real) -> bool {
        let ab = self.b - self.a;
        let t = if ab.norm_squared() > 0.0 {
            ((ball.0 - self.a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (ball.0 - (self.a + ab * t)).norm() + ball.1 <= self.radius + tol
    }

    fn volume(&self) -> Real {
        let r = self.radius;
        std::f64::consts::PI * r * r * ((self.b - self.a).norm() + 4.0 / 3.0 * r)
    }
}

/// The balls standing for a primitive or a point set placed at `pose`, and its own axis (in
/// the same frame) when it has one.
pub(crate) enum Piece<'a> {
    /// A ball of this radius at the origin.
    Sphere(Real),
    /// A box of these half extents centred at the origin.
    Box([Real; 3]),
    /// A cylinder or capsule along z, centred at the origin: radius, half length of the axis.
    Round(Real, Real),
    /// Points (a mesh's vertices).
    Points(&'a [Point3]),
}

/// Adds `piece` placed at `pose` to `balls`; returns its axis, if it has one.
pub(crate) fn add_piece(piece: &Piece<'_>, pose: &Isometry3, balls: &mut Vec<Ball>) -> Option<Vector3> {
    match *piece {
        Piece::Sphere(r) => {
            balls.push((pose * Point3::origin(), r));
            None
        }
        Piece::Box(h) => {
            for corner in 0..8 {
                let sign = |bit: usize| if corner & bit == 0 { -1.0 } else { 1.0 };
                balls.push((pose * Point3::new(sign(1) * h[0], sign(2) * h[1], sign(4) * h[2]), 0.0));
            }
            // The longest side.
            let axis = (0..3).max_by(|&i, &j| h[i].total_cmp(&h[j])).unwrap_or(0);
            Some(pose * Vector3::ith(axis, 1.0))
        }
        Piece::Round(r, half) => {
            // A cylinder lies inside the capsule of the same radius and axis, the hull of
            // its two end balls.
            balls.push((pose * Point3::new(0.0, 0.0, -half), r));
            balls.push((pose * Point3::new(0.0, 0.0, half), r));
            Some(pose * Vector3::z())
        }
        Piece::Points(points) => {
            balls.extend(points.iter().map(|p| (pose * p, 0.0)));
            None
        }
    }
}

/// The principal axis of the ball centres (largest spread), if they spread at all.
fn principal_axis(balls: &[Ball]) -> Option<Vector3> {
    let n = balls.len() as Real;
    let mean = balls.iter().map(|(c, _)| c.coords).sum::<Vector3>() / n;
    let mut cov = nalgebra::Matrix3::zeros();
    for (c, _) in balls {
        let d = c.coords - mean;
        cov += d * d.transpose();
    }
    if !cov.iter().all(|x| x.is_finite()) || cov.norm() == 0.0 {
        return None;
    }
    let eig = cov.symmetric_eigen();
    let i = eig.eigenvalues.imax();
    let v: Vector3 = eig.eigenvectors.column(i).into_owned();
    (v.norm() > 0.5).then(|| v.normalize())
}

/// Two unit vectors orthogonal to the unit `u` and to each other.
fn across(u: &Vector3) -> (Vector3, Vector3) {
    crate::math::orthonormal_basis(u)
}

/// The capsule along unit `u` around `balls` (not empty).
fn fit_along(u: &Vector3, balls: &[Ball]) -> Fitted {
    let (e1, e2) = across(u);
    // Centre the axis line on the bounding box of the balls across it.
    let (mut lo, mut hi) = ([Real::INFINITY; 2], [Real::NEG_INFINITY; 2]);
    for (c, r) in balls {
        for (k, e) in [e1, e2].iter().enumerate() {
            let x = c.coords.dot(e);
            lo[k] = lo[k].min(x - r);
            hi[k] = hi[k].max(x + r);
        }
    }
    let line = e1 * 0.5 * (lo[0] + hi[0]) + e2 * 0.5 * (lo[1] + hi[1]);
    let radial = |c: &Point3| {
        let d = c.coords - line;
        (d - u * d.dot(u)).norm()
    };
    let radius = balls.iter().map(|(c, r)| radial(c) + r).fold(0.0, Real::max);
    let radius = radius * (1.0 + SLACK) + SLACK;
    // Ball i fits when the segment reaches within w_i of its axial coordinate t_i.
    let (mut s_lo, mut s_hi) = (Real::INFINITY, Real::NEG_INFINITY);
    for (c, r) in balls {
        let t = c.coords.dot(u);
        let d = radial(c);
        let w = ((radius - r) * (radius - r) - d * d).max(0.0).sqrt();
        s_lo = s_lo.min(t + w);
        s_hi = s_hi.max(t - w);
    }
    if s_lo > s_hi {
        // Every ball fits around one point of the axis.
        let mid = 0.5 * (s_lo + s_hi);
        (s_lo, s_hi) = (mid, mid);
    }
    Fitted { a: Point3::from(line + u * s_lo), b: Point3::from(line + u * s_hi), radius }
}

/// A capsule containing every ball (not empty), its axis the best of `axes` and the
/// principal axis.
pub(crate) fn enclosing(balls: &[Ball], axes: &[Vector3]) -> Fitted {
    let mut candidates: Vec<Vector3> = axes.iter().filter(|a| a.norm() > 0.0).map(|a| a.normalize()).collect();
    candidates.extend(principal_axis(balls));
    candidates.push(Vector3::z());
    candidates
        .iter()
        .map(|u| fit_along(u, balls))
        .min_by(|a, b| a.volume().total_cmp(&b.volume()))
        .unwrap_or_else(|| fit_along(&Vector3::z(), balls))
}

/// The fingertip link's capsule: it must end in the fingertip ball (`tip`, `radius`), so
/// only its other end `a` is free. Returns `Err(excess)`, how far (m) some ball reaches out
/// of every such capsule tried, when the geometry does not fit.
pub(crate) fn tip_capsule(balls: &[Ball], tip: &Point3, radius: Real) -> Result<Fitted, Real> {
    let ball = Fitted { a: *tip, b: *tip, radius };
    if balls.is_empty() {
        return Ok(ball);
    }
    let n = balls.len() as Real;
    let centroid = balls.iter().map(|(c, _)| c.coords).sum::<Vector3>() / n;
    let mut directions = vec![centroid - tip.coords];
    // The farthest centre from the tip, too: a long phalanx whose centroid is off its axis.
    if let Some((c, _)) = balls.iter().max_by(|a, b| (a.0 - tip).norm().total_cmp(&(b.0 - tip).norm())) {
        directions.push(c - tip);
    }
    let mut best_excess = Real::INFINITY;
    for dir in directions {
        if !(dir.norm() > 1e-12) {
            continue;
        }
        let u = dir.normalize();
        // The segment runs from the tip (t = 0) to t = s along u.
        let mut s: Real = 0.0;
        let mut excess: Real = 0.0;
        for (c, r) in balls {
            let d = c - tip;
            let t = d.dot(&u);
            let radial = (d - u * t).norm();
            let room = radius + SLACK - r;
            if radial > room {
                excess = excess.max(radial - room);
                continue;
            }
            // The segment reaches as far as the exact radius needs (the slack only lets
            // shapes flush with the fingertip's surface count as fitting).
            let exact = (radius - r).max(0.0);
            let w = (exact * exact - radial * radial).max(0.0).sqrt();
            if t + w < -SLACK {
                // Beyond the fingertip's far cap.
                excess = excess.max(-(t + w));
            }
            s = s.max(t - w);
        }
        if excess == 0.0 {
            return Ok(Fitted { a: tip + u * s, b: *tip, radius });
        }
        best_excess = best_excess.min(excess);
    }
    if balls.iter().all(|b| ball.contains(b, SLACK)) {
        return Ok(ball);
    }
    Err(best_excess)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::UnitQuaternion;
    use rand::{Rng, SeedableRng};

    fn balls_of(piece: &Piece<'_>, pose: &Isometry3) -> (Vec<Ball>, Vec<Vector3>) {
        let mut balls = Vec::new();
        let axes = add_piece(piece, pose, &mut balls).into_iter().collect();
        (balls, axes)
    }

    #[test]
    fn primitives_get_their_own_capsule_or_a_tight_one() {
        let pose = Isometry3::new(Vector3::new(0.01, -0.02, 0.03), Vector3::new(0.3, -0.2, 0.5));
        // A capsule's capsule is itself.
        let (balls, axes) = balls_of(&Piece::Round(0.01, 0.02), &pose);
        let c = enclosing(&balls, &axes);
        assert!((c.radius - 0.01).abs() < 1e-8 && ((c.b - c.a).norm() - 0.04).abs() < 1e-8, "{c:?}");
        // A ball's is a ball.
        let (balls, axes) = balls_of(&Piece::Sphere(0.012), &pose);
        let c = enclosing(&balls, &axes);
        assert!((c.radius - 0.012).abs() < 1e-8 && (c.b - c.a).norm() < 1e-8, "{c:?}");
        // A long thin box: along its longest side, radius the half diagonal of its section.
        let (balls, axes) = balls_of(&Piece::Box([0.03, 0.004, 0.003]), &pose);
        let c = enclosing(&balls, &axes);
        assert!((c.radius - 0.005).abs() < 1e-8, "{c:?}");
        assert!(balls.iter().all(|b| c.contains(b, 1e-12)));
    }

    #[test]
    fn random_point_clouds_and_balls_are_enclosed() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..200 {
            let stretch = Vector3::new(rng.random_range(0.001..0.05), rng.random_range(0.001..0.02), 0.005);
            let rot = UnitQuaternion::from_scaled_axis(Vector3::new(rng.random(), rng.random(), rng.random()));
            let balls: Vec<Ball> = (0..rng.random_range(1..40))
                .map(|_| {
                    let p = Vector3::new(
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                    );
                    (Point3::from(rot * p.component_mul(&stretch)), rng.random_range(0.0..0.004))
                })
                .collect();
            let c = enclosing(&balls, &[]);
            assert!(balls.iter().all(|b| c.contains(b, 1e-12)), "{c:?}");
        }
    }

    #[test]
    fn the_tip_capsule_ends_in_the_fingertip_or_says_how_far_the_link_sticks_out() {
        let tip = Point3::new(0.04, 0.0, 0.0);
        // A phalanx of the fingertip's radius, ending in the fingertip.
        let mut balls = Vec::new();
        add_piece(
            &Piece::Round(0.01, 0.02),
            &Isometry3::new(Vector3::new(0.02, 0.0, 0.0), Vector3::y() * std::f64::consts::FRAC_PI_2),
            &mut balls,
        );
        balls.push((tip, 0.01));
        let c = tip_capsule(&balls, &tip, 0.01).unwrap();
        assert_eq!(c.b, tip);
        assert!((c.a - Point3::origin()).norm() < 1e-6, "{c:?}");
        assert!(balls.iter().all(|b| c.contains(b, 1e-12)));
        // A wider phalanx does not fit: 2 mm out.
        balls.push((Point3::new(0.02, 0.0, 0.0), 0.012));
        let excess = tip_capsule(&balls, &tip, 0.01).unwrap_err();
        assert!((excess - 0.002).abs() < 1e-6, "{excess}");
    }
}
