//! `dex check-scene` and `dex solve` agree on an endpoint: check-scene reports the planner's
//! own endpoint configuration (an `auto` grasp with the joints the planner found it with) and
//! judges it with the planner's checks, so a grasp the planner samples and uses is accepted,
//! and explicit contacts the planner rejects are rejected for the same reason.

use std::path::Path;

use dexcore::manipulation::solve::{endpoint_configuration, GOAL_STREAM, START_STREAM};
use dexcore::manipulation::{GraspGenerator, PlanningWorld};
use dexcore::path::Scratch;

use crate::common::{dex, root, stderr, stdout, temp_dir, write};

/// `scene` (a path from the repository root) with its planner seed set to `seed`, written
/// into `dir` with the fixture hand beside it.
fn with_seed(dir: &Path, scene: &str, seed: u64) -> std::path::PathBuf {
    let text = std::fs::read_to_string(root().join(scene)).expect("scene");
    let lines: Vec<String> =
        text.lines().map(|l| if l.starts_with("seed = ") { format!("seed = {seed}") } else { l.to_string() }).collect();
    assert!(lines.iter().any(|l| l == &format!("seed = {seed}")), "{scene} has no `seed` line");
    let hand = root().join("tests/fixtures/allegro_like_hand.toml");
    std::fs::copy(hand, dir.join("allegro_like_hand.toml")).expect("hand copy");
    let name = Path::new(scene).file_name().expect("file name").to_string_lossy().replace(".toml", "");
    write(dir, &format!("{name}-{seed}.toml"), &(lines.join("\n") + "\n"))
}

/// The contact lines check-scene prints for the planner's grasp of one endpoint.
fn contact_lines(world: &PlanningWorld, scene: &dexcore::Scene, seed: u64, stream: u64) -> Option<Vec<String>> {
    let endpoint = if stream == START_STREAM { &scene.start } else { &scene.goal };
    let mut generator = GraspGenerator::new(world);
    let mut scratch = Scratch::default();
    let c = endpoint_configuration(world, endpoint, &mut generator, &mut scratch, seed, stream).ok()?;
    Some(
        c.contacts
            .iter()
            .enumerate()
            .filter_map(|(f, p)| p.map(|p| (f, p)))
            .map(|(f, c)| {
                format!("  finger {f}: contact [{:.4}, {:.4}, {:.4}] reachable", c.point.x, c.point.y, c.point.z)
            })
            .collect(),
    )
}

#[test]
fn check_scene_accepts_every_auto_grasp_the_planner_uses() {
    let dir = temp_dir("check-scene-agrees");
    // The cylinder's seeds 2 and 12 were rejected ("finger 3 cannot reach its contact") when
    // check-scene solved the planner's grasp again from another start.
    let cases = [
        ("tests/fixtures/allegro_cylinder.toml", 0..16),
        ("tests/fixtures/allegro_sphere.toml", 0..4),
        ("scenes/sphere.toml", 0..3),
        ("scenes/box.toml", 0..3),
    ];
    let mut checked = 0;
    for (scene_path, seeds) in cases {
        for seed in seeds {
            let path = with_seed(dir.path(), scene_path, seed);
            let scene = dexcore::Scene::load(&path).expect("scene");
            let world = PlanningWorld::new(&scene);
            let (Some(start), Some(goal)) =
                (contact_lines(&world, &scene, seed, START_STREAM), contact_lines(&world, &scene, seed, GOAL_STREAM))
            else {
                continue;
            };
            let o = dex(&["check-scene", path.to_str().expect("utf-8 path")]);
            let out = stdout(&o);
            assert_eq!(o.status.code(), Some(0), "{scene_path} seed {seed}: {out}{}", stderr(&o));
            for line in start.iter().chain(&goal) {
                assert!(out.contains(line.as_str()), "{scene_path} seed {seed}: `{line}` not in\n{out}");
            }
            checked += 1;
        }
    }
    assert!(checked >= 20, "only {checked} scenes had both endpoint grasps");
}

#[test]
fn explicit_contacts_the_planner_rejects_check_scene_rejects_for_the_same_reason() {
    let dir = temp_dir("check-scene-rejects");
    std::fs::copy(root().join("tests/fixtures/allegro_like_hand.toml"), dir.path().join("allegro_like_hand.toml"))
        .expect("hand copy");
    let text = std::fs::read_to_string(root().join("tests/fixtures/allegro_sphere.toml")).expect("scene");
    // Four contacts on the sphere's equator, each facing the palm's axis away from its finger:
    // out of the fingers' reach (finger 0 first).
    let contacts =
        "contacts = [\n  { finger = 0, point = [-0.03, 0.0, 0.0] },\n  { finger = 1, point = [0.0, -0.03, 0.0] },\n  \
                    { finger = 2, point = [0.03, 0.0, 0.0] },\n  { finger = 3, point = [0.0, 0.03, 0.0] },\n]";
    let (head, goal) = text.split_once("[goal]").expect("a goal table");
    let scene = format!("{}[goal]{goal}", head.replace("contacts = \"auto\"", contacts));
    let path = write(dir.path(), "unreachable.toml", &scene);
    let p = path.to_str().expect("utf-8 path");
    let checked = dex(&["check-scene", p]);
    assert_eq!(checked.status.code(), Some(1), "{}", stdout(&checked));
    let out = stdout(&checked);
    let reason = out
        .lines()
        .find_map(|l| l.trim().strip_prefix("not usable by the planner: "))
        .unwrap_or_else(|| panic!("no verdict in\n{out}"))
        .to_string();
    assert!(reason.contains("cannot reach its contact"), "{reason}");
    let solved = dex(&["solve", p, "--time-limit", "5", "--out", dir.path().join("x.json").to_str().expect("utf-8")]);
    assert_eq!(solved.status.code(), Some(2), "{}", stderr(&solved));
    assert!(stderr(&solved).contains(&format!("start: {reason}")), "{} vs `{reason}`", stderr(&solved));
}
