//! Rules 6 and 7, segments.
//!
//! - Transfer (rule 6): the contact set and its object-frame points are constant and the
//!   object moves. With rolling contacts (`"rolling": true` in `contact_model`, thesis
//!   chapter 5) the same fingers hold throughout and each point moves continuously
//!   ([`MAX_ROLLING_STEP`] per waypoint on the object and on the fingertip, the fingertip
//!   point read from the tip link's pose) without slipping ([`MAX_ROLLING_SLIP`]).
//! - Regrasp (rule 7, with the format's "fewer or more holding fingers"): the object stands
//!   still; only the segment's finger moves; it may lift off (holding at the start, free at
//!   the end), land (free at the start, holding at the end), or both (holding at both ends),
//!   and is free at every waypoint in between; the other contacts are constant.

use super::validate::{Checked, Segment, SegmentKind};
use super::{exceeds, Report, Rule};
use crate::math::{Isometry3, Point3, Real, Vector3};
use crate::trajectory::format::{ContactJson, WaypointJson};

/// With rolling contacts, the most a contact point may move between consecutive waypoints
/// of a transfer, on the object (object frame) and on the fingertip (tip link frame):
/// rolling moves contacts continuously, and at the planner's resolution a contact rolls well
/// under this per waypoint.
pub const MAX_ROLLING_STEP: Real = 1e-3;
/// With rolling contacts, the most the two bodies may slip at a contact between consecutive
/// waypoints (m): the distance, at the later waypoint and along the contact's tangent plane
/// there, between the object's and the fingertip's material points that were the contact at
/// the earlier one. Rolling without slipping (thesis eq. 5.7) makes it vanish to first order
/// in the step; contacts held fixed on the object while the fingertip turns under them (the
/// model without rolling) slip by about the tip radius times the turn, 7e-5 m for a 7 mm tip
/// turning 0.01 rad. Planned rolling files slip under 6e-6 m per waypoint (on a sphere, the
/// first step after a regrasp, where a contact passes from the tessellation onto the exact
/// sphere), most steps under 1e-6 m.
pub const MAX_ROLLING_SLIP: Real = 2e-5;
/// Slack for rounding in comparisons of "constant" quantities.
pub(super) const CONSTANT_TOLERANCE: Real = 1e-9;

pub(super) fn check_segments(file: &Checked<'_>, report: &mut Report) {
    for (s, seg) in file.segments.iter().enumerate() {
        match seg.kind {
            SegmentKind::Transfer => {
                report.guarded(Rule::Transfer, Some(seg.first), |r| check_transfer(file, s, seg, r))
            }
            SegmentKind::Regrasp { finger } => {
                report.guarded(Rule::Regrasp, Some(seg.first), |r| check_regrasp(file, s, seg, finger, r));
            }
        }
    }
}

/// Translation and rotation between two poses.
pub(super) fn pose_change(a: &Isometry3, b: &Isometry3) -> (Real, Real) {
    ((a.translation.vector - b.translation.vector).norm(), a.rotation.angle_to(&b.rotation))
}

/// Whether two contact lists hold with the same fingers at the same points (within `tol`).
pub(super) fn same_contacts(a: &[ContactJson], b: &[ContactJson], tol: Real) -> bool {
    let sorted = |c: &[ContactJson]| {
        let mut v: Vec<ContactJson> = c.to_vec();
        v.sort_by_key(|c| c.finger);
        v
    };
    let (a, b) = (sorted(a), sorted(b));
    a.len() == b.len()
        && a.iter().zip(&b).all(|(x, y)| {
            x.finger == y.finger && !exceeds((Vector3::from(x.point) - Vector3::from(y.point)).norm(), tol)
        })
}

fn check_transfer(file: &Checked<'_>, s: usize, seg: &Segment, report: &mut Report) {
    let waypoints = &file.file.waypoints;
    if file.model.rolling {
        check_rolling_transfer(file, s, seg, report);
    } else {
        for i in seg.first..=seg.last {
            if !same_contacts(&waypoints[i].contacts, &waypoints[seg.first].contacts, CONSTANT_TOLERANCE) {
                report.add(Some(i), Rule::Transfer, format!("segment {s}: the grasp changes during a transfer"), None);
            }
        }
    }
    let (dx, dr) = pose_change(&file.waypoints[seg.first].object, &file.waypoints[seg.last].object);
    if !exceeds(dx, CONSTANT_TOLERANCE) && !exceeds(dr, CONSTANT_TOLERANCE) {
        report.add(
            Some(seg.first),
            Rule::Transfer,
            format!("segment {s}: the object does not move during a transfer"),
            None,
        );
    }
}

fn holding_fingers(w: &WaypointJson) -> Vec<usize> {
    let mut f: Vec<usize> = w.contacts.iter().map(|c| c.finger).collect();
    f.sort_unstable();
    f
}

