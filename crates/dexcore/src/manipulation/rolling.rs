//! Rolling contacts, thesis chapter 5: hemispherical fingertips that roll without slipping
//! on the object during transfer paths, so that the contact point moves on both surfaces.
//!
//! - Contact kinematics (5.1.1, after Cole, Hauser and Sastry): a contact keeps the two
//!   surfaces touching with opposite normals (eq. 5.3-5.4) and the two bodies' velocities
//!   equal at the contact (eq. 5.7: no slip). The contact then moves on the object and on the
//!   fingertip at equal speeds, `R_o c_o' = R_d c_d'` (eq. 5.11-5.12), at a rate set by the
//!   bodies' relative rotation and the surfaces' curvatures (eq. 5.13-5.14).
//!   [`sphere_on_sphere_rate`] is eq. 5.14 in closed form for a ball on a sphere (the 3-D
//!   form of eq. 5.22), the reference the tests hold the numerical method to.
//! - The configuration (5.2.1): a contact is its point on the object; on a fingertip of a
//!   three-joint finger the point (u_d, v_d) and the spin psi follow from the object pose and
//!   that point by the fingertip IK, as the thesis notes, so [`Configuration`] is unchanged
//!   and the fingertip point is read from the forward kinematics ([`fingertip_point`]).
//! - The transfer local method (5.2.2.3, Algorithm 7), one step from object pose `p(t)` to
//!   `p(t + dt)` per holding finger ([`roll_finger`]): line 2, the object's contact point
//!   carried by the object, `c' = p(t + dt) c_o(t)`; line 3, the finger placed by IK so that
//!   its *fingertip* contact point `c_d(t)` (not the tip centre) lands on `c'`, so that both
//!   bodies' material points at the contact move together (no slip, eq. 5.7); line 4
//!   (`calcul_nouveaux_contacts`, fig. 5.5) the correction back to a single point contact by
//!   a distance / penetration query between the fingertip ball and the object
//!   ([`closest_contact`]), then the finger placed on that contact. For a ball fingertip
//!   both cases of fig. 5.5 come to the same query: whether the step left a gap (a) or an
//!   overlap (b), the pair of closest (deepest) points lies on the line from the tip centre
//!   to its nearest point on the object surface, and the corrected contact is that point,
//!   the normal along that line (which at a mesh edge or vertex is not a face normal: the
//!   ball rolls over the edge). On a sphere object the query is exact rather than on its
//!   tessellation.
//! - Fingertips are hemispheres (5.2.1): a contact must stay on the half of the tip ball
//!   beyond the distal link ([`on_hemisphere`]); a transfer that rolls it past the rim is
//!   blocked there by that finger ([`Invalid::OffFingertip`]), which the finger gaits then
//!   regrasp.
//!
//! The walk along a transfer ([`crate::path::motion`]) calls [`roll`] at every sample when
//! the scene asks for rolling, tests every sample's stability (the grasp changes along a
//! rolling transfer, 5.2.2.2) and halves steps whose contact moves more than
//! [`ROLLING_CONTACT_STEP`] on either surface.

use crate::config::Configuration;
use crate::geometry::SurfacePoint;
use crate::kinematics::{Finger, MAX_DOF};
use crate::math::{Isometry3, Point3, Real, Vector3};
use crate::path::{Invalid, World};

/// Most a rolling contact point may move on either surface (object frame, fingertip frame)
/// between two planned samples (m); a step that moves it farther is halved. Half the
/// trajectory checker's bound (`dex verify`, 1 mm per waypoint), as the other resolutions.
pub const ROLLING_CONTACT_STEP: Real = 5e-4;

/// The hemisphere of a fingertip: contacts whose direction from the tip centre makes at
/// least this cosine with the tip's axis (0: the whole half ball beyond the distal link).
pub const HEMISPHERE_MIN_COS: Real = 0.0;

/// The axis of `finger`'s fingertip hemisphere in its last link's frame: from the distal
/// capsule's base toward the tip centre; `None` for a ball-shaped last link (every point of
/// the ball may touch).
#[must_use]
pub fn fingertip_axis(finger: &Finger) -> Option<Vector3> {
    let link = finger.links.last()?;
    let base = if (link.a - finger.tip).norm() >= (link.b - finger.tip).norm() { link.a } else { link.b };
    (finger.tip - base).try_normalize(1e-12)
}

