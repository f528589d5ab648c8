//! Random-shortcut smoothing (thesis 1.4.3): pick two states on the path, join them directly
//! when the local path between them is valid and shorter, repeat.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::MotionProblem;
use crate::math::Real;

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
    let mut taken = 0;
    for _ in 0..attempts {
        if path.len() < 3 {
            break;
        }
        let i = rng.random_range(0..path.len() - 2);
        let j = rng.random_range(i + 2..path.len());
        let direct = problem.distance(&path[i], &path[j]);
        let along: Real = path[i..=j].windows(2).map(|w| problem.distance(&w[0], &w[1])).sum();
        if direct < along && problem.check_motion(&path[i], &path[j]) {
            path.drain(i + 1..j);
            taken += 1;
        }
    }
    taken
}
