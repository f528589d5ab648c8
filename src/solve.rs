//! `dex solve`: plan a scene and write its trajectory.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

use dexcore::manipulation::general::check_beta_applies;
use dexcore::manipulation::optimize::{check_optimize_applies, Optimize};
use dexcore::manipulation::solve::solve_in;
use dexcore::manipulation::PlanningWorld;
use dexcore::manipulation::{Method, SolveOptions, SolveStatus};
use dexcore::scene::limits::{check_alpha, check_beta, check_time_limit};
use dexcore::scene::{Guide, Sampler};
use dexcore::trajectory::{export, io, Encoding, ExportOptions, TrajectoryFile};
use dexcore::Scene;

use crate::{check_threads, check_writable, resolve_scene, Failure};

/// Arguments of `dex solve`.
#[derive(clap::Args)]
pub struct SolveArgs {
    /// Scene file or bundled scene name.
    pub scene: String,
    /// Seed (default: the scene's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Time limit in seconds (default: the scene's).
    #[arg(long)]
    pub time_limit: Option<f64>,
    /// Constant alpha, overriding the scene's schedule.
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Beta of the general method, overriding the scene's `[planner] beta` (an error for a
    /// scene planned by another method).
    #[arg(long)]
    pub beta: Option<f64>,
    /// The planner: `gsn` (the thesis's method), `classical` (the baseline of 4.2.1) or
    /// `general` (3.4, Algorithm 6); by default the scene's (`general` when its
    /// `[planner] grasp_fingers` is below the hand's finger count).
    #[arg(long)]
    pub method: Option<Method>,
    /// What guides GS_n sampling, overriding the scene's `[planner] guide`: `object_path`
    /// or `none` (the thesis's sampling).
    #[arg(long)]
    pub guide: Option<Guide>,
    /// How GS_n configurations away from the guide are drawn, overriding the scene's
    /// `[planner] sampler`: `grasp_first` or `pose_first` (the thesis's).
    #[arg(long)]
    pub sampler: Option<Sampler>,
    /// Threads of this one solve (deterministic for a given seed and thread count).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Keep the regrasps of the decomposition as found: do not plan the fingers again along
    /// the solution's object path for fewer regrasps.
    #[arg(long)]
    pub keep_regrasps: bool,
    /// Keep improving the plan for SECONDS after the first solution (beyond the time
    /// limit): plan again along other object paths and keep the plan with the fewest
    /// regrasps, then the shortest execution time.
    #[arg(long, value_name = "SECONDS")]
    pub optimize: Option<f64>,
    /// Stop optimising after N rounds (with `--optimize`): a solve whose rounds all end in
    /// time gives the same plan on any machine and thread count.
    #[arg(long, value_name = "N", requires = "optimize")]
    pub optimize_rounds: Option<usize>,
    /// Where to write the trajectory (default: SCENE-NAME.json in the current directory): a
    /// file name ending in `.gz` is written gzip-compressed, `-` is standard output (the
    /// report then goes to standard error).
    #[arg(long, conflicts_with = "no_out")]
    pub out: Option<PathBuf>,
    /// Write no trajectory (the report and exit code only).
    #[arg(long)]
    pub no_out: bool,
    /// Write zeros for wall-clock times so that runs are identical byte for byte.
    #[arg(long)]
    pub reproducible: bool,
}

