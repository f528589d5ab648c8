//! The general method of thesis 3.4 (Algorithm 6) on a hand of five fingers whose grasps
//! take four: solutions over seeds, each checked by the verifier; solutions whose finger set
//! changes along the path; the choice of a connection through one finger more for a grasp
//! near instability; the selection of the method from the scene; beta, overridden per solve
//! and per bench, and refused for a scene planned by another method.

use std::sync::atomic::Ordering;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use dexcore::bench::{run_scene, BenchError, BenchSettings, Summary};
use dexcore::config::Configuration;
use dexcore::manipulation::general::check_beta_applies;
use dexcore::manipulation::general::connect::{connect, grasp_epsilon, route_for, NEAR_INSTABILITY_EPSILON};
use dexcore::manipulation::general::sets::{finger_sets, resting_postures, FingerSet};
use dexcore::manipulation::local::local_planner::{LocalPlanner, Route};
use dexcore::manipulation::{solve_in, GraspGenerator, Method, PlanningWorld, SegmentKind, SolveOptions};
use dexcore::path::{Check, Resolution, Scratch, Stability};
use dexcore::scene::LiftRule;
use dexcore::trajectory::{export, verify, ExportOptions};
use dexcore::Scene;

use crate::common::{dex, root, stderr, stdout};

/// Seeds solved (about a second each in release).
const SEEDS: u64 = 8;

fn ring5() -> Scene {
    Scene::load(&root().join("tests/fixtures/ring5_sphere.toml")).expect("fixture scene")
}

/// The four-finger sets a solution holds the object with, in the order it uses them.
fn sets_along(solution: &dexcore::manipulation::Solution) -> Vec<Vec<bool>> {
    let mut sets: Vec<Vec<bool>> = solution
        .segments
        .iter()
        .flat_map(|s| s.configurations.iter().map(Configuration::holding))
        .filter(|h| h.iter().filter(|x| **x).count() == 4)
        .collect();
    sets.dedup();
    sets
}

#[test]
fn five_fingers_holding_by_four_solve_over_seeds_every_trajectory_verifies_and_the_finger_set_changes() {
    let scene = ring5();
    assert_eq!(scene.planner.method(scene.hand.finger_count()), Method::General);
    let world = PlanningWorld::new(&scene);
    let (mut solved, mut changing) = (0, 0);
    let mut failures = Vec::new();
    for seed in 0..SEEDS {
        let options = SolveOptions { seed: Some(seed), time_limit: Some(30.0), ..SolveOptions::default() };
        let solution = solve_in(&world, &scene, &options);
        if !solution.solved() {
            continue;
        }
        solved += 1;
        // Every waypoint is held by four fingers, or by three or five during a change.
        let counts = solution.segments.iter().flat_map(|s| s.configurations.iter().map(Configuration::holding_count));
        assert!(counts.into_iter().all(|c| (3..=5).contains(&c)), "seed {seed}");
        let sets = sets_along(&solution);
        if sets.len() > 1 {
            changing += 1;
            // A change of set is a lift-off or a landing: some regrasp starts or ends free.
            let lifts_or_lands = solution.segments.iter().any(|s| match s.kind {
                SegmentKind::Regrasp { finger } => {
                    let (a, b) = (&s.configurations[0], s.configurations.last().expect("segment"));
                    a.contacts[finger].is_some() != b.contacts[finger].is_some()
                }
                SegmentKind::Transfer => false,
            });
            assert!(lifts_or_lands, "seed {seed}: the set changes without a lift-off or landing");
        }
        let file = export(&scene, &world, &solution, seed, ExportOptions { reproducible: true }).expect("export");
        let violations = verify(&file);
        if let Some(v) = violations.first() {
            failures.push(format!("seed {seed}: {} violations, first {v}", violations.len()));
        }
    }
    assert!(failures.is_empty(), "trajectories that fail verification:\n{}", failures.join("\n"));
    assert_eq!(solved, SEEDS, "{solved} of {SEEDS} seeds solved");
    assert!(changing >= SEEDS / 2, "only {changing} of {SEEDS} solutions change their finger set");
}

