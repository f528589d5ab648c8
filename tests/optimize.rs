//! Anytime improvement (`manipulation::optimize`): rounds planned again after the first
//! solution never make the plan worse, find better plans, keep a cost curve that only goes
//! down, and give the same plan byte for byte on one or two threads when a round limit ends
//! them all in time.

use dexcore::manipulation::optimize::Optimize;
use dexcore::manipulation::solve::solve_in;
use dexcore::manipulation::{PlanningWorld, Solution, SolveOptions};
use dexcore::trajectory::{export, verify, ExportOptions};
use dexcore::Scene;

use crate::bad_input::assert_input_error;
use crate::common::root;

fn sphere() -> Scene {
    Scene::load(&root().join("scenes/sphere.toml")).expect("bundled scene")
}

fn solved(scene: &Scene, world: &PlanningWorld, seed: u64, rounds: Option<usize>, threads: usize) -> Solution {
    let optimize = rounds.map(|n| Optimize { seconds: 600.0, rounds: Some(n) });
    let options =
        SolveOptions { seed: Some(seed), time_limit: Some(60.0), optimize, threads, ..SolveOptions::default() };
    let s = solve_in(world, scene, &options);
    assert!(s.solved(), "seed {seed} solves");
    s
}

fn exported(scene: &Scene, world: &PlanningWorld, s: &Solution, seed: u64) -> String {
    let file = export(scene, world, s, seed, ExportOptions { reproducible: true }).expect("export");
    let violations = verify(&file);
    assert!(violations.is_empty(), "seed {seed}: {:?}", &violations[..violations.len().min(3)]);
    serde_json::to_string(&file).expect("serialises")
}

#[test]
fn optimising_rounds_find_fewer_regrasps_and_the_curve_only_goes_down() {
    let scene = sphere();
    let world = PlanningWorld::new(&scene);
    let (mut first_total, mut best_total) = (0, 0);
    for seed in 0..3 {
        let plain = solved(&scene, &world, seed, None, 1);
        assert!(plain.stats.optimize.is_none());
        let optimised = solved(&scene, &world, seed, Some(6), 1);
        let o = optimised.stats.optimize.as_ref().expect("optimisation statistics");
        // Round 0 is the plain solve, unchanged.
        assert_eq!(o.first.regrasps, plain.stats.regrasps, "seed {seed}");
        assert_eq!((o.rounds_solved, o.rounds_cut), (6, 0), "seed {seed}: every round ends in time");
        assert_eq!(o.best.regrasps, optimised.stats.regrasps, "seed {seed}: the kept plan is the best");
        assert!(!o.first.better_than(&o.best), "seed {seed}: never worse");
        assert_eq!((o.curve[0].round, o.curve[0].cost), (0, o.first));
        assert!(o.curve.windows(2).all(|w| w[1].cost.better_than(&w[0].cost) && w[1].t_s >= w[0].t_s));
        assert_eq!(o.curve.last().map(|p| (p.round, p.cost)), Some((o.best_round, o.best)));
        exported(&scene, &world, &optimised, seed);
        first_total += o.first.regrasps;
        best_total += o.best.regrasps;
    }
    // Measured: 8 + 11 + 8 regrasps first, 8 + 9 + 8 after six rounds each. Rounds that
    // replayed the first solution's streams would find nothing better.
    assert!(best_total < first_total, "{best_total} regrasps after six rounds against {first_total} first");
}

#[test]
fn an_optimised_plan_with_a_round_limit_is_the_same_on_one_and_two_threads() {
    let scene = sphere();
    let world = PlanningWorld::new(&scene);
    let one = solved(&scene, &world, 1, Some(4), 1);
    let two = solved(&scene, &world, 1, Some(4), 2);
    assert_eq!(one.stats.optimize.as_ref().map(|o| o.best_round), two.stats.optimize.as_ref().map(|o| o.best_round));
    assert_eq!(exported(&scene, &world, &one, 1), exported(&scene, &world, &two, 1));
}

#[test]
fn bad_optimisation_settings_are_refused_naming_the_option() {
    assert_input_error(
        &["solve", "sphere", "--optimize=-1"],
        &["error: --optimize must be a positive number of seconds, got -1"],
    );
    assert_input_error(
        &["solve", "sphere", "--optimize", "1", "--optimize-rounds", "0"],
        &["--optimize-rounds must be at least 1, got 0"],
    );
    assert_input_error(
        &["bench", "sphere", "--runs", "1", "--optimize", "nan"],
        &["--optimize must be a positive number of seconds, got nan"],
    );
    let ring5 = root().join("tests/fixtures/ring5_sphere.toml");
    assert_input_error(
        &["solve", ring5.to_str().unwrap(), "--optimize", "5"],
        &["--optimize is not available for the general method (thesis 3.4) yet; scene ring5_sphere is planned by it"],
    );
}
