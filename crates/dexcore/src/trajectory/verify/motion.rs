//! The rules on the motion itself: start and goal (rule 1), joint limits (rule 2),
//! continuity (rule 8) and, with time stamps and velocity limits, joint speeds, and
//! kinematic consistency of the link poses with the joints (rule 9).

use super::segments::{pose_change, same_contacts, CONSTANT_TOLERANCE};
use super::validate::Checked;
use super::{exceeds, Report, Rule};
use crate::math::{Real, UnitQuaternion};

/// Tolerance of start and goal poses and contacts (rule 1).
const ENDPOINT_TOLERANCE: Real = 1e-6;
/// Largest joint step between consecutive waypoints (rule 8, rad).
const MAX_JOINT_STEP: Real = 0.02;
/// Largest object translation between consecutive waypoints (rule 8, m).
const MAX_POSITION_STEP: Real = 2e-3;
/// Largest object rotation between consecutive waypoints (rule 8, rad).
const MAX_ROTATION_STEP: Real = 0.02;
/// Kinematic consistency tolerance (rule 9): metres and radians.
const KINEMATIC_TOLERANCE: Real = 1e-6;
/// A joint that moved less than this over the file gives no axis (rad): below, the axis of
/// its rotation is rounding noise.
const MIN_AXIS_SPAN: Real = 1e-9;
/// Relative slack on a joint speed limit: rounding of the step and the time difference.
const SPEED_TOLERANCE: Real = 1e-9;

pub(super) fn check_start_goal(file: &Checked<'_>, report: &mut Report) {
    let last = file.waypoints.len() - 1;
    let ends = [(0, &file.start, &file.file.start, "start"), (last, &file.goal, &file.file.goal, "goal")];
    for (i, want, end, label) in ends {
        let (dx, dr) = pose_change(&file.waypoints[i].object, want);
        if exceeds(dx, ENDPOINT_TOLERANCE) || exceeds(dr, ENDPOINT_TOLERANCE) {
            report.add(
                Some(i),
                Rule::StartGoal,
                format!("object pose differs from the {label} by {dx:.2e} m, {dr:.2e} rad"),
                Some(dx.max(dr)),
            );
        }
        if let Some(contacts) = &end.contacts {
            if !same_contacts(contacts, &file.file.waypoints[i].contacts, ENDPOINT_TOLERANCE) {
                report.add(
                    Some(i),
                    Rule::StartGoal,
                    format!("contacts differ from the {label}'s explicit contacts"),
                    None,
                );
            }
        }
    }
}

pub(super) fn check_joint_limits(file: &Checked<'_>, report: &mut Report) {
    for (i, w) in file.file.waypoints.iter().enumerate() {
        for (f, q) in w.joints.iter().enumerate() {
            for (j, (&v, lim)) in q.iter().zip(&file.file.fingers[f].joint_limits).enumerate() {
                let out = (lim[0] - v).max(v - lim[1]);
                if exceeds(out, CONSTANT_TOLERANCE) {
                    report.add(
                        Some(i),
                        Rule::JointLimits,
                        format!("finger {f} joint {j} = {v} outside [{}, {}]", lim[0], lim[1]),
                        Some(out),
                    );
                }
            }
        }
    }
}

pub(super) fn check_continuity(file: &Checked<'_>, report: &mut Report) {
    let waypoints = &file.file.waypoints;
    for i in 1..waypoints.len() {
        let (a, b) = (&waypoints[i - 1], &waypoints[i]);
        for (f, (qa, qb)) in a.joints.iter().zip(&b.joints).enumerate() {
            for (j, (x, y)) in qa.iter().zip(qb).enumerate() {
                let step = (x - y).abs();
                if exceeds(step, MAX_JOINT_STEP + CONSTANT_TOLERANCE) {
                    report.add(
                        Some(i),
                        Rule::Continuity,
                        format!("finger {f} joint {j} steps by {step:.4} rad"),
                        Some(step),
                    );
                }
            }
        }
        let (dx, dr) = pose_change(&file.waypoints[i - 1].object, &file.waypoints[i].object);
        if exceeds(dx, MAX_POSITION_STEP + CONSTANT_TOLERANCE) {
            report.add(Some(i), Rule::Continuity, format!("object moves {dx:.4} m in one step"), Some(dx));
        }
        if exceeds(dr, MAX_ROTATION_STEP + CONSTANT_TOLERANCE) {
            report.add(Some(i), Rule::Continuity, format!("object turns {dr:.4} rad in one step"), Some(dr));
        }
    }
}