#[test]
fn a_grasp_near_instability_is_connected_through_one_finger_more() {
    let scene = ring5();
    let mut hand_scene = scene.clone();
    hand_scene.planner.lift_rule = LiftRule::SomeFinger;
    let hand = PlanningWorld::new(&hand_scene);
    let rest = resting_postures(&hand, &scene);
    // The set of fingers 0-3, finger 4 resting.
    let set = FingerSet::new(&scene, &hand, finger_sets(5, 4).remove(0), &rest);
    assert_eq!(set.fingers, vec![0, 1, 2, 3]);
    let mut generator = GraspGenerator::new(&set.world);
    let (mut scratch, mut rng) = (Scratch::default(), ChaCha8Rng::seed_from_u64(3));
    let pose = scene.start.object_pose;
    let grasps: Vec<Configuration> = (0..20_000)
        .filter_map(|_| generator.attempt_at(&pose, &mut rng, &mut scratch))
        .map(|c| set.to_hand(&c))
        .take(40)
        .collect();
    let weak = grasps.iter().find(|c| grasp_epsilon(&hand, &mut scratch, c) < NEAR_INSTABILITY_EPSILON);
    let strong: Vec<&Configuration> =
        grasps.iter().filter(|c| grasp_epsilon(&hand, &mut scratch, c) >= NEAR_INSTABILITY_EPSILON).collect();
    let weak = weak.expect("a grasp near instability among 40");
    assert!(strong.len() >= 2, "strong grasps among 40");
    assert_eq!(route_for(&hand, &mut scratch, strong[0], strong[1]), Route::FewerFingers);
    assert_eq!(route_for(&hand, &mut scratch, weak, strong[0]), Route::MoreFingers);
    assert_eq!(route_for(&hand, &mut scratch, strong[0], weak), Route::MoreFingers);

    // Through one finger more between two grasps of the same set: the resting finger lands
    // first and lifts off last, and every configuration on the way is valid for the hand.
    let local = LocalPlanner::new(&hand, Resolution::default(), None);
    let joined =
        strong.iter().find_map(|b| connect(&local, &mut scratch, weak, b, Route::MoreFingers, Some(4), &mut rng));
    let segments = joined.expect("a connection from the weak grasp through five fingers");
    let first = segments.iter().find(|s| matches!(s.kind, SegmentKind::Regrasp { .. })).expect("a regrasp");
    let last = segments.iter().rev().find(|s| matches!(s.kind, SegmentKind::Regrasp { .. })).expect("a regrasp");
    assert_eq!(first.kind, SegmentKind::Regrasp { finger: 4 });
    assert!(first.configurations[0].contacts[4].is_none());
    assert!(first.configurations.last().expect("waypoints").contacts[4].is_some());
    assert_eq!(last.kind, SegmentKind::Regrasp { finger: 4 });
    assert!(last.configurations.last().expect("waypoints").contacts[4].is_none());
    for c in segments.iter().flat_map(|s| &s.configurations) {
        let check = Check::at_free_pose(Stability::HeldGrasp);
        assert!(hand.check_as(c, &mut scratch, check).is_ok(), "an invalid configuration on the way");
    }
}

#[test]
fn the_method_follows_the_grasp_size_unless_the_scene_names_it_and_bad_sizes_are_named() {
    let text = std::fs::read_to_string(root().join("tests/fixtures/ring5_sphere.toml")).expect("fixture");
    let file = root().join("tests/fixtures/ring5_variant.toml");
    let load = |t: &str| Scene::from_toml(t, &file);
    let all = load(&text.replace("grasp_fingers = 4\n", "")).expect("scene");
    assert_eq!(all.planner.method(5), Method::Gsn);
    let named = load(&text.replace("grasp_fingers = 4\n", "grasp_fingers = 4\nmethod = \"gsn\"\n")).expect("scene");
    assert_eq!(named.planner.method(5), Method::Gsn);
    let e = load(&text.replace("grasp_fingers = 4", "grasp_fingers = 6")).expect_err("six of five").to_string();
    assert!(e.contains("planner.grasp_fingers") && e.contains("6 fingers per grasp"), "{e}");
    let e = load(&text.replace("grasp_fingers = 4", "grasp_fingers = 4\nbeta = 1.5")).expect_err("beta").to_string();
    assert!(e.contains("planner.beta"), "{e}");
    let e = load(&text.replace("grasp_fingers = 4", "grasp_fingers = 4\nlift_rule = \"any\""))
        .expect_err("rule")
        .to_string();
    assert!(e.contains("planner.lift_rule") && e.contains("unknown lift rule `any`"), "{e}");
}

