//! Helpers shared by the integration tests.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs `dex` with `args` from the repository root.
pub fn dex(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dex")).args(args).current_dir(root()).output().expect("dex runs")
}

/// A fresh directory under the system's temporary directory.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dexcore-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// Writes `text` to `dir/name` and returns the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The bundled sphere scene's text.
pub fn sphere_scene() -> String {
    std::fs::read_to_string(root().join("scenes/sphere.toml")).expect("sphere scene")
}

/// Solves bundled scene `scene` with `seed` (`--reproducible`, at most `time_limit` seconds)
/// into a file under a fresh directory named for `name`, and returns its path; `None` when
/// it is not solved within the limit (exit 3).
pub fn solve(scene: &str, seed: u64, time_limit: u32, name: &str) -> Option<PathBuf> {
    let out = temp_dir(name).join(format!("{scene}.json"));
    let o = dex(&[
        "solve",
        scene,
        "--seed",
        &seed.to_string(),
        "--time-limit",
        &time_limit.to_string(),
        "--reproducible",
        "--out",
        out.to_str().unwrap(),
    ]);
    match o.status.code() {
        Some(0) => Some(out),
        Some(3) => None,
        c => panic!("dex solve exit {c:?}: {}", stderr(&o)),
    }
}

/// The trajectory file at `path`.
pub fn load(path: &Path) -> dexcore::trajectory::TrajectoryFile {
    serde_json::from_str(&std::fs::read_to_string(path).expect("trajectory file")).expect("trajectory JSON")
}
