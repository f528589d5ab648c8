//! The rolling-contact model (thesis chapter 5) on grasps the planner samples: eq. 5.14's
//! closed form on the sphere, no slip, tips touching the box's faces, the hemisphere, a
//! rolling transfer's samples, and re-landing against the rolling (5.3).

use dexcore::config::Configuration;
use dexcore::contact::rolling::{fingertip_axis, on_hemisphere, sphere_on_sphere_rate, ROLLING_CONTACT_STEP};
use dexcore::geometry::SurfacePoint;
use dexcore::manipulation::local::landing::{landings_against_rolling, rolling_direction};
use dexcore::manipulation::{GraspGenerator, PlanningWorld};
use dexcore::math::{rotation_from_rpy, Isometry3, Real, UnitQuaternion, Vector3};
use dexcore::path::{sample_until_blocked, PathKind, Resolution, Scratch};
use dexcore::Scene;
use rand::SeedableRng;

fn world(scene: &str) -> (Scene, PlanningWorld) {
    let scene = Scene::load(&crate::common::root().join("scenes").join(scene)).unwrap();
    let world = PlanningWorld::new(&scene);
    (scene, world)
}

fn grasp(scene: &Scene, world: &PlanningWorld, seed: u64) -> Configuration {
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
fn relative_turn(world: &PlanningWorld, f: usize, a: &Configuration, b: &Configuration) -> Vector3 {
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
        let mut q = world.roll(&q0, &q0.object_pose).unwrap();
        let start = q.object_pose;
        let mut travelled = vec![0.0; world.finger_count()];
        for k in 1..=60 {
            let to = turned(&start, Vector3::new(1.0, 0.3, 0.0), 0.004 * k as Real);
            let Ok(next) = world.roll(&q, &to) else { break };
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
                let on_tip = world.fingertip_point(f, &to, &cb, &next.joints)
                    - world.fingertip_point(f, &q.object_pose, &ca, &q.joints);
                assert!(
                    (on_tip.norm() - moved.norm()).abs() <= 0.02 * moved.norm() + 1e-8,
                    "finger {f} step {k}: {} on the tip, {} on the object",
                    on_tip.norm(),
                    moved.norm()
                );
                let s = world.slip(f, &q, &next).unwrap();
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
    let rolled = world.roll(&q, &to).unwrap();
    let worst = |b: &Configuration| (0..4).map(|f| world.slip(f, &q, b).unwrap()).fold(0.0, Real::max);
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
            let Ok(next) = world.roll(&q, &to) else { break };
            for f in 0..world.finger_count() {
                let c = next.contacts[f].unwrap();
                let finger = &world.hand.fingers[f];
                // On the box's surface, the tip ball touching it and not penetrating:
                // the box in the object frame against the tip centre.
                let p = c.point.coords;
                assert!((p.abs().max() - half).abs() < 1e-9 && p.abs().iter().all(|&x| x <= half + 1e-9), "{p:?}");
                let centre =
                    next.object_pose.inverse_transform_point(&finger.tip_centre(world.finger_joints(&next.joints, f)));
                let outside = (centre.coords.abs() - Vector3::repeat(half)).map(|x| x.max(0.0)).norm();
                assert!((outside - finger.tip_radius).abs() < 1e-9, "finger {f}: tip centre {outside} from the box");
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
fn turned_transfer(world: &PlanningWorld, a: &Configuration, roll: Real) -> (Vec<Configuration>, Real) {
    let mut b = a.clone();
    b.object_pose =
        Isometry3::from_parts(a.object_pose.translation, rotation_from_rpy([roll, 0.0, 0.0]) * a.object_pose.rotation);
    sample_until_blocked(world, &mut Scratch::default(), a, &b, PathKind::Transfer, &Resolution::default())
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
        let on_tip = world.fingertip_point(0, &end.object_pose, c, &joints);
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
    let side = axis.cross(&Vector3::z()).try_normalize(1e-9).unwrap_or_else(|| axis.cross(&Vector3::x()).normalize());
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
        assert!(world.contact_step(&w[0], &w[1]) <= ROLLING_CONTACT_STEP + 1e-12);
        for f in 0..4 {
            // The first step also moves the contacts from the tessellation onto the
            // exact sphere.
            let s = world.slip(f, &w[0], &w[1]).unwrap();
            assert!(s < if k == 0 { 1e-5 } else { 1e-6 }, "step {k} finger {f} slips {s}");
        }
    }
    for c in &samples {
        assert!(world.check(c, &mut scratch).is_ok());
    }
}
