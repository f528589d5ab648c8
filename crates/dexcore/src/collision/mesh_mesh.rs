//! Triangle mesh against triangle mesh within a margin (thesis 2.2.1: the object against
//! mesh obstacles), exactly and without GJK. The moving mesh's ball tree ([`MeshTree`]) is
//! descended while a grid of lower bounds on the distance to the static mesh's surface
//! ([`DistanceBounds`]) cannot clear a node's ball; each triangle of a leaf left is tested
//! against the static mesh's triangles near its box, each pair rejected when one lies
//! beyond the other's plane, else tested by closed-form segment-triangle distances (the
//! distance of two triangles is reached on an edge of one of them).
//!
//! parry's generic query finds the closest pair over the whole meshes by GJK; on the bulb
//! task (an object a millimetre or two from a mesh socket) it took half the planner's time.
//! parry's BVH queried one box at a time (the object's triangles in the obstacle's box, then
//! each one's near triangles) still cost 113 k instructions per test of a grasp-first bulb
//! pose (callgrind, `dex bench --grasp-gen bulb`), a third of that sampler's time: about
//! 140 triangles a test, most of them a few millimetres clear, which no box rejects sooner.
//! Traversing two box trees together cost 143 k (a rotated box is loose). The bounds settle
//! a node's ball with one look-up: 26 k per test, the nearer child first (37 k otherwise).

use parry3d_f64::shape::TriMesh;

use super::capsule_mesh::{point_triangle_distance_squared, segment_triangle_distance_squared};
use crate::math::{Isometry3, Matrix3, Point3, Real, Vector3};

/// Most triangles in a leaf of a [`MeshTree`].
const LEAF_TRIANGLES: usize = 1;
/// Slack (m) on the box and ball tests, far above the rounding of a moved centre or box and
/// far below any margin: no pair of triangles within the margin is left out.
const SLACK: Real = 1e-9;
/// Nodes the descent holds at most: each step replaces one node by two, and the median split
/// bounds a tree's depth by 32 (u32 triangle indices).
const STACK_NODES: usize = 72;
/// Grid cells along the longest side of a static mesh's box ([`DistanceBounds`]).
const CELLS_PER_SIDE: Real = 40.0;
/// Cells of grid beyond the box on every side; farther out, the distance to the box bounds.
const PAD_CELLS: usize = 2;

/// A box of a [`MeshTree`]: centre, half extents, the radius of a ball about the centre
/// holding its triangles, and either its two children (`first`, `first + 1`) or its
/// triangles (`count` of them from `first`).
#[derive(Clone, Copy, Debug)]
struct Node {
    centre: Vector3,
    half: Vector3,
    radius: Real,
    first: u32,
    count: u32,
}

impl Node {
    fn is_leaf(&self) -> bool {
        self.count > 0
    }
}

/// A triangle mesh with a binary tree of boxes over its triangles (median split on the
/// longest axis, at most `LEAF_TRIANGLES` per leaf), each with a bounding ball, built once
/// per shape.
#[derive(Clone, Debug)]
pub struct MeshTree {
    vertices: Vec<Point3>,
    /// The triangles, ordered so each leaf's are contiguous.
    triangles: Vec<[u32; 3]>,
    nodes: Vec<Node>,
}

impl MeshTree {
    /// The tree of `mesh`.
    #[must_use]
    pub fn new(mesh: &TriMesh) -> Self {
        let vertices = mesh.vertices().to_vec();
        let mut triangles = mesh.indices().to_vec();
        let mut nodes =
            vec![Node { centre: Vector3::zeros(), half: Vector3::zeros(), radius: 0.0, first: 0, count: 0 }];
        if !triangles.is_empty() {
            split(&vertices, &mut triangles, 0, 0, &mut nodes);
        }
        MeshTree { vertices, triangles, nodes }
    }

