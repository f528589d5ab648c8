//! Whether the fingers can reach the object at a given pose (beyond thesis 3.2.2), for the
//! object planned alone ([`super::object_path`]).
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
//! fingertip only just able to touch the object guided sampling where none was (the pencil,
//! seed 1: 0 valid of 93 000 guided attempts along the middle 40% of its straight flip, and
//! still almost none with the uneroded test, its path lying level at 12 cm).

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
/// Side of a workspace voxel (m).
pub const WORKSPACE_VOXEL: Real = 0.003;
/// How deep inside its workspace (a fraction of the finger's reach) a fingertip must be to
/// count. Measured on the pencil, seeds 0-7 (`dex bench pencil --runs 8`), as voxels of 3 mm
/// for the thesis hand (reach 0.11 m): 0 voxels, 6 of 8 solved; 4 (0.11), 8 of 8, mean
/// 9.5 s; 5 (0.14), 8 of 8, 6.1 s; 6, 8 of 8, 23.7 s.
pub const DEPTH_FRACTION: Real = 0.12;

/// A finger's fingertip workspace as a voxel set in the palm frame.
#[derive(Clone, Debug)]
pub struct Workspace {
    lower: Point3,
    dims: [usize; 3],
    cells: Vec<bool>,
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
        let mut w = Workspace { lower, dims, cells: vec![false; dims[0] * dims[1] * dims[2]] };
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
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x7ac4_2007);
        let mut q = vec![0.0; finger.dof()];
        let tips: Vec<Point3> = (0..WORKSPACE_SAMPLES)
            .map(|_| {
                finger.sample_joints(&mut rng, &mut q);
                finger.tip_centre(&q)
            })
            .collect();
        Self::from_tips(&tips)
    }

    /// The voxels whose whole cube of side `2k + 1` about them is in the set: fingertip
    /// centres at least `k` voxels inside the workspace, away from the joint limits. One pass
    /// per axis (a cube is the sum of three segments): along each grid line a voxel stays
    /// when the run of set voxels it lies in extends `k` more on both sides.
    #[must_use]
    pub fn eroded(&self, k: usize) -> Self {
        let mut w = self.clone();
        for axis in 0..3 {
            let src = w.cells.clone();
            let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
            for i in 0..w.dims[a] {
                for j in 0..w.dims[b] {
                    let at = |m: usize| {
                        let mut c = [0; 3];
                        (c[axis], c[a], c[b]) = (m, i, j);
                        c
                    };
                    let mut m = 0;
                    while m < w.dims[axis] {
                        if !src[w.index(at(m))] {
                            m += 1;
                            continue;
                        }
                        let start = m;
                        while m < w.dims[axis] && src[w.index(at(m))] {
                            m += 1;
                        }
                        // Run start..m; keep start+k ..< m-k.
                        for r in start..m {
                            let idx = w.index(at(r));
                            w.cells[idx] = r >= start + k && r + k < m;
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

    fn cell(&self, p: &Point3) -> Option<[usize; 3]> {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let x = (p[k] - self.lower[k]) * (1.0 / WORKSPACE_VOXEL);
            if !(x >= 0.0 && x < self.dims[k] as Real) {
                return None;
            }
            c[k] = x as usize;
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

/// The surface samples and the fingers' workspaces of a world.
#[derive(Clone, Debug)]
pub struct ReachMap {
    samples: Vec<SurfacePoint>,
    /// Eroded by [`DEPTH_FRACTION`]: the object path's test.
    workspaces: Vec<Workspace>,
    /// As sampled (and dilated): where grasp-first generation puts fingertips.
    full: Vec<Workspace>,
}

impl ReachMap {
    /// The map of `world` (deterministic: fixed-seed samplings).
    #[must_use]
    pub fn new(world: &World) -> Self {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x5a4f_2007);
        let samples: Vec<SurfacePoint> = (0..SURFACE_SAMPLES).map(|_| world.surface.sample(&mut rng)).collect();
        let full: Vec<Workspace> = world.hand.fingers.iter().map(Workspace::of_finger).collect();
        let workspaces = full
            .iter()
            .zip(&world.hand.fingers)
            .map(|(w, f)| w.eroded((DEPTH_FRACTION * f.reach_sphere().1 / WORKSPACE_VOXEL).ceil() as usize))
            .collect();
        ReachMap { samples, workspaces, full }
    }

    /// Finger `f`'s fingertip workspace as sampled (dilated, not eroded).
    #[must_use]
    pub fn full_workspace(&self, f: usize) -> &Workspace {
        &self.full[f]
    }

    /// How many surface samples finger `f` may touch with the object at `pose`, counting up
    /// to `enough`.
    #[must_use]
    pub fn reachable_samples(&self, world: &World, pose: &Isometry3, f: usize, enough: usize) -> usize {
        let finger = &world.hand.fingers[f];
        let (centre, reach) = finger.reach_sphere();
        let local_centre = pose.inverse_transform_point(&centre);
        let r = finger.tip_radius;
        let limit = (reach + r) * (reach + r);
        // The rotation as a matrix: a third of the flops of a quaternion per sample.
        let (rotation, translation) = (pose.rotation.to_rotation_matrix(), pose.translation.vector);
        let mut count = 0;
        for s in &self.samples {
            let to_centre = local_centre - s.point;
            if to_centre.norm_squared() > limit || to_centre.dot(&s.normal) <= 0.0 {
                continue;
            }
            if self.workspaces[f].contains(&(rotation * (s.point + s.normal * r) + translation)) {
                count += 1;
                if count >= enough {
                    break;
                }
            }
        }
        count
    }

    /// Whether every finger `f` may touch at least `min[f]` surface samples with the object
    /// at `pose`.
    #[must_use]
    pub fn reachable(&self, world: &World, pose: &Isometry3, min: &[usize]) -> bool {
        min.iter().enumerate().all(|(f, &m)| m == 0 || self.reachable_samples(world, pose, f, m) >= m)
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
        assert!(w.eroded(1).contains(&tips[5]) && !w.eroded(1).contains(&(tips[5] + Vector3::new(0.0, WORKSPACE_VOXEL, 0.0))));
        // A real finger's workspace.
        let scene = crate::scene::Scene::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/sphere.toml")).expect("bundled scene");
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
                        let inside = |d: [isize; 3]| (0..3).all(|a| d[a] >= 0 && (d[a] as usize) < w.dims[a]) && w.cells[w.index([d[0] as usize, d[1] as usize, d[2] as usize])];
                        let deep = (-k..=k).all(|x| (-k..=k).all(|y| (-k..=k).all(|z| inside([c[0] + x, c[1] + y, c[2] + z]))));
                        let idx = e.index([i, j, l]);
                        e.cells[idx] = deep;
                    }
                }
            }
            e
        }
    }

    #[test]
    fn a_finger_workspace_holds_the_tips_of_other_joint_values() {
        // Tips from other joint values than the map's own samples: the dilation covers them.
        let scene = crate::scene::Scene::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/sphere.toml")).expect("bundled scene");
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
    fn the_pencil_is_reachable_upright_and_lying_low_not_lying_high() {
        let scene = crate::scene::Scene::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/pencil.toml")).expect("bundled scene");
        let world = World::new(&scene);
        let map = ReachMap::new(&world);
        let upright = Isometry3::translation(0.0, 0.0, 0.14);
        let level = |z: Real| Isometry3::from_parts(crate::math::Translation3::new(0.0, 0.0, z), crate::math::UnitQuaternion::from_euler_angles(std::f64::consts::FRAC_PI_2, 0.0, 0.0));
        let min = map.thresholds(&world, &upright, &upright);
        assert_eq!(min, vec![REACHABLE_SAMPLES; 4], "held upright, every finger reaches deep");
        assert!(map.reachable(&world, &upright, &min));
        assert!(!map.reachable(&world, &level(0.14), &[1; 4]), "level at the upright centre's height: out of reach");
        assert!(map.reachable(&world, &level(0.10), &min), "level 4 cm lower: within reach");
    }
}
