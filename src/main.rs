//! `dex`: the command-line front end of dexcore.
//!
//! Exit codes: 0 success; 1 a check failed (infeasible endpoint, trajectory violation) or a
//! bench run panicked (named by scene and seed); 2 bad input (unreadable or invalid scene or
//! file, bad arguments, an output that cannot be written), always before any planning;
//! 3 no solution within the limits, or interrupted by Ctrl-C (`solve` and `bench` print the
//! statistics so far first).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

/// `println!` of a report line that ignores a closed stream (`dex ... | head`) instead of
/// panicking; the lines go to standard error once standard output carries data
/// ([`reports_to_stderr`]).
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if $crate::REPORTS_TO_STDERR.load(std::sync::atomic::Ordering::Relaxed) {
            let _ = writeln!(std::io::stderr(), $($arg)*);
        } else {
            let _ = writeln!(std::io::stdout(), $($arg)*);
        }
    }};
}

/// Whether report lines go to standard error (standard output carries a trajectory).
static REPORTS_TO_STDERR: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Sends every later report line to standard error, keeping standard output for data
/// (`dex solve --out -`).
pub fn reports_to_stderr() {
    REPORTS_TO_STDERR.store(true, std::sync::atomic::Ordering::Relaxed);
}

mod bench;
mod check_scene;
mod solve;
mod verify;

/// Plan dexterous in-hand manipulation (after Saut 2007).
#[derive(Parser)]
#[command(name = "dex", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Load and validate a scene; report on its start and goal grasps.
    CheckScene {
        /// Scene file, or the name of a bundled scene (`pencil`, `scenes/pencil.toml`).
        scene: String,
    },
    /// Plan a scene and write its trajectory (exit 3 when no solution within the limits).
    Solve(solve::SolveArgs),
    /// Planner statistics over seeds (thesis tables 4.1-4.5).
    Bench(bench::BenchArgs),
    /// Re-check a trajectory file against every rule of the format.
    Verify {
        /// The trajectory file.
        file: PathBuf,
    },
}

/// An error of the command line: its message and exit code.
pub struct Failure {
    pub(crate) message: String,
    pub(crate) code: u8,
}

impl Failure {
    /// Bad input (exit 2).
    pub fn input(message: impl std::fmt::Display) -> Self {
        Failure { message: message.to_string(), code: 2 }
    }

    /// A check that failed (exit 1).
    pub fn check(message: impl std::fmt::Display) -> Self {
        Failure { message: message.to_string(), code: 1 }
    }
}

impl From<dexcore::Error> for Failure {
    fn from(e: dexcore::Error) -> Self {
        Failure::input(e)
    }
}

/// Finds a scene: the path as given, else a bundled scene by name
/// ([`dexcore::scene::resolve`] gives the order).
pub fn resolve_scene(name: &str) -> Result<PathBuf, Failure> {
    Ok(dexcore::scene::resolve(name)?)
}

/// Checks a thread count option ([`dexcore::scene::limits::MAX_THREADS`]).
pub fn check_threads(option: &str, threads: usize) -> Result<usize, Failure> {
    dexcore::scene::limits::check_threads(threads).map_err(|reason| Failure::input(format!("{option} {reason}")))
}

/// Checks, before any work, that `path` (given by `option`) can be written: an existing
/// regular file opened for writing (not truncated), or a new file created and removed again,
/// so that a long run never ends on a path it cannot write and a failed run leaves nothing.
pub fn check_writable(option: &str, path: &Path) -> Result<(), Failure> {
    let refuse = |why: String| Failure::input(format!("{option} {}: {why}", path.display()));
    match std::fs::metadata(path) {
        // Opening a FIFO for writing would block; a directory cannot be written.
        Ok(meta) if !meta.is_file() => Err(refuse("exists and is not a regular file".into())),
        Ok(_) => {
            std::fs::OpenOptions::new().write(true).open(path).map_err(|e| refuse(format!("cannot write: {e}")))?;
            Ok(())
        }
        Err(_) => {
            std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(path)
                .map_err(|e| refuse(format!("cannot write: {e}")))?;
            let _ = std::fs::remove_file(path);
            Ok(())
        }
    }
}

/// The help text's last paragraph: the bundled scene names.
fn scenes_help() -> String {
    format!(
        "Bundled scenes (a name is looked up in ./scenes, then ${}, then {}): {}",
        dexcore::scene::SCENES_ENV,
        dexcore::scene::bundled_dir().display(),
        dexcore::scene::BUNDLED_SCENES.join(", ")
    )
}

fn main() -> ExitCode {
    let help = scenes_help();
    let command = Cli::command()
        .after_help(help.clone())
        .mut_subcommand("solve", |c| c.after_help(help.clone()))
        .mut_subcommand("check-scene", |c| c.after_help(help.clone()))
        .mut_subcommand("bench", |c| c.after_help(help.clone()));
    let cli = match Cli::from_arg_matches(&command.get_matches()) {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    let result = match cli.command {
        Command::CheckScene { scene } => check_scene::run(&scene),
        Command::Solve(args) => solve::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Verify { file } => verify::run(&file),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