    fn triangle(&self, t: usize) -> [Point3; 3] {
        self.triangles[t].map(|v| self.vertices[v as usize])
    }

    /// Whether triangle `tri` (this mesh's frame) comes within `sqrt(margin2)` of one of this
    /// mesh's triangles: the tree's boxes near the triangle's box, then [`triangles_within`].
    fn near_triangle(&self, tri: &[Point3; 3], margin: Real, margin2: Real) -> bool {
        let reach = Vector3::repeat(margin + SLACK);
        let (lo, hi) = (
            tri[0].coords.inf(&tri[1].coords).inf(&tri[2].coords) - reach,
            tri[0].coords.sup(&tri[1].coords).sup(&tri[2].coords) + reach,
        );
        let (centre, half) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
        let mut stack = [0u32; STACK_NODES];
        let mut len = 1;
        while len > 0 {
            len -= 1;
            let node = &self.nodes[stack[len] as usize];
            if (0..3).any(|k| (node.centre[k] - centre[k]).abs() > node.half[k] + half[k]) {
                continue;
            }
            if node.is_leaf() {
                if (node.first..node.first + node.count)
                    .any(|t| triangles_within(tri, &self.triangle(t as usize), margin2))
                {
                    return true;
                }
            } else {
                stack[len] = node.first + 1;
                stack[len + 1] = node.first;
                len += 2;
            }
        }
        false
    }
}

/// Fills node `at` for `triangles` (from `offset` in the whole list), splitting them in two
/// at the median of the centroids along their longest extent while they are too many.
fn split(vertices: &[Point3], triangles: &mut [[u32; 3]], offset: usize, at: usize, nodes: &mut Vec<Node>) {
    let corners = |points: &mut dyn Iterator<Item = Vector3>| {
        points.fold((Vector3::repeat(Real::INFINITY), Vector3::repeat(Real::NEG_INFINITY)), |(lo, hi), p| {
            (lo.inf(&p), hi.sup(&p))
        })
    };
    let (lo, hi) = corners(&mut triangles.iter().flatten().map(|&v| vertices[v as usize].coords));
    let (centre, half) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
    let radius =
        triangles.iter().flatten().map(|&v| (vertices[v as usize].coords - centre).norm()).fold(0.0, Real::max);
    if triangles.len() <= LEAF_TRIANGLES {
        nodes[at] = Node { centre, half, radius, first: offset as u32, count: triangles.len() as u32 };
        return;
    }
    let centroid = |t: &[u32; 3]| t.iter().map(|&v| vertices[v as usize].coords).sum::<Vector3>();
    let (clo, chi) = corners(&mut triangles.iter().map(centroid));
    let axis = (chi - clo).imax();
    let middle = triangles.len() / 2;
    triangles.select_nth_unstable_by(middle, |a, b| centroid(a)[axis].total_cmp(&centroid(b)[axis]));
    let first = nodes.len();
    nodes[at] = Node { centre, half, radius, first: first as u32, count: 0 };
    nodes.extend([nodes[at]; 2]);
    let (left, right) = triangles.split_at_mut(middle);
    split(vertices, left, offset, first, nodes);
    split(vertices, right, offset + middle, first + 1, nodes);
}

/// Lower bounds on the distance from a point to a static mesh's surface (its frame), from a
/// grid about its box: per cell, the distance from the cell's centre to the nearest centre
/// of a cell the surface may cross (an exact Euclidean distance transform), less half a
/// cell's diagonal. A point's bound is its cell's less its distance from the cell's centre
/// (the distance to the surface changes no faster than the point moves); beyond the grid,
/// the distance to the mesh's box.
#[derive(Clone, Debug)]
pub struct DistanceBounds {
    /// The box of the mesh.
    mins: Vector3,
    maxs: Vector3,
    /// The grid's lowest corner, cell size and cells per axis.
    origin: Vector3,
    cell: Real,
    dims: [usize; 3],
    /// Per cell (x slowest, z fastest), its centre's bound, rounded down.
    bounds: Vec<f32>,
}

