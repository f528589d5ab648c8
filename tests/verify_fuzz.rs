//! Seeded mutation fuzzing of `dex verify`'s library entry: a valid 20-waypoint trajectory
//! (the sphere, seed 0) mutated one to three times per case (numbers to ±1e308, 0, negated,
//! scaled, nudged or huge integers; fields removed or added; arrays cut, emptied or grown;
//! quaternions zeroed or scaled; indices pushed out of range; strings changed), then parsed
//! and verified. Every case must finish within [`CASE_TIME_LIMIT`] without a panic; every
//! case that a small independent check in this file finds invalid (a non-finite, huge or
//! non-unit value, an index out of range, a bad name, sizes that disagree, a joint or link
//! moved so that rule 9 cannot hold, the object moved by a millimetre) must be rejected.
//!
//! A bounded slice runs with the other tests. The long form:
//! `DEXCORE_FUZZ_CASES=1000000 cargo test --release --test integration verify_fuzz -- --ignored --nocapture`
//! (`DEXCORE_FUZZ_SEED` changes the stream; `DEXCORE_FUZZ_SECONDS` stops it earlier, after
//! that long, reporting how many cases ran).

use std::sync::mpsc;
use std::time::{Duration, Instant};

use dexcore::trajectory::format::{PoseJson, TrajectoryFile};
use dexcore::trajectory::{parse, verify, Rule, Violation};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

use crate::verify_support::{texts, truncated};

/// The longest a case may take: a hang is a failure.
const CASE_TIME_LIMIT: Duration = Duration::from_secs(20);
/// Cases of the slice run by `cargo test`.
const DEFAULT_CASES: u64 = 300;
/// Waypoints of the fuzzed file.
const WAYPOINTS: usize = 20;

#[test]
fn mutated_trajectories_never_panic_hang_or_pass_when_invalid() {
    run(DEFAULT_CASES, 13);
}

