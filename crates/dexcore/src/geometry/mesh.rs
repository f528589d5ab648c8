//! Triangle meshes: the polyhedral object surfaces of thesis 3.3.
//!
//! The thesis approximates every object surface by a polyhedron made only of triangles
//! ("que l'on supposera uniquement composé de facettes triangulaires"). This module holds that
//! polyhedron as plain data ([`TriangleMesh`]), checks that it bounds a solid
//! ([`TriangleMesh::validate`]: closed, manifold, consistently and outward oriented, no
//! degenerate triangle), and reads it from OBJ or STL files ([`load_mesh`]).
//!
//! Topology checks work on *welded* vertices (positions equal within [`WELD_TOLERANCE`] of the
//! bounding-box diagonal), because STL files and some OBJ exporters share no vertex between
//! triangles. Vertex indices in error messages are 0-based indices of the input vertex array;
//! for welded duplicates, the smallest such index.

mod obj;
mod stl;

/// aHash: keyed per process like the standard hasher (no crafted mesh can make the grid
/// quadratic), and several times faster on the small integer keys of vertex cells and edges.
type HashMap<K, V> = std::collections::HashMap<K, V, ahash::RandomState>;
use std::path::Path;

use crate::math::{Isometry3, Point3, Real, Vector3};
use crate::{Error, Result};

/// Fewest triangles of a closed surface (a tetrahedron).
pub const MIN_TRIANGLES: usize = 4;
/// Vertices closer than this fraction of the bounding-box diagonal are one vertex.
pub const WELD_TOLERANCE: Real = 1e-12;
/// A triangle whose area is below this fraction of the squared bounding-box diagonal is degenerate.
pub const DEGENERATE_AREA: Real = 1e-14;

/// A triangle mesh: vertex positions and counter-clockwise (outward) vertex-index triples.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    /// Vertex positions, in the object frame.
    pub vertices: Vec<Point3>,
    /// Triangles as indices into `vertices`, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// How one undirected edge is used by the triangles (for the topology checks).
#[derive(Clone, Copy)]
struct EdgeUse {
    /// Number of triangles using the edge.
    count: u32,
    /// How many of them traverse it from the smaller to the larger vertex index.
    forward: u32,
    /// The first two triangles using it.
    first: u32,
    second: u32,
}

impl TriangleMesh {
    /// A mesh from its vertices and triangles (not validated: see [`TriangleMesh::validate`]).
    #[must_use]
    pub fn new(vertices: Vec<Point3>, triangles: Vec<[u32; 3]>) -> Self {
        Self { vertices, triangles }
    }

    /// The corners of triangle `t`.
    ///
    /// # Panics
    /// If `t` or one of its indices is out of range.
    #[must_use]
    pub fn triangle_points(&self, t: usize) -> [Point3; 3] {
        self.triangles[t].map(|i| self.vertices[i as usize])
    }

    /// The axis-aligned bounding box `(mins, maxs)` of the vertices (inverted when empty).
    #[must_use]
    pub fn bounding_box(&self) -> (Point3, Point3) {
        let mut mins = Point3::from(Vector3::repeat(Real::INFINITY));
        let mut maxs = Point3::from(Vector3::repeat(Real::NEG_INFINITY));
        for v in &self.vertices {
            mins = mins.inf(v);
            maxs = maxs.sup(v);
        }
        (mins, maxs)
    }

    /// Length of the bounding-box diagonal: the scale the tolerances are relative to.
    #[must_use]
    pub fn diagonal(&self) -> Real {
        if self.vertices.is_empty() {
            return 0.0;
        }
        let (mins, maxs) = self.bounding_box();
        (maxs - mins).norm()
    }

    /// Total area of the triangles.
    #[must_use]
    pub fn area(&self) -> Real {
        (0..self.triangles.len()).map(|t| scaled_normal(&self.triangle_points(t)).norm() / 2.0).sum()
    }

