//! Contact models and their linearized friction cones (thesis 2.1.4.1, eq. 2.1-2.6).
//!
//! Each contact becomes a handful of *primitive wrenches*: the wrenches of unit contact
//! forces on the edges of the linearized cone (eq. 2.5-2.6). Any force the contact can
//! transmit (within the linearization) is a non-negative combination of them.
//!
//! # Linearization, and why it is conservative
//!
//! * Point contact with friction: `cone_edges` unit edges on the boundary of the Coulomb
//!   cone (half-angle `atan(mu)`). The polyhedral cone is *inscribed* in the circular one,
//!   so every force it contains is a legal one: the test never accepts a grasp the true
//!   model rejects (it may reject a few the true model accepts, more so with few edges).
//! * Soft finger (eq. 2.3-2.4, `f_n >= sqrt(|f_t|^2/mu^2 + m^2/mu_t^2)`): in the
//!   normalized coordinates `(f_t/(mu f_n), m/(mu_t f_n))` the admissible set is the unit
//!   ball. We keep the `cone_edges` point-contact edges (the equator of that ball, `m = 0`)
//!   and add its two poles: the unit normal force with torsional moment `+mu_t` and
//!   `-mu_t` about the normal. All generators lie *on* the elliptic cone, so their conic
//!   hull (a bipyramid over the edge polygon) is inscribed in it: conservative as well.
//!   The alternative of giving every edge both torsions `±mu_t f_n` is *not*
//!   conservative (the point `(|f_t| = mu f_n, |m| = mu_t f_n)` is outside the ellipse by
//!   a factor `sqrt 2`). A soft finger never does worse than a point contact with the same
//!   `mu`, and two antipodal soft fingers are force closure when `mu > 0` and
//!   `mu_t > 0` (thesis 2.2.1.1).
//!
//! # Units
//!
//! Torques are divided by [`ContactModel::torque_scale`], a characteristic length of the
//! object, so that force and torque coordinates are both of order one and the quality
//! (ball radius in wrench space) does not depend on the length unit. We use the radius
//! of the object's bounding sphere about `centre`; the caller passes it.

use crate::math::{orthonormal_basis, Point3, Real, Vector3, Wrench};
use crate::{Error, Result};

/// Which contact model turns a finger contact into wrenches (thesis 2.1.4.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactKind {
    /// Point contact with Coulomb friction: a force in the friction cone, no moment
    /// (eq. 2.1-2.2).
    PointFriction,
    /// Soft finger, elliptic approximation: a force in the friction cone plus a torsional
    /// moment about the normal (eq. 2.3-2.4).
    SoftFinger,
}

/// A contact model with its friction parameters and linearization.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactModel {
    /// The contact model.
    pub kind: ContactKind,
    /// Coulomb friction coefficient (cone half-angle `atan(mu)`), `>= 0`.
    pub mu: Real,
    /// Soft-finger torsional coefficient, a length in metres: `|m_n| <= mu_t * f_n`.
    /// Ignored by [`ContactKind::PointFriction`]. `>= 0`.
    pub mu_t: Real,
    /// Number of edges of the linearized friction cone (`n_c` of eq. 2.5), `>= 3`.
    pub cone_edges: usize,
    /// Characteristic length dividing torques (metres, `> 0`): we use the radius of the
    /// object's bounding sphere about the torque reference point.
    pub torque_scale: Real,
}

impl ContactModel {
    /// A point-contact-with-friction model.
    #[must_use]
    pub fn point_friction(mu: Real, cone_edges: usize, torque_scale: Real) -> Self {
        Self { kind: ContactKind::PointFriction, mu, mu_t: 0.0, cone_edges, torque_scale }
    }

    /// A soft-finger model (elliptic approximation).
    #[must_use]
    pub fn soft_finger(mu: Real, mu_t: Real, cone_edges: usize, torque_scale: Real) -> Self {
        Self { kind: ContactKind::SoftFinger, mu, mu_t, cone_edges, torque_scale }
    }

    /// Number of primitive wrenches each contact contributes: `cone_edges` for a point
    /// contact, `cone_edges + 2` (the two torsional poles) for a soft finger.
    #[must_use]
    pub fn wrenches_per_contact(&self) -> usize {
        match self.kind {
            ContactKind::PointFriction => self.cone_edges,
            ContactKind::SoftFinger => self.cone_edges + 2,
        }
    }

