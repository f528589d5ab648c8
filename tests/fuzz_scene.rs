//! A seeded mutation fuzzer of scene and hand files: every bundled scene (`scenes/*.toml`)
//! and hand (`scenes/hands/*.toml`) is parsed into a tree, mutated (numbers made NaN, inf,
//! 1e308, 0, negative or huge integers; fields removed or added; arrays resized; quaternions
//! zeroed; strings made empty, `../x`, `/dev/zero`, a directory, a FIFO, a symlink to
//! `/dev/zero`; now and then the text itself cut or garbled) and loaded. Every case must end,
//! within [`CASE_BUDGET`], in a scene or an error naming the file and a field or a
//! line:column; a panic or a case over budget fails the test with the case's text.
//!
//! `cargo test` runs a bounded slice ([`SHORT_CASES`] cases, at most [`SHORT_BUDGET`]), with a
//! few valid mutants also passed to `dex check-scene` (exit 0, 1 or 2, never a panic). The
//! long form:
//!
//! ```text
//! DEXCORE_FUZZ_CASES=1000000 DEXCORE_FUZZ_SEED=1 \
//!     cargo test --release --test integration fuzz_scene -- --ignored --nocapture
//! ```
//!
//! runs that many cases (default 1,000,000) on `DEXCORE_FUZZ_THREADS` threads (default 1),
//! stopping early after `DEXCORE_FUZZ_SECONDS` if set; it prints the count run.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};

use dexcore::Scene;
use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::common::{root, temp_dir};

/// Longest one case may take: the largest object allowed builds in about 2 s alone; thirty
/// times that leaves room for a machine busy with other builds, and still catches a hang.
const CASE_BUDGET: Duration = Duration::from_secs(60);
/// Cases of the slice run by `cargo test`.
const SHORT_CASES: u64 = 3000;
/// Wall time of the slice run by `cargo test` (it stops at whichever comes first).
const SHORT_BUDGET: Duration = Duration::from_secs(6);
/// Valid mutants of the short slice also run through `dex check-scene`.
const SHORT_CHECK_SCENE: usize = 3;
/// In the long form, one case in this many valid ones is also run through `dex check-scene`.
const LONG_CHECK_SCENE_EVERY: u64 = 5000;

/// Cases between two progress lines on standard error.
const PROGRESS_EVERY: u64 = 50_000;

/// A TOML value as the fuzzer edits it; `Raw` is emitted verbatim (`nan`, `1e308`, ...).
#[derive(Clone, Debug)]
enum V {
    Bool(bool),
    Int(i64),
    Float(f64),
    Str(String),
    Arr(Vec<V>),
    Table(Vec<(String, V)>),
    Raw(String),
}

impl V {
    fn from_json(v: &serde_json::Value) -> V {
        use serde_json::Value as J;
        match v {
            J::Null => V::Raw("0".into()),
            J::Bool(b) => V::Bool(*b),
            J::Number(n) => n.as_i64().map_or_else(|| V::Float(n.as_f64().unwrap_or(0.0)), V::Int),
            J::String(s) => V::Str(s.clone()),
            J::Array(a) => V::Arr(a.iter().map(V::from_json).collect()),
            J::Object(o) => V::Table(o.iter().map(|(k, v)| (k.clone(), V::from_json(v))).collect()),
        }
    }

    /// The value as TOML (inline tables and arrays throughout).
    fn emit(&self, out: &mut String) {
        match self {
            V::Bool(b) => out.push_str(if *b { "true" } else { "false" }),
            V::Int(i) => out.push_str(&i.to_string()),
            V::Float(x) if x.is_finite() => out.push_str(&format!("{x:?}")),
            V::Float(_) => out.push_str("nan"),
            V::Str(s) => out.push_str(&serde_json::to_string(s).expect("a string encodes")),
            V::Raw(r) => out.push_str(r),
            V::Arr(a) => {
                out.push('[');
                for (i, v) in a.iter().enumerate() {
                    if i > 0 {
                        out.push_str(", ");
                    }
                    v.emit(out);
                }
                out.push(']');
            }
            V::Table(t) => {
                out.push('{');
                for (i, (k, v)) in t.iter().enumerate() {
                    out.push_str(if i > 0 { ", " } else { " " });
                    emit_key(k, out);
                    out.push_str(" = ");
                    v.emit(out);
                }
                out.push_str(" }");
            }
        }
    }