/// Runs the command: exit 0 when solved, 3 when not within the limits.
pub fn run(args: &SolveArgs) -> Result<(), Failure> {
    let path = resolve_scene(&args.scene)?;
    let mut scene = Scene::load(&path)?;
    if let Some(g) = args.guide {
        scene.planner.guide = g;
    }
    if let Some(s) = args.sampler {
        scene.planner.sampler = Some(s);
    }
    if let Some(t) = args.time_limit {
        check_time_limit(t).map_err(|reason| Failure::input(format!("--time-limit {reason}")))?;
    }
    if let Some(a) = args.alpha {
        check_alpha(a).map_err(|reason| Failure::input(format!("--alpha {reason}")))?;
    }
    if let Some(b) = args.beta {
        check_beta(b).map_err(|reason| Failure::input(format!("--beta {reason}")))?;
        let method = args.method.unwrap_or_else(|| scene.planner.method(scene.hand.finger_count()));
        check_beta_applies(&scene, method).map_err(|reason| Failure::input(format!("--beta {reason}")))?;
    }
    check_threads("--threads", args.threads)?;
    let optimize = optimize_settings(args.optimize, args.optimize_rounds)?;
    if optimize.is_some() {
        let method = args.method.unwrap_or_else(|| scene.planner.method(scene.hand.finger_count()));
        check_optimize_applies(&scene, method).map_err(|reason| Failure::input(format!("--optimize {reason}")))?;
    }
    let out = Output::choose(args.out.as_deref(), args.no_out, &scene.name)?;
    let world = PlanningWorld::new(&scene);
    let seed = args.seed.unwrap_or(scene.planner.seed);
    let interrupt = Arc::new(AtomicBool::new(false));
    let options = SolveOptions {
        seed: Some(seed),
        time_limit: args.time_limit,
        alpha: args.alpha,
        beta: args.beta,
        node_limit: None,
        interrupt: Some(interrupt.clone()),
        method: args.method,
        threads: args.threads,
        keep_regrasps: args.keep_regrasps,
        optimize,
    };
    // Ctrl-C stops the solve cleanly: the statistics so far are printed and the exit is 3.
    let flag = interrupt;
    let _ = ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::Relaxed));
    let solution = solve_in(&world, &scene, &options);
    let s = &solution.stats;
    let t = &s.time_s;
    let verdict = match &solution.status {
        SolveStatus::Solved => "solved".to_string(),
        SolveStatus::NoSolutionWithinLimits => "no solution within limits".to_string(),
        SolveStatus::Interrupted => "interrupted".to_string(),
        SolveStatus::InvalidStart(why) => return Err(Failure::input(format!("{}: start: {why}", path.display()))),
        SolveStatus::InvalidGoal(why) => return Err(Failure::input(format!("{}: goal: {why}", path.display()))),
    };
    out!("{} (seed {seed}): {verdict}", scene.name);
    if let Some(why) = &s.endpoint_search {
        out!("  {why}");
    }
    out!(
        "  time {:.3} s: explore {:.3}, merge {:.3}, decompose {:.3}, smooth {:.3}",
        t.total,
        t.explore,
        t.merge,
        t.decompose,
        t.smooth
    );
    let o = &s.object_path;
    if !o.status.is_empty() {
        out!(
            "  object path {:.3} s: {}, {} iterations, {} waypoints, length {:.3}; guided grasp attempts {}, valid {}; transfers along it {}, replans {}",
            t.object_path, o.status, o.iterations, o.waypoints, o.length, s.generation.guided_attempts, s.generation.guided_successes, o.transfers, o.replans
        );
    }
    out!(
        "  nodes generated {}, graph nodes {}, components {}, merge attempts {}, final alpha {:.2}, failed decompositions {}",
        s.nodes_generated, s.graph_nodes, s.components, s.merge_attempts, s.alpha, s.decomposition_failures
    );
    let g = &s.generation;
    out!(
        "  grasp generation: {} attempts, {} valid; rejected: object collision {}, out of reach {}, no IK {}, collision {}, unstable {}",
        g.attempts, g.successes, g.object_collision, g.out_of_reach, g.no_ik, g.collision, g.unstable
    );
    if !solution.solved() {
        return Err(Failure { message: format!("{}: {verdict}", scene.name), code: 3 });
    }
    out!("  transfers {}, regrasps {}, object path length {:.4}", s.transfers, s.regrasps, s.object_path_length);
    if let Some(r) = &s.reduction {
        let how = match &r.kept_because {
            Some(why) if !r.replaced => format!("kept the decomposition's ({why})"),
            _ => format!("{} -> {}", r.regrasps_before, r.regrasps_after),
        };
        out!("  regrasp reduction: {how}, {:.3} s (--keep-regrasps to skip)", s.time_s.reduce);
    }
    if let Some(o) = &s.optimize {
        let how = match o.round_limit {
            Some(n) => format!("{} s or {n} rounds", o.seconds),
            None => format!("{} s", o.seconds),
        };
        out!(
            "  optimised for {how} in {:.3} s: {} rounds solved, {} unsolved, {} cut short; regrasps {} -> {}, execution time {:.2} -> {:.2} s (round {})",
            t.optimize, o.rounds_solved, o.rounds_unsolved, o.rounds_cut, o.first.regrasps, o.best.regrasps,
            o.first.execution_time_s, o.best.execution_time_s, o.best_round
        );
    }
    let mut solution = solution;
    solution.measure_quality(&world);
    if let Some(q) = &solution.stats.quality {
        let ratio = q.regrasp_ratio.map_or_else(|| "-".to_string(), |r| format!("{r:.2}"));
        let per = |v: &[usize]| v.iter().map(ToString::to_string).collect::<Vec<_>>().join("/");
        out!(
            "  quality: regrasps {} against a bound of {} (regrasps / bound {ratio}; per finger {} against {}), {} waypoints, execution time {:.2} s",
            q.regrasps, q.regrasp_bound, per(&q.regrasps_per_finger), per(&q.regrasp_bound_per_finger), q.waypoints, q.execution_time_s
        );
        out!(
            "  motion: object path length {:.4} (eq. 3.11), translation {:.4} m, rotation {:.3} rad; fingertip travel {:.3} m",
            q.object_path_length, q.object_translation_m, q.object_rotation_rad, q.fingertip_travel_m
        );
    }
    if matches!(out, Output::Nowhere) {
        return Ok(());
    }
    let started = Instant::now();
    let file = export(&scene, &world, &solution, seed, ExportOptions { reproducible: args.reproducible })?;
    let bytes = out.write(&file)?;
    out!(
        "  trajectory: {} ({} waypoints, {:.1} MB, exported and written in {:.3} s)",
        out.name(),
        file.waypoints.len(),
        bytes as f64 / 1e6,
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The optimisation `--optimize SECONDS` and `--optimize-rounds N` ask for, checked.
pub fn optimize_settings(seconds: Option<f64>, rounds: Option<usize>) -> Result<Option<Optimize>, Failure> {
    seconds
        .map(|seconds| {
            Optimize::checked(seconds, rounds)
                .map_err(|(option, reason)| Failure::input(format!("--{} {reason}", option.replace('_', "-"))))
        })
        .transpose()
}

/// Where the trajectory goes, decided and checked before the solve starts.
enum Output {
    /// A file, gzip-compressed when its name ends in `.gz`.
    File {
        path: PathBuf,
        /// Named by `--out` (else derived from the scene name).
        explicit: bool,
    },
    /// Standard output (`--out -`).
    Stdout,
    /// No trajectory (`--no-out`).
    Nowhere,
}

impl Output {
    /// `--out` if given, else the scene's name made a safe file name in the current directory
    /// (an existing file there said); a file is checked writable now, not after a long solve.
    fn choose(out: Option<&Path>, no_out: bool, scene_name: &str) -> Result<Output, Failure> {
        if no_out {
            return Ok(Output::Nowhere);
        }
        let Some(path) = out else {
            let path = PathBuf::from(format!("{}.json", safe_file_stem(scene_name)));
            if path.exists() {
                eprintln!("note: {} exists and will be replaced (use --out to choose another file)", path.display());
            }
            check_writable("output", &path)?;
            return Ok(Output::File { path, explicit: false });
        };
        if path == Path::new("-") {
            crate::reports_to_stderr();
            return Ok(Output::Stdout);
        }
        check_writable("--out", path)?;
        Ok(Output::File { path: path.to_path_buf(), explicit: true })
    }

    /// The destination as the report names it.
    fn name(&self) -> String {
        match self {
            Output::File { path, .. } => path.display().to_string(),
            Output::Stdout => "standard output".to_string(),
            Output::Nowhere => "none".to_string(),
        }
    }

    /// Writes `file`; returns the bytes written.
    fn write(&self, file: &TrajectoryFile) -> Result<u64, Failure> {
        match self {
            Output::File { path, explicit } => {
                let option = if *explicit { "--out " } else { "" };
                let fail = |e: &dyn std::fmt::Display| {
                    Failure::input(format!("{option}{}: cannot write: {e}", path.display()))
                };
                let handle = std::fs::File::create(path).map_err(|e| fail(&e))?;
                let mut counted = CountingWriter { inner: handle, bytes: 0 };
                io::write_to(file, &mut counted, Encoding::for_path(path)).map_err(|e| fail(&e))?;
                Ok(counted.bytes)
            }
            Output::Stdout => {
                let mut counted = CountingWriter { inner: std::io::stdout().lock(), bytes: 0 };
                io::write_to(file, &mut counted, Encoding::Json)
                    .map_err(|e| Failure::input(format!("--out -: cannot write to standard output: {e}")))?;
                Ok(counted.bytes)
            }
            Output::Nowhere => Ok(0),
        }
    }
}

/// A writer that counts the bytes through it (the report states the file's size).
struct CountingWriter<W> {
    inner: W,
    bytes: u64,
}

impl<W: std::io::Write> std::io::Write for CountingWriter<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.bytes += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// A scene name made a file name that stays in the current directory: only ASCII letters,
/// digits, `_`, `.` and `-` kept, every run of other characters (path separators included)
/// one `_`, leading dots stripped (no `..`, no hidden file); `trajectory` if nothing is left.
pub fn safe_file_stem(name: &str) -> String {
    let mut stem = String::with_capacity(name.len());
    for c in name.chars() {
        if c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '-') {
            stem.push(c);
        } else if !stem.ends_with('_') {
            stem.push('_');
        }
    }
    let stem = stem.trim_start_matches('.');
    if stem.is_empty() {
        "trajectory".to_string()
    } else {
        stem.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::safe_file_stem;

    #[test]
    fn scene_names_become_file_names_in_the_current_directory() {
        for (name, stem) in [
            ("sphere", "sphere"),
            ("../x", "_x"),
            ("/abs/x", "_abs_x"),
            ("..", "trajectory"),
            ("", "trajectory"),
            ("a b/c\\d", "a_b_c_d"),
            (".hidden", "hidden"),
            ("pencil-v1.2", "pencil-v1.2"),
            ("é", "_"),
        ] {
            assert_eq!(safe_file_stem(name), stem, "{name}");
        }
    }
}
