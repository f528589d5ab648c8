//! Distance from the origin to the boundary of a 6-D convex hull, by expanding only the
//! part of the hull that matters (an EPA-style beneath-beyond construction).
//!
//! The quality `ε = min_{|u|=1} h(u)`, `h(u) = max_i u·w_i`, is the distance from the
//! origin to the nearest facet plane of `P = conv(W)` when the origin is inside. We keep
//! an inner polytope `Q ⊆ P` (the hull of some of the `w_i`, as a closed simplicial
//! surface with facet adjacency) and repeat: take the facet `F` of `Q` with the smallest
//! offset `c_F` (signed distance of the origin below its plane), find the support point
//! `p` of `P` along its normal; if `p` is not beyond `F` (up to the termination
//! tolerance `t`) then `F`'s plane supports `P`, so `ε <= c_F + t`, while `Q ⊆ P` gives
//! `ε >= ε_Q = c_F`: done, the result is a lower bound exact to `t`. Otherwise insert `p`
//! (beneath-beyond: remove the facets it sees, cone the horizon to it). Each step adds a new
//! vertex, so at most `m` steps;
//! usually only the facets near the closest one are ever built. The same rule, started
//! from any full-dimensional simplex, first grows `Q` until it contains the origin.
//!
//! Degeneracy (many coplanar wrenches: each contact's cone edges lie in a 2-D flat) is
//! handled by tolerances: a point less than the visibility tolerance beyond a facet plane
//! does not see it (the surface may then be non-convex by that much, which keeps
//! `ε >= min c_F`: the ball of that radius still lies inside the closed surface, inside
//! `P`). If a new facet is flat to rounding (a sliver, [`PLANE_PIVOT_REL_TOL`]) or the
//! horizon is not a closed manifold, the run restarts with the next, coarser pair of
//! [`TOLERANCE_LADDER`]; after the last, once on points joggled by [`JOGGLE_REL`] (with
//! the finest tolerances), returning a value lowered by the joggle bound. If everything fails the quality is 0.

use crate::math::{Real, Wrench};

/// Dimension of wrench space.
const D: usize = 6;
/// A point of wrench space.
type Point = [Real; D];
/// Index of a facet or point.
type Id = u32;
/// Most wrenches handled (vertex ids are packed 16 bits each in ridge keys).
pub const MAX_POINTS: usize = 1 << 16;

/// The farthest point from the affine hull of the first ones must be at least this times
/// the largest wrench norm, else the wrenches are flat (quality 0).
pub const AFFINE_REL_TOL: Real = 1e-10;
/// Successive `(visibility, termination)` tolerances, relative to the largest wrench
/// norm. A point sees a facet when it is more than the visibility tolerance beyond its
/// plane; the run stops when the support point is at most the termination tolerance
/// beyond the closest facet (the result is exact to it). Visibility < termination, so the
/// closest facet is always seen. The first pair serves all but near-degenerate inputs;
/// the coarser ones exceed [`PLANE_PIVOT_REL_TOL`], so that new facets, at least the
/// visibility tolerance thick, are not rejected as slivers.
pub const TOLERANCE_LADDER: [(Real, Real); 3] = [(1e-14, 1e-13), (1e-9, 1e-8), (1e-7, 1e-6)];
/// Facet planes: the smallest elimination pivot must be at least this times the largest
/// edge coordinate. This rejects only facets flat to rounding (exactly coplanar vertices
/// give pivots of 1e-14 and below, whose plane is noise), left to the coarser ladder rungs.
/// Thin but genuine facets are kept: near-degenerate grasps (a contact offset within
/// 1e-5 rad of a cone chord) build ridges 1e-6 thick and facets on them 1e-11 thick,
/// which no visibility tolerance avoids (the new point is well beyond the facet it sees),
/// so a stricter bound (it was 1e-10) failed every rung and reported ε = 0 for force
/// closure grasps. Keeping them is sound: elimination with full pivoting is backward
/// stable, so the plane passes through the facet's vertices to rounding even when its
/// normal is ill-conditioned; its offset then still bounds the origin's distance to the
/// facet from below, and the termination test certifies the result whatever the normal.
pub const PLANE_PIVOT_REL_TOL: Real = 1e-12;
/// Last resort: relative joggle of every coordinate, with the first (finest) ladder
/// tolerances: joggling removes the exact coplanarities the coarse ones are for, and the
/// coarse visibility tolerance on joggled near-coplanar points gave non-manifold horizons
/// (the exactly antipodal box grasp of the quality tests, as the verifier builds it).
pub const JOGGLE_REL: Real = 1e-6;

