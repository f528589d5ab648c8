//! Fingertip inverse kinematics (thesis 2.1.3): a closed form for abduction-flexion-flexion
//! fingers with one consistent solution, damped least squares for any other chain.
//!
//! Coupled joints ([`crate::kinematics::Coupling`]) are not unknowns: the numerical solver
//! descends over the independent joints, each Jacobian column of a master carrying its
//! coupled joints' motion, and writes the coupled joints from their masters.
//!
//! A chain with more independent joints than the tip position needs has a family of
//! solutions for each target; 2.1.3 asks for a consistent choice. The numerical solver keeps to the branch of
//! its warm start (the previous waypoint's joints): a warm start that already reaches the
//! target is returned unchanged, and every step carries a null-space term toward it, so a
//! motion followed sample by sample moves the redundant joints only as much as the target
//! asks and re-solving a holding finger at its own contact never moves it.

use super::finger::{Finger, MAX_DOF};
use super::reach_table::ReachTable;
use crate::math::{Matrix3, Point3, Real, Vector3};

/// Reach tolerance of the numerical solver (metres): a descent stops below it.
const DLS_TOLERANCE: Real = 1e-9;
/// A solution is accepted within this distance of the target (metres), and a warm start
/// already this close is kept as it is (so that solving again from a solution returns it).
const DLS_ACCEPT: Real = 1e-8;
/// Gain of the null-space step toward the warm start.
const NULL_SPACE_GAIN: Real = 0.5;
/// Largest null-space step per iteration (rad): the step is null only to first order, and
/// larger ones keep the tip from converging.
const NULL_SPACE_STEP: Real = 0.02;
/// Damping of the least-squares step (metres).
const DLS_DAMPING: Real = 1e-3;
/// A descent whose error is above this (metres) and shrinks by less than [`STALL_RATIO`]
/// for [`STALL_ITERATIONS`] iterations in a row has stalled against its joint limits (the
/// target is out of reach from there) and stops: a reachable target's error shrinks by
/// far more per step, and without the stop an unreachable one cost every iteration of
/// every start, 95% of the fingertip IK's time in a five-finger grasp search.
const STALL_FLOOR: Real = 1e-4;
/// See [`STALL_FLOOR`].
const STALL_RATIO: Real = 0.95;
/// See [`STALL_FLOOR`].
const STALL_ITERATIONS: usize = 3;
/// The null-space term is applied while the tip is farther than this from the target
/// (metres): close to it, the plain step converges quadratically, while the null-space
/// step's second-order effect on the tip kept a descent from reaching [`DLS_TOLERANCE`]
/// for tens of iterations. The solution stays on the warm start's branch, within about
/// the null-space step's square of the nearest one.
const NULL_SPACE_UNTIL: Real = 1e-5;
/// A warm start whose tip is this close to the target (metres) is descended from before a
/// reach table's seed: it is a motion's previous step, and its branch is the one to keep.
const WARM_START_NEAR: Real = 0.01;
/// Iterations per start of the numerical solver.
const DLS_ITERATIONS: usize = 60;
/// Starting postures tried by the numerical solver, as fractions of each joint's range,
/// after the caller's warm start.
const DLS_RESTARTS: [Real; 3] = [0.5, 0.25, 0.75];

/// How a finger's inverse kinematics is solved.
#[derive(Clone, Debug)]
pub enum IkSolver {
    /// Abduction about the base z axis, then two flexions about y, links along x:
    /// `a0` from the abduction axis to the first flexion axis, `a1` between the flexion axes,
    /// `a2` from the second flexion axis to the tip centre. Closed form; of the two elbow
    /// solutions the one with non-negative distal flexion is always taken (2.1.3 asks for a
    /// unique, consistent choice).
    AbductionFlexionFlexion {
        /// Abduction-to-flexion offset.
        a0: Real,
        /// Proximal link length.
        a1: Real,
        /// Distal link length (to the tip centre).
        a2: Real,
    },
    /// Damped least squares on the tip position, any chain.
    Numerical,
}

impl IkSolver {
    /// Whether the solver is closed form: its solution for a target does not depend on the
    /// joints it starts from.
    #[must_use]
    pub fn is_closed_form(&self) -> bool {
        matches!(self, IkSolver::AbductionFlexionFlexion { .. })
    }