/// Rule 6 with rolling contacts.
fn check_rolling_transfer(file: &Checked<'_>, s: usize, seg: &Segment, report: &mut Report) {
    let waypoints = &file.file.waypoints;
    let holding = holding_fingers(&waypoints[seg.first]);
    // The contact's object-frame point, its point in the tip link's frame, and the poses.
    let at = |i: usize, c: &ContactJson| {
        let object = file.waypoints[i].object;
        let tip = file.waypoints[i].links[c.finger][file.file.fingers[c.finger].tip_link];
        let point = Point3::from(c.point);
        (point, tip.inverse_transform_point(&(object * point)), object, tip)
    };
    for i in seg.first + 1..=seg.last {
        if holding_fingers(&waypoints[i]) != holding {
            report.add(
                Some(i),
                Rule::Transfer,
                format!("segment {s}: the fingers holding change during a transfer"),
                None,
            );
            continue;
        }
        for c in &waypoints[i].contacts {
            let Some(before) = waypoints[i - 1].contacts.iter().find(|b| b.finger == c.finger) else { continue };
            let f = c.finger;
            let (o0, d0, _, _) = at(i - 1, before);
            let (o1, d1, object, tip) = at(i, c);
            for (moved, surface) in [((o1 - o0).norm(), "object"), ((d1 - d0).norm(), "fingertip")] {
                if exceeds(moved, MAX_ROLLING_STEP + CONSTANT_TOLERANCE) {
                    report.add(
                        Some(i),
                        Rule::Transfer,
                        format!("segment {s}: finger {f}'s rolling contact jumps {moved:.2e} m on the {surface} in one waypoint (at most {MAX_ROLLING_STEP:.0e} m)"),
                        Some(moved),
                    );
                }
            }
            // Tangential only: along the normal the bodies are held touching (rules 3-4).
            let n = object.rotation * Vector3::from(c.normal);
            let apart = object * o0 - tip * d0;
            let slip = (apart - n * apart.dot(&n)).norm();
            if exceeds(slip, MAX_ROLLING_SLIP + CONSTANT_TOLERANCE) {
                report.add(
                    Some(i),
                    Rule::Transfer,
                    format!("segment {s}: finger {f} slips {slip:.2e} m on the object in one waypoint; rolling contacts may slip at most {MAX_ROLLING_SLIP:.0e} m"),
                    Some(slip),
                );
            }
        }
    }
}

fn check_regrasp(file: &Checked<'_>, s: usize, seg: &Segment, finger: usize, report: &mut Report) {
    let waypoints = &file.file.waypoints;
    let first = &waypoints[seg.first];
    let object = &file.waypoints[seg.first].object;
    let others = |w: &WaypointJson| w.contacts.iter().filter(|c| c.finger != finger).copied().collect::<Vec<_>>();
    let holds = |w: &WaypointJson| w.contacts.iter().any(|c| c.finger == finger);
    if !holds(first) && !holds(&waypoints[seg.last]) {
        report.add(
            Some(seg.first),
            Rule::Regrasp,
            format!("segment {s}: finger {finger} holds neither at the segment's start nor at its end, so it neither lifts off nor lands"),
            None,
        );
    }
    if (seg.first..=seg.last).all(|i| holds(&waypoints[i])) {
        report.add(
            Some(seg.first),
            Rule::Regrasp,
            format!("segment {s}: finger {finger} never leaves the object"),
            None,
        );
    }
    for (i, w) in waypoints.iter().enumerate().take(seg.last + 1).skip(seg.first) {
        let (dx, dr) = pose_change(&file.waypoints[i].object, object);
        let moved = dx.max(dr);
        if exceeds(moved, CONSTANT_TOLERANCE) {
            report.add(Some(i), Rule::Regrasp, format!("segment {s}: the object moves during a regrasp"), Some(moved));
        }
        if i > seg.first && i < seg.last && holds(w) {
            report.add(
                Some(i),
                Rule::Regrasp,
                format!("segment {s}: finger {finger} is listed as holding while it moves"),
                None,
            );
        }
        if !same_contacts(&others(w), &others(first), CONSTANT_TOLERANCE) {
            report.add(
                Some(i),
                Rule::Regrasp,
                format!("segment {s}: a contact other than finger {finger}'s changes"),
                None,
            );
        }
        for (f, q) in w.joints.iter().enumerate() {
            let changed = q.iter().zip(&first.joints[f]).map(|(a, b)| (a - b).abs()).fold(0.0, Real::max);
            if f != finger && exceeds(changed, CONSTANT_TOLERANCE) {
                report.add(
                    Some(i),
                    Rule::Regrasp,
                    format!("segment {s}: finger {f} moves during finger {finger}'s regrasp"),
                    Some(changed),
                );
            }
        }
    }
}
