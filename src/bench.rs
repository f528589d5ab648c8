//! `dex bench`: planner statistics over seeds, shaped like thesis tables 4.1-4.5, the
//! classical baseline side by side (4.2.1), alpha sweeps (figures 4.14-4.16), beta sweeps of
//! the general method (Algorithm 6) and the cost of one random GS_n configuration (table
//! 4.6). The figures come from [`dexcore::bench`].

use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::PathBuf;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use dexcore::bench::{grasp_generation, run_scene, seed_range, BenchSettings, RunRecord, Summary};
use dexcore::manipulation::general::check_beta_applies;
use dexcore::manipulation::optimize::check_optimize_applies;
use dexcore::manipulation::Method;
use dexcore::manipulation::PlanningWorld;
use dexcore::scene::limits::{check_alpha, check_beta, check_time_limit};
use dexcore::scene::{Guide, Sampler};
use dexcore::Scene;

use crate::{check_threads, check_writable, resolve_scene, Failure};

/// Arguments of `dex bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Scene files or bundled scene names.
    #[arg(required = true)]
    pub scenes: Vec<String>,
    /// Runs (seeds) per scene, method, alpha and beta; with `--grasp-gen`, valid configurations.
    #[arg(long, default_value_t = 200)]
    pub runs: u64,
    /// First seed.
    #[arg(long, default_value_t = 0)]
    pub seed_base: u64,
    /// Time limit of one run (s); runs that reach it are failures, reported as censored.
    #[arg(long, default_value_t = 60.0)]
    pub time_limit: f64,
    /// Planners, comma-separated: `gsn` (the thesis's method), `classical` (its baseline),
    /// `general` (3.4, Algorithm 6); default: each scene's.
    #[arg(long, value_delimiter = ',')]
    pub method: Vec<Method>,
    /// Constant alphas, comma-separated (an alpha sweep); default: each scene's schedule.
    #[arg(long, value_delimiter = ',')]
    pub alpha: Vec<f64>,
    /// Betas of the general method, comma-separated (a beta sweep); default: each scene's
    /// `[planner] beta`. With `--alpha`, every alpha is run with every beta. A scene planned
    /// by another method is an error.
    #[arg(long, value_delimiter = ',')]
    pub beta: Vec<f64>,
    /// What guides GS_n sampling, overriding the scene's `[planner] guide`: `object_path`
    /// or `none` (the thesis's sampling).
    #[arg(long)]
    pub guide: Option<Guide>,
    /// How GS_n configurations away from the guide are drawn, overriding the scene's
    /// `[planner] sampler`: `grasp_first` or `pose_first` (the thesis's).
    #[arg(long)]
    pub sampler: Option<Sampler>,
    /// Runs in parallel; the results are those of a serial run (each run uses one thread).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Threads of each solve (the parallel single-query mode); combine with `--threads 1`.
    #[arg(long, default_value_t = 1)]
    pub solve_threads: usize,
    /// Keep the decomposition's regrasps (no regrasp reduction), as `dex solve --keep-regrasps`.
    #[arg(long)]
    pub keep_regrasps: bool,
    /// Keep improving each solved run for SECONDS after its first solution, as `dex solve
    /// --optimize`.
    #[arg(long, value_name = "SECONDS")]
    pub optimize: Option<f64>,
    /// Stop each run's optimisation after N rounds (with `--optimize`).
    #[arg(long, value_name = "N", requires = "optimize")]
    pub optimize_rounds: Option<usize>,
    /// Write every run as CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write every run and every summary as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Instead of solving, time the generation of `--runs` random GS_n configurations (with
    /// each sampler, unless `--sampler` names one).
    #[arg(long)]
    pub grasp_gen: bool,
}

impl BenchArgs {
    fn validate(&self) -> Result<(), Failure> {
        check_time_limit(self.time_limit).map_err(|reason| Failure::input(format!("--time-limit {reason}")))?;
        if self.runs == 0 {
            return Err(Failure::input("--runs must be at least 1"));
        }
        seed_range(self.seed_base, self.runs).map_err(|e| Failure::input(format!("--seed-base and --runs: {e}")))?;
        for &a in &self.alpha {
            check_alpha(a).map_err(|reason| Failure::input(format!("--alpha values {reason}")))?;
        }
        for &b in &self.beta {
            check_beta(b).map_err(|reason| Failure::input(format!("--beta values {reason}")))?;
        }
        check_threads("--threads", self.threads)?;
        check_threads("--solve-threads", self.solve_threads)?;
        if let Some(p) = &self.csv {
            check_writable("--csv", p)?;
        }
        if let Some(p) = &self.json {
            check_writable("--json", p)?;
        }
        Ok(())
    }
}

