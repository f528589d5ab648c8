//! One finger: a serial chain of revolute joints (thesis 2.1.2) and its forward kinematics.

use super::ik::IkSolver;
use super::reach_table::ReachTable;
use crate::math::{Isometry3, Point3, Real, UnitQuaternion, UnitVector3, Vector3};

/// The largest number of joints a finger may have (fixed-size joint vectors on the hot path).
pub const MAX_DOF: usize = 8;
/// The largest number of fingers of a hand (fixed-size masks on the hot path).
pub const MAX_FINGERS: usize = 16;

/// How far a coupled joint may lie from `multiplier * master + offset` in a checked joint
/// vector (rad): above the rounding of interpolating two coupled vectors, far below any
/// resolution.
pub const COUPLING_TOLERANCE: Real = 1e-9;

/// A revolute joint: a fixed transform from the parent link frame, then a rotation about `axis`.
#[derive(Clone, Debug)]
pub struct Joint {
    /// Pose of the joint frame in the parent link frame (the finger base for the first joint).
    pub origin: Isometry3,
    /// Rotation axis in the joint frame.
    pub axis: UnitVector3,
    /// Lower and upper limits (radians).
    pub limits: [Real; 2],
    /// `Some` for a joint whose value follows another joint of the same finger (URDF
    /// `<mimic>`, MJCF `<equality><joint>`): it is not sampled or solved for, and moves with
    /// its master.
    pub coupling: Option<Coupling>,
}

/// A linear coupling: the joint's value is `multiplier * q[master] + offset`.
///
/// The master is an independent joint of the same finger (not itself coupled), and its
/// limits are those under which the coupled joint stays within its own: a hand file's
/// coupled joints restrict their masters' ranges when they are loaded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coupling {
    /// Index of the master joint in the finger.
    pub master: usize,
    /// Radians of this joint per radian of the master.
    pub multiplier: Real,
    /// This joint's value when the master is at 0 (rad).
    pub offset: Real,
}

impl Coupling {
    /// The coupled joint's value for joints `q` (its master's value mapped).
    #[must_use]
    pub fn value(&self, q: &[Real]) -> Real {
        self.multiplier * q[self.master] + self.offset
    }
}

/// Collision geometry of one link, in the link frame: a capsule around the segment `a`-`b`
/// (a ball when `a == b`).
#[derive(Clone, Debug)]
pub struct LinkGeometry {
    /// First end of the capsule's segment.
    pub a: Point3,
    /// Second end of the capsule's segment.
    pub b: Point3,
    /// Capsule radius.
    pub radius: Real,
}

/// A finger: joints, one link per joint, and a fingertip on the last link.
///
/// The fingertip is a ball of `tip_radius` centred at `tip` in the last link's frame; it is the
/// only part that may touch the object. A contact at object surface point `c` with outward
/// normal `n` puts the tip centre at `c + tip_radius * n`.
///
/// A joint vector lists every joint, coupled ones included (forward kinematics, collision,
/// the trajectory); the independent joints are those without a [`Joint::coupling`], which
/// sampling and the inverse kinematics choose, writing each coupled joint from its master
/// ([`Finger::couple`]). A joint vector is valid only with its coupled joints on their
/// couplings ([`Finger::within_limits`]); since couplings are linear, a straight line between
/// two valid vectors stays on them.
#[derive(Clone, Debug)]
pub struct Finger {
    /// Finger name (from the hand file).
    pub name: String,
    /// Pose of the finger base in the palm (world) frame.
    pub base: Isometry3,
    /// The joints, base to tip.
    pub joints: Vec<Joint>,
    /// Link `i` is moved by joint `i`.
    pub links: Vec<LinkGeometry>,
    /// Tip-ball centre in the last link frame.
    pub tip: Point3,
    /// Tip-ball radius (0 for a sharp tip).
    pub tip_radius: Real,
    /// How the inverse kinematics is solved.
    pub ik: IkSolver,
}

impl Finger {
    /// Number of joints, coupled ones included: the length of the finger's joint vectors.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Number of independent joints (those without a coupling): the finger's degrees of
    /// freedom.
    #[must_use]
    pub fn independent_dof(&self) -> usize {
        self.joints.iter().filter(|j| j.coupling.is_none()).count()
    }

    /// Whether some joint is coupled to another.
    #[must_use]
    pub fn has_couplings(&self) -> bool {
        self.joints.iter().any(|j| j.coupling.is_some())
    }