    /// A whole document: the top-level table as `key = value` lines.
    fn document(&self) -> String {
        let mut out = String::new();
        match self {
            V::Table(t) => {
                for (k, v) in t {
                    emit_key(k, &mut out);
                    out.push_str(" = ");
                    v.emit(&mut out);
                    out.push('\n');
                }
            }
            other => {
                out.push_str("value = ");
                other.emit(&mut out);
            }
        }
        out
    }

    /// Number of nodes (for picking one uniformly).
    fn size(&self) -> usize {
        1 + match self {
            V::Arr(a) => a.iter().map(V::size).sum(),
            V::Table(t) => t.iter().map(|(_, v)| v.size()).sum(),
            _ => 0,
        }
    }

    /// The `n`-th node in depth-first order.
    fn nth(&mut self, n: usize) -> &mut V {
        if n == 0 {
            return self;
        }
        let mut rest = n - 1;
        let children: Vec<&mut V> = match self {
            V::Arr(a) => a.iter_mut().collect(),
            V::Table(t) => t.iter_mut().map(|(_, v)| v).collect(),
            _ => unreachable!("node {n} of a leaf"),
        };
        for child in children {
            let size = child.size();
            if rest < size {
                return child.nth(rest);
            }
            rest -= size;
        }
        unreachable!("node {n} past the end")
    }
}

fn emit_key(k: &str, out: &mut String) {
    if !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
        out.push_str(k);
    } else {
        out.push_str(&serde_json::to_string(k).expect("a key encodes"));
    }
}

/// Numbers that have broken parsers and planners.
const NUMBERS: &[&str] = &[
    "nan",
    "-nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e300",
    "1e-300",
    "5e-324",
    "0",
    "0.0",
    "-0.0",
    "-1",
    "-0.5",
    "1",
    "2",
    "3",
    "16",
    "17",
    "64",
    "65",
    "1e6",
    "1e20",
    "1000000000000",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551615",
    "0.999999",
    "12.6",
];

/// Files and names that have broken readers, relative to the scene's directory.
const STRINGS: &[&str] = &[
    "",
    "../x",
    "/abs/x",
    "/dev/zero",
    "/dev/null",
    "zero.obj",
    "zero.toml",
    "pipe.obj",
    "pipe.toml",
    "adir",
    "adir.obj",
    "meshes/bulb.obj",
    "meshes/socket.obj",
    "hand.toml",
    "thesis4",
    "nohand",
    "auto",
    "none",
    "object_path",
    "grasp_first",
    "pose_first",
    "soft_finger",
    "point_friction",
    "path",
    "against_rolling",
    "chain",
    "abduction_flexion_flexion",
    "sphere",
    "box",
    "mesh",
    "torus",
    "cylinder",
    "capsule",
];

/// Keys worth adding where they are absent (valid elsewhere, or new).
const KEYS: &[&str] = &["quaternion", "rpy", "tolerance", "scale", "mu_t", "rolling", "node_limit", "colour"];

/// One random edit of `doc`.
fn mutate(doc: &mut V, rng: &mut ChaCha8Rng) {
    let n = rng.random_range(0..doc.size());
    let node = doc.nth(n);
    let pick = |rng: &mut ChaCha8Rng, list: &[&str]| list.choose(rng).expect("non-empty").to_string();
    match node {
        V::Int(_) | V::Float(_) | V::Bool(_) => {
            *node = match rng.random_range(0..10) {
                0 => V::Str(pick(rng, STRINGS)),
                1 => V::Arr(vec![]),
                2 => V::Float(rng.random_range(-2.0..2.0)),
                _ => V::Raw(pick(rng, NUMBERS)),
            }
        }
        V::Str(_) => {
            *node = match rng.random_range(0..12) {
                0 => V::Raw(pick(rng, NUMBERS)),
                1 => V::Str("x".repeat(rng.random_range(1..20_000))),
                _ => V::Str(pick(rng, STRINGS)),
            }
        }
        V::Arr(a) => match rng.random_range(0..7) {
            0 => a.clear(),
            1 if !a.is_empty() => {
                let i = rng.random_range(0..a.len());
                a.remove(i);
            }
            2 if !a.is_empty() => {
                let v = a[rng.random_range(0..a.len())].clone();
                for _ in 0..rng.random_range(1..4) {
                    a.push(v.clone());
                }
            }
            3 => a.push(V::Raw(pick(rng, NUMBERS))),
            // A quaternion, zero or near unit, in place of a 3- or 4-vector.
            4 => *node = quaternion(rng),
            5 => *node = V::Raw(pick(rng, NUMBERS)),
            _ => a.iter_mut().for_each(|v| *v = V::Raw(pick(rng, NUMBERS))),
        },
        V::Table(t) => match rng.random_range(0..6) {
            0 | 1 if !t.is_empty() => {
                let i = rng.random_range(0..t.len());
                t.remove(i);
            }
            2 => {
                let key = pick(rng, KEYS);
                t.retain(|(k, _)| *k != key);
                let value = if key == "quaternion" { quaternion(rng) } else { V::Raw(pick(rng, NUMBERS)) };
                t.push((key, value));
            }
            3 => *node = V::Str(pick(rng, STRINGS)),
            4 if !t.is_empty() => {
                let i = rng.random_range(0..t.len());
                t[i].1 = V::Table(vec![]);
            }
            _ => t.push(("unknown_key".into(), V::Int(1))),
        },
        V::Raw(_) => *node = V::Raw(pick(rng, NUMBERS)),
    }
}