/// With time stamps and a finger's velocity limits: no joint of it faster than its limit
/// between consecutive waypoints.
pub(super) fn check_speeds(file: &Checked<'_>, report: &mut Report) {
    let Some(times) = &file.times else { return };
    let waypoints = &file.file.waypoints;
    for (f, finger) in file.file.fingers.iter().enumerate() {
        let Some(limits) = &finger.velocity_limits else { continue };
        for i in 1..waypoints.len() {
            let dt = times[i] - times[i - 1];
            for (j, &limit) in limits.iter().enumerate() {
                let speed = (waypoints[i].joints[f][j] - waypoints[i - 1].joints[f][j]).abs() / dt;
                if exceeds(speed, limit * (1.0 + SPEED_TOLERANCE)) {
                    report.add(
                        Some(i),
                        Rule::Continuity,
                        format!(
                            "time stamps: finger {f} joint {j} moves at {speed:.4} rad/s, its limit is {limit} rad/s"
                        ),
                        Some(speed - limit),
                    );
                }
            }
        }
    }
}

/// Rule 9: link k's pose relative to its parent (the palm for k = 0) must be a fixed
/// transform times a rotation about a fixed unit axis by the joint value, so relative to the
/// first waypoint it is a pure rotation, by exactly the change in the joint value, about one
/// axis.
pub(super) fn check_kinematics(file: &Checked<'_>, report: &mut Report) {
    let waypoints = &file.file.waypoints;
    let relative = |i: usize, f: usize, k: usize| {
        let links = &file.waypoints[i].links[f];
        let parent = if k == 0 { file.palm } else { links[k - 1] };
        parent.inverse() * links[k]
    };
    for (f, finger) in file.file.fingers.iter().enumerate() {
        for k in 0..finger.links.len() {
            let base = relative(0, f, k);
            let q0 = waypoints[0].joints[f][k];
            // The axis, from the waypoint where the joint moved most.
            let (far, _) = (0..waypoints.len())
                .map(|i| (i, (waypoints[i].joints[f][k] - q0).abs()))
                .fold((0, 0.0), |best, x| if x.1 > best.1 { x } else { best });
            // Its direction, signed by the joint's motion; a revolute joint turns its link by
            // exactly the change in the joint value, so only the direction is estimated.
            let dq_far = waypoints[far].joints[f][k] - q0;
            let turned = (base.inverse() * relative(far, f, k)).rotation.scaled_axis();
            let axis = (dq_far.abs() > MIN_AXIS_SPAN).then(|| (turned / dq_far).try_normalize(0.0)).flatten();
            for (i, w) in waypoints.iter().enumerate() {
                let delta = base.inverse() * relative(i, f, k);
                let dq = w.joints[f][k] - q0;
                let shift = delta.translation.vector.norm();
                // Without an axis (the joint or its link never turned), the least error over
                // every axis: a rotation by |dq| is that far from one by the link's angle.
                let angle_error = match axis {
                    Some(a) => delta.rotation.angle_to(&UnitQuaternion::from_scaled_axis(a * dq)),
                    None => (delta.rotation.angle() - dq.abs()).abs(),
                };
                if exceeds(shift, KINEMATIC_TOLERANCE) || exceeds(angle_error, KINEMATIC_TOLERANCE) {
                    report.add(
                        Some(i),
                        Rule::Kinematics,
                        format!("finger {f} link {k} is not where joint {k} = {:.6} puts it (shift {shift:.2e} m, angle {angle_error:.2e} rad)", q0 + dq),
                        Some(shift.max(angle_error)),
                    );
                }
            }
        }
    }
}
