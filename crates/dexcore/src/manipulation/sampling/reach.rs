//! Whether the fingers can reach the object at a given pose (beyond thesis 3.2.2), for the
//! object planned alone ([`crate::manipulation::sampling::object_path`]).
//!
//! The pose zone only says that the object's bounding shell meets each finger's workspace;
//! for a long object that holds poses where no finger reaches it (the pencil lying level
//! high above the palm: no grasp at all along the middle of its straight flip). Here each
//! finger's fingertip workspace is a voxel set (sampled once within the joint limits, dilated
//! by one voxel to close the gaps between samples) and the object's surface a fixed set of
//! uniform samples; at a pose, a finger reaches the object if enough samples, facing its
//! reach-sphere centre, put the fingertip centre (the point pushed out by the tip radius
//! along the normal) in its workspace. The workspace is first eroded by [`DEPTH_FRACTION`]
//! of the finger's reach: a fingertip at the edge of its workspace (the finger stretched
//! out, or curled at a limit) makes grasps that are almost never found, and a path keeping a
//! fingertip only just able to touch the object guided sampling where none was (the pencil
//! flipped in place lies level high above the palm, where no grasp is found).
//!
//! The samples are grouped in small leaves (a ball of points, a cone of normals, a ball of
//! fingertip centres), so a leaf facing away from the finger or out of its workspace is
//! skipped whole; the count is the full scan's.

use rand::SeedableRng;

use crate::geometry::SurfacePoint;
use crate::math::{Isometry3, Point3, Real, Vector3};
use crate::path::World;

/// Uniform surface samples.
pub const SURFACE_SAMPLES: usize = 1024;
/// Surface samples each finger must reach (deep in its workspace) along an object path.
pub const REACHABLE_SAMPLES: usize = 8;
/// Fingertip positions sampled per finger (within its joint limits) to mark its workspace.
pub const WORKSPACE_SAMPLES: usize = 12_000;
/// Fixed seeds of the map's samplings (the fingers' joints, the object's surface): one map
/// per world, whatever the solve's seed.
const WORKSPACE_SEED: u64 = 0x7ac4_2007;
/// See [`WORKSPACE_SEED`].
const SURFACE_SEED: u64 = 0x5a4f_2007;
/// Side of a workspace voxel (m).
pub const WORKSPACE_VOXEL: Real = 0.003;
/// Largest Chebyshev distance (voxels) the workspaces record: balls of radius up to 7
/// voxels (21 mm, more than the leaves' fingertip balls) are told apart from the set as
/// well as with no cap, and building the distances stays a few passes near the set.
const DISTANCE_CAP: u8 = 8;
/// Slack (m) of [`Workspace::may_hold_ball`], far above the rounding of voxel indices.
const BALL_SLACK: Real = 1e-9;
/// How deep inside its workspace (a fraction of the finger's reach) a fingertip must be to
/// count. Chosen on the pencil (`dex bench pencil`): without erosion some seeds go unsolved,
/// deeper erosion makes the path detour and the solves slower.
pub const DEPTH_FRACTION: Real = 0.12;

/// The [`SURFACE_SAMPLES`] fixed uniform samples of `world`'s object surface the map is built
/// on (the same whatever the solve's seed).
#[must_use]
pub fn surface_samples(world: &World) -> Vec<SurfacePoint> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(SURFACE_SEED);
    (0..SURFACE_SAMPLES).map(|_| world.surface.sample(&mut rng)).collect()
}

/// `count` fingertip centres of `finger` (palm frame) at joint values drawn uniformly within
/// its limits from `rng`: the sampled workspace the pose zone and the reach map are built on.
pub fn fingertip_samples(finger: &crate::kinematics::Finger, count: usize, rng: &mut impl rand::Rng) -> Vec<Point3> {
    let mut q = vec![0.0; finger.dof()];
    (0..count)
        .map(|_| {
            finger.sample_joints(rng, &mut q);
            finger.tip_centre(&q)
        })
        .collect()
}

/// A finger's fingertip workspace as a voxel set in the palm frame.
#[derive(Clone, Debug)]
pub struct Workspace {
    lower: Point3,
    dims: [usize; 3],
    /// `dims` as floats, for the range tests of the look-ups (a conversion each was a tenth
    /// of the object path's reach test).
    extent: [Real; 3],
    cells: Vec<bool>,
    /// Per voxel, the Chebyshev distance in voxels to the nearest set voxel (capped),
    /// built by [`Workspace::with_distances`].
    distance: Vec<u8>,
}

