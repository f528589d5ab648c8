//! Rolling contacts (thesis chapter 5) end to end: `dex solve` on the table 5.1 scenes,
//! every trajectory re-checked by the verifier, and the verifier's rolling rules (rule 6 with
//! `"rolling": true`) rejecting corrupted files for the right reason.

use std::sync::OnceLock;

use dexcore::trajectory::{verify, Rule, TrajectoryFile, Violation};

use crate::common::{self, dex, load, stdout};

/// Solves bundled scene `scene` with `seed` (20 s at most).
fn solve(scene: &str, seed: u64, name: &str) -> Option<std::path::PathBuf> {
    common::solve(scene, seed, 20, name)
}

/// The largest displacement of a contact point (object frame) between consecutive
/// waypoints of a transfer, and the total over the file.
fn rolled(f: &TrajectoryFile) -> (f64, f64) {
    let (mut most, mut total) = (0.0_f64, 0.0);
    for s in f.segments.iter().filter(|s| s.kind == "transfer") {
        for i in s.first + 1..=s.last {
            for c in &f.waypoints[i].contacts {
                let b =
                    f.waypoints[i - 1].contacts.iter().find(|b| b.finger == c.finger).expect("the same fingers hold");
                let d = (0..3).map(|k| (c.point[k] - b.point[k]).powi(2)).sum::<f64>().sqrt();
                most = most.max(d);
                total += d;
            }
        }
    }
    (most, total)
}

fn messages(v: &[Violation]) -> Vec<String> {
    v.iter().map(ToString::to_string).collect()
}

#[test]
fn sphere_rolling_is_solved_over_seeds_and_every_trajectory_verifies_with_rolling_contacts() {
    let mut solved = 0;
    for seed in 0..4 {
        let Some(path) = solve("sphere_rolling", seed, &format!("roll-sphere-{seed}")) else { continue };
        solved += 1;
        let o = dex(&["verify", path.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "seed {seed}: {}", stdout(&o));
        let f = load(&path);
        assert!(f.contact_model.rolling, "the file says the contacts roll");
        assert!(verify(&f).is_empty());
        // The contacts do roll: they move on the object along the transfers, continuously.
        let (most, total) = rolled(&f);
        assert!(total > 1e-3 && most > 0.0, "seed {seed}: contacts moved {total} m in all");
        assert!(
            most <= dexcore::contact::rolling::ROLLING_CONTACT_STEP + 1e-12,
            "seed {seed}: a contact stepped {most} m"
        );
    }
    assert!(solved >= 3, "solved {solved}/4 seeds within 20 s");
}

#[test]
fn box_rolling_is_solved_and_verifies() {
    let path = solve("box_rolling", 1, "roll-box").expect("box_rolling seed 1 solves");
    let o = dex(&["verify", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    let f = load(&path);
    assert!(f.contact_model.rolling && rolled(&f).1 > 1e-4);
}

#[test]
fn the_same_rolling_scene_and_seed_give_the_same_file_byte_for_byte() {
    let a = solve("sphere_rolling", 2, "roll-det-a").expect("seed 2 solves");
    let b = solve("sphere_rolling", 2, "roll-det-b").expect("seed 2 solves");
    assert!(std::fs::read(a).unwrap() == std::fs::read(b).unwrap(), "files differ");
}

/// A rolling solution's first segments up to and including its first transfer whose
/// contacts move, the goal moved to where they end.
fn fixture() -> &'static TrajectoryFile {
    static FILE: OnceLock<TrajectoryFile> = OnceLock::new();
    FILE.get_or_init(|| {
        let mut f = load(&solve("sphere_rolling", 0, "roll-fixture").expect("seed 0 solves"));
        let keep =
            f.segments.iter().position(|s| s.kind == "transfer" && s.last - s.first >= 10).expect("a long transfer")
                + 1;
        let last = f.segments[keep - 1].last;
        f.segments.truncate(keep);
        f.waypoints.truncate(last + 1);
        f.goal.object_pose = f.waypoints[last].object_pose;
        f.goal.contacts = None;
        f
    })
}

/// The middle waypoint of the fixture's transfer.
fn mid_transfer(f: &TrajectoryFile) -> usize {
    let s = f.segments.last().unwrap();
    (s.first + s.last) / 2
}

#[test]
fn the_rolling_fixture_is_valid_and_its_contacts_move() {
    let f = fixture();
    let v = verify(f);
    assert!(v.is_empty(), "{:?}", messages(&v));
    let w = mid_transfer(f);
    assert_ne!(f.waypoints[w].contacts[0].point, f.waypoints[w - 1].contacts[0].point);
}

#[test]
fn a_jump_of_a_rolling_contact_breaks_rule_6_and_says_so() {
    let mut f = fixture().clone();
    let w = mid_transfer(&f);
    // 3 mm along the surface's tangent at the contact, so that only the jump is wrong on the
    // object side (the tip then no longer touches there either: rule 4 too).
    let c = &mut f.waypoints[w].contacts[0];
    let n = c.normal;
    let t = if n[0].abs() < 0.9 { [0.0, -n[2], n[1]] } else { [-n[2], 0.0, n[0]] };
    let norm = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
    for (p, t) in c.point.iter_mut().zip(t) {
        *p += 3e-3 * t / norm;
    }
    let v = verify(&f);
    let jumps: Vec<&Violation> = v.iter().filter(|v| v.rule == Rule::Transfer && v.message.contains("jumps")).collect();
    assert!(!jumps.is_empty(), "{:?}", messages(&v));
    let m = jumps[0].to_string();
    assert!(
        m.contains(&format!("waypoint {w}"))
            && m.contains("finger")
            && m.contains("rolling contact")
            && m.contains("on the object"),
        "{m}"
    );
    assert!(jumps[0].amount.unwrap() > 2.9e-3);
}

#[test]
fn a_file_whose_fingertips_slide_under_fixed_contacts_breaks_rule_6_once_it_claims_rolling() {
    // The model without rolling: each contact fixed on the object, each fingertip centre kept
    // at the contact plus the radius along the normal while the finger turns, so the
    // fingertip slides under the contact. Valid as it is; claiming rolling, it slips.
    let path = solve("sphere", 1, "roll-slide").expect("sphere seed 1 solves");
    let mut f = load(&path);
    assert!(!f.contact_model.rolling && verify(&f).is_empty());
    f.contact_model.rolling = true;
    let v = verify(&f);
    let slips: Vec<&Violation> = v.iter().filter(|v| v.rule == Rule::Transfer && v.message.contains("slips")).collect();
    assert!(!slips.is_empty(), "{:?}", messages(&v));
    assert!(slips.iter().all(|v| v.amount.unwrap() > dexcore::trajectory::verify::MAX_ROLLING_SLIP));
    // Fixed contacts do not jump: slipping is the only fault.
    assert!(
        v.iter().all(|v| v.rule == Rule::Transfer && v.message.contains("slips")),
        "{:?}",
        messages(&v)[..3].to_vec()
    );
}

#[test]
fn without_rolling_moving_contacts_are_still_rejected() {
    let mut f = fixture().clone();
    f.contact_model.rolling = false;
    let v = verify(&f);
    let w = mid_transfer(&f);
    assert!(
        v.iter().any(|v| v.rule == Rule::Transfer
            && v.waypoint == Some(w)
            && v.message.contains("the grasp changes during a transfer")),
        "{:?}",
        messages(&v)
    );
    // And the field is written only when true: a file without it is read as not rolling.
    let text = serde_json::to_string(&f.contact_model).unwrap();
    assert!(!text.contains("rolling"), "{text}");
}
