//! Helpers shared by the integration tests.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use tempfile::TempDir;

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs `dex` with `args` from the repository root.
pub fn dex(args: &[&str]) -> Output {
    dex_in(&root(), args)
}

/// Runs `dex` with `args` from `dir`.
pub fn dex_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dex")).args(args).current_dir(dir).output().expect("dex runs")
}

/// The one temporary directory of this test process, `dexcore-test-*` under the system's.
static ROOT: OnceLock<PathBuf> = OnceLock::new();

/// [`ROOT`], made on first use and removed when the process exits: for files whose path
/// outlives the function making them ([`solve`]); everything else uses a [`TempDir`] of its
/// own under it, removed on drop.
fn temp_root() -> &'static Path {
    ROOT.get_or_init(|| {
        let dir = tempfile::Builder::new().prefix("dexcore-test-").tempdir().expect("temp dir").keep();
        remove_root_at_exit();
        dir
    })
}

/// Registers the removal of [`ROOT`] when the process exits (statics are never dropped, so a
/// `TempDir` held in one would stay behind).
fn remove_root_at_exit() {
    extern "C" fn remove_root() {
        if let Some(root) = ROOT.get() {
            let _ = std::fs::remove_dir_all(root);
        }
    }
    extern "C" {
        fn atexit(callback: extern "C" fn()) -> std::os::raw::c_int;
    }
    // SAFETY: the C library's `atexit`, given a callback that only removes a directory.
    unsafe {
        atexit(remove_root);
    }
}

/// A fresh directory, removed with everything in it when the returned guard is dropped.
pub fn temp_dir(name: &str) -> TempDir {
    tempfile::Builder::new().prefix(&format!("{name}-")).tempdir_in(temp_root()).expect("temp dir")
}

/// Writes `text` to `dir/name` and returns the path.
pub fn write(dir: impl AsRef<Path>, name: &str, text: &str) -> PathBuf {
    let p = dir.as_ref().join(name);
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
    // Under the process's root, not a guard of its own: the file outlives this function.
    let dir = temp_root().join(name);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let out = dir.join(format!("{scene}.json"));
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
