//! The fingertip IK of a built-in hand, finger by finger, with and without its reach table:
//! how many targets it solves and how long a call takes, on targets that are reachable (the
//! tip centre at random joints within the limits) and on targets drawn uniformly in the
//! finger's reachability sphere (what a grasp search mostly asks for).
//!
//! `cargo run --release -p dexcore --example ik_probe -- allegro` (or `human5`, `thesis4`).

use std::time::Instant;

use dexcore::kinematics::{Finger, ReachTable, REACH_TABLE_SAMPLES, REACH_TABLE_VOXEL};
use dexcore::math::{Point3, Vector3};
use rand::{Rng, SeedableRng};

const TARGETS: usize = 3000;

fn main() {
    let name = std::env::args().nth(1).unwrap_or_else(|| "allegro".into());
    let hand = match dexcore::scene::builtin_hand(&name) {
        Some(Ok(hand)) => hand,
        Some(Err(e)) => panic!("{e}"),
        None => panic!("no built-in hand {name:?}"),
    };
    println!("{:<8} {:>9} {:>22} {:>22}", "finger", "table ms", "reachable: solved, us", "sphere: solved, us");
    for finger in &hand.fingers {
        let built = Instant::now();
        let table = ReachTable::sample(finger, REACH_TABLE_SAMPLES, REACH_TABLE_VOXEL);
        let build_ms = built.elapsed().as_secs_f64() * 1e3;
        for (label, table) in [("without", None), ("with", table.as_ref())] {
            let (reach_ok, reach_us) = probe(finger, table, Kind::Reachable);
            let (ball_ok, ball_us) = probe(finger, table, Kind::InSphere);
            println!(
                "{:<8} {:>9} {:>13} {:>8.1} {:>13} {:>8.1}   ({label} table)",
                finger.name,
                if table.is_some() { format!("{build_ms:.1}") } else { "-".into() },
                format!("{reach_ok}/{TARGETS}"),
                reach_us,
                format!("{ball_ok}/{TARGETS}"),
                ball_us
            );
        }
    }
}

#[derive(Clone, Copy)]
enum Kind {
    Reachable,
    InSphere,
}

/// Solved targets and mean microseconds per call, from the mid-range posture.
fn probe(finger: &Finger, table: Option<&ReachTable>, kind: Kind) -> (usize, f64) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let (centre, reach) = finger.reach_sphere();
    let mut q = vec![0.0; finger.dof()];
    let targets: Vec<Point3> = (0..TARGETS)
        .map(|_| match kind {
            Kind::Reachable => {
                finger.sample_joints(&mut rng, &mut q);
                finger.tip_centre(&q)
            }
            Kind::InSphere => loop {
                let v =
                    Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                if v.norm() <= 1.0 {
                    break centre + v * reach;
                }
            },
        })
        .collect();
    let start = Instant::now();
    let solved = targets
        .iter()
        .filter(|t| {
            let mut q = finger.mid_range();
            finger.inverse_with_table(table, t, &mut q)
        })
        .count();
    (solved, start.elapsed().as_secs_f64() * 1e6 / TARGETS as f64)
}