/// Whether `point`, a point of `finger`'s fingertip ball in its last link's frame, lies on
/// the fingertip's hemisphere.
#[must_use]
pub fn on_hemisphere(finger: &Finger, point: &Point3) -> bool {
    let Some(axis) = fingertip_axis(finger) else { return true };
    let Some(d) = (point - finger.tip).try_normalize(1e-15) else { return false };
    d.dot(&axis) >= HEMISPHERE_MIN_COS
}

/// The fingertip contact point `c_d` of finger `f` (its last link's frame) for object-frame
/// contact `contact` at object pose `pose`, the finger's joints being `joints` (flat).
#[must_use]
pub fn fingertip_point(world: &World, f: usize, pose: &Isometry3, contact: &SurfacePoint, joints: &[Real]) -> Point3 {
    let finger = &world.hand.fingers[f];
    finger.tip_frame(world.finger_joints(joints, f)).inverse_transform_point(&(pose * contact.point))
}

/// The distance / penetration query of fig. 5.5 for a fingertip ball centred at `centre`
/// (object frame): the object surface point nearest the centre, with the normal from that
/// point toward the centre. On a sphere object the exact sphere; on a mesh the nearest point
/// of the mesh (inside a face the normal is the face's; on an edge or a vertex, the
/// direction to the centre). `None` when the centre is inside the object.
#[must_use]
pub fn closest_contact(world: &World, centre: &Point3) -> Option<SurfacePoint> {
    if let Some(radius) = world.exact_ball {
        let normal = centre.coords.try_normalize(1e-12)?;
        let point = Point3::from(normal * radius);
        let triangle = world.surface.project(&point).triangle;
        return Some(SurfacePoint { point, normal, triangle });
    }
    let on = world.surface.project(centre);
    let away = centre - on.point;
    if away.dot(&on.normal) <= 0.0 {
        return None;
    }
    let normal = away.try_normalize(1e-12).unwrap_or(on.normal);
    Some(SurfacePoint { normal, ..on })
}

/// One step of Algorithm 7 for holding finger `f`: the object moves from `from` to `to`;
/// `contact` is the finger's contact (object frame) at `from` and `joints` (flat) the
/// configuration there, updated in place to the finger's new joints. Returns the new
/// contact.
///
/// # Errors
/// [`Invalid::Unreachable`] when the finger cannot follow; [`Invalid::Discontinuous`] when
/// the fingertip centre ends up inside the object (a step far too long).
pub fn roll_finger(
    world: &World,
    f: usize,
    from: &Isometry3,
    to: &Isometry3,
    contact: &SurfacePoint,
    joints: &mut [Real],
) -> Result<SurfacePoint, Invalid> {
    let finger = &world.hand.fingers[f];
    let dof = finger.dof();
    let o = world.joint_offsets[f];
    // Line 2: the object's contact point, carried by the object.
    let carried = to * contact.point;
    // Line 3: the finger's contact point c_d(t) placed there (velocities equal: no slip).
    let tip_point = fingertip_point(world, f, from, contact, joints);
    let mut q = [0.0; MAX_DOF];
    q[..dof].copy_from_slice(&joints[o..o + dof]);
    if !finger.inverse_tool_point(&tip_point, &carried, &mut q[..dof]) {
        return Err(Invalid::Unreachable { finger: f });
    }
    // Line 4 (fig. 5.5): back to a single point contact, the nearest pair of points.
    let centre = to.inverse_transform_point(&(finger.tip_frame(&q[..dof]) * finger.tip));
    let rolled = closest_contact(world, &centre).ok_or(Invalid::Discontinuous)?;
    joints[o..o + dof].copy_from_slice(&q[..dof]);
    if !world.place_finger(to, f, &rolled, joints) {
        return Err(Invalid::Unreachable { finger: f });
    }
    Ok(rolled)
}

/// Algorithm 7 for every holding finger of `from`: the configuration with the object at
/// `to`, each contact rolled and each holding finger placed (free fingers unchanged).
///
/// # Errors
/// As [`roll_finger`], for the first finger that fails.
pub fn roll(world: &World, from: &Configuration, to: &Isometry3) -> Result<Configuration, Invalid> {
    let mut next = from.clone();
    next.object_pose = *to;
    for f in 0..world.finger_count() {
        if let Some(c) = &from.contacts[f] {
            next.contacts[f] = Some(roll_finger(world, f, &from.object_pose, to, c, &mut next.joints)?);
        }
    }
    Ok(next)
}

