//! Random-shortcut smoothing (thesis 1.4.3): pick two states on the path, join them directly
//! when the local path between them is valid and shorter, repeat.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::MotionProblem;
use crate::math::Real;

/// What shortcutting needs of a path's states: a metric and a test of the direct local path.
pub trait Shortcuts<S> {
    /// Distance between two states.
    fn distance(&self, a: &S, b: &S) -> Real;

    /// Whether the direct local path from `a` to `b` is valid.
    fn joins(&mut self, a: &S, b: &S) -> bool;

    /// Told that the states strictly between indices `i` and `j` are about to be dropped.
    fn taken(&mut self, _i: usize, _j: usize) {}
}

/// A [`MotionProblem`] as a shortcut problem.
struct ByMotion<'a, P>(&'a mut P);

impl<P: MotionProblem> Shortcuts<P::State> for ByMotion<'_, P> {
    fn distance(&self, a: &P::State, b: &P::State) -> Real {
        self.0.distance(a, b)
    }

    fn joins(&mut self, a: &P::State, b: &P::State) -> bool {
        self.0.check_motion(a, b)
    }
}

/// Path length under the problem's metric.
pub fn path_length<P: MotionProblem>(problem: &P, path: &[P::State]) -> Real {
    path.windows(2).map(|w| problem.distance(&w[0], &w[1])).sum()
}

/// Shortcuts `path` in place with `attempts` random tries between waypoints; returns the
/// number of shortcuts taken.
pub fn shortcut<P: MotionProblem>(
    problem: &mut P,
    path: &mut Vec<P::State>,
    attempts: usize,
    rng: &mut ChaCha8Rng,
) -> usize {
    shortcut_with(&mut ByMotion(problem), path, attempts, rng)
}

/// [`shortcut`] for any path whose states `problem` measures and joins.
pub fn shortcut_with<S>(
    problem: &mut impl Shortcuts<S>,
    path: &mut Vec<S>,
    attempts: usize,
    rng: &mut ChaCha8Rng,
) -> usize {
    let mut taken = 0;
    for _ in 0..attempts {
        if path.len() < 3 {
            break;
        }
        let i = rng.random_range(0..path.len() - 2);
        let j = rng.random_range(i + 2..path.len());
        let direct = problem.distance(&path[i], &path[j]);
        let along: Real = path[i..=j].windows(2).map(|w| problem.distance(&w[0], &w[1])).sum();
        if direct < along && problem.joins(&path[i], &path[j]) {
            problem.taken(i, j);
            path.drain(i + 1..j);
            taken += 1;
        }
    }
    taken
}
