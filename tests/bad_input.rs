//! One test per class of bad input: each gives a one-line error naming the file, the field
//! (or line and column) and the reason, a non-zero exit code, and no panic.

use std::path::Path;

use crate::common::{dex, dex_in, root, sphere_scene, stderr, stdout, temp_dir, write};

/// Asserts exit code 2, no panic, and every `needle` in the one-line message.
pub(crate) fn assert_input_error(args: &[&str], needles: &[&str]) {
    let out = dex(args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "exit code; stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` missing from: {err}");
    }
}

#[test]
fn malformed_toml_names_file_line_and_column() {
    let dir = temp_dir("malformed");
    let p = write(&dir, "broken.toml", "hand = \"thesis4\"\n[object\nshape = 1\n");
    assert_input_error(&["check-scene", p.to_str().unwrap()], &["broken.toml:2:", "error: "]);
    // Nesting deep enough to overflow a recursive parser's stack is refused by its limit.
    let deep = format!("name = {}{}\n", "[".repeat(200_000), "]".repeat(200_000));
    let p = write(&dir, "deep.toml", &deep);
    assert_input_error(&["check-scene", p.to_str().unwrap()], &["deep.toml:1:", "recursion limit exceeded"]);
}

#[test]
fn unknown_key_is_rejected_with_its_line() {
    let dir = temp_dir("unknown");
    let text = sphere_scene().replace("[object]\n", "[object]\ncolour = \"red\"\n");
    let line = text.lines().position(|l| l.starts_with("colour")).unwrap() + 1;
    let p = write(&dir, "unknown.toml", &text);
    assert_input_error(
        &["check-scene", p.to_str().unwrap()],
        &[&format!("unknown.toml:{line}:"), "unknown field `colour`"],
    );
}

#[test]
fn missing_mesh_file_is_named() {
    let dir = temp_dir("missing-mesh");
    let text = sphere_scene().replace(
        r#"shape = { type = "sphere", radius = 0.035 }"#,
        r#"shape = { type = "mesh", file = "nowhere.obj" }"#,
    );
    let p = write(&dir, "missing.toml", &text);
    assert_input_error(&["check-scene", p.to_str().unwrap()], &["nowhere.obj", "cannot read"]);
}

#[test]
fn open_mesh_is_rejected_with_the_reason() {
    let dir = temp_dir("open-mesh");
    // A unit cube with its top face missing.
    let obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
               f 1 4 3 2\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
    write(&dir, "open.obj", obj);
    let text = sphere_scene().replace(
        r#"shape = { type = "sphere", radius = 0.035 }"#,
        r#"shape = { type = "mesh", file = "open.obj", scale = 0.05 }"#,
    );
    let p = write(&dir, "open.toml", &text);
    assert_input_error(&["check-scene", p.to_str().unwrap()], &["open.obj", "mesh is open"]);
}

#[test]
fn nan_in_a_pose_names_the_field() {
    let dir = temp_dir("nan");
    let text = sphere_scene()
        .replace("object_pose = { position = [0.0, 0.0, 0.09] }", "object_pose = { position = [nan, 0.0, 0.09] }");
    let p = write(&dir, "nan.toml", &text);
    assert_input_error(
        &["check-scene", p.to_str().unwrap()],
        &["nan.toml", "start.object_pose.position", "not a finite number"],
    );
}