/// How far the contacts move between two configurations with the same holding fingers:
/// the largest displacement of a contact point on the object (object frame) or on its
/// fingertip (last link's frame).
#[must_use]
pub fn contact_step(world: &World, a: &Configuration, b: &Configuration) -> Real {
    let mut most: Real = 0.0;
    for f in 0..world.finger_count() {
        if let (Some(ca), Some(cb)) = (&a.contacts[f], &b.contacts[f]) {
            let on_object = (ca.point - cb.point).norm();
            let on_tip = (fingertip_point(world, f, &a.object_pose, ca, &a.joints)
                - fingertip_point(world, f, &b.object_pose, cb, &b.joints))
            .norm();
            most = most.max(on_object).max(on_tip);
        }
    }
    most
}

/// Slip of finger `f`'s contact from `a` to `b` (m): the distance, at `b` and along the
/// contact's tangent plane there, between the object's material point that was the contact
/// at `a` and the fingertip's material point that was the contact at `a` (along the normal
/// the bodies are held touching). Rolling without slipping (eq. 5.7) makes it vanish to
/// first order in the step; a contact fixed on the object with the fingertip turning
/// under it (the model without rolling) slips by the tip radius times the turn.
#[must_use]
pub fn slip(world: &World, f: usize, a: &Configuration, b: &Configuration) -> Option<Real> {
    let ca = a.contacts[f].as_ref()?;
    let n = b.object_pose.rotation * b.contacts[f].as_ref()?.normal;
    let tip_point = fingertip_point(world, f, &a.object_pose, ca, &a.joints);
    let finger = &world.hand.fingers[f];
    let on_tip = finger.tip_frame(world.finger_joints(&b.joints, f)) * tip_point;
    let apart = b.object_pose * ca.point - on_tip;
    Some((apart - n * apart.dot(&n)).norm())
}

/// Landing contacts tried, best first, when a finger gait re-lands a finger against the
/// rolling ([`landings_against_rolling`]) before the GS_n path's own contacts.
pub const AGAINST_ROLLING_TRIES: usize = 4;
/// How far from each of the gait's targets (along the object surface, m) the candidate
/// landings lie, in [`LANDING_DIRECTIONS`] directions.
pub const LANDING_SHIFTS: [Real; 2] = [3e-3, 6e-3];
/// Directions around each target in which candidates are placed.
pub const LANDING_DIRECTIONS: usize = 8;
/// Samples back from a transfer's end over which the rolling direction is measured.
const ROLLING_DIRECTION_SAMPLES: usize = 20;

/// The direction (unit, in the last link's frame) in which finger `f`'s contact was rolling
/// across its fingertip at the end of `transfer` (its samples); `None` when the contact
/// barely moved on the fingertip or the finger was not holding.
#[must_use]
pub fn rolling_direction(world: &World, f: usize, transfer: &[Configuration]) -> Option<Vector3> {
    let end = transfer.last()?;
    let before = &transfer[transfer.len().saturating_sub(ROLLING_DIRECTION_SAMPLES + 1)];
    let (cb, ce) = (before.contacts[f].as_ref()?, end.contacts[f].as_ref()?);
    let moved = fingertip_point(world, f, &end.object_pose, ce, &end.joints)
        - fingertip_point(world, f, &before.object_pose, cb, &before.joints);
    (moved.norm() > 1e-6).then(|| moved.normalize())
}

/// Where to re-land finger `f` of `station` so that its contact lands on the fingertip as
/// far as possible against `direction`, the way it was rolling (thesis 5.3: "chaque
/// repositionnement de doigt doit donc se faire de sorte que la nouvelle position du contact
/// soit le plus loin possible dans la direction opposée à celle du mouvement dû au
/// roulement"), so that the transfers that follow roll it across the whole hemisphere
/// before it reaches the rim. Candidates: each of `targets` and the surface points around
/// it ([`LANDING_SHIFTS`]); kept when the finger reaches them with the contact on its
/// hemisphere; best first (deterministic order for equal scores).
#[must_use]
pub fn landings_against_rolling(
    world: &World,
    station: &Configuration,
    f: usize,
    direction: &Vector3,
    targets: &[SurfacePoint],
) -> Vec<SurfacePoint> {
    let finger = &world.hand.fingers[f];
    let mut scored: Vec<(Real, SurfacePoint)> = Vec::new();
    for t in targets {
        let (t1, t2) = crate::math::orthonormal_basis(&t.normal);
        let mut candidates = vec![*t];
        for &shift in &LANDING_SHIFTS {
            for k in 0..LANDING_DIRECTIONS {
                let a = std::f64::consts::TAU * k as Real / LANDING_DIRECTIONS as Real;
                candidates.push(world.surface.project(&(t.point + (t1 * a.cos() + t2 * a.sin()) * shift)));
            }
        }
        for c in candidates {
            let mut joints = station.joints.clone();
            if !world.place_finger(&station.object_pose, f, &c, &mut joints) {
                continue;
            }
            let on_tip = fingertip_point(world, f, &station.object_pose, &c, &joints);
            if !on_hemisphere(finger, &on_tip) {
                continue;
            }
            let upstream = -((on_tip - finger.tip) / finger.tip_radius).dot(direction);
            scored.push((upstream, c));
        }
    }
    scored.sort_by(|x, y| y.0.total_cmp(&x.0));
    scored.into_iter().map(|(_, c)| c).collect()
}

