//! Paths and their validity (thesis 2.2.2, 3.1) on grasps the planner samples: GS_n paths
//! stay on the surface, transfers keep their grasp and test it once, a blocked path returns
//! its last valid sample.

use dexcore::config::Configuration;
use dexcore::manipulation::{GraspGenerator, PlanningWorld};
use dexcore::math::Real;
use dexcore::path::{
    check_motion, sample_motion, sample_until_blocked, Invalid, Motion, PathKind, Resolution, Scratch,
};
use dexcore::Scene;
use rand::SeedableRng;

fn world() -> (Scene, PlanningWorld) {
    let scene = Scene::load(&crate::common::root().join("scenes/sphere.toml")).unwrap();
    let world = PlanningWorld::new(&scene);
    (scene, world)
}

fn two_grasps(scene: &Scene, world: &PlanningWorld, scratch: &mut Scratch) -> (Configuration, Configuration) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
    let mut g = GraspGenerator::new(world);
    let mut next = || (0..20_000).find_map(|_| g.attempt_at(&scene.start.object_pose, &mut rng, scratch)).unwrap();
    (next(), next())
}

#[test]
fn gsn_samples_stay_on_the_surface_and_are_valid() {
    let (scene, world) = world();
    let mut scratch = Scratch::default();
    let (a, b) = two_grasps(&scene, &world, &mut scratch);
    let (samples, fraction) = sample_until_blocked(&world, &mut scratch, &a, &b, PathKind::Gsn, &Resolution::default());
    assert_eq!(samples.first(), Some(&a));
    match check_motion(&world, &mut scratch, &a, &b, PathKind::Gsn, &Resolution::default()) {
        Motion::Valid => assert_eq!(fraction, 1.0),
        Motion::Blocked { fraction: f, ref last_valid, .. } => {
            assert!(f < 1.0 && f == fraction);
            assert_eq!(Some(last_valid), samples.last());
        }
    }
    let checked = samples.len();
    assert!(checked > 10, "the path should get somewhere before any block ({checked} samples)");
    for c in &samples[..checked] {
        for p in c.contacts.iter().flatten() {
            assert!(world.surface.distance_to_surface(&p.point) < 1e-9);
        }
        let mut copy = c.clone();
        assert!(world.place_and_check(&mut copy, &mut scratch).is_ok());
    }
    for w in samples.windows(2) {
        let dq = w[0].joints.iter().zip(&w[1].joints).map(|(x, y)| (x - y).abs()).fold(0.0, Real::max);
        assert!(dq <= 0.02 + 1e-12, "joint step {dq}");
    }
}

#[test]
fn a_transfer_tests_its_grasp_once_and_an_unstable_one_goes_nowhere() {
    let (scene, world) = world();
    let mut scratch = Scratch::default();
    let (a, _) = two_grasps(&scene, &world, &mut scratch);
    let mut up = a.clone();
    up.object_pose.translation.vector.z += 0.005;
    // Two fingers of four cannot hold the sphere: blocked before the first sample.
    let mut weak = a.clone();
    weak.contacts[2] = None;
    weak.contacts[3] = None;
    let mut weak_up = weak.clone();
    weak_up.object_pose = up.object_pose;
    assert!(!world.is_stable(&weak, &mut scratch));
    match check_motion(&world, &mut scratch, &weak, &weak_up, PathKind::Transfer, &Resolution::default()) {
        Motion::Blocked { fraction, reason, .. } => assert!(fraction == 0.0 && reason == Some(Invalid::Unstable)),
        Motion::Valid => panic!("an unstable grasp cannot be transferred"),
    }
    // The stable grasp: every sample passes the full per-sample check too.
    let samples = sample_motion(&world, &mut scratch, &a, &up, PathKind::Transfer, &Resolution::default())
        .expect("a short lift is valid");
    for c in &samples {
        assert!(world.check(c, &mut scratch).is_ok());
    }
}

#[test]
fn a_transfer_keeps_the_grasp_and_a_blocked_path_returns_its_last_valid_sample() {
    let (scene, world) = world();
    let mut scratch = Scratch::default();
    let (a, _) = two_grasps(&scene, &world, &mut scratch);
    // Down through the palm: blocked on the way, the last valid sample is above it.
    let mut down = a.clone();
    down.object_pose.translation.vector.z -= 0.2;
    match check_motion(&world, &mut scratch, &a, &down, PathKind::Transfer, &Resolution::default()) {
        Motion::Valid => panic!("a transfer through the palm cannot be valid"),
        Motion::Blocked { last_valid, fraction, reason } => {
            assert!(reason.is_some() && fraction < 1.0);
            assert_eq!(last_valid.contacts, a.contacts);
            assert!(last_valid.object_pose.translation.vector.z <= a.object_pose.translation.vector.z);
            let mut copy = last_valid.clone();
            assert!(world.place_and_check(&mut copy, &mut scratch).is_ok());
        }
    }
}