    /// Fewest contacts that can possibly be force closure: 3 point contacts (two leave
    /// the rotation about the line through them free), 2 soft fingers.
    #[must_use]
    pub fn min_contacts(&self) -> usize {
        match self.kind {
            ContactKind::PointFriction => 3,
            ContactKind::SoftFinger => 2,
        }
    }

    /// Checks the parameters (finite, non-negative, at least 3 edges, positive scale).
    pub fn validate(&self) -> Result<()> {
        match self.problem() {
            None => Ok(()),
            Some(reason) => Err(Error::Argument(format!("contact model: {reason}"))),
        }
    }

    /// What is wrong with the parameters, without allocating.
    pub(crate) fn problem(&self) -> Option<&'static str> {
        if !(self.mu.is_finite() && self.mu >= 0.0) {
            Some("mu must be finite and >= 0")
        } else if !(self.mu_t.is_finite() && self.mu_t >= 0.0) {
            Some("mu_t must be finite and >= 0")
        } else if self.cone_edges < 3 {
            Some("cone_edges must be >= 3")
        } else if !(self.torque_scale.is_finite() && self.torque_scale > 0.0) {
            Some("torque_scale must be finite and > 0")
        } else {
            None
        }
    }
}

/// A finger contact in the object frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// The contact point on the object surface.
    pub point: Point3,
    /// The OUTWARD surface normal at the point (normalized internally, need not be
    /// unit). The finger pushes inward, along `-normal`, within the friction cone.
    pub normal: Vector3,
}

impl Contact {
    /// A contact at `point` with outward normal `normal`.
    #[must_use]
    pub fn new(point: Point3, normal: Vector3) -> Self {
        Self { point, normal }
    }

    /// The unit outward normal, or `None` when the data are not finite or the normal is
    /// (numerically) zero.
    fn unit_normal(&self) -> Option<Vector3> {
        let finite = self.point.coords.iter().chain(self.normal.iter()).all(|v| v.is_finite());
        let len = self.normal.norm();
        (finite && len > MIN_NORMAL_LENGTH).then(|| self.normal / len)
    }
}

/// Normals shorter than this are rejected as undefined.
const MIN_NORMAL_LENGTH: Real = 1e-12;
/// A full turn (the cast keeps the code generic over [`Real`]).
const TAU: Real = std::f64::consts::TAU as Real;

/// Writes the primitive wrenches of `contacts` into `out` (cleared first), contact after
/// contact, [`ContactModel::wrenches_per_contact`] each, torques taken about `centre` and
/// divided by `model.torque_scale`.
///
/// Reuses `out`'s allocation: no allocation once it is large enough.
///
/// # Errors
/// [`Error::Argument`] when the model is invalid, `centre` is not finite, or a contact
/// has a non-finite point/normal or a zero normal; `out` is then left empty.
pub fn primitive_wrenches(
    model: &ContactModel,
    centre: &Point3,
    contacts: &[Contact],
    out: &mut Vec<Wrench>,
) -> Result<()> {
    match build_wrenches(model, centre, contacts, out) {
        None => Ok(()),
        Some(reason) => Err(Error::Argument(format!("primitive wrenches: {reason}"))),
    }
}

/// [`primitive_wrenches`] without allocating on failure: returns what was wrong.
pub(crate) fn build_wrenches(
    model: &ContactModel,
    centre: &Point3,
    contacts: &[Contact],
    out: &mut Vec<Wrench>,
) -> Option<&'static str> {
    out.clear();
    if let Some(reason) = model.problem() {
        return Some(reason);
    }
    if !centre.coords.iter().all(|v| v.is_finite()) {
        return Some("centre is not finite");
    }
    out.reserve(contacts.len() * model.wrenches_per_contact());
    for contact in contacts {
        let Some(n) = contact.unit_normal() else {
            out.clear();
            return Some("contact point/normal not finite or normal is zero");
        };
        push_contact_wrenches(model, &(contact.point - centre), &n, out);
    }
    None
}

