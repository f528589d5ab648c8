//! The zone object positions are drawn in (thesis 3.2.2, "a coarse estimate of the zone the
//! fingers reach"): voxels from which every finger's sampled fingertip workspace can touch
//! the object's surface. Built once per world
//! ([`PlanningWorld::pose_zone`](crate::manipulation::PlanningWorld::pose_zone)).

use rand::Rng;

use crate::manipulation::sampling::reach::fingertip_samples;
use crate::math::{Point3, Real, Vector3};
use crate::path::World;

/// Fingertip positions sampled per finger to estimate its workspace.
const WORKSPACE_SAMPLES: usize = 4000;
/// The zone's own fixed seed: one zone per world, whatever the solve's seed.
const ZONE_SEED: u64 = 0x5eed_2007;
/// Most voxels in the zone's grid (a few bit sets of this many bits: tens of megabytes).
const MAX_ZONE_VOXELS: usize = 1 << 28;
/// Voxels per object radius in the pose zone's grid.
const VOXELS_PER_RADIUS: Real = 4.0;

/// The zone where object positions are drawn (thesis 3.2.2, "a coarse estimate of the zone
/// the fingers reach"): the voxels for which every finger's fingertip workspace (sampled
/// within the joint limits) has a point at a distance from the object's centre between the
/// object's inradius and its bounding radius, each plus the tip radius: where a fingertip
/// can touch the object's surface. Much tighter than the reachability spheres, which ignore
/// joint limits and the object's shape.
#[derive(Clone, Debug)]
pub struct PoseZone {
    origin: Point3,
    voxel: Real,
    /// Feasible voxels as (i, j, k) grid coordinates, in increasing order.
    cells: Vec<[u32; 3]>,
}

impl PoseZone {
    /// The zone of a world (deterministic: its own fixed-seed sampling).
    #[must_use]
    pub fn new(world: &World) -> Self {
        use rand::SeedableRng;
        let reach = world.surface.characteristic_length();
        let centroid = world.surface.centroid();
        let inradius =
            if world.surface.contains(&centroid) { world.surface.distance_to_surface(&centroid) } else { 0.0 };
        let mut voxel = reach / VOXELS_PER_RADIUS;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(ZONE_SEED);
        let tips: Vec<Vec<Point3>> =
            world.hand.fingers.iter().map(|f| fingertip_samples(f, WORKSPACE_SAMPLES, &mut rng)).collect();
        let radius = |f: usize| reach + world.hand.fingers[f].tip_radius;
        let mut lower = Point3::new(Real::MAX, Real::MAX, Real::MAX);
        let mut upper = Point3::new(Real::MIN, Real::MIN, Real::MIN);
        for (f, t) in tips.iter().enumerate() {
            for p in t {
                lower = lower.inf(&(p - Vector3::repeat(radius(f))));
                upper = upper.sup(&(p + Vector3::repeat(radius(f))));
            }
        }
        let dims_at = |voxel: Real| -> [usize; 3] {
            std::array::from_fn(|k| (((upper[k] - lower[k]) / voxel).ceil() as usize).max(1))
        };
        // A hand far larger than its object would ask for a grid beyond any memory: coarser
        // voxels then, never more than the cap.
        while voxel < Real::MAX && dims_at(voxel).iter().fold(1usize, |n, &d| n.saturating_mul(d)) > MAX_ZONE_VOXELS {
            voxel *= 2.0;
        }
        let dims = dims_at(voxel);
        let grid = Grid { lower, voxel, dims };
        let half_diagonal = 0.5 * voxel * (3.0 as Real).sqrt();
        let mut feasible: Option<Bits> = None;
        let mut shared: Vec<Stencils> = Vec::new();
        for (f, t) in tips.iter().enumerate() {
            let mut marked = Bits::new(&grid);
            let r_min = (inradius + world.hand.fingers[f].tip_radius - half_diagonal).max(0.0);
            let r_max = radius(f) + half_diagonal;
            // Fingers with the same tip radius share their stencils.
            if !shared.iter().any(|s| s.r_min == r_min && s.r_max == r_max) {
                shared.push(Stencils::new(r_min, r_max, &grid));
            }
            let stencils = shared.iter_mut().find(|s| s.r_min == r_min && s.r_max == r_max);
            mark_shell(t, stencils.expect("just pushed"), &grid, &mut marked);
            feasible = Some(match feasible {
                Some(mut all) => {
                    all.intersect(&marked);
                    all
                }
                None => marked,
            });
        }
        let cells = feasible.map_or_else(Vec::new, |all| all.cells(&grid));
        PoseZone { origin: lower, voxel, cells }
    }

