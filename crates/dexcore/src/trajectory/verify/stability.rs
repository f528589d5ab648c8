//! Rule 5, stability: at every waypoint the listed contacts form a force-closure grasp under
//! the file's contact model (this checker's own linearized cones, wrenches about `centre`,
//! torques divided by `torque_scale`), decided by the convex hull of the wrenches: the
//! origin strictly inside (epsilon > 0). At least 3 contacts with point friction, 2 with
//! soft fingers.
//!
//! The verdict depends only on the contacts (the model and centre are the file's), so it is
//! computed once per distinct contact set, keyed on the contacts' exact bits: transfers
//! without rolling and regrasps repeat theirs at every waypoint.

use std::collections::HashMap;

use super::validate::{Checked, ContactKind, Model};
use super::{Report, Rule};
use crate::grasp::wrenches_epsilon_quality;
use crate::math::{orthonormal_basis, Point3, Real, Vector3, Wrench};
use crate::trajectory::format::ContactJson;

/// The verdict on one contact set.
#[derive(Clone, Copy, PartialEq)]
enum Verdict {
    ForceClosure,
    NotForceClosure,
    /// A wrench or the hull's epsilon is not a finite number (an extreme `mu` or
    /// `torque_scale`): failed, never passed.
    NotFinite,
}

pub(super) fn check_stability(file: &Checked<'_>, report: &mut Report) {
    let least = match file.model.kind {
        ContactKind::PointFriction => 3,
        ContactKind::SoftFinger => 2,
    };
    let centre = Point3::from(file.file.object.centre);
    let mut verdicts: HashMap<Vec<u64>, Verdict> = HashMap::new();
    for (i, w) in file.file.waypoints.iter().enumerate() {
        report.guarded(Rule::Stability, Some(i), |r| {
            if w.contacts.len() < least {
                let message = format!("{} contacts, at least {least} needed", w.contacts.len());
                r.add(Some(i), Rule::Stability, message, None);
                return;
            }
            let verdict =
                *verdicts.entry(key(&w.contacts)).or_insert_with(|| verdict(&file.model, &centre, &w.contacts));
            match verdict {
                Verdict::ForceClosure => {}
                Verdict::NotForceClosure => r.add(Some(i), Rule::Stability, "the contacts are not force closure", None),
                Verdict::NotFinite => {
                    r.add(Some(i), Rule::Stability, "the wrenches or their hull are not finite numbers", None);
                }
            }
        });
    }
}

/// The exact bits of a contact set, in file order.
fn key(contacts: &[ContactJson]) -> Vec<u64> {
    contacts
        .iter()
        .flat_map(|c| std::iter::once(c.finger as u64).chain(c.point.iter().chain(&c.normal).map(|x| x.to_bits())))
        .collect()
}

fn verdict(model: &Model, centre: &Point3, contacts: &[ContactJson]) -> Verdict {
    let w = wrenches(model, centre, contacts);
    if !w.iter().all(|w| w.iter().all(|x| x.is_finite())) {
        return Verdict::NotFinite;
    }
    let epsilon = wrenches_epsilon_quality(&w);
    if !epsilon.is_finite() {
        Verdict::NotFinite
    } else if epsilon > 0.0 {
        Verdict::ForceClosure
    } else {
        Verdict::NotForceClosure
    }
}

/// This checker's own linearized cones: unit edges at equal angles around the inward
/// normal, wrenches about `centre`, torques divided by `torque_scale`; soft fingers add a
/// torsional pair per edge.
fn wrenches(m: &Model, centre: &Point3, contacts: &[ContactJson]) -> Vec<Wrench> {
    let mut out = Vec::new();
    for c in contacts {
        let n = Vector3::from(c.normal).normalize();
        let r = Point3::from(c.point) - centre;
        let (t1, t2) = orthonormal_basis(&n);
        for j in 0..m.cone_edges {
            let a = std::f64::consts::TAU * j as Real / m.cone_edges as Real;
            let s = (-n + (t1 * a.cos() + t2 * a.sin()) * m.mu).normalize();
            let torque = r.cross(&s) / m.torque_scale;
            match m.kind {
                ContactKind::SoftFinger => {
                    let normal_force = -s.dot(&n);
                    for sign in [1.0, -1.0] {
                        let twist = n * (sign * m.mu_t * normal_force / m.torque_scale);
                        let t = torque + twist;
                        out.push(Wrench::new(s.x, s.y, s.z, t.x, t.y, t.z));
                    }
                }
                ContactKind::PointFriction => out.push(Wrench::new(s.x, s.y, s.z, torque.x, torque.y, torque.z)),
            }
        }
    }
    out
}