    /// Solves `finger`'s IK for tip centre `target`; see [`Finger::inverse`].
    pub fn solve(finger: &Finger, target: &Point3, q: &mut [Real]) -> bool {
        Self::solve_with_table(finger, None, target, q)
    }

    /// [`IkSolver::solve`], a numerical finger consulting `table` (built for this finger)
    /// for which targets to refuse and where to start; see [`Finger::inverse_with_table`].
    pub fn solve_with_table(finger: &Finger, table: Option<&ReachTable>, target: &Point3, q: &mut [Real]) -> bool {
        if !target.coords.iter().all(|v| v.is_finite()) {
            return false;
        }
        match finger.ik {
            IkSolver::AbductionFlexionFlexion { a0, a1, a2 } => {
                let local = finger.base.inverse_transform_point(target);
                match abduction_flexion_flexion(&local, a0, a1, a2)
                    .into_iter()
                    .flatten()
                    .find(|s| finger.within_limits(s, 1e-12))
                {
                    Some(sol) => {
                        q[..3].copy_from_slice(&sol);
                        true
                    }
                    None => false,
                }
            }
            IkSolver::Numerical => {
                // Limits or poses that are not finite (only in a hand built in code: files
                // bound them) make every step NaN: no solution, never a NaN posture.
                damped_least_squares(finger, target, q, table) && q[..finger.dof()].iter().all(|v| v.is_finite())
            }
        }
    }
}

/// Closed-form IK of the abduction-flexion-flexion chain in its base frame: every solution
/// with non-negative distal flexion, the abduction pointing at the target first and then
/// away from it (the finger curled back over its base). [`IkSolver::solve`] keeps the first
/// within the limits, a consistent choice.
fn abduction_flexion_flexion(t: &Point3, a0: Real, a1: Real, a2: Real) -> [Option<[Real; 3]>; 2] {
    let radial = t.x.hypot(t.y);
    let toward = if radial > 1e-12 { t.y.atan2(t.x) } else { 0.0 };
    let away = wrap_angle(toward + std::f64::consts::PI);
    [planar(toward, radial, t, a0, a1, a2), planar(away, -radial, t, a0, a1, a2)]
}

/// The two flexions for abduction `q1`, with the target at signed distance `radial` along
/// the abducted x axis.
fn planar(q1: Real, radial: Real, t: &Point3, a0: Real, a1: Real, a2: Real) -> Option<[Real; 3]> {
    let u = radial - a0;
    let w = -t.z;
    let cos_q3 = (u * u + w * w - a1 * a1 - a2 * a2) / (2.0 * a1 * a2);
    if !(-1.0..=1.0).contains(&cos_q3) {
        return None;
    }
    let q3 = cos_q3.acos();
    let q2 = w.atan2(u) - (a2 * q3.sin()).atan2(a1 + a2 * cos_q3);
    Some([q1, wrap_angle(q2), q3])
}

/// Wraps an angle into (-pi, pi].
fn wrap_angle(a: Real) -> Real {
    let two_pi = std::f64::consts::TAU;
    let mut r = a % two_pi;
    if r > std::f64::consts::PI {
        r -= two_pi;
    } else if r <= -std::f64::consts::PI {
        r += two_pi;
    }
    r
}