    /// Number of feasible voxels (0: no position lets every finger reach the object).
    #[must_use]
    pub fn volume_cells(&self) -> usize {
        self.cells.len()
    }

    /// Whether `p` lies in a feasible voxel.
    #[must_use]
    pub fn contains(&self, p: &Point3) -> bool {
        let v = (p - self.origin) / self.voxel;
        if v.iter().any(|c| !(*c >= 0.0 && *c < Real::from(u32::MAX))) {
            return false;
        }
        let cell = [v.x as u32, v.y as u32, v.z as u32];
        self.cells.binary_search(&cell).is_ok()
    }

    /// A uniformly distributed position of the zone (None when it is empty).
    pub fn sample_position(&self, rng: &mut impl Rng) -> Option<Point3> {
        if self.cells.is_empty() {
            return None;
        }
        let c = self.cells[rng.random_range(0..self.cells.len())];
        let offset = Vector3::new(
            rng.random::<Real>() + c[0] as Real,
            rng.random::<Real>() + c[1] as Real,
            rng.random::<Real>() + c[2] as Real,
        );
        Some(self.origin + offset * self.voxel)
    }
}

/// The voxel grid of a pose zone.
struct Grid {
    lower: Point3,
    voxel: Real,
    dims: [usize; 3],
}

impl Grid {
    #[cfg(test)]
    fn index(&self, i: usize, j: usize, k: usize) -> usize {
        (i * self.dims[1] + j) * self.dims[2] + k
    }

    /// Coordinate `axis` of the centre of voxel `i` along it.
    fn centre(&self, i: isize, axis: usize) -> Real {
        self.lower[axis] + (i as Real + 0.5) * self.voxel
    }
}

/// Marked voxels of a [`Grid`] as bits, one run of 64-bit words per (i, j) column, bit k of
/// a column for voxel (i, j, k). The padding bits past `dims[2]` are set, so that a window
/// reaching past the column reads as already marked.
struct Bits {
    words_per_column: usize,
    words: Vec<u64>,
}

impl Bits {
    fn new(grid: &Grid) -> Self {
        let words_per_column = grid.dims[2].div_ceil(64);
        let mut words = vec![0u64; grid.dims[0] * grid.dims[1] * words_per_column];
        let tail = grid.dims[2] % 64;
        if tail != 0 {
            for column in words.chunks_mut(words_per_column) {
                column[words_per_column - 1] = !0u64 << tail;
            }
        }
        Bits { words_per_column, words }
    }

    fn column(&mut self, grid: &Grid, i: usize, j: usize) -> &mut [u64] {
        let start = (i * grid.dims[1] + j) * self.words_per_column;
        &mut self.words[start..start + self.words_per_column]
    }

    fn intersect(&mut self, other: &Bits) {
        self.words.iter_mut().zip(&other.words).for_each(|(a, b)| *a &= b);
    }

    /// The marked voxels as (i, j, k), in increasing order.
    fn cells(mut self, grid: &Grid) -> Vec<[u32; 3]> {
        let mut cells = Vec::new();
        for i in 0..grid.dims[0] {
            for j in 0..grid.dims[1] {
                let column = self.column(grid, i, j);
                cells.extend(
                    (0..grid.dims[2])
                        .filter(|&k| column[k / 64] >> (k % 64) & 1 == 1)
                        .map(|k| [i as u32, j as u32, k as u32]),
                );
            }
        }
        cells
    }
}