impl Workspace {
    /// Marks the voxels of `tips` and their 26 neighbours.
    #[must_use]
    pub fn from_tips(tips: &[Point3]) -> Self {
        let mut lower = Point3::from(Vector3::repeat(Real::MAX));
        let mut upper = Point3::from(Vector3::repeat(Real::MIN));
        for p in tips {
            lower = lower.inf(p);
            upper = upper.sup(p);
        }
        // Room for the dilation on every side.
        lower -= Vector3::repeat(2.0 * WORKSPACE_VOXEL);
        upper += Vector3::repeat(2.0 * WORKSPACE_VOXEL);
        let dims: [usize; 3] = std::array::from_fn(|k| ((upper[k] - lower[k]) / WORKSPACE_VOXEL).ceil() as usize + 1);
        let extent = dims.map(|d| d as Real);
        let mut w =
            Workspace { lower, dims, extent, cells: vec![false; dims[0] * dims[1] * dims[2]], distance: Vec::new() };
        for p in tips {
            let Some(c) = w.cell(p) else { continue };
            for di in 0..3 {
                for dj in 0..3 {
                    for dk in 0..3 {
                        let i = w.index([c[0] + di - 1, c[1] + dj - 1, c[2] + dk - 1]);
                        w.cells[i] = true;
                    }
                }
            }
        }
        w
    }

    /// The workspace of `finger`, from a fixed-seed sampling of its joint ranges.
    #[must_use]
    pub fn of_finger(finger: &crate::kinematics::Finger) -> Self {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(WORKSPACE_SEED);
        Self::from_tips(&fingertip_samples(finger, WORKSPACE_SAMPLES, &mut rng))
    }

    /// The voxels whose whole cube of side `2k + 1` about them is in the set: fingertip
    /// centres at least `k` voxels inside the workspace, away from the joint limits. One pass
    /// per axis (a cube is the sum of three segments): along each grid line a voxel stays
    /// when the run of set voxels it lies in extends `k` more on both sides.
    #[must_use]
    pub fn eroded(&self, k: usize) -> Self {
        let mut w = self.clone();
        let strides = self.strides();
        let mut src = Vec::new();
        for axis in 0..3 {
            src.clone_from(&w.cells);
            let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
            let (n, step) = (w.dims[axis], strides[axis]);
            for i in 0..w.dims[a] {
                for j in 0..w.dims[b] {
                    let line = i * strides[a] + j * strides[b];
                    let mut m = 0;
                    while m < n {
                        if !src[line + m * step] {
                            m += 1;
                            continue;
                        }
                        let start = m;
                        while m < n && src[line + m * step] {
                            m += 1;
                        }
                        // Run start..m; keep start+k ..< m-k.
                        for r in start..m {
                            w.cells[line + r * step] = r >= start + k && r + k < m;
                        }
                    }
                }
            }
        }
        w
    }

    fn index(&self, c: [usize; 3]) -> usize {
        (c[0] * self.dims[1] + c[1]) * self.dims[2] + c[2]
    }

    /// How far apart in `cells` neighbours along each axis are.
    fn strides(&self) -> [usize; 3] {
        [self.dims[1] * self.dims[2], self.dims[2], 1]
    }