impl DistanceBounds {
    /// The bounds of `mesh` (empty when it has no triangles: every bound is then the box's).
    #[must_use]
    pub fn new(mesh: &TriMesh) -> Self {
        let vertices = mesh.vertices();
        let (mins, maxs) = vertices
            .iter()
            .fold((Vector3::repeat(Real::INFINITY), Vector3::repeat(Real::NEG_INFINITY)), |(lo, hi), p| {
                (lo.inf(&p.coords), hi.sup(&p.coords))
            });
        let extent = (maxs - mins).max();
        if mesh.indices().is_empty() || extent.is_nan() || extent <= 0.0 {
            return DistanceBounds { mins, maxs, origin: mins, cell: 1.0, dims: [0; 3], bounds: Vec::new() };
        }
        let cell = extent / CELLS_PER_SIDE;
        let origin = mins - Vector3::repeat(PAD_CELLS as Real * cell);
        let dims = [0, 1, 2].map(|k| ((maxs[k] - mins[k]) / cell).ceil() as usize + 2 * PAD_CELLS + 1);
        let mut grid = DistanceBounds { mins, maxs, origin, cell, dims, bounds: Vec::new() };
        let crossed = grid.crossed_cells(mesh);
        let squared = squared_distance_transform(&crossed, dims);
        let half_diagonal = 0.5 * 3f64.sqrt() * cell;
        grid.bounds = squared.iter().map(|&d2| round_down((d2.sqrt() * cell - half_diagonal).max(0.0))).collect();
        grid
    }

    /// Cells whose centre lies within half a diagonal of a triangle: every cell the surface
    /// crosses, and a few it only grazes.
    fn crossed_cells(&self, mesh: &TriMesh) -> Vec<bool> {
        let mut crossed = vec![false; self.dims.iter().product()];
        let reach = 0.5 * 3f64.sqrt() * self.cell * (1.0 + 1e-9);
        let vertices = mesh.vertices();
        for &[a, b, c] in mesh.indices() {
            let tri = [vertices[a as usize], vertices[b as usize], vertices[c as usize]];
            // A centre farther than `reach` from the triangle's plane is farther from it.
            let normal = (tri[1] - tri[0]).cross(&(tri[2] - tri[0])).try_normalize(0.0);
            let lo = tri[0].coords.inf(&tri[1].coords).inf(&tri[2].coords);
            let hi = tri[0].coords.sup(&tri[1].coords).sup(&tri[2].coords);
            let range = |k: usize| {
                let first = ((lo[k] - reach - self.origin[k]) / self.cell - 0.5).floor().max(0.0) as usize;
                let last = (((hi[k] + reach - self.origin[k]) / self.cell - 0.5).ceil().max(0.0) as usize)
                    .min(self.dims[k] - 1);
                first..=last
            };
            for i in range(0) {
                for j in range(1) {
                    for k in range(2) {
                        let centre = self.centre([i, j, k]);
                        if normal.is_some_and(|n| n.dot(&(centre - tri[0])).abs() > reach) {
                            continue;
                        }
                        if point_triangle_distance_squared(&centre, &tri) <= reach * reach {
                            crossed[self.index([i, j, k])] = true;
                        }
                    }
                }
            }
        }
        crossed
    }

    fn index(&self, c: [usize; 3]) -> usize {
        (c[0] * self.dims[1] + c[1]) * self.dims[2] + c[2]
    }

    fn centre(&self, c: [usize; 3]) -> Point3 {
        Point3::from(self.origin + Vector3::new(c[0] as Real + 0.5, c[1] as Real + 0.5, c[2] as Real + 0.5) * self.cell)
    }

