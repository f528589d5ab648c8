//! Tessellated primitives (thesis 3.3: "any surface can be approximated by a polyhedron, with
//! the precision one wants").
//!
//! Every function returns a closed, outward, counter-clockwise [`TriangleMesh`] that passes
//! [`TriangleMesh::validate`], in the primitive's own frame (centred on the origin, axis z for
//! the solids of revolution). Vertices lie on the exact surface; no point of any triangle is
//! farther than `tol` from it (the *maximum deviation*). Segment counts are derived from `tol`
//! (chord sagitta, shared between the two curvature directions; the fewest subdivisions for
//! the sphere); the tests measure the deviation.
//!
//! - [`sphere`]: subdivided icosahedron (near-equilateral triangles everywhere).
//! - [`cuboid`]: flat, so exact; faces split into square-ish cells of at most 1/8 of the
//!   smallest dimension, so that sampling, projection and ray casts see no huge slivers.
//! - [`cylinder`], [`capsule`], [`torus`]: surfaces of revolution, built ring by ring; ring
//!   vertex counts follow the ring radius (spacing around a ring at most [`MAX_ASPECT`] times
//!   the spacing along the profile), so flat caps and poles have no fan of long slivers.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::Triangle;

use super::TriangleMesh;
use crate::error::Num;
use crate::math::{Point3, Real, Vector3};
use crate::{Error, Result};

/// Most triangles a primitive may have: a finer `tol` is an error rather than a huge mesh.
/// A scene's object costs about 2.5 kB and 25 us a triangle to build and index (a sphere of
/// 121,000 triangles: 300 MB and 3 s for `dex check-scene`), so this keeps one within about
/// 250 MB and 2 s; the bundled meshes have a few thousand.
pub const MAX_TRIANGLES: usize = 100_000;
/// Cells per box edge are capped at this (very elongated boxes get elongated cells).
pub const MAX_BOX_CELLS: usize = 256;
/// Box face cells are at most this fraction of the smallest box dimension.
pub const BOX_CELL_FRACTION: Real = 1.0 / 8.0;
/// On surfaces of revolution, the spacing around a ring is at most this times the spacing
/// along the profile.
pub const MAX_ASPECT: Real = 4.0;
/// Share of `tol` given to the profile (meridian) direction; the rest goes around the axis.
const PROFILE_SHARE: Real = 0.5;
/// Share of `tol` given to the direction around the axis (with margin for ring stitching).
const AROUND_SHARE: Real = 0.35;

/// A sphere of `radius` about the origin, at most `tol` from the exact sphere.
///
/// # Errors
/// [`Error::Argument`] if an argument is not positive and finite, or `tol` is so small the
/// mesh would exceed [`MAX_TRIANGLES`].
pub fn sphere(radius: Real, tol: Real) -> Result<TriangleMesh> {
    positive("sphere radius", radius)?;
    positive("sphere tolerance", tol)?;
    let m = icosphere_subdivisions(radius, tol)?;
    Ok(icosphere(radius, m))
}

/// A box of the given half extents about the origin (exact: the faces are flat).
///
/// # Errors
/// [`Error::Argument`] if a half extent is not positive and finite.
pub fn cuboid(half_extents: &Vector3) -> Result<TriangleMesh> {
    for h in half_extents.iter() {
        positive("box half extent", *h)?;
    }
    let cell = 2.0 * half_extents.min() * BOX_CELL_FRACTION;
    let cells = half_extents.map(|h| ((2.0 * h / cell - 1e-9).ceil() as usize).clamp(1, MAX_BOX_CELLS));
    let mut mesh = TriangleMesh::default();
    // (normal axis, u axis, v axis) with u x v = +normal; each used with sign +1 and -1.
    for (n, u, v) in [(0, 1, 2), (1, 2, 0), (2, 0, 1)] {
        for sign in [1.0, -1.0] {
            // Swapping u and v flips the face normal, as needed for the negative face.
            let (u, v) = if sign > 0.0 { (u, v) } else { (v, u) };
            box_face(&mut mesh, half_extents, [n, u, v], sign, [cells[u], cells[v]]);
        }
    }
    Ok(mesh.welded())
}