    /// The workspace with, per voxel, the Chebyshev distance in voxels to its nearest set
    /// voxel, up to `DISTANCE_CAP` (beyond it, the cap), for [`Workspace::may_hold_ball`].
    /// The Chebyshev distance is separable, `min_y max_k |x_k - y_k|` taken one axis at a
    /// time: a distance along the lines of the last axis, then twice the windowed transform
    /// `d'(x) = min_t max(|t|, d(x + t e_k))`. Capping after each pass changes nothing, as
    /// `min(c, max(a, b)) = max(min(c, a), min(c, b))`, so windows of `DISTANCE_CAP - 1`
    /// on each side suffice.
    #[must_use]
    pub fn with_distances(mut self) -> Self {
        let cap = DISTANCE_CAP;
        let strides = self.strides();
        let [d0, d1, d2] = self.dims;
        // Along the last axis: the distance to the nearest set voxel of the line, by a
        // forward and a backward sweep.
        let mut distance = vec![cap; self.cells.len()];
        for (out, cells) in distance.chunks_exact_mut(d2.max(1)).zip(self.cells.chunks_exact(d2.max(1))) {
            let mut run = cap;
            for (d, &set) in out.iter_mut().zip(cells) {
                run = if set { 0 } else { (run + 1).min(cap) };
                *d = run;
            }
            let mut run = cap;
            for (d, &set) in out.iter_mut().zip(cells).rev() {
                run = if set { 0 } else { (run + 1).min(cap) };
                *d = (*d).min(run);
            }
        }
        // Then along axes 1 and 0, a whole row (axis 1) or plane (axis 0) at a time: the
        // cells are laid out as [outer][n][row], so the voxels at offset t along the axis are
        // one contiguous row away, and the inner loops run over rows.
        let reach = usize::from(cap - 1);
        let mut src = Vec::new();
        for (n, row) in [(d1, strides[1]), (d0, strides[0])] {
            src.clone_from(&distance);
            if row == 0 || n == 0 {
                continue;
            }
            for (block, src_block) in distance.chunks_exact_mut(n * row).zip(src.chunks_exact(n * row)) {
                for m in 0..n {
                    let out = &mut block[m * row..(m + 1) * row];
                    for t in 1..=reach {
                        let t8 = t as u8;
                        for near in [m.checked_sub(t), Some(m + t).filter(|&k| k < n)].into_iter().flatten() {
                            let other = &src_block[near * row..(near + 1) * row];
                            for (d, &v) in out.iter_mut().zip(other) {
                                *d = (*d).min(t8.max(v));
                            }
                        }
                    }
                }
            }
        }
        debug_assert_eq!(distance.len(), d0 * d1 * d2);
        self.distance = distance;
        self
    }

    /// Whether some point within `radius` of `centre` (palm frame) may be in the set:
    /// false only when it is not (voxel indices as [`Workspace::contains`] computes them, up
    /// to `BALL_SLACK`). The centre is first moved to the nearest point of the grid's box,
    /// which brings it no nearer any voxel (projecting onto a convex set shortens
    /// distances); in a voxel `k` voxels (Chebyshev) from the nearest set one, it is at
    /// least `k - 1` voxel sides from every point of the set along some axis. One look-up:
    /// the summed-volume box count it replaces was a fifth of the object path's reach test.
    /// Needs [`Workspace::with_distances`].
    #[must_use]
    pub fn may_hold_ball(&self, centre: &Point3, radius: Real) -> bool {
        let mut index = 0;
        for k in 0..3 {
            let x = (centre[k] - self.lower[k]) * (1.0 / WORKSPACE_VOXEL);
            if x.is_nan() {
                return true; // let the exact test decide
            }
            index = index * self.dims[k] + x.clamp(0.0, self.extent[k] - 1.0) as u32 as usize;
        }
        (Real::from(self.distance[index]) - 1.0) * WORKSPACE_VOXEL <= radius + BALL_SLACK
    }

    fn cell(&self, p: &Point3) -> Option<[usize; 3]> {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let x = (p[k] - self.lower[k]) * (1.0 / WORKSPACE_VOXEL);
            if !(x >= 0.0 && x < self.extent[k]) {
                return None;
            }
            c[k] = x as u32 as usize;
        }
        Some(c)
    }

    /// Whether a fingertip centre at `p` (palm frame) may be reachable.
    #[must_use]
    pub fn contains(&self, p: &Point3) -> bool {
        self.cell(p).is_some_and(|c| self.cells[self.index(c)])
    }

    /// The set voxels, as indices for [`Workspace::voxel_corner`], in increasing order.
    #[must_use]
    pub fn occupied(&self) -> Vec<u32> {
        (0..self.cells.len()).filter(|&i| self.cells[i]).map(|i| i as u32).collect()
    }

    /// The lowest corner of voxel `index` (the voxel spans [`WORKSPACE_VOXEL`] from it).
    #[must_use]
    pub fn voxel_corner(&self, index: u32) -> Point3 {
        let i = index as usize;
        let (a, b, c) = (i / (self.dims[1] * self.dims[2]), (i / self.dims[2]) % self.dims[1], i % self.dims[2]);
        self.lower + Vector3::new(a as Real, b as Real, c as Real) * WORKSPACE_VOXEL
    }
}