#[test]
#[ignore = "long form: DEXCORE_FUZZ_CASES=N (see the module doc)"]
fn mutated_trajectories_long_form() {
    let cases = std::env::var("DEXCORE_FUZZ_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(100_000);
    let seed = std::env::var("DEXCORE_FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(2007);
    let seconds = std::env::var("DEXCORE_FUZZ_SECONDS").ok().and_then(|s| s.parse().ok());
    run_for(cases, seed, seconds.map(Duration::from_secs));
}

/// What a mutation did, for the independent expectations.
struct Change {
    pointer: String,
    before: Option<f64>,
    after: Option<f64>,
}

/// The fuzzed file with its meshes held apart: the meshes hold nearly all of its text, so
/// each case clones and prints only the rest (and the one mesh it mutates, if any).
struct Base {
    skeleton: Value,
    meshes: Vec<(String, Value, String)>,
}

impl Base {
    fn new(mut v: Value) -> Base {
        let mut pointers = Vec::new();
        collect(&v, String::new(), &mut pointers);
        let mut meshes = Vec::new();
        for p in pointers.into_iter().filter(|p| p.ends_with("/mesh")) {
            let mesh = std::mem::replace(v.pointer_mut(&p).unwrap(), json!(format!("@MESH{}@", meshes.len())));
            let text = mesh.to_string();
            meshes.push((p, mesh, text));
        }
        Base { skeleton: v, meshes }
    }

    /// The whole file's value (for the pointers).
    fn whole(&self) -> Value {
        let mut v = self.skeleton.clone();
        for (p, mesh, _) in &self.meshes {
            *v.pointer_mut(p).unwrap() = mesh.clone();
        }
        v
    }

    /// The text of the file after `mutations`, applied to the skeleton or to a copy of the mesh
    /// their pointer lies in.
    fn mutated(&self, pointers: &Pointers, rng: &mut ChaCha8Rng) -> (String, Vec<Change>) {
        let mut skeleton = self.skeleton.clone();
        let mut meshes: Vec<Option<Value>> = vec![None; self.meshes.len()];
        let mut changes = Vec::new();
        for _ in 0..rng.random_range(1..=3) {
            let pointer = pointers.pick(rng).to_string();
            let inside =
                self.meshes.iter().position(|(p, _, _)| pointer.starts_with(&format!("{p}/")) || pointer == *p);
            let change = match inside {
                Some(k) if pointer != self.meshes[k].0 => {
                    let mesh = meshes[k].get_or_insert_with(|| self.meshes[k].1.clone());
                    let mut c = mutate(mesh, &pointer[self.meshes[k].0.len()..], rng);
                    c.pointer = pointer;
                    c
                }
                _ => mutate(&mut skeleton, &pointer, rng),
            };
            changes.push(change);
        }
        let mut text = skeleton.to_string();
        for (k, (_, _, base_text)) in self.meshes.iter().enumerate() {
            let placeholder = format!("\"@MESH{k}@\"");
            if text.contains(&placeholder) {
                let mesh_text = meshes[k].as_ref().map_or_else(|| base_text.clone(), Value::to_string);
                text = text.replace(&placeholder, &mesh_text);
            }
        }
        (text, changes)
    }
}

fn run(cases: u64, seed: u64) {
    run_for(cases, seed, None);
}

/// Runs `cases` cases from `seed`, or fewer when `budget` runs out first.
fn run_for(cases: u64, seed: u64, budget: Option<Duration>) {
    let base = Base::new(truncated(WAYPOINTS));
    let whole = base.whole();
    assert!(verify(&parse(&whole.to_string()).unwrap()).is_empty(), "the fuzzed file must start valid");
    let pointers = Pointers::of(&whole);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let started = Instant::now();
    let (mut parsed, mut rejected, mut internal) = (0u64, 0u64, 0u64);
    let mut slowest = Duration::ZERO;
    let mut done = 0;
    for case in 0..cases {
        if budget.is_some_and(|b| started.elapsed() > b) {
            break;
        }
        done = case + 1;
        if case > 0 && case % 10_000 == 0 {
            println!("verify fuzz: {case} cases, {:.0} s", started.elapsed().as_secs_f64());
        }
        let (text, changes) = base.mutated(&pointers, &mut rng);
        let t0 = Instant::now();
        let outcome = verify_bounded(text);
        slowest = slowest.max(t0.elapsed());
        let what =
            || changes.iter().map(|c| format!("{} {:?} -> {:?}", c.pointer, c.before, c.after)).collect::<Vec<_>>();
        let Some(result) = outcome else { panic!("case {case} (seed {seed}): over {CASE_TIME_LIMIT:?}: {:?}", what()) };
        let violations = match result {
            Err(panic) => panic!("case {case} (seed {seed}): panic {panic}: {:?}", what()),
            Ok(None) => continue, // not parsed: an exit 2, by design
            Ok(Some(parsed_and_checked)) => parsed_and_checked,
        };
        let (file, violations) = violations;
        parsed += 1;
        rejected += u64::from(!violations.is_empty());
        internal += u64::from(violations.iter().any(|v| v.message.starts_with("the check failed")));
        if let Some(reason) = structurally_invalid(&file) {
            assert!(
                violations.iter().any(|v| matches!(v.rule, Rule::Structure | Rule::Kinematics)),
                "case {case} (seed {seed}): {reason}, but no structural violation: {:?} after {:?}",
                texts(&violations),
                what()
            );
        }
        if let Some(reason) = changes.iter().find_map(breaks_the_motion) {
            assert!(!violations.is_empty(), "case {case} (seed {seed}): {reason}, but valid: {:?}", what());
        }
    }
    println!(
        "verify fuzz: {done} cases (seed {seed}), {parsed} parsed, {rejected} rejected, {internal} with a failed check, slowest {slowest:?}, {:.1} s",
        started.elapsed().as_secs_f64()
    );
}

/// Parses and verifies on a worker thread: `None` past [`CASE_TIME_LIMIT`]; `Err` on a
/// panic; `Ok(None)` when the text does not parse.
type Outcome = Result<Option<(TrajectoryFile, Vec<Violation>)>, String>;

fn verify_bounded(text: String) -> Option<Outcome> {
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        let result = std::panic::catch_unwind(|| {
            parse(&text).ok().map(|f| {
                let v = verify(&f);
                (f, v)
            })
        })
        .map_err(|p| {
            p.downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default()
        });
        let _ = send.send(result);
    });
    receive.recv_timeout(CASE_TIME_LIMIT).ok()
}

/// JSON pointers of the fuzzed file, by region, so that the meshes' thousands of numbers do
/// not drown the waypoints.
struct Pointers {
    waypoints: Vec<String>,
    meshes: Vec<String>,
    rest: Vec<String>,
}