/// A closed cylinder of `radius` and height `2 * half_height`, axis z, centred on the origin,
/// flat caps included, at most `tol` from the exact surface.
///
/// # Errors
/// As [`sphere`].
pub fn cylinder(radius: Real, half_height: Real, tol: Real) -> Result<TriangleMesh> {
    positive("cylinder radius", radius)?;
    positive("cylinder half height", half_height)?;
    positive("cylinder tolerance", tol)?;
    // Only the direction around the axis is curved: all of tol goes there.
    let n = segments(radius, tol, TAU)?.max(8);
    let chord = 2.0 * radius * (PI / n as Real).sin();
    let rings_cap = ((radius / chord).ceil() as usize).max(1);
    let rings_side = ((2.0 * half_height / chord).ceil() as usize).max(1);
    let cap_ring = |k: usize, z: Real| {
        let rho = radius * k as Real / rings_cap as Real;
        Ring { rho, z, count: ((n as Real * k as Real / rings_cap as Real).ceil() as usize).clamp(6, n) }
    };
    let mut rings = vec![Ring::pole(-half_height)];
    rings.extend((1..rings_cap).map(|k| cap_ring(k, -half_height)));
    rings.extend((0..=rings_side).map(|k| Ring {
        rho: radius,
        z: -half_height + 2.0 * half_height * k as Real / rings_side as Real,
        count: n,
    }));
    rings.extend((1..rings_cap).rev().map(|k| cap_ring(k, half_height)));
    rings.push(Ring::pole(half_height));
    revolve(&rings, false)
}

/// A capsule: the points within `radius` of the segment from `(0, 0, -half_height)` to
/// `(0, 0, half_height)` (parry's convention; `half_height` may be 0, giving a sphere), at most
/// `tol` from the exact surface.
///
/// # Errors
/// As [`sphere`].
pub fn capsule(radius: Real, half_height: Real, tol: Real) -> Result<TriangleMesh> {
    positive("capsule radius", radius)?;
    positive("capsule tolerance", tol)?;
    if !(half_height >= 0.0 && half_height.is_finite()) {
        return Err(Error::Argument(format!("capsule half height must be >= 0 and finite, got {half_height}")));
    }
    let lat = segments(radius, PROFILE_SHARE * tol, FRAC_PI_2)?.max(2);
    let step = radius * FRAC_PI_2 / lat as Real;
    let rings_side = (2.0 * half_height / step).ceil() as usize;
    let around = |rho: Real| ring_count(rho, AROUND_SHARE * tol, step);
    // Latitude phi in (-pi/2, pi/2) on the hemisphere centred at z = centre.
    let latitude = |phi: Real, centre: Real| -> Result<Ring> {
        let rho = radius * phi.cos();
        Ok(Ring { rho, z: centre + radius * phi.sin(), count: around(rho)? })
    };
    let mut rings = vec![Ring::pole(-half_height - radius)];
    for k in 1..=lat {
        rings.push(latitude(-FRAC_PI_2 + FRAC_PI_2 * k as Real / lat as Real, -half_height)?);
    }
    for k in 1..=rings_side {
        let z = -half_height + 2.0 * half_height * k as Real / rings_side as Real;
        rings.push(Ring { rho: radius, z, count: around(radius)? });
    }
    for k in 1..lat {
        rings.push(latitude(FRAC_PI_2 * k as Real / lat as Real, half_height)?);
    }
    rings.push(Ring::pole(half_height + radius));
    revolve(&rings, false)
}

/// A torus about the z axis: tube of radius `minor_radius` around the circle of radius
/// `major_radius` in the plane z = 0, at most `tol` from the exact surface.
///
/// # Errors
/// As [`sphere`], and if `minor_radius >= major_radius`.
pub fn torus(major_radius: Real, minor_radius: Real, tol: Real) -> Result<TriangleMesh> {
    positive("torus major radius", major_radius)?;
    positive("torus minor radius", minor_radius)?;
    positive("torus tolerance", tol)?;
    if minor_radius >= major_radius {
        return Err(Error::Argument(format!(
            "torus minor radius {minor_radius} must be smaller than the major radius {major_radius}"
        )));
    }
    let profile = segments(minor_radius, PROFILE_SHARE * tol, TAU)?.max(6);
    let step = TAU * minor_radius / profile as Real;
    let rings = (0..profile)
        .map(|k| {
            // The tube angle increases counter-clockwise in the (rho, z) half-plane: outward faces.
            let v = TAU * k as Real / profile as Real;
            let rho = major_radius + minor_radius * v.cos();
            Ok(Ring { rho, z: minor_radius * v.sin(), count: ring_count(rho, AROUND_SHARE * tol, step)? })
        })
        .collect::<Result<Vec<_>>>()?;
    revolve(&rings, true)
}