/// Damped least squares from the warm start, then from fixed postures; deterministic. The
/// descent from the warm start is drawn toward it in the chain's null space, so the solution
/// found is the one of the warm start's branch nearest to it; a warm start within
/// [`DLS_ACCEPT`] of the target is the solution.
///
/// A warm start whose tip is within [`WARM_START_NEAR`] of the target (a motion followed
/// step by step, whose branch the warm start names) is descended from a second time with
/// adaptive damping before any other start. With a [`ReachTable`], a target no sample came
/// near has no solution, and the descent also starts from the joints of the sample next to
/// the target: first, unless the warm start is that near.
fn damped_least_squares(finger: &Finger, target: &Point3, q: &mut [Real], table: Option<&ReachTable>) -> bool {
    let dof = finger.dof();
    let warm_ok = finger.within_limits(&q[..dof], 0.0) && q[..dof].iter().all(|v| v.is_finite());
    let warm_distance = if warm_ok { (finger.tip_centre(&q[..dof]) - target).norm() } else { Real::INFINITY };
    if warm_distance < DLS_ACCEPT {
        return true;
    }
    let seed = match table.map(|t| t.seed(target)) {
        Some(None) => return false,
        Some(Some(seed)) => Some(seed),
        None => None,
    };
    let mut rest = [0.0; MAX_DOF];
    rest[..dof].copy_from_slice(&q[..dof]);
    let mut starts = [Start::Warm; 3 + DLS_RESTARTS.len()];
    let mut count = 0;
    let mut push = |s: Start| {
        starts[count] = s;
        count += 1;
    };
    let seed_first = seed.is_some() && warm_distance > WARM_START_NEAR;
    if seed_first {
        push(Start::Seed);
    }
    if warm_ok {
        push(Start::Warm);
        if warm_distance <= WARM_START_NEAR {
            push(Start::WarmAdaptive);
        }
    }
    if seed.is_some() && !seed_first {
        push(Start::Seed);
    }
    DLS_RESTARTS.iter().for_each(|&f| push(Start::Fraction(f)));
    let mut trial = [0.0; MAX_DOF];
    for start in &starts[..count] {
        let toward = match start {
            Start::Warm | Start::WarmAdaptive => {
                trial[..dof].copy_from_slice(&rest[..dof]);
                Some(&rest[..dof])
            }
            Start::Seed => {
                trial[..dof].copy_from_slice(seed.unwrap_or(&rest[..dof]));
                None
            }
            Start::Fraction(f) => {
                for (t, j) in trial.iter_mut().zip(&finger.joints) {
                    *t = j.limits[0] + f * (j.limits[1] - j.limits[0]);
                }
                finger.couple(&mut trial[..dof]);
                None
            }
        };
        let damping = if matches!(start, Start::WarmAdaptive) { DampingRule::Adaptive } else { DampingRule::Fixed };
        if dls_descend_tool(finger, &finger.tip, target, &mut trial[..dof], damping, toward) {
            q[..dof].copy_from_slice(&trial[..dof]);
            return true;
        }
    }
    false
}

/// Where a numerical descent starts.
#[derive(Clone, Copy)]
enum Start {
    /// The caller's joints (drawn toward them in the null space).
    Warm,
    /// The caller's joints again, near the target, with adaptive damping: it converges next
    /// to a singularity (the finger almost straight), where the fixed damping stalls and a
    /// restart would take another posture.
    WarmAdaptive,
    /// A reach table's sample next to the target.
    Seed,
    /// Every joint at this fraction of its range.
    Fraction(Real),
}

/// Damped least squares putting `tool`, a point fixed in the last link's frame, at `target`
/// (world), from the warm start `q` only: the solution nearest the current posture, for a
/// motion followed step by step (a rolling fingertip, thesis Algorithm 7 line 3, where the
/// tool is the fingertip's contact point rather than its centre). `q` is left unchanged on
/// failure.
pub fn solve_tool_point(finger: &Finger, tool: &Point3, target: &Point3, q: &mut [Real]) -> bool {
    let dof = finger.dof();
    if !target.coords.iter().all(|v| v.is_finite()) || !finger.within_limits(&q[..dof], 1e-12) {
        return false;
    }
    let mut trial = [0.0; MAX_DOF];
    trial[..dof].copy_from_slice(&q[..dof]);
    let rest = trial;
    if dls_descend_tool(finger, tool, target, &mut trial[..dof], DampingRule::Adaptive, Some(&rest[..dof])) {
        q[..dof].copy_from_slice(&trial[..dof]);
        true
    } else {
        false
    }
}

/// The damping of a least-squares descent.
#[derive(Clone, Copy, PartialEq, Eq)]
enum DampingRule {
    /// [`DLS_DAMPING`] throughout (the fingertip IK of numerical fingers).
    Fixed,
    /// [`DLS_DAMPING`] far from the target, down to the error itself near it
    /// (Levenberg-Marquardt style): a step followed from a nearby posture converges in a few
    /// iterations even near the straight finger's singularity, where the fixed damping
    /// took more than 60.
    Adaptive,
}