impl Pointers {
    fn of(v: &Value) -> Pointers {
        let mut all = Vec::new();
        collect(v, String::new(), &mut all);
        let (meshes, other): (Vec<String>, Vec<String>) = all.into_iter().partition(|p| p.contains("/mesh"));
        let (waypoints, rest) = other.into_iter().partition(|p| p.starts_with("/waypoints"));
        Pointers { waypoints, meshes, rest }
    }

    fn pick(&self, rng: &mut ChaCha8Rng) -> &str {
        let region = match rng.random_range(0..10) {
            0..=5 => &self.waypoints,
            6 => &self.meshes,
            _ => &self.rest,
        };
        &region[rng.random_range(0..region.len())]
    }
}

fn collect(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                collect(x, format!("{at}/{k}"), out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                collect(x, format!("{at}/{i}"), out);
            }
        }
        _ => {}
    }
    out.push(at);
}

/// Mutates the node at `pointer` in `v`.
fn mutate(v: &mut Value, pointer: &str, rng: &mut ChaCha8Rng) -> Change {
    let pointer = pointer.to_string();
    let Some(node) = v.pointer_mut(&pointer) else {
        return Change { pointer, before: None, after: None }; // removed by an earlier mutation
    };
    let before = node.as_f64();
    match node {
        Value::Number(_) => *node = number(before.unwrap_or(0.0), pointer.ends_with("finger"), rng),
        Value::String(s) => {
            *s = ["", "superglue", "transfer", "regrasp", "soft_finger", "point_friction", "dexcore-trajectory/2"]
                [rng.random_range(0..7)]
            .to_string();
        }
        Value::Bool(b) => *b = !*b,
        Value::Null => *node = json!(rng.random_range(0..6)),
        Value::Array(a) => array(a, pointer.ends_with("quaternion"), rng),
        Value::Object(o) => {
            let keys: Vec<String> = o.keys().cloned().collect();
            if rng.random_bool(0.8) && !keys.is_empty() {
                o.remove(&keys[rng.random_range(0..keys.len())]);
            } else {
                o.insert("t".into(), json!(rng.random_range(-1.0..1.0)));
            }
        }
    }
    Change { after: v.pointer(&pointer).and_then(Value::as_f64), pointer, before }
}

fn number(x: f64, is_index: bool, rng: &mut ChaCha8Rng) -> Value {
    match rng.random_range(0..14) {
        0 => json!(1e308),
        1 => json!(-1e308),
        2 => json!(0),
        3 => json!(-x),
        4 => json!(2.0 * x),
        5 => json!(x + rng.random_range(-1e-3..1e-3)),
        6 => json!(u64::MAX),
        7 => json!(-1),
        8 => json!(1e-320),
        9 => json!(1e6 + 1.0),
        10 => json!(x * (1.0 + 1e-5)),
        11 if is_index => json!(4 + rng.random_range(0..3)),
        12 => json!(x.round() + 1.0),
        _ => json!(x + rng.random_range(-0.1..0.1)),
    }
}

fn array(a: &mut Vec<Value>, quaternion: bool, rng: &mut ChaCha8Rng) {
    match rng.random_range(0..6) {
        0 if quaternion => *a = vec![json!(0.0); 4],
        1 if quaternion => a.iter_mut().for_each(|x| *x = json!(2.0 * x.as_f64().unwrap_or(0.0))),
        0 | 2 => {
            a.pop();
        }
        1 | 3 => {
            if let Some(x) = a.first().cloned() {
                a.push(x);
            }
        }
        4 => a.clear(),
        _ => a.reverse(),
    }
}