/// Appends one contact's primitive wrenches (`r`: contact point relative to the centre,
/// `n`: unit outward normal).
fn push_contact_wrenches(model: &ContactModel, r: &Vector3, n: &Vector3, out: &mut Vec<Wrench>) {
    let inv_scale = 1.0 / model.torque_scale;
    let wrench = |force: Vector3, torsion: Vector3| {
        let torque = (r.cross(&force) + torsion) * inv_scale;
        Wrench::new(force.x, force.y, force.z, torque.x, torque.y, torque.z)
    };
    let (t1, t2) = orthonormal_basis(n);
    // Unit edges s_j = (-n + mu (cos θ_j t1 + sin θ_j t2)) / sqrt(1 + mu²); the angles
    // are stepped by a rotation recurrence (one sin_cos per contact).
    let norm = 1.0 / (1.0 + model.mu * model.mu).sqrt();
    let step = TAU / model.cone_edges as Real;
    let (sin_step, cos_step) = step.sin_cos();
    let (mut c, mut s) = (1.0, 0.0);
    for _ in 0..model.cone_edges {
        let edge = (-n + (t1 * c + t2 * s) * model.mu) * norm;
        out.push(wrench(edge, Vector3::zeros()));
        (c, s) = (c * cos_step - s * sin_step, s * cos_step + c * sin_step);
    }
    if model.kind == ContactKind::SoftFinger {
        // The two poles of the elliptic model: unit normal force, torsion ±mu_t f_n.
        out.push(wrench(-n, n * model.mu_t));
        out.push(wrench(-n, -n * model.mu_t));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn contact() -> Contact {
        Contact::new(Point3::new(0.3, -0.2, 0.5), Vector3::new(1.0, 2.0, -0.5))
    }

    #[test]
    fn point_edges_are_unit_inward_and_on_the_cone() {
        let model = ContactModel::point_friction(0.6, 8, 2.0);
        let centre = Point3::new(0.1, 0.1, 0.0);
        let mut out = Vec::new();
        primitive_wrenches(&model, &centre, &[contact()], &mut out).unwrap();
        assert_eq!(out.len(), 8);
        let n = contact().normal.normalize();
        let r = contact().point - centre;
        let mut mean_tangent = Vector3::zeros();
        for w in &out {
            let f = Vector3::new(w[0], w[1], w[2]);
            let tau = Vector3::new(w[3], w[4], w[5]);
            assert!((f.norm() - 1.0).abs() < 1e-12);
            let fn_ = -f.dot(&n);
            let ft = (f + n * fn_).norm();
            assert!(fn_ > 0.0, "force must push inward");
            assert!((ft / fn_ - 0.6).abs() < 1e-12, "edge must lie on the cone boundary");
            assert!((tau - r.cross(&f) / 2.0).norm() < 1e-12);
            mean_tangent += f + n * fn_;
        }
        // Evenly spread edges: tangential parts cancel.
        assert!(mean_tangent.norm() < 1e-12);
    }

    #[test]
    fn soft_finger_adds_two_torsional_poles() {
        let model = ContactModel::soft_finger(0.5, 0.01, 4, 0.1);
        let mut out = Vec::new();
        primitive_wrenches(&model, &Point3::origin(), &[contact(), contact()], &mut out).unwrap();
        assert_eq!(out.len(), 12);
        assert_eq!(model.wrenches_per_contact(), 6);
        let n = contact().normal.normalize();
        let r = contact().point.coords;
        for (k, sign) in [(4, 1.0), (5, -1.0)] {
            let w = out[k];
            assert!((Vector3::new(w[0], w[1], w[2]) + n).norm() < 1e-12);
            let tau = Vector3::new(w[3], w[4], w[5]) * 0.1 - r.cross(&-n);
            assert!((tau - n * (sign * 0.01)).norm() < 1e-12);
        }
    }

    #[test]
    fn buffer_is_reused_and_invalid_input_is_reported() {
        let model = ContactModel::point_friction(0.5, 6, 1.0);
        let mut out = Vec::with_capacity(64);
        let ptr = out.as_ptr();
        primitive_wrenches(&model, &Point3::origin(), &[contact(); 4], &mut out).unwrap();
        assert_eq!((out.len(), out.as_ptr()), (24, ptr));
        let bad = Contact::new(Point3::origin(), Vector3::new(Real::NAN, 0.0, 1.0));
        assert!(primitive_wrenches(&model, &Point3::origin(), &[contact(), bad], &mut out).is_err());
        assert!(out.is_empty());
        let zero = Contact::new(Point3::origin(), Vector3::zeros());
        assert!(primitive_wrenches(&model, &Point3::origin(), &[zero], &mut out).is_err());
        for bad_model in [
            ContactModel::point_friction(-0.1, 6, 1.0),
            ContactModel::point_friction(0.5, 2, 1.0),
            ContactModel::point_friction(0.5, 6, 0.0),
            ContactModel::soft_finger(0.5, Real::NAN, 6, 1.0),
        ] {
            assert!(bad_model.validate().is_err());
            assert!(primitive_wrenches(&bad_model, &Point3::origin(), &[contact()], &mut out).is_err());
        }
        assert!(model.validate().is_ok());
    }
}
