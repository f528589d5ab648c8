//! `dex bench`: planner statistics over seeds, shaped like thesis tables 4.1-4.5.
//! (Issue 4 adds the classical baseline, alpha sweeps and grasp-generation figures.)

use std::path::PathBuf;

use dexcore::manipulation::solve::solve_in;
use dexcore::manipulation::{SolveOptions, SolveStatus};
use dexcore::path::World;
use dexcore::Scene;

use crate::{resolve_scene, Failure};

/// Arguments of `dex bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Scene files or bundled scene names.
    #[arg(required = true)]
    pub scenes: Vec<String>,
    /// Runs (seeds) per scene.
    #[arg(long, default_value_t = 20)]
    pub runs: u64,
    /// First seed.
    #[arg(long, default_value_t = 0)]
    pub seed_base: u64,
    /// Time limit of one run (s); runs that reach it are failures, reported as censored.
    #[arg(long, default_value_t = 60.0)]
    pub time_limit: f64,
    /// Constant alpha, overriding the scenes' schedules.
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Runs in parallel; results are those of a serial run (each run uses one thread).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Write every run as CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
}

/// One run's outcome.
struct Run {
    seed: u64,
    solved: bool,
    time: f64,
    explore: f64,
    merge: f64,
    decompose: f64,
    smooth: f64,
    nodes: usize,
}

fn run_seeds(scene: &Scene, world: &World, args: &BenchArgs) -> Vec<Run> {
    let seeds: Vec<u64> = (args.seed_base..args.seed_base + args.runs).collect();
    let threads = args.threads.clamp(1, seeds.len().max(1));
    let one = |seed: u64| {
        let options = SolveOptions { seed: Some(seed), time_limit: Some(args.time_limit), alpha: args.alpha, ..SolveOptions::default() };
        let s = solve_in(world, scene, &options);
        let t = &s.stats.time_s;
        Run {
            seed,
            solved: s.status == SolveStatus::Solved,
            time: t.total,
            explore: t.explore,
            merge: t.merge,
            decompose: t.decompose,
            smooth: t.smooth,
            nodes: s.stats.nodes_generated,
        }
    };
    let mut runs: Vec<Run> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|k| {
                let mine: Vec<u64> = seeds.iter().copied().skip(k).step_by(threads).collect();
                scope.spawn(move || mine.into_iter().map(one).collect::<Vec<_>>())
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().unwrap_or_default()).collect()
    });
    runs.sort_by_key(|r| r.seed);
    runs
}

fn summary(values: &mut [f64]) -> (f64, f64, f64, f64) {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    let mean = values.iter().sum::<f64>() / n as f64;
    let median = if n % 2 == 1 { values[n / 2] } else { 0.5 * (values[n / 2 - 1] + values[n / 2]) };
    (values[0], mean, median, values[n - 1])
}

/// Runs the command.
pub fn run(args: &BenchArgs) -> Result<(), Failure> {
    if !(args.time_limit.is_finite() && args.time_limit > 0.0) {
        return Err(Failure::input(format!("--time-limit must be a positive number of seconds, got {}", args.time_limit)));
    }
    if args.runs == 0 {
        return Err(Failure::input("--runs must be at least 1"));
    }
    let mut csv = String::from("scene,seed,solved,time_s,explore_s,merge_s,decompose_s,smooth_s,nodes\n");
    for name in &args.scenes {
        let path = resolve_scene(name)?;
        let scene = Scene::load(&path)?;
        let world = World::new(&scene);
        let runs = run_seeds(&scene, &world, args);
        for r in &runs {
            csv.push_str(&format!(
                "{},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{}\n",
                scene.name, r.seed, r.solved, r.time, r.explore, r.merge, r.decompose, r.smooth, r.nodes
            ));
        }
        let solved: Vec<&Run> = runs.iter().filter(|r| r.solved).collect();
        out!("{}: {} runs (seeds {}..{}), {} solved, {} censored at {} s", scene.name, runs.len(), args.seed_base, args.seed_base + args.runs - 1, solved.len(), runs.len() - solved.len(), args.time_limit);
        if solved.is_empty() {
            continue;
        }
        let (t0, tm, tmed, t1) = summary(&mut solved.iter().map(|r| r.time).collect::<Vec<_>>());
        let (n0, nm, _, n1) = summary(&mut solved.iter().map(|r| r.nodes as f64).collect::<Vec<_>>());
        let mean = |f: fn(&Run) -> f64| solved.iter().map(|r| f(r)).sum::<f64>() / solved.len() as f64;
        out!("  time (s)  min {t0:.3}  mean {tm:.3}  median {tmed:.3}  max {t1:.3}   (solved runs)");
        out!("  nodes     min {n0:.0}  mean {nm:.1}  max {n1:.0}");
        out!(
            "  split (mean s): explore {:.3}, merge {:.3}, decompose {:.3}, smooth {:.3}",
            mean(|r| r.explore),
            mean(|r| r.merge),
            mean(|r| r.decompose),
            mean(|r| r.smooth)
        );
    }
    if let Some(p) = &args.csv {
        std::fs::write(p, csv).map_err(|e| Failure::input(format!("{}: cannot write: {e}", p.display())))?;
    }
    Ok(())
}