/// Surface samples per leaf of the tree that groups them by position
/// ([`ReachMap::reachable_samples`] skips a leaf whose samples all face away from the
/// finger or whose fingertip centres all miss its workspace). Chosen by instruction counts
/// of the object path's reach tests (callgrind on `dex bench sphere_obstacle`): smaller
/// leaves skip too little, larger ones too seldom.
pub const LEAF_SAMPLES: usize = 8;
/// Slack (m) on a leaf's ball, far above the rounding of the transform.
const LEAF_SLACK: Real = 1e-9;

/// A run of samples near one another (object frame): the ball holding their points, the
/// cone holding their normals, and for one finger the ball holding the fingertip centres
/// over them.
#[derive(Clone, Debug)]
struct Leaf {
    samples: std::ops::Range<usize>,
    /// Ball of the sample points.
    point_centre: Point3,
    point_radius: Real,
    /// Normal cone: axis, cosine and sine of its half-angle (a negative cosine when the
    /// cone is a right angle or wider: it bounds nothing).
    axis: Vector3,
    cos_half_angle: Real,
    sin_half_angle: Real,
    /// Ball of the fingertip centres.
    tip_centre: Point3,
    tip_radius: Real,
}

impl Leaf {
    /// Whether some sample of the leaf may face `c` (object frame), `(c - p) . n > 0`: the
    /// largest `(c - centre) . n` over the cone, plus the points' radius, is positive.
    fn may_face(&self, c: &Point3) -> bool {
        if self.cos_half_angle < 0.0 {
            return true;
        }
        let u = c - self.point_centre;
        let (along, length2) = (u.dot(&self.axis), u.norm_squared());
        let across = (length2 - along * along).max(0.0).sqrt();
        // Inside the cone the best normal points straight at c; outside, the cone's edge
        // nearest to it.
        let best = if along >= 0.0 && across * self.cos_half_angle <= along * self.sin_half_angle {
            length2.sqrt()
        } else {
            along * self.cos_half_angle + across * self.sin_half_angle
        };
        best + self.point_radius > -LEAF_SLACK
    }
}

/// The surface samples and the fingers' workspaces of a world.
#[derive(Clone, Debug)]
pub struct ReachMap {
    /// Ordered leaf by leaf.
    samples: Vec<SurfacePoint>,
    /// Eroded by [`DEPTH_FRACTION`]: the object path's test.
    workspaces: Vec<Workspace>,
    /// As sampled (and dilated): where grasp-first generation puts fingertips.
    full: Vec<Workspace>,
    /// Per finger, the leaves.
    leaves: Vec<Vec<Leaf>>,
    /// Per finger, its reach sphere, computed once (it was a twentieth of a reach test).
    spheres: Vec<(Point3, Real)>,
}

/// Orders `samples` so that each run of [`LEAF_SAMPLES`] lies in one cell of a median
/// split (longest axis first, as a k-d tree), and returns the runs.
fn group(samples: &mut [SurfacePoint], offset: usize, out: &mut Vec<std::ops::Range<usize>>) {
    if samples.len() <= LEAF_SAMPLES {
        out.push(offset..offset + samples.len());
        return;
    }
    let (mut lo, mut hi) = (samples[0].point, samples[0].point);
    for s in samples.iter() {
        lo = lo.inf(&s.point);
        hi = hi.sup(&s.point);
    }
    let axis = (hi - lo).imax();
    let mid = samples.len() / 2;
    samples.select_nth_unstable_by(mid, |a, b| a.point[axis].total_cmp(&b.point[axis]));
    let (left, right) = samples.split_at_mut(mid);
    group(left, offset, out);
    group(right, offset + mid, out);
}

impl ReachMap {
    /// The map of `world` (deterministic: fixed-seed samplings).
    #[must_use]
    pub fn new(world: &World) -> Self {
        let mut samples = surface_samples(world);
        let full: Vec<Workspace> = world.hand.fingers.iter().map(Workspace::of_finger).collect();
        let workspaces = full
            .iter()
            .zip(&world.hand.fingers)
            .map(|(w, f)| {
                w.eroded((DEPTH_FRACTION * f.reach_sphere().1 / WORKSPACE_VOXEL).ceil() as usize).with_distances()
            })
            .collect();
        let mut runs = Vec::new();
        group(&mut samples, 0, &mut runs);
        let leaves = world
            .hand
            .fingers
            .iter()
            .map(|f| runs.iter().map(|run| Self::leaf(&samples, run, f.tip_radius)).collect())
            .collect();
        let spheres = world.hand.fingers.iter().map(crate::kinematics::Finger::reach_sphere).collect();
        ReachMap { samples, workspaces, full, leaves, spheres }
    }