#[test]
fn inverted_joint_limits_name_the_hand_file_and_joint() {
    let dir = temp_dir("limits");
    let hand = thesis4().replace("[0.0, 1.9]", "[1.9, 0.0]");
    write(&dir, "hand.toml", &hand);
    let text = sphere_scene().replace(r#"hand = "thesis4""#, r#"hand = "hand.toml""#);
    let p = write(&dir, "limits.toml", &text);
    assert_input_error(&["check-scene", p.to_str().unwrap()], &["hand.toml", "ring.finger.limits[2]", "inverted"]);
}

/// Four contacts bunched on one side of the sphere: no force closure.
fn one_sided_scene() -> String {
    let r = 0.035_f64;
    let points: Vec<String> = [(0.3_f64, 0.2_f64), (0.35, -0.2), (0.5, 0.1), (0.45, -0.05)]
        .iter()
        .enumerate()
        .map(|(f, (theta, phi))| {
            let p = [r * theta.sin() * phi.cos(), r * theta.sin() * phi.sin(), r * theta.cos()];
            format!("  {{ finger = {f}, point = [{}, {}, {}] }},", p[0], p[1], p[2])
        })
        .collect();
    sphere_scene().replacen("contacts = \"auto\"", &format!("contacts = [\n{}\n]", points.join("\n")), 1)
}

#[test]
fn start_grasp_not_force_closure_is_reported() {
    let dir = temp_dir("not-fc");
    let p = write(&dir, "notfc.toml", &one_sided_scene());
    let out = dex(&["check-scene", p.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stdout(&out).contains("force closure: NO"), "{}", stdout(&out));
    assert!(stderr(&out).contains("start: "), "{}", stderr(&out));
    // The planner refuses it too, before planning.
    assert_input_error(&["solve", p.to_str().unwrap(), "--time-limit", "5"], &["notfc.toml", "start:"]);
}

#[test]
fn bad_arguments_are_input_errors() {
    assert_input_error(&["solve", "sphere", "--alpha", "1.5"], &["--alpha"]);
    assert_input_error(&["check-scene", "no-such-scene"], &["no-such-scene", "no such scene"]);
    assert_input_error(
        &["solve", "sphere", "--time-limit", "nan"],
        &["--time-limit must be a positive number of seconds, got nan"],
    );
    assert_input_error(&["solve", "sphere", "--threads", "1000000"], &["--threads must be at most 256, got 1000000"]);
    assert_input_error(
        &["bench", "sphere", "--solve-threads", "100000", "--runs", "1"],
        &["--solve-threads must be at most 256, got 100000"],
    );
    // Values clap parses: its own message (with a usage hint), exit 2.
    let out = dex(&["solve", "sphere", "--guide", "bogus"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("'--guide <GUIDE>': unknown guide `bogus`, expected object_path or none"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn a_run_out_of_time_ends_with_statistics_and_exit_3() {
    // A millisecond: the limit passes before the graph can connect anything.
    let out = dex(&["solve", "sphere", "--seed", "4", "--time-limit", "0.001"]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(text.contains("no solution within limits") && text.contains("nodes generated"), "{text}");
    assert!(stderr(&out).contains("no solution within limits"));
}

#[test]
fn an_unreachable_goal_ends_the_solve_before_planning() {
    let dir = temp_dir("unreachable");
    let text = sphere_scene().replace(
        "object_pose = { position = [0.0, 0.0, 0.09], rpy = [3.141592653589793, 0.0, 0.0] }",
        "object_pose = { position = [0.0, 0.0, 0.5], rpy = [3.141592653589793, 0.0, 0.0] }",
    );
    let p = write(&dir, "far.toml", &text);
    // An `auto` grasp that does not exist is a planning failure (exit 3), found at once when a
    // finger's reach sphere misses the object.
    let started = std::time::Instant::now();
    let out = dex(&["solve", p.to_str().unwrap(), "--time-limit", "5"]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert!(stdout(&out).contains("goal: no grasp exists at this pose: finger 0 cannot reach"), "{}", stdout(&out));
    assert!(started.elapsed().as_secs_f64() < 4.0);
    let check = dex(&["check-scene", p.to_str().unwrap()]);
    assert_eq!(check.status.code(), Some(1), "{}", stderr(&check));
}

#[test]
fn a_three_finger_start_is_reported_as_unusable_by_check_scene() {
    // Valid as a grasp, but the planner starts with every finger on the object (GS_n).
    let dir = temp_dir("three");
    let contacts = "contacts = [ { finger = 0, point = [0.035, 0.0, 0.0] }, { finger = 1, point = [-0.0175, 0.0303, 0.0] }, { finger = 2, point = [-0.0175, -0.0303, 0.0] } ]";
    let p = write(&dir, "three.toml", &sphere_scene().replacen("contacts = \"auto\"", contacts, 1));
    let out = dex(&["check-scene", p.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", stdout(&out));
    assert!(
        stderr(&out).contains("start: the planner starts and ends with every finger on the object"),
        "{}",
        stderr(&out)
    );
}

/// The bundled hand's text.
fn thesis4() -> String {
    std::fs::read_to_string(root().join("scenes/hands/thesis4.toml")).unwrap()
}

/// Writes `hand` as `hand.toml` and a sphere scene using it into `dir`; the scene's path.
fn scene_with_hand(dir: &Path, hand: &str) -> String {
    write(dir, "hand.toml", hand);
    let text = sphere_scene().replace(r#"hand = "thesis4""#, r#"hand = "hand.toml""#);
    write(dir, "scene.toml", &text).to_str().unwrap().to_string()
}

/// A sphere scene with `from` replaced by `to`, written into `dir`; its path.
fn sphere_with(dir: &Path, from: &str, to: &str) -> String {
    let text = sphere_scene();
    assert!(text.contains(from), "{from}");
    write(dir, "scene.toml", &text.replacen(from, to, 1)).to_str().unwrap().to_string()
}

const SPHERE_SHAPE: &str = r#"shape = { type = "sphere", radius = 0.035 }"#;

// Class 5: numbers that made the program panic.

#[test]
fn a_huge_time_limit_is_refused_on_the_command_line_and_in_a_scene() {
    assert_input_error(
        &["solve", "sphere", "--time-limit", "1e20"],
        &["error: --time-limit must be at most 1e6 seconds (about 11.6 days), got 1e20"],
    );
    assert_input_error(
        &["bench", "sphere", "--time-limit", "1e20", "--runs", "1"],
        &["--time-limit must be at most 1e6"],
    );
    let dir = temp_dir("time-limit");
    let p = sphere_with(dir.path(), "time_limit = 60.0", "time_limit = 1e20");
    assert_input_error(
        &["check-scene", &p],
        &["scene.toml: field `planner.time_limit`: must be at most 1e6 seconds (about 11.6 days), got 1e20"],
    );
}

#[test]
fn unbounded_joint_limits_name_the_joint() {
    let dir = temp_dir("joint-limits");
    let p = scene_with_hand(dir.path(), &thesis4().replace("[-0.6, 0.6]", "[-1e308, 1e308]"));
    assert_input_error(
        &["check-scene", &p],
        &["hand.toml: field `ring.finger.limits[0][0]`: must be an angle (rad) in [-12.566370614359172, 12.566370614359172], got -1e308"],
    );
}

// Class 6: one number that asked for unbounded memory.

#[test]
fn an_infinite_or_huge_length_is_refused_naming_the_field() {
    let dir = temp_dir("lengths");
    let p = scene_with_hand(dir.path(), &thesis4().replace("[0.0, 0.06, 0.05]", "[0.0, 1e308, 0.05]"));
    assert_input_error(
        &["check-scene", &p],
        &["hand.toml: field `ring.finger.lengths[1]`: must be a length (m) in [1e-6, 10], got 1e308"],
    );
    let chain = r#"
name = "chain"
[palm]
shape = { type = "cylinder", radius = 0.05, half_height = 0.005 }
[ring]
count = 3
radius = 0.045
height = 0.012
[ring.finger]
kind = "chain"
joints = [ { axis = [0.0, 1.0, 0.0], limits = [-1.0, 1.0] } ]
links = [ { a = [0.0, 0.0, 0.0], b = [0.05, 0.0, 0.0], radius = 0.005 } ]
tip = [0.05, 0.0, 0.0]
tip_radius = inf
"#;
    let p = scene_with_hand(dir.path(), chain);
    assert_input_error(
        &["check-scene", &p],
        &["hand.toml: field `ring.finger.tip_radius`: is inf, not a finite number"],
    );
    let p = scene_with_hand(dir.path(), &chain.replace("tip_radius = inf", "tip_radius = 1e308"));
    assert_input_error(
        &["check-scene", &p],
        &["hand.toml: field `ring.finger.tip_radius`: must be a length (m) in [0, 10], got 1e308"],
    );
}

#[test]
fn a_huge_finger_count_is_refused_before_any_finger_is_built() {
    let dir = temp_dir("count");
    let started = std::time::Instant::now();
    let p = scene_with_hand(dir.path(), &thesis4().replace("count = 4", "count = 1000000000000"));
    assert_input_error(
        &["check-scene", &p],
        &["hand.toml: field `ring.count`: the number of ring fingers: between 1 and 16, got 1000000000000"],
    );
    assert!(started.elapsed().as_secs() < 20, "{:?}", started.elapsed());
}

// Class 7: special files.

#[cfg(unix)]
#[test]
fn special_files_are_refused_naming_the_field_and_the_file() {
    let dir = temp_dir("special");
    let d = dir.path();
    let fifo = d.join("hand.fifo");
    assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let p = sphere_with(d, r#"hand = "thesis4""#, r#"hand = "hand.fifo""#);
    assert_input_error(
        &["check-scene", &p],
        &["scene.toml: field `hand`: ", "hand.fifo: the hand file is not a regular file (a FIFO)"],
    );
    let p = sphere_with(d, SPHERE_SHAPE, r#"shape = { type = "mesh", file = "/dev/zero" }"#);
    assert_input_error(&["check-scene", &p], &["field `object.shape.file`: /dev/zero: mesh: no file extension"]);
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.obj")).unwrap();
    let p = sphere_with(d, SPHERE_SHAPE, r#"shape = { type = "mesh", file = "zero.obj" }"#);
    assert_input_error(
        &["check-scene", &p],
        &["scene.toml: field `object.shape.file`: ", "zero.obj: the mesh is not a regular file (a device)"],
    );
    assert_input_error(
        &["check-scene", "/dev/null"],
        &["error: /dev/null: the scene is not a regular file (a device)"],
    );
    let fifo_scene = d.join("scene.fifo");
    assert!(std::process::Command::new("mkfifo").arg(&fifo_scene).status().unwrap().success());
    assert_input_error(
        &["solve", fifo_scene.to_str().unwrap()],
        &["scene.fifo: the scene is not a regular file (a FIFO)"],
    );
}

#[test]
fn an_empty_or_directory_hand_names_the_field() {
    let dir = temp_dir("hand-dir");
    let d = dir.path();
    let p = sphere_with(d, r#"hand = "thesis4""#, r#"hand = """#);
    assert_input_error(
        &["check-scene", &p],
        &["scene.toml: field `hand`: is empty; give a built-in hand name (thesis4) or a hand file"],
    );
    std::fs::create_dir(d.join("hands")).unwrap();
    let p = sphere_with(d, r#"hand = "thesis4""#, r#"hand = "hands""#);
    assert_input_error(
        &["check-scene", &p],
        &["scene.toml: field `hand`: ", "hands: the hand file is not a regular file (a directory)"],
    );
    assert_input_error(&["check-scene", ""], &["error: the scene name is empty"]);
}

// Class 8: writing outside the working directory.

#[test]
fn a_scene_name_with_a_path_is_written_as_a_safe_name_in_the_current_directory() {
    let dir = temp_dir("names");
    let work = dir.path().join("work");
    std::fs::create_dir(&work).unwrap();
    for (name, file) in [("../x", "_x.json"), ("/abs/x", "_abs_x.json")] {
        let p = sphere_with(dir.path(), r#"name = "sphere""#, &format!("name = {name:?}"));
        let args = ["solve", &p, "--seed", "1", "--time-limit", "20", "--reproducible"];
        let o = dex_in(&work, &args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert!(work.join(file).is_file(), "{file} in the working directory: {}", stdout(&o));
        assert!(!dir.path().join("x.json").exists());
        // Solving again says that the file is replaced.
        let again = dex_in(&work, &args);
        assert!(stderr(&again).contains(&format!("note: {file} exists and will be replaced")), "{}", stderr(&again));
    }
    assert_eq!(std::fs::read_dir(&work).unwrap().count(), 2);
}

#[test]
fn an_unwritable_out_fails_before_the_solve() {
    let dir = temp_dir("out");
    let missing = dir.path().join("no/such/dir/t.json");
    let out = dex(&["solve", "sphere", "--out", missing.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(err.starts_with(&format!("error: --out {}: cannot write: ", missing.display())), "{err}");
    assert!(stdout(&out).is_empty(), "the solve ran: {}", stdout(&out));
    assert_input_error(
        &["solve", "sphere", "--out", dir.path().to_str().unwrap()],
        &["--out ", "exists and is not a regular file"],
    );
    let csv = dir.path().join("no/runs.csv");
    let out = dex(&["bench", "sphere", "--runs", "1", "--csv", csv.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).starts_with(&format!("error: --csv {}: cannot write: ", csv.display())), "{}", stderr(&out));
    assert!(stdout(&out).is_empty(), "the bench ran: {}", stdout(&out));
    // Nothing is left where the check looked.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

// Class 9: bench.

#[test]
fn bench_seeds_cannot_overflow() {
    assert_input_error(
        &["bench", "sphere", "--seed-base", "18446744073709551615", "--runs", "2"],
        &["error: --seed-base and --runs: seeds 18446744073709551615 + 2 runs pass the largest seed, 18446744073709551615"],
    );
}

#[cfg(unix)]
#[test]
fn ctrl_c_stops_bench_with_the_finished_runs_statistics_and_exit_3() {
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_dex"))
        .args(["bench", "sphere", "--runs", "100000", "--time-limit", "30"])
        .current_dir(root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_secs(4));
    let sent = std::process::Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(sent.success());
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(err.contains("error: interrupted after ") && err.contains(" finished runs"), "{err}");
    let finished: usize = err.split("after ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    if finished > 0 {
        assert!(
            stdout(&out).contains(&format!("sphere [gsn, scene's alpha]: {finished} runs (seeds 0..")),
            "{}",
            stdout(&out)
        );
    }
}

// Class 10: messages that did not name the field or printed 309 digits.

#[test]
fn huge_sizes_name_their_field_and_print_readably() {
    let dir = temp_dir("huge");
    let d = dir.path();
    let p = sphere_with(d, SPHERE_SHAPE, r#"shape = { type = "sphere", radius = 1e308 }"#);
    assert_input_error(
        &["check-scene", &p],
        &["scene.toml: field `object.shape.radius`: must be a length (m) in [1e-6, 10], got 1e308"],
    );
    let p = sphere_with(d, SPHERE_SHAPE, r#"shape = { type = "box", half_extents = [1e308, 0.02, 0.02] }"#);
    let out = dex(&["check-scene", &p]);
    let err = stderr(&out);
    assert!(err.len() < 200, "{err}");
    assert!(
        err.contains("field `object.shape.half_extents[0]`: must be a length (m) in [1e-6, 10], got 1e308"),
        "{err}"
    );
    std::fs::copy(root().join("scenes/meshes/bulb.obj"), d.join("bulb.obj")).unwrap();
    let p = sphere_with(d, SPHERE_SHAPE, r#"shape = { type = "mesh", file = "bulb.obj", scale = 1e300 }"#);
    assert_input_error(
        &["check-scene", &p],
        &["scene.toml: field `object.shape.scale`: must be a scale factor in [1e-6, 1e6], got 1e300"],
    );
    let p = sphere_with(d, SPHERE_SHAPE, r#"shape = { type = "mesh", file = "bulb.obj", scale = 1000.0 }"#);
    assert_input_error(
        &["check-scene", &p],
        &[
            "field `object.shape.scale`: ",
            "bulb.obj scaled by 1000 has a bounding radius of ",
            " m, outside [1e-6, 10] m",
        ],
    );
}

#[test]
fn a_tiny_object_for_its_hand_is_refused() {
    let dir = temp_dir("tiny");
    let p = sphere_with(dir.path(), SPHERE_SHAPE, r#"shape = { type = "sphere", radius = 0.001 }"#);
    assert_input_error(
        &["check-scene", &p],
        &["field `object.shape`: the object (radius ", "is too small for hand `thesis4`", "at most 40 object radii"],
    );
}

#[test]
fn quaternions_far_from_unit_norm_are_refused() {
    let dir = temp_dir("quaternion");
    let p = sphere_with(
        dir.path(),
        "object_pose = { position = [0.0, 0.0, 0.09] }",
        "object_pose = { position = [0.0, 0.0, 0.09], quaternion = [0.0, 0.0, 0.0, 0.0] }",
    );
    assert_input_error(
        &["check-scene", &p],
        &["field `start.object_pose.quaternion`: must have unit norm (within 0.001), has norm 0"],
    );
}
