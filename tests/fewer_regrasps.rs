//! The regrasp reduction (`manipulation::local::fewer_regrasps`): on the bundled tasks it
//! never adds a regrasp, it removes most of them, its plans pass the verifier (an explicit
//! goal grasp included), and it is deterministic.

use dexcore::manipulation::solve::solve_in;
use dexcore::manipulation::{PlanningWorld, Solution, SolveOptions};
use dexcore::trajectory::{export, verify, ExportOptions};
use dexcore::Scene;

use crate::common::{root, sphere_scene, temp_dir, write};

fn bundled(name: &str) -> Scene {
    Scene::load(&root().join(format!("scenes/{name}.toml"))).expect("bundled scene")
}

fn solved(scene: &Scene, world: &PlanningWorld, seed: u64, keep_regrasps: bool) -> Solution {
    let options = SolveOptions { seed: Some(seed), time_limit: Some(60.0), keep_regrasps, ..SolveOptions::default() };
    let s = solve_in(world, scene, &options);
    assert!(s.solved(), "{} seed {seed} solves", scene.name);
    s
}

fn exported(scene: &Scene, world: &PlanningWorld, s: &Solution, seed: u64) -> String {
    let file = export(scene, world, s, seed, ExportOptions { reproducible: true }).expect("export");
    let violations = verify(&file);
    assert!(violations.is_empty(), "{} seed {seed}: {:?}", scene.name, &violations[..violations.len().min(3)]);
    serde_json::to_string(&file).expect("serialises")
}

#[test]
fn the_reduction_removes_most_regrasps_never_adds_one_and_its_plans_verify() {
    // Measured: sphere 153 -> 47, sphere_obstacle 55 -> 22, box 530 -> 95 regrasps (seeds 0-4
    // and 0-3); the ratios asked leave room for changes elsewhere in the planner, not for a
    // reduction that stopped working (without it the ratio is 1).
    for (name, seeds, most) in [("sphere", 0..5, 0.6), ("sphere_obstacle", 0..4, 0.7), ("box", 0..5, 0.5)] {
        let scene = bundled(name);
        let world = PlanningWorld::new(&scene);
        let (mut kept_total, mut reduced_total) = (0, 0);
        for seed in seeds {
            let kept = solved(&scene, &world, seed, true);
            let reduced = solved(&scene, &world, seed, false);
            assert!(kept.stats.reduction.is_none());
            let r = reduced.stats.reduction.as_ref().expect("the reduction ran");
            assert_eq!(r.regrasps_before, kept.stats.regrasps, "{name} seed {seed}: the same plan before");
            assert_eq!(r.regrasps_after, reduced.stats.regrasps);
            assert!(reduced.stats.regrasps <= kept.stats.regrasps, "{name} seed {seed}");
            assert_eq!(r.replaced, reduced.stats.regrasps < kept.stats.regrasps);
            exported(&scene, &world, &reduced, seed);
            kept_total += kept.stats.regrasps;
            reduced_total += reduced.stats.regrasps;
        }
        assert!(
            (reduced_total as f64) <= most * kept_total as f64,
            "{name}: {reduced_total} regrasps after the reduction against {kept_total}"
        );
    }
}

#[test]
fn the_reduced_plan_is_the_same_byte_for_byte_and_keeps_an_explicit_goal_grasp() {
    let scene = bundled("sphere_obstacle");
    let world = PlanningWorld::new(&scene);
    let a = solved(&scene, &world, 0, false);
    assert!(a.stats.reduction.as_ref().is_some_and(|r| r.replaced), "seed 0's plan is reduced");
    let b = solved(&scene, &PlanningWorld::new(&scene), 0, false);
    assert_eq!(exported(&scene, &world, &a, 0), exported(&scene, &world, &b, 0));
    let last = a.segments.last().and_then(|s| s.configurations.last()).expect("a plan");
    let dexcore::scene::EndpointContacts::Explicit(goal) = &scene.goal.contacts else { panic!("explicit goal") };
    for (f, c) in goal {
        assert!((last.contacts[*f].expect("holds").point - c.point).norm() < 1e-9, "finger {f} ends on the goal");
    }
}

#[test]
fn a_goal_at_the_start_pose_keeps_a_plan_the_verifier_accepts() {
    // The auto start grasp already stands at the goal pose: the gait has nothing left to
    // do, and a plan of no segment is no trajectory, so the decomposition's plan is kept.
    let goal = r#"object_pose = { position = [0.0, 0.0, 0.09], rpy = [3.141592653589793, 0.0, 0.0] }"#;
    let text = sphere_scene();
    assert!(text.contains(goal));
    let dir = temp_dir("still");
    let path =
        write(dir.path(), "still.toml", &text.replacen(goal, r#"object_pose = { position = [0.0, 0.0, 0.09] }"#, 1));
    let scene = Scene::load(&path).expect("scene");
    let world = PlanningWorld::new(&scene);
    let s = solved(&scene, &world, 0, false);
    let r = s.stats.reduction.as_ref().expect("the reduction ran");
    assert!(!r.replaced && r.kept_because.as_deref().is_some_and(|w| w.contains("no motion left")), "{r:?}");
    assert!(!s.segments.is_empty());
    exported(&scene, &world, &s, 0);
}