/// One damped-least-squares descent with joint clamping putting `tool`, a point of the last
/// link (its frame), at `target`; true when it is reached. With `rest`, each step also moves
/// the joints toward `rest` in the null space of the tip's Jacobian (the redundant joints
/// of a chain with more joints than the tip needs), so the descent ends on the solution of
/// `rest`'s branch nearest it. The unknowns are the independent joints: a master's column
/// is the sum of its own and its coupled joints' columns, each times its multiplier, and
/// the coupled joints are written from their masters after every step (`q` starts on its
/// couplings).
fn dls_descend_tool(
    finger: &Finger,
    tool: &Point3,
    target: &Point3,
    q: &mut [Real],
    damping: DampingRule,
    rest: Option<&[Real]>,
) -> bool {
    let dof = finger.dof();
    // The unknowns: the independent joints, by index in the finger.
    let mut unknowns = [0usize; MAX_DOF];
    let mut n = 0;
    for (i, j) in finger.joints.iter().enumerate() {
        if j.coupling.is_none() {
            unknowns[n] = i;
            n += 1;
        }
    }
    let coupled = finger.has_couplings();
    let mut frames = [crate::math::Isometry3::identity(); MAX_DOF];
    let mut previous = Real::INFINITY;
    let mut stalled = 0;
    for _ in 0..DLS_ITERATIONS {
        finger.forward(q, &mut frames[..dof]);
        let tip = frames[dof - 1] * tool;
        let error = target - tip;
        let e = error.norm();
        if e < DLS_TOLERANCE {
            return true;
        }
        if damping == DampingRule::Fixed && e > STALL_FLOOR && e > STALL_RATIO * previous {
            stalled += 1;
            if stalled >= STALL_ITERATIONS {
                return false;
            }
        } else {
            stalled = 0;
        }
        previous = e;
        // Jacobian columns: axis_i x (tip - joint_i), all in the world frame; a coupled
        // joint's column joins its master's, times the multiplier.
        let mut joint_columns = [Vector3::zeros(); MAX_DOF];
        for i in 0..dof {
            let axis = frames[i].rotation * finger.joints[i].axis.into_inner();
            joint_columns[i] = axis.cross(&(tip - Point3::from(frames[i].translation.vector)));
        }
        let mut columns = [Vector3::zeros(); MAX_DOF];
        for k in 0..n {
            columns[k] = joint_columns[unknowns[k]];
        }
        if coupled {
            for (i, j) in finger.joints.iter().enumerate() {
                if let Some(c) = &j.coupling {
                    if let Some(k) = unknowns[..n].iter().position(|&u| u == c.master) {
                        columns[k] += joint_columns[i] * c.multiplier;
                    }
                }
            }
        }
        let lambda = match damping {
            DampingRule::Fixed => DLS_DAMPING,
            DampingRule::Adaptive => DLS_DAMPING.min(error.norm()),
        };
        let mut jjt = Matrix3::identity() * (lambda * lambda);
        for c in &columns[..n] {
            jjt += c * c.transpose();
        }
        let Some(inv) = jjt.try_inverse() else { return false };
        let y = inv * error;
        // (I - J+ J) (rest - q), with J+ = J^T (J J^T + lambda^2)^-1: zero for a chain whose
        // tip position takes all its independent joints.
        let mut toward = [0.0; MAX_DOF];
        if let Some(rest) = rest.filter(|_| n > 3 && e > NULL_SPACE_UNTIL) {
            let mut jz = Vector3::zeros();
            for k in 0..n {
                toward[k] = rest[unknowns[k]] - q[unknowns[k]];
                jz += columns[k] * toward[k];
            }
            let w = inv * jz;
            let mut largest: Real = 0.0;
            for k in 0..n {
                toward[k] = NULL_SPACE_GAIN * (toward[k] - columns[k].dot(&w));
                largest = largest.max(toward[k].abs());
            }
            if largest > NULL_SPACE_STEP {
                toward[..n].iter_mut().for_each(|t| *t *= NULL_SPACE_STEP / largest);
            }
        }
        for k in 0..n {
            let i = unknowns[k];
            let limits = finger.joints[i].limits;
            q[i] = within(q[i] + columns[k].dot(&y) + toward[k], limits);
        }
        if coupled {
            finger.couple(q);
        }
    }
    finger.forward(q, &mut frames[..dof]);
    (target - frames[dof - 1] * tool).norm() < DLS_ACCEPT
}