    /// Finger `f`'s fingertip workspace as sampled (dilated, not eroded).
    #[must_use]
    pub fn full_workspace(&self, f: usize) -> &Workspace {
        &self.full[f]
    }

    /// The leaf over `samples[run]` for a fingertip of radius `r`.
    fn leaf(samples: &[SurfacePoint], run: &std::ops::Range<usize>, r: Real) -> Leaf {
        let members = &samples[run.clone()];
        let ball = |points: &[Point3]| {
            let centre = Point3::from(points.iter().map(|t| t.coords).sum::<Vector3>() / points.len().max(1) as Real);
            (centre, points.iter().map(|t| (t - centre).norm()).fold(0.0, Real::max) + LEAF_SLACK)
        };
        let (point_centre, point_radius) = ball(&members.iter().map(|s| s.point).collect::<Vec<_>>());
        let (tip_centre, tip_radius) = ball(&members.iter().map(|s| s.above(r)).collect::<Vec<_>>());
        let mean: Vector3 = members.iter().map(|s| s.normal).sum();
        let axis = mean.try_normalize(1e-12).unwrap_or_else(Vector3::z);
        // The widest normal, widened by a little for rounding; a right angle or more and
        // the cone bounds nothing.
        let cos = members.iter().map(|s| s.normal.dot(&axis) / s.normal.norm()).fold(1.0, Real::min) - 1e-9;
        let (cos_half_angle, sin_half_angle) = if cos > 0.0 { (cos, (1.0 - cos * cos).sqrt()) } else { (-1.0, 0.0) };
        Leaf {
            samples: run.clone(),
            point_centre,
            point_radius,
            axis,
            cos_half_angle,
            sin_half_angle,
            tip_centre,
            tip_radius,
        }
    }

    /// How many surface samples finger `f` may touch with the object at `pose`, counting up
    /// to `enough`.
    #[must_use]
    pub fn reachable_samples(&self, world: &World, pose: &Isometry3, f: usize, enough: usize) -> usize {
        self.reachable_samples_from(world, pose, f, enough, &mut 0)
    }

    /// [`Self::reachable_samples`], scanning the leaves from leaf `*first` on (wrapping
    /// round), and leaving in `*first` the leaf where the count was reached or last grew. The
    /// count up to `enough` does not depend on the order; started where the last scan of a
    /// nearby pose found its samples (the steps of an object path's local paths are 1 mm
    /// apart), a reachable finger usually has them in its first leaves instead of after a
    /// fifth of them.
    pub fn reachable_samples_from(
        &self,
        world: &World,
        pose: &Isometry3,
        f: usize,
        enough: usize,
        first: &mut usize,
    ) -> usize {
        let (centre, reach) = self.spheres[f];
        let local_centre = pose.inverse_transform_point(&centre);
        let r = world.hand.fingers[f].tip_radius;
        let limit = (reach + r) * (reach + r);
        // The rotation as a matrix: a third of the flops of a quaternion per sample.
        let (rotation, translation) = (pose.rotation.to_rotation_matrix(), pose.translation.vector);
        let workspace = &self.workspaces[f];
        let leaves = &self.leaves[f];
        let start = if *first < leaves.len() { *first } else { 0 };
        let mut count = 0;
        for l in (start..leaves.len()).chain(0..start) {
            let leaf = &leaves[l];
            // A leaf none of whose samples is within reach of the finger, faces it, or puts
            // a fingertip centre in its workspace is skipped whole, cheapest test first.
            let far = reach + r + leaf.point_radius;
            if (local_centre - leaf.point_centre).norm_squared() > far * far
                || !leaf.may_face(&local_centre)
                || !workspace.may_hold_ball(&(rotation * leaf.tip_centre + translation), leaf.tip_radius)
            {
                continue;
            }
            for s in &self.samples[leaf.samples.clone()] {
                let to_centre = local_centre - s.point;
                if to_centre.norm_squared() > limit || to_centre.dot(&s.normal) <= 0.0 {
                    continue;
                }
                if workspace.contains(&(rotation * s.above(r) + translation)) {
                    count += 1;
                    *first = l;
                    if count >= enough {
                        return count;
                    }
                }
            }
        }
        count
    }

