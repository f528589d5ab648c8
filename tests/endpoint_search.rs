//! `auto` endpoint grasps are searched until the solve's time limit, not for a fixed number of
//! attempts; a grasp that does not exist is a planning failure (exit 3, with the attempts'
//! rejections by cause), not bad input (exit 2).

use std::time::Instant;

use crate::common::{dex, root, stderr, stdout, temp_dir};

#[test]
fn an_endpoint_found_after_more_than_5000_attempts_solves_and_verifies() {
    let dir = temp_dir("endpoint-rare");
    let out = dir.path().join("rare.json");
    let scene = root().join("tests/fixtures/sphere_off_centre.toml");
    // The start's first usable grasp at the scene's seed is its 7349th attempt.
    let checked = dex(&["check-scene", scene.to_str().expect("utf-8")]);
    assert_eq!(checked.status.code(), Some(0), "{}", stdout(&checked));
    let attempts: u64 = stdout(&checked)
        .lines()
        .find_map(|l| l.split("found in ").nth(1)?.split(' ').next()?.parse().ok())
        .expect("the start's attempts");
    assert!(attempts > 5000, "{}", stdout(&checked));
    let o = dex(&["solve", scene.to_str().expect("utf-8"), "--out", out.to_str().expect("utf-8")]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    let generated: u64 = stdout(&o)
        .lines()
        .find_map(|l| l.trim().strip_prefix("grasp generation: ")?.split(' ').next()?.parse().ok())
        .expect("grasp generation statistics");
    assert!(generated > 5000, "{}", stdout(&o));
    let v = dex(&["verify", out.to_str().expect("utf-8")]);
    assert_eq!(v.status.code(), Some(0), "{}", stdout(&v));
}

#[test]
fn an_endpoint_without_any_grasp_is_a_planning_failure_within_the_time_limit() {
    let dir = temp_dir("endpoint-none");
    let out = dir.path().join("none.json");
    let scene = root().join("tests/fixtures/sphere_below_reach.toml");
    let started = Instant::now();
    let o = dex(&["solve", scene.to_str().expect("utf-8"), "--time-limit", "3", "--out", out.to_str().expect("utf-8")]);
    let elapsed = started.elapsed().as_secs_f64();
    assert_eq!(o.status.code(), Some(3), "{}{}", stdout(&o), stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("no solution within limits"), "{text}");
    // Every attempt of the 3 s is counted (thousands, on a loaded machine too), each rejected
    // for want of an IK solution.
    let line = text.lines().find(|l| l.contains("grasp generation:")).expect("statistics");
    let attempts: u64 =
        line.split("grasp generation: ").nth(1).and_then(|r| r.split(' ').next()?.parse().ok()).expect("attempts");
    assert!(attempts > 1000, "{line}");
    assert!(line.contains(&format!("no IK {attempts}")), "{line}");
    assert!(elapsed < 10.0, "took {elapsed} s with a 3 s limit");
    assert!(!out.exists());
    // check-scene reports the same search, as a failed check (exit 1).
    let checked = dex(&["check-scene", scene.to_str().expect("utf-8")]);
    assert_eq!(checked.status.code(), Some(1), "{}", stdout(&checked));
    assert!(
        stdout(&checked).contains("no valid grasp found at this pose within the time limit"),
        "{}",
        stdout(&checked)
    );
}
