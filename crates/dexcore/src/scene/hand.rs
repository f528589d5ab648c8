//! Building a [`Hand`] from a hand file, and the built-in hands.

use std::path::Path;

use super::build::{pose_from_spec, shape_from_spec, Checks};
use super::spec::{FingerKindSpec, FingerSpec, HandSpec, RingSpec};
use super::toml_error::parse_toml;
use crate::error::Result;
use crate::kinematics::MAX_LINKS;
use crate::kinematics::{Finger, Hand, IkSolver, Joint, LinkGeometry, Palm, MAX_DOF, MAX_FINGERS};
use crate::math::{Isometry3, Matrix3, Point3, Real, UnitQuaternion, UnitVector3, Vector3};

/// Built-in hand files, by name.
pub const BUILTIN_HANDS: &[(&str, &str)] = &[("thesis4", include_str!("../../../../scenes/hands/thesis4.toml"))];

/// Tolerance of meshed hand shapes (m).
const HAND_MESH_TOLERANCE: Real = 2e-5;

/// The built-in hand `name`, if there is one.
///
/// # Errors
/// As `load_hand_text` (a built-in hand is valid, so only on a broken build).
pub fn builtin_hand(name: &str) -> Option<Result<Hand>> {
    BUILTIN_HANDS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(n, text)| load_hand_text(text, Path::new(&format!("<built-in hand {n}>")), Path::new(".")))
}

/// Loads a hand file.
///
/// # Errors
/// [`crate::Error::File`], [`crate::Error::Io`], [`crate::Error::Parse`] or [`crate::Error::Invalid`] naming the file
/// and field.
pub fn load_hand(path: &Path) -> Result<Hand> {
    let text = crate::files::read_text(path, crate::files::FileKind::Hand)?;
    load_hand_text(&text, path, path.parent().unwrap_or(Path::new(".")))
}

/// Builds a hand from the text of a hand file named `file` (for messages); relative mesh
/// paths are resolved against `dir`.
///
/// # Errors
/// [`Error::Parse`] or [`Error::Invalid`] naming the file and field.
pub fn load_hand_text(text: &str, file: &Path, dir: &Path) -> Result<Hand> {
    let spec: HandSpec = parse_toml(text, file)?;
    let checks = Checks { file };
    let palm = Palm {
        shape: shape_from_spec(&spec.palm.shape, &checks, "palm.shape", dir, HAND_MESH_TOLERANCE)?,
        pose: pose_from_spec(&spec.palm.pose, &checks, "palm.pose")?,
    };
    let mut fingers = Vec::new();
    if let Some(ring) = &spec.ring {
        fingers.extend(ring_fingers(ring, &checks)?);
    }
    for (i, f) in spec.fingers.iter().enumerate() {
        fingers.push(explicit_finger(f, i, &checks)?);
    }
    if !(2..=MAX_FINGERS).contains(&fingers.len()) {
        return Err(
            checks.invalid("finger", format!("a hand needs 2 to {MAX_FINGERS} fingers, found {}", fingers.len()))
        );
    }
    let links: usize = fingers.iter().map(|f| f.links.len()).sum();
    if links > MAX_LINKS {
        return Err(
            checks.invalid("finger", format!("a hand may have at most {MAX_LINKS} links in all, found {links}"))
        );
    }
    Ok(Hand { name: spec.name, palm, fingers })
}

fn ring_fingers(ring: &RingSpec, checks: &Checks) -> Result<Vec<Finger>> {
    if ring.count == 0 {
        return Err(checks.invalid("ring.count", "must be at least 1"));
    }
    checks.finite("ring.radius", &[ring.radius, ring.height, ring.phase])?;
    (0..ring.count)
        .map(|i| {
            let angle = ring.phase + std::f64::consts::TAU * i as Real / ring.count as Real;
            let outward = Vector3::new(angle.cos(), angle.sin(), 0.0);
            let up = Vector3::z();
            // Columns: x up, y = z cross x, z radially outward.
            let rotation = Matrix3::from_columns(&[up, outward.cross(&up), outward]);
            let base = Isometry3::from_parts(
                (outward * ring.radius + up * ring.height).into(),
                UnitQuaternion::from_matrix(&rotation),
            );
            finger_from_kind(&ring.finger, format!("f{i}"), base, checks, "ring.finger")
        })
        .collect()
}

fn explicit_finger(spec: &FingerSpec, index: usize, checks: &Checks) -> Result<Finger> {
    let field = format!("finger[{index}]");
    let base = pose_from_spec(&spec.base, checks, &format!("{field}.base"))?;
    let name = spec.name.clone().unwrap_or_else(|| format!("f{index}"));
    finger_from_kind(&spec.kinematics, name, base, checks, &format!("{field}.kinematics"))
}

