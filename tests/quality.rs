//! A solution's quality: the regrasp bound against the planner's regrasps on the bundled
//! tasks, the time stamps of exported trajectories against their limits (and the verifier
//! rejecting a step faster than its limit), and the hand file's `[dynamics]` table.

use dexcore::manipulation::solve::solve_in;
use dexcore::manipulation::{quality, PlanningWorld, SolveOptions};
use dexcore::trajectory::{export, verify, ExportOptions, Rule};
use dexcore::Scene;

use crate::common::{root, sphere_scene, temp_dir, write};

fn bundled(name: &str) -> Scene {
    Scene::load(&root().join(format!("scenes/{name}.toml"))).expect("bundled scene")
}

fn solved(scene: &Scene, world: &PlanningWorld, seed: u64) -> dexcore::manipulation::Solution {
    let options = SolveOptions { seed: Some(seed), time_limit: Some(60.0), ..SolveOptions::default() };
    let mut s = solve_in(world, scene, &options);
    assert!(s.solved(), "{} seed {seed} solves", scene.name);
    s.measure_quality(world);
    s
}

#[test]
fn no_solution_of_the_bundled_tasks_has_fewer_regrasps_than_its_bound() {
    let mut bounded = 0;
    for (name, seeds) in [("sphere", 0..4), ("sphere_obstacle", 0..4), ("box", 0..4), ("bulb", 0..3), ("pencil", 2..4)]
    {
        let scene = bundled(name);
        let world = PlanningWorld::new(&scene);
        for seed in seeds {
            let s = solved(&scene, &world, seed);
            let q = s.stats.quality.as_ref().expect("measured");
            assert_eq!(q.regrasps, s.stats.regrasps);
            assert_eq!(q.regrasps_per_finger.iter().sum::<usize>(), q.regrasps);
            for (f, (r, b)) in q.regrasps_per_finger.iter().zip(&q.regrasp_bound_per_finger).enumerate() {
                assert!(r >= b, "{name} seed {seed} finger {f}: {r} regrasps, bound {b}");
            }
            bounded += usize::from(q.regrasp_bound > 0);
            assert!(
                q.execution_time_s > 0.0 && q.fingertip_travel_m > 0.0 && q.object_path_length > 0.0,
                "{name} seed {seed}"
            );
        }
    }
    // The pencil turned end over end: no fingertip can follow one point of it all along.
    assert!(bounded >= 2, "{bounded} solutions with a bound above 0");
}

#[test]
fn the_bound_of_a_constructed_path() {
    let scene = bundled("sphere");
    let world = PlanningWorld::new(&scene);
    let s = solved(&scene, &world, 0);
    let mut still = s.segments.clone();
    // The object at rest at the start: every finger keeps its point, no regrasp needed.
    still.truncate(1);
    let first = still[0].configurations[0].clone();
    still[0].configurations = vec![first.clone(); 5];
    assert_eq!(quality::regrasp_bound(&world, &still), vec![0; 4]);
    // The object at the start, then 20 cm away where no finger reaches it, then back: a
    // finger holding through the jump is impossible, so each finger's holds are one before and
    // one after (the path is not continuous, the bound does not need it): one switch each.
    let mut away = first.clone();
    away.object_pose.translation.vector.x += 0.2;
    let mut jump = still.clone();
    jump[0].configurations = vec![first.clone(), first.clone(), away, first.clone(), first];
    assert_eq!(quality::regrasp_bound(&world, &jump), vec![1; 4]);
}

