//! Bidirectional RRT "rebound" (thesis Algorithm 2, 1.5.2; after Kuffner & LaValle, ICRA 2000):
//! two trees, the smaller one grown toward a random state up to the blocking state, the other
//! grown toward that new state; solved when they meet.

use rand_chacha::ChaCha8Rng;

use super::nearest::NearestNeighbors;
use super::{Budget, MotionProblem, PlannerStatus};
use crate::math::Real;

/// Tree nodes closer than this (in the problem's metric) to their parent are not added.
const MIN_EXTENSION: Real = 1e-9;

struct Tree<S> {
    states: Vec<S>,
    parents: Vec<usize>,
    index: NearestNeighbors,
}

impl<S: Clone> Tree<S> {
    fn new<P: MotionProblem<State = S>>(root: S, problem: &P) -> Self {
        let mut t = Tree { states: vec![root], parents: vec![0], index: NearestNeighbors::new() };
        t.index.push(|i, j| problem.distance(&t.states[i], &t.states[j]));
        t
    }

    fn add<P: MotionProblem<State = S>>(&mut self, s: S, parent: usize, problem: &P) -> usize {
        self.states.push(s);
        self.parents.push(parent);
        let states = &self.states;
        self.index.push(|i, j| problem.distance(&states[i], &states[j]));
        self.states.len() - 1
    }

    fn nearest<P: MotionProblem<State = S>>(&self, q: &S, problem: &P) -> usize {
        self.index.nearest(|i| problem.distance(q, &self.states[i])).map_or(0, |(i, _)| i)
    }

    /// States from the root to node `i`.
    fn branch(&self, mut i: usize) -> Vec<S> {
        let mut out = vec![self.states[i].clone()];
        while i != 0 {
            i = self.parents[i];
            out.push(self.states[i].clone());
        }
        out.reverse();
        out
    }
}

/// Outcome of one tree growth.
enum Grow {
    Trapped,
    Advanced(usize),
    Reached(usize),
}

fn grow<P: MotionProblem>(tree: &mut Tree<P::State>, target: &P::State, problem: &mut P) -> Grow {
    let near = tree.nearest(target, problem);
    let (blocked_at, reached) = problem.last_valid(&tree.states[near], target);
    if problem.distance(&blocked_at, &tree.states[near]) <= MIN_EXTENSION {
        return if reached { Grow::Reached(near) } else { Grow::Trapped };
    }
    let node = tree.add(blocked_at, near, problem);
    if reached {
        Grow::Reached(node)
    } else {
        Grow::Advanced(node)
    }
}

/// Result of a bidirectional RRT.
#[derive(Clone, Debug)]
pub struct RrtResult<S> {
    /// Why it stopped.
    pub status: PlannerStatus,
    /// Start to goal, when solved.
    pub path: Vec<S>,
    /// Nodes in both trees.
    pub nodes: usize,
    /// Iterations run.
    pub iterations: usize,
}