    /// Writes each coupled joint of `q` from its master (`q.len() == dof`).
    pub fn couple(&self, q: &mut [Real]) {
        for (i, j) in self.joints.iter().enumerate() {
            if let Some(c) = &j.coupling {
                q[i] = c.value(q);
            }
        }
    }

    /// Index of the link carrying the fingertip.
    #[must_use]
    pub fn tip_link(&self) -> usize {
        self.joints.len() - 1
    }

    /// Poses of every link in the world frame for joint values `q`, written into `out`
    /// (`out.len() == dof`).
    pub fn forward(&self, q: &[Real], out: &mut [Isometry3]) {
        debug_assert_eq!(q.len(), self.dof());
        let mut frame = self.base;
        for (i, joint) in self.joints.iter().enumerate() {
            frame = frame * joint.origin * UnitQuaternion::from_axis_angle(&joint.axis, q[i]);
            out[i] = frame;
        }
    }

    /// World pose of the last link for joint values `q`.
    #[must_use]
    pub fn tip_frame(&self, q: &[Real]) -> Isometry3 {
        let mut frame = self.base;
        for (joint, &qi) in self.joints.iter().zip(q) {
            frame = frame * joint.origin * UnitQuaternion::from_axis_angle(&joint.axis, qi);
        }
        frame
    }

    /// World position of the fingertip centre for joint values `q`.
    #[must_use]
    pub fn tip_centre(&self, q: &[Real]) -> Point3 {
        self.tip_frame(q) * self.tip
    }

    /// Whether `q` respects every joint limit (with slack `tol`) and every coupling (within
    /// [`COUPLING_TOLERANCE`] or `tol`, the larger); a NaN joint value or limit is outside.
    #[must_use]
    pub fn within_limits(&self, q: &[Real], tol: Real) -> bool {
        self.joints.iter().zip(q).all(|(j, &v)| {
            v >= j.limits[0] - tol
                && v <= j.limits[1] + tol
                && j.coupling.is_none_or(|c| (v - c.value(q)).abs() <= tol.max(COUPLING_TOLERANCE))
        })
    }

    /// Joint values drawn uniformly within the limits (inclusive), one draw per independent
    /// joint in order, each coupled joint then written from its master, into `q`
    /// (`q.len() == dof`). Never panics: limits whose span is not a finite non-negative
    /// number (hand files bound them, so only a hand built by hand can have such) are
    /// interpolated instead, giving a non-finite value for non-finite limits, which every
    /// kinematic test then rejects.
    pub fn sample_joints(&self, rng: &mut (impl rand::Rng + ?Sized), q: &mut [Real]) {
        for (v, j) in q.iter_mut().zip(&self.joints) {
            if j.coupling.is_some() {
                continue;
            }
            let [lo, hi] = j.limits;
            *v = if (hi - lo).is_finite() && lo <= hi {
                rng.random_range(lo..=hi)
            } else {
                let u: Real = rng.random();
                lo * (1.0 - u) + hi * u
            };
        }
        self.couple(q);
    }

    /// Mid-range joint values (a neutral posture): each independent joint at the middle of
    /// its range, each coupled joint where its master puts it.
    #[must_use]
    pub fn mid_range(&self) -> Vec<Real> {
        let mut q: Vec<Real> = self.joints.iter().map(|j| 0.5 * (j.limits[0] + j.limits[1])).collect();
        self.couple(&mut q);
        q
    }

    /// Solves for joint values putting the tip centre at `target` (world frame). On entry `q`
    /// is a warm start (used by the numerical solver); on success it holds the solution.
    /// Returns `false` when out of reach or outside the joint limits.
    pub fn inverse(&self, target: &Point3, q: &mut [Real]) -> bool {
        IkSolver::solve(self, target, q)
    }

    /// [`Finger::inverse`] for a finger whose [`ReachTable`] is at hand (closed-form fingers
    /// ignore it): a target outside the table's workspace has no solution without a
    /// descent, and a reachable one is also descended to from a table sample next to it.
    pub fn inverse_with_table(&self, table: Option<&ReachTable>, target: &Point3, q: &mut [Real]) -> bool {
        IkSolver::solve_with_table(self, table, target, q)
    }

    /// Solves for joint values putting `tool`, a point of the last link (its frame), at
    /// `target` (world), by damped least squares from the warm start `q` only (the solution
    /// nearest the current posture, for a motion followed step by step).
    pub fn inverse_tool_point(&self, tool: &Point3, target: &Point3, q: &mut [Real]) -> bool {
        super::ik::solve_tool_point(self, tool, target, q)
    }

