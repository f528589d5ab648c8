//! Shared by the `verify_*` tests: one small valid trajectory (the bundled sphere, seed 0,
//! solved once), ways to corrupt it as JSON, and assertions on the exact rule and waypoint.

use std::process::Output;
use std::sync::OnceLock;

use dexcore::trajectory::{parse, verify, Rule, Violation};
use serde_json::Value;

use crate::common::{dex, stdout};

/// The sphere's seed-0 solution as JSON, cut to `waypoints` waypoints (the segment holding
/// the last one cut there), the goal moved to the last waypoint's pose.
pub fn truncated(waypoints: usize) -> Value {
    let mut v = solution().clone();
    let last = waypoints - 1;
    v["waypoints"].as_array_mut().unwrap().truncate(waypoints);
    let segments = v["segments"].as_array_mut().unwrap();
    segments.retain(|s| s["first"].as_u64().unwrap() as usize <= last);
    let cut = segments.last_mut().unwrap();
    cut["last"] = last.into();
    v["goal"]["object_pose"] = v["waypoints"][last]["object_pose"].clone();
    v["goal"].as_object_mut().unwrap().remove("contacts");
    v
}

/// The first two segments of the solution: a transfer over waypoints `0..regrasp_first()`,
/// then a regrasp up to `last()`.
pub fn fixture() -> &'static Value {
    static FILE: OnceLock<Value> = OnceLock::new();
    FILE.get_or_init(|| {
        let segments = solution()["segments"].as_array().unwrap();
        let kinds: Vec<&str> = segments[..2].iter().map(|s| s["kind"].as_str().unwrap()).collect();
        assert_eq!(kinds, ["transfer", "regrasp"], "the sphere's seed-0 solution starts differently");
        truncated(segments[1]["last"].as_u64().unwrap() as usize + 1)
    })
}

/// The fixture's first regrasp waypoint (the transfer ends just before it).
pub fn regrasp_first() -> usize {
    fixture()["segments"][1]["first"].as_u64().unwrap() as usize
}

/// The fixture's last waypoint.
pub fn last() -> usize {
    fixture()["waypoints"].as_array().unwrap().len() - 1
}

/// The whole seed-0 sphere solution, solved once in a temporary directory that is removed.
fn solution() -> &'static Value {
    static FILE: OnceLock<Value> = OnceLock::new();
    FILE.get_or_init(|| {
        let dir = tempfile::tempdir().expect("temp dir");
        let out = dir.path().join("sphere.json");
        let o = dex(&[
            "solve",
            "sphere",
            "--seed",
            "0",
            "--time-limit",
            "30",
            "--reproducible",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "dex solve: {}", stdout(&o));
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap()
    })
}

/// The violations of a JSON trajectory (which must parse).
pub fn violations(v: &Value) -> Vec<Violation> {
    let file = parse(&serde_json::to_string(v).unwrap()).expect("the corrupted file still parses");
    verify(&file)
}

/// Every violation as text, for failure messages.
pub fn texts(v: &[Violation]) -> Vec<String> {
    v.iter().map(ToString::to_string).collect()
}

/// Asserts that some violation has exactly `rule` at exactly `waypoint`, its message
/// containing `needle`; returns the violations.
pub fn assert_violation(v: &Value, rule: Rule, waypoint: Option<usize>, needle: &str) -> Vec<Violation> {
    let found = violations(v);
    assert!(
        found.iter().any(|x| x.rule == rule && x.waypoint == waypoint && x.message.contains(needle)),
        "no rule {} ({}) violation at {waypoint:?} containing `{needle}` among {:#?}",
        rule.number(),
        rule.name(),
        texts(&found[..found.len().min(12)])
    );
    found
}

/// Asserts that the file is valid.
pub fn assert_valid(v: &Value) {
    let found = violations(v);
    assert!(found.is_empty(), "{:#?}", texts(&found[..found.len().min(12)]));
}

/// Runs `dex verify` on the text, written to a temporary file that is removed.
pub fn dex_verify_text(text: &str) -> (Output, String) {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("t.json");
    std::fs::write(&path, text).unwrap();
    let o = dex(&["verify", path.to_str().unwrap()]);
    (o, path.display().to_string())
}