/// Checks a size or tolerance argument.
fn positive(what: &str, value: Real) -> Result<()> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(Error::Argument(format!("{what} must be positive and finite, got {}", Num(value))))
    }
}

/// Fewest chords subdividing an arc of `angle` on a circle of `radius` whose sagitta is at
/// most `tol`: `radius * (1 - cos(step / 2)) <= tol`.
fn segments(radius: Real, tol: Real, angle: Real) -> Result<usize> {
    let step = 2.0 * (1.0 - (tol / radius).min(1.0)).acos();
    let n = (angle / step).ceil();
    if n * n > MAX_TRIANGLES as Real {
        return Err(Error::Argument(format!(
            "tolerance {} is too fine for radius {}: {n} segments per arc, more than the mesh budget allows",
            Num(tol),
            Num(radius)
        )));
    }
    Ok((n as usize).max(1))
}

/// Vertex count of a ring of radius `rho`: enough for the sagitta tolerance, and for a spacing
/// of at most [`MAX_ASPECT`] times the profile `step`.
fn ring_count(rho: Real, tol: Real, step: Real) -> Result<usize> {
    let by_aspect = (TAU * rho / (MAX_ASPECT * step)).ceil() as usize;
    Ok(segments(rho, tol, TAU)?.max(by_aspect).max(3))
}

/// One face of a box: a `cells[0] x cells[1]` grid, outward normal `sign * e_axes[0]`.
fn box_face(mesh: &mut TriangleMesh, h: &Vector3, axes: [usize; 3], sign: Real, cells: [usize; 2]) {
    let [n, u, v] = axes;
    let base = mesh.vertices.len() as u32;
    let row = cells[0] as u32 + 1;
    for j in 0..=cells[1] {
        for i in 0..=cells[0] {
            let mut p = Point3::origin();
            p[n] = sign * h[n];
            // -h + 2h * (i / cells): exact at both ends, so edges shared by faces coincide.
            p[u] = -h[u] + 2.0 * h[u] * (i as Real / cells[0] as Real);
            p[v] = -h[v] + 2.0 * h[v] * (j as Real / cells[1] as Real);
            mesh.vertices.push(p);
        }
    }
    for j in 0..cells[1] as u32 {
        for i in 0..cells[0] as u32 {
            let p00 = base + j * row + i;
            let (p10, p01, p11) = (p00 + 1, p00 + row, p00 + row + 1);
            mesh.triangles.extend([[p00, p10, p11], [p00, p11, p01]]);
        }
    }
}

/// The 12 vertices of an icosahedron (unnormalized) and its 20 outward faces.
fn icosahedron() -> ([Vector3; 12], [[usize; 3]; 20]) {
    let t = (1.0 + 5.0_f64.sqrt()) / 2.0;
    let v = [
        Vector3::new(-1.0, t, 0.0),
        Vector3::new(1.0, t, 0.0),
        Vector3::new(-1.0, -t, 0.0),
        Vector3::new(1.0, -t, 0.0),
        Vector3::new(0.0, -1.0, t),
        Vector3::new(0.0, 1.0, t),
        Vector3::new(0.0, -1.0, -t),
        Vector3::new(0.0, 1.0, -t),
        Vector3::new(t, 0.0, -1.0),
        Vector3::new(t, 0.0, 1.0),
        Vector3::new(-t, 0.0, -1.0),
        Vector3::new(-t, 0.0, 1.0),
    ];
    let f = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    (v, f)
}