    /// Whether every finger `f` may touch at least `min[f]` surface samples with the object
    /// at `pose`.
    #[must_use]
    pub fn reachable(&self, world: &World, pose: &Isometry3, min: &[usize]) -> bool {
        self.reachable_from(world, pose, min, &mut vec![0; min.len()])
    }

    /// [`Self::reachable`], each finger's scan starting at its leaf in `first` (see
    /// [`Self::reachable_samples_from`]).
    pub fn reachable_from(&self, world: &World, pose: &Isometry3, min: &[usize], first: &mut [usize]) -> bool {
        min.iter()
            .zip(first.iter_mut())
            .enumerate()
            .all(|(f, (&m, l))| m == 0 || self.reachable_samples_from(world, pose, f, m, l) >= m)
    }

    /// Per finger, the samples a pose must let it touch to be as reachable as `start` and
    /// `goal`: [`REACHABLE_SAMPLES`], or fewer where an endpoint has fewer (so the endpoints
    /// always pass; a finger that reaches neither deep inside its workspace is not asked to).
    #[must_use]
    pub fn thresholds(&self, world: &World, start: &Isometry3, goal: &Isometry3) -> Vec<usize> {
        (0..self.workspaces.len())
            .map(|f| {
                let at = |p: &Isometry3| self.reachable_samples(world, p, f, REACHABLE_SAMPLES);
                at(start).min(at(goal))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn workspace_holds_its_tips_and_their_neighbours_only() {
        let tips = [Point3::new(0.0, 0.0, 0.0), Point3::new(0.05, 0.0, 0.02)];
        let w = Workspace::from_tips(&tips);
        for p in &tips {
            assert!(w.contains(p));
            assert!(w.contains(&(p + Vector3::new(0.9, -0.9, 0.5) * WORKSPACE_VOXEL)));
        }
        assert!(!w.contains(&Point3::new(0.025, 0.0, 0.01)), "between the tips");
        assert!(!w.contains(&Point3::new(0.0, 0.0, 3.0 * WORKSPACE_VOXEL)), "three voxels away");
        assert!(!w.contains(&Point3::new(1.0, 0.0, 0.0)), "outside the grid");
        assert!(!w.contains(&Point3::new(Real::NAN, 0.0, 0.0)));
    }

    #[test]
    fn erosion_keeps_the_voxels_deep_inside() {
        // A straight row of tips: 3 voxels thick once dilated, so eroding by 1 keeps the
        // middle layer only (away from the row's ends), and by 2 keeps nothing.
        let tips: Vec<Point3> = (0..20).map(|i| Point3::new(i as Real * WORKSPACE_VOXEL, 0.0, 0.0)).collect();
        let w = Workspace::from_tips(&tips);
        let count = |w: &Workspace| w.cells.iter().filter(|c| **c).count();
        assert_eq!(w.eroded(1).cells, eroded_brute(&w, 1).cells);
        assert_eq!(count(&w.eroded(1)), 20);
        assert_eq!(count(&w.eroded(2)), 0);
        assert!(
            w.eroded(1).contains(&tips[5])
                && !w.eroded(1).contains(&(tips[5] + Vector3::new(0.0, WORKSPACE_VOXEL, 0.0)))
        );
        // A real finger's workspace.
        let scene = crate::scene::Scene::load(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/sphere.toml"),
        )
        .expect("bundled scene");
        let f = Workspace::of_finger(&scene.hand.fingers[0]);
        let e = f.eroded(3);
        assert_eq!(e.cells, eroded_brute(&f, 3).cells);
        assert!(count(&e) > 0 && count(&e) < count(&f) / 2, "{} of {}", count(&e), count(&f));
    }

    /// The cube definition of [`Workspace::eroded`], voxel by voxel.
    fn eroded_brute(w: &Workspace, k: usize) -> Workspace {
        {
            let mut e = w.clone();
            for i in 0..w.dims[0] {
                for j in 0..w.dims[1] {
                    for l in 0..w.dims[2] {
                        let c = [i as isize, j as isize, l as isize];
                        let k = k as isize;
                        let inside = |d: [isize; 3]| {
                            (0..3).all(|a| d[a] >= 0 && (d[a] as usize) < w.dims[a])
                                && w.cells[w.index([d[0] as usize, d[1] as usize, d[2] as usize])]
                        };
                        let deep = (-k..=k)
                            .all(|x| (-k..=k).all(|y| (-k..=k).all(|z| inside([c[0] + x, c[1] + y, c[2] + z]))));
                        let idx = e.index([i, j, l]);
                        e.cells[idx] = deep;
                    }
                }
            }
            e
        }
    }

    #[test]
    fn distances_are_the_capped_chebyshev_distances_to_the_set() {
        // Sparse random sets and a real finger's workspace, against the definition.
        use rand::Rng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let tips: Vec<Point3> =
            (0..12).map(|_| Point3::from(Vector3::from_fn(|_, _| rng.random_range(0.0..0.08)))).collect();
        let scene = crate::scene::Scene::load(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/sphere.toml"),
        )
        .expect("bundled scene");
        let finger = Workspace::of_finger(&scene.hand.fingers[0]).eroded(4);
        let mut empty = Workspace::from_tips(&tips[..2]);
        empty.cells.iter_mut().for_each(|c| *c = false);
        for w in [Workspace::from_tips(&tips), finger, empty] {
            let d = w.clone().with_distances().distance;
            let reach = isize::from(DISTANCE_CAP) - 1;
            let mut checked = 0;
            for i in (0..w.cells.len()).step_by(7) {
                let c = w.coords(i).map(|x| x as isize);
                // The nearest set voxel within the cube the cap allows, by brute force.
                let mut exact = usize::from(DISTANCE_CAP);
                for x in -reach..=reach {
                    for y in -reach..=reach {
                        for z in -reach..=reach {
                            let n = [c[0] + x, c[1] + y, c[2] + z];
                            if (0..3).all(|k| n[k] >= 0 && (n[k] as usize) < w.dims[k])
                                && w.cells[w.index(n.map(|v| v as usize))]
                            {
                                exact = exact.min(x.unsigned_abs().max(y.unsigned_abs()).max(z.unsigned_abs()));
                            }
                        }
                    }
                }
                assert_eq!(usize::from(d[i]), exact, "voxel {c:?}");
                checked += 1;
            }
            assert!(checked > 100);
        }
    }

    impl Workspace {
        fn coords(&self, i: usize) -> [usize; 3] {
            [i / (self.dims[1] * self.dims[2]), (i / self.dims[2]) % self.dims[1], i % self.dims[2]]
        }
    }

    #[test]
    fn a_ball_meeting_a_set_voxel_is_never_ruled_out() {
        // Balls about a real finger's eroded workspace, inside its grid and beyond: whenever
        // one meets the box of a set voxel, the distance look-up must let it through.
        use rand::Rng;
        let scene = crate::scene::Scene::load(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/sphere.toml"),
        )
        .expect("bundled scene");
        let w = Workspace::of_finger(&scene.hand.fingers[0]).eroded(4).with_distances();
        let set: Vec<Point3> = w.occupied().into_iter().map(|i| w.voxel_corner(i)).collect();
        assert!(!set.is_empty());
        let (lo, hi) = (w.lower, w.lower + Vector3::from(w.extent) * WORKSPACE_VOXEL);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let (mut met, mut ruled_out, mut let_through) = (0, 0, 0);
        for i in 0..3000 {
            // Every other centre within 15 mm of a set voxel, where the answer is close.
            let centre = if i % 2 == 0 {
                Point3::from(Vector3::from_fn(|k, _| rng.random_range(lo[k] - 0.02..hi[k] + 0.02)))
            } else {
                set[rng.random_range(0..set.len())] + Vector3::from_fn(|_, _| rng.random_range(-0.015..0.015))
            };
            let radius = rng.random_range(0.0..0.025);
            let meets = set.iter().any(|corner| {
                let nearest =
                    Point3::from(Vector3::from_fn(|k, _| centre[k].clamp(corner[k], corner[k] + WORKSPACE_VOXEL)));
                (nearest - centre).norm() <= radius
            });
            let may = w.may_hold_ball(&centre, radius);
            if meets {
                met += 1;
                assert!(may, "centre {centre:?} radius {radius}");
            } else if may {
                let_through += 1;
            } else {
                ruled_out += 1;
            }
        }
        assert!(met > 300 && ruled_out > 1000, "{met} meeting, {ruled_out} ruled out, {let_through} let through");
        assert!(w.may_hold_ball(&Point3::new(Real::NAN, 0.0, 0.0), 0.0));
    }

    #[test]
    fn a_finger_workspace_holds_the_tips_of_other_joint_values() {
        // Tips from other joint values than the map's own samples: the dilation covers them.
        let scene = crate::scene::Scene::load(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/sphere.toml"),
        )
        .expect("bundled scene");
        let finger = &scene.hand.fingers[0];
        let w = Workspace::of_finger(finger);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(99);
        let (mut missed, mut q) = (0, vec![0.0; finger.dof()]);
        for _ in 0..2000 {
            finger.sample_joints(&mut rng, &mut q);
            missed += usize::from(!w.contains(&finger.tip_centre(&q)));
        }
        assert!(missed <= 10, "{missed} of 2000 reachable tips outside the workspace");
    }

    #[test]
    fn skipping_leaves_counts_what_a_scan_of_every_sample_counts() {
        // Random poses over the pose zone and near the start: the leaf tests only ever skip
        // samples the per-sample test rejects.
        for name in ["sphere_obstacle", "box"] {
            let scene = crate::scene::Scene::load(
                &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenes/{name}.toml")),
            )
            .expect("bundled scene");
            let world = crate::manipulation::PlanningWorld::new(&scene);
            let map = world.reach_map();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
            let (mut some, mut none) = (0, 0);
            for i in 0..400 {
                let p = if i % 2 == 0 {
                    world.pose_zone().sample_position(&mut rng).expect("a zone")
                } else {
                    Point3::from(scene.start.object_pose.translation.vector)
                };
                let pose = Isometry3::from_parts(p.coords.into(), crate::config::random_rotation(&mut rng));
                for f in 0..world.finger_count() {
                    let scan = |enough: usize| {
                        let finger = &world.hand.fingers[f];
                        let (centre, reach) = finger.reach_sphere();
                        let c = pose.inverse_transform_point(&centre);
                        let limit = (reach + finger.tip_radius).powi(2);
                        let (rotation, translation) = (pose.rotation.to_rotation_matrix(), pose.translation.vector);
                        let n = map
                            .samples
                            .iter()
                            .filter(|s| {
                                (c - s.point).norm_squared() <= limit
                                    && (c - s.point).dot(&s.normal) > 0.0
                                    && map.workspaces[f]
                                        .contains(&(rotation * s.above(finger.tip_radius) + translation))
                            })
                            .count();
                        n.min(enough)
                    };
                    for enough in [1, 8, SURFACE_SAMPLES] {
                        assert_eq!(
                            map.reachable_samples(&world, &pose, f, enough),
                            scan(enough),
                            "{name} finger {f} pose {pose:?}"
                        );
                    }
                    if scan(1) > 0 {
                        some += 1
                    } else {
                        none += 1
                    }
                }
            }
            assert!(some > 100 && none > 100, "{name}: {some} reaching, {none} not");
        }
    }

    #[test]
    fn the_pencil_is_reachable_upright_and_lying_low_not_lying_high() {
        let scene = crate::scene::Scene::load(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/pencil.toml"),
        )
        .expect("bundled scene");
        let world = crate::manipulation::PlanningWorld::new(&scene);
        let map = ReachMap::new(&world);
        let upright = Isometry3::translation(0.0, 0.0, 0.14);
        let level = |z: Real| {
            Isometry3::from_parts(
                crate::math::Translation3::new(0.0, 0.0, z),
                crate::math::UnitQuaternion::from_euler_angles(std::f64::consts::FRAC_PI_2, 0.0, 0.0),
            )
        };
        let min = map.thresholds(&world, &upright, &upright);
        assert_eq!(min, vec![REACHABLE_SAMPLES; 4], "held upright, every finger reaches deep");
        assert!(map.reachable(&world, &upright, &min));
        assert!(!map.reachable(&world, &level(0.14), &[1; 4]), "level at the upright centre's height: out of reach");
        assert!(map.reachable(&world, &level(0.10), &min), "level 4 cm lower: within reach");
    }
}
