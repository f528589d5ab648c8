//! Issue 13: files that fooled or crashed `dex verify`, one class per test, each now a
//! named structural violation (rule 0) at the right waypoint and field, or an exit 2 naming
//! the field; and the exit codes of `dex verify`.

use dexcore::trajectory::Rule;
use serde_json::{json, Value};

use crate::common::stdout;
use crate::verify_support::{assert_violation, dex_verify_text, fixture, last, regrasp_first, violations};

const W: usize = 50;

fn fx() -> Value {
    fixture().clone()
}

/// The three quaternion corruptions of the issue: zero, scaled by 2, and a huge component.
fn bad_quaternions(q: &Value) -> [(Value, &'static str); 3] {
    let scaled: Vec<f64> = q.as_array().unwrap().iter().map(|x| 2.0 * x.as_f64().unwrap()).collect();
    [(json!([0.0, 0.0, 0.0, 0.0]), "not 1"), (json!(scaled), "norm 2.0"), (json!([1e308, 0.0, 0.0, 0.0]), "beyond")]
}

#[test]
fn class_1_a_huge_coordinate_anywhere_is_rejected() {
    let cases: [(&str, Option<usize>, &str); 6] = [
        ("/waypoints/50/object_pose/position/1", Some(W), "object_pose.position[1]"),
        ("/waypoints/50/link_poses/1/2/position/0", Some(W), "link_poses[1][2].position[0]"),
        ("/palm/pose/position/2", None, "palm.pose.position[2]"),
        ("/start/object_pose/position/0", None, "start.object_pose.position[0]"),
        ("/goal/object_pose/position/0", None, "goal.object_pose.position[0]"),
        ("/object/mesh/vertices/7/1", None, "object.mesh.vertices[7][1]"),
    ];
    for (pointer, waypoint, field) in cases {
        for huge in [1e308, -1e308, 1e7] {
            let mut v = fx();
            *v.pointer_mut(pointer).unwrap() = json!(huge);
            assert_violation(&v, Rule::Structure, waypoint, &format!("{field}: {huge:e} is beyond"));
        }
    }
}

#[test]
fn class_1_and_5_a_quaternion_not_of_unit_norm_anywhere_is_rejected() {
    let cases: [(&str, Option<usize>, &str); 5] = [
        ("/waypoints/50/object_pose/quaternion", Some(W), "object_pose.quaternion"),
        ("/waypoints/50/link_poses/3/0/quaternion", Some(W), "link_poses[3][0].quaternion"),
        ("/palm/pose/quaternion", None, "palm.pose.quaternion"),
        ("/start/object_pose/quaternion", None, "start.object_pose.quaternion"),
        ("/goal/object_pose/quaternion", None, "goal.object_pose.quaternion"),
    ];
    for (pointer, waypoint, field) in cases {
        for (bad, reason) in bad_quaternions(fixture().pointer(pointer).unwrap()) {
            let mut v = fx();
            *v.pointer_mut(pointer).unwrap() = bad;
            let found = assert_violation(&v, Rule::Structure, waypoint, field);
            assert!(found.iter().any(|x| x.message.contains(reason)), "{pointer}: {found:?}");
            // Rejected before any geometry: nothing but structure.
            assert!(found.iter().all(|x| x.rule == Rule::Structure), "{pointer}: {found:?}");
        }
    }
}

#[test]
fn class_1_a_quaternion_off_unit_by_more_than_1e_6_is_rejected_not_renormalised() {
    let mut v = fx();
    let q = &mut v["waypoints"][W]["object_pose"]["quaternion"];
    let scaled: Vec<f64> = q.as_array().unwrap().iter().map(|x| x.as_f64().unwrap() * (1.0 + 3e-6)).collect();
    *q = json!(scaled);
    assert_violation(&v, Rule::Structure, Some(W), "object_pose.quaternion: the quaternion has norm 1.000003");
    // Within the tolerance it stands.
    let mut v = fx();
    let q = &mut v["waypoints"][W]["object_pose"]["quaternion"];
    let scaled: Vec<f64> = q.as_array().unwrap().iter().map(|x| x.as_f64().unwrap() * (1.0 + 1e-7)).collect();
    *q = json!(scaled);
    assert!(violations(&v).iter().all(|x| x.rule != Rule::Structure));
}

#[test]
fn class_1_a_normal_not_of_unit_norm_is_rejected() {
    let mut v = fx();
    v["waypoints"][W]["contacts"][1]["normal"] = json!([0.0, 0.0, 0.0]);
    assert_violation(&v, Rule::Structure, Some(W), "contacts[1].normal: the normal has norm 0");
}

#[test]
fn class_4_contact_model_values() {
    let cases: [(&str, Value, &str); 7] = [
        ("kind", json!("superglue"), "contact_model.kind: `superglue`"),
        ("mu", json!(-0.8), "contact_model.mu: -0.8 must be finite and > 0"),
        ("mu", json!(0.0), "contact_model.mu: 0 must be"),
        ("cone_edges", json!(1_000_000_000u64), "contact_model.cone_edges: 1000000000 is outside 3..=64"),
        ("cone_edges", json!(2), "contact_model.cone_edges: 2 is outside"),
        ("torque_scale", json!(0.0), "contact_model.torque_scale"),
        ("mu_t", json!(-1.0), "contact_model.mu_t"),
    ];
    for (field, value, needle) in cases {
        let mut v = fx();
        v["contact_model"][field] = value;
        assert_violation(&v, Rule::Structure, None, needle);
    }
}

#[test]
fn class_4_tip_link_out_of_range() {
    let mut v = fx();
    v["fingers"][1]["tip_link"] = json!(9);
    assert_violation(&v, Rule::Structure, None, "fingers[1].tip_link: link 9 does not exist (3 links)");
}

#[test]
fn indices_out_of_range() {
    let mut v = fx();
    v["waypoints"][W]["contacts"][0]["finger"] = json!(7);
    assert_violation(&v, Rule::Structure, Some(W), "contacts[0].finger: finger 7 does not exist");
    let mut v = fx();
    v["segments"][1]["finger"] = json!(4);
    assert_violation(&v, Rule::Structure, None, "segments[1].finger: finger 4 does not exist");
    let mut v = fx();
    v["waypoints"][W]["segment"] = json!(0);
    assert_violation(&v, Rule::Structure, Some(W), &format!("segment: segment 0 spans 0..={}", regrasp_first() - 1));
    let mut v = fx();
    v["object"]["mesh"]["triangles"][3][1] = json!(100_000);
    assert_violation(&v, Rule::Structure, None, "object.mesh.triangles[3]: vertex index 100000 out of range");
    let mut v = fx();
    let c = v["waypoints"][W]["contacts"][0].clone();
    v["waypoints"][W]["contacts"].as_array_mut().unwrap().push(c);
    assert_violation(&v, Rule::Structure, Some(W), "is listed twice");
}

#[test]
fn segment_messages_say_the_real_reason() {
    let mut v = fx();
    v["segments"][1]["last"] = json!(99_999);
    let found = assert_violation(
        &v,
        Rule::Structure,
        None,
        &format!("segments[1].last: 99999 is past the last waypoint ({})", last()),
    );
    assert!(found.iter().all(|x| !x.message.contains("should start")), "{found:?}");
    let mut v = fx();
    let first = regrasp_first();
    v["segments"][1]["first"] = json!(first + 1);
    assert_violation(
        &v,
        Rule::Structure,
        None,
        &format!("segments[1].first: {}, expected {first} (right after segment 0)", first + 1),
    );
    let mut v = fx();
    v["segments"][1]["kind"] = json!("teleport");
    assert_violation(&v, Rule::Structure, None, "segments[1].kind: `teleport`");
    let mut v = fx();
    v["segments"].as_array_mut().unwrap().pop();
    assert_violation(
        &v,
        Rule::Structure,
        None,
        &format!("the segments end at waypoint {}, the file has {}", regrasp_first() - 1, last() + 1),
    );
}

#[test]
fn exit_0_on_a_valid_file() {
    let (o, path) = dex_verify_text(&serde_json::to_string(fixture()).unwrap());
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    assert!(stdout(&o).contains(&format!("{path}: valid ({} waypoints, 2 segments)", last() + 1)), "{}", stdout(&o));
}

#[test]
fn exit_1_with_rule_and_waypoint_on_a_violation() {
    // Issue 13's example: a link position of 1e308.
    let mut v = fx();
    v["waypoints"][W]["link_poses"][0][1]["position"][0] = json!(1e308);
    let (o, _) = dex_verify_text(&serde_json::to_string(&v).unwrap());
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    let text = stdout(&o);
    assert!(
        text.contains("waypoint 50: rule 0 (structure): link_poses[0][1].position[0]: 1e308 is beyond the 1e6 bound"),
        "{text}"
    );
    assert!(!crate::common::stderr(&o).contains("panicked"), "{}", crate::common::stderr(&o));
}

#[test]
fn exit_2_naming_the_field_when_a_position_has_four_components() {
    let mut v = fx();
    v["waypoints"][3]["object_pose"]["position"] = json!([0.0, 0.0, 0.09, 1.0]);
    let (o, path) = dex_verify_text(&serde_json::to_string(&v).unwrap());
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    let err = crate::common::stderr(&o);
    assert!(err.contains(&format!("{path}:1:")), "{err}");
    assert!(err.contains("waypoints[3].object_pose.position: too many elements"), "{err}");
}

#[test]
fn exit_2_naming_the_field_of_a_wrong_type_or_missing_field() {
    let mut v = fx();
    v["waypoints"][5]["contacts"][1]["finger"] = json!(-1);
    let (o, _) = dex_verify_text(&serde_json::to_string_pretty(&v).unwrap());
    assert_eq!(o.status.code(), Some(2));
    let err = crate::common::stderr(&o);
    assert!(err.contains("waypoints[5].contacts[1].finger: invalid value: integer `-1`"), "{err}");
    let mut v = fx();
    v["waypoints"][6]["object_pose"].as_object_mut().unwrap().remove("quaternion");
    let (o, _) = dex_verify_text(&serde_json::to_string_pretty(&v).unwrap());
    assert_eq!(o.status.code(), Some(2));
    let err = crate::common::stderr(&o);
    assert!(err.contains("waypoints[6].object_pose: missing field `quaternion`"), "{err}");
}
