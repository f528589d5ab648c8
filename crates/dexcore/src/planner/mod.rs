//! Generic sampling-based planners (thesis 1.4-1.5), written once over a small set of traits
//! in OMPL's manner, and used for finger regrasps, the GS_n roadmap and the classical
//! baseline.
//!
//! - [`MotionProblem`]: a state space with sampler and metric, validity, and a local method
//!   that returns the last valid state (what RRT rebound needs).
//! - [`rrt_connect`]: bidirectional RRT "rebound" (Algorithm 2).
//! - [`nearest`]: exact nearest neighbours under any metric.
//! - [`graph`]: roadmap storage, connected components and Dijkstra.
//! - [`shortcut`]: random-shortcut smoothing (1.4.3).

pub mod graph;
pub mod nearest;
pub mod rrt_connect;
pub mod shortcut;

use crate::math::Real;

/// Why a planner stopped.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PlannerStatus {
    /// A path joins start and goal.
    ExactSolution,
    /// The start state is invalid.
    InvalidStart,
    /// The goal state is invalid.
    InvalidGoal,
    /// The iteration budget ran out.
    IterationLimit,
    /// The time budget ran out.
    Timeout,
}

/// A planning problem: states, their metric and sampler, validity and a local method.
pub trait MotionProblem {
    /// A state.
    type State: Clone;

    /// Distance between two states (a metric: planners rely on the triangle inequality).
    fn distance(&self, a: &Self::State, b: &Self::State) -> Real;

    /// A random state (not necessarily valid).
    fn sample(&mut self, rng: &mut rand_chacha::ChaCha8Rng) -> Self::State;

    /// Whether a state is valid.
    fn is_valid(&mut self, s: &Self::State) -> bool;

    /// Follows the local path from `from` (valid) toward `to` and returns the last valid
    /// state on it, and whether that is `to` itself.
    fn last_valid(&mut self, from: &Self::State, to: &Self::State) -> (Self::State, bool);

    /// Whether the local path from `a` to `b` is valid in full.
    fn check_motion(&mut self, a: &Self::State, b: &Self::State) -> bool {
        self.last_valid(a, b).1
    }
}

/// The samples `1..=n` of a local path in bisection order: `n`, then the midpoint of every
/// interval left, level by level. Whether every sample is valid does not depend on the order,
/// and a blocked path is usually blocked over a stretch, which the coarse samples find first
/// (a failed shortcut of an object path then costs a few samples instead of half of them).
#[must_use]
pub fn bisection_order(n: usize) -> Vec<usize> {
    let mut out = Vec::with_capacity(n);
    if n == 0 {
        return out;
    }
    out.push(n);
    // Level by level: each level's intervals halved into the next's (a double-ended queue
    // was a third of the order's cost). Intervals of one sample or none end.
    let mut level = vec![(0, n)];
    let mut next = Vec::with_capacity(n);
    while !level.is_empty() {
        for &(lo, hi) in &level {
            if hi - lo >= 2 {
                let mid = lo + (hi - lo) / 2;
                out.push(mid);
                next.push((lo, mid));
                next.push((mid, hi));
            }
        }
        std::mem::swap(&mut level, &mut next);
        next.clear();
    }
    out
}

/// When a planner must stop: an iteration budget and a wall-clock deadline.
///
/// The deadline only ever aborts; it never changes a decision, so a run that finishes in time
/// is the same on any machine.
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    /// Most iterations.
    pub iterations: usize,
    /// Deadline.
    pub deadline: Option<std::time::Instant>,
}

impl Budget {
    /// Whether the deadline has passed.
    #[must_use]
    pub fn expired(&self) -> bool {
        past(self.deadline)
    }
}

/// Whether `deadline` has passed (never, for `None`).
#[must_use]
pub fn past(deadline: Option<std::time::Instant>) -> bool {
    deadline.is_some_and(|d| std::time::Instant::now() >= d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bisection_order_visits_every_sample_once() {
        for n in 0..40 {
            let mut order = bisection_order(n);
            if n > 0 {
                assert_eq!(order[0], n);
            }
            order.sort_unstable();
            assert_eq!(order, (1..=n).collect::<Vec<_>>());
        }
        assert_eq!(bisection_order(8), vec![8, 4, 2, 6, 1, 3, 5, 7]);
        // The queue it was written as first, interval by interval.
        for n in 1..300 {
            let mut queue = std::collections::VecDeque::from([(0, n)]);
            let mut expected = vec![n];
            while let Some((lo, hi)) = queue.pop_front() {
                if hi - lo >= 2 {
                    let mid = lo + (hi - lo) / 2;
                    expected.push(mid);
                    queue.extend([(lo, mid), (mid, hi)]);
                }
            }
            assert_eq!(bisection_order(n), expected, "n = {n}");
        }
    }
}
