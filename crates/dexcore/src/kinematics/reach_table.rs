//! A numerical finger's fingertip workspace as a voxel table (thesis 2.1.3, 3.2.2): which
//! tip-centre targets the finger may reach, and a joint vector that reaches near each.
//!
//! The reachability sphere of 3.2.2 bounds the workspace loosely: on the Allegro-like and
//! human-like hands only about 5% of its volume is reachable, and a damped-least-squares
//! IK that fails costs every restart's descent. A grasp search draws contacts that are mostly
//! out of reach, so it consults this table first: a target whose voxel and neighbours
//! no joint sample reached is refused at the price of one lookup, and a reachable one is
//! solved from the joints of a sample that landed next to it, which converges in a few
//! iterations where a start from the middle of the range took tens.
//!
//! The table is approximate in one direction only through its sampling: a reachable target
//! in a corner of the workspace that no sample's voxel neighbourhood covers is refused (the
//! unit test bounds how often, far below a grasp search's other losses). The planner's
//! checks never use it: it only chooses which IK calls to make and where they start.

use super::finger::Finger;
use crate::math::{Point3, Real, Vector3};

/// Joint samples drawn per finger (fixed seed).
pub const REACH_TABLE_SAMPLES: usize = 20_000;
/// Voxel edge (m): a fingertip's size, so that a voxel's neighbourhood is about a contact's
/// uncertainty.
pub const REACH_TABLE_VOXEL: Real = 0.004;

/// Most voxels a table takes along each axis: 128^3 cells of 4 bytes, 8 MB a finger.
pub const REACH_TABLE_MAX_SIDE: usize = 128;

/// No sample in the voxel or its neighbourhood.
const EMPTY: u32 = u32::MAX;

/// The voxels a finger's tip centre reaches, each with a joint vector reaching into it or
/// next to it.
#[derive(Clone, Debug)]
pub struct ReachTable {
    /// Corner of voxel (0, 0, 0), world frame.
    corner: Point3,
    voxel: Real,
    dims: [usize; 3],
    /// Per voxel (x fastest): the index of its seed, or [`EMPTY`].
    cells: Vec<u32>,
    /// The seeds' joint vectors, `dof` values each.
    seeds: Vec<Real>,
    dof: usize,
}