fn check_limits(limits: &[[Real; 2]], checks: &Checks, field: &str) -> Result<()> {
    for (j, l) in limits.iter().enumerate() {
        checks.finite(&format!("{field}[{j}]"), l)?;
        if l[0] >= l[1] {
            return Err(checks.invalid(
                format!("{field}[{j}]"),
                format!("joint limits are inverted or empty: lower {} >= upper {}", l[0], l[1]),
            ));
        }
    }
    Ok(())
}

fn finger_from_kind(
    kind: &FingerKindSpec,
    name: String,
    base: Isometry3,
    checks: &Checks,
    field: &str,
) -> Result<Finger> {
    match kind {
        FingerKindSpec::AbductionFlexionFlexion { lengths, link_radii, limits } => {
            checks.finite(&format!("{field}.lengths"), lengths)?;
            checks.finite(&format!("{field}.link_radii"), link_radii)?;
            check_limits(limits, checks, &format!("{field}.limits"))?;
            if lengths[0] < 0.0 || lengths[1] <= 0.0 || lengths[2] <= 0.0 {
                return Err(checks.invalid(format!("{field}.lengths"), "a0 must be >= 0, a1 and a2 > 0"));
            }
            if link_radii.iter().any(|r| *r <= 0.0) {
                return Err(checks.invalid(format!("{field}.link_radii"), "radii must be > 0"));
            }
            let [a0, a1, a2] = *lengths;
            let offsets = [0.0, a0, a1];
            let axes = [Vector3::z_axis(), Vector3::y_axis(), Vector3::y_axis()];
            let ends = [a0, a1, a2];
            let joints = (0..3)
                .map(|j| Joint {
                    origin: Isometry3::translation(offsets[j], 0.0, 0.0),
                    axis: axes[j],
                    limits: limits[j],
                })
                .collect();
            let links = (0..3)
                .map(|j| LinkGeometry { a: Point3::origin(), b: Point3::new(ends[j], 0.0, 0.0), radius: link_radii[j] })
                .collect();
            Ok(Finger {
                name,
                base,
                joints,
                links,
                tip: Point3::new(a2, 0.0, 0.0),
                tip_radius: link_radii[2],
                ik: IkSolver::AbductionFlexionFlexion { a0, a1, a2 },
            })
        }
        FingerKindSpec::Chain { joints, links, tip, tip_radius } => {
            if joints.is_empty() || joints.len() > MAX_DOF {
                return Err(checks.invalid(
                    format!("{field}.joints"),
                    format!("need 1 to {MAX_DOF} joints, found {}", joints.len()),
                ));
            }
            if links.len() != joints.len() {
                return Err(checks.invalid(
                    format!("{field}.links"),
                    format!("need one link per joint: {} joints, {} links", joints.len(), links.len()),
                ));
            }
            let limits: Vec<_> = joints.iter().map(|j| j.limits).collect();
            check_limits(&limits, checks, &format!("{field}.joints.limits"))?;
            let mut built = Vec::new();
            for (j, spec) in joints.iter().enumerate() {
                let jf = format!("{field}.joints[{j}]");
                checks.finite(&format!("{jf}.axis"), &spec.axis)?;
                let axis = UnitVector3::try_new(Vector3::from(spec.axis), 1e-9)
                    .ok_or_else(|| checks.invalid(format!("{jf}.axis"), "axis has zero length"))?;
                built.push(Joint {
                    origin: pose_from_spec(&spec.origin, checks, &format!("{jf}.origin"))?,
                    axis,
                    limits: spec.limits,
                });
            }
            let mut geometry = Vec::new();
            for (l, spec) in links.iter().enumerate() {
                let lf = format!("{field}.links[{l}]");
                checks.finite(&lf, &[spec.a, spec.b].concat())?;
                checks.positive(&format!("{lf}.radius"), spec.radius)?;
                geometry.push(LinkGeometry { a: spec.a.into(), b: spec.b.into(), radius: spec.radius });
            }
            checks.finite(&format!("{field}.tip"), tip)?;
            if !(*tip_radius >= 0.0) {
                return Err(checks.invalid(format!("{field}.tip_radius"), "must be >= 0"));
            }
            Ok(Finger {
                name,
                base,
                joints: built,
                links: geometry,
                tip: (*tip).into(),
                tip_radius: *tip_radius,
                ik: IkSolver::Numerical,
            })
        }
    }
}
