//! Exact nearest neighbours under any metric: a vantage-point tree (Yianilos, SODA 1993)
//! over the older items and a linear scan over the recent ones, rebuilt as the set grows.
//!
//! Kd-trees only serve coordinate metrics; the planners here use the pose metric of
//! eq. 3.11 and the joint metric of 3.2.3, so a metric tree is what stays exact. It needs the
//! triangle inequality, which both metrics satisfy.

use crate::math::Real;

/// Below this many items, queries scan linearly.
const LINEAR_BELOW: usize = 48;

/// A node of the vantage-point tree, stored in a flat vector.
#[derive(Clone, Debug)]
struct VpNode {
    item: usize,
    /// Median distance from `item` to the items of the subtree.
    radius: Real,
    inside: Option<usize>,
    outside: Option<usize>,
}

/// A growing set of items with exact nearest-neighbour queries under `distance`.
#[derive(Clone, Debug, Default)]
pub struct NearestNeighbors {
    nodes: Vec<VpNode>,
    root: Option<usize>,
    /// Items `indexed..len` are not in the tree yet.
    indexed: usize,
    len: usize,
}

impl NearestNeighbors {
    /// An empty set.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of items.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the set is empty.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Records that item `len()` now exists (items are indices `0..len` into the caller's
    /// storage); `distance(i, j)` must be able to compare it with earlier items.
    pub fn push(&mut self, distance: impl Fn(usize, usize) -> Real) {
        self.len += 1;
        let tail = self.len - self.indexed;
        if self.len >= LINEAR_BELOW && tail > 16 + self.indexed / 4 {
            self.rebuild(&distance);
        }
    }

    fn rebuild(&mut self, distance: &impl Fn(usize, usize) -> Real) {
        self.nodes.clear();
        let mut items: Vec<usize> = (0..self.len).collect();
        let mut scratch = Vec::new();
        self.root = self.build(&mut items, distance, &mut scratch);
        self.indexed = self.len;
    }

    fn build(
        &mut self,
        items: &mut [usize],
        distance: &impl Fn(usize, usize) -> Real,
        scratch: &mut Vec<(Real, usize)>,
    ) -> Option<usize> {
        if items.is_empty() {
            return None;
        }
        // Deterministic vantage point: the first item.
        let vantage = items[0];
        let rest = &mut items[1..];
        scratch.clear();
        scratch.extend(rest.iter().map(|&i| (distance(vantage, i), i)));
        scratch.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mid = scratch.len() / 2;
        let radius = if scratch.is_empty() { 0.0 } else { scratch[mid].0 };
        for (slot, (_, i)) in rest.iter_mut().zip(scratch.iter()) {
            *slot = *i;
        }
        let node = self.nodes.len();
        self.nodes.push(VpNode { item: vantage, radius, inside: None, outside: None });
        let (inside, outside) = rest.split_at_mut(mid);
        let inside = self.build(inside, distance, scratch);
        let outside = self.build(outside, distance, scratch);
        self.nodes[node].inside = inside;
        self.nodes[node].outside = outside;
        Some(node)
    }

    /// The item nearest to the query, `to(i)` being the query's distance to item `i`; ties go
    /// to the smaller index. `None` when empty.
    #[must_use]
    pub fn nearest(&self, to: impl Fn(usize) -> Real) -> Option<(usize, Real)> {
        self.k_nearest(1, to).into_iter().next()
    }

    /// The `k` nearest items, nearest first (ties by index).
    #[must_use]
    pub fn k_nearest(&self, k: usize, to: impl Fn(usize) -> Real) -> Vec<(usize, Real)> {
        let mut best: Vec<(usize, Real)> = Vec::with_capacity(k + 1);
        if k == 0 {
            return best;
        }
        let offer = |i: usize, d: Real, best: &mut Vec<(usize, Real)>| {
            if best.len() == k && !less(d, i, best[k - 1].1, best[k - 1].0) {
                return;
            }
            let pos = best.iter().position(|&(j, e)| less(d, i, e, j)).unwrap_or(best.len());
            best.insert(pos, (i, d));
            best.truncate(k);
        };
        if let Some(root) = self.root {
            let mut stack = vec![root];
            while let Some(n) = stack.pop() {
                let node = &self.nodes[n];
                let d = to(node.item);
                offer(node.item, d, &mut best);
                let bound = if best.len() == k { best[k - 1].1 } else { Real::INFINITY };
                // Visit the nearer side last so it is popped first.
                let (near, far) =
                    if d < node.radius { (node.inside, node.outside) } else { (node.outside, node.inside) };
                let far_possible = if d < node.radius { d + bound >= node.radius } else { d - bound <= node.radius };
                if far_possible {
                    if let Some(f) = far {
                        stack.push(f);
                    }
                }
                if let Some(c) = near {
                    stack.push(c);
                }
            }
        }
        for i in self.indexed..self.len {
            offer(i, to(i), &mut best);
        }
        best
    }
}

/// Order by distance, then by index (deterministic ties).
fn less(d1: Real, i1: usize, d2: Real, i2: usize) -> bool {
    d1 < d2 || (d1 == d2 && i1 < i2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn matches_a_linear_scan_for_every_size() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let points: Vec<[Real; 3]> = (0..700).map(|_| [rng.random(), rng.random(), rng.random()]).collect();
        let l1 = |a: &[Real; 3], b: &[Real; 3]| (a[0] - b[0]).abs() + (a[1] - b[1]).abs() + (a[2] - b[2]).abs();
        let mut nn = NearestNeighbors::new();
        for n in 0..points.len() {
            nn.push(|i, j| l1(&points[i], &points[j]));
            if n % 37 == 0 {
                for _ in 0..20 {
                    let q: [Real; 3] = [rng.random(), rng.random(), rng.random()];
                    let got = nn.k_nearest(5, |i| l1(&q, &points[i]));
                    let mut all: Vec<(usize, Real)> = (0..=n).map(|i| (i, l1(&q, &points[i]))).collect();
                    all.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
                    all.truncate(5);
                    assert_eq!(got, all, "size {}", n + 1);
                }
            }
        }
    }
}
