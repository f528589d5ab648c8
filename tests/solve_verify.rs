//! `dex solve` and `dex verify` together: the sphere task over seeds, determinism, the box
//! and the bulb (its narrow passage), and the checker rejecting trajectories corrupted on
//! purpose, each by the right rule.

use std::sync::OnceLock;

use dexcore::trajectory::{verify, Rule, TrajectoryFile};

use crate::common::{self, dex, load, stdout, temp_dir};

/// Solves the sphere with `seed` (10 s at most).
fn solve_sphere(seed: u64, name: &str) -> Option<std::path::PathBuf> {
    common::solve("sphere", seed, 10, name)
}

#[test]
fn sphere_is_solved_on_most_seeds_and_every_solution_verifies() {
    let mut solved = 0;
    for seed in 0..6 {
        if let Some(path) = solve_sphere(seed, &format!("sphere-{seed}")) {
            solved += 1;
            let o = dex(&["verify", path.to_str().unwrap()]);
            assert_eq!(o.status.code(), Some(0), "seed {seed}: {}", stdout(&o));
        }
    }
    assert!(solved >= 5, "solved {solved}/6 seeds within 10 s");
}

#[test]
fn the_same_seed_gives_the_same_file_byte_for_byte() {
    let a = solve_sphere(1, "det-a").expect("seed 1 solves");
    let b = solve_sphere(1, "det-b").expect("seed 1 solves");
    assert!(std::fs::read(a).unwrap() == std::fs::read(b).unwrap(), "files differ");
}

/// A short valid trajectory: the first segments of a solution (eight, or up to its first
/// transfer and regrasp), its goal moved to where they end. Built once, shared by the corruption tests.
fn fixture() -> &'static TrajectoryFile {
    static FILE: OnceLock<TrajectoryFile> = OnceLock::new();
    FILE.get_or_init(|| {
        let mut f = load(&solve_sphere(1, "fixture").expect("seed 1 solves"));
        // At least eight segments, and a transfer and a regrasp among them.
        let both =
            |k: usize| ["transfer", "regrasp"].iter().all(|kind| f.segments[..k].iter().any(|s| s.kind == *kind));
        let keep = (8.min(f.segments.len())..=f.segments.len()).find(|&k| both(k)).expect("a transfer and a regrasp");
        let last = f.segments[keep - 1].last;
        f.segments.truncate(keep);
        f.waypoints.truncate(last + 1);
        f.goal.object_pose = f.waypoints[last].object_pose;
        f.goal.contacts = None;
        assert!(f.segments.iter().any(|s| s.kind == "transfer") && f.segments.iter().any(|s| s.kind == "regrasp"));
        f
    })
}

fn rules(f: &TrajectoryFile) -> Vec<Rule> {
    verify(f).into_iter().map(|v| v.rule).collect()
}

fn first_segment(f: &TrajectoryFile, kind: &str) -> usize {
    f.segments.iter().position(|s| s.kind == kind && s.last - s.first >= 4).expect("a long enough segment")
}

#[test]
fn the_fixture_itself_is_valid() {
    let v = verify(fixture());
    assert!(v.is_empty(), "{:?}", v.iter().map(ToString::to_string).collect::<Vec<_>>());
}

#[test]
fn a_contact_moved_during_a_transfer_breaks_rule_6() {
    let mut f = fixture().clone();
    let s = &f.segments[first_segment(&f, "transfer")];
    let w = (s.first + s.last) / 2;
    f.waypoints[w].contacts[0].point[0] += 1e-3;
    assert!(rules(&f).contains(&Rule::Transfer), "{:?}", rules(&f));
}

#[test]
fn the_object_moved_during_a_regrasp_breaks_rule_7() {
    let mut f = fixture().clone();
    let s = &f.segments[first_segment(&f, "regrasp")];
    let w = (s.first + s.last) / 2;
    f.waypoints[w].object_pose.position[2] += 5e-4;
    assert!(rules(&f).contains(&Rule::Regrasp), "{:?}", rules(&f));
}

#[test]
fn a_link_pushed_into_an_obstacle_breaks_rule_3() {
    let mut f = fixture().clone();
    // An obstacle placed around finger 0's middle link at one waypoint.
    let w = f.waypoints.len() / 2;
    let mut obstacle = f.palm.clone();
    obstacle.pose = f.waypoints[w].link_poses[0][1];
    f.obstacles.push(obstacle);
    let v = verify(&f);
    assert!(v.iter().any(|v| v.rule == Rule::Collision && v.message.contains("obstacle 0")), "{v:?}");
}

#[test]
fn a_grasp_reduced_to_two_contacts_breaks_rule_5() {
    let mut f = fixture().clone();
    let w = f.segments[first_segment(&f, "transfer")].first + 1;
    f.waypoints[w].contacts.truncate(2);
    assert!(rules(&f).contains(&Rule::Stability), "{:?}", rules(&f));
}