/// The points of an icosahedron face split `m` times along each edge, pushed onto the sphere,
/// and the small triangles on them (as index triples into the returned points).
fn subdivided_face(a: &Vector3, b: &Vector3, c: &Vector3, radius: Real, m: usize) -> (Vec<Point3>, Vec<[u32; 3]>) {
    // Point (i, j), j <= m - i, is stored row by row: row i starts after rows of m + 1 - k points.
    let index = |i: usize, j: usize| (i * (m + 1) - i * i.saturating_sub(1) / 2 + j) as u32;
    let mut points = Vec::with_capacity((m + 1) * (m + 2) / 2);
    for i in 0..=m {
        for j in 0..=m - i {
            debug_assert_eq!(index(i, j) as usize, points.len());
            let p = a + (b - a) * (i as Real / m as Real) + (c - a) * (j as Real / m as Real);
            points.push(Point3::from(p.normalize() * radius));
        }
    }
    let mut triangles = Vec::with_capacity(m * m);
    for i in 0..m {
        for j in 0..m - i {
            triangles.push([index(i, j), index(i + 1, j), index(i, j + 1)]);
            if j + 1 < m - i {
                triangles.push([index(i + 1, j), index(i + 1, j + 1), index(i, j + 1)]);
            }
        }
    }
    (points, triangles)
}

/// Deepest point of a triangle below the sphere of `radius` about the origin: the corners are
/// on it, so this is `radius` minus the distance from the origin to the triangle.
fn depth_below_sphere(t: [Point3; 3], radius: Real) -> Real {
    let tri = Triangle::new(t[0], t[1], t[2]);
    radius - tri.distance_to_local_point(&Point3::origin(), true)
}

/// Fewest subdivisions keeping every triangle within `tol` of the sphere. All 20 faces are
/// congruent, so one face decides.
fn icosphere_subdivisions(radius: Real, tol: Real) -> Result<usize> {
    let (v, f) = icosahedron();
    let [a, b, c] = f[0].map(|i| v[i]);
    let deviation = |m: usize| {
        let (p, t) = subdivided_face(&a, &b, &c, radius, m);
        t.iter().map(|t| depth_below_sphere(t.map(|i| p[i as usize]), radius)).fold(0.0, Real::max)
    };
    // Start from the equilateral estimate (circumradius rho of a cap of height tol).
    let rho = (radius * radius - (radius - tol.min(radius)).powi(2)).sqrt();
    let edge = 4.0 / (10.0 + 2.0 * 5.0_f64.sqrt()).sqrt() * radius;
    let mut m = ((0.8 * edge / (3.0_f64.sqrt() * rho)).floor() as usize).max(1);
    loop {
        if m.saturating_mul(m).saturating_mul(20) > MAX_TRIANGLES {
            return Err(Error::Argument(format!(
                "sphere tolerance {} is too fine for radius {}: more than {MAX_TRIANGLES} triangles",
                Num(tol),
                Num(radius)
            )));
        }
        if deviation(m) <= tol {
            return Ok(m);
        }
        m += 1;
    }
}

/// A subdivided icosahedron on the sphere of `radius` (`20 m^2` triangles).
fn icosphere(radius: Real, m: usize) -> TriangleMesh {
    let (v, f) = icosahedron();
    let mut mesh = TriangleMesh::default();
    for face in f {
        let [a, b, c] = face.map(|i| v[i]);
        let (points, triangles) = subdivided_face(&a, &b, &c, radius, m);
        let base = mesh.vertices.len() as u32;
        mesh.vertices.extend(points);
        mesh.triangles.extend(triangles.into_iter().map(|t| t.map(|i| i + base)));
    }
    // Face borders were generated twice: weld them into one closed surface.
    mesh.welded()
}

/// A circle of `count` vertices at height `z` and radius `rho` about the z axis (a pole when
/// `count == 1`); vertex k is at angle `2 pi k / count`.
#[derive(Clone, Copy, Debug)]
struct Ring {
    rho: Real,
    z: Real,
    count: usize,
}

impl Ring {
    fn pole(z: Real) -> Self {
        Ring { rho: 0.0, z, count: 1 }
    }
}

/// The surface of revolution through `rings`, listed along the profile so that the outward
/// normal is the profile tangent turned clockwise in the (rho, z) half-plane (bottom to top on
/// the outside). `closed` joins the last ring to the first (torus).
fn revolve(rings: &[Ring], closed: bool) -> Result<TriangleMesh> {
    let pairs = if closed { rings.len() } else { rings.len() - 1 };
    let estimate: usize = (0..pairs).map(|k| rings[k].count + rings[(k + 1) % rings.len()].count).sum();
    if estimate > MAX_TRIANGLES {
        return Err(Error::Argument(format!("tolerance too fine: {estimate} triangles (max {MAX_TRIANGLES})")));
    }
    let mut mesh = TriangleMesh::default();
    let mut starts = Vec::with_capacity(rings.len());
    for ring in rings {
        starts.push(mesh.vertices.len() as u32);
        mesh.vertices.extend((0..ring.count).map(|k| {
            let phi = TAU * k as Real / ring.count as Real;
            Point3::new(ring.rho * phi.cos(), ring.rho * phi.sin(), ring.z)
        }));
    }
    for k in 0..pairs {
        let l = (k + 1) % rings.len();
        stitch(&mut mesh.triangles, (starts[k], rings[k].count), (starts[l], rings[l].count));
    }
    Ok(mesh)
}