    /// Signed enclosed volume: positive when the triangles face outward (divergence theorem).
    #[must_use]
    pub fn signed_volume(&self) -> Real {
        // Tetrahedra from the box centre rather than the origin: less cancellation far from it.
        let (mins, maxs) = self.bounding_box();
        let o = nalgebra::center(&mins, &maxs);
        (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.triangle_points(t);
                (a - o).dot(&(b - o).cross(&(c - o))) / 6.0
            })
            .sum()
    }

    /// Reverses the orientation of every triangle (in place).
    pub fn reverse(&mut self) {
        for t in &mut self.triangles {
            t.swap(1, 2);
        }
    }

    /// The mesh with every triangle's orientation reversed.
    #[must_use]
    pub fn reversed(mut self) -> Self {
        self.reverse();
        self
    }

    /// The mesh with every vertex mapped by `pose` (`p -> pose * p`).
    #[must_use]
    pub fn transformed(mut self, pose: &Isometry3) -> Self {
        for v in &mut self.vertices {
            *v = pose * *v;
        }
        self
    }

    /// The mesh with every vertex multiplied by `scale` about the origin.
    #[must_use]
    pub fn scaled(mut self, scale: Real) -> Self {
        for v in &mut self.vertices {
            *v *= scale;
        }
        self
    }

    /// Merges duplicate vertices (within [`WELD_TOLERANCE`]) and drops unused ones, in place.
    /// Triangle order is kept, so triangle ids are unchanged.
    pub fn weld(&mut self) {
        *self = self.welded();
    }

    /// The mesh with duplicate vertices merged and unused ones dropped; see [`TriangleMesh::weld`].
    #[must_use]
    pub fn welded(&self) -> Self {
        let classes = self.vertex_classes();
        let mut new_index = vec![u32::MAX; self.vertices.len()];
        let mut vertices = Vec::new();
        let mut remap = |i: u32| {
            let rep = classes[i as usize] as usize;
            if new_index[rep] == u32::MAX {
                new_index[rep] = vertices.len() as u32;
                vertices.push(self.vertices[rep]);
            }
            new_index[rep]
        };
        let triangles = self.triangles.iter().map(|t| t.map(&mut remap)).collect();
        Self { vertices, triangles }
    }

    /// Checks that the mesh bounds a solid, and says exactly what is wrong when it does not.
    ///
    /// In order: at least [`MIN_TRIANGLES`] triangles; finite vertices; indices in range; no
    /// degenerate triangle; every edge used by exactly two triangles (closed, manifold), in
    /// opposite directions (consistent orientation); positive enclosed volume (outward faces).
    /// Duplicate vertices are welded before the topology checks.
    ///
    /// # Errors
    /// [`Error::Mesh`] naming `file` and the first defect found.
    pub fn validate(&self, file: &Path) -> Result<()> {
        match self.defect() {
            Some(reason) => Err(Error::mesh(file, reason)),
            None => Ok(()),
        }
    }

    /// The first defect of the mesh, as a sentence, or `None` if it is a valid closed surface.
    fn defect(&self) -> Option<String> {
        self.count_defect().or_else(|| self.finite_defect()).or_else(|| self.index_defect()).or_else(|| {
            let classes = self.vertex_classes();
            let canon: Vec<[u32; 3]> = self.triangles.iter().map(|t| t.map(|i| classes[i as usize])).collect();
            self.degenerate_defect(&canon).or_else(|| edge_defect(&canon)).or_else(|| self.volume_defect())
        })
    }

    fn count_defect(&self) -> Option<String> {
        let n = self.triangles.len();
        (n < MIN_TRIANGLES).then(|| format!("has {n} triangles; a closed surface needs at least {MIN_TRIANGLES}"))
    }

    fn finite_defect(&self) -> Option<String> {
        let (i, v) = self.vertices.iter().enumerate().find(|(_, v)| !crate::math::all_finite(v.coords.as_slice()))?;
        Some(format!("vertex {i} is not finite: ({}, {}, {})", v.x, v.y, v.z))
    }

    fn index_defect(&self) -> Option<String> {
        let n = self.vertices.len();
        self.triangles.iter().enumerate().find_map(|(t, tri)| {
            let bad = tri.iter().find(|&&i| i as usize >= n)?;
            Some(format!("triangle {t} refers to vertex {bad}, but there are only {n} vertices"))
        })
    }

    fn degenerate_defect(&self, canon: &[[u32; 3]]) -> Option<String> {
        let min_area = DEGENERATE_AREA * self.diagonal().powi(2);
        canon.iter().enumerate().find_map(|(t, &[a, b, c])| {
            if a == b || b == c || c == a {
                return Some(format!(
                    "triangle {t} is degenerate: two of its corners are the same vertex \
                     ({a}, {b}, {c} after merging duplicates)"
                ));
            }
            let area = scaled_normal(&self.triangle_points(t)).norm() / 2.0;
            let reason = || format!("triangle {t} is degenerate: zero area ({area:e}) relative to the mesh size");
            (area <= min_area).then(reason)
        })
    }

    fn volume_defect(&self) -> Option<String> {
        let volume = self.signed_volume();
        if volume < 0.0 {
            Some(format!(
                "faces point inward (signed volume {volume:e} < 0): reverse the vertex order of every triangle"
            ))
        } else if volume <= DEGENERATE_AREA * self.diagonal().powi(3) {
            Some(format!("encloses no volume (signed volume {volume:e})"))
        } else {
            None
        }
    }

    /// For each vertex, the smallest index of a vertex within the weld tolerance of it
    /// (itself when it has no earlier duplicate). Vertices must be finite.
    fn vertex_classes(&self) -> Vec<u32> {
        let eps = WELD_TOLERANCE * self.diagonal();
        if eps <= 0.0 || !eps.is_finite() {
            // All vertices coincide (or there are none): one class.
            return vec![0; self.vertices.len()];
        }
        // A hash grid of cell side 2 eps: the points within eps of p lie in p's cell and, along
        // each axis, the neighbour on the side of p's half of its cell: eight cells.
        let side = 2.0 * eps;
        let mut grid: HashMap<[i64; 3], Vec<u32>> =
            HashMap::with_capacity_and_hasher(self.vertices.len(), Default::default());
        let mut classes = Vec::with_capacity(self.vertices.len());
        for (i, p) in self.vertices.iter().enumerate() {
            let scaled = p.coords / side;
            let c = scaled.map(|x| x.floor() as i64);
            let toward = scaled.zip_map(&c, |x, c| if x - c as Real >= 0.5 { 1 } else { -1 });
            let best = (0..8)
                .filter_map(|k| {
                    let pick = |axis: usize| if k >> axis & 1 == 1 { toward[axis] } else { 0 };
                    grid.get(&[c.x + pick(0), c.y + pick(1), c.z + pick(2)])
                })
                .flatten()
                .copied()
                .filter(|&r| (self.vertices[r as usize] - p).norm() <= eps)
                .min();
            classes.push(best.unwrap_or_else(|| {
                grid.entry([c.x, c.y, c.z]).or_default().push(i as u32);
                i as u32
            }));
        }
        classes
    }
}

