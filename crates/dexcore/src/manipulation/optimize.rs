//! Anytime improvement of a found plan (beyond the thesis, which stops at the first
//! solution and names the cost of that in 5.3: plans with far more regrasps than needed).
//!
//! After the first solution, the solve goes on planning for a given time, in *rounds*,
//! each with the random streams of a seed of its own and between the same start and goal
//! configurations. An even round plans the whole solve again: another object path through
//! another manipulation graph, decomposed, then reduced
//! ([`crate::manipulation::local::fewer_regrasps`]). An odd round reduces the first
//! solution's decomposition again, onto candidate landings drawn afresh: a fraction of a
//! second where a replan can take seconds. The plan kept is the best of all rounds by
//! [`PlanCost`]: fewest regrasps first (a regrasp is the slowest and riskiest act of a real
//! hand), then the shortest execution time under the hand's joint limits
//! ([`crate::manipulation::timing`]), which weighs the object's and the fingers' motion.
//! This is restart-based anytime planning, as OMPL's `AnytimePathShortening` runs planners
//! again and keeps the best path. A reduction of a reduced plan saves nothing and the graph
//! has no cycles to search, so the alternatives have to come from planning again; the
//! object path, which bounds the regrasps a plan along it can need
//! ([`crate::manipulation::quality`]), is what a replan changes.
//!
//! Rounds run on every thread of the solve, one round per thread. A round counts only when
//! it ends before the optimisation's deadline, so that nothing it did was cut short by the
//! clock: each counted round's plan is the same on any machine, the best is taken by cost
//! and then by round number, and a solve whose rounds all end in time (a round limit,
//! [`Optimize::rounds`]) gives the same plan byte for byte, whatever the thread count.
//! Which rounds end in time depends on the machine; the statistics say how many did.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use crate::manipulation::solution::{regrasp_count, Segment, SolveStats};
use crate::manipulation::solve::{deadline_after, Round, RoundBudget};

use crate::manipulation::timing::time_stamps;
use crate::manipulation::Method;
use crate::math::Real;
use crate::scene::limits::check_time_limit;
use crate::scene::Scene;

/// How long, and how many rounds, an optimising solve goes on after its first solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Optimize {
    /// Seconds of improvement after the first solution (beyond the solve's time limit).
    pub seconds: Real,
    /// Rounds at most (`None`: as many as the time allows).
    pub rounds: Option<usize>,
}

impl Optimize {
    /// The optimisation asked of a solve (`--optimize SECONDS`, `--optimize-rounds N`),
    /// checked: a time as [`check_time_limit`] checks it, at least one round.
    ///
    /// # Errors
    /// The option at fault (`optimize` or `optimize_rounds`) and the reason.
    pub fn checked(seconds: Real, rounds: Option<usize>) -> Result<Self, (&'static str, String)> {
        check_time_limit(seconds).map_err(|reason| ("optimize", reason))?;
        if rounds == Some(0) {
            return Err(("optimize_rounds", "must be at least 1, got 0".into()));
        }
        Ok(Optimize { seconds, rounds })
    }
}

/// What a plan costs, compared fewest regrasps first, then shortest execution time.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct PlanCost {
    /// Regrasp segments.
    pub regrasps: usize,
    /// Execution time under the hand's joint limits (s).
    pub execution_time_s: Real,
}

impl PlanCost {
    /// The cost of `segments` in `round`'s world.
    #[must_use]
    pub fn of(world: &crate::path::World, segments: &[Segment]) -> Self {
        PlanCost {
            regrasps: regrasp_count(segments),
            execution_time_s: time_stamps(world, segments).last().copied().unwrap_or(0.0),
        }
    }

    /// Whether this plan is better than `other`.
    #[must_use]
    pub fn better_than(&self, other: &PlanCost) -> bool {
        (self.regrasps, self.execution_time_s) < (other.regrasps, other.execution_time_s)
    }
}