/// Runs the command. Ctrl-C stops it as it stops `dex solve`: the runs in progress end,
/// the statistics of the finished runs are printed, and the exit is 3.
pub fn run(args: &BenchArgs) -> Result<(), Failure> {
    args.validate()?;
    let mut scenes =
        args.scenes.iter().map(|n| Ok(Scene::load(&resolve_scene(n)?)?)).collect::<Result<Vec<Scene>, Failure>>()?;
    if let Some(g) = args.guide {
        scenes.iter_mut().for_each(|s| s.planner.guide = g);
    }
    if let Some(sampler) = args.sampler {
        scenes.iter_mut().for_each(|s| s.planner.sampler = Some(sampler));
    }
    if args.grasp_gen {
        return run_grasp_gen(args, &scenes);
    }
    let interrupt = Arc::new(AtomicBool::new(false));
    let flag = interrupt.clone();
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
    let optimize = crate::solve::optimize_settings(args.optimize, args.optimize_rounds)?;
    let alphas = constants_or_scenes(&args.alpha);
    let betas = constants_or_scenes(&args.beta);
    // Refused before any run, not after the scenes before it ran.
    if !args.beta.is_empty() {
        for scene in &scenes {
            for method in methods_of(scene, args) {
                check_beta_applies(scene, method).map_err(|reason| Failure::input(format!("--beta {reason}")))?;
            }
        }
    }
    if optimize.is_some() {
        for scene in &scenes {
            for method in methods_of(scene, args) {
                check_optimize_applies(scene, method)
                    .map_err(|reason| Failure::input(format!("--optimize {reason}")))?;
            }
        }
    }
    let per_scene = usize::try_from(args.runs).unwrap_or(usize::MAX);
    let total = (scenes.len() * args.method.len().max(1) * alphas.len() * betas.len()).saturating_mul(per_scene);
    let progress = Progress::new(total);
    let mut records: Vec<RunRecord> = Vec::new();
    let mut summaries: Vec<Summary> = Vec::new();
    'scenes: for scene in &scenes {
        let world = PlanningWorld::new(scene);
        let mut means: Vec<(Method, Summary)> = Vec::new();
        for method in methods_of(scene, args) {
            for (alpha, beta) in alphas.iter().flat_map(|&a| betas.iter().map(move |&b| (a, b))) {
                let settings = BenchSettings {
                    runs: args.runs,
                    seed_base: args.seed_base,
                    time_limit: args.time_limit,
                    alpha,
                    beta,
                    method,
                    threads: args.threads,
                    solve_threads: args.solve_threads,
                    keep_regrasps: args.keep_regrasps,
                    optimize,
                };
                let runs = run_scene(scene, &world, &settings, &|| progress.tick(), Some(&interrupt))
                    .map_err(|e| Failure { message: e.to_string(), code: 1 })?;
                if runs.is_empty() {
                    break 'scenes;
                }
                let summary = Summary::of(&runs);
                progress.suspend(|| print_summary(&summary, &runs, args));
                means.push((method, summary.clone()));
                summaries.push(summary);
                records.extend(runs);
                if interrupt.load(Ordering::Relaxed) {
                    break 'scenes;
                }
            }
        }
        progress.suspend(|| print_ratio(&means));
    }
    progress.finish();
    if let Some(p) = &args.csv {
        write(p, &csv(&records))?;
    }
    if let Some(p) = &args.json {
        let text = serde_json::to_string_pretty(&serde_json::json!({ "runs": records, "summaries": summaries }))
            .map_err(|e| Failure::input(e.to_string()))?;
        write(p, &text)?;
    }
    if interrupt.load(Ordering::Relaxed) {
        return Err(Failure { message: format!("interrupted after {} finished runs", records.len()), code: 3 });
    }
    Ok(())
}

/// Each constant as `Some`, or the scene's value alone (`None`) when none is given.
fn constants_or_scenes(values: &[f64]) -> Vec<Option<f64>> {
    if values.is_empty() {
        vec![None]
    } else {
        values.iter().copied().map(Some).collect()
    }
}

/// The methods `scene` is benched with: `--method`'s, or the scene's own.
fn methods_of(scene: &Scene, args: &BenchArgs) -> Vec<Method> {
    if args.method.is_empty() {
        vec![scene.planner.method(scene.hand.finger_count())]
    } else {
        args.method.clone()
    }
}

