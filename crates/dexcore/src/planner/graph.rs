//! Roadmap storage: nodes, weighted edges, connected components (union-find) and shortest
//! paths (Dijkstra), as thesis 1.4.2 uses them.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::math::Real;

/// Undirected weighted graph with edge payloads and incremental connected components.
#[derive(Clone, Debug, Default)]
pub struct Graph<E> {
    adjacency: Vec<Vec<(usize, usize)>>,
    /// Edges: (a, b, weight, payload).
    edges: Vec<(usize, usize, Real, E)>,
    parent: Vec<usize>,
    rank: Vec<u8>,
    components: usize,
}

impl<E> Graph<E> {
    /// An empty graph.
    #[must_use]
    pub fn new() -> Self {
        Graph { adjacency: Vec::new(), edges: Vec::new(), parent: Vec::new(), rank: Vec::new(), components: 0 }
    }

    /// Adds a node (its own component) and returns its index.
    pub fn add_node(&mut self) -> usize {
        let i = self.adjacency.len();
        self.adjacency.push(Vec::new());
        self.parent.push(i);
        self.rank.push(0);
        self.components += 1;
        i
    }

    /// Number of nodes.
    #[must_use]
    pub fn node_count(&self) -> usize {
        self.adjacency.len()
    }

    /// Number of edges.
    #[must_use]
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// Number of connected components.
    #[must_use]
    pub fn component_count(&self) -> usize {
        self.components
    }

    /// Adds an edge and merges the components of its ends.
    pub fn add_edge(&mut self, a: usize, b: usize, weight: Real, payload: E) -> usize {
        let e = self.edges.len();
        self.edges.push((a, b, weight, payload));
        self.adjacency[a].push((b, e));
        self.adjacency[b].push((a, e));
        self.union(a, b);
        e
    }

    /// The same nodes with only the edges `keep` accepts (edge indices change; components are
    /// recomputed). Used to drop an edge that turned out unusable.
    #[must_use]
    pub fn filtered(self, keep: impl Fn(usize) -> bool) -> Self {
        let mut g = Graph::new();
        for _ in 0..self.node_count() {
            g.add_node();
        }
        for (e, (a, b, w, p)) in self.edges.into_iter().enumerate() {
            if keep(e) {
                g.add_edge(a, b, w, p);
            }
        }
        g
    }

    /// The payload and ends of edge `e`.
    #[must_use]
    pub fn edge(&self, e: usize) -> (usize, usize, Real, &E) {
        let (a, b, w, p) = &self.edges[e];
        (*a, *b, *w, p)
    }

    /// Representative of `i`'s component.
    #[must_use]
    pub fn component(&self, mut i: usize) -> usize {
        while self.parent[i] != i {
            i = self.parent[i];
        }
        i
    }

    /// Whether two nodes are connected.
    #[must_use]
    pub fn connected(&self, a: usize, b: usize) -> bool {
        self.component(a) == self.component(b)
    }

    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.component(a), self.component(b));
        if ra == rb {
            return;
        }
        self.components -= 1;
        match self.rank[ra].cmp(&self.rank[rb]) {
            Ordering::Less => self.parent[ra] = rb,
            Ordering::Greater => self.parent[rb] = ra,
            Ordering::Equal => {
                self.parent[rb] = ra;
                self.rank[ra] += 1;
            }
        }
    }

    /// Representatives of every component, in increasing node order of first appearance.
    #[must_use]
    pub fn component_roots(&self) -> Vec<usize> {
        let mut seen = Vec::new();
        for i in 0..self.node_count() {
            let r = self.component(i);
            if !seen.contains(&r) {
                seen.push(r);
            }
        }
        seen
    }

    /// Shortest path from `from` to `to` as the sequence of edges, by Dijkstra; `None` when
    /// not connected. Ties are broken by node index, so the result is deterministic.
    #[must_use]
    pub fn shortest_path(&self, from: usize, to: usize) -> Option<Vec<usize>> {
        #[derive(PartialEq)]
        struct Item(Real, usize);
        impl Eq for Item {}
        impl PartialOrd for Item {
            fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
                Some(self.cmp(o))
            }
        }
        impl Ord for Item {
            fn cmp(&self, o: &Self) -> Ordering {
                o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
            }
        }
        let n = self.node_count();
        let mut dist = vec![Real::INFINITY; n];
        let mut via: Vec<Option<usize>> = vec![None; n];
        let mut heap = BinaryHeap::new();
        dist[from] = 0.0;
        heap.push(Item(0.0, from));
        while let Some(Item(d, u)) = heap.pop() {
            if u == to {
                break;
            }
            if d > dist[u] {
                continue;
            }
            for &(v, e) in &self.adjacency[u] {
                let nd = d + self.edges[e].2;
                if nd < dist[v] {
                    dist[v] = nd;
                    via[v] = Some(e);
                    heap.push(Item(nd, v));
                }
            }
        }
        if !dist[to].is_finite() {
            return None;
        }
        let mut path = Vec::new();
        let mut v = to;
        while v != from {
            let e = via[v]?;
            path.push(e);
            let (a, b, _, _) = &self.edges[e];
            v = if *a == v { *b } else { *a };
        }
        path.reverse();
        Some(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn components_and_shortest_path() {
        let mut g: Graph<()> = Graph::new();
        for _ in 0..5 {
            g.add_node();
        }
        assert_eq!(g.component_count(), 5);
        g.add_edge(0, 1, 1.0, ());
        g.add_edge(1, 2, 1.0, ());
        g.add_edge(0, 2, 5.0, ());
        g.add_edge(3, 4, 1.0, ());
        assert_eq!(g.component_count(), 2);
        assert!(g.connected(0, 2) && !g.connected(0, 3));
        assert_eq!(g.shortest_path(0, 2), Some(vec![0, 1]));
        assert_eq!(g.shortest_path(0, 4), None);
    }
}