/// Eq. 5.14 in closed form for a ball of radius `r_d` rolling on a sphere of radius `r_o`:
/// the velocity of the contact point on the object (object frame), which the contact on
/// the ball matches (eq. 5.11), for relative angular velocity `omega` of the ball with
/// respect to the object (object frame) and unit outward normal `u` of the object at the
/// contact: `r_o r_d / (r_o + r_d) * (omega x u)`. A spin about the normal moves neither
/// point. In the plane this is eq. 5.22.
#[must_use]
pub fn sphere_on_sphere_rate(r_o: Real, r_d: Real, omega: &Vector3, u: &Vector3) -> Vector3 {
    omega.cross(u) * (r_o * r_d / (r_o + r_d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::manipulation::GraspGenerator;
    use crate::math::{rotation_from_rpy, UnitQuaternion};
    use crate::path::{PathKind, Resolution, Scratch};
    use crate::scene::Scene;
    use rand::SeedableRng;

    fn world(scene: &str) -> (Scene, World) {
        let scene =
            Scene::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes").join(scene)).unwrap();
        let world = World::new(&scene);
        (scene, world)
    }

    fn grasp(scene: &Scene, world: &World, seed: u64) -> Configuration {
        let mut scratch = Scratch::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut g = GraspGenerator::new(world);
        (0..20_000).find_map(|_| g.attempt_at(&scene.start.object_pose, &mut rng, &mut scratch)).unwrap()
    }

    /// The object turned by `angle` about `axis` through its centre, from `start`.
    fn turned(start: &Isometry3, axis: Vector3, angle: Real) -> Isometry3 {
        let r = UnitQuaternion::from_scaled_axis(axis.normalize() * angle);
        Isometry3::from_parts(start.translation, r * start.rotation)
    }

    /// The relative rotation of finger `f`'s last link with respect to the object, as a
    /// rotation vector in the object frame, from `a` to `b`.
    fn relative_turn(world: &World, f: usize, a: &Configuration, b: &Configuration) -> Vector3 {
        let finger = &world.hand.fingers[f];
        let rel = |c: &Configuration| {
            c.object_pose.rotation.inverse() * finger.tip_frame(world.finger_joints(&c.joints, f)).rotation
        };
        (rel(b) * rel(a).inverse()).scaled_axis()
    }

    #[test]
    fn a_fingertip_rolling_on_the_sphere_moves_its_contact_as_the_closed_form_says_on_both_surfaces_without_slip() {
        let (scene, world) = world("sphere_rolling.toml");
        assert!(world.rolling && world.exact_ball.is_some());
        let r_o = world.exact_ball.unwrap();
        let mut checked = 0;
        for seed in 0..4 {
            // The generated grasp's contacts lie on the sphere's tessellation: a first step
            // without motion settles them onto the exact sphere, where the closed form holds.
            let q0 = grasp(&scene, &world, seed);
            let mut q = roll(&world, &q0, &q0.object_pose).unwrap();
            let start = q.object_pose;
            let mut travelled = vec![0.0; world.finger_count()];
            for k in 1..=60 {
                let to = turned(&start, Vector3::new(1.0, 0.3, 0.0), 0.004 * k as Real);
                let Ok(next) = roll(&world, &q, &to) else { break };
                for (f, travelled) in travelled.iter_mut().enumerate() {
                    let (ca, cb) = (q.contacts[f].unwrap(), next.contacts[f].unwrap());
                    let r_d = world.hand.fingers[f].tip_radius;
                    // Touching: the tip centre at the contact plus the radius along the normal.
                    let centre = world.hand.fingers[f].tip_centre(world.finger_joints(&next.joints, f));
                    assert!((next.object_pose * (cb.point + cb.normal * r_d) - centre).norm() < 1e-8);
                    assert!((cb.point.coords.norm() - r_o).abs() < 1e-12);
                    // Eq. 5.14 for two spheres, at the step's midpoint normal.
                    let omega = relative_turn(&world, f, &q, &next);
                    let u = (ca.normal + cb.normal).normalize();
                    let predicted = sphere_on_sphere_rate(r_o, r_d, &omega, &u);
                    let moved = cb.point - ca.point;
                    assert!(
                        (moved - predicted).norm() <= 0.02 * predicted.norm() + 1e-8,
                        "finger {f} step {k}: moved {moved:?}, eq. 5.14 gives {predicted:?}"
                    );
                    // Eq. 5.11: the same speed on the fingertip, and no slip (eq. 5.7).
                    let on_tip = fingertip_point(&world, f, &to, &cb, &next.joints)
                        - fingertip_point(&world, f, &q.object_pose, &ca, &q.joints);
                    assert!(
                        (on_tip.norm() - moved.norm()).abs() <= 0.02 * moved.norm() + 1e-8,
                        "finger {f} step {k}: {} on the tip, {} on the object",
                        on_tip.norm(),
                        moved.norm()
                    );
                    let s = slip(&world, f, &q, &next).unwrap();
                    assert!(s < 1e-6 + 0.01 * moved.norm(), "finger {f} step {k} slips {s}");
                    *travelled += moved.norm();
                }
                q = next;
                checked += 1;
            }
            // The contacts did roll: a fixed contact would fail the comparisons trivially.
            assert!(travelled.iter().all(|&t| t > 1e-4), "seed {seed}: contacts travelled {travelled:?}");
        }
        assert!(checked > 100, "{checked} steps rolled");
    }

    #[test]
    fn a_contact_kept_fixed_on_the_object_would_slip_under_the_turning_fingertip() {
        // The model without rolling: the same object motion, the fingers placed on the same
        // object points. The fingertips turn under the contacts: slip of the order of the
        // tip radius times the turn, which the rolling step removes.
        let (scene, world) = world("sphere_rolling.toml");
        let q = grasp(&scene, &world, 1);
        let to = turned(&q.object_pose, Vector3::new(1.0, 0.3, 0.0), 0.01);
        let mut fixed = q.clone();
        fixed.object_pose = to;
        world.place_holding_fingers(&mut fixed).unwrap();
        let rolled = roll(&world, &q, &to).unwrap();
        let worst = |b: &Configuration| (0..4).map(|f| slip(&world, f, &q, b).unwrap()).fold(0.0, Real::max);
        assert!(worst(&fixed) > 20.0 * worst(&rolled).max(1e-7), "fixed {} rolled {}", worst(&fixed), worst(&rolled));
    }

    #[test]
    fn algorithm_7_on_the_box_keeps_every_tip_touching_its_face_without_penetration() {
        let (scene, world) = world("box_rolling.toml");
        assert!(world.rolling && world.exact_ball.is_none());
        let mut scratch = Scratch::default();
        let half = 0.025;
        let mut steps = 0;
        for seed in 0..3 {
            let mut q = grasp(&scene, &world, seed);
            let start = q.object_pose;
            for k in 1..=40 {
                let to = turned(&start, Vector3::new(0.2, 1.0, 0.0), 0.005 * k as Real);
                let Ok(next) = roll(&world, &q, &to) else { break };
                for f in 0..world.finger_count() {
                    let c = next.contacts[f].unwrap();
                    let finger = &world.hand.fingers[f];
                    // On the box's surface, the tip ball touching it and not penetrating:
                    // the box in the object frame against the tip centre.
                    let p = c.point.coords;
                    assert!((p.abs().max() - half).abs() < 1e-9 && p.abs().iter().all(|&x| x <= half + 1e-9), "{p:?}");
                    let centre = next
                        .object_pose
                        .inverse_transform_point(&finger.tip_centre(world.finger_joints(&next.joints, f)));
                    let outside = (centre.coords.abs() - Vector3::repeat(half)).map(|x| x.max(0.0)).norm();
                    assert!(
                        (outside - finger.tip_radius).abs() < 1e-9,
                        "finger {f}: tip centre {outside} from the box"
                    );
                }
                // The planner's own validity (collision with its margins, the hemisphere).
                if world.check(&next, &mut scratch).is_err() {
                    break;
                }
                steps += 1;
                q = next;
            }
        }
        assert!(steps > 30, "{steps} valid steps");
    }

    /// The rolling transfer from `a` toward its pose turned by `roll` about the world x axis:
    /// its samples up to any block, and the fraction walked.
    fn turned_transfer(world: &World, a: &Configuration, roll: Real) -> (Vec<Configuration>, Real) {
        let mut b = a.clone();
        b.object_pose = Isometry3::from_parts(
            a.object_pose.translation,
            rotation_from_rpy([roll, 0.0, 0.0]) * a.object_pose.rotation,
        );
        crate::path::motion::sample_until_blocked(
            world,
            &mut Scratch::default(),
            a,
            &b,
            PathKind::Transfer,
            &Resolution::default(),
        )
    }

    #[test]
    fn re_landing_against_the_rolling_puts_the_contact_upstream_on_the_fingertip() {
        let (scene, world) = world("sphere_rolling.toml");
        let a = grasp(&scene, &world, 2);
        let (samples, _) = turned_transfer(&world, &a, 0.3);
        let end = samples.last().unwrap();
        let finger = &world.hand.fingers[0];
        let direction = rolling_direction(&world, 0, &samples).expect("the contact rolled on the fingertip");
        let upstream = |c: &SurfacePoint| {
            let mut joints = end.joints.clone();
            assert!(world.place_finger(&end.object_pose, 0, c, &mut joints));
            let on_tip = fingertip_point(&world, 0, &end.object_pose, c, &joints);
            assert!(on_hemisphere(finger, &on_tip));
            -((on_tip - finger.tip) / finger.tip_radius).dot(&direction)
        };
        let target = end.contacts[0].unwrap();
        let landings = landings_against_rolling(&world, end, 0, &direction, &[target]);
        assert!(landings.len() > 3, "{} candidates", landings.len());
        let scores: Vec<Real> = landings.iter().map(upstream).collect();
        assert!(scores.windows(2).all(|w| w[0] >= w[1]), "{scores:?}");
        // The contact as it is lies where it rolled to, downstream: the best candidate lies
        // upstream of it.
        assert!(
            scores[0] > upstream(&target) + 0.1,
            "best {} against the current contact's {}",
            scores[0],
            upstream(&target)
        );
    }

    #[test]
    fn the_hemisphere_is_the_half_ball_beyond_the_distal_link() {
        let (_, world) = world("sphere_rolling.toml");
        let finger = &world.hand.fingers[0];
        let axis = fingertip_axis(finger).unwrap();
        let r = finger.tip_radius;
        assert!(on_hemisphere(finger, &(finger.tip + axis * r)));
        let side =
            axis.cross(&Vector3::z()).try_normalize(1e-9).unwrap_or_else(|| axis.cross(&Vector3::x()).normalize());
        assert!(on_hemisphere(finger, &(finger.tip + (side + axis * 0.01) * r)));
        assert!(!on_hemisphere(finger, &(finger.tip + (side - axis * 0.01) * r)));
        assert!(!on_hemisphere(finger, &(finger.tip - axis * r)));
    }

    #[test]
    fn a_rolling_transfer_walks_by_algorithm_7_and_every_sample_is_valid_and_continuous() {
        let (scene, world) = world("sphere_rolling.toml");
        let a = grasp(&scene, &world, 2);
        let (samples, fraction) = turned_transfer(&world, &a, 0.15);
        let mut scratch = Scratch::default();
        assert!(samples.len() > 5 && fraction > 0.0, "{} samples, fraction {fraction}", samples.len());
        let moved = (samples.last().unwrap().contacts[0].unwrap().point - a.contacts[0].unwrap().point).norm();
        assert!(moved > 1e-5, "the contact should roll, moved {moved}");
        for (k, w) in samples.windows(2).enumerate() {
            assert!(contact_step(&world, &w[0], &w[1]) <= ROLLING_CONTACT_STEP + 1e-12);
            for f in 0..4 {
                // The first step also moves the contacts from the tessellation onto the
                // exact sphere.
                let s = slip(&world, f, &w[0], &w[1]).unwrap();
                assert!(s < if k == 0 { 1e-5 } else { 1e-6 }, "step {k} finger {f} slips {s}");
            }
        }
        for c in &samples {
            assert!(world.check(c, &mut scratch).is_ok());
        }
    }
}