/// Why an expansion stopped early.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Failure {
    /// The points do not span a 6-D affine space: no interior, quality 0.
    Flat,
    /// A tolerance test failed: retry with coarser tolerances.
    Numerical,
}

/// A 5-simplex of the hull boundary.
#[derive(Debug, Clone)]
struct Facet {
    /// Vertex ids.
    v: [Id; D],
    /// `nbr[k]`: the facet across the ridge that omits `v[k]`.
    nbr: [Id; D],
    /// Outward unit normal.
    normal: Point,
    /// Plane offset: the facet lies in `normal·x = offset`, the hull below it; the
    /// origin's signed distance to the boundary through this facet.
    offset: Real,
    /// False once the facet has been replaced.
    alive: bool,
    /// Insertion epoch of the last visit (visibility search).
    mark: u32,
    /// Visibility from the point being inserted (valid when `mark` is current).
    seen: bool,
}

/// Counters of the last quality computation (for tests and tuning).
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub(crate) struct HullStats {
    /// Runs (1 + number of restarts).
    pub attempts: u32,
    /// Points inserted after the initial simplex, over all runs.
    pub insertions: u32,
    /// Facets created, over all runs.
    pub facets: u32,
}

/// Reusable scratch of the quality computation.
#[derive(Debug, Default, Clone)]
pub(crate) struct Hull {
    /// The input wrenches.
    original: Vec<Point>,
    /// The points hulled (the input, possibly joggled).
    pts: Vec<Point>,
    facets: Vec<Facet>,
    /// Dead facet slots for reuse.
    free: Vec<Id>,
    stack: Vec<Id>,
    visible: Vec<Id>,
    /// Horizon sub-ridges of the new facets: (sorted 4 vertex ids packed 16 bits each,
    /// facet * 8 + slot).
    ridges: Vec<(u64, u32)>,
    epoch: u32,
    /// A point strictly inside every hull built (centroid of the initial simplex).
    interior: Point,
    /// Largest input norm: all tolerances are relative to it.
    scale: Real,
    /// Absolute visibility tolerance of the current run.
    visible_tol: Real,
    /// Absolute termination tolerance of the current run.
    termination_tol: Real,
    /// Counters of the last computation.
    pub stats: HullStats,
}