/// One summary; `runs` are its records, in seed order.
fn print_summary(s: &Summary, runs: &[RunRecord], args: &BenchArgs) {
    let mut alpha = s.alpha.map_or_else(|| "scene's alpha".to_string(), |a| format!("alpha {a}"));
    if let Some(b) = s.beta {
        alpha += &format!(", beta {b}");
    }
    if let Some(g) = args.guide {
        alpha += if g == Guide::None { ", guide none" } else { ", guide object_path" };
    }
    if let Some(sampler) = args.sampler {
        alpha += &format!(", sampler {}", sampler.name());
    }
    let seeds = match (runs.first(), runs.last()) {
        (Some(first), Some(last)) => format!("seeds {}..{}", first.seed, last.seed),
        _ => "no seeds".to_string(),
    };
    out!(
        "{} [{}, {alpha}]: {} runs ({seeds}), {} solved, {} censored at {} s",
        s.scene,
        s.method.name(),
        s.runs,
        s.solved,
        s.censored,
        args.time_limit
    );
    if s.solved == 0 {
        return;
    }
    let (t, n) = (&s.time_solved, &s.nodes);
    out!("  time (s)  min {:.3}  mean {:.3}  median {:.3}  max {:.3}   (solved runs)", t.min, t.mean, t.median, t.max);
    out!("  nodes     min {:.0}  mean {:.1}  max {:.0}", n.min, n.mean, n.max);
    out!(
        "  split (mean s): explore {:.3}, merge {:.3}, decompose {:.3}, smooth {:.3}",
        s.split[0],
        s.split[1],
        s.split[2],
        s.split[3]
    );
    let (r, b, q) = (&s.regrasps, &s.regrasp_bound, &s.regrasp_ratio);
    let ratio = if s.zero_bounds == s.solved {
        "-".to_string()
    } else {
        format!("median {:.2}  mean {:.2}  max {:.2}", q.median, q.mean, q.max)
    };
    let zero =
        if s.zero_bounds > 0 { format!(" ({} runs with bound 0, no ratio)", s.zero_bounds) } else { String::new() };
    out!(
        "  regrasps  median {:.1}  mean {:.1}  max {:.0};  bound median {:.1}  mean {:.1};  regrasps / bound {ratio}{zero}",
        r.median,
        r.mean,
        r.max,
        b.median,
        b.mean
    );
    if s.regrasps_first.max > 0.0 {
        let d = &s.regrasps_first;
        out!("  regrasps of the first solution  median {:.1}  mean {:.1}  max {:.0}", d.median, d.mean, d.max);
    }
    if s.regrasps_decomposed.max > 0.0 {
        let d = &s.regrasps_decomposed;
        out!("  regrasps before the reduction  median {:.1}  mean {:.1}  max {:.0}", d.median, d.mean, d.max);
    }
    let (e, f, w) = (&s.execution_time, &s.fingertip_travel, &s.waypoints);
    out!(
        "  execution time (s)  median {:.2}  mean {:.2}  max {:.2};  fingertip travel median {:.3} m;  waypoints median {:.0}",
        e.median,
        e.mean,
        e.max,
        f.median,
        w.median
    );
}

/// With both methods run, the ratio of their mean times over all runs (the thesis's
/// comparison); a censored classical run counts at its time limit, so the ratio is a lower
/// bound then.
fn print_ratio(means: &[(Method, Summary)]) {
    let find = |m: Method| {
        means.iter().find(|(k, s)| *k == m && s.alpha.is_none()).or_else(|| means.iter().find(|(k, _)| *k == m))
    };
    let (Some((_, gsn)), Some((_, classical))) = (find(Method::Gsn), find(Method::Classical)) else { return };
    let bound = if classical.censored > 0 { ">= " } else { "" };
    out!(
        "  classical / gsn mean time: {bound}{:.1}x ({:.3} s / {:.3} s over all runs{})",
        classical.time_all.mean / gsn.time_all.mean,
        classical.time_all.mean,
        gsn.time_all.mean,
        if classical.censored > 0 { ", censored classical runs counted at the limit" } else { "" }
    );
}