#[test]
fn a_beta_override_is_the_solves_beta_changes_its_run_and_is_recorded_by_the_bench() {
    let scene = ring5();
    assert_eq!(scene.planner.beta, 0.8, "the fixture keeps the default beta");
    let world = PlanningWorld::new(&scene);
    let run = |beta: Option<f64>| {
        let options = SolveOptions { seed: Some(0), time_limit: Some(30.0), beta, ..SolveOptions::default() };
        let s = solve_in(&world, &scene, &options);
        assert!(s.solved(), "beta {beta:?}: {:?}", s.status);
        let g = s.stats.general.clone().expect("general statistics");
        (g.beta, s.stats.nodes_generated, g.connections, g.attempts_more_fingers + g.attempts_fewer_fingers)
    };
    let (own, low) = (run(None), run(Some(0.2)));
    assert_eq!((own.0, low.0), (0.8, 0.2));
    // Fewer growth moves, more joining moves: another run from the same seed.
    assert_ne!((own.1, own.2, own.3), (low.1, low.2, low.3), "beta 0.2 ran as beta 0.8");

    let settings = BenchSettings {
        runs: 1,
        seed_base: 0,
        time_limit: 30.0,
        alpha: None,
        beta: Some(0.2),
        method: Method::General,
        threads: 1,
        solve_threads: 1,
        keep_regrasps: false,
        optimize: None,
    };
    let records = run_scene(&scene, &world, &settings, &|| {}, None).expect("bench");
    assert_eq!((records[0].beta, records[0].alpha, records[0].nodes), (Some(0.2), None, low.1));
    assert_eq!(Summary::of(&records).beta, Some(0.2));
}

#[test]
fn a_beta_for_a_scene_planned_by_another_method_is_refused_naming_the_scene_and_method() {
    let sphere = Scene::load(&root().join("scenes/sphere.toml")).expect("sphere");
    let reason =
        "applies only to the general method (thesis 3.4, Algorithm 6); scene sphere is planned by the gsn method";
    assert_eq!(check_beta_applies(&sphere, Method::Gsn), Err(reason.to_string()));
    assert_eq!(check_beta_applies(&ring5(), Method::General), Ok(()));

    // The bench refuses before any run.
    let world = PlanningWorld::new(&sphere);
    let settings = BenchSettings {
        runs: 1,
        seed_base: 0,
        time_limit: 1.0,
        alpha: None,
        beta: Some(0.5),
        method: Method::Gsn,
        threads: 1,
        solve_threads: 1,
        keep_regrasps: false,
        optimize: None,
    };
    let ran = std::sync::atomic::AtomicUsize::new(0);
    let e = run_scene(&sphere, &world, &settings, &|| _ = ran.fetch_add(1, Ordering::Relaxed), None).unwrap_err();
    assert_eq!(e, BenchError::BetaNotApplicable { reason: reason.to_string() });
    assert_eq!(e.to_string(), format!("beta {reason}"));
    assert_eq!(ran.load(Ordering::Relaxed), 0);

    // `dex bench` and `dex solve`, with the scene's method or the one asked for; nothing runs.
    let fixture = root().join("tests/fixtures/ring5_sphere.toml");
    let ring5 = fixture.to_str().expect("path");
    for (args, message) in [
        (vec!["bench", "sphere", "--beta", "0.2,0.5", "--runs", "1"], format!("--beta {reason}")),
        (
            vec!["bench", ring5, "--method", "general,classical", "--beta", "0.5", "--runs", "1"],
            "--beta applies only to the general method (thesis 3.4, Algorithm 6); scene ring5_sphere is planned by the classical method".to_string(),
        ),
        (vec!["solve", "sphere", "--beta", "0.5", "--no-out"], format!("--beta {reason}")),
    ] {
        let out = dex(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert_eq!(stderr(&out), format!("error: {message}\n"), "{args:?}");
        assert!(stdout(&out).is_empty(), "{args:?} ran: {}", stdout(&out));
    }
}