fn dot(a: &Point, b: &Point) -> Real {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn sub(a: &Point, b: &Point) -> Point {
    std::array::from_fn(|i| a[i] - b[i])
}

/// Deterministic value in `[-1, 1]` from a counter (SplitMix64).
fn noise(counter: u64) -> Real {
    let mut z = counter.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as Real / (1u64 << 52) as Real - 1.0
}

impl Hull {
    /// Ferrari-Canny radius of the largest origin-centred ball in `conv(wrenches)`, or 0
    /// when the origin is not strictly inside (or the input is flat, not finite, or has
    /// more than [`MAX_POINTS`] wrenches).
    pub(crate) fn epsilon(&mut self, wrenches: &[Wrench]) -> Real {
        self.original.clear();
        self.original.extend(wrenches.iter().map(|w| std::array::from_fn(|i| w[i])));
        self.scale = wrenches.iter().map(|w| w.norm()).fold(0.0, Real::max);
        self.stats = HullStats::default();
        if !(self.scale.is_finite() && self.scale > 0.0) || wrenches.len() <= D || wrenches.len() > MAX_POINTS {
            return 0.0;
        }
        // Joggled points are in general position: the finest tolerances suit them (the
        // coarse ones, on points moved by more, make non-manifold horizons).
        let ladder = TOLERANCE_LADDER.iter().map(|&t| (t, 0.0)).chain([(TOLERANCE_LADDER[0], JOGGLE_REL)]);
        for (attempt, ((visible, termination), joggle)) in ladder.enumerate() {
            let joggle = joggle * self.scale;
            self.joggle(joggle, attempt as u64);
            (self.visible_tol, self.termination_tol) = (visible * self.scale, termination * self.scale);
            self.stats.attempts += 1;
            match self.expand() {
                Ok(eps) => return (eps - joggle * (D as Real).sqrt()).max(0.0),
                Err(Failure::Flat) => return 0.0,
                Err(Failure::Numerical) => {}
            }
        }
        0.0 // every attempt failed numerically: report no quality (conservative)
    }

    /// Copies the input into `pts`, each coordinate moved by up to `amount`.
    fn joggle(&mut self, amount: Real, attempt: u64) {
        self.pts.clear();
        let base = attempt << 40;
        self.pts.extend(
            self.original
                .iter()
                .enumerate()
                .map(|(i, p)| std::array::from_fn(|c| p[c] + amount * noise(base + (i * D + c) as u64))),
        );
    }

    /// One EPA run on `pts`: the offset of the closest facet once it supports `P`.
    fn expand(&mut self) -> Result<Real, Failure> {
        self.facets.clear();
        self.free.clear();
        self.epoch = 0;
        let simplex = self.initial_simplex()?;
        self.interior = std::array::from_fn(|c| simplex.iter().map(|&i| self.pts[i as usize][c]).sum::<Real>() / 7.0);
        for k in 0..=D {
            let v: [Id; D] = std::array::from_fn(|s| simplex[if s < k { s } else { s + 1 }]);
            let nbr: [Id; D] = std::array::from_fn(|s| (if s < k { s } else { s + 1 }) as Id);
            self.add_facet(v, nbr)?;
        }
        let term = self.termination_tol;
        for _ in 0..=self.pts.len() {
            let f = self.closest_facet();
            let (normal, offset) = (self.facets[f].normal, self.facets[f].offset);
            let (p, height) = self.support(&normal);
            if height - offset <= term {
                return Ok(offset);
            }
            self.insert(p, f as Id)?;
            self.stats.insertions += 1;
        }
        Err(Failure::Numerical) // more insertions than points: inconsistent hull
    }

    /// Seven affinely independent points, greedily far from each other's affine hull.
    fn initial_simplex(&self) -> Result<[Id; D + 1], Failure> {
        let norms = self.pts.iter().map(|p| dot(p, p));
        let first = norms.enumerate().max_by(|a, b| a.1.total_cmp(&b.1)).map_or(0, |(i, _)| i);
        let origin = self.pts[first];
        let mut chosen = [first as Id; D + 1];
        let mut basis = [[0.0; D]; D];
        for k in 0..D {
            let residual = |p: &Point| {
                let mut r = sub(p, &origin);
                for u in &basis[..k] {
                    let t = dot(&r, u);
                    r.iter_mut().zip(u).for_each(|(x, y)| *x -= t * y);
                }
                r
            };
            let (best, dist) = self
                .pts
                .iter()
                .map(|p| dot(&residual(p), &residual(p)).sqrt())
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or((0, 0.0));
            if dist.is_nan() || dist <= AFFINE_REL_TOL * self.scale {
                return Err(Failure::Flat);
            }
            let r = residual(&self.pts[best]);
            basis[k] = r.map(|x| x / dist);
            chosen[k + 1] = best as Id;
        }
        Ok(chosen)
    }

    /// The live facet with the smallest offset.
    fn closest_facet(&self) -> usize {
        let live = self.facets.iter().enumerate().filter(|(_, f)| f.alive);
        live.min_by(|a, b| a.1.offset.total_cmp(&b.1.offset)).map_or(0, |(i, _)| i)
    }

    /// The point farthest along `dir`, with its height.
    fn support(&self, dir: &Point) -> (Id, Real) {
        let heights = self.pts.iter().map(|p| dot(p, dir)).enumerate();
        heights.max_by(|a, b| a.1.total_cmp(&b.1)).map_or((0, Real::NEG_INFINITY), |(i, h)| (i as Id, h))
    }

    /// Beneath-beyond insertion of point `p`, which sees facet `seed`.
    fn insert(&mut self, p: Id, seed: Id) -> Result<(), Failure> {
        self.find_visible(p, seed);
        self.ridges.clear();
        for i in 0..self.visible.len() {
            let f = self.visible[i] as usize;
            for k in 0..D {
                let g = self.facets[f].nbr[k] as usize;
                if self.facets[g].mark != self.epoch || !self.facets[g].seen {
                    self.cone_horizon_ridge(f, k, p)?;
                }
            }
        }
        self.link_new_facets()?;
        for &f in &self.visible {
            self.facets[f as usize].alive = false;
            self.free.push(f);
        }
        Ok(())
    }

    /// Collects into `visible` the facets seen by `p`, by a search from `seed` across
    /// neighbours (the seen region of a convex polytope is connected).
    fn find_visible(&mut self, p: Id, seed: Id) {
        self.epoch += 1;
        let (epoch, tol, point) = (self.epoch, self.visible_tol, self.pts[p as usize]);
        self.visible.clear();
        self.stack.clear();
        self.stack.push(seed);
        let s = &mut self.facets[seed as usize];
        (s.mark, s.seen) = (epoch, true);
        while let Some(f) = self.stack.pop() {
            self.visible.push(f);
            for k in 0..D {
                let g = self.facets[f as usize].nbr[k];
                let gf = &mut self.facets[g as usize];
                if gf.mark != epoch {
                    gf.mark = epoch;
                    gf.seen = dot(&gf.normal, &point) - gf.offset > tol;
                    if gf.seen {
                        self.stack.push(g);
                    }
                }
            }
        }
    }

    /// New facet joining `p` to the ridge of visible facet `f` that omits its vertex
    /// `k` (a horizon ridge: the neighbour `g` across it is not seen).
    fn cone_horizon_ridge(&mut self, f: usize, k: usize, p: Id) -> Result<(), Failure> {
        let g = self.facets[f].nbr[k];
        let mut v = self.facets[f].v;
        v[k] = p;
        let mut nbr = [Id::MAX; D];
        nbr[k] = g;
        let nf = self.add_facet(v, nbr)?;
        let back = self.facets[g as usize].nbr.iter().position(|&x| x as usize == f).ok_or(Failure::Numerical)?;
        self.facets[g as usize].nbr[back] = nf;
        for s in (0..D).filter(|&s| s != k) {
            let mut key = [0; 4];
            let others = (0..D).filter(|&t| t != k && t != s).map(|t| v[t]);
            key.iter_mut().zip(others).for_each(|(dst, src)| *dst = src);
            key.sort_unstable();
            let packed = key.iter().fold(0u64, |acc, &id| acc << 16 | u64::from(id));
            self.ridges.push((packed, nf * 8 + s as u32));
        }
        Ok(())
    }

    /// Links the new facets to each other: each sub-ridge of the horizon (4 vertices
    /// plus `p`) must be shared by exactly two of them.
    fn link_new_facets(&mut self) -> Result<(), Failure> {
        self.ridges.sort_unstable();
        let n = self.ridges.len();
        if n & 1 != 0 {
            return Err(Failure::Numerical);
        }
        for i in (0..n).step_by(2) {
            let ((ka, a), (kb, b)) = (self.ridges[i], self.ridges[i + 1]);
            if ka != kb || (i + 2 < n && self.ridges[i + 2].0 == ka) {
                return Err(Failure::Numerical);
            }
            self.facets[(a / 8) as usize].nbr[(a % 8) as usize] = b / 8;
            self.facets[(b / 8) as usize].nbr[(b % 8) as usize] = a / 8;
        }
        Ok(())
    }

    /// Stores a facet (reusing a dead slot) with its plane.
    fn add_facet(&mut self, v: [Id; D], nbr: [Id; D]) -> Result<Id, Failure> {
        let (normal, offset) = self.plane(&v).ok_or(Failure::Numerical)?;
        let facet = Facet { v, nbr, normal, offset, alive: true, mark: 0, seen: false };
        self.stats.facets += 1;
        Ok(match self.free.pop() {
            Some(id) => {
                self.facets[id as usize] = facet;
                id
            }
            None => {
                self.facets.push(facet);
                (self.facets.len() - 1) as Id
            }
        })
    }

    /// Outward unit normal and offset of the hyperplane through the six vertices, by
    /// Gaussian elimination with full pivoting; `None` when ill-conditioned.
    #[allow(clippy::needless_range_loop)] // index loops read best in elimination
    fn plane(&self, v: &[Id; D]) -> Option<(Point, Real)> {
        let q0 = self.pts[v[0] as usize];
        let mut a: [Point; D - 1] = std::array::from_fn(|k| sub(&self.pts[v[k + 1] as usize], &q0));
        let mut perm: [usize; D] = std::array::from_fn(|c| c);
        let largest = a.iter().flatten().fold(0.0, |m: Real, x| m.max(x.abs()));
        for k in 0..D - 1 {
            let (mut bi, mut bj, mut best) = (k, k, 0.0);
            for i in k..D - 1 {
                for j in k..D {
                    if a[i][j].abs() > best {
                        (bi, bj, best) = (i, j, a[i][j].abs());
                    }
                }
            }
            if best.is_nan() || best <= PLANE_PIVOT_REL_TOL * largest {
                return None;
            }
            a.swap(k, bi);
            for row in a.iter_mut() {
                row.swap(k, bj);
            }
            perm.swap(k, bj);
            let pivot_row = a[k];
            let inv = 1.0 / pivot_row[k];
            for row in a[k + 1..].iter_mut() {
                let f = row[k] * inv;
                for j in k..D {
                    row[j] -= f * pivot_row[j];
                }
            }
        }
        let mut x = [0.0; D];
        x[D - 1] = 1.0;
        for k in (0..D - 1).rev() {
            let s: Real = (k + 1..D).map(|j| a[k][j] * x[j]).sum();
            x[k] = -s / a[k][k];
        }
        let len = dot(&x, &x).sqrt();
        let mut normal = [0.0; D];
        perm.iter().zip(&x).for_each(|(&c, xi)| normal[c] = xi / len);
        let mut offset = v.iter().map(|&i| dot(&normal, &self.pts[i as usize])).sum::<Real>() / D as Real;
        let inside = dot(&normal, &self.interior) - offset;
        if inside.is_nan() || inside.abs() <= self.visible_tol {
            return None; // the plane passes through the interior point: corrupted hull
        }
        if inside > 0.0 {
            normal.iter_mut().for_each(|c| *c = -*c);
            offset = -offset;
        }
        Some((normal, offset))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(i: usize, s: Real) -> Wrench {
        Wrench::from_fn(|r, _| if r == i { s } else { 0.0 })
    }

    #[test]
    fn cross_polytope_and_cube() {
        let mut hull = Hull::default();
        // ±e_i: facets x·(±1,..,±1) = 1, distance 1/sqrt(6).
        let cross: Vec<Wrench> = (0..12).map(|k| unit(k % 6, if k < 6 { 1.0 } else { -1.0 })).collect();
        let eps = hull.epsilon(&cross);
        assert!((eps - 1.0 / (6.0 as Real).sqrt()).abs() < 1e-12, "{eps}");
        // Cube [-1, 2]^6 shifted: nearest facet at distance 1. Heavily degenerate (64
        // points, 12 facets of 32 vertices each).
        let cube: Vec<Wrench> =
            (0..64u32).map(|b| Wrench::from_fn(|r, _| if b >> r & 1 == 1 { 2.0 } else { -1.0 })).collect();
        let eps = hull.epsilon(&cube);
        assert!((eps - 1.0).abs() < 1e-12, "{eps} {:?}", hull.stats);
    }

    #[test]
    fn near_degenerate_cubes_fall_back_gracefully() {
        // The degenerate cube, perturbed: points 1e-12..1e-5 off coplanar, the hardest
        // case for tolerances (exact coplanarity is easy).
        let cube: Vec<Wrench> =
            (0..64u32).map(|b| Wrench::from_fn(|r, _| if b >> r & 1 == 1 { 2.0 } else { -1.0 })).collect();
        let mut hull = Hull::default();
        assert!((hull.epsilon(&cube) - 1.0).abs() < 1e-12);
        for (k, amount) in [1e-12, 1e-11, 1e-10, 1e-9, 1e-8, 1e-7, 1e-6, 1e-5].iter().enumerate() {
            let joggle = amount * hull.scale;
            hull.joggle(joggle, k as u64 + 1);
            let near_cube: Vec<Wrench> = hull.pts.iter().map(|p| Wrench::from_column_slice(p)).collect();
            let eps = hull.epsilon(&near_cube);
            println!("joggle {amount:e}: ε - 1 = {:e}, {:?}", eps - 1.0, hull.stats);
            assert!((eps - 1.0).abs() <= joggle * (D as Real).sqrt() + 1e-6 * hull.scale, "joggle {amount}: {eps}");
        }
    }

    #[test]
    fn flat_outside_and_invalid_sets_have_zero_quality() {
        let mut hull = Hull::default();
        let mut flat: Vec<Wrench> = (0..12).map(|k| unit(k % 6, if k < 6 { 1.0 } else { -1.0 })).collect();
        flat.iter_mut().for_each(|w| w[5] = 0.0);
        assert_eq!(hull.epsilon(&flat), 0.0);
        let shifted: Vec<Wrench> =
            (0..12).map(|k| unit(k % 6, if k < 6 { 1.0 } else { -1.0 }) + Wrench::repeat(0.5)).collect();
        assert_eq!(hull.epsilon(&shifted), 0.0, "origin outside");
        assert_eq!(hull.epsilon(&[]), 0.0);
        let mut nan: Vec<Wrench> = (0..12).map(|k| unit(k % 6, if k < 6 { 1.0 } else { -1.0 })).collect();
        nan[0][0] = Real::NAN;
        assert_eq!(hull.epsilon(&nan), 0.0);
    }

    #[test]
    fn noise_is_in_range_and_deterministic() {
        for i in 0..1000 {
            let x = noise(i);
            assert!((-1.0..=1.0).contains(&x));
            assert_eq!(x, noise(i));
        }
    }
}
