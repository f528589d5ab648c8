//! `dex verify`'s rules 1-9 and the format's extensions, one corrupted file each: every test
//! asserts the exact rule and waypoint of the violation it causes.
//!
//! The fixture (verify_support) is a transfer over waypoints `0..regrasp_first()` and a
//! regrasp from there to `last()`.

use dexcore::trajectory::Rule;
use serde_json::{json, Value};

use crate::verify_support::{assert_valid, assert_violation, fixture, last, regrasp_first, truncated};

const TRANSFER_MIDDLE: usize = 8;
const REGRASP_MIDDLE: usize = 50;

fn fx() -> Value {
    fixture().clone()
}

#[test]
fn the_fixture_is_valid() {
    assert_valid(fixture());
}

#[test]
fn rule_1_a_goal_other_than_the_last_pose() {
    let mut v = fx();
    v["goal"]["object_pose"]["position"][0] = json!(0.001);
    assert_violation(&v, Rule::StartGoal, Some(last()), "differs from the goal");
}

#[test]
fn rule_1_explicit_start_contacts_not_matched() {
    let mut v = fx();
    let mut contacts = v["waypoints"][0]["contacts"].clone();
    contacts[0]["point"][0] = json!(contacts[0]["point"][0].as_f64().unwrap() + 1e-3);
    v["start"]["contacts"] = contacts;
    assert_violation(&v, Rule::StartGoal, Some(0), "start's explicit contacts");
}

#[test]
fn rule_2_a_joint_beyond_its_limit() {
    let mut v = fx();
    v["waypoints"][REGRASP_MIDDLE]["joints"][1][2] = json!(5.0);
    assert_violation(&v, Rule::JointLimits, Some(REGRASP_MIDDLE), "finger 1 joint 2 = 5");
}

#[test]
fn rule_3_a_link_inside_an_obstacle() {
    let mut v = fx();
    let mut obstacle = v["palm"].clone();
    obstacle["pose"] = v["waypoints"][REGRASP_MIDDLE]["link_poses"][2][1].clone();
    v["obstacles"] = json!([obstacle]);
    assert_violation(&v, Rule::Collision, Some(REGRASP_MIDDLE), "finger 2 link 1 touches obstacle 0");
}

#[test]
fn rule_3_a_holding_tip_away_from_the_object() {
    // The object moved 1 mm away from finger 1's tip, along the inward normal there.
    let mut v = truncated(regrasp_first() + 1);
    let w = &mut v["waypoints"][regrasp_first()];
    let f = |x: &Value| x.as_f64().unwrap();
    let q = &w["object_pose"]["quaternion"];
    let rotation =
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(f(&q[0]), f(&q[1]), f(&q[2]), f(&q[3])));
    let c = w["contacts"].as_array().unwrap().iter().find(|c| c["finger"] == 1).unwrap();
    let n = rotation * nalgebra::Vector3::new(f(&c["normal"][0]), f(&c["normal"][1]), f(&c["normal"][2]));
    for k in 0..3 {
        let x = f(&w["object_pose"]["position"][k]);
        w["object_pose"]["position"][k] = json!(x - 1e-3 * n[k]);
    }
    v["goal"]["object_pose"] = v["waypoints"][regrasp_first()]["object_pose"].clone();
    assert_violation(&v, Rule::Collision, Some(regrasp_first()), "finger 1 link 2 holds the object but is 1.0");
}

#[test]
fn rule_4_a_contact_point_off_its_tip() {
    let mut v = fx();
    let point = &mut v["waypoints"][REGRASP_MIDDLE]["contacts"][0]["point"];
    point[2] = json!(point[2].as_f64().unwrap() + 2e-3);
    assert_violation(&v, Rule::Contact, Some(REGRASP_MIDDLE), "from its tip surface");
}

#[test]
fn rule_4_normals_pointing_inward_without_tip_centres() {
    // Issue 13, class 3: without the optional tip centre, inward normals passed.
    let mut v = fx();
    for f in v["fingers"].as_array_mut().unwrap() {
        f.as_object_mut().unwrap().remove("tip_centre");
    }
    for w in v["waypoints"].as_array_mut().unwrap() {
        for c in w["contacts"].as_array_mut().unwrap() {
            if c["finger"] == 0 {
                let n: Vec<f64> = c["normal"].as_array().unwrap().iter().map(|x| -x.as_f64().unwrap()).collect();
                c["normal"] = json!(n);
            }
        }
    }
    for w in [0, REGRASP_MIDDLE, last()] {
        assert_violation(&v, Rule::Contact, Some(w), "finger 0 normal is 180.0 degrees from the object's outward");
    }
}