/// A quaternion: zero, huge, off unit norm, or unit.
fn quaternion(rng: &mut ChaCha8Rng) -> V {
    let q: [&str; 4] = match rng.random_range(0..5) {
        0 => ["0.0", "0.0", "0.0", "0.0"],
        1 => ["1e308", "0.0", "0.0", "0.0"],
        2 => ["1.01", "0.0", "0.0", "0.0"],
        3 => ["nan", "0.0", "0.0", "1.0"],
        _ => ["0.7071", "0.7071", "0.0", "0.0"],
    };
    V::Arr(q.iter().map(|s| V::Raw((*s).to_string())).collect())
}

/// Text-level damage: cut the text, or overwrite a byte with TOML punctuation.
fn garble(text: &str, rng: &mut ChaCha8Rng) -> String {
    let mut bytes = text.as_bytes().to_vec();
    if bytes.is_empty() {
        return String::new();
    }
    let at = rng.random_range(0..bytes.len());
    if rng.random_bool(0.5) {
        bytes.truncate(at);
    } else {
        bytes[at] = *b"[]{}=,\"'#\n.x0".choose(rng).expect("non-empty");
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

/// The fuzzer's working directory: the bundled meshes and hand, and the special files the
/// mutated strings name (a FIFO, a directory, symlinks to `/dev/zero`).
struct Workspace {
    _guard: tempfile::TempDir,
    dir: PathBuf,
}

impl Workspace {
    fn new() -> Workspace {
        let guard = temp_dir("fuzz");
        let dir = guard.path().join("scenes");
        std::fs::create_dir_all(dir.join("meshes")).unwrap();
        std::fs::create_dir_all(dir.join("adir")).unwrap();
        std::fs::create_dir_all(dir.join("adir.obj")).unwrap();
        for mesh in ["bulb.obj", "socket.obj"] {
            std::fs::copy(root().join("scenes/meshes").join(mesh), dir.join("meshes").join(mesh)).unwrap();
        }
        std::fs::copy(root().join("scenes/hands/thesis4.toml"), dir.join("hand.toml")).unwrap();
        // The robot files the bundled adapters name, beside the mutated hand file.
        for robot in ["allegro.urdf", "allegro.xml"] {
            std::fs::copy(root().join("scenes/hands").join(robot), dir.join(robot)).unwrap();
        }
        #[cfg(unix)]
        {
            for link in ["zero.obj", "zero.toml"] {
                std::os::unix::fs::symlink("/dev/zero", dir.join(link)).unwrap();
            }
            for fifo in ["pipe.obj", "pipe.toml"] {
                let made = std::process::Command::new("mkfifo").arg(dir.join(fifo)).status();
                assert!(made.is_ok_and(|s| s.success()), "mkfifo");
            }
        }
        Workspace { _guard: guard, dir }
    }
}

/// An input to mutate: a scene, or a hand file used by a copy of the sphere scene.
#[derive(Clone)]
struct Seed {
    name: String,
    tree: V,
    is_hand: bool,
}

fn seeds() -> Vec<Seed> {
    let mut out = Vec::new();
    for (dir, is_hand) in [("scenes", false), ("scenes/hands", true)] {
        let mut files: Vec<PathBuf> = std::fs::read_dir(root().join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        files.sort();
        for file in files {
            let text = std::fs::read_to_string(&file).unwrap();
            let json: serde_json::Value = dexcore::scene::parse_toml(&text, &file).expect("bundled files parse");
            let name = file.file_name().unwrap().to_string_lossy().into_owned();
            out.push(Seed { name, tree: V::from_json(&json), is_hand });
        }
    }
    assert!(out.len() >= 8, "scenes and hands found: {}", out.len());
    out
}

/// One generated case: the file that is loaded, its text, and (for a hand) the hand's text.
struct Case {
    /// The bundled file mutated.
    origin: String,
    scene_text: String,
    hand_text: Option<String>,
}

fn make_case(seeds: &[Seed], rng: &mut ChaCha8Rng) -> Case {
    let seed = seeds.choose(rng).expect("seeds");
    let mut tree = seed.tree.clone();
    for _ in 0..rng.random_range(1..=3) {
        mutate(&mut tree, rng);
    }
    let mut text = tree.document();
    if rng.random_ratio(1, 20) {
        text = garble(&text, rng);
    }
    if seed.is_hand {
        let sphere = std::fs::read_to_string(root().join("scenes/sphere.toml")).unwrap();
        let scene_text = sphere.replace(r#"hand = "thesis4""#, r#"hand = "hand.toml""#);
        Case { origin: seed.name.clone(), scene_text, hand_text: Some(text) }
    } else {
        Case { origin: seed.name.clone(), scene_text: text, hand_text: None }
    }
}

/// What a case gave.
enum Outcome {
    Valid,
    Refused,
}

/// Loads one case from `dir` (a worker's own directory) and checks the message of a refusal.
fn run_case(case: &Case, dir: &Path, workspace: &Path) -> Result<Outcome, String> {
    let hand = dir.join("hand.toml");
    match &case.hand_text {
        Some(text) => std::fs::write(&hand, text).unwrap(),
        None => {
            let _ = std::fs::copy(workspace.join("hand.toml"), &hand);
        }
    }
    let scene = dir.join("case.toml");
    std::fs::write(&scene, &case.scene_text).unwrap();
    match Scene::load(&scene) {
        Ok(_) => Ok(Outcome::Valid),
        Err(e) => {
            let message = e.to_string();
            let names_file = message.starts_with(&*scene.to_string_lossy())
                || message.starts_with(&*hand.to_string_lossy())
                || message.starts_with(&*workspace.to_string_lossy())
                || message.starts_with("<built-in hand");
            let names_where = message.contains(": field `") || has_line_column(&message);
            if names_file && names_where && !message.contains('\n') {
                Ok(Outcome::Refused)
            } else {
                Err(format!("the message does not name the file and a field or line:column: {message}"))
            }
        }
    }
}

/// Whether `message` has `:LINE:COLUMN:` after a file name.
fn has_line_column(message: &str) -> bool {
    message.split(':').collect::<Vec<_>>().windows(3).any(|w| {
        !w[1].is_empty()
            && !w[2].is_empty()
            && w[1].bytes().all(|b| b.is_ascii_digit())
            && w[2].bytes().all(|b| b.is_ascii_digit())
    })
}

/// Totals of a run.
#[derive(Default)]
struct Totals {
    cases: AtomicU64,
    valid: AtomicU64,
}

/// Runs `cases` cases from `seed` on `threads` workers, stopping early past `wall`; each
/// case must end within [`CASE_BUDGET`]. Returns the totals and the valid scenes set aside
/// for `dex check-scene`.
fn fuzz(cases: u64, seed: u64, threads: usize, wall: Option<Duration>, keep_every: u64) -> (Arc<Totals>, Vec<String>) {
    let workspace = Arc::new(Workspace::new());
    let seeds = Arc::new(seeds());
    let totals = Arc::new(Totals::default());
    let kept = Arc::new(Mutex::new(Vec::new()));
    let started = Instant::now();
    let (tx, rx) = mpsc::channel::<Result<(), String>>();
    let current: Arc<Vec<Mutex<String>>> = Arc::new((0..threads).map(|_| Mutex::new(String::new())).collect());
    let next = Arc::new(AtomicU64::new(0));
    for worker in 0..threads {
        let (workspace, seeds, totals, kept, tx, current, next) =
            (workspace.clone(), seeds.clone(), totals.clone(), kept.clone(), tx.clone(), current.clone(), next.clone());
        std::thread::spawn(move || {
            let dir = workspace.dir.join(format!("worker-{worker}"));
            std::fs::create_dir_all(&dir).unwrap();
            loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= cases || wall.is_some_and(|w| started.elapsed() > w) {
                    return;
                }
                // Each case from its own stream: a failure is reproduced from its index alone.
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(i);
                let case = make_case(&seeds, &mut rng);
                *current[worker].lock().unwrap() = format!(
                    "case {i} (seed {seed}, from {}):\n--- scene ---\n{}\n--- hand ---\n{}",
                    case.origin,
                    case.scene_text,
                    case.hand_text.as_deref().unwrap_or("(bundled)")
                );
                let outcome =
                    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run_case(&case, &dir, &workspace.dir)));
                let report = match outcome {
                    Ok(Ok(o)) => {
                        totals.cases.fetch_add(1, Ordering::Relaxed);
                        if let Outcome::Valid = o {
                            let v = totals.valid.fetch_add(1, Ordering::Relaxed);
                            if keep_every > 0 && v % keep_every == 0 && case.hand_text.is_none() {
                                kept.lock().unwrap().push(case.scene_text.clone());
                            }
                        }
                        Ok(())
                    }
                    Ok(Err(why)) => Err(format!("{why}\n{}", current[worker].lock().unwrap())),
                    Err(_) => Err(format!("panic\n{}", current[worker].lock().unwrap())),
                };
                if tx.send(report).is_err() {
                    return;
                }
            }
        });
    }
    drop(tx);
    let (mut received, mut next_progress) = (0u64, PROGRESS_EVERY);
    loop {
        match rx.recv_timeout(CASE_BUDGET) {
            Ok(Ok(())) => {
                received += 1;
                if received == next_progress {
                    eprintln!("fuzz_scene: {received} cases, {:.0} s", started.elapsed().as_secs_f64());
                    next_progress += PROGRESS_EVERY;
                }
            }
            Ok(Err(failure)) => panic!("fuzz case failed: {failure}"),
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
            Err(mpsc::RecvTimeoutError::Timeout) => {
                let running: Vec<String> = current.iter().map(|c| c.lock().unwrap().clone()).collect();
                panic!("a fuzz case ran over {CASE_BUDGET:?}:\n{}", running.join("\n"));
            }
        }
    }
    let kept = kept.lock().unwrap().clone();
    (totals, kept)
}

/// Runs `dex check-scene` on a valid mutant (in a directory with the workspace's files):
/// exit 0, 1 or 2, never a panic, within [`CASE_BUDGET`] times three (it builds the world).
fn check_scene(text: &str) {
    let workspace = Workspace::new();
    let path = workspace.dir.join("case.toml");
    std::fs::write(&path, text).unwrap();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_dex"))
        .args(["check-scene", path.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > 3 * CASE_BUDGET {
            let _ = child.kill();
            panic!("dex check-scene ran over {:?} on:\n{text}", 3 * CASE_BUDGET);
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert!(matches!(status.code(), Some(0..=2)) && !err.contains("panicked"), "{status:?} {err}\non:\n{text}");
}

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

#[test]
fn fuzz_scene_short() {
    let (totals, kept) = fuzz(SHORT_CASES, 0, 1, Some(SHORT_BUDGET), 50);
    let cases = totals.cases.load(Ordering::Relaxed);
    assert!(cases >= 100, "only {cases} cases in {SHORT_BUDGET:?}");
    for text in kept.iter().take(SHORT_CHECK_SCENE) {
        check_scene(text);
    }
}

#[test]
#[ignore = "long: DEXCORE_FUZZ_CASES cases (default 1,000,000)"]
fn fuzz_scene_long() {
    let cases = env_or("DEXCORE_FUZZ_CASES", 1_000_000u64);
    let seed = env_or("DEXCORE_FUZZ_SEED", 1u64);
    let threads = env_or("DEXCORE_FUZZ_THREADS", 1usize).max(1);
    let wall = std::env::var("DEXCORE_FUZZ_SECONDS").ok().and_then(|s| s.parse().ok()).map(Duration::from_secs);
    let started = Instant::now();
    let (totals, kept) = fuzz(cases, seed, threads, wall, LONG_CHECK_SCENE_EVERY);
    for text in &kept {
        check_scene(text);
    }
    println!(
        "fuzz_scene: {} cases (seed {seed}, {threads} threads), {} valid scenes, {} also through dex check-scene, no failure, {:.0} s",
        totals.cases.load(Ordering::Relaxed),
        totals.valid.load(Ordering::Relaxed),
        kept.len(),
        started.elapsed().as_secs_f64()
    );
}