impl ReachTable {
    /// Samples `samples` joint vectors of `finger` uniformly within its limits (fixed seed)
    /// and bins their tip centres in voxels of edge `voxel`, coarser for a finger so long
    /// that its reach sphere would take more than [`REACH_TABLE_MAX_SIDE`] voxels across (memory stays
    /// bounded whatever the hand file); every voxel next to a reached one
    /// (26-neighbourhood) is reached too, with a neighbour's seed. `None` when the finger's
    /// reach is not a finite size or `voxel` not positive (a hand built in code).
    #[must_use]
    pub fn sample(finger: &Finger, samples: usize, voxel: Real) -> Option<ReachTable> {
        use rand::SeedableRng;
        let (centre, radius) = finger.reach_sphere();
        if !(radius.is_finite() && centre.coords.iter().all(|c| c.is_finite()) && voxel > 0.0) {
            return None;
        }
        // Two voxels of margin each side, so that the dilation never leaves the table.
        let voxel = voxel.max(2.0 * radius / (REACH_TABLE_MAX_SIDE - 6) as Real);
        let half = radius + 2.0 * voxel;
        let side = ((2.0 * half / voxel).ceil() as usize + 1).min(REACH_TABLE_MAX_SIDE);
        let dof = finger.dof();
        let mut table = ReachTable {
            corner: centre - Vector3::repeat(half),
            voxel,
            dims: [side; 3],
            cells: vec![EMPTY; side * side * side],
            seeds: Vec::new(),
            dof,
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let mut q = vec![0.0; dof];
        let mut sampled = Vec::new();
        for _ in 0..samples {
            finger.sample_joints(&mut rng, &mut q);
            if let Some(cell) = table.cell_of(&finger.tip_centre(&q)) {
                if table.cells[cell] == EMPTY {
                    table.cells[cell] = sampled.len() as u32;
                    table.seeds.extend_from_slice(&q);
                    sampled.push(cell);
                }
            }
        }
        table.dilate(&sampled);
        Some(table)
    }

    /// Gives every empty voxel next to a sampled one the seed of the first sampled
    /// neighbour (in the samples' order), from the sampled voxels only.
    fn dilate(&mut self, sampled: &[usize]) {
        let [nx, ny, _] = self.dims;
        for &cell in sampled {
            let (x, y, z) = (cell % nx, (cell / nx) % ny, cell / (nx * ny));
            for j in neighbours(x, y, z, self.dims) {
                if self.cells[j] == EMPTY {
                    self.cells[j] = self.cells[cell];
                }
            }
        }
    }

    /// The voxel holding `p`, if inside the table.
    fn cell_of(&self, p: &Point3) -> Option<usize> {
        let local = (p - self.corner) / self.voxel;
        let mut index = [0usize; 3];
        for k in 0..3 {
            let v = local[k].floor();
            if !(v >= 0.0 && v < self.dims[k] as Real) {
                return None;
            }
            index[k] = v as usize;
        }
        Some(index[0] + self.dims[0] * (index[1] + self.dims[1] * index[2]))
    }

    /// Joints of a sample whose tip centre lies in `target`'s voxel or next to it; `None`
    /// when no sample came near (the target is taken to be out of reach).
    #[must_use]
    pub fn seed(&self, target: &Point3) -> Option<&[Real]> {
        let cell = self.cell_of(target)?;
        let s = self.cells[cell];
        (s != EMPTY).then(|| &self.seeds[s as usize * self.dof..(s as usize + 1) * self.dof])
    }

    /// Number of voxels that samples reached (before the neighbourhood is added).
    #[must_use]
    pub fn sampled_voxels(&self) -> usize {
        self.seeds.len() / self.dof.max(1)
    }
}

/// Indices of the voxels around `(x, y, z)` within `dims`, in a fixed order.
fn neighbours(x: usize, y: usize, z: usize, dims: [usize; 3]) -> impl Iterator<Item = usize> {
    let [nx, ny, nz] = dims;
    (-1i64..=1).flat_map(|dz| (-1i64..=1).flat_map(move |dy| (-1i64..=1).map(move |dx| (dx, dy, dz)))).filter_map(
        move |(dx, dy, dz)| {
            let (a, b, c) = (x as i64 + dx, y as i64 + dy, z as i64 + dz);
            let inside = a >= 0 && b >= 0 && c >= 0 && a < nx as i64 && b < ny as i64 && c < nz as i64;
            inside.then(|| a as usize + nx * (b as usize + ny * c as usize))
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Isometry3, UnitQuaternion};
    use rand::{Rng, SeedableRng};

    /// An Allegro-like finger (abduction, three flexions: one joint more than the tip
    /// position needs) on a tilted base.
    fn four_joint_finger() -> Finger {
        let mut f = crate::kinematics::ik::tests::four_joint_finger();
        f.base = Isometry3::from_parts(
            Vector3::new(0.02, -0.01, 0.03).into(),
            UnitQuaternion::from_euler_angles(0.2, -0.9, 0.3),
        );
        f
    }

    fn table(f: &Finger) -> ReachTable {
        ReachTable::sample(f, REACH_TABLE_SAMPLES, REACH_TABLE_VOXEL).expect("finite finger")
    }

    #[test]
    fn reachable_targets_are_kept_and_far_ones_refused() {
        let f = four_joint_finger();
        let t = table(&f);
        // Reachable targets from another stream than the table's.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(77);
        let mut q = vec![0.0; 4];
        let mut refused = 0;
        for _ in 0..5000 {
            f.sample_joints(&mut rng, &mut q);
            let tip = f.tip_centre(&q);
            match t.seed(&tip) {
                // A seed reaches into the target's voxel or a neighbour: within 2 voxel diagonals.
                Some(seed) => assert!((f.tip_centre(seed) - tip).norm() < 2.0 * 3f64.sqrt() * REACH_TABLE_VOXEL),
                None => refused += 1,
            }
        }
        assert!(refused <= 5, "{refused} of 5000 reachable targets refused");
        let (centre, reach) = f.reach_sphere();
        assert!(t.seed(&(centre + Vector3::new(reach + 0.02, 0.0, 0.0))).is_none());
        assert!(t.seed(&Point3::new(Real::NAN, 0.0, 0.0)).is_none());
        // Behind the base, where no joint vector within the limits puts the tip.
        let behind = f.base * Point3::new(-0.05, 0.0, 0.0);
        assert!(t.seed(&behind).is_none());
    }

    #[test]
    fn a_finger_of_any_length_gets_a_bounded_table_that_keeps_its_reach() {
        // Scaled by 40: a finger of about 4 m (hand files allow such lengths).
        let mut f = four_joint_finger();
        for j in &mut f.joints {
            j.origin.translation.vector *= 40.0;
        }
        f.tip.coords *= 40.0;
        let t = table(&f);
        assert!(t.dims.iter().all(|&d| d <= REACH_TABLE_MAX_SIDE), "{:?}", t.dims);
        assert!(t.voxel > REACH_TABLE_VOXEL);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(80);
        let mut q = vec![0.0; 4];
        let refused = (0..2000)
            .filter(|_| {
                f.sample_joints(&mut rng, &mut q);
                t.seed(&f.tip_centre(&q)).is_none()
            })
            .count();
        // Relative to its reach its voxels are finer than the short finger's (122 across its
        // sphere instead of 70), so the same samples cover them more sparsely.
        assert!(refused <= 30, "{refused} of 2000 reachable targets refused");
        let (centre, reach) = f.reach_sphere();
        assert!(t.seed(&(centre + Vector3::new(1.2 * reach, 0.0, 0.0))).is_none());
    }

    #[test]
    fn the_ik_with_a_table_solves_at_least_what_it_solves_without() {
        let f = four_joint_finger();
        let t = table(&f);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(78);
        let (centre, reach) = f.reach_sphere();
        let (mut with, mut without) = (0, 0);
        for _ in 0..2000 {
            // Half reachable targets, half anywhere in the reach sphere.
            let target = if rng.random::<bool>() {
                let mut q = vec![0.0; 4];
                f.sample_joints(&mut rng, &mut q);
                f.tip_centre(&q)
            } else {
                centre
                    + Vector3::new(
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                    ) * reach
            };
            let mut a = f.mid_range();
            if f.inverse_with_table(Some(&t), &target, &mut a) {
                with += 1;
                assert!((f.tip_centre(&a) - target).norm() < 1e-8);
                assert!(f.within_limits(&a, 1e-12));
            }
            let mut b = f.mid_range();
            without += usize::from(f.inverse(&target, &mut b));
        }
        assert!(with >= without, "with the table {with}, without {without}");
    }

    #[test]
    fn a_target_moved_step_by_step_keeps_the_warm_start_branch() {
        // Each 0.5 mm step is solved with the table, and by the continuation solver from the
        // previous posture alone (no table, no restart): wherever the continuation reaches,
        // the two agree, so a seed never takes a followed finger to another posture of its
        // family of solutions.
        let f = four_joint_finger();
        let t = table(&f);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(79);
        let mut q = vec![0.0; 4];
        let mut compared = 0;
        for _ in 0..100 {
            f.sample_joints(&mut rng, &mut q);
            let direction =
                Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0))
                    .normalize();
            let start = f.tip_centre(&q);
            let mut current = q.clone();
            for step in 1..=20 {
                let target = start + direction * (0.0005 * Real::from(step));
                let mut continued = current.clone();
                let reached = f.inverse_tool_point(&f.tip, &target, &mut continued);
                if !f.inverse_with_table(Some(&t), &target, &mut current) {
                    break;
                }
                if reached {
                    let apart = continued.iter().zip(&current).map(|(a, b)| (a - b).abs()).fold(0.0, Real::max);
                    assert!(apart < 0.02, "step {step}: {current:?} off the continuation {continued:?}");
                    compared += 1;
                }
            }
        }
        assert!(compared > 1500, "{compared} steps compared");
    }
}