    /// A lower bound on the distance from `p` (the mesh's frame) to the mesh's surface.
    #[must_use]
    pub fn at(&self, p: &Point3) -> Real {
        let local = (p.coords - self.origin) / self.cell;
        let inside = (0..3).all(|k| local[k] >= 0.0 && local[k] < self.dims[k] as Real);
        if !inside {
            return (self.mins - p.coords).sup(&(p.coords - self.maxs)).sup(&Vector3::zeros()).norm();
        }
        let c = [0, 1, 2].map(|k| local[k] as usize);
        let from_centre =
            (local - Vector3::new(c[0] as Real + 0.5, c[1] as Real + 0.5, c[2] as Real + 0.5)) * self.cell;
        Real::from(self.bounds[self.index(c)]) - from_centre.norm()
    }

    /// Whether the surface surely passes within `r` of `p` (the mesh's frame), by
    /// [`DistanceBounds::upper_at`]; a point farther than `r` from the mesh's box is
    /// answered first, from the box.
    #[must_use]
    pub fn surely_within(&self, p: &Point3, r: Real) -> bool {
        let beyond_box = (self.mins - p.coords).sup(&(p.coords - self.maxs)).sup(&Vector3::zeros());
        beyond_box.norm_squared() < r * r && self.upper_at(p) < r
    }

    /// An upper bound on the distance from `p` (the mesh's frame) to the mesh's surface
    /// (infinite for a mesh without triangles): the surface passes within half a diagonal of the nearest
    /// seed cell's centre, which lies the stored bound plus half a diagonal from the cell's.
    #[must_use]
    pub fn upper_at(&self, p: &Point3) -> Real {
        if self.bounds.is_empty() {
            return Real::INFINITY;
        }
        // Beyond the grid, the bound at the nearest grid point plus the way there.
        let local = (p.coords - self.origin) / self.cell;
        let clamped = Vector3::from_fn(|k, _| local[k].clamp(0.0, self.dims[k] as Real - 1e-9));
        let outside = (clamped - local).norm() * self.cell;
        let local = clamped;
        let c = [0, 1, 2].map(|k| local[k] as usize);
        let from_centre =
            (local - Vector3::new(c[0] as Real + 0.5, c[1] as Real + 0.5, c[2] as Real + 0.5)) * self.cell;
        // The stored bound was rounded down to an f32, and the seeds' reach has 1e-9 of slack.
        let stored = Real::from(self.bounds[self.index(c)]) * (1.0 + 1e-6);
        stored + 3f64.sqrt() * self.cell * (1.0 + 1e-6) + from_centre.norm() + outside
    }
}

/// The largest `f32` not above `x >= 0`.
fn round_down(x: Real) -> f32 {
    let y = x as f32;
    if Real::from(y) > x {
        f32::from_bits(y.to_bits() - 1)
    } else {
        y
    }
}

/// Per cell of the grid `dims`, the squared distance (in cells, between centres) to the
/// nearest `seed` cell (infinite when there is none): three passes of the exact 1-D lower
/// envelope of parabolas (Felzenszwalb and Huttenlocher 2012), one per axis.
fn squared_distance_transform(seeds: &[bool], dims: [usize; 3]) -> Vec<Real> {
    let mut d: Vec<Real> = seeds.iter().map(|&s| if s { 0.0 } else { Real::INFINITY }).collect();
    let strides = [dims[1] * dims[2], dims[2], 1];
    let longest = dims.iter().copied().max().unwrap_or(0);
    let (mut line, mut out) = (vec![0.0; longest], vec![0.0; longest]);
    let mut envelope = Envelope::with_capacity(longest);
    for axis in 0..3 {
        let n = dims[axis];
        let others: Vec<usize> = (0..3).filter(|&k| k != axis).collect();
        for a in 0..dims[others[0]] {
            for b in 0..dims[others[1]] {
                let start = a * strides[others[0]] + b * strides[others[1]];
                for (i, value) in line[..n].iter_mut().enumerate() {
                    *value = d[start + i * strides[axis]];
                }
                envelope.transform(&line[..n], &mut out[..n]);
                for (i, value) in out[..n].iter().enumerate() {
                    d[start + i * strides[axis]] = *value;
                }
            }
        }
    }
    d
}