/// Plans from `start` to `goal`.
pub fn rrt_connect<P: MotionProblem>(
    problem: &mut P,
    start: &P::State,
    goal: &P::State,
    budget: &Budget,
    rng: &mut ChaCha8Rng,
) -> RrtResult<P::State> {
    let fail = |status| RrtResult { status, path: Vec::new(), nodes: 0, iterations: 0 };
    if !problem.is_valid(start) {
        return fail(PlannerStatus::InvalidStart);
    }
    if !problem.is_valid(goal) {
        return fail(PlannerStatus::InvalidGoal);
    }
    if problem.check_motion(start, goal) {
        return RrtResult {
            status: PlannerStatus::ExactSolution,
            path: vec![start.clone(), goal.clone()],
            nodes: 2,
            iterations: 0,
        };
    }
    let mut a = Tree::new(start.clone(), problem);
    let mut b = Tree::new(goal.clone(), problem);
    // `a_is_start` tracks which tree holds the start after swaps.
    let mut a_is_start = true;
    for it in 0..budget.iterations {
        if budget.expired() {
            return RrtResult {
                status: PlannerStatus::Timeout,
                path: Vec::new(),
                nodes: a.states.len() + b.states.len(),
                iterations: it,
            };
        }
        if a.states.len() > b.states.len() {
            std::mem::swap(&mut a, &mut b);
            a_is_start = !a_is_start;
        }
        let q_rand = problem.sample(rng);
        let new_a = match grow(&mut a, &q_rand, problem) {
            Grow::Trapped => continue,
            Grow::Advanced(n) | Grow::Reached(n) => n,
        };
        let target = a.states[new_a].clone();
        if let Grow::Reached(new_b) = grow(&mut b, &target, problem) {
            let mut from_a = a.branch(new_a);
            let mut from_b = b.branch(new_b);
            from_b.reverse();
            from_a.extend(from_b.into_iter().skip(1));
            if !a_is_start {
                from_a.reverse();
            }
            return RrtResult {
                status: PlannerStatus::ExactSolution,
                path: from_a,
                nodes: a.states.len() + b.states.len(),
                iterations: it + 1,
            };
        }
    }
    RrtResult {
        status: PlannerStatus::IterationLimit,
        path: Vec::new(),
        nodes: a.states.len() + b.states.len(),
        iterations: budget.iterations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The unit square with a wall at x = 0.5 leaving a gap at the top.
    struct Wall;

    impl Wall {
        fn free(p: &[Real; 2]) -> bool {
            (0.0..=1.0).contains(&p[0]) && (0.0..=1.0).contains(&p[1]) && !((p[0] - 0.5).abs() < 0.05 && p[1] < 0.85)
        }
    }

    impl MotionProblem for Wall {
        type State = [Real; 2];
        fn distance(&self, a: &[Real; 2], b: &[Real; 2]) -> Real {
            (a[0] - b[0]).hypot(a[1] - b[1])
        }
        fn sample(&mut self, rng: &mut ChaCha8Rng) -> [Real; 2] {
            [rng.random(), rng.random()]
        }
        fn is_valid(&mut self, s: &[Real; 2]) -> bool {
            Wall::free(s)
        }
        fn last_valid(&mut self, from: &[Real; 2], to: &[Real; 2]) -> ([Real; 2], bool) {
            let n = (self.distance(from, to) / 0.005).ceil().max(1.0) as usize;
            let mut last = *from;
            for i in 1..=n {
                let s = i as Real / n as Real;
                let p = [from[0] + (to[0] - from[0]) * s, from[1] + (to[1] - from[1]) * s];
                if !Wall::free(&p) {
                    return (last, false);
                }
                last = p;
            }
            (*to, true)
        }
    }

    #[test]
    fn solves_the_wall_on_most_seeds_with_valid_paths() {
        let budget = Budget { iterations: 5000, deadline: None };
        let mut solved = 0;
        for seed in 0..40 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let r = rrt_connect(&mut Wall, &[0.1, 0.1], &[0.9, 0.1], &budget, &mut rng);
            if r.status == PlannerStatus::ExactSolution {
                solved += 1;
                assert_eq!(r.path.first(), Some(&[0.1, 0.1]));
                assert_eq!(r.path.last(), Some(&[0.9, 0.1]));
                for w in r.path.windows(2) {
                    assert!(Wall.last_valid(&w[0], &w[1]).1, "edge {w:?} crosses the wall");
                }
            }
        }
        assert!(solved >= 38, "solved {solved}/40");
    }

    #[test]
    fn reports_an_invalid_goal() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let r = rrt_connect(&mut Wall, &[0.1, 0.1], &[0.5, 0.1], &Budget { iterations: 10, deadline: None }, &mut rng);
        assert_eq!(r.status, PlannerStatus::InvalidGoal);
    }
}