fn run_grasp_gen(args: &BenchArgs, scenes: &[Scene]) -> Result<(), Failure> {
    let mut reports = Vec::new();
    // Without `--sampler`, both: the thesis's and grasp-first, side by side.
    let samplers = args.sampler.map_or_else(|| vec![Sampler::PoseFirst, Sampler::GraspFirst], |s| vec![s]);
    for (scene, sampler) in scenes.iter().flat_map(|s| samplers.iter().map(move |&m| (s, m))) {
        let mut scene = scene.clone();
        scene.planner.sampler = Some(sampler);
        let world = PlanningWorld::new(&scene);
        let r = grasp_generation(&scene, &world, args.runs as usize, args.seed_base);
        let s = &r.stats;
        out!(
            "{} [{}, set up in {:.3} s]: {} valid GS_n configurations of {} asked in {:.3} s: {:.3} ms each; {} attempts ({:.3}% valid)",
            r.scene,
            r.sampler.name(),
            r.setup_s,
            r.valid,
            r.runs,
            r.time_s,
            r.time_per_valid_s * 1e3,
            s.attempts,
            100.0 * s.successes as f64 / s.attempts.max(1) as f64
        );
        out!(
            "  rejected: object collision {}, out of reach {}, no IK {}, collision {}, unstable {}",
            s.object_collision,
            s.out_of_reach,
            s.no_ik,
            s.collision,
            s.unstable
        );
        reports.push(r);
    }
    if let Some(p) = &args.json {
        write(p, &serde_json::to_string_pretty(&reports).map_err(|e| Failure::input(e.to_string()))?)?;
    }
    if args.csv.is_some() {
        return Err(Failure::input("--csv is for solve runs; use --json with --grasp-gen"));
    }
    Ok(())
}

/// Every run as CSV: scene, method, alpha and beta (empty: the scene's), seed, outcome,
/// times, counts, quality (the regrasp ratio empty when the bound is 0 or the run unsolved).
fn csv(records: &[RunRecord]) -> String {
    let mut text = String::from("scene,method,alpha,beta,seed,solved,censored,time_s,explore_s,merge_s,decompose_s,smooth_s,nodes,components,transfers,regrasps,regrasp_bound,regrasp_ratio,waypoints,object_path_length,object_translation_m,object_rotation_rad,fingertip_travel_m,execution_time_s,regrasps_decomposed,reduce_s,regrasps_first,optimize_s,optimize_rounds\n");
    for r in records {
        let alpha = r.alpha.map(|a| a.to_string()).unwrap_or_default();
        let beta = r.beta.map(|b| b.to_string()).unwrap_or_default();
        let ratio = r.regrasp_ratio.map(|q| format!("{q:.4}")).unwrap_or_default();
        let decomposed = r.regrasps_decomposed.map(|n| n.to_string()).unwrap_or_default();
        let first = r.regrasps_first.map(|n| n.to_string()).unwrap_or_default();
        let _ = writeln!(
            text,
            "{},{},{alpha},{beta},{},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{},{},{},{},{},{ratio},{},{:.4},{:.4},{:.4},{:.4},{:.3},{decomposed},{:.4},{first},{:.4},{}",
            r.scene,
            r.method.name(),
            r.seed,
            r.solved,
            r.censored,
            r.time_s,
            r.explore_s,
            r.merge_s,
            r.decompose_s,
            r.smooth_s,
            r.nodes,
            r.components,
            r.transfers,
            r.regrasps,
            r.regrasp_bound,
            r.waypoints,
            r.object_path_length,
            r.object_translation_m,
            r.object_rotation_rad,
            r.fingertip_travel_m,
            r.execution_time_s,
            r.reduce_s,
            r.optimize_s,
            r.optimize_rounds
        );
    }
    text
}

fn write(path: &PathBuf, text: &str) -> Result<(), Failure> {
    std::fs::write(path, text).map_err(|e| Failure::input(format!("{}: cannot write: {e}", path.display())))
}

/// A progress bar on standard error when it is a terminal; nothing otherwise.
struct Progress(Option<indicatif::ProgressBar>);

impl Progress {
    fn new(total: usize) -> Self {
        if !std::io::stderr().is_terminal() {
            return Progress(None);
        }
        let bar = indicatif::ProgressBar::new(total as u64);
        if let Ok(style) =
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {elapsed} elapsed, about {eta} left")
        {
            bar.set_style(style);
        }
        Progress(Some(bar))
    }

    fn tick(&self) {
        if let Some(b) = &self.0 {
            b.inc(1);
        }
    }

    /// Prints without tearing the bar.
    fn suspend(&self, f: impl FnOnce()) {
        match &self.0 {
            Some(b) => b.suspend(f),
            None => f(),
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.0 {
            b.finish_and_clear();
        }
    }
}