/// The plan kept, each time it improved.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct CostPoint {
    /// When the round that found it ended, from the start of the solve (s).
    pub t_s: Real,
    /// The round (0: the first solution).
    pub round: usize,
    /// Its cost.
    #[serde(flatten)]
    pub cost: PlanCost,
}

/// What an optimising solve did.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct OptimizeStats {
    /// The time given (s).
    pub seconds: Real,
    /// The round limit given, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub round_limit: Option<usize>,
    /// Rounds after the first solution that ended in time with a plan.
    pub rounds_solved: usize,
    /// Rounds that ended in time without one (a node limit).
    pub rounds_unsolved: usize,
    /// Rounds cut short by the deadline or an interrupt (not counted).
    pub rounds_cut: usize,
    /// The first solution's cost.
    pub first: PlanCost,
    /// The kept plan's cost.
    pub best: PlanCost,
    /// The round of the kept plan.
    pub best_round: usize,
    /// The kept plan's cost each time it improved, the first solution first.
    pub curve: Vec<CostPoint>,
}

/// The first solution: the decomposition's plan, and the plan kept after its regrasp
/// reduction (the same without one).
pub(crate) struct Plans {
    pub(crate) decomposed: Vec<Segment>,
    pub(crate) reduced: Vec<Segment>,
}

/// How a round plans.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum RoundKind {
    /// The whole solve again with the round's streams: object path, manipulation graph,
    /// decomposition and reduction.
    Replan,
    /// The first solution's decomposition reduced again, onto other candidate landings
    /// (a fraction of a second where a replan can take seconds).
    Reduce,
}

impl RoundKind {
    /// Odd rounds reduce again (when the solve reduces), even ones replan.
    fn of(round: usize, reduce: bool) -> Self {
        if reduce && round % 2 == 1 {
            RoundKind::Reduce
        } else {
            RoundKind::Replan
        }
    }
}

/// Whether a scene planned by `method` can be optimised: the general method (3.4) has no
/// rounds yet. The front ends refuse `--optimize` for it rather than ignore it.
///
/// # Errors
/// The reason, naming the scene.
pub fn check_optimize_applies(scene: &Scene, method: Method) -> Result<(), String> {
    if method != Method::General {
        return Ok(());
    }
    Err(format!("is not available for the general method (thesis 3.4) yet; scene {} is planned by it", scene.name))
}

/// One round's outcome, as a worker records it.
struct Ended {
    round: usize,
    at: Instant,
    /// The plan's cost, `None` when the round ended without one.
    cost: Option<PlanCost>,
}