    /// Joint values that put the fingertip on an object contact: the tip centre at
    /// `contact + tip_radius * normal` (world frame).
    pub fn inverse_contact(&self, contact: &Point3, normal: &Vector3, q: &mut [Real]) -> bool {
        self.inverse(&(contact + normal * self.tip_radius), q)
    }

    /// Conservative reachability sphere (thesis 3.2.2): every fingertip centre the finger can
    /// reach lies in this ball (centre in world frame, radius). Centred at the first joint.
    #[must_use]
    pub fn reach_sphere(&self) -> (Point3, Real) {
        let centre = self.base * self.joints[0].origin * Point3::origin();
        let mut radius = 0.0;
        for j in &self.joints[1..] {
            radius += j.origin.translation.vector.norm();
        }
        radius += self.tip.coords.norm();
        (centre, radius)
    }
}

/// A finger's reach and fingertip workspace, estimated by sampling ([`Finger::workspace`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Workspace {
    /// Largest distance of a sampled fingertip centre from the first joint's origin (m).
    pub reach: Real,
    /// Volume of the voxels holding a sampled fingertip centre (m^3).
    pub volume: Real,
    /// Joint samples drawn.
    pub samples: usize,
    /// Voxel edge (m).
    pub voxel: Real,
}

impl Finger {
    /// Estimates the reach and the fingertip workspace volume: `samples` joint vectors drawn
    /// uniformly within the limits (fixed seed), the fingertip centre of each binned in cubic
    /// voxels of edge `voxel`, the volume being the occupied voxels' total. The reach is the
    /// largest sampled distance from the first joint, at most [`Finger::reach_sphere`]'s
    /// bound; the volume converges from below as samples grow (a sparse corner of the
    /// workspace may miss voxels) and exceeds the true volume by the boundary voxels.
    #[must_use]
    pub fn workspace(&self, samples: usize, voxel: Real) -> Workspace {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let base = self.base * self.joints[0].origin * Point3::origin();
        let mut q = vec![0.0; self.dof()];
        let mut cells = std::collections::HashSet::new();
        let mut reach: Real = 0.0;
        for _ in 0..samples {
            self.sample_joints(&mut rng, &mut q);
            let tip = self.tip_centre(&q);
            reach = reach.max((tip - base).norm());
            let cell = tip.coords / voxel;
            if cell.iter().all(|c| c.is_finite() && c.abs() < 1e9) {
                cells.insert([cell.x.floor() as i64, cell.y.floor() as i64, cell.z.floor() as i64]);
            }
        }
        Workspace { reach, volume: cells.len() as Real * voxel.powi(3), samples, voxel }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn one_joint(limits: [Real; 2]) -> Finger {
        Finger {
            name: "f".into(),
            base: Isometry3::identity(),
            joints: vec![Joint { origin: Isometry3::identity(), axis: Vector3::z_axis(), limits, coupling: None }],
            links: vec![LinkGeometry { a: Point3::origin(), b: Point3::new(0.05, 0.0, 0.0), radius: 0.005 }],
            tip: Point3::new(0.05, 0.0, 0.0),
            tip_radius: 0.005,
            ik: IkSolver::Numerical,
        }
    }

    #[test]
    fn a_one_joint_finger_sweeps_an_arc_of_its_length() {
        // 0.05 m about z over 2 rad: reach 0.05 m, an arc of 0.1 m through 1 mm voxels.
        let w = one_joint([-1.0, 1.0]).workspace(20_000, 0.001);
        assert!((w.reach - 0.05).abs() < 1e-12, "{w:?}");
        let voxels = w.volume / 1e-9;
        assert!((100.0..200.0).contains(&voxels), "{voxels} voxels");
    }

    #[test]
    fn sampling_unbounded_or_nan_limits_does_not_panic_and_ik_then_fails() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let mut q = [0.0];
        one_joint([-1e308, 1e308]).sample_joints(&mut rng, &mut q);
        assert!(q[0].is_finite());
        let nan = one_joint([Real::NAN, 1.0]);
        nan.sample_joints(&mut rng, &mut q);
        assert!(!nan.within_limits(&q, 0.0));
        assert!(!nan.inverse(&Point3::new(0.05, 0.0, 0.0), &mut q));
        assert!(!one_joint([-1.0, 1.0]).inverse(&Point3::new(Real::NAN, 0.0, 0.0), &mut q));
    }
}