/// Triangulates the band between ring `a` (earlier on the profile) and ring `b`, given as
/// (first vertex, count): a fan at a pole, else a merge of the two rings' vertex angles in
/// increasing order (exact integer comparison of `(i + 1) / na` with `(j + 1) / nb`).
fn stitch(out: &mut Vec<[u32; 3]>, (sa, na): (u32, usize), (sb, nb): (u32, usize)) {
    let a = |i: usize| sa + (i % na) as u32;
    let b = |j: usize| sb + (j % nb) as u32;
    if na == 1 {
        out.extend((0..nb).map(|j| [sa, b(j + 1), b(j)]));
    } else if nb == 1 {
        out.extend((0..na).map(|i| [a(i), a(i + 1), sb]));
    } else {
        let (mut i, mut j) = (0, 0);
        while i < na || j < nb {
            if j == nb || (i < na && (i + 1) * nb <= (j + 1) * na) {
                out.push([a(i), a(i + 1), b(j)]);
                i += 1;
            } else {
                out.push([a(i), b(j + 1), b(j)]);
                j += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// Signed distance to the exact surface (negative inside).
    type Sdf = dyn Fn(&Point3) -> Real;

    /// Largest |distance to the exact surface| over corners, edge points and interior points
    /// of every triangle.
    fn max_deviation(mesh: &TriangleMesh, sdf: &Sdf) -> (Real, Real) {
        let mut on_vertices: Real = 0.0;
        for v in &mesh.vertices {
            on_vertices = on_vertices.max(sdf(v).abs());
        }
        let mut anywhere: Real = 0.0;
        const K: usize = 6;
        for t in 0..mesh.triangles.len() {
            let [a, b, c] = mesh.triangle_points(t);
            for i in 0..=K {
                for j in 0..=K - i {
                    let (u, v) = (i as Real / K as Real, j as Real / K as Real);
                    let p = a + (b - a) * u + (c - a) * v;
                    anywhere = anywhere.max(sdf(&p).abs());
                }
            }
        }
        (on_vertices, anywhere)
    }

    struct Case {
        name: &'static str,
        mesh: TriangleMesh,
        tol: Real,
        size: Real,
        area: Real,
        volume: Real,
        sdf: Box<Sdf>,
        /// Allowed relative area / volume error, in units of tol / size.
        factor: Real,
    }

    fn cases() -> Vec<Case> {
        let (r, h, tol) = (0.05, 0.08, 2e-4);
        let (big, small) = (0.06, 0.015);
        vec![
            Case {
                name: "sphere",
                mesh: sphere(r, tol).unwrap(),
                tol,
                size: r,
                area: 4.0 * PI * r * r,
                volume: 4.0 / 3.0 * PI * r.powi(3),
                sdf: Box::new(move |p: &Point3| p.coords.norm() - r),
                factor: 3.0,
            },
            Case {
                name: "cylinder",
                mesh: cylinder(r, h, tol).unwrap(),
                tol,
                size: r,
                area: 2.0 * PI * r * 2.0 * h + 2.0 * PI * r * r,
                volume: PI * r * r * 2.0 * h,
                sdf: Box::new(move |p: &Point3| {
                    let d = nalgebra::Vector2::new(p.coords.xy().norm() - r, p.z.abs() - h);
                    d.x.max(d.y).min(0.0) + d.map(|x| x.max(0.0)).norm()
                }),
                factor: 3.0,
            },
            Case {
                name: "capsule",
                mesh: capsule(r, h, tol).unwrap(),
                tol,
                size: r,
                area: 4.0 * PI * r * r + 2.0 * PI * r * 2.0 * h,
                volume: 4.0 / 3.0 * PI * r.powi(3) + PI * r * r * 2.0 * h,
                sdf: Box::new(move |p: &Point3| {
                    let z = p.z.clamp(-h, h);
                    (p - Point3::new(0.0, 0.0, z)).norm() - r
                }),
                factor: 3.0,
            },
            Case {
                name: "torus",
                mesh: torus(big, small, tol).unwrap(),
                tol,
                size: small,
                area: 4.0 * PI * PI * big * small,
                volume: 2.0 * PI * PI * big * small * small,
                sdf: Box::new(move |p: &Point3| nalgebra::Vector2::new(p.coords.xy().norm() - big, p.z).norm() - small),
                factor: 3.0,
            },
            Case {
                name: "box",
                mesh: cuboid(&Vector3::new(0.01, 0.02, 0.04)).unwrap(),
                tol: 1e-15,
                size: 0.01,
                area: 8.0 * (0.01 * 0.02 + 0.02 * 0.04 + 0.01 * 0.04),
                volume: 8.0 * 0.01 * 0.02 * 0.04,
                sdf: Box::new(|p: &Point3| {
                    let d = p.coords.abs() - Vector3::new(0.01, 0.02, 0.04);
                    d.max().min(0.0) + d.map(|x| x.max(0.0)).norm()
                }),
                factor: 1e3,
            },
        ]
    }

    #[test]
    fn primitives_validate_and_match_the_exact_shapes() {
        for c in cases() {
            c.mesh.validate(Path::new(c.name)).unwrap_or_else(|e| panic!("{}: {e}", c.name));
            let (on_vertices, anywhere) = max_deviation(&c.mesh, &*c.sdf);
            assert!(on_vertices < 1e-12, "{}: vertices off the surface by {on_vertices}", c.name);
            assert!(anywhere <= c.tol, "{}: deviation {anywhere} > tol {}", c.name, c.tol);
            let rel = c.factor * c.tol / c.size;
            let (da, dv) = (c.mesh.area() / c.area - 1.0, c.mesh.signed_volume() / c.volume - 1.0);
            assert!(da.abs() < rel && dv.abs() < rel, "{}: area {da:e}, volume {dv:e} (bound {rel:e})", c.name);
            println!(
                "{}: {} triangles, deviation {anywhere:.2e} (tol {:.0e}), area {da:.1e}, volume {dv:.1e}",
                c.name,
                c.mesh.triangles.len(),
                c.tol,
            );
        }
    }

    #[test]
    fn sphere_area_within_one_percent_and_tol_is_tight() {
        let m = sphere(1.0, 1e-3).unwrap();
        assert!((m.area() / (4.0 * PI) - 1.0).abs() < 0.01);
        // Fewest subdivisions: one fewer would break the tolerance.
        let k = icosphere_subdivisions(1.0, 1e-3).unwrap();
        let coarser = icosphere(1.0, k - 1);
        let deepest = (0..coarser.triangles.len())
            .map(|t| depth_below_sphere(coarser.triangle_points(t), 1.0))
            .fold(0.0, Real::max);
        assert!(deepest > 1e-3);
    }

    #[test]
    fn box_cells_are_small_and_square() {
        let h = Vector3::new(0.01, 0.02, 0.04);
        let m = cuboid(&h).unwrap();
        let limit = 2.0 * 0.01 * BOX_CELL_FRACTION * (1.0 + 1e-9);
        for t in 0..m.triangles.len() {
            let [a, b, c] = m.triangle_points(t);
            let longest = (b - a).norm().max((c - b).norm()).max((a - c).norm());
            assert!(longest <= limit * 2.0_f64.sqrt(), "triangle {t}: edge {longest}");
        }
        assert_eq!(m.triangles.len(), 2 * 2 * (8 * 16 + 16 * 32 + 8 * 32));
    }

    #[test]
    fn bad_arguments_are_rejected() {
        assert!(sphere(-1.0, 1e-3).is_err());
        assert!(sphere(1.0, 0.0).is_err());
        assert!(sphere(1.0, 1e-12).is_err());
        assert!(cuboid(&Vector3::new(1.0, Real::NAN, 1.0)).is_err());
        assert!(torus(1.0, 2.0, 1e-3).is_err());
        assert!(cylinder(1.0, 1.0, 1e-14).is_err());
        capsule(0.01, 0.0, 1e-4).unwrap().validate(Path::new("ball")).unwrap();
    }
}