#[test]
fn exported_trajectories_are_timed_within_their_limits_and_a_faster_step_is_rejected() {
    let scene = bundled("box");
    let world = PlanningWorld::new(&scene);
    let s = solved(&scene, &world, 0);
    let file = export(&scene, &world, &s, 0, ExportOptions { reproducible: true }).expect("export");
    let t: Vec<f64> = file.waypoints.iter().map(|w| w.t.expect("stamped")).collect();
    assert_eq!(t[0], 0.0);
    assert!(t.windows(2).all(|w| w[1] > w[0]), "strictly increasing");
    let q = s.stats.quality.as_ref().unwrap();
    assert_eq!(*t.last().unwrap(), q.execution_time_s);
    for f in &file.fingers {
        assert_eq!(f.velocity_limits.as_deref(), Some(&[2.0, 2.0, 2.0][..]));
    }
    // Every step within 2 rad/s, and the finite-difference accelerations within 10 rad/s^2
    // (the timing caps them to 0.1% of the limit).
    let joints: Vec<Vec<f64>> = file.waypoints.iter().map(|w| w.joints.concat()).collect();
    let mut fastest: f64 = 0.0;
    let mut hardest: f64 = 0.0;
    for k in 1..t.len() {
        let v = |k: usize, j: usize| (joints[k][j] - joints[k - 1][j]) / (t[k] - t[k - 1]);
        for j in 0..joints[0].len() {
            fastest = fastest.max(v(k, j).abs());
            if k + 1 < t.len() {
                hardest = hardest.max((v(k + 1, j) - v(k, j)).abs() / (0.5 * (t[k + 1] - t[k - 1])));
            }
        }
    }
    assert!(fastest <= 2.0 * (1.0 + 1e-9) && fastest > 1.9, "fastest joint {fastest} rad/s");
    assert!(hardest <= 10.0 * 1.002, "largest acceleration {hardest} rad/s^2");
    assert!(verify(&file).is_empty(), "{:?}", &verify(&file)[..verify(&file).len().min(5)]);
    // The fastest step made 10% faster, the waypoints after it moved earlier: rule 8.
    let (k, _) = (1..t.len())
        .map(|k| {
            (
                k,
                (0..joints[0].len()).map(|j| (joints[k][j] - joints[k - 1][j]).abs()).fold(0.0, f64::max)
                    / (t[k] - t[k - 1]),
            )
        })
        .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    let mut fast = file.clone();
    let cut = 0.1 * (t[k] - t[k - 1]);
    for w in &mut fast.waypoints[k..] {
        *w.t.as_mut().unwrap() -= cut;
    }
    let found = verify(&fast);
    assert!(
        found
            .iter()
            .any(|v| v.rule == Rule::Continuity && v.waypoint == Some(k) && v.message.contains("its limit is 2")),
        "{found:?}"
    );
}

/// The sphere scene with the hand file `thesis4` plus `dynamics`, in a directory of its own.
fn sphere_with_dynamics(dynamics: &str) -> (tempfile::TempDir, Result<Scene, dexcore::Error>) {
    let dir = temp_dir("dynamics");
    let hand = std::fs::read_to_string(root().join("scenes/hands/thesis4.toml")).unwrap();
    write(dir.path(), "hand.toml", &format!("{hand}\n[dynamics]\n{dynamics}\n"));
    let scene = write(dir.path(), "sphere.toml", &sphere_scene().replace("hand = \"thesis4\"", "hand = \"hand.toml\""));
    let loaded = Scene::load(&scene);
    (dir, loaded)
}

#[test]
fn the_hand_files_dynamics_set_the_limits_and_bad_ones_name_the_field() {
    let (_dir, slow) = sphere_with_dynamics("velocity_limit = 1.0\nacceleration_limit = 2.5");
    let slow = slow.expect("valid dynamics");
    assert_eq!((slow.hand.dynamics.velocity_limit, slow.hand.dynamics.acceleration_limit), (1.0, 2.5));
    let fast = bundled("sphere");
    let (slow_world, fast_world) = (PlanningWorld::new(&slow), PlanningWorld::new(&fast));
    let (a, b) = (solved(&slow, &slow_world, 0), solved(&fast, &fast_world, 0));
    // Half the speed and a quarter of the acceleration: the same motion (the planner does not
    // read the limits) at half the pace, but for the fixed millisecond of repeated waypoints.
    assert_eq!(a.stats.regrasps, b.stats.regrasps);
    let (ta, tb) =
        (a.stats.quality.as_ref().unwrap().execution_time_s, b.stats.quality.as_ref().unwrap().execution_time_s);
    assert!(ta > 1.95 * tb && ta <= 2.0 * tb, "{ta} s against {tb} s");
    let file = export(&slow, &slow_world, &a, 0, ExportOptions::default()).unwrap();
    assert_eq!(file.fingers[0].velocity_limits.as_deref(), Some(&[1.0, 1.0, 1.0][..]));
    for (text, field) in [
        ("velocity_limit = -1.0", "dynamics.velocity_limit"),
        ("acceleration_limit = 0.0", "dynamics.acceleration_limit"),
        ("acceleration_limit = nan", "dynamics.acceleration_limit"),
    ] {
        let (_dir, r) = sphere_with_dynamics(text);
        let e = r.expect_err(text).to_string();
        assert!(e.contains("hand.toml") && e.contains(field), "{text}: {e}");
    }
    let (_dir, r) = sphere_with_dynamics("speed = 1.0");
    let e = r.expect_err("unknown key").to_string();
    assert!(e.contains("hand.toml") && e.contains("speed"), "{e}");
}