/// The 64 bits of `column` from bit `start` on (bits outside the column read as set).
fn window(column: &[u64], start: isize) -> u64 {
    let word = |w: isize| usize::try_from(w).ok().and_then(|w| column.get(w)).copied().unwrap_or(!0);
    let (w, r) = (start.div_euclid(64), start.rem_euclid(64) as u32);
    if r == 0 {
        word(w)
    } else {
        (word(w) >> r) | (word(w + 1) << (64 - r))
    }
}

/// Sets the bits of `mask`, shifted to start at bit `start`, in `column` (clipped to it).
fn set_window(column: &mut [u64], start: isize, mask: u64) {
    let mut or = |w: isize, m: u64| {
        if let Some(word) = usize::try_from(w).ok().and_then(|w| column.get_mut(w)) {
            *word |= m;
        }
    };
    let (w, r) = (start.div_euclid(64), start.rem_euclid(64) as u32);
    if r == 0 {
        or(w, mask);
    } else {
        or(w, mask << r);
        or(w + 1, mask >> (64 - r));
    }
}

/// Tip positions are classed by the octant of their voxel they lie in (a sub-cell half a
/// voxel wide): one [`Stencils::class`] per octant serves every tip in it.
const OCTANTS: usize = 8;

/// 64 voxels of a column at offset (di, dj) from a tip's voxel, from k offset `dk` on:
/// `inner` surely in the shell for the tips concerned, `boundary` possibly.
#[derive(Clone, Copy, Default)]
struct StencilWord {
    di: isize,
    dj: isize,
    dk: isize,
    inner: u64,
    boundary: u64,
}

/// The voxels around a voxel holding tips whose centre may lie at a distance in
/// `[r_min, r_max]` of one of them, by the set of octants the tips lie in.
struct Stencils {
    r_min: Real,
    r_max: Real,
    /// Per set of octants (a bit each), every word of the cube of offsets the shell can
    /// reach, in a fixed order (the union of the octants' own).
    dense: Vec<Option<Vec<StencilWord>>>,
    /// The nonzero words of `dense`.
    sparse: Vec<Option<Vec<StencilWord>>>,
}

impl Stencils {
    /// The stencils of the shell `[r_min, r_max]` around tips on `grid`.
    fn new(r_min: Real, r_max: Real, grid: &Grid) -> Self {
        let mut dense = vec![None; 1 << OCTANTS];
        for c in 0..OCTANTS {
            dense[1 << c] = Some(Self::octant([c >> 2, c >> 1 & 1, c & 1], r_min / grid.voxel, r_max / grid.voxel));
        }
        Stencils { r_min, r_max, dense, sparse: vec![None; 1 << OCTANTS] }
    }

    /// For a tip in octant `sub`: it is within the octant's half-diagonal of the octant's
    /// centre, so the distance to that centre (in voxels) decides up to that much.
    fn octant(sub: [usize; 3], r_min: Real, r_max: Real) -> Vec<StencilWord> {
        let slack = 0.25 * (3.0 as Real).sqrt() + 1e-9;
        let centre = sub.map(|s| 0.25 + 0.5 * s as Real);
        let span = (r_max + slack).ceil() as isize + 1;
        // Squared bounds: surely in the shell within [in_lo, in_hi], possibly within [lo, hi].
        let in_lo = (r_min + slack).powi(2);
        let in_hi = if r_max > slack { (r_max - slack).powi(2) } else { -1.0 };
        let lo = if r_min > slack { (r_min - slack).powi(2) } else { 0.0 };
        let hi = (r_max + slack).powi(2);
        let mut words = Vec::new();
        for di in -span..=span {
            for dj in -span..=span {
                let h2 = (di as Real + 0.5 - centre[0]).powi(2) + (dj as Real + 0.5 - centre[1]).powi(2);
                for dk in (-span..=span).step_by(64) {
                    let mut word = StencilWord { di, dj, dk, inner: 0, boundary: 0 };
                    for (bit, k) in (dk..=span.min(dk + 63)).enumerate() {
                        let d2 = h2 + (k as Real + 0.5 - centre[2]).powi(2);
                        if d2 >= in_lo && d2 <= in_hi {
                            word.inner |= 1 << bit;
                        } else if d2 >= lo && d2 <= hi {
                            word.boundary |= 1 << bit;
                        }
                    }
                    words.push(word);
                }
            }
        }
        words
    }