/// The independent recomputation of the format's number and index rules, on the parsed
/// file: why it is invalid, if it is.
fn structurally_invalid(f: &TrajectoryFile) -> Option<String> {
    let bounded = |x: f64| x.is_finite() && x.abs() <= 1e6;
    let pose_ok = |p: &PoseJson| {
        let norm = p.quaternion.iter().map(|x| x * x).sum::<f64>().sqrt();
        p.position.iter().all(|&x| bounded(x)) && p.quaternion.iter().all(|&x| bounded(x)) && (norm - 1.0).abs() <= 1e-6
    };
    let unit = |n: &[f64; 3]| (n.iter().map(|x| x * x).sum::<f64>().sqrt() - 1.0).abs() <= 1e-6;
    let mesh_ok = |m: &dexcore::trajectory::format::MeshJson| {
        !m.vertices.is_empty()
            && !m.triangles.is_empty()
            && m.vertices.iter().flatten().all(|&x| bounded(x))
            && m.triangles.iter().flatten().all(|&i| (i as usize) < m.vertices.len())
    };
    let n = f.fingers.len();
    let m = &f.contact_model;
    let checks: Vec<(bool, &str)> = vec![
        (f.format == "dexcore-trajectory/1" && f.solved, "format or solved"),
        (!f.waypoints.is_empty() && !f.segments.is_empty(), "empty"),
        (["point_friction", "soft_finger"].contains(&m.kind.as_str()), "contact kind"),
        (m.mu > 0.0 && m.mu.is_finite() && (3..=64).contains(&m.cone_edges), "mu or cone edges"),
        (m.torque_scale > 0.0 && m.mu_t >= 0.0, "torque scale or mu_t"),
        (pose_ok(&f.start.object_pose) && pose_ok(&f.goal.object_pose) && pose_ok(&f.palm.pose), "an end or palm pose"),
        (f.obstacles.iter().all(|o| pose_ok(&o.pose) && mesh_ok(&o.mesh)), "an obstacle"),
        (mesh_ok(&f.object.mesh) && mesh_ok(&f.palm.mesh) && f.object.centre.iter().all(|&x| bounded(x)), "a mesh"),
        (
            f.fingers.iter().all(|g| {
                g.tip_link < g.links.len()
                    && g.links.len() == g.joint_limits.len()
                    && g.links.iter().all(|l| mesh_ok(&l.mesh))
                    && g.joint_limits.iter().all(|l| bounded(l[0]) && bounded(l[1]) && l[0] <= l[1])
                    && bounded(g.tip_radius)
                    && g.tip_radius >= 0.0
            }),
            "a finger",
        ),
        (segments_ok(f), "segments"),
        (
            f.waypoints.iter().all(|w| {
                w.joints.len() == n
                    && w.link_poses.len() == n
                    && pose_ok(&w.object_pose)
                    && (0..n).all(|g| {
                        w.joints[g].len() == f.fingers[g].joint_limits.len()
                            && w.joints[g].iter().all(|&q| bounded(q))
                            && w.link_poses[g].len() == f.fingers[g].links.len()
                            && w.link_poses[g].iter().all(pose_ok)
                    })
                    && w.contacts.iter().all(|c| c.finger < n && unit(&c.normal) && c.point.iter().all(|&x| bounded(x)))
            }),
            "a waypoint",
        ),
        (f.waypoints.iter().all(|w| w.t.is_none()) || f.waypoints.iter().all(|w| w.t.is_some()), "time stamps"),
    ];
    checks.into_iter().find(|(ok, _)| !ok).map(|(_, why)| why.to_string())
}

fn segments_ok(f: &TrajectoryFile) -> bool {
    let mut next = 0;
    for s in &f.segments {
        let finger_ok = match (s.kind.as_str(), s.finger) {
            ("transfer", None) => true,
            ("regrasp", Some(g)) => g < f.fingers.len(),
            _ => false,
        };
        if !finger_ok || s.first != next || s.last < s.first {
            return false;
        }
        next = s.last + 1;
    }
    next == f.waypoints.len()
        && f.waypoints
            .iter()
            .enumerate()
            .all(|(i, w)| f.segments.get(w.segment).is_some_and(|s| (s.first..=s.last).contains(&i)))
}

/// Mutations that no valid motion survives: a joint value moved (rule 9 ties it to its
/// link's pose, which did not move), a link moved (rule 9), the object moved by a millimetre
/// or more (its contacts leave the tips, rules 3-4, or it moves in a regrasp, rule 7).
fn breaks_the_motion(c: &Change) -> Option<String> {
    let (Some(before), Some(after)) = (c.before, c.after) else { return None };
    let moved = (after - before).abs();
    let parts: Vec<&str> = c.pointer.split('/').collect();
    let rule = match parts.as_slice() {
        ["", "waypoints", _, "joints", _, _] if moved >= 1e-4 => "a joint value moved",
        ["", "waypoints", _, "link_poses", _, _, "position", _] if moved >= 1e-5 => "a link moved",
        ["", "waypoints", _, "object_pose", "position", _] if moved >= 1e-3 => "the object moved",
        _ => return None,
    };
    Some(format!("{rule} by {moved:.1e}"))
}