#[test]
fn skipped_waypoints_break_rule_8() {
    let mut f = fixture().clone();
    let si = first_segment(&f, "transfer");
    let start = f.segments[si].first + 1;
    let removed = 3;
    f.waypoints.drain(start..start + removed);
    f.segments[si].last -= removed;
    for s in &mut f.segments[si + 1..] {
        s.first -= removed;
        s.last -= removed;
    }
    assert!(rules(&f).contains(&Rule::Continuity), "{:?}", rules(&f));
}

#[test]
fn joints_outside_their_limits_break_rule_2() {
    let mut f = fixture().clone();
    f.waypoints[0].joints[1][2] = 5.0;
    assert!(rules(&f).contains(&Rule::JointLimits), "{:?}", rules(&f));
}

#[test]
fn a_link_pose_inconsistent_with_the_joints_breaks_rule_9() {
    let mut f = fixture().clone();
    let w = f.waypoints.len() / 3;
    f.waypoints[w].joints[2][0] += 0.01;
    assert!(rules(&f).contains(&Rule::Kinematics), "{:?}", rules(&f));
}

#[test]
fn bench_on_two_threads_gives_the_serial_results() {
    let dir = temp_dir("bench");
    let table = |threads: &str, name: &str| {
        let csv = dir.path().join(name);
        let o = dex(&[
            "bench",
            "sphere",
            "--runs",
            "3",
            "--seed-base",
            "6",
            "--time-limit",
            "10",
            "--threads",
            threads,
            "--csv",
            csv.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(stdout(&o).contains("sphere [gsn, scene's alpha]: 3 runs"), "{}", stdout(&o));
        // Everything but the wall-clock columns, found by name in the header.
        const CLOCK: [&str; 7] =
            ["time_s", "explore_s", "merge_s", "decompose_s", "smooth_s", "reduce_s", "optimize_s"];
        let text = std::fs::read_to_string(csv).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap_or_default().split(',').collect();
        text.lines()
            .map(|l| {
                let fields = l.split(',').zip(&header).filter(|(_, name)| !CLOCK.contains(name));
                fields.map(|(f, _)| f).collect::<Vec<_>>().join(",")
            })
            .collect::<Vec<_>>()
    };
    let serial = table("1", "serial.csv");
    assert_eq!(serial.len(), 4);
    assert_eq!(serial, table("2", "parallel.csv"));
}

#[test]
fn box_is_solved_across_its_edges_and_verifies() {
    // Seeds that solve quickly (BENCHMARKS.md has all seeds); the box's faces split GS_4,
    // so these runs exercise merging (Algorithm 4) and regrasps across edges.
    for seed in [3, 6] {
        let dir = temp_dir(&format!("box-{seed}"));
        let out = dir.path().join("box.json");
        let o =
            dex(&["solve", "box", "--seed", &seed.to_string(), "--time-limit", "30", "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "seed {seed}: {}", stdout(&o));
        let v = dex(&["verify", out.to_str().unwrap()]);
        assert_eq!(v.status.code(), Some(0), "seed {seed}: {}", stdout(&v));
    }
}

/// Which side of the sphere_obstacle pillar finger 0's chain passes, while it holds: the
/// coordinate along t = (-1, 1, 0)/sqrt(2) where the chain (base, distal joint, tip centre)
/// crosses the pillar's distance from the palm axis along finger 0's radial line.
fn pillar_side(w: &dexcore::trajectory::format::WaypointJson) -> Option<f64> {
    use nalgebra::{Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
    const PILLAR_RADIAL: f64 = 0.031;
    let contact = w.contacts.iter().find(|c| c.finger == 0)?;
    let p = &w.object_pose;
    let q = UnitQuaternion::from_quaternion(Quaternion::new(
        p.quaternion[0],
        p.quaternion[1],
        p.quaternion[2],
        p.quaternion[3],
    ));
    let object = nalgebra::Isometry3::from_parts(Translation3::new(p.position[0], p.position[1], p.position[2]), q);
    let tip = object * (Point3::from(contact.point) + Vector3::from(contact.normal) * 0.007);
    let links = &w.link_poses[0];
    let chain = [Point3::from(links[0].position), Point3::from(links[2].position), tip];
    let (u, t) = (Vector3::new(1.0, 1.0, 0.0).normalize(), Vector3::new(-1.0, 1.0, 0.0).normalize());
    chain.windows(2).find_map(|s| {
        let (ua, ub) = (s[0].coords.dot(&u), s[1].coords.dot(&u));
        ((ua - PILLAR_RADIAL) * (ub - PILLAR_RADIAL) <= 0.0 && ua != ub)
            .then(|| (s[0] + (s[1] - s[0]) * ((PILLAR_RADIAL - ua) / (ub - ua))).coords.dot(&t))
    })
}

#[test]
fn sphere_obstacle_finger_0_passes_the_pillar_only_while_lifted() {
    // The scene's grasps put finger 0's chain on the -t side of the pillar at the start and
    // on the +t side at the goal; the trajectory must verify, and while finger 0 holds, its
    // chain never changes side (it would sweep through the pillar): it crosses lifted.
    // Seeds that solve quickly (BENCHMARKS.md has all seeds).
    for seed in [5, 7] {
        let dir = temp_dir(&format!("sphere-obstacle-{seed}"));
        let out = dir.path().join("so.json");
        let o = dex(&[
            "solve",
            "sphere_obstacle",
            "--seed",
            &seed.to_string(),
            "--time-limit",
            "30",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "seed {seed}: {}", stdout(&o));
        let v = dex(&["verify", out.to_str().unwrap()]);
        assert_eq!(v.status.code(), Some(0), "seed {seed}: {}", stdout(&v));
        let f = load(&out);
        let sides: Vec<Option<f64>> = f.waypoints.iter().map(pillar_side).collect();
        let (first, last) = (sides[0].expect("holds at the start"), sides[sides.len() - 1].expect("holds at the goal"));
        assert!(first < 0.0 && last > 0.0, "seed {seed}: sides {first} -> {last}");
        for (i, w) in sides.windows(2).enumerate() {
            if let [Some(a), Some(b)] = w {
                assert!(a * b > 0.0, "seed {seed}: finger 0 changes side while holding at waypoint {i} ({a} -> {b})");
            }
        }
        assert!(sides.iter().any(Option::is_none), "seed {seed}: finger 0 never lifts");
    }
}

#[test]
fn a_solve_on_two_threads_is_deterministic_and_verifies() {
    let dir = temp_dir("threads");
    let run = |name: &str| {
        let out = dir.path().join(name);
        let o = dex(&[
            "solve",
            "sphere",
            "--seed",
            "1",
            "--threads",
            "2",
            "--time-limit",
            "30",
            "--reproducible",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
        out
    };
    let (a, b) = (run("a.json"), run("b.json"));
    assert!(std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(), "two 2-thread runs differ");
    let v = dex(&["verify", a.to_str().unwrap()]);
    assert_eq!(v.status.code(), Some(0), "{}", stdout(&v));
}

#[test]
fn pencil_is_flipped_low_enough_to_stay_held_and_changes_ends() {
    // Thesis 4.2.4: turned in place the pencil would lie level 14 cm above the palm, out of
    // the fingers' reach; the object path keeps it reachable, so the object comes down on the
    // way, and the grasp moves from one end (object z < 0, low at the start) to the other.
    let dir = temp_dir("pencil");
    let out = dir.path().join("pencil.json");
    let o = dex(&["solve", "pencil", "--seed", "5", "--time-limit", "30", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    let v = dex(&["verify", out.to_str().unwrap()]);
    assert_eq!(v.status.code(), Some(0), "{}", stdout(&v));
    let f = load(&out);
    let lowest = f.waypoints.iter().map(|w| w.object_pose.position[2]).fold(f64::INFINITY, f64::min);
    assert!(lowest < 0.12, "the pencil never came down: lowest centre at z = {lowest}");
    let mean_z = |w: &dexcore::trajectory::format::WaypointJson| {
        w.contacts.iter().map(|c| c.point[2]).sum::<f64>() / w.contacts.len() as f64
    };
    let (first, last) = (&f.waypoints[0], &f.waypoints[f.waypoints.len() - 1]);
    assert!(
        mean_z(first) < -0.03 && mean_z(last) > 0.03,
        "contacts along the axis: {} -> {}",
        mean_z(first),
        mean_z(last)
    );
}

#[test]
fn bulb_goes_into_its_socket_and_verifies() {
    // The narrow passage of thesis 4.2.5, solved through the object-path guide (about a
    // second for this seed; every seed 0-19 solves, see the bench).
    let dir = temp_dir("bulb");
    let out = dir.path().join("bulb.json");
    let o = dex(&["solve", "bulb", "--seed", "3", "--time-limit", "30", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    assert!(stdout(&o).contains("object path"), "{}", stdout(&o));
    let v = dex(&["verify", out.to_str().unwrap()]);
    assert_eq!(v.status.code(), Some(0), "{}", stdout(&v));
}

#[test]
fn the_seeds_that_failed_at_200_seeds_solve_and_verify() {
    // Sphere 75: its goal grasp had a finger with no clearance, so every decomposition into
    // the goal failed (now endpoint grasps let every finger lift; 0.6 s). Pencil 26: the
    // start's and goal's components overlapped along the object path without joining, and
    // the overlap was not sampled as a gap (now it is; 12 s).
    for (scene, seed) in [("sphere", "75"), ("pencil", "26")] {
        let dir = temp_dir(&format!("{scene}-{seed}"));
        let out = dir.path().join("t.json");
        let o = dex(&["solve", scene, "--seed", seed, "--time-limit", "60", "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "{scene} {seed}: {}", stdout(&o));
        let v = dex(&["verify", out.to_str().unwrap()]);
        assert_eq!(v.status.code(), Some(0), "{scene} {seed}: {}", stdout(&v));
    }
}