    fn dense(&mut self, set: usize) -> &[StencilWord] {
        if self.dense[set].is_none() {
            // The union of the set without its lowest octant and of that octant's own.
            let lowest = 1 << set.trailing_zeros();
            let mut words = self.dense(set & !lowest).to_vec();
            for (w, x) in words.iter_mut().zip(self.dense[lowest].as_deref().unwrap_or_default()) {
                w.inner |= x.inner;
                w.boundary |= x.boundary;
            }
            self.dense[set] = Some(words);
        }
        self.dense[set].as_deref().unwrap_or_default()
    }

    /// The stencil of a voxel whose tips lie in the octants of `set` (not empty).
    fn union(&mut self, set: usize) -> &[StencilWord] {
        if self.sparse[set].is_none() {
            let mut words = self.dense(set).to_vec();
            words.retain_mut(|w| {
                w.boundary &= !w.inner;
                w.inner | w.boundary != 0
            });
            self.sparse[set] = Some(words);
        }
        self.sparse[set].as_deref().unwrap_or_default()
    }
}

/// Offset of the voxel coordinates packed in a [`locate`] key (20 bits each).
const KEY_OFFSET: isize = 1 << 19;

/// A tip's voxel and the octant of it the tip lies in, packed in a key ordered by voxel.
fn locate(grid: &Grid, p: &Point3) -> u64 {
    let mut key = 0;
    let mut octant = 0;
    for a in 0..3 {
        let u = (p[a] - grid.lower[a]) / grid.voxel;
        // floor without a libm call (this runs for every tip sample).
        let cell = u as isize - isize::from(((u as isize) as Real) > u);
        debug_assert!(cell.abs() < KEY_OFFSET);
        key = key << 20 | (cell + KEY_OFFSET) as u64;
        octant = octant << 1 | u64::from(u - cell as Real >= 0.5);
    }
    key << 3 | octant
}

/// The voxel of a [`locate`] key.
fn key_cell(key: u64) -> [isize; 3] {
    [2, 1, 0].map(|a| (key >> (3 + 20 * a) & 0xf_ffff) as isize - KEY_OFFSET)
}

/// Marks the voxels whose centre lies at a distance in `[r_min, r_max]` of some tip sample.
/// Tips are grouped by voxel; per voxel, the [`Stencils`] of its tips' octants marks the
/// voxels surely in the shell a column word at a time; then only the possible ones not
/// marked yet are decided by their exact distance to the voxel's tips (the construction is
/// part of every solve).
fn mark_shell(tips: &[Point3], stencils: &mut Stencils, grid: &Grid, marked: &mut Bits) {
    let (r_min, r_max) = (stencils.r_min, stencils.r_max);
    let mut located: Vec<(u64, &Point3)> = tips.iter().map(|p| (locate(grid, p), p)).collect();
    located.sort_unstable_by_key(|t| t.0);
    let groups: Vec<_> = located
        .chunk_by(|x, y| x.0 >> 3 == y.0 >> 3)
        .map(|g| (key_cell(g[0].0), g.iter().fold(0, |set, t| set | 1 << (t.0 & 7)), g))
        .collect();
    for (cell, set, _) in &groups {
        for w in stencils.union(*set).iter().filter(|w| w.inner != 0) {
            if let Some((i, j)) = column_of(grid, cell, w) {
                set_window(marked.column(grid, i, j), cell[2] + w.dk, w.inner);
            }
        }
    }
    for (cell, set, group) in &groups {
        for w in stencils.union(*set).iter().filter(|w| w.boundary != 0) {
            let Some((i, j)) = column_of(grid, cell, w) else { continue };
            let column = marked.column(grid, i, j);
            let start = cell[2] + w.dk;
            let mut open = w.boundary & !window(column, start);
            while open != 0 {
                let bit = open.trailing_zeros();
                open &= open - 1;
                let centre = Point3::new(
                    grid.centre(i as isize, 0),
                    grid.centre(j as isize, 1),
                    grid.centre(start + bit as isize, 2),
                );
                if group.iter().any(|t| (r_min..=r_max).contains(&(centre - t.1).norm())) {
                    set_window(column, start, 1 << bit);
                }
            }
        }
    }
}