/// Buffers of the 1-D transform: the parabolas of the lower envelope and their bounds.
struct Envelope {
    vertex: Vec<usize>,
    from: Vec<Real>,
}

impl Envelope {
    fn with_capacity(n: usize) -> Self {
        Envelope { vertex: Vec::with_capacity(n), from: Vec::with_capacity(n + 1) }
    }

    /// `out[q] = min over p of (q - p)^2 + f[p]`.
    fn transform(&mut self, f: &[Real], out: &mut [Real]) {
        self.vertex.clear();
        self.from.clear();
        for (q, &fq) in f.iter().enumerate() {
            if !fq.is_finite() {
                continue;
            }
            // Where the parabola of q overtakes that of the envelope's last vertex.
            while let Some(&p) = self.vertex.last() {
                let s = ((fq + (q * q) as Real) - (f[p] + (p * p) as Real)) / (2.0 * (q - p) as Real);
                if s <= *self.from.last().expect("one bound per vertex") {
                    self.vertex.pop();
                    self.from.pop();
                } else {
                    self.from.push(s);
                    break;
                }
            }
            if self.vertex.is_empty() {
                self.from.push(Real::NEG_INFINITY);
            }
            self.vertex.push(q);
        }
        if self.vertex.is_empty() {
            out.fill(Real::INFINITY);
            return;
        }
        self.from.push(Real::INFINITY);
        let mut k = 0;
        for (q, value) in out.iter_mut().enumerate() {
            while self.from[k + 1] < q as Real {
                k += 1;
            }
            let p = self.vertex[k];
            *value = (q as Real - p as Real).powi(2) + f[p];
        }
    }
}

/// A static triangle mesh prepared for [`meshes_within`]: its tree and distance bounds.
#[derive(Clone, Debug)]
pub struct MeshObstacle {
    /// Its triangles' tree.
    pub tree: MeshTree,
    /// Lower bounds on the distance to its surface.
    pub bounds: DistanceBounds,
}

impl MeshObstacle {
    /// Prepares `mesh`.
    #[must_use]
    pub fn new(mesh: &TriMesh) -> Self {
        MeshObstacle { tree: MeshTree::new(mesh), bounds: DistanceBounds::new(mesh) }
    }
}

/// Whether the surfaces of `m1` at `p1` and `m2` at `p2` come within `margin` of each other
/// (a mesh wholly inside the other, surfaces apart, is not detected; as for parry's meshes).
#[must_use]
pub fn meshes_within(p1: &Isometry3, m1: &MeshTree, p2: &Isometry3, m2: &MeshObstacle, margin: Real) -> bool {
    // m1's balls and triangles are brought into m2's frame.
    let p12 = p2.inv_mul(p1);
    let rotation: Matrix3 = p12.rotation.to_rotation_matrix().into_inner();
    let margin2 = margin * margin;
    // How far the bounds clear a node's ball (kept while not positive).
    let clearance = |i: u32| {
        let node = &m1.nodes[i as usize];
        let centre = Point3::from(rotation * node.centre + p12.translation.vector);
        m2.bounds.at(&centre) - (node.radius + margin + SLACK)
    };
    if clearance(0) > 0.0 {
        return false;
    }
    let mut stack = [0u32; STACK_NODES];
    let mut len = 1;
    while len > 0 {
        len -= 1;
        let node = &m1.nodes[stack[len] as usize];
        if node.is_leaf() {
            let near = (node.first..node.first + node.count)
                .any(|t| m2.tree.near_triangle(&m1.triangle(t as usize).map(|p| p12 * p), margin, margin2));
            if near {
                return true;
            }
            continue;
        }
        // The nearer child is searched first: a close pair, when there is one, is found sooner.
        let (a, b) = (clearance(node.first), clearance(node.first + 1));
        let children =
            if a <= b { [(node.first + 1, b), (node.first, a)] } else { [(node.first, a), (node.first + 1, b)] };
        for (child, clear) in children {
            if clear <= 0.0 {
                stack[len] = child;
                len += 1;
            }
        }
    }
    false
}