/// `(b - a) x (c - a)`: twice the area times the unit normal.
pub(crate) fn scaled_normal([a, b, c]: &[Point3; 3]) -> Vector3 {
    (b - a).cross(&(c - a))
}

/// The edges of a triangle as directed pairs, in traversal order.
fn directed_edges(&[a, b, c]: &[u32; 3]) -> [(u32, u32); 3] {
    [(a, b), (b, c), (c, a)]
}

/// Undirected key of a directed edge.
fn edge_key((a, b): (u32, u32)) -> (u32, u32) {
    (a.min(b), a.max(b))
}

/// The first topology defect (non-manifold, open, inconsistently oriented edge), reported in
/// triangle order so the message is deterministic.
fn edge_defect(canon: &[[u32; 3]]) -> Option<String> {
    let edges = edge_uses(canon);
    let first_edge = |pred: &dyn Fn(&EdgeUse) -> bool| {
        canon
            .iter()
            .enumerate()
            .find_map(|(t, tri)| directed_edges(tri).into_iter().find(|&e| pred(&edges[&edge_key(e)])).map(|e| (t, e)))
    };
    let how_many = |pred: &dyn Fn(&EdgeUse) -> bool| edges.values().filter(|u| pred(u)).count();

    let non_manifold = |u: &EdgeUse| u.count > 2;
    if let Some((_, e)) = first_edge(&non_manifold) {
        let (a, b) = edge_key(e);
        let users: Vec<String> = canon
            .iter()
            .enumerate()
            .filter(|(_, tri)| directed_edges(tri).iter().any(|&d| edge_key(d) == (a, b)))
            .map(|(t, _)| t.to_string())
            .collect();
        return Some(format!(
            "non-manifold edge ({a}, {b}) is used by {} triangles ({}); {} non-manifold edges in all",
            users.len(),
            users.join(", "),
            how_many(&non_manifold)
        ));
    }
    let open = |u: &EdgeUse| u.count == 1;
    if let Some((t, (a, b))) = first_edge(&open) {
        return Some(format!(
            "mesh is open: {} edges are used by only one triangle, e.g. edge ({a}, {b}) of triangle {t}",
            how_many(&open)
        ));
    }
    let same_direction = |u: &EdgeUse| u.count == 2 && u.forward != 1;
    let (_, (a, b)) = first_edge(&same_direction)?;
    let u = edges[&edge_key((a, b))];
    Some(format!(
        "inconsistent orientation: triangles {} and {} both traverse edge {a} -> {b} in the same direction \
         (one of them is flipped); {} such edges",
        u.first,
        u.second,
        how_many(&same_direction)
    ))
}