/// Improves `first` (the first solution, found by round 0) for `settings.seconds` with
/// rounds 1, 2, ... (see the module); the best plan and what was done. `solve_started` is
/// the solve's start, from which the curve's times are measured.
pub(crate) fn optimize(
    round: &Round,
    settings: &Optimize,
    seed: u64,
    first: Plans,
    solve_started: Instant,
) -> (Vec<Segment>, OptimizeStats) {
    let world = round.world;
    let began = Instant::now();
    let end = deadline_after(began, settings.seconds);
    let first_cost = PlanCost::of(world, &first.reduced);
    let reduce = !round.options.keep_regrasps && !world.rolling;
    let next = AtomicUsize::new(1);
    let interrupted = || round.options.interrupt.as_deref().is_some_and(|f| f.load(Ordering::Relaxed));
    let serial = round.on_threads(1);
    // Each worker keeps its own best plan (cost, round) and the end of every round it ran.
    let work = || {
        let mut best: Option<(PlanCost, usize, Vec<Segment>)> = None;
        let mut ended = Vec::new();
        let mut cut = 0;
        loop {
            let r = next.fetch_add(1, Ordering::Relaxed);
            let now = Instant::now();
            if settings.rounds.is_some_and(|n| r > n) || now >= end || interrupted() {
                return (best, ended, cut);
            }
            let mut generator = serial.generator();
            let mut stats = SolveStats::default();
            let left = end.saturating_duration_since(now).as_secs_f64();
            let budget = RoundBudget { started: now, time_limit: left, deadline: end };
            let seed = round_seed(seed, r);
            let result = match RoundKind::of(r, reduce) {
                RoundKind::Reduce => Ok(serial.reduce(first.decomposed.clone(), seed, end, true, &mut stats)),
                RoundKind::Replan => serial.plan(seed, &mut generator, budget, 0.0, &mut stats).map(|decomposed| {
                    if reduce {
                        serial.reduce(decomposed, seed, end, false, &mut stats)
                    } else {
                        decomposed
                    }
                }),
            };
            let at = Instant::now();
            if at >= end || interrupted() {
                cut += 1;
                continue;
            }
            let cost = result.ok().map(|segments| {
                let cost = PlanCost::of(world, &segments);
                if best.as_ref().is_none_or(|(b, _, _)| cost.better_than(b)) {
                    best = Some((cost, r, segments));
                }
                cost
            });
            ended.push(Ended { round: r, at, cost });
        }
    };
    let threads = round.threads.max(1);
    let results = if threads == 1 {
        vec![work()]
    } else {
        std::thread::scope(|s| {
            let handles: Vec<_> = (0..threads).map(|_| s.spawn(work)).collect();
            // A round that panics is a bug: the panic goes on to the caller.
            handles.into_iter().map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))).collect()
        })
    };
    let mut stats = OptimizeStats {
        seconds: settings.seconds,
        round_limit: settings.rounds,
        first: first_cost,
        best: first_cost,
        curve: vec![CostPoint { t_s: began.duration_since(solve_started).as_secs_f64(), round: 0, cost: first_cost }],
        ..OptimizeStats::default()
    };
    // The best by cost, then the earliest round: the same whichever worker ran which round.
    let mut kept = first.reduced;
    let mut ended: Vec<Ended> = Vec::new();
    for (best, rounds, cut) in results {
        stats.rounds_cut += cut;
        ended.extend(rounds);
        if let Some((cost, r, segments)) = best {
            if cost.better_than(&stats.best) || (cost == stats.best && r < stats.best_round) {
                (stats.best, stats.best_round, kept) = (cost, r, segments);
            }
        }
    }
    // The curve: the best cost so far, in the order the rounds ended.
    ended.sort_by_key(|e| (e.at, e.round));
    let mut so_far = (first_cost, 0);
    for e in &ended {
        match e.cost {
            Some(cost) => {
                stats.rounds_solved += 1;
                if cost.better_than(&so_far.0) {
                    so_far = (cost, e.round);
                    let t_s = e.at.duration_since(solve_started).as_secs_f64();
                    stats.curve.push(CostPoint { t_s, round: e.round, cost });
                }
            }
            None => stats.rounds_unsolved += 1,
        }
    }
    (kept, stats)
}

/// The seed of round `r` (round 0 is the solve's own seed): its streams never repeat
/// another round's.
fn round_seed(seed: u64, r: usize) -> u64 {
    if r == 0 {
        return seed;
    }
    // SplitMix64 of the seed and the round: nearby seeds and rounds give unrelated streams.
    let mut z = seed ^ (r as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fewer_regrasps_beat_a_shorter_execution() {
        let few = PlanCost { regrasps: 3, execution_time_s: 20.0 };
        let many = PlanCost { regrasps: 4, execution_time_s: 5.0 };
        assert!(few.better_than(&many));
        assert!(!many.better_than(&few));
        let faster = PlanCost { regrasps: 3, execution_time_s: 19.0 };
        assert!(faster.better_than(&few));
        assert!(!few.better_than(&few));
    }

    #[test]
    fn round_seeds_differ_from_the_seed_and_each_other() {
        let seeds: std::collections::HashSet<u64> = (0..1000).map(|r| round_seed(7, r)).collect();
        assert_eq!(seeds.len(), 1000);
        assert_eq!(round_seed(7, 0), 7);
        assert_ne!(round_seed(7, 1), round_seed(8, 1));
    }
}
