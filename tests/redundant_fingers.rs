//! Fingers with more joints than a point contact needs (thesis 2.1.3's redundant chains,
//! numerical IK): the Allegro-like fixture hand of four fingers of four joints, solved over
//! many seeds, every trajectory checked by the library's verifier. A holding finger re-solved
//! from another start lands elsewhere on its family of IK solutions; the planner must keep
//! its branch between waypoints and its joints across segment boundaries.

use dexcore::manipulation::{solve_in, PlanningWorld, SolveOptions};
use dexcore::trajectory::{export, verify, ExportOptions};

use crate::common::root;

/// Seeds solved (about 2 s each in release on one core).
const SEEDS: u64 = 12;

#[test]
fn four_joint_fingers_solve_the_sphere_and_every_trajectory_verifies() {
    let scene = dexcore::Scene::load(&root().join("tests/fixtures/allegro_sphere.toml")).expect("fixture scene");
    assert!(scene.hand.fingers.iter().all(|f| f.dof() == 4 && !f.ik.is_closed_form()));
    let world = PlanningWorld::new(&scene);
    let mut solved = 0;
    let mut failures = Vec::new();
    for seed in 0..SEEDS {
        let options = SolveOptions { seed: Some(seed), time_limit: Some(20.0), ..SolveOptions::default() };
        let solution = solve_in(&world, &scene, &options);
        if !solution.solved() {
            continue;
        }
        solved += 1;
        let file = export(&scene, &world, &solution, seed, ExportOptions { reproducible: true }).expect("export");
        let violations = verify(&file);
        if let Some(v) = violations.first() {
            failures.push(format!("seed {seed}: {} violations, first {v}", violations.len()));
        }
    }
    assert!(failures.is_empty(), "trajectories that fail verification:\n{}", failures.join("\n"));
    assert!(solved * 10 >= SEEDS * 9, "{solved} of {SEEDS} seeds solved");
}