#[test]
fn rule_4_a_normal_tilted_past_45_degrees() {
    // Turned 50 degrees about a tangent: still unit, still outward-ish, but beyond 45.
    let mut v = fx();
    let c = &mut v["waypoints"][REGRASP_MIDDLE]["contacts"][0];
    let n: Vec<f64> = c["normal"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let t = {
        let a = [0.0, -n[2], n[1]];
        let l = (a[1] * a[1] + a[2] * a[2]).sqrt();
        [0.0, a[1] / l, a[2] / l]
    };
    let (s, co) = 50f64.to_radians().sin_cos();
    let tilted: Vec<f64> = (0..3).map(|k| n[k] * co + t[k] * s).collect();
    c["normal"] = json!(tilted);
    assert_violation(&v, Rule::Contact, Some(REGRASP_MIDDLE), "normal is 50.");
}

#[test]
fn rule_5_two_contacts_are_not_a_grasp() {
    let mut v = fx();
    v["waypoints"][TRANSFER_MIDDLE]["contacts"].as_array_mut().unwrap().truncate(2);
    assert_violation(&v, Rule::Stability, Some(TRANSFER_MIDDLE), "2 contacts, at least 3 needed");
}

#[test]
fn rule_5_three_contacts_on_one_side_are_not_force_closure() {
    // Every contact moved to finger 0's point and normal: three parallel cones.
    let mut v = fx();
    let contacts = v["waypoints"][REGRASP_MIDDLE]["contacts"].as_array_mut().unwrap();
    let first = contacts[0].clone();
    for c in contacts.iter_mut() {
        c["point"] = first["point"].clone();
        c["normal"] = first["normal"].clone();
    }
    assert_violation(&v, Rule::Stability, Some(REGRASP_MIDDLE), "not force closure");
}

#[test]
fn rule_6_a_contact_moved_during_a_transfer() {
    let mut v = fx();
    let point = &mut v["waypoints"][TRANSFER_MIDDLE]["contacts"][1]["point"];
    point[0] = json!(point[0].as_f64().unwrap() + 1e-4);
    assert_violation(&v, Rule::Transfer, Some(TRANSFER_MIDDLE), "the grasp changes during a transfer");
}

#[test]
fn rule_6_a_transfer_where_the_object_stands_still() {
    let mut v = fx();
    let pose = v["waypoints"][0]["object_pose"].clone();
    for w in 0..regrasp_first() {
        v["waypoints"][w]["object_pose"] = pose.clone();
    }
    assert_violation(&v, Rule::Transfer, Some(0), "the object does not move during a transfer");
}

#[test]
fn rule_6_rolling_a_contact_that_jumps() {
    let mut v = fx();
    v["contact_model"]["rolling"] = json!(true);
    let point = &mut v["waypoints"][TRANSFER_MIDDLE]["contacts"][1]["point"];
    point[0] = json!(point[0].as_f64().unwrap() + 2e-3);
    assert_violation(&v, Rule::Transfer, Some(TRANSFER_MIDDLE), "rolling contact jumps");
}

#[test]
fn rule_6_rolling_a_contact_that_slips() {
    // Fixed on the object while the fingertip turns under it: slipping, not rolling.
    let mut v = fx();
    v["contact_model"]["rolling"] = json!(true);
    for w in [1, TRANSFER_MIDDLE, regrasp_first() - 1] {
        assert_violation(&v, Rule::Transfer, Some(w), "segment 0: finger 0 slips");
    }
}

#[test]
fn rule_7_the_object_moved_during_a_regrasp() {
    let mut v = fx();
    let p = &mut v["waypoints"][REGRASP_MIDDLE]["object_pose"]["position"];
    p[2] = json!(p[2].as_f64().unwrap() + 5e-4);
    assert_violation(&v, Rule::Regrasp, Some(REGRASP_MIDDLE), "the object moves during a regrasp");
}

#[test]
fn rule_7_a_second_finger_lets_go_during_a_regrasp() {
    let mut v = fx();
    let contacts = v["waypoints"][REGRASP_MIDDLE]["contacts"].as_array_mut().unwrap();
    contacts.retain(|c| c["finger"] != 0);
    assert_violation(&v, Rule::Regrasp, Some(REGRASP_MIDDLE), "a contact other than finger 2's changes");
}

#[test]
fn rule_7_a_regrasp_whose_finger_never_leaves() {
    let mut v = fx();
    let held = v["waypoints"][regrasp_first()]["contacts"].clone();
    for w in regrasp_first()..=last() {
        v["waypoints"][w]["contacts"] = held.clone();
    }
    assert_violation(&v, Rule::Regrasp, Some(regrasp_first()), "finger 2 never leaves the object");
}

#[test]
fn rule_7_a_finger_that_only_lifts_off_is_a_valid_regrasp() {
    // Fewer holding fingers: the file ends with finger 2 in the air, three holding.
    let v = truncated(regrasp_first() + 20);
    assert_valid(&v);
}

#[test]
fn rule_7_a_finger_that_only_lands_is_a_valid_regrasp() {
    // More holding fingers: the regrasp's second half alone, as a segment of its own.
    let mut v = fx();
    let keep = 60;
    let waypoints: Vec<Value> = v["waypoints"].as_array().unwrap()[keep..].to_vec();
    let n = waypoints.len();
    v["waypoints"] = json!(waypoints);
    // Time stamps count from the new first waypoint.
    let t0 = v["waypoints"][0]["t"].as_f64();
    for w in v["waypoints"].as_array_mut().unwrap() {
        w["segment"] = json!(0);
        if let (Some(t0), Some(t)) = (t0, w["t"].as_f64()) {
            w["t"] = json!(t - t0);
        }
    }
    v["segments"] = json!([{"kind": "regrasp", "first": 0, "last": n - 1, "finger": 2}]);
    v["start"]["object_pose"] = v["waypoints"][0]["object_pose"].clone();
    assert_valid(&v);
}

#[test]
fn rule_7_a_regrasp_finger_holding_at_neither_end() {
    let mut v = truncated(regrasp_first() + 20);
    let last = regrasp_first() + 19;
    v["waypoints"][regrasp_first()]["contacts"].as_array_mut().unwrap().retain(|c| c["finger"] != 2);
    assert_eq!(v["waypoints"][last]["contacts"].as_array().unwrap().len(), 3);
    assert_violation(&v, Rule::Regrasp, Some(regrasp_first()), "holds neither at the segment's start nor at its end");
}

#[test]
fn rule_8_skipped_waypoints() {
    let mut v = fx();
    let removed = 3;
    v["waypoints"].as_array_mut().unwrap().drain(TRANSFER_MIDDLE..TRANSFER_MIDDLE + removed);
    v["segments"][0]["last"] = json!(regrasp_first() - 1 - removed);
    v["segments"][1]["first"] = json!(regrasp_first() - removed);
    v["segments"][1]["last"] = json!(last() - removed);
    assert_violation(&v, Rule::Continuity, Some(TRANSFER_MIDDLE), "object turns");
}

/// The fixture with a time stamp of one second per waypoint and limits of 1 rad/s.
fn timed() -> Value {
    let mut v = fx();
    for (i, w) in v["waypoints"].as_array_mut().unwrap().iter_mut().enumerate() {
        w["t"] = json!(i as f64);
    }
    for f in v["fingers"].as_array_mut().unwrap() {
        f["velocity_limits"] = json!([1.0, 1.0, 1.0]);
    }
    v
}

#[test]
fn time_stamps_and_limits_that_hold_are_valid() {
    assert_valid(&timed());
}

#[test]
fn time_stamps_a_joint_faster_than_its_limit() {
    // Finger 2 moves in the regrasp: squeeze one step to a millisecond.
    let mut v = timed();
    let w = (regrasp_first() + 2..last())
        .find(|&w| {
            let step = |j: usize| {
                (v["waypoints"][w]["joints"][2][j].as_f64().unwrap()
                    - v["waypoints"][w - 1]["joints"][2][j].as_f64().unwrap())
                .abs()
            };
            (0..3).any(|j| step(j) > 0.005)
        })
        .expect("finger 2 moves");
    for k in w..=last() {
        v["waypoints"][k]["t"] = json!(k as f64 - 1.0 + 1e-3);
    }
    assert_violation(&v, Rule::Continuity, Some(w), "time stamps: finger 2 joint");
}

#[test]
fn time_stamps_that_do_not_increase() {
    let mut v = timed();
    v["waypoints"][REGRASP_MIDDLE]["t"] = json!(REGRASP_MIDDLE as f64 - 1.0);
    assert_violation(&v, Rule::Structure, Some(REGRASP_MIDDLE), "is not after the previous waypoint");
}

#[test]
fn time_stamps_on_some_waypoints_only() {
    let mut v = timed();
    v["waypoints"][REGRASP_MIDDLE].as_object_mut().unwrap().remove("t");
    assert_violation(&v, Rule::Structure, Some(REGRASP_MIDDLE), "t: no time stamp");
}

#[test]
fn velocity_limits_that_are_not_positive() {
    let mut v = timed();
    v["fingers"][1]["velocity_limits"][2] = json!(0.0);
    assert_violation(&v, Rule::Structure, None, "fingers[1].velocity_limits[2]");
}

#[test]
fn rule_9_a_joint_that_does_not_match_its_link() {
    let mut v = fx();
    let q = v["waypoints"][TRANSFER_MIDDLE]["joints"][2][0].as_f64().unwrap();
    v["waypoints"][TRANSFER_MIDDLE]["joints"][2][0] = json!(q + 0.01);
    assert_violation(&v, Rule::Kinematics, Some(TRANSFER_MIDDLE), "finger 2 link 0 is not where joint 0");
}

#[test]
fn rule_9_a_link_turning_at_half_its_joint_rate() {
    // Every change of finger 1's joint 0 doubled, its links left as they were: a revolute
    // joint turns its link by exactly the change in its value.
    let mut v = fx();
    let q0 = v["waypoints"][0]["joints"][1][0].as_f64().unwrap();
    for w in v["waypoints"].as_array_mut().unwrap() {
        let q = w["joints"][1][0].as_f64().unwrap();
        w["joints"][1][0] = json!(q0 + 2.0 * (q - q0));
    }
    assert_violation(&v, Rule::Kinematics, Some(TRANSFER_MIDDLE), "finger 1 link 0 is not where joint 0");
}