/// `x` clamped to `[lo, hi]`, as `clamp` but never panicking: NaN limits (or a NaN `x`)
/// leave `x` as it is, and the reach test that follows fails.
fn within(x: Real, [lo, hi]: [Real; 2]) -> Real {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::kinematics::{Finger, Joint, LinkGeometry};
    use crate::math::{Isometry3, UnitQuaternion, Vector3};
    use rand::{Rng, SeedableRng};

    fn thesis_finger(ik: IkSolver) -> Finger {
        let offsets = [0.0, 0.0, 0.06];
        let axes = [Vector3::z_axis(), Vector3::y_axis(), Vector3::y_axis()];
        let limits = [[-0.6, 0.6], [-0.7, 1.6], [0.0, 1.9]];
        Finger {
            name: "f".into(),
            base: Isometry3::from_parts(
                Vector3::new(0.045, 0.0, 0.012).into(),
                UnitQuaternion::from_euler_angles(0.3, -1.2, 0.4),
            ),
            joints: (0..3)
                .map(|j| Joint {
                    origin: Isometry3::translation(offsets[j], 0.0, 0.0),
                    axis: axes[j],
                    limits: limits[j],
                    coupling: None,
                })
                .collect(),
            links: (0..3)
                .map(|_| LinkGeometry { a: Point3::origin(), b: Point3::new(0.05, 0.0, 0.0), radius: 0.007 })
                .collect(),
            tip: Point3::new(0.05, 0.0, 0.0),
            tip_radius: 0.007,
            ik,
        }
    }

    fn random_q(f: &Finger, rng: &mut impl Rng) -> Vec<Real> {
        f.joints.iter().map(|j| rng.random_range(j.limits[0]..j.limits[1])).collect()
    }

    #[test]
    fn closed_form_inverts_forward_kinematics_within_limits() {
        let f = thesis_finger(IkSolver::AbductionFlexionFlexion { a0: 0.0, a1: 0.06, a2: 0.05 });
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for _ in 0..2000 {
            let q = random_q(&f, &mut rng);
            let target = f.tip_centre(&q);
            let mut sol = [0.0; 3];
            assert!(f.inverse(&target, &mut sol), "no solution for {q:?}");
            // Unique solution on the q3 >= 0 branch: the same joints come back.
            for k in 0..3 {
                assert!((sol[k] - q[k]).abs() < 1e-7, "{sol:?} vs {q:?}");
            }
        }
    }

    #[test]
    fn out_of_reach_and_nan_targets_have_no_solution() {
        let f = thesis_finger(IkSolver::AbductionFlexionFlexion { a0: 0.0, a1: 0.06, a2: 0.05 });
        let mut q = [0.0; 3];
        let far = f.base * Point3::new(0.2, 0.0, 0.0);
        assert!(!f.inverse(&far, &mut q));
        assert!(!f.inverse(&Point3::new(Real::NAN, 0.0, 0.0), &mut q));
        // Close to the base: only reachable folded past the distal limit.
        assert!(!f.inverse(&(f.base * Point3::new(0.005, 0.0, 0.0)), &mut q));
    }

    #[test]
    fn a_tool_point_off_the_tip_centre_is_placed_from_the_warm_start() {
        let f = thesis_finger(IkSolver::AbductionFlexionFlexion { a0: 0.0, a1: 0.06, a2: 0.05 });
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
        // A point of the fingertip sphere, off its centre.
        let tool = f.tip + Vector3::new(0.6, 0.0, 0.8) * f.tip_radius;
        for _ in 0..200 {
            let q = random_q(&f, &mut rng);
            let mut near: Vec<Real> =
                q.iter().zip(&f.joints).map(|(v, j)| (v + 0.01).clamp(j.limits[0], j.limits[1])).collect();
            let target = f.tip_frame(&q) * tool;
            assert!(solve_tool_point(&f, &tool, &target, &mut near), "{q:?}");
            assert!((f.tip_frame(&near) * tool - target).norm() < 1e-8);
            // From a posture this close, the same branch: the same joints (to 1e-3 rad: near
            // the straight finger a 1e-9 m residual leaves the joints ill-determined).
            for k in 0..3 {
                assert!((near[k] - q[k]).abs() < 1e-3, "{near:?} vs {q:?}");
            }
        }
        let mut q = f.mid_range();
        let before = q.clone();
        assert!(!solve_tool_point(&f, &tool, &(f.base * Point3::new(0.5, 0.0, 0.0)), &mut q));
        assert_eq!(q, before);
    }

    /// A four-joint finger (abduction, three flexions): one redundant joint for the tip.
    pub(crate) fn four_joint_finger() -> Finger {
        let lengths = [0.0164, 0.054, 0.0384, 0.0267];
        let limits = [[-0.47, 0.47], [-0.196, 1.61], [-0.174, 1.709], [-0.227, 1.618]];
        Finger {
            name: "f".into(),
            base: Isometry3::identity(),
            joints: (0..4)
                .map(|j| Joint {
                    origin: Isometry3::translation(if j == 0 { 0.0 } else { lengths[j - 1] }, 0.0, 0.0),
                    axis: if j == 0 { Vector3::z_axis() } else { Vector3::y_axis() },
                    limits: limits[j],
                    coupling: None,
                })
                .collect(),
            links: (0..4)
                .map(|j| LinkGeometry { a: Point3::origin(), b: Point3::new(lengths[j], 0.0, 0.0), radius: 0.009 })
                .collect(),
            tip: Point3::new(lengths[3], 0.0, 0.0),
            tip_radius: 0.012,
            ik: IkSolver::Numerical,
        }
    }

    #[test]
    fn a_redundant_finger_solved_at_its_own_tip_keeps_its_joints_exactly() {
        let f = four_joint_finger();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        for _ in 0..300 {
            let q = random_q(&f, &mut rng);
            // A solution as the solver accepts it, off the target by up to its acceptance.
            let target = f.tip_centre(&q) + Vector3::new(3e-9, -2e-9, 4e-9);
            let mut again = q.clone();
            assert!(f.inverse(&target, &mut again));
            assert_eq!(again, q, "re-solving from a solution moved the finger");
        }
    }

    /// An abduction and two flexions, a third flexion coupled to the second (a human
    /// finger's DIP following its PIP at 2/3).
    fn coupled_finger() -> Finger {
        let mut f = four_joint_finger();
        f.joints[3].coupling = Some(crate::kinematics::Coupling { master: 2, multiplier: 2.0 / 3.0, offset: 0.05 });
        f
    }

    #[test]
    fn a_coupled_finger_is_solved_over_its_independent_joints() {
        let f = coupled_finger();
        assert_eq!((f.dof(), f.independent_dof()), (4, 3));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(31);
        let mut solved = 0;
        for _ in 0..300 {
            let mut q = vec![0.0; 4];
            f.sample_joints(&mut rng, &mut q);
            assert!((q[3] - (2.0 / 3.0 * q[2] + 0.05)).abs() < 1e-15, "{q:?}");
            assert!(f.within_limits(&q, 0.0));
            let target = f.tip_centre(&q);
            let mut sol = f.mid_range();
            assert!(f.within_limits(&sol, 0.0), "mid-range off its coupling: {sol:?}");
            if f.inverse(&target, &mut sol) {
                solved += 1;
                assert!((f.tip_centre(&sol) - target).norm() < 1e-7);
                assert!(f.within_limits(&sol, 1e-12), "{sol:?}");
                assert!((sol[3] - (2.0 / 3.0 * sol[2] + 0.05)).abs() < 1e-12, "{sol:?}");
            }
            // The tool-point solver from a nearby posture, on the coupling too.
            let tool = f.tip + Vector3::new(0.0, 0.0, f.tip_radius);
            let mut near = q.clone();
            near[1] = (near[1] + 0.01).min(f.joints[1].limits[1]);
            let target = f.tip_frame(&q) * tool;
            if solve_tool_point(&f, &tool, &target, &mut near) {
                assert!((f.tip_frame(&near) * tool - target).norm() < 1e-8);
                assert!(f.within_limits(&near, 1e-12), "{near:?}");
            }
        }
        assert!(solved >= 280, "DLS solved {solved}/300 reachable targets");
        // A vector off its coupling is outside, whatever its limits.
        let mut q = f.mid_range();
        q[3] += 1e-6;
        assert!(!f.within_limits(&q, 0.0));
    }

    #[test]
    fn damped_least_squares_reaches_what_forward_kinematics_gives() {
        let f = thesis_finger(IkSolver::Numerical);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        let mut solved = 0;
        for _ in 0..300 {
            let q = random_q(&f, &mut rng);
            let target = f.tip_centre(&q);
            let mut sol = f.mid_range();
            if f.inverse(&target, &mut sol) {
                solved += 1;
                assert!((f.tip_centre(&sol) - target).norm() < 1e-7);
                assert!(f.within_limits(&sol, 1e-12));
            }
        }
        assert!(solved >= 280, "DLS solved {solved}/300 reachable targets");
    }
}
