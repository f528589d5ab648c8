//! One test per class of bad input: each gives a one-line error naming the file, the field
//! (or line and column) and the reason, a non-zero exit code, and no panic.

use crate::common::{dex, sphere_scene, stderr, stdout, temp_dir, write};

/// Asserts exit code 2, no panic, and every `needle` in the one-line message.
fn assert_input_error(args: &[&str], needles: &[&str]) {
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
    let hand = std::fs::read_to_string(crate::common::root().join("scenes/hands/thesis4.toml"))
        .unwrap()
        .replace("[0.0, 1.9]", "[1.9, 0.0]");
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
fn an_unreachable_goal_is_refused_before_planning() {
    let dir = temp_dir("unreachable");
    let text = sphere_scene().replace(
        "object_pose = { position = [0.0, 0.0, 0.09], rpy = [3.141592653589793, 0.0, 0.0] }",
        "object_pose = { position = [0.0, 0.0, 0.5], rpy = [3.141592653589793, 0.0, 0.0] }",
    );
    let p = write(&dir, "far.toml", &text);
    assert_input_error(&["solve", p.to_str().unwrap(), "--time-limit", "5"], &["far.toml", "goal:", "no valid grasp"]);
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
