//! `dex verify`: re-checks a trajectory file against every rule of the `dexcore-trajectory/1`
//! format, on its own, and fails closed.
//!
//! It shares only geometry loading with the planner: bodies are the file's meshes (parry
//! BVH queries, not the planner's capsules), wrenches come from this checker's own cone code
//! and stability from the convex hull of the wrenches (epsilon > 0, the grasp module's hull
//! code, not the planner's force-closure test), and kinematic consistency is derived
//! from the link poses alone (the file carries no joint axes).
//!
//! Two stages:
//! 1. `validate` reads the whole file once and turns it into a `Checked` file: every number
//!    finite and bounded, every quaternion of unit norm, every index in range, every name
//!    known, every mesh well formed. Anything else is a rule 0 (structure) violation naming
//!    the field, and no geometry runs.
//! 2. The rule checks take only a `Checked` file, so they never see NaN, an infinite
//!    coordinate or a dangling index: `motion` (rules 1, 2, 8, 9 and time stamps),
//!    `collision` (rule 3), `contacts` (rule 4 and the normals), `stability` (rule 5),
//!    `segments` (rules 6 and 7, rolling, fewer or more holding fingers).
//!
//! Failing closed: every comparison with a tolerance is written with `exceeds`, true for NaN;
//! a panic inside any check (on any thread) becomes a violation of that check's rule at the
//! waypoint it was checking.

mod collision;
mod contacts;
mod motion;
mod segments;
mod stability;
mod validate;

use std::panic::{catch_unwind, AssertUnwindSafe};

use super::format::TrajectoryFile;
use crate::math::Real;

pub use collision::{MESH_DEVIATION, TOUCH_TOLERANCE};
pub use contacts::MAX_NORMAL_ANGLE;
pub use segments::{MAX_ROLLING_SLIP, MAX_ROLLING_STEP};
use validate::Checked;
pub use validate::{MAX_CONE_EDGES, MAX_COORDINATE, MIN_CONE_EDGES, UNIT_TOLERANCE};

/// The rules of the format, numbered as in its description.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rule {
    /// 0: the file's structure (format, sizes, indices, finite numbers, unit quaternions,
    /// known names, contact-model values, meshes).
    Structure,
    /// 1: start and goal.
    StartGoal,
    /// 2: joint limits.
    JointLimits,
    /// 3: collision.
    Collision,
    /// 4: contacts on the tip, normals against the object's surface.
    Contact,
    /// 5: force closure.
    Stability,
    /// 6: transfer segments (with rolling contacts when the file says so).
    Transfer,
    /// 7: regrasp segments (a finger lifting off, landing, or both).
    Regrasp,
    /// 8: continuity (steps between waypoints; joint speeds when the file has time stamps).
    Continuity,
    /// 9: kinematic consistency.
    Kinematics,
}

impl Rule {
    /// The rule's number in the format's description (0 for structure).
    #[must_use]
    pub fn number(self) -> u8 {
        self as u8
    }

    /// The rule's name, as `dex verify` prints it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Rule::Structure => "structure",
            Rule::StartGoal => "start and goal",
            Rule::JointLimits => "joint limits",
            Rule::Collision => "collision",
            Rule::Contact => "contact",
            Rule::Stability => "stability",
            Rule::Transfer => "transfer",
            Rule::Regrasp => "regrasp",
            Rule::Continuity => "continuity",
            Rule::Kinematics => "kinematics",
        }
    }
}

/// One broken rule.
#[derive(Clone, Debug, PartialEq)]
pub struct Violation {
    /// Waypoint index, when the violation is at one.
    pub waypoint: Option<usize>,
    /// The rule.
    pub rule: Rule,
    /// What is wrong (field, bodies involved, which quantity).
    pub message: String,
    /// By how much, in the quantity's unit.
    pub amount: Option<Real>,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(w) = self.waypoint {
            write!(f, "waypoint {w}: ")?;
        }
        write!(f, "rule {} ({}): {}", self.rule.number(), self.rule.name(), self.message)?;
        if let Some(a) = self.amount {
            write!(f, " (amount {a:.3e})")?;
        }
        Ok(())
    }
}

/// The violations found so far, in check order.
#[derive(Default)]
struct Report {
    violations: Vec<Violation>,
}

impl Report {
    fn add(&mut self, waypoint: Option<usize>, rule: Rule, message: impl Into<String>, amount: Option<Real>) {
        self.violations.push(Violation { waypoint, rule, message: message.into(), amount });
    }

    /// Runs `check`; a panic inside it becomes a violation of `rule` at `waypoint`.
    fn guarded(&mut self, rule: Rule, waypoint: Option<usize>, check: impl FnOnce(&mut Report)) {
        let mut part = Report::default();
        match catch_unwind(AssertUnwindSafe(|| check(&mut part))) {
            Ok(()) => self.violations.append(&mut part.violations),
            Err(payload) => {
                // What was found before the panic stands; the check is then failed.
                self.violations.append(&mut part.violations);
                self.add(waypoint, rule, format!("the check failed: {}", panic_message(&*payload)), None);
            }
        }
    }
}

/// The text of a panic payload.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic".to_string()
    }
}

/// Whether `value` breaks the bound `limit`: true when it is larger, and when either is NaN,
/// so that a non-finite intermediate is a violation, never a pass.
#[must_use]
fn exceeds(value: Real, limit: Real) -> bool {
    !(value <= limit)
}

/// Re-checks `file` against every rule; an empty list means it is valid.
#[must_use]
pub fn verify(file: &TrajectoryFile) -> Vec<Violation> {
    let mut report = Report::default();
    let mut checked = None;
    report.guarded(Rule::Structure, None, |r| checked = validate::validate(file, r));
    let Some(checked) = checked else {
        if report.violations.is_empty() {
            report.add(None, Rule::Structure, "the file could not be validated", None);
        }
        return report.violations;
    };
    check_rules(&checked, &mut report);
    report.violations
}

fn check_rules(file: &Checked<'_>, report: &mut Report) {
    report.guarded(Rule::StartGoal, None, |r| motion::check_start_goal(file, r));
    report.guarded(Rule::JointLimits, None, |r| motion::check_joint_limits(file, r));
    report.guarded(Rule::Collision, None, |r| collision::check_collisions(file, r));
    report.guarded(Rule::Contact, None, |r| contacts::check_contacts(file, r));
    report.guarded(Rule::Stability, None, |r| stability::check_stability(file, r));
    report.guarded(Rule::Transfer, None, |r| segments::check_segments(file, r));
    report.guarded(Rule::Continuity, None, |r| motion::check_continuity(file, r));
    report.guarded(Rule::Continuity, None, |r| motion::check_speeds(file, r));
    report.guarded(Rule::Kinematics, None, |r| motion::check_kinematics(file, r));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_inside_a_check_is_a_violation_of_its_rule_at_its_waypoint() {
        let mut report = Report::default();
        report.guarded(Rule::Collision, Some(7), |r| {
            r.add(Some(7), Rule::Collision, "found first", None);
            panic!("index out of bounds");
        });
        let v = &report.violations;
        assert_eq!(v.len(), 2, "{v:?}");
        assert_eq!((v[1].rule, v[1].waypoint), (Rule::Collision, Some(7)));
        assert_eq!(v[1].message, "the check failed: index out of bounds");
    }

    #[test]
    fn nan_and_infinity_exceed_every_bound() {
        assert!(exceeds(Real::NAN, 1.0) && exceeds(1.0, Real::NAN) && exceeds(Real::INFINITY, 1e300));
        assert!(!exceeds(1.0, 1.0) && exceeds(1.0 + 1e-15, 1.0));
    }
}
