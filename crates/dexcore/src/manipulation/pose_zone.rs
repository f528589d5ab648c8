//! The zone object positions are drawn in (thesis 3.2.2, "a coarse estimate of the zone the
//! fingers reach"): voxels from which every finger's sampled fingertip workspace can touch
//! the object's surface. Built once per [`World`] (see [`World::pose_zone`]).

use rand::Rng;

use crate::math::{Point3, Real, Vector3};
use crate::path::World;

/// Fingertip positions sampled per finger to estimate its workspace.
const WORKSPACE_SAMPLES: usize = 4000;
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
        let inradius = if world.surface.contains(&centroid) { world.surface.distance_to_surface(&centroid) } else { 0.0 };
        let voxel = reach / VOXELS_PER_RADIUS;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x5eed_2007);
        let tips: Vec<Vec<Point3>> = world.hand.fingers.iter().map(|f| {
            (0..WORKSPACE_SAMPLES).map(|_| {
                let q: Vec<Real> = f.joints.iter().map(|j| rng.random_range(j.limits[0]..=j.limits[1])).collect();
                f.tip_centre(&q)
            }).collect()
        }).collect();
        let radius = |f: usize| reach + world.hand.fingers[f].tip_radius;
        let mut lower = Point3::new(Real::MAX, Real::MAX, Real::MAX);
        let mut upper = Point3::new(Real::MIN, Real::MIN, Real::MIN);
        for (f, t) in tips.iter().enumerate() {
            for p in t {
                lower = lower.inf(&(p - Vector3::repeat(radius(f))));
                upper = upper.sup(&(p + Vector3::repeat(radius(f))));
            }
        }
        let dims: [usize; 3] = std::array::from_fn(|k| (((upper[k] - lower[k]) / voxel).ceil() as usize).max(1));
        let grid = Grid { lower, voxel, dims };
        let index = |i: usize, j: usize, k: usize| grid.index(i, j, k);
        let mut count = vec![0u8; dims[0] * dims[1] * dims[2]];
        let mut marked = vec![false; count.len()];
        let half_diagonal = 0.5 * voxel * (3.0 as Real).sqrt();
        for (f, t) in tips.iter().enumerate() {
            marked.iter_mut().for_each(|m| *m = false);
            let r = radius(f);
            let r_min = (inradius + world.hand.fingers[f].tip_radius - half_diagonal).max(0.0);
            mark_shell(t, r_min, r + half_diagonal, &grid, &mut marked);
            for (c, m) in count.iter_mut().zip(&marked) {
                *c += u8::from(*m);
            }
        }
        let n = world.finger_count() as u8;
        let mut cells = Vec::new();
        for i in 0..dims[0] {
            for j in 0..dims[1] {
                for k in 0..dims[2] {
                    if count[index(i, j, k)] == n {
                        cells.push([i as u32, j as u32, k as u32]);
                    }
                }
            }
        }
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
        let offset = Vector3::new(rng.random::<Real>() + c[0] as Real, rng.random::<Real>() + c[1] as Real, rng.random::<Real>() + c[2] as Real);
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
    fn index(&self, i: usize, j: usize, k: usize) -> usize {
        (i * self.dims[1] + j) * self.dims[2] + k
    }

    /// Coordinate `axis` of the centre of voxel `i` along it.
    fn centre(&self, i: isize, axis: usize) -> Real {
        self.lower[axis] + (i as Real + 0.5) * self.voxel
    }
}

/// Marks the voxels whose centre lies at a distance in `[r_min, r_max]` of some tip sample:
/// per voxel column (i, j), the range of k follows in closed form, so the cost is per column,
/// not per voxel (the construction is part of every solve).
fn mark_shell(tips: &[Point3], r_min: Real, r_max: Real, grid: &Grid, marked: &mut [bool]) {
    let span = (r_max / grid.voxel).ceil() as isize + 1;
    let dims = grid.dims.map(|d| d as isize);
    for p in tips {
        let c: [isize; 3] = std::array::from_fn(|k| ((p[k] - grid.lower[k]) / grid.voxel).floor() as isize);
        for i in (c[0] - span).max(0)..=(c[0] + span).min(dims[0] - 1) {
            for j in (c[1] - span).max(0)..=(c[1] + span).min(dims[1] - 1) {
                // |dz| within [sqrt(r_min^2 - h^2), sqrt(r_max^2 - h^2)] for this column.
                let h2 = (grid.centre(i, 0) - p[0]).powi(2) + (grid.centre(j, 1) - p[1]).powi(2);
                if h2 > r_max * r_max {
                    continue;
                }
                let dz_max = (r_max * r_max - h2).sqrt();
                let dz_min = (r_min * r_min - h2).max(0.0).sqrt();
                let k_of = |z: Real| (z - grid.lower[2]) / grid.voxel - 0.5;
                for (from, to) in [(p[2] - dz_max, p[2] - dz_min), (p[2] + dz_min, p[2] + dz_max)] {
                    let k0 = k_of(from).ceil().max(0.0);
                    let k1 = k_of(to).floor().min(dims[2] as Real - 1.0);
                    if k1 < k0 {
                        continue;
                    }
                    for k in k0 as usize..=k1 as usize {
                        marked[grid.index(i as usize, j as usize, k)] = true;
                    }
                }
            }
        }
    }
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
                        let c = Point3::new(grid.centre(i as isize, 0), grid.centre(j as isize, 1), grid.centre(k as isize, 2));
                        let d = (c - p).norm();
                        if d >= r_min && d <= r_max {
                            marked[grid.index(i, j, k)] = true;
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn shell_marking_by_columns_matches_the_voxel_by_voxel_definition() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let grid = Grid { lower: Point3::new(-0.1, -0.08, -0.05), voxel: 0.01, dims: [20, 16, 12] };
        let tips: Vec<Point3> = (0..40).map(|_| Point3::new(rng.random_range(-0.1..0.1), rng.random_range(-0.08..0.08), rng.random_range(-0.05..0.07))).collect();
        for (r_min, r_max) in [(0.0, 0.03), (0.02, 0.045), (0.041, 0.042)] {
            let (mut fast, mut brute) = (vec![false; 20 * 16 * 12], vec![false; 20 * 16 * 12]);
            mark_shell(&tips, r_min, r_max, &grid, &mut fast);
            mark_shell_brute(&tips, r_min, r_max, &grid, &mut brute);
            let differ = fast.iter().zip(&brute).filter(|(a, b)| a != b).count();
            assert_eq!(differ, 0, "shell [{r_min}, {r_max}]: {differ} voxels differ");
            assert!(fast.iter().any(|m| *m));
        }
    }
}