/// The grid column (i, j) a stencil word reaches from a tip's voxel, if inside the grid.
fn column_of(grid: &Grid, cell: &[isize; 3], w: &StencilWord) -> Option<(usize, usize)> {
    let i = usize::try_from(cell[0] + w.di).ok().filter(|&i| i < grid.dims[0])?;
    let j = usize::try_from(cell[1] + w.dj).ok().filter(|&j| j < grid.dims[1])?;
    Some((i, j))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The voxel-by-voxel definition `mark_shell` computes per column.
    fn mark_shell_brute(tips: &[Point3], r_min: Real, r_max: Real, grid: &Grid, marked: &mut [bool]) {
        for p in tips {
            for i in 0..grid.dims[0] {
                for j in 0..grid.dims[1] {
                    for k in 0..grid.dims[2] {
                        let c = Point3::new(
                            grid.centre(i as isize, 0),
                            grid.centre(j as isize, 1),
                            grid.centre(k as isize, 2),
                        );
                        let d = (c - p).norm();
                        if d >= r_min && d <= r_max {
                            marked[grid.index(i, j, k)] = true;
                        }
                    }
                }
            }
        }
    }

    fn marked_cells(tips: &[Point3], r_min: Real, r_max: Real, grid: &Grid) -> (Vec<[u32; 3]>, Vec<[u32; 3]>) {
        let mut fast = Bits::new(grid);
        mark_shell(tips, &mut Stencils::new(r_min, r_max, grid), grid, &mut fast);
        let mut brute = vec![false; grid.dims.iter().product()];
        mark_shell_brute(tips, r_min, r_max, grid, &mut brute);
        let brute = (0..grid.dims[0])
            .flat_map(|i| (0..grid.dims[1]).flat_map(move |j| (0..grid.dims[2]).map(move |k| [i, j, k])))
            .filter(|&[i, j, k]| brute[grid.index(i, j, k)])
            .map(|c| c.map(|x| x as u32))
            .collect();
        (fast.cells(grid), brute)
    }

    /// Tips inside and around `grid`, a few of them on sub-cell and voxel boundaries.
    fn tips_around(grid: &Grid, count: usize, seed: u64) -> Vec<Point3> {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let extent = |a: usize| grid.voxel * grid.dims[a] as Real;
        (0..count)
            .map(|n| {
                let u: [Real; 3] = std::array::from_fn(|a| rng.random_range(-0.2..1.2) * extent(a));
                let u = if n % 5 == 0 { u.map(|x| (x / grid.voxel * 2.0).round() * grid.voxel / 2.0) } else { u };
                grid.lower + Vector3::new(u[0], u[1], u[2])
            })
            .collect()
    }

    #[test]
    fn shell_marking_by_stencils_matches_the_voxel_by_voxel_definition() {
        let flat = Grid { lower: Point3::new(-0.1, -0.08, -0.05), voxel: 0.01, dims: [20, 16, 12] };
        // Deeper than one 64-bit word per column.
        let tall = Grid { lower: Point3::new(0.02, -0.01, -0.15), voxel: 0.002, dims: [6, 5, 150] };
        let cases = [
            (&flat, vec![(0.0, 0.03), (0.02, 0.045), (0.041, 0.042), (0.1, 0.12), (0.0, 0.35)]),
            (&tall, vec![(0.0, 0.004), (0.01, 0.02), (0.05, 0.08), (0.0, 0.2)]),
        ];
        for (g, (grid, shells)) in cases.into_iter().enumerate() {
            let tips = tips_around(grid, 60, 3 + g as u64);
            for (r_min, r_max) in shells {
                let (fast, brute) = marked_cells(&tips, r_min, r_max, grid);
                assert_eq!(fast, brute, "grid {g}, shell [{r_min}, {r_max}]");
                assert!(!fast.is_empty());
            }
        }
    }
}
