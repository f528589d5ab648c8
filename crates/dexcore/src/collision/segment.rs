//! Closest points between two segments (Ericson, *Real-Time Collision Detection*, 5.1.9):
//! capsule-capsule distance without a general convex query.

use crate::math::{Point3, Real};

/// Squared distance between segments `p1`-`q1` and `p2`-`q2`.
#[must_use]
pub fn segment_segment_distance_squared(p1: &Point3, q1: &Point3, p2: &Point3, q2: &Point3) -> Real {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    const EPS: Real = 1e-18;
    let (s, t);
    if a <= EPS && e <= EPS {
        return r.norm_squared();
    }
    if a <= EPS {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(&r);
        if e <= EPS {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s0 = if denom > EPS { ((b * f - c * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    let c1 = p1 + d1 * s;
    let c2 = p2 + d2 * t;
    (c1 - c2).norm_squared()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(p1: &Point3, q1: &Point3, p2: &Point3, q2: &Point3) -> Real {
        let mut best = Real::MAX;
        let n = 400;
        for i in 0..=n {
            for j in 0..=n {
                let a = p1 + (q1 - p1) * (i as Real / n as Real);
                let b = p2 + (q2 - p2) * (j as Real / n as Real);
                best = best.min((a - b).norm_squared());
            }
        }
        best
    }

    #[test]
    fn matches_brute_force_on_crossing_parallel_and_degenerate_segments() {
        let cases = [
            ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, -1.0, 1.0], [0.5, 1.0, 1.0]),
            ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]),
            ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 1.0, 0.0], [3.0, 1.0, 0.0]),
            ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 1.0, 1.0]),
            ([0.3, 0.2, 0.1], [0.3, 0.2, 0.1], [0.3, 0.2, 0.4], [0.3, 0.2, 0.4]),
            ([0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [1.0, 0.0, 0.5], [0.0, 1.0, -0.5]),
        ];
        for (a, b, c, d) in cases {
            let (a, b, c, d) = (Point3::from(a), Point3::from(b), Point3::from(c), Point3::from(d));
            let exact = segment_segment_distance_squared(&a, &b, &c, &d);
            let approx = brute(&a, &b, &c, &d);
            assert!(exact <= approx + 1e-12, "{exact} > {approx}");
            assert!((exact.sqrt() - approx.sqrt()).abs() < 5e-3, "{exact} vs {approx}");
        }
    }
}