/// How every undirected edge is used.
fn edge_uses(canon: &[[u32; 3]]) -> HashMap<(u32, u32), EdgeUse> {
    let mut edges: HashMap<(u32, u32), EdgeUse> =
        HashMap::with_capacity_and_hasher(canon.len() * 3 / 2 + 1, Default::default());
    for (t, tri) in canon.iter().enumerate() {
        for e in directed_edges(tri) {
            let u = edges.entry(edge_key(e)).or_insert(EdgeUse { count: 0, forward: 0, first: 0, second: 0 });
            match u.count {
                0 => u.first = t as u32,
                1 => u.second = t as u32,
                _ => {}
            }
            u.count += 1;
            u.forward += u32::from(e.0 < e.1);
        }
    }
    edges
}

/// Reads a mesh file, chosen by extension (`.obj`, `.stl`, any case), and multiplies its
/// coordinates by `scale`. The mesh is not validated: see [`TriangleMesh::validate`].
///
/// OBJ: `v` and `f` statements (polygons fan-triangulated; `v`, `v/vt`, `v//vn`, `v/vt/vn`
/// index forms; negative indices count back from the last vertex); other standard statements
/// are ignored. STL: ASCII or binary.
///
/// # Errors
/// [`Error::Io`] if the file cannot be read; [`Error::Mesh`] if the extension is unknown, the
/// scale is not positive, or the content does not parse (with the line number for text files).
pub fn load_mesh(path: &Path, scale: Real) -> Result<TriangleMesh> {
    if !(scale > 0.0 && scale.is_finite()) {
        return Err(Error::mesh(path, format!("scale must be positive and finite, got {scale}")));
    }
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let parse: fn(&[u8], &Path) -> Result<TriangleMesh> = match ext.as_deref() {
        Some("obj") => obj::parse,
        Some("stl") => stl::parse,
        Some(other) => {
            return Err(Error::mesh(path, format!("unsupported mesh format `.{other}` (expected .obj or .stl)")))
        }
        None => return Err(Error::mesh(path, "no file extension (expected .obj or .stl)")),
    };
    let bytes = crate::files::read_bytes(path, crate::files::FileKind::Mesh)?;
    Ok(parse(&bytes, path)?.scaled(scale))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::primitives;

    fn box_mesh() -> TriangleMesh {
        primitives::cuboid(&Vector3::new(0.01, 0.02, 0.03)).unwrap()
    }

    fn reason(mesh: &TriangleMesh) -> String {
        match mesh.validate(Path::new("test.obj")) {
            Err(Error::Mesh { file, reason }) => {
                assert_eq!(file, Path::new("test.obj"));
                reason
            }
            other => panic!("expected a mesh error, got {other:?}"),
        }
    }

    /// A tetrahedron with outward faces on the given corners (first at the right angle).
    fn tetrahedron(o: Point3, s: Real) -> TriangleMesh {
        let v = vec![o, o + Vector3::x() * s, o + Vector3::y() * s, o + Vector3::z() * s];
        TriangleMesh::new(v, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    }

    #[test]
    fn valid_meshes_pass() {
        box_mesh().validate(Path::new("box")).unwrap();
        tetrahedron(Point3::origin(), 1.0).validate(Path::new("tet")).unwrap();
    }

    #[test]
    fn too_few_triangles() {
        let mut m = tetrahedron(Point3::origin(), 1.0);
        m.triangles.truncate(2);
        assert!(reason(&m).contains("has 2 triangles"), "{}", reason(&m));
    }

    #[test]
    fn open_mesh_names_the_hole() {
        let mut m = box_mesh();
        let removed = m.triangles.remove(5);
        let r = reason(&m);
        assert!(r.starts_with("mesh is open: 3 edges"), "{r}");
        // The named edge is an edge of the removed triangle.
        let e = r.split("e.g. edge (").nth(1).unwrap().split(')').next().unwrap();
        let ends: Vec<u32> = e.split(", ").map(|s| s.parse().unwrap()).collect();
        assert!(ends.iter().all(|v| removed.contains(v)), "{r} vs {removed:?}");
    }

    #[test]
    fn flipped_triangle_is_inconsistent() {
        let mut m = box_mesh();
        m.triangles[7].swap(0, 1);
        let r = reason(&m);
        assert!(r.starts_with("inconsistent orientation: triangles"), "{r}");
        assert!(r.contains(" 7 ") || r.contains("triangles 7"), "{r}");
        assert!(r.contains("3 such edges"), "{r}");
    }

    #[test]
    fn all_flipped_points_inward() {
        let r = reason(&box_mesh().reversed());
        assert!(r.starts_with("faces point inward"), "{r}");
    }

    #[test]
    fn degenerate_triangles() {
        let mut m = box_mesh();
        let [a, b, _] = m.triangle_points(3);
        m.vertices.push(nalgebra::center(&a, &b));
        let mid = m.vertices.len() as u32 - 1;
        m.triangles[3][2] = mid;
        assert!(reason(&m).starts_with("triangle 3 is degenerate: zero area"), "{}", reason(&m));
        let mut m = box_mesh();
        m.triangles[4][2] = m.triangles[4][0];
        assert!(reason(&m).starts_with("triangle 4 is degenerate: two of its corners"), "{}", reason(&m));
    }

    #[test]
    fn index_out_of_range() {
        let mut m = box_mesh();
        m.triangles[3][1] = 9999;
        let r = reason(&m);
        assert!(r.starts_with("triangle 3 refers to vertex 9999, but there are only"), "{r}");
    }

    #[test]
    fn nan_vertex() {
        let mut m = box_mesh();
        m.vertices[2].x = Real::NAN;
        assert!(reason(&m).starts_with("vertex 2 is not finite"), "{}", reason(&m));
        m.vertices[2].x = Real::INFINITY;
        assert!(reason(&m).starts_with("vertex 2 is not finite"), "{}", reason(&m));
    }

    #[test]
    fn non_manifold_edge() {
        // Two tetrahedra sharing only the edge (0, 1): that edge has four triangles.
        let mut m = tetrahedron(Point3::origin(), 1.0);
        let extra = [Point3::new(0.5, -1.0, -0.2), Point3::new(0.5, -0.2, -1.0)];
        m.vertices.extend(extra);
        // The second tetrahedron (0, 1, 4, 5), oriented outward.
        let map = [0u32, 1, 4, 5];
        let mut second = TriangleMesh::new(
            map.iter().map(|&i| m.vertices[i as usize]).collect(),
            vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]],
        );
        if second.signed_volume() < 0.0 {
            second.reverse();
        }
        m.triangles.extend(second.triangles.iter().map(|t| t.map(|i| map[i as usize])));
        let r = reason(&m);
        assert!(r.starts_with("non-manifold edge (0, 1) is used by 4 triangles"), "{r}");
    }

    #[test]
    fn duplicate_vertices_are_welded() {
        // A triangle soup (as in STL) is valid once welded.
        let m = box_mesh();
        let soup = TriangleMesh::new(
            (0..m.triangles.len()).flat_map(|t| m.triangle_points(t)).collect(),
            (0..m.triangles.len() as u32).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect(),
        );
        soup.validate(Path::new("soup")).unwrap();
        let w = soup.welded();
        assert_eq!(w.vertices.len(), m.vertices.len());
        assert_eq!(w.triangles.len(), m.triangles.len());
        assert!((w.signed_volume() - m.signed_volume()).abs() < 1e-15);
    }

    #[test]
    fn unreadable_and_unknown_files() {
        let missing = std::env::temp_dir().join("dexcore_geometry_no_such_file.obj");
        assert!(matches!(load_mesh(&missing, 1.0), Err(Error::Io { .. })));
        let r = load_mesh(Path::new("thing.ply"), 1.0).unwrap_err().to_string();
        assert!(r.contains("unsupported mesh format `.ply`"), "{r}");
    }
}