/// Whether two triangles come within `sqrt(margin2)` of each other: some edge of one comes
/// that close to the other (an edge of one crosses the other when they intersect).
fn triangles_within(a: &[Point3; 3], b: &[Point3; 3], margin2: Real) -> bool {
    // Most pairs the boxes let through lie apart on either side of one's plane (two nested
    // surfaces a millimetre apart): a cheap exact rejection before the edge distances.
    let margin = margin2.sqrt();
    if beyond_plane(a, b, margin) || beyond_plane(b, a, margin) {
        return false;
    }
    (0..3).any(|e| segment_triangle_distance_squared(&a[e], &a[(e + 1) % 3], b) <= margin2)
        || (0..3).any(|e| segment_triangle_distance_squared(&b[e], &b[(e + 1) % 3], a) <= margin2)
}

/// Whether every vertex of `a` lies farther than `margin` from the plane of `b`, on one side.
fn beyond_plane(a: &[Point3; 3], b: &[Point3; 3], margin: Real) -> bool {
    let n = (b[1] - b[0]).cross(&(b[2] - b[0]));
    let norm = n.norm();
    if norm < 1e-300 {
        return false;
    }
    let d = a.map(|p| n.dot(&(p - b[0])) / norm);
    d.iter().all(|&x| x > margin) || d.iter().all(|&x| x < -margin)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::UnitQuaternion;
    use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
    use parry3d_f64::query::{self, PointQuery};
    use parry3d_f64::shape::Ball;
    use rand::{Rng, SeedableRng};

    fn sphere_mesh(radius: Real) -> TriMesh {
        let (vertices, indices) = Ball::new(radius).to_trimesh(12, 8);
        TriMesh::new(vertices, indices).expect("valid mesh")
    }

    pub(super) fn bundled_mesh(name: &str) -> TriMesh {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenes/meshes/{name}.obj"));
        let text = std::fs::read_to_string(path).expect("bundled mesh");
        let (mut vertices, mut indices) = (Vec::new(), Vec::new());
        for line in text.lines() {
            let mut words = line.split_whitespace();
            let kind = words.next().filter(|&k| k == "v" || k == "f");
            let numbers: Vec<Real> =
                if kind.is_some() { words.map(|w| w.parse().expect("a number")).collect() } else { Vec::new() };
            match kind {
                Some("v") => vertices.push(Point3::new(numbers[0], numbers[1], numbers[2])),
                Some("f") => indices.push([0, 1, 2].map(|k| numbers[k] as u32 - 1)),
                _ => {}
            }
        }
        TriMesh::new(vertices, indices).expect("valid mesh")
    }

    /// The test before the bounds, through parry's BVH one box at a time: the reference the
    /// descent must agree with.
    pub(super) fn meshes_within_by_parry_bvh(
        p1: &Isometry3,
        m1: &TriMesh,
        p2: &Isometry3,
        m2: &TriMesh,
        margin: Real,
    ) -> bool {
        let p12 = p2.inv_mul(p1);
        let (v1, t1) = (m1.vertices(), m1.indices());
        let (v2, t2) = (m2.vertices(), m2.indices());
        let box2_in_1 = m2.local_aabb().transform_by(&p12.inverse()).loosened(margin);
        let near = m1.bvh().intersect_aabb(&box2_in_1).any(|i| {
            let [a, b, c] = t1[i as usize];
            let tri1 = [p12 * v1[a as usize], p12 * v1[b as usize], p12 * v1[c as usize]];
            let aabb = Aabb::from_points_ref(&tri1).loosened(margin);
            let close = m2.bvh().intersect_aabb(&aabb).any(|j| {
                let [d, e, f] = t2[j as usize];
                triangles_within(&tri1, &[v2[d as usize], v2[e as usize], v2[f as usize]], margin * margin)
            });
            close
        });
        near
    }

    #[test]
    fn every_triangle_lies_in_the_box_and_ball_of_each_node_above_it() {
        let mesh = bundled_mesh("bulb");
        let tree = MeshTree::new(&mesh);
        let mut sorted = tree.triangles.clone();
        let mut original = mesh.indices().to_vec();
        sorted.sort_unstable();
        original.sort_unstable();
        assert_eq!(sorted, original, "the tree holds every triangle once");
        let holds = |n: &Node, p: &Point3| {
            (0..3).all(|k| (p[k] - n.centre[k]).abs() <= n.half[k] + 1e-15)
                && (p.coords - n.centre).norm() <= n.radius + 1e-15
        };
        let mut stack = vec![(0usize, Vec::<usize>::new())];
        while let Some((i, mut chain)) = stack.pop() {
            let node = tree.nodes[i];
            chain.push(i);
            if node.is_leaf() {
                assert!(node.count as usize <= LEAF_TRIANGLES);
                for t in node.first..node.first + node.count {
                    for p in tree.triangle(t as usize) {
                        assert!(
                            chain.iter().all(|&n| holds(&tree.nodes[n], &p)),
                            "triangle {t} outside node chain {chain:?}"
                        );
                    }
                }
            } else {
                stack.push((node.first as usize, chain.clone()));
                stack.push((node.first as usize + 1, chain));
            }
        }
    }

    #[test]
    fn the_distance_transform_matches_brute_force() {
        let dims = [7, 5, 9];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let seeds: Vec<bool> = (0..dims.iter().product()).map(|_| rng.random::<Real>() < 0.03).collect();
        assert!(seeds.iter().filter(|&&s| s).count() >= 3);
        let d = squared_distance_transform(&seeds, dims);
        let cell = |i: usize| [i / (dims[1] * dims[2]), (i / dims[2]) % dims[1], i % dims[2]];
        for (i, &value) in d.iter().enumerate() {
            let brute = (0..seeds.len())
                .filter(|&j| seeds[j])
                .map(|j| (0..3).map(|k| (cell(i)[k] as Real - cell(j)[k] as Real).powi(2)).sum::<Real>())
                .fold(Real::INFINITY, Real::min);
            assert_eq!(value, brute, "cell {:?}", cell(i));
        }
    }

    #[test]
    fn the_distance_bounds_bracket_the_distance_to_the_surface() {
        // Points about the socket, in and beyond the grid: the lower bound is at most the
        // exact distance and the upper bound at least, each within a few cells of it near
        // the surface (else the lower would clear little and the upper prove no collision).
        let socket = bundled_mesh("socket");
        let bounds = DistanceBounds::new(&socket);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let (mut below, mut above): (Real, Real) = (0.0, 0.0);
        for _ in 0..30_000 {
            let p = Point3::new(
                rng.random_range(-0.08..0.08),
                rng.random_range(-0.08..0.08),
                rng.random_range(-0.07..0.11),
            );
            let exact = (socket.project_local_point(&p, false).point - p).norm();
            let (lower, upper) = (bounds.at(&p), bounds.upper_at(&p));
            assert!(
                lower <= exact && exact <= upper,
                "bounds {lower} and {upper} do not hold the distance {exact} at {p}"
            );
            assert!(!bounds.surely_within(&p, exact * 0.999), "surely within less than the distance at {p}");
            // Within the grid's padding of the surface (beyond it, the box's distance).
            if exact < PAD_CELLS as Real * bounds.cell {
                (below, above) = (below.max(exact - lower), above.max(upper - exact));
            }
        }
        let diagonal = 3f64.sqrt() * bounds.cell;
        assert!(
            below < 2.0 * diagonal,
            "lower bounds as much as {below} m below the distance (cells of {} m)",
            bounds.cell
        );
        assert!(
            above < 3.0 * diagonal,
            "upper bounds as much as {above} m above the distance (cells of {} m)",
            bounds.cell
        );
    }

    #[test]
    fn agrees_with_parry_closest_points_on_random_poses() {
        let (m1, m2) = (sphere_mesh(0.03), sphere_mesh(0.02));
        let (t1, o2) = (MeshTree::new(&m1), MeshObstacle::new(&m2));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let margin = 1e-3;
        let (mut near, mut apart) = (0, 0);
        for _ in 0..3000 {
            let t = Vector3::new(
                rng.random_range(-0.06..0.06),
                rng.random_range(-0.06..0.06),
                rng.random_range(-0.06..0.06),
            );
            let axis =
                nalgebra::Unit::new_normalize(Vector3::new(rng.random(), rng.random(), rng.random::<Real>() + 0.1));
            let p1 = Isometry3::from_parts(
                Vector3::new(0.001, -0.002, 0.0).into(),
                UnitQuaternion::from_axis_angle(&axis, 0.4),
            );
            let p2 =
                Isometry3::from_parts(t.into(), UnitQuaternion::from_axis_angle(&axis, rng.random_range(0.0..3.0)));
            let parry =
                !matches!(query::closest_points(&p1, &m1, &p2, &m2, margin), Ok(query::ClosestPoints::Disjoint));
            // Distances within 1e-9 of the margin may go either way.
            let d = query::distance(&p1, &m1, &p2, &m2).unwrap();
            if (d - margin).abs() < 1e-9 {
                continue;
            }
            assert_eq!(meshes_within(&p1, &t1, &p2, &o2, margin), parry, "distance {d}");
            if parry {
                near += 1
            } else {
                apart += 1
            }
        }
        assert!(near > 100 && apart > 100, "near {near}, apart {apart}");
    }

    #[test]
    fn the_bulb_against_its_socket_agrees_with_the_test_through_parry_bvh() {
        // The bulb task's meshes, the bulb about the socket's rim and bore where the two come
        // within a few millimetres: the descent must give what the box queries gave.
        let (bulb, socket) = (bundled_mesh("bulb"), bundled_mesh("socket"));
        let (bulb_tree, socket_obstacle) = (MeshTree::new(&bulb), MeshObstacle::new(&socket));
        let socket_pose = Isometry3::translation(0.0, 0.0, 0.126);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (mut near, mut near_misses) = (0, 0);
        for i in 0..4000 {
            // Half the poses upright or nearly so, the cap about the bore (the passage).
            let rotation = if i % 2 == 0 {
                UnitQuaternion::from_euler_angles(
                    rng.random_range(-0.08..0.08),
                    rng.random_range(-0.08..0.08),
                    rng.random_range(0.0..6.3),
                )
            } else {
                crate::config::random_rotation(&mut rng)
            };
            let centre =
                Vector3::new(rng.random_range(-0.03..0.03), rng.random_range(-0.03..0.03), rng.random_range(0.04..0.2));
            let pose = Isometry3::from_parts(centre.into(), rotation);
            let margin = if i % 3 == 0 { 1e-3 } else { 1e-4 };
            let reference = meshes_within_by_parry_bvh(&pose, &bulb, &socket_pose, &socket, margin);
            assert_eq!(
                meshes_within(&pose, &bulb_tree, &socket_pose, &socket_obstacle, margin),
                reference,
                "pose {pose:?}"
            );
            near += usize::from(reference);
            near_misses +=
                usize::from(!reference && meshes_within_by_parry_bvh(&pose, &bulb, &socket_pose, &socket, 5e-3));
        }
        assert!(near > 500 && near_misses > 200, "near {near}, within 5 mm but apart {near_misses}");
    }
}
